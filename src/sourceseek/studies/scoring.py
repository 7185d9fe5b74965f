"""How well one parameter set of a design does over a target: a scenario, a family of worlds,
or every family of a suite. The tuner (:mod:`sourceseek.studies.tuning`) minimises this loss and the
sweep (:mod:`sourceseek.studies.sweep`) tabulates it.

The objectives, each a loss to minimise:

``reach`` (default)
    ``(1 - reach rate) + false-stop rate + t / (t + 10) / (runs + 1)``, with ``t`` the median
    time to source over the straight-line bound (seconds, on a robot without a top speed) of the
    runs that reached (the term is its largest, ``1 / (runs + 1)``, if none did). The last term
    is smaller than one run's worth of reach, so time only breaks ties between equal reach; a
    false stop (stopped far from the source) costs as much as a miss on top of it.
``time``
    the median over every run of time to source / bound, a run that never reached counting as
    the whole run.
``distance``
    the median final distance (m).
"""

from __future__ import annotations

import warnings
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import ParameterError, SourceseekError
from ..scenarios.scenario import Scenario, builtin_names, load_scenario, read_toml
from .batch import RunSummary, make_specs, run_batch
from .benchmark import builtin_suites, false_stop, load_suite

OBJECTIVES = ("reach", "time", "distance")
TIME_SCALE = 10.0  # the time ratio at which the tie-break term is half its largest value


@dataclass(frozen=True)
class Target:
    """What a study tunes on: one scenario, or every family of a suite."""

    name: str
    families: dict[str, Scenario]

    @property
    def radius(self) -> dict[str, float]:
        """Each family's metric radius (m)."""
        return {k: v.metric_radius for k, v in self.families.items()}

    @property
    def duration(self) -> dict[str, float]:
        """Each family's run length (s)."""
        return {k: v.duration for k, v in self.families.items()}


def load_target(name: str) -> Target:
    """A built-in scenario or suite by name, or a scenario or suite file (a file with
    ``[families]`` tables is a suite).
    """
    if name in builtin_names():
        sc = load_scenario(name)
        return Target(sc.name, {sc.name: sc})
    if name in builtin_suites():
        suite = load_suite(name)
    else:
        if not Path(name).is_file():
            raise SourceseekError(
                f"no scenario or suite {name!r}: built-in scenarios are "
                f"{', '.join(builtin_names())}; suites {', '.join(builtin_suites())}; "
                "or give a TOML file's path"
            )
        data, _, _ = read_toml(name, "scenario or suite", "scenarios", builtin_names())
        if "families" not in data:
            sc = load_scenario(name)  # (its loader resolves map paths against the file)
            return Target(sc.name, {sc.name: sc})
        suite = load_suite(name)
    return Target(suite.name, {f"{suite.name}-{k}": v for k, v in suite.families.items()})


@dataclass(frozen=True)
class Score:
    """One parameter set's figures over its runs, and the loss the study minimises."""

    loss: float
    runs: int
    reach_rate: float
    stop_rate: float
    false_stop_rate: float
    median_time_ratio: float | None
    median_final_distance_m: float

    def as_dict(self) -> dict[str, Any]:
        return dict(self.__dict__)


def score(runs: Sequence[RunSummary], target: Target, objective: str) -> Score:
    """The figures of ``runs`` (each run's ``family`` a family of ``target``) and the loss of
    ``objective`` (see the module's docstring).
    """
    n = len(runs)
    reached = [r for r in runs if r.metrics.reached]
    radius, duration = target.radius, target.duration
    fs = [false_stop(r, radius[r.family or ""]) for r in runs]

    def ratio(r: RunSummary, t: float) -> float:
        return t / r.bound_s if r.bound_s else t

    ratios = [ratio(r, r.metrics.time_to_source_s) for r in reached]  # type: ignore[arg-type]
    t_med = float(np.median(ratios)) if ratios else None
    final = float(np.median([r.metrics.final_distance_m for r in runs]))
    reach = len(reached) / n
    false_rate = float(np.mean(fs))
    if objective == "reach":
        tie = 1.0 if t_med is None else t_med / (t_med + TIME_SCALE)
        loss = (1.0 - reach) + false_rate + tie / (n + 1)
    elif objective == "time":
        # a run that never reached counts as the whole run (its duration over its bound)
        every = [
            ratio(r, r.metrics.time_to_source_s)
            if r.metrics.time_to_source_s is not None
            else ratio(r, duration[r.family or ""])
            for r in runs
        ]
        loss = float(np.median(every))
    elif objective == "distance":
        loss = final
    else:
        raise ParameterError("tune", "objective", objective, "one of " + ", ".join(OBJECTIVES))
    return Score(
        float(loss),
        n,
        reach,
        float(np.mean([r.metrics.stopped for r in runs])),
        false_rate,
        t_med,
        final,
    )


def run_params(
    target: Target,
    design: str,
    params: dict[str, Any],
    seeds: Sequence[int],
    *,
    scheduler: str | None = None,
) -> list[RunSummary]:
    """``design`` with ``params`` over ``seeds`` of every family of the target."""
    out: list[RunSummary] = []
    for fam, sc in target.families.items():
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            res = run_batch(
                sc, make_specs([design], seeds, {"": params}), scheduler=scheduler, workers=None
            )
        for r in res:
            r.family = fam
        out.extend(res)
    return out


def scalar(v: str) -> Any:
    """A command-line value as an int, else a float, else the text itself."""
    for conv in (int, float):
        try:
            return conv(v)
        except ValueError:
            pass
    return v
