"""Lagging sensors, measured: each world against its twin with an instant sensor, how well a
design that estimates its sensor's delay finds it, and where the time near the source goes.

The twin of a world is the same draw (field, robot, start, noise) with the sensor's lag taken
away: no delay, no period of its own, no response; its quantisation and range stay. So a time
ratio between the two is the lag's cost on the very same worlds, not on two samples of a family.
The twin that keeps the sensor's own period (``keep_clock``) splits that cost in two: the slow
clock's, and the delay's and response's.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..scenarios.scenario import Scenario, parse_scenario
from .records import RunSpec, RunSummary, run_one

LAG_KEYS = ("delay", "sample_time", "time_constant", "rise_time_constant", "decay_time_constant")


def without_lag(world: Scenario, *, keep_clock: bool = False) -> Scenario:
    """``world`` with an instant sensor (see the module's docstring); ``keep_clock``: one still
    read at the sensor's own period.
    """
    drop = [k for k in LAG_KEYS if not (keep_clock and k == "sample_time")]
    data = world.model_dump(mode="json", exclude_none=True)
    sensor = {k: v for k, v in data.get("sensor", {}).items() if k not in drop}
    data["sensor"] = sensor
    data.pop("vary", None)
    return parse_scenario(data)


def run_twins(
    family: Scenario,
    design: str,
    seeds: Sequence[int],
    params: dict[str, Any] | None = None,
    *,
    ideal: bool = False,
    keep_clock: bool = False,
    keep: Sequence[str] = (),
    keep_every: float = 1.0,
    workers: int | None = None,
) -> list[RunSummary]:
    """``design`` on each seed's world of ``family`` (``ideal``: on its twin without lag, read at
    the sensor's own period with ``keep_clock``), as a batch runs it, on threads, keeping the
    signals ``keep`` every ``keep_every`` s.
    """
    spec = dict(params or {})

    def world_of(seed: int) -> Scenario:
        world = family.world(seed)
        return without_lag(world, keep_clock=keep_clock) if ideal else world

    def one(seed: int) -> RunSummary:
        return run_one(
            world_of(seed), RunSpec(design, seed, spec), keep=keep, keep_every=keep_every
        )

    # compiled once, before the threads
    run_one(world_of(seeds[0]), RunSpec(design, seeds[0], spec), duration=1.0)
    with ThreadPoolExecutor(max_workers=workers) as pool:
        return list(pool.map(one, seeds))


@dataclass(frozen=True)
class DelayErrors:
    """How far a design's delay estimate is from the sensor's delay, over a family's worlds."""

    runs: int
    median_s: float
    p90_s: float
    worst_s: float


def delay_errors(family: Scenario, runs: Sequence[RunSummary], sample_time: float) -> DelayErrors:
    """The error of the ``sensor_delay`` signal at each run's end (kept by ``run_twins(...,
    keep=["sensor_delay"])``) against its world's true delay.
    """
    errors = []
    for r in runs:
        if r.signals is None or "sensor_delay" not in r.signals:
            raise ValueError("delay_errors needs runs that kept the sensor_delay signal")
        estimate = float(r.signals["sensor_delay"][-1])
        true = family.world(r.spec.seed).sensor.build().delay_time(sample_time)
        errors.append(abs(estimate - true))
    e = np.asarray(errors)
    if not e.size or not np.all(np.isfinite(e)):
        return DelayErrors(len(errors), math.nan, math.nan, math.nan)
    return DelayErrors(
        len(errors), float(np.median(e)), float(np.percentile(e, 90)), float(e.max())
    )


@dataclass(frozen=True)
class Endgame:
    """Where the time goes between first coming near the source and reaching it, over the runs
    that did both: the median and the mean of that time, and the mean seconds spent in each of
    the design's modes (which add up to the mean); and the median time it took to come near.
    """

    runs: int
    median_s: float
    mean_s: float
    mean_by_mode: dict[str, float]
    near_median_s: float


def endgame(runs: Sequence[RunSummary], near: float, modes: Mapping[float, str]) -> Endgame:
    """The ``Endgame`` of ``runs``, which kept the ``distance`` and ``mode`` signals
    (``run_batch(..., keep=["distance", "mode"])``): from the first kept sample within ``near``
    of the source to the run's time to source. ``modes`` names the mode signal's values.
    """
    spans: list[float] = []
    arrivals: list[float] = []
    totals = dict.fromkeys(modes.values(), 0.0)
    for r in runs:
        if r.signals is None or not {"distance", "mode"} <= r.signals.keys():
            raise ValueError("endgame needs runs that kept the distance and mode signals")
        t_src = r.metrics.time_to_source_s
        t, d, mode = r.signals["t"], r.signals["distance"], r.signals["mode"]
        inside = np.flatnonzero(d < near)
        if t_src is None or not inside.size or t.size < 2:
            continue
        t_near = min(float(t[inside[0]]), t_src)
        spans.append(t_src - t_near)
        arrivals.append(t_near - float(t[0]))
        # each kept sample's mode holds until the next sample
        held = np.clip(t[1:], t_near, t_src) - np.clip(t[:-1], t_near, t_src)
        for value, name in modes.items():
            totals[name] += float(held[mode[:-1] == value].sum())
    n = len(spans)
    return Endgame(
        n,
        float(np.median(spans)) if n else math.nan,
        float(np.mean(spans)) if n else math.nan,
        {name: total / n if n else math.nan for name, total in totals.items()},
        float(np.median(arrivals)) if n else math.nan,
    )
