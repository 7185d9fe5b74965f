"""A full grid of a design's parameters over a scenario, a family or a suite: every point run
on the same seeds, scored as the tuner scores (:mod:`sourceseek.studies.scoring`), with a heat
map of reach rate and median time (two parameters) or a line plot (one).
"""

from __future__ import annotations

import itertools
import math
import warnings
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..designs import controller_class
from ..errors import ParameterError, SourceseekError
from .batch import check_batch_size, make_specs, run_batch
from .scoring import Score, Target, scalar, score

MAX_POINTS = 10_000  # grid points per sweep: beyond this, tune instead


@dataclass(frozen=True)
class Axis:
    """One parameter of the grid and its values."""

    name: str
    values: tuple[Any, ...]


def parse_axis(text: str, design: str) -> Axis:
    """``NAME=V1,V2,...`` for a parameter of ``design`` (numbers or option names)."""
    cls = controller_class(design)
    name, sep, rest = text.partition("=")
    name = name.strip()
    values = tuple(scalar(v.strip()) for v in rest.split(",") if v.strip())
    if not sep or not name or not values:
        raise SourceseekError(f"--grid {text!r}: expected NAME=V1,V2,...")
    if name not in cls.Params.model_fields:
        raise SourceseekError(
            f"--grid {text!r}: {design} has no parameter {name!r}; its parameters: "
            + ", ".join(cls.Params.model_fields)
        )
    if len(set(values)) != len(values):
        raise SourceseekError(f"--grid {text!r}: a value is given twice")
    return Axis(name, values)


@dataclass
class SweepResult:
    """Every grid point's parameters and score, in grid order (the last axis fastest)."""

    target: Target
    design: str
    axes: list[Axis]
    points: list[dict[str, Any]]
    scores: list[Score]

    def to_json_dict(self) -> dict[str, Any]:
        return {
            "target": self.target.name,
            "design": self.design,
            "grid": {a.name: list(a.values) for a in self.axes},
            "points": [
                {"params": p, **s.as_dict()} for p, s in zip(self.points, self.scores, strict=True)
            ],
        }


def sweep(
    target: Target,
    design: str,
    axes: Sequence[Axis],
    runs: int = 20,
    *,
    objective: str = "reach",
    scheduler: str | None = None,
    progress: Callable[[int], None] | None = None,
) -> SweepResult:
    """Run every point of the grid over seeds ``0..runs-1`` of every family of the target."""
    if not axes:
        raise SourceseekError("give at least one --grid NAME=V1,V2,...")
    names = [a.name for a in axes]
    if len(set(names)) != len(names):
        raise SourceseekError("--grid names a parameter more than once")
    if not isinstance(runs, int) or runs < 1:
        raise SourceseekError(f"--runs must be an integer >= 1; got {runs!r}")
    n_points = math.prod(len(a.values) for a in axes)
    if n_points > MAX_POINTS:
        raise SourceseekError(
            f"the grid has {n_points} points (at most {MAX_POINTS}); use fewer values or "
            "`sourceseek tune`"
        )
    # the grid's size before it is built or any run made
    check_batch_size(math.prod(len(a.values) for a in axes) * runs * len(target.families))
    points = [
        dict(zip(names, combo, strict=True))
        for combo in itertools.product(*(a.values for a in axes))
    ]
    labels = {_label(p): p for p in points}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for p in points:  # every value checked before any run
            for sc in target.families.values():
                try:
                    sc.make_controller(design, **p)
                except ParameterError as exc:
                    raise SourceseekError(f"--grid point {_label(p)}: {exc}") from None
    runs_of: dict[str, list] = {label: [] for label in labels}
    for fam, sc in target.families.items():
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            res = run_batch(
                sc,
                make_specs([design], range(runs), labels),
                scheduler=scheduler,
                progress=progress,
            )
        for r in res:
            r.family = fam
            runs_of[r.spec.label].append(r)
    scores = [score(runs_of[_label(p)], target, objective) for p in points]
    return SweepResult(target, design, list(axes), points, scores)


def _label(point: dict[str, Any]) -> str:
    return ",".join(f"{k}={v}" for k, v in point.items())


def sweep_figure(result: SweepResult) -> Any:
    """Reach rate and median time / bound: a heat map over two parameters, lines over one
    (for more, the first two axes with the rest at their first values).
    """
    from ..figures import plotting

    plt = plotting.plt
    axes = result.axes
    reach = np.array([s.reach_rate for s in result.scores])
    ratio = np.array(
        [np.nan if s.median_time_ratio is None else s.median_time_ratio for s in result.scores]
    )
    if len(axes) == 1:
        fig, (a1, a2) = plt.subplots(1, 2, figsize=(9, 3.6), layout="constrained")
        x = list(axes[0].values)
        numeric = all(isinstance(v, int | float) for v in x)
        pos = x if numeric else list(range(len(x)))
        a1.plot(pos, reach, "o-")
        a1.set_ylim(-0.03, 1.03)
        a1.set_ylabel("reach rate")
        a2.plot(pos, ratio, "o-", color="C1")
        a2.set_ylabel("median time / bound")
        for a in (a1, a2):
            a.set_xlabel(axes[0].name)
            a.grid(alpha=0.3)
            if not numeric:
                a.set_xticks(pos, [str(v) for v in x])
        fig.suptitle(f"{result.design} on {result.target.name}")
        return fig
    n0, n1 = len(axes[0].values), len(axes[1].values)
    rest = math.prod(len(a.values) for a in axes[2:])
    # grid order is row-major with the last axis fastest: take the first value of the others
    grid_reach = reach.reshape(n0, n1, rest)[:, :, 0]
    grid_ratio = ratio.reshape(n0, n1, rest)[:, :, 0]
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(10, 4.2), layout="constrained")
    for a, z, title, cmap in (
        (a1, grid_reach, "reach rate", "viridis"),
        (a2, grid_ratio, "median time / bound", "magma_r"),
    ):
        im = a.imshow(z, origin="lower", aspect="auto", cmap=cmap)
        a.set_xticks(
            range(n1), [f"{v:g}" if isinstance(v, float) else str(v) for v in axes[1].values]
        )
        a.set_yticks(
            range(n0), [f"{v:g}" if isinstance(v, float) else str(v) for v in axes[0].values]
        )
        a.set_xlabel(axes[1].name)
        a.set_ylabel(axes[0].name)
        a.set_title(title)
        for i in range(n0):
            for j in range(n1):
                if np.isfinite(z[i, j]):
                    txt = f"{z[i, j]:.0%}" if a is a1 else f"{z[i, j]:.1f}"
                    light = im.cmap(im.norm(z[i, j]))[:3]  # dark text on light cells
                    ink = "k" if sum(light) > 1.5 else "w"
                    a.text(j, i, txt, ha="center", va="center", fontsize=7, color=ink)
        fig.colorbar(im, ax=a)
    fig.suptitle(f"{result.design} on {result.target.name}")
    return fig
