"""``robust`` with a sensor that lags: each reading fitted where and when it was taken.

The regressor's algebra against the fit's own shift matrix; the kept path's interpolation; on a
quadratic field a lagged fit's gradient is the field's (one that ignores the lag is off), and so
is the gradient of a fit of the readings with the response undone, whose footprint is the last
stretch of path alone and whose noise is one reading's; a sensor slower than the clock is
smoothed over a second, not over ten readings; the delay and response come from the scenario's
sensor; a transport age counts as delay; the delay estimate finds a delay, leaves an instant
sensor alone and holds still while stopped; a stop is watched against the settled reading, and
a moved light still re-arms it; loops near a peak go round no faster than the sensor answers; a
flat, noisy peak is circled with minutes of memory; bad settings name the key.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from sourceseek.designs.estimators.local_quadratic import (
    LQ_SIZE,
    LQ_THETA,
    LQ_WORK,
    N_LQ,
    lq_add_at,
    lq_move,
    shift_matrix,
    shift_regressor,
    solve,
)
from sourceseek.designs.estimators.sensor_path import (
    PATH_SIZE,
    RE_PHI,
    RESPONSE_SIZE,
    UN_KEPT,
    UN_PSI,
    UNDO_SIZE,
    path_at,
    path_push,
    response_reset,
    response_step,
    undo_reading,
    undo_reset,
    undo_step,
)
from sourceseek.designs.robust import S_EMA, S_PERIOD, SMOOTHING_TIME, Robust
from sourceseek.errors import ParameterError
from sourceseek.scenarios.scenario import load_scenario, parse_scenario
from sourceseek.studies.benchmark import load_suite
from sourceseek.world.sensors import respond, sense, sensor_work


def test_shifting_a_regressor_is_the_fits_shift_matrix():
    rng = np.random.default_rng(1)
    M = np.zeros((N_LQ, N_LQ))
    for _ in range(50):
        phi = rng.normal(size=N_LQ)
        dx, dy = rng.normal(size=2)
        shift_matrix(-dx, -dy, M)  # lq_move's: phi(d - delta) = M^T phi(d)
        want = M.T @ phi
        shift_regressor(phi, dx, dy)
        np.testing.assert_allclose(phi, want, rtol=1e-12, atol=1e-12)


def test_the_kept_path_is_interpolated_in_time():
    s = np.zeros(PATH_SIZE)
    for k in range(300):  # more than the ring holds: the oldest are overwritten
        path_push(s, 0, 0.1 * k, 2.0 * k, -float(k))
    assert path_at(s, 0, 29.9) == pytest.approx((598.0, -299.0))
    assert path_at(s, 0, 100.0) == (598.0, -299.0)  # after the newest: held
    x, y = path_at(s, 0, 25.05)
    assert x == pytest.approx(501.0) and y == pytest.approx(-250.5)
    assert path_at(s, 0, 0.0) == path_at(s, 0, 300 * 0.1 - 25.6)  # before the oldest: held


def _quadratic(x, y):
    """A quadratic field and its parameters about ``(x, y)``: value, gradient, Hessian."""
    hxx, hxy, hyy = -1.0, 0.3, -1.6
    gx0, gy0 = 0.4, -0.2  # the gradient at the origin
    f = 1.0 + gx0 * x + gy0 * y + 0.5 * (hxx * x * x + 2 * hxy * x * y + hyy * y * y)
    return np.array([f, gx0 + hxx * x + hxy * y, gy0 + hxy * x + hyy * y, hxx, hxy, hyy])


def _lagged_fit(delay, rise, decay, modelled=True, undone=False):
    """Fit readings of a sensor ``delay`` samples late through a (rise, decay) response along a
    Lissajous path, as robust does (no forgetting, no prior; ``undone``: with the response
    undone, as its nearest fit takes them); the fit's parameters about the path's end, and the
    truth there.
    """
    dt, n = 0.1, 600
    t = dt * np.arange(n)
    px = 0.6 * np.cos(0.7 * t) + 0.01 * t
    py = 0.4 * np.sin(0.9 * t)
    sensor = sensor_work(delay)
    s = np.zeros(LQ_SIZE + PATH_SIZE + RESPONSE_SIZE + 2 * N_LQ + UNDO_SIZE)
    o_path, o_resp = LQ_SIZE, LQ_SIZE + PATH_SIZE
    truth = o_resp + RESPONSE_SIZE  # a fit-shaped slice whose "solution" is the truth
    o_undo = truth + 2 * N_LQ
    undo_reset(s, o_undo)
    work = np.zeros(LQ_WORK)
    for k in range(n):
        u = _quadratic(px[k], py[k])[0]
        z = respond(sensor, u, dt, rise, decay)
        y = sense(z, 0.0, 0.0, -np.inf, np.inf, sensor, k)
        if k == 0:
            path_push(s, o_path, t[k], px[k], py[k])
            response_reset(s, o_resp, px[k], py[k], px[k], py[k])
        else:
            dx, dy = px[k] - px[k - 1], py[k] - py[k - 1]
            lq_move(s, 0, dx, dy, 1.0, work)
            path_push(s, o_path, t[k], px[k], py[k])
            qx, qy = path_at(s, o_path, t[k] - delay * dt)
            s[truth : truth + N_LQ] = _quadratic(px[k], py[k])
            kept = response_step(
                s,
                o_resp,
                qx,
                qy,
                px[k],
                py[k],
                dx,
                dy,
                dt,
                rise,
                decay,
                s,
                truth - LQ_THETA,
                True,
            )
            undo_step(s, o_undo, kept, dx, dy)
        if y == y:
            phi = s[o_resp + RE_PHI : o_resp + RE_PHI + N_LQ] if modelled else np.eye(N_LQ)[0]
            if undone:
                y = undo_reading(s, o_undo, y, phi.copy())
                phi = s[o_undo + UN_PSI : o_undo + UN_PSI + N_LQ]
            lq_add_at(s, 0, y, phi.copy())
    assert solve(s, 0, 0.0, work)
    return s[LQ_THETA : LQ_THETA + N_LQ].copy(), _quadratic(px[-1], py[-1])


@pytest.mark.parametrize(
    ("delay", "rise", "decay"), [(0, 0.0, 0.0), (5, 0.0, 0.0), (0, 1.0, 1.0), (3, 0.8, 3.0)]
)
def test_a_lagged_reading_fitted_where_it_was_taken_gives_the_field_exactly(delay, rise, decay):
    fit, truth = _lagged_fit(delay, rise, decay)
    np.testing.assert_allclose(fit, truth, rtol=0, atol=1e-7)
    undone, _ = _lagged_fit(delay, rise, decay, undone=True)  # the nearest fit's readings
    np.testing.assert_allclose(undone, truth, rtol=0, atol=1e-6)
    if delay or rise:  # paired with the place it arrived at, the same readings misfit
        blind, _ = _lagged_fit(delay, rise, decay, modelled=False)
        assert np.max(np.abs(blind[1:3] - truth[1:3])) > 0.05


def test_a_reading_with_its_response_undone_is_the_field_along_the_last_stretch_alone():
    # a straight pass at 0.22 m/s under a light hung 0.2 m up, read at 2 Hz through a 1.5 s
    # response: each reading is a mean over a metre of path, and misses the crown by half its
    # height; what the sensor took in since the last reading is (1 - k) times a mean of the
    # field over that last 0.11 m alone, so between the field's values at its ends
    dt, tau = 0.5, 1.5
    x = -1.0 + 0.22 * dt * np.arange(19)
    field = 0.2 / (x * x + 0.04) ** 1.5
    sensor = sensor_work(0)
    s = np.zeros(RESPONSE_SIZE + UNDO_SIZE)
    undo_reset(s, RESPONSE_SIZE)
    k_step = math.exp(-dt / tau)
    worst_raw = 0.0
    for k in range(len(x)):
        y = sense(respond(sensor, field[k], dt, tau, tau), 0.0, 0.0, -np.inf, np.inf, sensor, k)
        if k == 0:
            response_reset(s, 0, x[0], 0.0, x[0], 0.0)
        else:
            kept = response_step(
                s, 0, x[k], 0.0, x[k], 0.0, x[k] - x[k - 1], 0.0, dt, tau, tau, s, 0, False
            )
            assert kept == pytest.approx(k_step, rel=1e-12)
            undo_step(s, RESPONSE_SIZE, kept, x[k] - x[k - 1], 0.0)
            assert s[RESPONSE_SIZE + UN_KEPT] == pytest.approx(k_step, rel=1e-12)
        u = undo_reading(s, RESPONSE_SIZE, y, s[RE_PHI : RE_PHI + N_LQ].copy())
        if k == 0:
            assert u == y  # the first reading is taken as it is
            continue
        mean = u * math.sqrt(1.0 + k_step**2) / (1.0 - k_step)
        lo, hi = sorted((field[k - 1], field[k]))
        assert lo - 1e-9 <= mean <= hi + 1e-9
        worst_raw = max(worst_raw, abs(y - field[k]))
    assert worst_raw > 0.5 * field.max()


def test_undoing_the_response_leaves_one_readings_noise():
    # white noise of std 1 through no field: the increments, scaled by 1 / sqrt(1 + k^2), have
    # std 1 too, so the nearest fit's residual is comparable with the others'
    rng = np.random.default_rng(3)
    s = np.zeros(UNDO_SIZE)
    undo_reset(s, 0)
    phi = np.eye(N_LQ)[0]
    out = []
    for n in rng.normal(size=20000):
        undo_step(s, 0, 0.9, 0.0, 0.0)
        out.append(undo_reading(s, 0, n, phi))
    assert np.std(out[1:]) == pytest.approx(1.0, rel=0.03)
    undo_step(s, 0, 0.0, 0.0, 0.0)  # no response: the reading itself
    assert undo_reading(s, 0, 2.5, phi) == 2.5


def test_a_sensor_slower_than_the_clock_is_smoothed_over_a_second_not_ten_readings():
    # a 2 Hz sensor read by a 10 Hz controller: the smoothed reading's gain per reading is
    # period / SMOOTHING_TIME = 0.5, so two readings after a unit step it is 1 - 0.5^2 = 0.75
    # (at the controller's period, 0.1 a reading, it would be 0.19)
    r = Robust(sample_time=0.1, sensor_delay=0.0)
    k = 0
    for level in [0.0] * 60 + [1.0] * 2:
        for _ in range(4):
            r.step(0.1 * k, math.nan, 0.0)
            k += 1
        r.step(0.1 * k, level, 0.0)
        k += 1
    assert r.s[S_PERIOD] == pytest.approx(0.5, rel=1e-2)
    alpha = 0.5 / SMOOTHING_TIME
    assert r.s[S_EMA] == pytest.approx(1.0 - (1.0 - alpha) ** 2, abs=0.01)


def _bowl(**sensor):
    return parse_scenario(
        {
            "name": "bowl",
            "duration": 40.0,
            "clock": "sampled",
            "field": {"type": "quadratic", "center": [0.0, 0.0], "curvature": [0.5, 0.5]},
            "robot": {"type": "unicycle", "start": [1.5, 0.0], "heading": 1.0},
            "sensor": sensor,
            "controllers": {"robust": {"sample_time": 0.1, "max_speed": 0.2}},
        }
    )


def test_the_sensor_supplies_delay_and_response_unless_the_setting_gives_them():
    p = _bowl(delay=2, sample_time=0.2, rise_time_constant=1.5, decay_time_constant=6.0)
    params = p.make_controller("robust").params
    assert params.sensor_delay == pytest.approx(0.4)  # 2 of its 0.2 s samples
    assert (params.sensor_rise_time, params.sensor_decay_time) == (1.5, 6.0)
    assert p.make_controller("robust", sensor_delay=0.1).params.sensor_delay == 0.1
    assert Robust().params.sensor_delay is None  # no sensor known: estimated


def test_a_transport_age_counts_as_the_sensors_delay():
    rng = np.random.default_rng(4)
    readings = 1.0 + 0.01 * rng.normal(size=400)
    told = Robust(sample_time=0.1, sensor_delay=0.3)
    aged = Robust(sample_time=0.1, sensor_delay=0.0)
    for k, y in enumerate(readings):
        a = told.step(0.1 * k, y + 0.002 * k, 0.02 * k)
        b = aged.step(0.1 * k, y + 0.002 * k, 0.02 * k, age=0.3)
        assert (a.v, a.omega) == (b.v, b.omega)
    c = Robust(sample_time=0.1, sensor_delay=0.0)
    assert c.step(0.0, 1.0, 0.0, age=math.nan) is not None  # a bad age is no age


def _light(**sensor):
    return parse_scenario(
        {
            "name": "lamp",
            "duration": 120.0,
            "clock": "sampled",
            "plant_step": 0.001,
            "field": {"type": "light", "center": [0.0, 0.0], "height": 0.5, "intensity": 1.0},
            "robot": {
                "type": "differential",
                "preset": "burger",
                "start": [1.2, 0.4],
                "sensor_offset": 0.05,
            },
            "noise": {"std": 0.005},
            "sensor": sensor,
            "controllers": {"robust": {"sample_time": 0.1, "sensor_delay": "estimate"}},
        }
    )


@pytest.mark.parametrize("seed", range(2))
def test_the_delay_estimate_finds_a_delay_and_leaves_an_instant_sensor_alone(seed):
    lagged = _light(delay=8)
    run = lagged.simulate(lagged.make_controller("robust"), seed=seed)
    assert abs(run.signals["sensor_delay"][-1] - 0.8) < 0.15
    assert run.metrics.reached
    instant = _light()
    run = instant.simulate(instant.make_controller("robust"), seed=seed)
    assert run.signals["sensor_delay"][-1] < 0.15
    assert run.metrics.reached


def test_a_stopped_robot_keeps_the_delay_it_estimated_while_moving():
    # a rooms/lagging world whose sensor is not late: stopped at the light for two and a half
    # minutes, its hypotheses' fits (every one placing a still sensor's reading at the same
    # place) drifted apart on the memory of the way in, and the estimate jumped to 2 s
    world = load_suite("rooms").families["lagging"].world(234)
    assert world.sensor.delay == 0
    run = world.simulate(world.make_controller("robust", sensor_delay="estimate"), seed=234)
    stopped = run.signals["stopped"] > 0
    assert run.metrics.stopped and stopped.sum() > 1000
    assert np.all(run.signals["sensor_delay"][stopped] == run.signals["sensor_delay"][-1])
    assert run.signals["sensor_delay"][-1] < 0.15


def test_a_slow_sensor_still_settling_does_not_re_arm_a_stop():
    world = _light(time_constant=1.5)
    run = world.simulate(world.make_controller("robust", sensor_delay=0.0), seed=1)
    s = run.signals
    assert run.metrics.stopped and run.metrics.reached
    assert s["rearms"][-1] == 0


def test_a_settled_stop_is_watched_against_its_own_reading():
    # a rooms/lagging world (a 1.17 s response) whose stop, 6 mm from the light, was re-armed
    # after a minute: the fit's level at the stop was 0.002 above the settled reading, and the
    # watch compared the reading with that level, not with itself
    world = load_suite("rooms").families["lagging"].world(101)
    run = world.simulate(world.make_controller("robust"), seed=101)
    assert run.metrics.stopped and run.metrics.final_distance_m < 0.02
    assert run.signals["rearms"][-1] == 0


@pytest.mark.parametrize("seed", [70, 164, 173])
def test_a_stop_still_settling_is_watched_against_a_prediction_as_good_as_the_fit(seed):
    # rooms/lagging worlds whose stop, within 5 mm of the light, re-armed before the sensor had
    # settled: the fit's prediction of the readings still on their way was off by its misfit
    # (the residual beyond the noise), more than the level's standard error allowed
    world = load_suite("rooms").families["lagging"].world(seed)
    run = world.simulate(world.make_controller("robust"), seed=seed)
    assert run.metrics.stopped and run.metrics.final_distance_m < 0.04  # (the stop radius)
    assert run.signals["rearms"][-1] == 0


@pytest.mark.parametrize("time_constant", [1.0, 2.0])
def test_a_slow_sensor_re_arms_once_for_each_move_of_the_light(time_constant):
    # (the watch's level is the settled reading: a move after that is still a departure from it)
    data = load_scenario("tb3-moving-light").model_dump(mode="json", exclude_none=True)
    data["sensor"]["time_constant"] = time_constant
    world = parse_scenario(data)
    run = world.simulate(world.make_controller("robust"), seed=0)
    assert run.signals["rearms"][-1] == 3  # moved at 120, 240 and 360 s
    assert run.metrics.stopped and run.metrics.final_distance_m < 0.05


@pytest.mark.parametrize("seed", [133, 184])
def test_a_stop_waits_for_the_readings_a_slow_sensor_still_owes(seed):
    # plumes/lagging worlds (a response of 1.9 s and 1.45 s) whose stop, confirmed over five
    # samples, was 0.13 and 0.32 m from the source: the readings that contradicted it were
    # still on their way through the response
    world = load_suite("plumes").families["lagging"].world(seed)
    run = world.simulate(world.make_controller("robust"), seed=seed)
    assert run.metrics.stopped
    assert run.metrics.final_distance_m < 0.05


def test_near_a_peak_a_slow_sensors_exploration_loops_turn_no_faster_than_it_answers():
    # a gas/mox world (rise 3.8 s): loops on the orbit radius at explore speed turn at 1.8
    # rad/s, a period of 3.6 s, which the response smooths to a quarter: near the leak the
    # robot learnt nothing, and it ended the run 5.6 m away
    world = load_suite("gas").families["mox"].world(21)
    run = world.simulate(world.make_controller("robust"), seed=21)
    rise = world.sensor.rise_time_constant
    near = (run["mode"] == 0) & (run["hess_max"] < 0.0)
    assert near.sum() > 100
    assert np.abs(run["omega"][near]).max() <= 1.0 / rise + 1e-9
    assert run.metrics.reached


@pytest.mark.parametrize("seed", [169, 68])
def test_circling_a_flat_noisy_peak_the_fit_keeps_minutes_of_readings(seed):
    # plumes/lagging worlds, plumes about 1 m wide read with 2 % noise (at 10 and 2 Hz): with
    # two minutes of memory the estimate wandered by more than the orbit leaves to spare, and
    # the robot left the 0.1 m radius again and again
    world = load_suite("plumes").families["lagging"].world(seed)
    run = world.simulate(world.make_controller("robust"), seed=seed)
    assert run.metrics.reached


@pytest.mark.parametrize(
    ("params", "name"),
    [
        ({"sensor_delay": -0.1}, "sensor_delay"),
        ({"sensor_delay": "soon"}, "sensor_delay"),
        ({"sensor_delay": 30.0}, "sensor_delay"),  # longer than the path it keeps at 10 Hz
        ({"sensor_rise_time": math.nan}, "sensor_rise_time"),
        ({"max_sensor_delay": 0.0}, "max_sensor_delay"),
    ],
)
def test_bad_sensor_settings_name_the_parameter(params, name):
    with pytest.raises(ParameterError, match=name):
        Robust(sample_time=0.1, **params)
