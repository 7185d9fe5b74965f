"""The node's safety pieces without ROS 2: the watchdog on a wall clock the test drives, the
clamp against the wheel limits by hand, the fence, and how often a safety stop is said.
"""

from __future__ import annotations

import math

import pytest

from sourceseek.ros.safety import WARN_EVERY, SafetyStop, Watchdog, clamp, fenced
from sourceseek.world.fence import Fence


def test_the_watchdog_trips_once_after_its_timeout_and_a_tick_lifts_it():
    wd = Watchdog(timeout=1.0, period=0.1)
    assert wd.check(0.0, True) is None  # not armed before the first tick
    wd.ticked(0.0)
    for k in range(1, 10):
        assert wd.check(0.1 * k, True) is None
    assert wd.check(1.05, True) == pytest.approx(1.05) and wd.tripped
    assert wd.check(1.15, True) is None  # once
    assert wd.ticked(1.2) is True and not wd.tripped
    assert wd.ticked(1.3) is False


def test_a_starved_watchdog_watches_afresh_instead_of_tripping():
    wd = Watchdog(timeout=1.0, period=0.1)
    wd.ticked(0.0)
    wd.check(0.1, True)
    assert wd.check(2.0, True) is None  # its own check came 1.9 s late: the process starved
    for k in range(1, 10):  # then checked on time, the ticks still missing
        assert wd.check(2.0 + 0.1 * k, True) is None and not wd.tripped
    assert wd.check(3.05, True) == pytest.approx(1.05)  # idle for real


def test_disabled_the_watchdog_does_not_trip():
    wd = Watchdog(timeout=0.5, period=0.1)
    wd.ticked(0.0)
    for k in range(1, 20):
        assert wd.check(0.1 * k, False) is None


BURGER = (0.033, 0.16, 0.22, 2.84)


def test_the_clamp_keeps_the_turning_radius_within_the_wheel_limits():
    v, w = clamp(0.22, 2.84, BURGER)  # both at their limits: the wheels cannot do both
    assert v / w == pytest.approx(0.22 / 2.84)
    wheel = max(abs(v - w * 0.08), abs(v + w * 0.08))
    assert wheel == pytest.approx(0.22)  # the faster wheel at its limit
    assert clamp(0.1, 0.0, BURGER) == (0.1, 0.0)
    assert clamp(0.5, 0.0, (1.0, 0.0, 0.2, 1.0)) == (0.2, 0.0)  # no wheels: each limit alone
    assert clamp(math.nan, 1.0, BURGER) == (0.0, 0.0)
    assert clamp(0.1, math.inf, BURGER) == (0.0, 0.0)


def test_the_fence_turns_back_what_would_leave_and_lets_the_rest_through():
    fence = Fence(box=(0.0, 0.0, 2.0, 2.0), action="stop")
    assert fenced(fence, (1.0, 1.0), 0.0, 0.2, 0.0, 0.1) == (0.2, 0.0, False)
    v, w, hit = fenced(fence, (1.95, 1.0), 0.0, 1.0, 0.0, 0.1)  # out of the box within dt
    assert hit and (v, w) == (0.0, 0.0)
    assert fenced(None, (1.95, 1.0), 0.0, 0.2, 0.0, 0.1) == (0.2, 0.0, False)
    assert fenced(fence, None, 0.0, 0.2, 0.0, 0.1) == (0.2, 0.0, False)  # no pose yet
    assert fenced(fence, (1.95, 1.0), 0.0, math.nan, 0.0, 0.1)[2] is False  # the clamp's


def test_each_kind_of_stop_is_said_once_then_every_few_seconds():
    stop = SafetyStop()
    said = 0
    for k in range(80):  # 2 s of a 40 Hz sensor sending NaN, inf and good readings in turn
        now = k * 0.025
        bad = ("nan", "inf", "-inf", "1e308")[k % 4]
        if k % 2:
            stop.clear()
        else:
            said += stop.stop(f"non-finite measurement ({bad}) on /light: robot stopped", now)
    assert said == 1
    assert stop.stop("non-finite measurement (nan) on /light: robot stopped", WARN_EVERY)
    assert stop.stop("no valid measurement for 0.51 s (timeout 0.5 s)", 0.0)  # another kind
    assert not stop.stop("no valid measurement for 0.62 s (timeout 0.5 s)", 0.1)
    assert stop.reason == "no valid measurement for 0.62 s (timeout 0.5 s)"
    assert stop.clear() and stop.reason is None and not stop.clear()
