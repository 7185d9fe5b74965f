# ruff: noqa: E402, I001 - ros_helpers first: it sets the ROS 2 environment and skips without rclpy
"""The controller node in one process with a test driver: tick logic, safety, limits, services.

Wall clock (no sim time), 20 Hz, so the timing bounds below are in wall seconds: generous
enough for a loaded two-core CI machine, tight enough that a node that did not stop would fail.
"""

from __future__ import annotations

import math

import pytest

from ros_helpers import rclpy, spin_for

from geometry_msgs.msg import PoseStamped, Twist
from rclpy.executors import SingleThreadedExecutor
from std_msgs.msg import Float32, Float64MultiArray
from std_srvs.srv import Trigger

from sourceseek.ros.config import parse_seek_config
from sourceseek.ros.seek_node import SeekNode

DT = 0.05
TIMEOUT = 0.3


def _config(**over):
    data = {
        "node_name": "seek_under_test",
        "design": {"scenario": "tb3-light", "sample_time": DT},
        "measurement": {"topic": "/test_light", "type": "std_msgs/Float32"},
        "pose": {"topic": None},
        "command": {"topic": "/test_cmd"},
        "measurement_timeout": TIMEOUT,
    }
    data.update(over)
    return parse_seek_config(data)


class Rig:
    """A SeekNode and a driver node (publishes readings, records commands and state)."""

    def __init__(self, context, config):
        self.node = SeekNode(config, context=context)
        self.driver = rclpy.create_node("driver", context=context)
        self.pub = self.driver.create_publisher(Float32, "/test_light", 10)
        self.cmds: list[tuple[float, float]] = []
        self.states: list[list[float]] = []
        self.driver.create_subscription(
            Twist, "/test_cmd", lambda m: self.cmds.append((m.linear.x, m.angular.z)), 10
        )
        self.driver.create_subscription(
            Float64MultiArray, self.node.state_topic, lambda m: self.states.append(list(m.data)), 10
        )
        self.ex = SingleThreadedExecutor(context=context)
        self.ex.add_node(self.node)
        self.ex.add_node(self.driver)
        spin_for(self.ex, 5.0, lambda: self.pub.get_subscription_count() > 0)

    def feed(self, seconds: float, value=lambda k: 0.3 + 0.01 * math.sin(k)):
        """Publish a reading every DT for ``seconds``."""
        n = int(round(seconds / DT))
        for k in range(n):
            self.pub.publish(Float32(data=float(value(k))))
            spin_for(self.ex, DT)

    def close(self):
        self.ex.shutdown()
        self.node.destroy_node()
        self.driver.destroy_node()


@pytest.fixture()
def rig(ros_context):
    r = Rig(ros_context, _config())
    yield r
    r.close()


def test_node_steps_the_design_and_stops_when_the_sensor_goes_quiet(rig):
    rig.feed(1.0)
    moving = [c for c in rig.cmds if c != (0.0, 0.0)]
    assert len(moving) >= 10  # it seeks: nonzero dither commands
    assert all(abs(v) <= 0.22 + 1e-12 for v, _ in rig.cmds)
    n = len(rig.cmds)
    spin_for(rig.ex, TIMEOUT + 4 * DT)  # the sensor stops publishing
    assert rig.cmds[-1] == (0.0, 0.0)
    assert any("no valid measurement" in w for w in rig.node.warnings)
    # within the timeout the node predicts (dropout steps, commands continue); after it, zeros
    tail = rig.cmds[n:]
    first_zero = next(i for i, c in enumerate(tail) if c == (0.0, 0.0))
    assert first_zero <= TIMEOUT / DT + 2
    assert all(c == (0.0, 0.0) for c in tail[first_zero:])
    rig.cmds.clear()
    rig.feed(0.5)  # data returns: the controller resumes
    assert any(c != (0.0, 0.0) for c in rig.cmds)


def test_non_finite_readings_give_zero_commands_and_a_warning(rig):
    rig.feed(0.5)
    rig.cmds.clear()
    rig.feed(0.5, value=lambda k: math.nan)
    assert rig.cmds and all(c == (0.0, 0.0) for c in rig.cmds)
    assert any("non-finite measurement" in w for w in rig.node.warnings)
    rig.cmds.clear()
    rig.feed(0.5, value=lambda k: math.inf if k % 2 else 0.3)
    assert (0.0, 0.0) in rig.cmds
    assert all(math.isfinite(v) and math.isfinite(w) for v, w in rig.cmds)


def test_commands_never_exceed_the_burger_limits(ros_context):
    r = Rig(
        ros_context,
        _config(
            design={
                "scenario": "tb3-light",
                "sample_time": DT,
                "initial_amplitude": 2.0,
                "objective_gain": 50.0,
            }
        ),
    )
    try:
        r.feed(1.0, value=lambda k: 0.3 + 0.2 * math.sin(0.7 * k))
        wheel = [max(abs(v + 0.08 * w), abs(v - 0.08 * w)) for v, w in r.cmds]
        assert max(wheel) == pytest.approx(0.22)  # the design asks for more: clamped
        for v, w in r.cmds:  # rated limits and the wheel limit (v_max / r per wheel)
            assert abs(v) <= 0.22 + 1e-12 and abs(w) <= 2.84 + 1e-12
            assert max(abs(v + 0.08 * w), abs(v - 0.08 * w)) <= 0.22 + 1e-9
    finally:
        r.close()


def test_clamp_keeps_the_turning_radius_and_zeroes_non_finite(rig):
    # 0.2 m/s at 1 rad/s: faster wheel 0.28 m/s > 0.22, so both scale by 0.22 / 0.28
    v, w = rig.node.clamp(0.2, 1.0)
    assert v == pytest.approx(0.2 * 0.22 / 0.28) and w == pytest.approx(0.22 / 0.28)
    assert rig.node.clamp(math.nan, 0.1) == (0.0, 0.0)
    assert rig.node.clamp(-5.0, 0.0) == (pytest.approx(-0.22), 0.0)


def _call(rig, name):
    client = rig.driver.create_client(Trigger, f"/seek_under_test/{name}")
    assert client.wait_for_service(timeout_sec=5.0)
    fut = client.call_async(Trigger.Request())
    assert spin_for(rig.ex, 5.0, fut.done)
    return fut.result()


def test_services_disable_enable_and_reset(rig):
    rig.feed(0.5)
    assert _call(rig, "disable").success
    rig.cmds.clear()
    rig.feed(0.5)
    assert rig.cmds == [(0.0, 0.0)] or rig.cmds == []  # the zero sent on disable, then quiet
    assert _call(rig, "enable").success
    rig.feed(0.5)
    assert any(c != (0.0, 0.0) for c in rig.cmds)
    t_before = rig.states[-1][0]
    assert t_before > 0.5
    assert _call(rig, "reset").success
    rig.states.clear()
    rig.feed(0.3)
    times = [s[0] for s in rig.states if not math.isnan(s[0])]
    assert times[0] == 0.0 and times[-1] < t_before  # the design started afresh


def test_state_topic_names_its_signals(rig):
    rig.feed(0.5)
    names = rig.node.signal_names
    assert names[:4] == ("t", "measurement_used", "v", "omega")
    assert {"a", "J", "grad_x", "grad_y", "stopped"} <= set(names)
    assert len(rig.states[-1]) == len(names)
    assert rig.states[-1][names.index("v")] == rig.cmds[-1][0]


def test_destroying_the_node_publishes_zero(ros_context):
    r = Rig(ros_context, _config())
    r.feed(0.5)
    assert r.cmds[-1] != (0.0, 0.0)
    r.node.destroy_node()
    spin_for(r.ex, 0.3)
    assert r.cmds[-1] == (0.0, 0.0)
    r.ex.shutdown()
    r.driver.destroy_node()


def test_known_objective_is_evaluated_at_the_motion_capture_pose(ros_context):
    from sourceseek.world.fields import QuadraticField
    from sourceseek.ros.messages import set_pose

    cfg = _config(
        pose={"topic": "/test_mocap", "type": "geometry_msgs/PoseStamped"},
        measurement={
            "objective": {
                "type": "quadratic",
                "peak": 10.0,
                "center": [1.0, 1.0],
                "curvature": [1.0, 3.0],
            }
        },
        robot={"preset": "burger", "sensor_offset": 0.1},
    )
    r = Rig(ros_context, cfg)
    mocap = r.driver.create_publisher(PoseStamped, "/test_mocap", 10)
    spin_for(r.ex, 5.0, lambda: mocap.get_subscription_count() > 0)
    try:
        poses = [(2.0 - 0.01 * k, 2.0, 0.5 * math.pi + 0.01 * k) for k in range(20)]
        for x, y, th in poses:
            msg = PoseStamped()
            set_pose(msg.pose, x, y, th)
            mocap.publish(msg)
            spin_for(r.ex, DT)
        field = QuadraticField(10.0, (1.0, 1.0), (1.0, 3.0))
        expected = {
            round(float(field.value((x + 0.1 * math.cos(th), y + 0.1 * math.sin(th)))), 9)
            for x, y, th in poses
        }
        used = [s[1] for s in r.states if not math.isnan(s[1])]
        assert len(used) >= 10
        assert {round(u, 9) for u in used} <= expected  # f at the sensor, from the pose
        assert any(c != (0.0, 0.0) for c in r.cmds)
    finally:
        r.close()


def test_a_resent_stamped_reading_is_not_new_data(ros_context):
    from sensor_msgs.msg import Illuminance

    cfg = _config(measurement={"topic": "/dup_light", "type": "sensor_msgs/msg/Illuminance"})
    r = Rig(ros_context, cfg)
    pub = r.driver.create_publisher(Illuminance, "/dup_light", 10)
    try:
        assert spin_for(r.ex, 5.0, lambda: pub.get_subscription_count() > 0)
        msg = Illuminance(illuminance=0.3)
        msg.header.stamp.sec, msg.header.stamp.nanosec = 12, 500
        assert math.isnan(r.node.timing.reading_wall)  # nothing received yet
        pub.publish(msg)
        assert spin_for(r.ex, 2.0, lambda: not math.isnan(r.node.timing.reading_wall))
        taken = r.node.timing.reading_wall
        pub.publish(msg)  # the simulator's re-send of the same sample
        spin_for(r.ex, 0.3)
        assert r.node.timing.reading_wall == taken  # ignored
        msg.header.stamp.nanosec = 600  # the next sample
        pub.publish(msg)
        assert spin_for(r.ex, 2.0, lambda: r.node.timing.reading_wall != taken)
    finally:
        r.close()


def test_a_huge_reading_through_the_node_does_not_disable_the_design(ros_context):
    """1e200 and 1e308 on the node's input (a Float64 sensor): the design counts them as
    dropouts and seeks again within a second of good data (it once went to NaN for good).
    """
    from std_msgs.msg import Float64

    cfg = _config(measurement={"topic": "/huge_light", "type": "std_msgs/Float64"})
    node = SeekNode(cfg, context=ros_context)
    driver = rclpy.create_node("huge_driver", context=ros_context)
    pub = driver.create_publisher(Float64, "/huge_light", 10)
    cmds: list[tuple[float, float]] = []
    driver.create_subscription(
        Twist, "/test_cmd", lambda m: cmds.append((m.linear.x, m.angular.z)), 10
    )
    ex = SingleThreadedExecutor(context=ros_context)
    ex.add_node(node)
    ex.add_node(driver)
    try:
        spin_for(ex, 5.0, lambda: pub.get_subscription_count() > 0)

        def feed(values):
            for v in values:
                pub.publish(Float64(data=float(v)))
                spin_for(ex, DT)

        feed(0.3 + 0.01 * k for k in range(10))
        feed([1e200, 1e308, 1e30])
        cmds.clear()
        feed(0.4 + 0.01 * k for k in range(int(round(1.0 / DT))))  # one second of good data
        assert cmds and all(math.isfinite(v) and math.isfinite(w) for v, w in cmds)
        assert any(v != 0.0 for v, _ in cmds[-5:]), cmds[-5:]  # seeking again
        sig = node.controller.signals
        assert sig["dropouts"] >= 2 and math.isfinite(sig["a"])
        assert (
            sig["a"]
            <= node.controller.params.amplitude_limit * node.controller.params.initial_amplitude
        )
    finally:
        ex.shutdown()
        node.destroy_node()
        driver.destroy_node()


def test_the_node_says_which_limits_it_drives_within(ros_context):
    from pathlib import Path

    from sourceseek.ros.config import load_seek_config

    example = Path(__file__).parents[2] / "examples" / "ros" / "robust.yaml"
    cfg = load_seek_config(example).model_copy(update={"use_sim_time": False})
    node = SeekNode(cfg, context=ros_context)
    try:
        text = node.limits_text()
    finally:
        node.destroy_node()
    assert text == (
        "robot burger: |v| <= 0.22 m/s, |omega| <= 2.84 rad/s, wheels 0.16 m apart of radius "
        "0.033 m; robust drives within max_speed 0.22, max_turn_rate 2.84"
    )
