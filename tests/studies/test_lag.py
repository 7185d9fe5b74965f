"""Lagging sensors, measured: a world's twin keeps everything but the lag; the twins run as a
batch runs them; the delay estimate's error is taken against each world's own delay; the time
near the source is split by mode, by hand on made-up runs and in sum on real ones.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from sourceseek.designs.robust import MODE_NAMES
from sourceseek.studies.batch import make_specs, run_batch
from sourceseek.studies.benchmark import load_suite
from sourceseek.studies.lag import delay_errors, endgame, run_twins, without_lag
from sourceseek.studies.records import RunSpec, run_one


def _lagging():
    return load_suite("rooms").families["lagging"]


def test_a_twin_keeps_the_world_and_takes_the_lag_away():
    family = _lagging()
    world = next(
        w for w in (family.world(s) for s in range(20)) if w.sensor.delay and w.sensor.sample_time
    )
    twin = without_lag(world)
    assert (twin.sensor.delay, twin.sensor.sample_time, twin.sensor.time_constant) == (0, None, 0.0)
    assert twin.sensor.quantisation == world.sensor.quantisation == 0.001
    assert twin.field == world.field and twin.robot == world.robot and twin.noise == world.noise
    assert twin.start_distance() == world.start_distance()
    assert not twin.family and twin.make_controller("robust").params.sensor_delay == 0.0
    clocked = without_lag(world, keep_clock=True)  # the slow clock kept, the rest taken away
    assert (clocked.sensor.delay, clocked.sensor.time_constant) == (0, 0.0)
    assert clocked.sensor.sample_time == world.sensor.sample_time
    assert clocked.field == world.field and clocked.robot == world.robot


def test_twins_run_as_a_batch_runs_them():
    family = _lagging()
    lagged = run_twins(family, "robust", [3, 4], workers=2)
    ideal = run_twins(family, "robust", [3, 4], ideal=True, workers=2)
    for r, seed in zip(lagged, (3, 4), strict=True):
        assert r.metrics == run_one(family, RunSpec("robust", seed)).metrics
    twin = without_lag(family.world(4))
    assert ideal[1].metrics == run_one(twin, RunSpec("robust", 4)).metrics
    assert ideal[1].bound_s == pytest.approx(lagged[1].bound_s)  # the same start
    # (world 2's sensor is read at 2 Hz)
    clocked = run_twins(family, "robust", [2], ideal=True, keep_clock=True)
    twin = without_lag(family.world(2), keep_clock=True)
    assert twin.sensor.sample_time == 0.5
    assert clocked[0].metrics == run_one(twin, RunSpec("robust", 2)).metrics
    assert clocked[0].metrics != run_one(without_lag(family.world(2)), RunSpec("robust", 2)).metrics


def test_the_delay_error_is_against_each_worlds_own_delay():
    family = _lagging()
    seeds = [s for s in range(30) if family.world(s).sensor.delay][:2]
    runs = run_twins(family, "robust", seeds, {"sensor_delay": "estimate"}, keep=["sensor_delay"])
    err = delay_errors(family, runs, 0.1)
    truths = [family.world(s).sensor.build().delay_time(0.1) for s in seeds]
    estimates = [float(r.signals["sensor_delay"][-1]) for r in runs]
    want = sorted(abs(e - t) for e, t in zip(estimates, truths, strict=True))
    assert err.runs == 2 and err.worst_s == pytest.approx(want[-1])
    assert err.median_s == pytest.approx(0.5 * (want[0] + want[1]))
    with pytest.raises(ValueError, match="sensor_delay"):
        delay_errors(family, run_twins(family, "robust", seeds[:1]), 0.1)
    assert math.isfinite(err.p90_s)


def _kept(run, t, distance, mode, time_to_source):
    signals = {"t": np.array(t, float), "distance": np.array(distance), "mode": np.array(mode)}
    metrics = replace(run.metrics, time_to_source_s=time_to_source)
    return replace(run, signals=signals, metrics=metrics)


def test_the_time_near_the_source_is_split_by_the_mode_each_sample_holds():
    run = run_one(_lagging().world(0), RunSpec("robust", 0), duration=1.0)
    t = [0.0, 1.0, 2.0, 3.0, 4.0, 5.0]
    # near (0.25 m) from t = 2; reached at 4.5: 2-3 following the gradient, 3-4 exploring,
    # 4-4.5 approaching the peak
    a = _kept(run, t, [1.0, 0.5, 0.2, 0.3, 0.1, 0.05], [0, 1, 1, 0, 2, 4], 4.5)
    b = _kept(run, t, [0.2, 0.2, 0.1, 0.1, 0.1, 0.1], [2, 2, 2, 2, 2, 2], 1.5)  # near from 0
    never = _kept(run, t, [1.0] * 6, [0] * 6, None)
    far = _kept(run, t, [1.0] * 6, [0] * 6, 4.0)  # (reached, but no sample was near)
    eg = endgame([a, b, never, far], 0.25, MODE_NAMES)
    assert eg.runs == 2
    assert (eg.median_s, eg.mean_s) == (pytest.approx(2.0), pytest.approx(2.0))
    assert eg.near_median_s == pytest.approx((2.0 + 0.0) / 2)  # near at 2 s and at once
    assert eg.mean_by_mode["gradient"] == pytest.approx(0.5)
    assert eg.mean_by_mode["explore"] == pytest.approx(0.5)
    assert eg.mean_by_mode["newton"] == pytest.approx((0.5 + 1.5) / 2)
    assert eg.mean_by_mode["final move"] == eg.mean_by_mode["boundary"] == 0.0
    assert math.isnan(endgame([never], 0.25, MODE_NAMES).median_s)
    assert math.isnan(endgame([never], 0.25, MODE_NAMES).near_median_s)
    with pytest.raises(ValueError, match="distance and mode"):
        endgame([run], 0.25, MODE_NAMES)


def test_on_real_runs_the_modes_add_up_to_the_time_near_the_source():
    family = load_suite("rooms").families["burger"]
    runs = run_batch(family, make_specs(["robust"], range(4)), keep=["distance", "mode"])
    eg = endgame(runs, 0.25, MODE_NAMES)
    assert eg.runs == 4 and eg.mean_s > 0.0
    assert sum(eg.mean_by_mode.values()) == pytest.approx(eg.mean_s)
