"""The differential-drive robot (TurtleBot3 presets) and the sensor model."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from sourceseek import GekfEsc, MeasurementNoise, ParameterError, QuadraticField, Unicycle, simulate
from sourceseek.designs import Durr
from sourceseek.world.robots import DifferentialDrive, drive_command
from sourceseek.world.sensors import SensorModel, sensor_reading

BURGER = DifferentialDrive(preset="burger")


def test_presets_are_the_turtlebot3_facts():
    w = DifferentialDrive(preset="waffle_pi")
    assert (
        BURGER.wheel_radius,
        BURGER.wheel_separation,
        BURGER.max_linear,
        BURGER.max_angular,
    ) == (0.033, 0.160, 0.22, 2.84)
    assert (w.wheel_separation, w.max_linear, w.max_angular) == (0.287, 0.26, 1.82)


def test_one_step_from_wheel_speeds():
    # right 5 rad/s, left 3 rad/s: v = r (5 + 3) / 2 = 0.132 m/s, w = r (5 - 3) / L = 0.4125 rad/s
    v, w = BURGER.body_speeds(5.0, 3.0)
    assert v == pytest.approx(0.132) and w == pytest.approx(0.4125)
    assert BURGER.wheel_speeds(v, w) == pytest.approx((5.0, 3.0))
    robot = DifferentialDrive((0.0, 0.0), 0.0, quantisation=0.0)
    robot.step(v, w, 0.1)
    # exact arc: x = v/w sin(w T), y = v/w (1 - cos(w T))
    assert robot.pose[0] == pytest.approx(v / w * math.sin(w * 0.1), abs=1e-12)
    assert robot.pose[1] == pytest.approx(v / w * (1 - math.cos(w * 0.1)), abs=1e-12)


def test_driver_hand_values():
    # 0.5 m/s is clipped to 0.22; a pure turn of 2.84 rad/s needs wheels at 6.885 rad/s > 6.667:
    # scaled to 2.75 rad/s (the wheel limit), then truncated to 0.01
    v, w, lv, lw, lwh, tr = drive_command(0.5, 0.0, 0.033, 0.16, 0.22, 2.84, 0.01)
    assert (v, w, lv, lwh) == (pytest.approx(0.22), 0.0, 1.0, 0.0)
    v, w, lv, lw, lwh, tr = drive_command(0.0, 3.5, 0.033, 0.16, 0.22, 2.84, 0.01)
    assert lw == 1.0 and lwh == 1.0 and w == pytest.approx(2.75)
    v, w, *_, tr = drive_command(0.1234, -0.4567, 0.033, 0.16, 0.22, 2.84, 0.01)
    assert (v, w, tr) == (pytest.approx(0.12), pytest.approx(-0.45), 1.0)
    v, w, *_ = drive_command(0.009, 0.0, 0.033, 0.16, 0.22, 2.84, 0.01)
    assert v == 0.0  # below 0.01 m/s the robot does not move


@settings(max_examples=300, deadline=None)
@given(st.floats(-50, 50), st.floats(-50, 50), st.sampled_from(["burger", "waffle_pi"]))
def test_driver_keeps_both_wheels_within_limits(v, w, preset):
    robot = DifferentialDrive(preset=preset)
    vo, wo = robot.drive(v, w)
    right, left = robot.wheel_speeds(vo, wo)
    wheel_max = robot.max_linear / robot.wheel_radius
    assert abs(right) <= wheel_max * (1 + 1e-9) and abs(left) <= wheel_max * (1 + 1e-9)
    assert abs(vo) <= robot.max_linear + 1e-12 and abs(wo) <= robot.max_angular + 1e-12
    assert vo * v >= 0 and wo * w >= 0  # never reverses a command


def test_limits_are_logged_and_commands_kept():
    f = QuadraticField(10, (1, 1), (1, 3))
    run = simulate(GekfEsc(), f, DifferentialDrive((2.0, 2.0)), 20.0, clock="sampled")
    assert np.abs(run["v"]).max() <= 0.22 + 1e-12
    assert np.abs(run["v_cmd"]).max() > 1.0  # the paper's dither is far past the limit
    assert run["limit_speed"][-1] > 0 and run["truncated"][-1] > 0
    assert np.all(np.diff(run["limit_speed"]) >= 0)  # cumulative counts


def test_actuator_lag_slows_the_response():
    f = QuadraticField(10, (1, 1), (1, 3))
    fast = simulate(
        Durr(dither_frequency=2.0, sample_time=0.1),
        f,
        DifferentialDrive((2.0, 2.0), quantisation=0.0),
        5.0,
        clock="sampled",
    )
    slow = simulate(
        Durr(dither_frequency=2.0, sample_time=0.1),
        f,
        DifferentialDrive((2.0, 2.0), quantisation=0.0, actuator_lag=0.5),
        5.0,
        clock="sampled",
    )
    assert slow["path_length"][-1] < fast["path_length"][-1]


def test_robot_limits_need_the_sampled_clock_and_a_unicycle_design():
    f = QuadraticField()
    with pytest.raises(ParameterError, match="sampled"):
        simulate(GekfEsc(), f, DifferentialDrive((2.0, 2.0)), 1.0, clock="continuous")
    from sourceseek.designs import SingleIntegrator

    with pytest.raises(ParameterError, match="holonomic"):
        simulate(SingleIntegrator(), f, DifferentialDrive((2.0, 2.0)), 1.0, clock="sampled")


@pytest.mark.parametrize(
    "kw,name",
    [
        ({"preset": "roomba"}, "preset"),
        ({"preset": None}, "wheel_radius"),
        ({"actuator_lag": -1.0}, "actuator_lag"),
    ],
)
def test_bad_robot(kw, name):
    with pytest.raises(ParameterError, match=name):
        DifferentialDrive(**kw)


def test_sensor_reading_hand_values():
    assert sensor_reading(12.4, 1.0, 0.0, 100.0) == 12.0
    assert sensor_reading(12.6, 1.0, 0.0, 100.0) == 13.0
    assert sensor_reading(150.0, 1.0, 0.0, 100.0) == 100.0  # saturated
    assert sensor_reading(-3.0, 0.0, 0.0, 100.0) == 0.0
    assert math.isnan(sensor_reading(math.nan, 1.0, 0.0, 100.0))


@pytest.mark.parametrize(
    "kw,name",
    [
        ({"range": (5.0, 5.0)}, "range"),
        ({"range": (6.0, 5.0)}, "range"),
        ({"delay": -1}, "delay"),
        ({"quantisation": -1.0}, "quantisation"),
        ({"sample_time": 0.0}, "sample_time"),
    ],
)
def test_bad_sensor(kw, name):
    with pytest.raises(ParameterError, match=name):
        SensorModel(**kw)


def test_sensor_delay_rate_and_dropouts_in_the_loop():
    f = QuadraticField(10, (1, 1), (1, 3))
    robot = Unicycle((2.0, 2.0))
    ideal = simulate(Durr(sample_time=0.1, dither_frequency=5.0), f, robot, 10.0, clock="sampled")
    late = simulate(
        Durr(sample_time=0.1, dither_frequency=5.0),
        f,
        robot,
        10.0,
        clock="sampled",
        sensor=SensorModel(delay=3),
    )
    # the controller sees the reading taken 3 samples earlier (and nothing for the first 3)
    assert late["dropouts"][3] == 3
    np.testing.assert_allclose(late["measurement"][10:20], late["f"][7:17], atol=1e-12)
    assert not np.array_equal(ideal["x"], late["x"])
    slow = simulate(
        Durr(sample_time=0.1, dither_frequency=5.0),
        f,
        robot,
        10.0,
        clock="sampled",
        sensor=SensorModel(sample_time=0.3),
    )
    assert slow["dropouts"][-1] == pytest.approx(2 / 3 * 100, abs=1)  # 2 of every 3 samples
    with pytest.raises(ParameterError, match="multiple"):
        simulate(
            Durr(sample_time=0.1, dither_frequency=5.0),
            f,
            robot,
            1.0,
            clock="sampled",
            sensor=SensorModel(sample_time=0.25),
        )


@pytest.mark.parametrize(
    "sensor",
    [
        SensorModel(quantisation=1.0, range=(0.0, 8.5)),
        SensorModel(delay=5, sample_time=0.2),
        SensorModel(position_noise=0.01),
    ],
)
def test_non_ideal_sensors_never_give_non_finite_commands(sensor):
    f = QuadraticField(10, (1, 1), (1, 3))
    run = simulate(
        GekfEsc(sample_time=0.1, dither_frequency=5.0),
        f,
        DifferentialDrive((2.0, 2.0)),
        30.0,
        clock="sampled",
        sensor=sensor,
        noise=MeasurementNoise(0.05, 0.2),
        seed=3,
    )
    assert np.all(np.isfinite(run["v"])) and np.all(np.isfinite(run["omega"]))
    assert run["dropouts"][-1] > 0


def test_noise_so_large_that_every_reading_is_lost_is_refused():
    from sourceseek import MeasurementNoise, ParameterError

    with pytest.raises(ParameterError, match="every reading would be lost"):
        MeasurementNoise(1e300)
    assert MeasurementNoise(1e3).std == 1e3
