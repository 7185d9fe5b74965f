# ruff: noqa: E402, I001 - ros_helpers first: it sets the ROS 2 environment and skips without rclpy
"""The controller node's tick logic on a clock the test drives: which reading each step uses,
at which design time, when a step is a dropout, and when the robot is stopped.

Clock values are chosen so that a timer of period 0.1 s ticks once at each 0.1 s jump (0.15,
0.25, ...) whether it counts from its creation or from the clock's first message, and never at
the in-between values (0.01 and 0.04 s past a tick); ``wait_fraction`` 0.2 makes the wait 0.02 s.
"""

from __future__ import annotations

import math

from ros_helpers import rclpy, spin_for

from rclpy.executors import SingleThreadedExecutor
from rosgraph_msgs.msg import Clock
from std_msgs.msg import Float32, Float64MultiArray

from sourceseek.ros.config import parse_seek_config
from sourceseek.ros.seek_node import SeekNode
from sourceseek.ros.sim_node import ros_time


def test_each_step_uses_its_own_tick_reading_or_is_a_dropout(ros_context):
    cfg = parse_seek_config(
        {
            "node_name": "tick_under_test",
            "use_sim_time": True,
            "tick": "timer",
            "wait_fraction": 0.2,
            "measurement_timeout": 0.5,
            "design": {"scenario": "tb3-light"},
            "measurement": {
                "topic": "/tick_light",
                "type": "std_msgs/msg/Float32",
                "reliability": "reliable",
            },
            "pose": {"topic": None},
            "command": {"topic": "/tick_cmd"},
        }
    )
    node = SeekNode(cfg, context=ros_context)
    driver = rclpy.create_node("tick_driver", context=ros_context)
    clock_pub = driver.create_publisher(Clock, "/clock", 10)
    light = driver.create_publisher(Float32, "/tick_light", 10)
    states: list[dict[str, float]] = []
    driver.create_subscription(
        Float64MultiArray,
        node.state_topic,
        lambda m: states.append(dict(zip(m.layout.dim[0].label.split(","), m.data, strict=True))),
        10,
    )
    ex = SingleThreadedExecutor(context=ros_context)
    ex.add_node(node)
    ex.add_node(driver)
    try:
        assert spin_for(
            ex,
            10.0,
            lambda: clock_pub.get_subscription_count() > 0 and light.get_subscription_count() > 0,
        )

        def clock(t):
            clock_pub.publish(Clock(clock=ros_time(t)))
            assert spin_for(
                ex, 5.0, lambda: abs(node.get_clock().now().nanoseconds * 1e-9 - t) < 1e-9
            )

        def reading(v):
            before = node.timing.reading_wall
            light.publish(Float32(data=v))
            assert spin_for(
                ex,
                5.0,
                lambda: (
                    not math.isnan(node.timing.reading_wall) and node.timing.reading_wall != before
                ),
            )

        def new_states(n):
            """The state messages since the last call: wait for ``n``, then for any extra."""
            spin_for(ex, 5.0, lambda: len(states) >= n)
            spin_for(ex, 0.1)
            out = [
                (round(s["t"], 6), s["measurement_used"], s["dropout_step"], s["safety_stop"])
                for s in states
            ]
            states.clear()
            return out

        clock(0.05)
        clock(0.15)  # no reading yet: the run's first tick waits ...
        assert new_states(0) == []
        clock(0.25)  # ... and the next one stops the robot
        ((t, used, drop, safe),) = new_states(1)
        assert math.isnan(t) and safe == 1.0
        reading(0.30)
        clock(0.35)  # the reading came before the tick: used at once
        assert new_states(1) == [(0.0, pytest_approx(0.30), 0.0, 0.0)]
        clock(0.45)  # nothing yet: the step waits ...
        assert new_states(0) == []
        clock(0.46)
        reading(0.31)  # ... and takes it, 0.01 s late, within the wait
        assert new_states(1) == [(0.1, pytest_approx(0.31), 0.0, 0.0)]
        clock(0.55)
        clock(0.59)
        reading(0.32)  # 0.04 s late: past the wait, kept for the next tick
        assert new_states(0) == []
        clock(0.65)  # the 0.55 step was a dropout; 0.65 uses 0.32
        s = new_states(2)
        assert [x[0] for x in s] == [0.2, 0.3] and math.isnan(s[0][1]) and s[0][2] == 1.0
        assert s[1][1:] == (pytest_approx(0.32), 0.0, 0.0)
        # the sensor goes quiet: dropout steps (the design predicts) until 0.5 s after the
        # last reading (0.59), then a stop
        for t in (0.75, 0.85, 0.95, 1.05):
            clock(t)
        s = new_states(3)
        assert [x[0] for x in s] == [0.4, 0.5, 0.6] and all(x[2] == 1.0 for x in s)
        clock(1.15)  # 0.56 s since the last reading: stopped
        s = new_states(2)
        assert s[0][0] == 0.7 and s[-1][3] == 1.0
        assert any("no valid measurement for 0.56 s" in w for w in node.warnings)
        # still quiet: the same stop is not warned about again at every tick (its seconds
        # change, its kind does not)
        n_warned = len(node.warnings)
        for t in (1.25, 1.35, 1.45, 1.55):
            clock(t)
        assert len(node.warnings) == n_warned
        assert all(x[3] == 1.0 for x in new_states(4))  # and every tick is a stop
        # the clock jumps back (a restarted simulator): the design starts afresh, and the
        # first tick uses the reading that came after the jump
        clock(0.05)
        reading(0.40)
        clock(0.15)
        assert new_states(1) == [(0.0, pytest_approx(0.40), 0.0, 0.0)]
        assert any("clock jumped back by 1.500 s" in w for w in node.warnings)
    finally:
        ex.shutdown()
        node.destroy_node()
        driver.destroy_node()


class pytest_approx(float):
    """A float equal to the Float32 it came from (the message rounds to single precision)."""

    def __eq__(self, other):
        return isinstance(other, float) and abs(other - float(self)) < 1e-6

    __hash__ = float.__hash__


def test_a_frozen_clock_stops_the_robot_on_wall_time(ros_context):
    import time

    from geometry_msgs.msg import Twist

    cfg = parse_seek_config(
        {
            "node_name": "watchdog_under_test",
            "use_sim_time": True,
            "watchdog_timeout": 0.3,
            "design": {"scenario": "tb3-light"},
            "measurement": {
                "topic": "/wd_light",
                "type": "std_msgs/msg/Float32",
                "reliability": "reliable",
            },
            "pose": {"topic": None},
            "command": {"topic": "/wd_cmd"},
        }
    )
    node = SeekNode(cfg, context=ros_context)
    driver = rclpy.create_node("wd_driver", context=ros_context)
    clock_pub = driver.create_publisher(Clock, "/clock", 10)
    light = driver.create_publisher(Float32, "/wd_light", 10)
    cmds: list[tuple[float, float]] = []
    driver.create_subscription(
        Twist, "/wd_cmd", lambda m: cmds.append((m.linear.x, m.angular.z)), 10
    )
    ex = SingleThreadedExecutor(context=ros_context)
    ex.add_node(node)
    ex.add_node(driver)
    try:
        assert spin_for(ex, 10.0, lambda: clock_pub.get_subscription_count() > 0)
        for k in range(1, 30):  # a simulator that runs, then dies (the clock stops at 2.95 s)
            light.publish(Float32(data=0.3 + 0.01 * k))
            clock_pub.publish(Clock(clock=ros_time(0.05 + 0.1 * k)))
            spin_for(ex, 0.02)
        assert spin_for(ex, 5.0, lambda: any(v != 0.0 for v, _ in cmds))
        t0 = time.monotonic()
        assert spin_for(ex, 5.0, lambda: any("no clock progress" in w for w in node.warnings))
        assert time.monotonic() - t0 < 2.0
        # the last command standing is a stop
        assert spin_for(ex, 2.0, lambda: cmds[-1] == (0.0, 0.0)), cmds[-3:]
    finally:
        ex.shutdown()
        node.destroy_node()
        driver.destroy_node()
