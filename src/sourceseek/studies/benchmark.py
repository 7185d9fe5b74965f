"""Benchmark suites: families of worlds every design is measured on, the same way.

A suite is a TOML file (built-in ones in ``sourceseek/suites/``): a ``[base]`` scenario shared by
its families, and ``[families.NAME]`` tables merged onto it. A family's ``[vary]`` (see
:mod:`sourceseek.scenarios.variation`) adds to the base's and replaces its entries key by key;
a key the family sets in its own tables is held at that value. Each design runs ``runs`` seeds
of every family; seed ``k`` is the same world for every design.

Per family and design: the reach rate (within the metric radius to the end), the stop rate,
the **false-stop rate** (stopped farther than twice the metric radius from the source), the
median time to source over the straight-line bound (start distance / the robot's top speed,
over the runs that reached) and the median final distance.
"""

from __future__ import annotations

import copy
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from ..designs import controller_class
from ..errors import ParameterError, ScenarioError, UnknownNameError
from ..output import name_problem
from ..scenarios.scenario import Scenario, parse_scenario, read_toml
from ..scenarios.variation import has_path
from .batch import RunSummary, make_specs, run_batch

FALSE_STOP_FACTOR = 2.0  # a stop farther than this many metric radii is a false stop


@dataclass(frozen=True)
class Suite:
    """A named set of scenario families."""

    name: str
    description: str
    runs: int
    designs: tuple[str, ...]
    families: dict[str, Scenario]
    notes: str = ""


def builtin_suites() -> list[str]:
    """Names of the suites shipped with sourceseek."""
    folder = resources.files("sourceseek.studies") / "suites"
    return sorted(p.name[:-5] for p in folder.iterdir() if p.name.endswith(".toml"))


def _merge(base: dict[str, Any], over: dict[str, Any]) -> dict[str, Any]:
    """``over``'s tables merged into ``base``'s, key by key (``over`` wins)."""
    out = copy.deepcopy(base)
    for k, v in over.items():
        out[k] = (
            _merge(out[k], v)
            if isinstance(v, dict) and isinstance(out.get(k), dict) and k != "vary"
            else copy.deepcopy(v)
        )
    return out


def _family_data(base: dict[str, Any], over: dict[str, Any]) -> dict[str, Any]:
    """A family's scenario: its tables merged onto the base's, and its ``[vary]`` onto the
    base's entry by entry (an entry of its own replaces the base's for that key; a key the
    family sets to a value of its own no longer varies).
    """
    out = _merge(base, over)
    vary = {
        k: copy.deepcopy(spec) for k, spec in base.get("vary", {}).items() if not has_path(over, k)
    }
    vary.update(copy.deepcopy(over.get("vary", {})))
    if vary:
        out["vary"] = vary
    return out


def load_suite(name_or_path: str | Path) -> Suite:
    """A built-in suite by name, or a suite file by path."""
    data, source, path = read_toml(name_or_path, "suite", "studies/suites", builtin_suites())
    known = {"name", "description", "runs", "designs", "notes", "base", "families"}
    unknown = set(data) - known
    if unknown:
        raise ScenarioError(
            f"suite {source}: unknown key(s) {', '.join(sorted(unknown))}; "
            f"known: {', '.join(sorted(known))}"
        )
    fams = data.get("families")
    if not isinstance(fams, dict) or not fams:
        raise ScenarioError(f"suite {source}: needs at least one [families.NAME] table")
    name = data.get("name", path.stem)
    problem = name_problem(name)
    if problem:
        raise ScenarioError(f"suite {source}: name {name!r} {problem}")
    base = data.get("base", {})
    families = {}
    if not isinstance(base, dict):
        raise ScenarioError(f"suite {source}: [base] must be a table of scenario keys")
    for fam, over in fams.items():
        if not isinstance(over, dict):
            raise ScenarioError(
                f"suite {source}: families.{fam} must be a table ([families.{fam}]) of "
                f"scenario keys, not {type(over).__name__} {over!r}"
            )
        merged = _family_data(base, over)
        if name_problem(fam):
            raise ScenarioError(f"suite {source}: family name {fam!r} {name_problem(fam)}")
        merged["name"] = f"{name}-{fam}"
        families[fam] = parse_scenario(merged, f"{source}, family {fam}")
    runs = data.get("runs", 100)
    if not isinstance(runs, int) or isinstance(runs, bool) or runs < 1:
        raise ScenarioError(f"suite {source}: runs must be an integer >= 1 (got {runs!r})")
    designs = data.get("designs", ["robust", "gekf", "durr"])
    if not isinstance(designs, list) or not designs or not all(isinstance(d, str) for d in designs):
        raise ScenarioError(
            f'suite {source}: designs must be a list of design names (designs = ["gekf"]), '
            f"got {designs!r}"
        )
    for d in designs:
        controller_class(d)  # an unknown design fails here, naming the known ones
    return Suite(
        name,
        str(data.get("description", "")),
        runs,
        tuple(designs),
        families,
        str(data.get("notes", "")),
    )


@dataclass
class FamilyStats:
    """One design on one family."""

    family: str
    design: str
    runs: int
    reach_rate: float
    stop_rate: float
    false_stop_rate: float
    median_time_ratio: float | None
    median_time_to_source_s: float | None
    median_final_distance_m: float
    collision_rate: float = 0.0  # runs with a contact
    collisions_per_run: float = 0.0
    median_min_clearance_m: float | None = None  # None: no obstacles
    redraws: int = 0  # of the family's worlds (start or source in an obstacle, no path)

    def as_dict(self) -> dict[str, Any]:
        return dict(self.__dict__)


def false_stop(run: RunSummary, radius: float) -> bool:
    """Stopped, and farther than twice the metric radius from the source."""
    return run.metrics.stopped and run.metrics.final_distance_m > FALSE_STOP_FACTOR * radius


def family_stats(
    family: str, design: str, runs: Sequence[RunSummary], radius: float
) -> FamilyStats:
    """The suite's figures of one design over one family's runs."""
    reached = [r for r in runs if r.metrics.reached]
    ratios = [
        r.metrics.time_to_source_s / r.bound_s
        for r in reached
        if r.bound_s and r.metrics.time_to_source_s is not None
    ]
    tts = [r.metrics.time_to_source_s for r in reached if r.metrics.time_to_source_s is not None]

    def med(v: list[float]) -> float | None:
        return float(np.median(v)) if v else None

    return FamilyStats(
        family,
        design,
        len(runs),
        len(reached) / len(runs),
        float(np.mean([r.metrics.stopped for r in runs])),
        float(np.mean([false_stop(r, radius) for r in runs])),
        med(ratios),
        med(tts),
        float(np.median([r.metrics.final_distance_m for r in runs])),
        float(np.mean([r.metrics.collisions > 0 for r in runs])),
        float(np.mean([r.metrics.collisions for r in runs])),
        med([r.metrics.min_clearance_m for r in runs if r.metrics.min_clearance_m is not None]),
        sum(r.redraws for r in runs),
    )


@dataclass
class BenchmarkResult:
    """Every run of a suite, per family, and the per-family figures of each design."""

    suite: Suite
    runs: dict[str, list[RunSummary]]  # per family, every design's runs
    stats: list[FamilyStats]

    def to_json_dict(self) -> dict[str, Any]:
        """The per-run schema of ``run --json``, each run with its family, start distance and
        straight-line bound, and the per-family figures.
        """
        return {
            "suite": self.suite.name,
            "runs": [r.to_json_dict() for fam in self.runs.values() for r in fam],
            "stats": [s.as_dict() for s in self.stats],
        }


def run_suite(
    suite: Suite,
    designs: Sequence[str] | None = None,
    runs: int | None = None,
    *,
    families: Sequence[str] | None = None,
    workers: int | None = None,
    progress: Callable[[int], None] | None = None,
    scheduler: str | None = None,
) -> BenchmarkResult:
    """Every design over ``runs`` seeds (default: the suite's) of every family, on this
    machine's threads or on the dask cluster at ``scheduler``.
    """
    runs = suite.runs if runs is None else runs
    if not isinstance(runs, int) or runs < 1:
        raise ParameterError("benchmark", "runs", runs, "an integer >= 1")
    names = list(designs or suite.designs)
    fams = list(families or suite.families)
    for f in fams:
        if f not in suite.families:
            raise UnknownNameError("family", f, list(suite.families))
    out: dict[str, list[RunSummary]] = {}
    stats = []
    for f in fams:
        sc = suite.families[f]
        res = run_batch(
            sc,
            make_specs(names, range(runs)),
            workers=workers,
            progress=progress,
            scheduler=scheduler,
        )
        for r in res:
            r.family = f
        out[f] = res
        for d in names:
            stats.append(
                family_stats(f, d, [r for r in res if r.controller == d], sc.metric_radius)
            )
    return BenchmarkResult(suite, out, stats)


def reach_figure(result: BenchmarkResult, bins: int = 6):
    """Reach rate against start distance, one panel per family, one line per design."""
    from ..figures import plotting

    fams = list(result.runs)
    fig, axes = plotting.plt.subplots(
        1, len(fams), figsize=(4.2 * len(fams), 3.6), layout="constrained", squeeze=False
    )
    for ax, fam in zip(axes[0], fams, strict=True):
        runs = result.runs[fam]
        d = np.array([r.start_distance_m for r in runs])
        edges = np.linspace(d.min(), d.max() + 1e-9, bins + 1)
        mid = 0.5 * (edges[1:] + edges[:-1])
        for i, name in enumerate(dict.fromkeys(r.controller for r in runs)):
            mine = [r for r in runs if r.controller == name]
            dd = np.array([r.start_distance_m for r in mine])
            ok = np.array([r.metrics.reached for r in mine], dtype=float)
            idx = np.clip(np.digitize(dd, edges) - 1, 0, bins - 1)
            rate = [ok[idx == b].mean() if np.any(idx == b) else np.nan for b in range(bins)]
            colour, label = plotting.style(name, i)
            ax.plot(mid, rate, "o-", color=colour, label=label)
        ax.set_title(f"{result.suite.name}: {fam}")
        ax.set_xlabel("start distance (m)")
        ax.set_ylim(-0.03, 1.03)
        ax.grid(alpha=0.3)
    axes[0][0].set_ylabel("reach rate")
    axes[0][-1].legend(loc="lower left", fontsize=8)
    return fig
