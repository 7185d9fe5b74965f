"""Batches of runs: seeds x controllers x parameter sets, on every core, in bounded memory.

Each run is the same :func:`sourceseek.sim.simulation.simulate` call a single run makes (so a
batch run and a single run with the same seed give the same metrics), executed on a thread pool: the
compiled loop releases the GIL, so the threads really share the cores. A run's full-rate signals
live only while its metrics are computed; what is kept is the metrics and, on request, a few signals
decimated to a coarse time step, so thousands of runs never hold thousands of 1 kHz series.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Iterable, Sequence
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..errors import ParameterError
from ..scenarios.scenario import Scenario
from ..sim.metrics import Metrics
from ..world.sensors import MeasurementNoise


@dataclass(frozen=True)
class RunSpec:
    """One run of a batch: a controller, its parameter overrides (named by ``label``), a seed."""

    controller: str
    seed: int
    params: dict[str, Any] = field(default_factory=dict)
    label: str = ""


@dataclass
class RunSummary:
    """What a batch keeps of one run."""

    spec: RunSpec
    metrics: Metrics
    signals: dict[str, NDArray[np.float64]] | None = None
    start_distance_m: float | None = None
    bound_s: float | None = None
    family: str | None = None

    @property
    def controller(self) -> str:
        return self.spec.controller

    @property
    def name(self) -> str:
        """Controller name, with the parameter-set label if there is one."""
        return (
            f"{self.spec.controller}[{self.spec.label}]"
            if self.spec.label
            else self.spec.controller
        )

    def to_json_dict(self) -> dict[str, Any]:
        """The per-run schema shared with ``sourceseek run --json``."""
        d = {
            "controller": self.spec.controller,
            "seed": self.spec.seed,
            "metrics": self.metrics.as_dict(),
        }
        if self.spec.label:
            d["params"] = self.spec.label
        if self.family is not None:
            d["family"] = self.family
        if self.start_distance_m is not None:
            d["start_distance_m"] = self.start_distance_m
            d["bound_s"] = self.bound_s
        return d


def make_specs(
    controllers: Sequence[str],
    seeds: Iterable[int],
    param_sets: dict[str, dict[str, Any]] | None = None,
) -> list[RunSpec]:
    """Every combination of controller, parameter set and seed, controller-major."""
    seeds = list(seeds)
    sets = param_sets or {"": {}}
    return [
        RunSpec(c, s, dict(p), label)
        for c in controllers
        for label, p in sets.items()
        for s in seeds
    ]


def run_batch(
    scenario: Scenario,
    specs: Sequence[RunSpec],
    *,
    noise: MeasurementNoise | None = None,
    duration: float | None = None,
    keep: Sequence[str] = (),
    keep_every: float = 1.0,
    workers: int | None = None,
    progress: Callable[[int], None] | None = None,
    scheduler: str | None = None,
) -> list[RunSummary]:
    """Run every spec on ``scenario``; results in the order of ``specs``.

    Parameters
    ----------
    noise
        Replaces the scenario's measurement noise (default: each run's world's own).
    keep, keep_every
        Signals to keep per run, sampled every ``keep_every`` s; ``"distance"`` (to the source)
        is kept as the largest distance in each window.
    workers
        Threads (default: one per core).
    progress
        Called with 1 after each finished run (e.g. a progress bar's ``advance``).
    scheduler
        A ``dask.distributed`` scheduler's address (``tcp://HOST:PORT``): the runs go to its
        workers (:mod:`sourceseek.studies.cluster`) and come back as the same summaries, bit for
        bit.
        Default: this machine's threads.
    """
    if not specs:
        raise ParameterError("run_batch", "specs", specs, "at least one run")
    if not keep_every > 0:
        raise ParameterError("run_batch", "keep_every", keep_every, "a number > 0 (s)")
    # validate every parameter set up front, and compile each design once before the threads
    for spec in specs:
        scenario.make_controller(spec.controller, **spec.params)
    if scheduler is not None:
        from .cluster import run_on_cluster

        return run_on_cluster(
            scheduler, scenario, specs, noise, duration, tuple(keep), keep_every, progress
        )
    for name in dict.fromkeys(s.controller for s in specs):
        warm = scenario.make_controller(name)
        scenario.simulate(warm, duration=warm.sample_time, noise=noise)

    def one(spec: RunSpec) -> RunSummary:
        summary = run_one(scenario, spec, noise, duration, keep, keep_every)
        if progress is not None:
            progress(1)
        return summary

    n = workers or os.cpu_count() or 1
    if n == 1:
        return [one(s) for s in specs]
    with ThreadPoolExecutor(max_workers=n) as pool:
        return list(pool.map(one, specs))


def run_one(
    scenario: Scenario,
    spec: RunSpec,
    noise: MeasurementNoise | None = None,
    duration: float | None = None,
    keep: Sequence[str] = (),
    keep_every: float = 1.0,
) -> RunSummary:
    """One run of a batch (the same call wherever it runs: a thread here or a cluster's
    worker).
    """
    world = scenario.world(spec.seed)
    ctrl = world.make_controller(spec.controller, **spec.params)
    run = world.simulate(
        ctrl,
        seed=spec.seed,
        duration=duration,
        noise=noise,
        controller_signals=any(k in ctrl.signal_names for k in keep),
    )
    kept = None
    if keep:
        step = max(1, int(round(keep_every / ctrl.sample_time)))
        idx = np.r_[np.arange(0, run.time.size - 1, step), run.time.size - 1]
        kept = {"t": run.time[idx].copy()}
        for name in keep:
            if name == "distance":  # the envelope: the largest distance in each window, so
                # the dither's own oscillation is not aliased by the coarse sampling
                kept[name] = np.maximum.reduceat(run.distance, idx)
            else:
                kept[name] = run[name][idx].copy()
    return RunSummary(
        spec,
        run.metrics,
        kept,
        world.start_distance(),
        world.straight_line_bound(),
        scenario.name if scenario.family else None,
    )


METRIC_FIELDS = (
    "time_to_source_s",
    "final_distance_m",
    "stop_time_s",
    "residual_oscillation_m",
    "path_length_m",
)


@dataclass(frozen=True)
class Stat:
    """Median and interquartile range of a metric over the runs where it exists."""

    median: float | None
    q1: float | None
    q3: float | None
    count: int


def summarise(runs: Sequence[RunSummary]) -> dict[str, dict[str, Any]]:
    """Per controller (and parameter set): reach rate, stop rate, median and IQR of each metric."""
    groups: dict[str, list[RunSummary]] = {}
    for r in runs:
        groups.setdefault(r.name, []).append(r)
    out = {}
    for name, rs in groups.items():
        row: dict[str, Any] = {
            "runs": len(rs),
            "reach_rate": float(np.mean([r.metrics.reached for r in rs])),
            "stop_rate": float(np.mean([r.metrics.stopped for r in rs])),
        }
        for m in METRIC_FIELDS:
            vals = np.array(
                [getattr(r.metrics, m) for r in rs if getattr(r.metrics, m) is not None],
                dtype=float,
            )
            vals = vals[np.isfinite(vals)]
            if vals.size:
                q1, med, q3 = np.percentile(vals, [25, 50, 75])
                row[m] = Stat(float(med), float(q1), float(q3), int(vals.size))
            else:
                row[m] = Stat(None, None, None, 0)
        out[name] = row
    return out
