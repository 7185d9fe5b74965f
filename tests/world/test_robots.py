import math

import numpy as np
import pytest

from sourceseek import ParameterError, Unicycle
from sourceseek.world.robots import small_angle, unicycle_arc, unicycle_rhs


def test_rhs_hand_computed():
    dx, dy, dth, dpath = unicycle_rhs(math.pi / 3, -2.0, 0.7)
    assert dx == pytest.approx(-1.0)
    assert dy == pytest.approx(-math.sqrt(3))
    assert dth == 0.7
    assert dpath == 2.0  # |v|


def test_one_step_straight_line_is_exact():
    x, y, th, c, s, path = unicycle_arc(1.0, 2.0, 0.0, 1.0, 0.0, 0.0, 0.5, 0.0, 0.1)
    assert (x, y, th, c, s, path) == (1.05, 2.0, 0.0, 1.0, 0.0, 0.05)


def test_one_step_is_the_arc_by_hand():
    # a quarter circle of radius 1 from the origin heading +x: to (1, 1), heading +y
    x, y, th, c, s, path = unicycle_arc(0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 1.0, 1.0, math.pi / 2)
    assert (x, y, th, c, s) == pytest.approx((1.0, 1.0, math.pi / 2, 0.0, 1.0), abs=1e-15)
    assert path == pytest.approx(math.pi / 2)


@pytest.mark.parametrize("d", [0.0, 1e-9, -3e-3, 0.05, 0.0999, -0.1, 0.1001, 0.7, -2.0])
def test_small_angle_series_equal_the_library_to_the_last_bits(d):
    sd, cd, f1, f2 = small_angle(d)
    assert sd == pytest.approx(math.sin(d), rel=2e-16, abs=1e-300)
    assert cd == pytest.approx(math.cos(d), rel=2e-16)
    assert f1 == pytest.approx(math.sin(d) / d if d else 1.0, rel=4e-16)
    exact_f2 = 2.0 * math.sin(d / 2) ** 2 / d if d else 0.0
    assert f2 == pytest.approx(exact_f2, rel=4e-16, abs=1e-300)


def test_steps_match_exact_arc():
    # constant v, omega: a circular arc of radius v/omega
    v, w, th0, T = 0.3, 2.0, 0.4, 1.0
    robot = Unicycle((0.0, 0.0), th0)
    robot.step(v, w, T, max_step=1e-3)
    x, y, th = robot.pose
    assert x == pytest.approx(v / w * (math.sin(th0 + w * T) - math.sin(th0)), abs=1e-12)
    assert y == pytest.approx(-v / w * (math.cos(th0 + w * T) - math.cos(th0)), abs=1e-12)
    assert th == pytest.approx(th0 + w * T, abs=1e-12)
    assert robot.state[3] == pytest.approx(v * T, abs=1e-12)


def test_reset_restores_start():
    robot = Unicycle((1.0, -1.0), 0.2)
    robot.step(1.0, 1.0, 0.5)
    robot.reset()
    np.testing.assert_array_equal(robot.state, [1.0, -1.0, 0.2, 0.0])


@pytest.mark.parametrize("kw", [{"start": (0.0,)}, {"start": (np.inf, 0.0)}, {"heading": np.nan}])
def test_bad_robot_parameters(kw):
    with pytest.raises(ParameterError):
        Unicycle(**kw)
