"""The robust design and its estimator: exact fits, defaults from the robot, scale-free
decisions, no stop without evidence, re-arming (hostile readings: test_hostile.py).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from sourceseek import QuadraticField, Unicycle, simulate
from sourceseek.designs import GekfEsc, Robust
from sourceseek.designs.estimators import local_quadratic as lq
from sourceseek.designs.robust import MODE_GRADIENT, MODE_RETURN
from sourceseek.scenarios.scenario import load_scenario, parse_scenario
from sourceseek.studies.benchmark import load_suite
from sourceseek.world.fields import LightField


def test_shift_matrix_inverse_and_reexpansion():
    m, minv = np.zeros((6, 6)), np.zeros((6, 6))
    lq.shift_matrix(0.3, -0.2, m)
    lq.shift_matrix(-0.3, 0.2, minv)
    np.testing.assert_allclose(m @ minv, np.eye(6), atol=1e-15)

    # theta about p of f = 1 + 2x - y + x^2/2 ... re-expanded about p + (0.3, -0.2)
    def f(x, y):
        return 1 + 2 * x - y + 0.5 * 1.0 * x * x + 0.7 * x * y - 0.5 * 2.0 * y * y

    th0 = np.array([f(0, 0), 2.0, -1.0, 1.0, 0.7, -2.0])
    th1 = m @ th0
    x, y = 0.3, -0.2
    assert th1[0] == pytest.approx(f(x, y))
    assert th1[1] == pytest.approx(2 + x + 0.7 * y)
    assert th1[2] == pytest.approx(-1 + 0.7 * x - 2 * y)


def test_local_quadratic_recovers_a_quadratic_exactly():
    s, work = np.zeros(lq.LQ_SIZE), np.zeros(72)

    def f(x, y):
        return 10 - 0.5 * (1.0 * (x - 1) ** 2 + 3 * (y + 0.5) ** 2) + 0.3 * x * y

    p, th, rng = np.zeros(2), 0.0, np.random.default_rng(0)
    for k in range(300):
        th += 0.3
        d = 0.02 * np.array([math.cos(th), math.sin(th)]) + 0.01 * rng.standard_normal(2)
        if k:
            lq.lq_move(s, 0, d[0], d[1], 0.99, work)
        p = p + d
        lq.lq_add(s, 0, f(*p))
    assert lq.solve(s, 0, 1e-6, work)
    est = s[lq.LQ_THETA : lq.LQ_THETA + 6]
    x, y = p
    np.testing.assert_allclose(
        est,
        [f(x, y), -(x - 1) + 0.3 * y, -3 * (y + 0.5) + 0.3 * x, -1.0, 0.3, -3.0],
        rtol=0,
        atol=5e-3,
    )
    assert lq.residual_variance(s, 0) < 1e-8


def test_defaults_come_from_the_robot():
    sc = load_scenario("tb3-light")
    data = sc.model_dump(mode="json", exclude_none=True)
    data["robot"]["preset"] = "waffle_pi"
    data["controllers"] = {"robust": {"sample_time": 0.1}}
    ctrl = parse_scenario(data).make_controller("robust")
    p = ctrl.params
    assert (p.max_speed, p.max_turn_rate, p.wheel_separation) == (0.26, 1.82, 0.287)
    assert (p.command_quantisation, p.sensor_offset) == (0.01, 0.05)
    # given explicitly, the section wins
    data["controllers"] = {"robust": {"sample_time": 0.1, "max_speed": 0.1}}
    assert parse_scenario(data).make_controller("robust").params.max_speed == 0.1
    # an ideal unicycle: one speed sets the scale, the turn rate follows from it
    r = Robust(max_speed=0.4).params.resolved()
    assert r["max_turn_rate"] == pytest.approx(0.4 / 0.08) and r["wheel_separation"] == 0.0
    assert r["weave_frequency"] <= math.pi / (4 * 0.1) + 1e-12


def _light_run(scale: float, offset: float, std: float, seed: int = 3):
    field = LightField(0.15, (0.6, 0.4), 0.4, 0.05)
    from sourceseek.world.fields import ScaledField
    from sourceseek.world.robots import DifferentialDrive
    from sourceseek.world.sensors import MeasurementNoise

    return simulate(
        Robust(
            sample_time=0.1,
            max_speed=0.22,
            max_turn_rate=2.84,
            wheel_separation=0.16,
            command_quantisation=0.01,
        ),
        ScaledField(field, scale, offset),
        DifferentialDrive((1.3, 0.85), 0.0, preset="burger"),
        90.0,
        clock="sampled",
        noise=MeasurementNoise(std),
        seed=seed,
    )


def test_scale_free_in_the_reading():
    base = _light_run(1.0, 0.0, 0.005)
    scaled = _light_run(100.0, 50.0, 0.5)  # reading and noise x100, offset 50: same decisions
    assert base.metrics.reached
    np.testing.assert_allclose(scaled["x"], base["x"], atol=1e-6)
    np.testing.assert_allclose(scaled["y"], base["y"], atol=1e-6)
    np.testing.assert_allclose(scaled["t_value"], base["t_value"], rtol=1e-6, atol=1e-9)


def test_never_stops_without_evidence_where_the_paper_design_stops_on_its_timer():
    flat = QuadraticField(1.0, (0.0, 0.0), (1e-9, 1e-9))  # no usable gradient anywhere
    from sourceseek.world.sensors import MeasurementNoise

    r = simulate(
        Robust(sample_time=0.1),
        flat,
        Unicycle((2.0, 0.0)),
        300.0,
        clock="sampled",
        noise=MeasurementNoise(0.01),
        seed=1,
    )
    assert not r.metrics.stopped and np.nanmax(r["stopped"]) == 0
    g = simulate(
        GekfEsc(
            sample_time=0.1,
            dither_frequency=4,
            objective_gain=4,
            turn_rate=0.6,
            initial_amplitude=0.1,
            adaptation_rate=0.03,
            stop_threshold=0.005,
            substeps=20,
            process_noise=0.005,
            measurement_noise=0.001,
        ),
        flat,
        Unicycle((2.0, 0.0)),
        300.0,
        clock="sampled",
        noise=MeasurementNoise(0.01),
        seed=1,
    )
    # its stop is a timer: not before a0 e^(-lambda t) < eps, ln(0.1 / 0.005) / 0.03 = 99.9 s
    # (noise in J holds a up for a while), wherever the robot is
    assert g.metrics.stopped and 99.8 < g.metrics.stop_time_s < 200


def test_reaches_and_stops_on_tb3_light():
    sc = load_scenario("tb3-light")
    r = sc.simulate(sc.make_controller("robust"), seed=0)
    assert r.metrics.reached and r.metrics.stopped
    assert r.metrics.final_distance_m < 0.1
    # 0.83 m at 0.22 m/s is 3.8 s in a straight line; with the long fit alone it took 26.5 s
    assert r.metrics.time_to_source_s < 20.0


def test_the_local_fit_takes_over_near_a_light_narrower_than_the_memory():
    # the light hangs 0.4 m up: a quadratic fits its peak over about 0.2 m, not over the 1 m
    # the long fit remembers, so climbing near the light a shorter fit is in use, far from it
    # the long one (circling the peak, the long fit restarts from a shorter one that explains
    # it, and is used from then on)
    sc = load_scenario("tb3-light")
    r = sc.simulate(sc.make_controller("robust"), seed=0)
    moving = r["v"] != 0.0
    climbing = moving & (r["mode"] == MODE_GRADIENT)
    near, far = climbing & (r.distance < 0.15), moving & (r.distance > 0.4)
    assert near.sum() > 10 and far.any()
    shorter = r["local_fit"] > 0.0  # (the local fit or the nearest)
    assert shorter[near].mean() > 0.6
    assert shorter[far].mean() < 0.3


@pytest.mark.parametrize(
    ("family", "seed", "within"),
    [("burger", 93, 4.0), ("burger", 165, 4.0), ("waffle-pi", 16, 8.0), ("waffle-pi", 458, 4.0)],
)
def test_climbing_a_light_hung_low_the_nearest_fit_takes_its_crown(family, seed, within):
    # rooms worlds at 10 Hz whose lights hang 0.2-0.6 m up: near the crown the local fit's
    # quarter metre misfits too, and with only the long and the local fit the robot took
    # 6.8 s, 5.0 s, 13.1 s and 6.0 s to reach; the nearest fit (an eighth of a metre) is used
    world = load_suite("rooms").families[family].world(seed)
    r = world.simulate(world.make_controller("robust"), seed=seed)
    assert r.metrics.reached and r.metrics.time_to_source_s < within
    assert (r["local_fit"] == 2.0).any()


@pytest.mark.parametrize(("seed", "within"), [(19, 12.0), (782, 20.0), (809, 20.0)])
def test_where_no_fit_explains_a_crown_the_robot_goes_back_to_the_best_reading(seed, within):
    # rooms/burger at 2 Hz, lights hung 0.3-0.5 m up: past the crown every fit misfits and
    # none says which way is up, and exploring looped away from the light (23.0 s, 36.5 s and
    # 43.0 s to reach); going back to where the best reading was taken keeps it near
    world = load_suite("rooms").families["burger"].world(seed)
    r = world.simulate(world.make_controller("robust", sample_time=0.5), seed=seed)
    assert r.metrics.reached and r.metrics.time_to_source_s < within
    assert (r["mode"] == MODE_RETURN).any()


@pytest.mark.parametrize(("seed", "within"), [(111, 8.0), (559, 60.0), (639, 70.0), (660, 45.0)])
def test_near_a_light_hung_low_the_nearest_fit_undoes_a_slow_response(seed, within):
    # rooms/lagging worlds, lights 0.2-0.3 m up read through a response of 1.2-2.0 s (at 2, 5
    # and 10 Hz): each reading is a mean over a metre of path, wider than the crown, so that
    # every fit of the readings as they came misfitted there and the robot took 19.1 s,
    # 263.5 s, 215.5 s and 106.8 s to reach; the nearest fit takes them with the response
    # undone
    world = load_suite("rooms").families["lagging"].world(seed)
    r = world.simulate(world.make_controller("robust"), seed=seed)
    assert r.metrics.reached and r.metrics.time_to_source_s < within
    assert (r["local_fit"] == 2.0).any()


def test_no_stop_on_a_fit_that_misfits():
    # a clutter/two-rooms world whose light (2.5 m up) reaches the far room through the door:
    # there a fit that misfitted the lit patch by five times the noise put a confident peak
    # in it, and the robot stopped 2.8 m from the light after 46.5 s
    world = load_suite("clutter").families["two-rooms"].world(54)
    r = world.simulate(world.make_controller("robust"), seed=54)
    assert not (r.metrics.stopped and r.metrics.final_distance_m > world.metric_radius)


@pytest.mark.parametrize("seed", [1, 262])
def test_circling_a_wide_peak_the_long_fit_lets_go_of_the_way_up(seed):
    # plumes/gaussian worlds that stopped only after 197 s and 98 s: circling, the long fit
    # (which then forgets by time alone) kept the readings of the climb, which no quadratic of
    # the peak fits, so the local fit's few readings had to locate the peak alone (now 26 s
    # and 53 s)
    world = load_suite("plumes").families["gaussian"].world(seed)
    r = world.simulate(world.make_controller("robust"), seed=seed)
    assert r.metrics.stopped and r.metrics.stop_time_s < 60.0
    assert r.metrics.final_distance_m < 0.05


@pytest.mark.parametrize("params", [{}, {"stop_radius": 0.1}])
def test_the_peak_is_circled_on_orbit_radius_whatever_the_stop_radius(params):
    # (the stop's precision is the user's to choose; the orbit is how the peak is seen)
    sc = load_scenario("tb3-light")
    r = sc.simulate(sc.make_controller("robust", **params), seed=0)
    circling = (r["mode"] == 2) & (r["newton_distance"] < 0.12) & (r["v"] != 0.0)
    assert circling.sum() > 20
    assert abs(np.median(r["newton_distance"][circling]) - 0.08) < 0.015
    assert r.metrics.stopped


def test_rearms_when_the_light_moves():
    sc = load_scenario("tb3-moving-light")
    r = sc.simulate(sc.make_controller("robust"), seed=0)
    assert r["rearms"][-1] >= 1
    assert r.distance[-1] < 0.1  # at the light's new position


def test_the_noise_estimate_survives_a_first_difference_of_zero():
    # quantised readings often repeat: the first third difference is then exactly 0, and a mean
    # that clipped every later difference to four times itself would stay near 0 for good
    rng = np.random.default_rng(3)
    readings = [1.0] * 4 + list(1.0 + rng.normal(0.0, 0.01, 400))
    c = Robust(sample_time=0.1, max_speed=0.22)
    c.reset(0.0, 0.0)
    for k, y in enumerate(readings):
        c.step(0.1 * k, y, 0.0)
    assert c.signals["noise"] == pytest.approx(0.01, rel=0.2)


def test_the_ros_node_hands_its_preset_to_the_design():
    from sourceseek.ros.config import SeekConfig

    cfg = SeekConfig(
        design={"name": "robust", "sample_time": 0.1},
        robot={"preset": "waffle_pi", "sensor_offset": 0.05},
    )
    p = cfg.make_controller().params
    assert (p.max_speed, p.max_turn_rate, p.wheel_separation) == (0.26, 1.82, 0.287)
    assert (p.command_quantisation, p.sensor_offset) == (0.01, 0.05)


@pytest.mark.parametrize(
    ("family", "seed", "sample_time", "within"),
    [
        ("burger", 161, 0.2, 14.0),
        ("waffle-pi", 117, 0.2, 14.0),
        ("burger", 39, 0.5, 12.0),
        ("burger", 555, 0.5, 12.0),
    ],
)
def test_at_a_slow_clock_the_local_fit_takes_a_narrow_peak_over_at_once(
    family, seed, sample_time, within
):
    # rooms worlds read at 5 Hz, where ten readings at cruise made the local fit span half a
    # metre (against a light's quadratic crown of about a quarter of its height), and at 2 Hz,
    # where the local fit, used only once it held nine readings, counted only after the robot
    # had stopped: passing the peak, it turned on the spot for seconds on a fit that explained
    # neither (5 Hz: 19.8 s and 17.6 s; 2 Hz: 18.0 s and 21.5 s)
    world = load_suite("rooms").families[family].world(seed)
    r = world.simulate(world.make_controller("robust", sample_time=sample_time), seed=seed)
    assert r.metrics.reached and r.metrics.time_to_source_s < within
