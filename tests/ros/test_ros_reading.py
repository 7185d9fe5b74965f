# ruff: noqa: E402, I001 - ros_helpers first: it sets the ROS 2 environment and skips without rclpy
"""The controller node driven by its readings, on a clock the test drives: each reading steps
the design at once, at its stamp; missing readings become dropout steps (filled in when the
next one shows the gap, or stepped when a reading is overdue); jitter, a wrong rate and jumping
stamps are warned about; a pose published with the reading is waited for, odometry at its own
rate is not; ``tick: auto`` picks the readings for a steady unstamped sensor.
"""

from __future__ import annotations

import math

import pytest

from ros_helpers import rclpy, spin_for

from nav_msgs.msg import Odometry
from rclpy.executors import SingleThreadedExecutor
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import Illuminance
from std_msgs.msg import Float32, Float64MultiArray

from sourceseek.ros.config import parse_seek_config
from sourceseek.ros.messages import set_pose
from sourceseek.ros.seek_node import SeekNode
from sourceseek.ros.sim_node import ros_time

DT = 0.1


class Bench:
    """A SeekNode on sim time and a driver that publishes its clock, readings and poses."""

    def __init__(self, context, name, **over):
        data = {
            "node_name": name,
            "use_sim_time": True,
            "wait_fraction": 0.2,
            "measurement_timeout": 0.5,
            "design": {"scenario": "tb3-light"},
            "measurement": {"topic": f"/{name}_light", "reliability": "reliable"},
            "pose": {"topic": None},
            "command": {"topic": f"/{name}_cmd"},
        }
        for key, value in over.items():
            data[key] = {**data[key], **value} if isinstance(value, dict) else value
        self.node = SeekNode(parse_seek_config(data), context=context)
        self.driver = rclpy.create_node(f"{name}_driver", context=context)
        self.clock_pub = self.driver.create_publisher(Clock, "/clock", 10)
        m = self.node.config.measurement
        cls = Illuminance if m.type.endswith("Illuminance") else Float32
        self.light = self.driver.create_publisher(cls, m.topic, 10)
        self.odom = self.driver.create_publisher(Odometry, f"/{name}_odom", 10)
        self.states: list[dict[str, float]] = []
        self.driver.create_subscription(
            Float64MultiArray,
            self.node.state_topic,
            lambda msg: self.states.append(
                dict(zip(msg.layout.dim[0].label.split(","), msg.data, strict=True))
            ),
            100,
        )
        self.ex = SingleThreadedExecutor(context=context)
        self.ex.add_node(self.node)
        self.ex.add_node(self.driver)
        assert spin_for(
            self.ex,
            10.0,
            lambda: (
                self.clock_pub.get_subscription_count() > 0
                and self.light.get_subscription_count() > 0
            ),
        )

    def clock(self, t):
        self.clock_pub.publish(Clock(clock=ros_time(t)))
        assert spin_for(
            self.ex, 5.0, lambda: abs(self.node.get_clock().now().nanoseconds * 1e-9 - t) < 1e-9
        )

    def reading(self, value, stamp=None, wait=True):
        before = self.node.timing.reading_wall
        if isinstance(self.light.msg_type(), Illuminance):
            msg = Illuminance(illuminance=value)
            if stamp is not None:
                msg.header.stamp = ros_time(stamp)
        else:
            msg = Float32(data=value)
        self.light.publish(msg)
        if wait:
            assert spin_for(self.ex, 5.0, lambda: self.node.timing.reading_wall != before)

    def pose(self, stamp, yaw=0.0):
        msg = Odometry()
        msg.header.stamp = ros_time(stamp)
        set_pose(msg.pose.pose, 0.0, 0.0, yaw)
        self.odom.publish(msg)
        n = len(self.node._last_stamp)
        spin_for(
            self.ex, 5.0, lambda: self.node.timing.fresh_pose or len(self.node._last_stamp) > n
        )

    def new_states(self, n):
        spin_for(self.ex, 5.0, lambda: len(self.states) >= n)
        spin_for(self.ex, 0.1)
        out = [(round(s["t"], 6), s["measurement_used"], s["dropout_step"]) for s in self.states]
        self.states.clear()
        return out

    def close(self):
        self.ex.shutdown()
        self.node.destroy_node()
        self.driver.destroy_node()


@pytest.fixture
def bench(ros_context, request):
    b = Bench(ros_context, request.node.name.split("[")[0][5:29], **getattr(request, "param", {}))
    yield b
    b.close()


def test_each_reading_steps_at_its_stamp_and_gaps_become_dropouts(bench):
    assert bench.node.timing.tick == "reading"  # a stamped sensor: the default
    bench.clock(1.0)
    bench.reading(0.30, stamp=1.0)
    assert bench.new_states(1) == [(0.0, pytest.approx(0.30), 0.0)]
    bench.reading(0.31, stamp=1.1)  # no clock message needed: the reading is the clock
    assert bench.new_states(1) == [(0.1, pytest.approx(0.31), 0.0)]
    bench.clock(1.12)
    bench.reading(0.34, stamp=1.4)  # 1.2 and 1.3 never came: filled in as dropouts first
    s = bench.new_states(3)
    assert [x[0] for x in s] == [0.2, 0.3, 0.4]
    assert [x[2] for x in s] == [1.0, 1.0, 0.0] and math.isnan(s[0][1])
    assert s[2][1] == pytest.approx(0.34)
    # a reading overdue by more than wait_fraction of a sample: the design steps a dropout
    bench.clock(1.45)
    bench.clock(1.51)
    assert bench.new_states(0) == []  # 1.5 is due, and may still come within the wait ...
    bench.clock(1.55)
    assert bench.new_states(1) == [(0.5, pytest.approx(math.nan, nan_ok=True), 1.0)]
    bench.reading(0.35, stamp=1.5)  # ... it came after its dropout: not stepped twice
    assert bench.new_states(0) == [] and bench.node.timing.late_readings == 1
    bench.reading(0.36, stamp=1.6)
    assert bench.new_states(1) == [(0.6, pytest.approx(0.36), 0.0)]
    assert bench.node.dropout_steps == 3
    # the latency of a reading-driven step is the step's own time: well under a sample
    assert max(bench.node.latencies) < 0.05


def test_jitter_and_jumping_stamps_are_warned_about_and_survived(bench):
    bench.clock(1.0)
    for k, stamp in enumerate((1.0, 1.1, 1.2, 1.26, 1.4)):
        bench.reading(0.3 + 0.01 * k, stamp=stamp)
    bench.new_states(5)
    assert bench.node.timing.jitter_events == 2  # 60 ms and 140 ms apart against 100 ms
    assert any("60.0 ms apart against a sample time of 100 ms" in w for w in bench.node.warnings)
    bench.reading(0.4, stamp=1000.0)  # a sensor clock that jumped: timed by arrival from here
    assert any("reading stamps jumped by +999.000 s" in w for w in bench.node.warnings)
    s = bench.new_states(1)
    assert len(s) == 1 and s[0][1] == pytest.approx(0.4)
    bench.reading(0.41, stamp=1000.1)
    s = bench.new_states(1)
    assert len(s) == 1 and s[0][1] == pytest.approx(0.41)


def test_the_rate_is_checked_against_the_sample_time(bench):
    bench.clock(1.0)
    for k in range(55):  # a 12.5 Hz sensor against a 10 Hz design
        bench.clock(1.0 + 0.08 * k)
        bench.reading(0.3, stamp=1.0 + 0.08 * k)
    assert any(
        "readings come every 0.0800 s but design.sample_time is 0.1 s" in w
        for w in bench.node.warnings
    )


@pytest.mark.parametrize(
    "bench",
    [{"pose": {"topic": "/a_pose_pub_odom", "reliability": "reliable"}}],
    indirect=True,
)
def test_a_pose_published_with_the_reading_is_waited_for_odometry_at_its_rate_is_not(bench):
    bench.odom = bench.driver.create_publisher(Odometry, "/a_pose_pub_odom", 10)
    assert spin_for(bench.ex, 10.0, lambda: bench.odom.get_subscription_count() > 0)
    bench.clock(1.0)
    bench.pose(1.0)
    bench.reading(0.30, stamp=1.0)
    assert len(bench.new_states(1)) == 1
    bench.reading(0.31, stamp=1.1)  # this sample's pose is not in yet: the step waits ...
    assert bench.new_states(0) == []
    bench.pose(1.1, yaw=0.5)  # ... and takes it with the reading
    assert [x[0] for x in bench.new_states(1)] == [0.1]
    assert bench.node._heading == pytest.approx(0.5)
    bench.reading(0.32, stamp=1.2)  # no pose comes: after the wait, the latest pose
    assert bench.new_states(0) == []
    bench.clock(1.25)
    assert [x[0] for x in bench.new_states(1)] == [0.2]
    assert not bench.node.timing.pose_follows
    bench.reading(0.33, stamp=1.3)  # from here on each reading steps at once
    assert [x[0] for x in bench.new_states(1)] == [0.3]


@pytest.mark.parametrize(
    "bench",
    [{"measurement": {"type": "std_msgs/Float32", "reliability": "reliable"}}],
    indirect=True,
)
def test_auto_lets_a_steady_unstamped_sensor_clock_the_design(bench):
    assert bench.node.timing.tick == "timer" and bench.node.timing.deciding
    for k in range(12):  # readings every 0.1 s of node time, between the timer's ticks
        bench.clock(1.02 + 0.1 * k)
        bench.reading(0.3 + 0.001 * k)
    assert bench.node.timing.tick == "reading" and not bench.node.timing.deciding
    s = bench.new_states(11)  # one step per reading, the switch losing none
    assert [x[1] for x in s[-3:]] == [pytest.approx(0.3 + 0.001 * k) for k in (9, 10, 11)]
    assert not any(x[2] for x in s[1:])
    bench.clock(2.22)
    bench.reading(0.5)  # steps at once, without waiting for a tick
    s = bench.new_states(1)
    assert len(s) == 1 and s[0][1] == pytest.approx(0.5)


@pytest.mark.parametrize(
    "bench",
    [{"measurement": {"type": "std_msgs/Float32", "reliability": "reliable"}}],
    indirect=True,
)
def test_auto_keeps_the_timer_for_a_sensor_slower_than_the_sample_time(bench):
    for k in range(12):  # every 0.3 s: three samples per reading
        bench.clock(1.02 + 0.3 * k)
        bench.reading(0.3)
    assert bench.node.timing.tick == "timer" and not bench.node.timing.deciding


def test_a_sensor_faster_than_the_sample_time_is_used_once_a_sample(bench):
    bench.clock(1.0)
    for k in range(61):  # 50 Hz readings, stamped, against a 10 Hz design: 1.2 s of them
        bench.clock(1.0 + 0.02 * k)
        bench.reading(0.3 + 0.001 * k, stamp=1.0 + 0.02 * k)
    s = bench.new_states(13)
    times = [x[0] for x in s]
    # the first reading, then one every 0.1 s: the design keeps its own sample time
    assert times == pytest.approx([0.1 * k for k in range(13)], abs=1e-6)
    assert not any(x[2] for x in s)  # no dropouts
    assert bench.node.timing.skipped_readings == 61 - 13 and bench.node.timing.late_readings == 0
    assert bench.node.timing.jitter_events == 0  # decimation is not jitter
    assert not any("design.sample_time" in w for w in bench.node.warnings)


@pytest.mark.parametrize(
    "bench",
    [{"design": {"name": "robust", "scenario": "tb3-light"}, "measurement": {"delay": 0.2}}],
    indirect=True,
)
def test_a_readings_age_by_its_stamp_reaches_the_design_and_the_diagnostics(bench):
    from sourceseek.kernels import S_AGE

    assert bench.node.controller.params.sensor_delay == 0.2  # measurement.delay
    bench.clock(2.0)
    bench.reading(0.30, stamp=1.7)  # 0.3 s in transport, by the node's own clock
    bench.new_states(1)
    assert bench.node.controller.s[S_AGE] == pytest.approx(0.3)
    values = bench.node.diagnostic_values()
    assert values["reading_age_ms"] == pytest.approx(300.0)
    assert values["sensor_delay_s"] == pytest.approx(0.2)  # the design's own, on top
    bench.reading(0.31, stamp=1.8)
    bench.new_states(1)
    assert bench.node.controller.s[S_AGE] == pytest.approx(0.2)
    # a stamp off the node's clock says nothing of the transport: 0, and said
    bench.reading(0.32, stamp=900.0)
    bench.new_states(1)
    assert bench.node.controller.s[S_AGE] == 0.0
    assert math.isnan(bench.node.diagnostic_values()["reading_age_ms"])
    assert any("off the node's clock" in w for w in bench.node.warnings)


@pytest.mark.parametrize("bench", [{"design": {"name": "robust"}}], indirect=True)
def test_robust_estimates_its_delay_when_the_node_is_not_told_it(bench):
    assert bench.node.controller.params.sensor_delay is None
    assert (
        bench.node.controller.p[__import__("sourceseek.designs.robust").designs.robust.P_ESTIMATE]
        == 1.0
    )
