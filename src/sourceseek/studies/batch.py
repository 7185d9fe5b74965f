"""Batches of runs: seeds x controllers x parameter sets, on every core, in bounded memory.

Each run is the same :func:`sourceseek.sim.simulation.simulate` call a single run makes (so a
batch run and a single run with the same seed give the same metrics), executed on a thread pool: the
compiled loop releases the GIL, so the threads really share the cores. A run's full-rate signals
live only while its metrics are computed; what is kept is the metrics and, on request, a few signals
decimated to a coarse time step, so thousands of runs never hold thousands of 1 kHz series.
"""

from __future__ import annotations

import os
import typing
from collections import deque
from collections.abc import Callable, Iterable, Iterator, Sequence
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..errors import ParameterError
from ..scenarios.scenario import Scenario
from ..sim.metrics import METRIC_FIELDS
from ..world.sensors import MeasurementNoise
from .records import RunSpec, RunSummary, run_one

# What a batch keeps of a run when it returns its summaries (spec, metrics and a summary's
# fields: measured with tracemalloc over 400 runs of tb3-light), and the most it keeps; a batch
# that streams its summaries (``on_run``) keeps nothing per run and takes up to MAX_RUNS.
BYTES_PER_RUN = 700
MAX_KEPT_RUNS = 10**6
MAX_RUNS = 10**8
IN_FLIGHT = 4  # runs submitted ahead per thread: enough to keep the threads busy, no more


def check_batch_size(n: int, kept: bool = True) -> None:
    """Refuse a batch of ``n`` runs before anything is allocated, saying what it would need."""
    limit = MAX_KEPT_RUNS if kept else MAX_RUNS
    if n > limit:
        why = (
            f"this one would hold about {n * BYTES_PER_RUN / 2**30:.3g} GiB of per-run results"
            if kept
            else "split it over several commands"
        )
        raise ParameterError(
            "batch",
            "runs",
            n,
            f"at most {limit:.0e} runs in one batch{' that keeps every run' if kept else ''} "
            f"({why}; metrics only, with no figure and no per-run JSON, takes up to "
            f"{MAX_RUNS:.0e})",
        )


@dataclass(frozen=True)
class Specs(Sequence[RunSpec]):
    """Every combination of controller, parameter set and seed, controller-major, made on
    demand: a million runs are three small lists, not a million records.
    """

    controllers: tuple[str, ...]
    labels: tuple[str, ...]
    param_sets: tuple[dict[str, Any], ...]
    seeds: range | tuple[int, ...]

    def __len__(self) -> int:
        return len(self.controllers) * len(self.labels) * len(self.seeds)

    def _at(self, i: int) -> RunSpec:
        n_seeds, n_sets = len(self.seeds), len(self.labels)
        c, rest = divmod(i, n_sets * n_seeds)
        k, j = divmod(rest, n_seeds)
        return RunSpec(self.controllers[c], self.seeds[j], dict(self.param_sets[k]), self.labels[k])

    @typing.overload
    def __getitem__(self, i: int) -> RunSpec: ...
    @typing.overload
    def __getitem__(self, i: slice) -> list[RunSpec]: ...
    def __getitem__(self, i: int | slice) -> RunSpec | list[RunSpec]:
        if isinstance(i, slice):
            return [self._at(j) for j in range(*i.indices(len(self)))]
        if not -len(self) <= i < len(self):
            raise IndexError(i)
        return self._at(i % len(self))

    def __iter__(self) -> Iterator[RunSpec]:
        return (self._at(i) for i in range(len(self)))

    def settings(self) -> list[tuple[str, dict[str, Any]]]:
        """Each controller with each parameter set once (what validation needs to see)."""
        return [(c, dict(p)) for c in self.controllers for p in self.param_sets]


def make_specs(
    controllers: Sequence[str],
    seeds: Iterable[int],
    param_sets: dict[str, dict[str, Any]] | None = None,
    *,
    kept: bool = True,
) -> Specs:
    """Every combination of controller, parameter set and seed, controller-major; refused up
    front when the batch would be too large (``kept``: its summaries are returned and held).
    """
    sets = param_sets or {"": {}}
    seeds = seeds if isinstance(seeds, range) else tuple(seeds)
    specs = Specs(tuple(controllers), tuple(sets), tuple(sets.values()), seeds)
    check_batch_size(len(specs), kept)
    return specs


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
    on_run: Callable[[RunSummary], None] | None = None,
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
    on_run
        Called with each summary, in the order of ``specs``, as the batch goes; the batch then
        keeps none and returns ``[]``, so its memory does not grow with its number of runs.
    """
    if not specs:
        raise ParameterError("run_batch", "specs", specs, "at least one run")
    if not keep_every > 0:
        raise ParameterError("run_batch", "keep_every", keep_every, "a number > 0 (s)")
    # validate every parameter set up front, and compile each design once before the threads
    settings = (
        specs.settings() if isinstance(specs, Specs) else [(s.controller, s.params) for s in specs]
    )
    for controller, params in settings:
        scenario.make_controller(controller, **params)
    if scheduler is not None:
        from .cluster import run_on_cluster

        check_batch_size(len(specs), kept=True)  # a cluster's results come back together
        res = run_on_cluster(
            scheduler, scenario, specs, noise, duration, tuple(keep), keep_every, progress
        )
        if on_run is None:
            return res
        for r in res:
            on_run(r)
        return []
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
    results = (one(s) for s in specs) if n == 1 else _in_order(one, specs, n)
    if on_run is None:
        return list(results)
    for r in results:
        on_run(r)
    return []


def _in_order(
    one: Callable[[RunSpec], RunSummary], specs: Iterable[RunSpec], threads: int
) -> Iterator[RunSummary]:
    """``one(spec)`` for every spec on ``threads`` threads, in order, with a bounded number
    submitted ahead (``Executor.map`` would submit every run at once).
    """
    with ThreadPoolExecutor(max_workers=threads) as pool:
        pending: deque = deque()
        for spec in specs:
            pending.append(pool.submit(one, spec))
            if len(pending) >= IN_FLIGHT * threads:
                yield pending.popleft().result()
        while pending:
            yield pending.popleft().result()


@dataclass(frozen=True)
class Stat:
    """Median and interquartile range of a metric over the runs where it exists."""

    median: float | None
    q1: float | None
    q3: float | None
    count: int


class Tally:
    """Per controller (and parameter set), the statistics of a stream of runs in bounded
    memory: counts, and each metric's values, exact up to ``capacity`` runs and beyond that a
    uniform sample of ``capacity`` of them (reservoir sampling), so a median from 10^6 runs is
    within a fraction of a percent of rank of the exact one.
    """

    def __init__(self, capacity: int = 100_000) -> None:
        self.capacity = capacity
        self._groups: dict[str, dict[str, Any]] = {}
        self._rng = np.random.default_rng(0)

    def add(self, run: RunSummary) -> None:
        g = self._groups.setdefault(
            run.name,
            {
                "runs": 0,
                "reached": 0,
                "stopped": 0,
                "collided": 0,
                "collisions": 0,
                "values": {m: [] for m in METRIC_FIELDS},
                "seen": dict.fromkeys(METRIC_FIELDS, 0),
            },
        )
        g["runs"] += 1
        g["reached"] += bool(run.metrics.reached)
        g["stopped"] += bool(run.metrics.stopped)
        g["collided"] += run.metrics.collisions > 0
        g["collisions"] += run.metrics.collisions
        for m in METRIC_FIELDS:
            v = getattr(run.metrics, m)
            if v is None or not np.isfinite(v):
                continue
            g["seen"][m] += 1
            vals = g["values"][m]
            if len(vals) < self.capacity:
                vals.append(float(v))
            else:  # Algorithm R: keep the new value with probability capacity / seen
                j = int(self._rng.integers(g["seen"][m]))
                if j < self.capacity:
                    vals[j] = float(v)

    def rows(self) -> dict[str, dict[str, Any]]:
        """Per group: runs, reach and stop rates, median and IQR (and count) of each metric."""
        out = {}
        for name, g in self._groups.items():
            row: dict[str, Any] = {
                "runs": g["runs"],
                "reach_rate": g["reached"] / g["runs"],
                "stop_rate": g["stopped"] / g["runs"],
                "collision_rate": g["collided"] / g["runs"],
                "collisions_per_run": g["collisions"] / g["runs"],
            }
            for m in METRIC_FIELDS:
                vals = np.asarray(g["values"][m], dtype=float)
                if vals.size:
                    q1, med, q3 = np.percentile(vals, [25, 50, 75])
                    row[m] = Stat(float(med), float(q1), float(q3), int(g["seen"][m]))
                else:
                    row[m] = Stat(None, None, None, 0)
            out[name] = row
        return out


def summarise(runs: Iterable[RunSummary]) -> dict[str, dict[str, Any]]:
    """Per controller (and parameter set): reach rate, stop rate, median and IQR of each metric."""
    tally = Tally()
    for r in runs:
        tally.add(r)
    return tally.rows()
