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
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..errors import ParameterError
from ..scenarios.scenario import Scenario
from ..sim.metrics import METRIC_FIELDS
from ..world.sensors import MeasurementNoise
from .records import RunSpec, RunSummary, run_one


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
    first_seed: dict[str, int] = {}
    for s in specs:
        first_seed.setdefault(s.controller, s.seed)
    for name, seed in first_seed.items():
        # a run just long enough to compile (a delayed sensor needs its delay's samples)
        world = scenario.world(seed) if scenario.family else scenario
        warm = world.make_controller(name)
        warm_up = warm.sample_time * (1 + world.sensor.delay)
        world.simulate(warm, seed=seed, duration=warm_up, noise=noise)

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
