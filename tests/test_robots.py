import math

import numpy as np
import pytest

from sourceseek import ParameterError, Unicycle
from sourceseek.robots import unicycle_rhs, unicycle_rk4


def test_rhs_hand_computed():
    dx, dy, dth, dpath = unicycle_rhs(math.pi / 3, -2.0, 0.7)
    assert dx == pytest.approx(-1.0)
    assert dy == pytest.approx(-math.sqrt(3))
    assert dth == 0.7
    assert dpath == 2.0  # |v|


def test_one_rk4_step_straight_line_is_exact():
    x, y, th, path = unicycle_rk4(1.0, 2.0, 0.0, 0.0, 0.5, 0.0, 0.1)
    assert (x, y, th, path) == pytest.approx((1.05, 2.0, 0.0, 0.05), abs=1e-15)


def test_rk4_matches_exact_arc():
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
