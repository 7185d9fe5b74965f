# ruff: noqa: E402, I001 - ros_helpers first: it sets the ROS 2 environment and skips without rclpy
"""The message conventions of other TurtleBot3 light-seeking code, each mimicked by a publisher:
raw counts as ``std_msgs/Int32`` on ``/light_reading`` at 10 Hz, lux as ``std_msgs/Float32``,
``sensor_msgs/Illuminance`` with the sensor-data QoS, and the TurtleBot3 driver's ``/odom``
(frame ``odom``, child ``base_footprint``). The node's file for each is in docs/ros.md.
"""

from __future__ import annotations

import math

import pytest

from ros_helpers import rclpy, spin_for

from geometry_msgs.msg import Twist
from nav_msgs.msg import Odometry
from rclpy.executors import SingleThreadedExecutor
from rclpy.qos import QoSProfile, qos_profile_sensor_data
from sensor_msgs.msg import Illuminance
from std_msgs.msg import Float32, Int32

from sourceseek.ros.config import parse_seek_config
from sourceseek.ros.seek_node import SeekNode

DT = 0.1  # 10 Hz, as those sensor nodes publish


def _odometry(x, y, yaw):
    """``/odom`` as the TurtleBot3 driver publishes it: frame ``odom``, child
    ``base_footprint``, the heading as a quaternion about z.
    """
    m = Odometry()
    m.header.frame_id = "odom"
    m.child_frame_id = "base_footprint"
    m.pose.pose.position.x, m.pose.pose.position.y = x, y
    m.pose.pose.orientation.z, m.pose.pose.orientation.w = math.sin(yaw / 2), math.cos(yaw / 2)
    return m


def _run(context, measurement, publisher_qos, make_msg, raw, odom=None, seconds=3.0, **extra):
    """A node with ``measurement`` (and an ``/odom`` pose if given); a publisher of ``raw(k)``
    readings; returns the node's last design signals, its commands and the node.
    """
    cfg = parse_seek_config(
        {
            "node_name": "interop_seek",
            "design": {"scenario": "tb3-light"},
            "measurement": measurement,
            "pose": {"topic": "/odom"} if odom else {"topic": None},
            "command": {"topic": "/interop_cmd"},
            "measurement_timeout": 1.0,
            **extra,
        }
    )
    node = SeekNode(cfg, context=context)
    driver = rclpy.create_node("interop_driver", context=context)
    pub = driver.create_publisher(type(make_msg(0)), measurement["topic"], publisher_qos)
    odom_pub = driver.create_publisher(Odometry, "/odom", QoSProfile(depth=10)) if odom else None
    cmds: list[tuple[float, float]] = []
    driver.create_subscription(
        Twist, "/interop_cmd", lambda m: cmds.append((m.linear.x, m.angular.z)), 10
    )
    ex = SingleThreadedExecutor(context=context)
    ex.add_node(node)
    ex.add_node(driver)
    try:
        spin_for(ex, 5.0, lambda: pub.get_subscription_count() > 0)
        for k in range(int(round(seconds / DT))):
            if odom_pub is not None:
                odom_pub.publish(odom(k))
            pub.publish(make_msg(raw(k)))
            spin_for(ex, DT)
        return dict(node.controller.signals), cmds, node
    finally:
        ex.shutdown()
        node.destroy_node()
        driver.destroy_node()


def test_raw_counts_as_int32_on_light_reading(ros_context):
    """A 10-bit ADC's counts (``Int32`` on ``/light_reading``, default reliable QoS): with
    ``scale`` and ``offset`` the design sees the calibrated reading.
    """
    counts = lambda k: 300 + (k % 5)  # noqa: E731
    sig, cmds, _ = _run(
        ros_context,
        {"topic": "/light_reading", "type": "std_msgs/Int32", "scale": 1 / 1023, "offset": 0.01},
        QoSProfile(depth=10),
        lambda v: Int32(data=int(v)),
        counts,
    )
    last = counts(int(round(3.0 / DT)) - 1)
    assert sig["measurement"] == pytest.approx(last / 1023 + 0.01, abs=2 / 1023)
    # the node ticks on its own timer: a tick that finds no new reading is a dropout, a few at
    # most when the publisher keeps the same 10 Hz
    assert sig["dropouts"] <= 3
    assert len(cmds) >= 20 and all(math.isfinite(v) for c in cmds for v in c)


def test_lux_as_float32(ros_context):
    sig, cmds, _ = _run(
        ros_context,
        {"topic": "/lux", "type": "std_msgs/Float32", "scale": 0.001},
        QoSProfile(depth=10),
        lambda v: Float32(data=float(v)),
        lambda k: 420.0 + k,
    )
    assert sig["measurement"] == pytest.approx(0.001 * (420.0 + 29), abs=0.0015)
    assert len(cmds) >= 20


def test_illuminance_with_the_sensor_data_qos(ros_context):
    """A best-effort publisher (``qos_profile_sensor_data``) is heard: the node's input is
    best effort too.
    """

    def msg(v):
        m = Illuminance()
        m.illuminance = float(v)
        m.header.frame_id = "light_sensor"
        return m

    sig, cmds, _ = _run(
        ros_context,
        {"topic": "/illuminance", "type": "sensor_msgs/msg/Illuminance", "scale": 0.001},
        qos_profile_sensor_data,
        msg,
        lambda k: 500.0,
    )
    assert sig["measurement"] == pytest.approx(0.5)
    assert len(cmds) >= 20


def test_the_turtlebot3_drivers_odometry(ros_context):
    """``/odom`` as the TurtleBot3 driver publishes it (frame ``odom``, child
    ``base_footprint``): the node takes the heading from its quaternion.
    """
    yaw = 0.7

    def odom(k):
        return _odometry(0.01 * k, 0.0, yaw)

    _, cmds, node = _run(
        ros_context,
        {"topic": "/light_reading", "type": "std_msgs/Int32", "scale": 1 / 1023},
        QoSProfile(depth=10),
        lambda v: Int32(data=int(v)),
        lambda k: 300 + k,
        odom=odom,
    )
    assert node._heading == pytest.approx(yaw)
    assert len(cmds) >= 20


def test_the_fence_turns_the_robot_back_at_its_edge(ros_context):
    """The node's fence acts on the reported pose: at the box's edge, heading out, no command
    leaves the box within a sample; the ones that would are turns in place, counted.
    """

    def odom(k):
        return _odometry(0.999, 0.5, 0.0)  # heading +x: out of the box

    _, cmds, node = _run(
        ros_context,
        {"topic": "/light_reading", "type": "std_msgs/Int32", "scale": 1 / 1023},
        QoSProfile(depth=10),
        lambda v: Int32(data=int(v)),
        lambda k: 300 + 3 * k,
        odom=odom,
        fence={"box": [0.0, 0.0, 1.0, 1.0]},
    )
    dt = node.dt
    assert cmds and all(0.999 + v * dt <= 1.0 + 1e-12 for v, _ in cmds)  # none leaves the box
    assert (0.0, 1.0) in cmds  # the fence's turn back inside, at its 1 rad/s
    assert node.fence_replaced > 0
