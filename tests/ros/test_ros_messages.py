# ruff: noqa: E402, I001 - ros_helpers first: it sets the ROS 2 environment and skips without rclpy
"""Messages in and out: readings of every supported type, poses, Twist and TwistStamped."""

from __future__ import annotations

import math

import pytest

from ros_helpers import rclpy, spin_for

from geometry_msgs.msg import PoseStamped, Twist, TwistStamped
from nav_msgs.msg import Odometry
from rclpy.executors import SingleThreadedExecutor
from sensor_msgs.msg import Illuminance
from std_msgs.msg import Float32, Float64, Int32

from sourceseek.ros.config import MEASUREMENT_TYPES, parse_seek_config
from sourceseek.ros.messages import (
    make_reading,
    make_twist,
    message_class,
    pose_of,
    reading_of,
    set_pose,
    twist_of,
    unwrap,
    yaw_of,
)
from sourceseek.ros.seek_node import SeekNode


def test_every_supported_measurement_type_round_trips():
    classes = [message_class(t) for t in MEASUREMENT_TYPES]
    assert classes == [Illuminance, Float32, Float64, Int32]
    assert reading_of(make_reading(Illuminance, 412.5)) == 412.5
    assert reading_of(make_reading(Float32, 0.25)) == 0.25
    assert reading_of(make_reading(Float64, 0.1)) == 0.1
    assert reading_of(make_reading(Int32, 412.6)) == 413.0  # an integer lux sensor


@pytest.mark.parametrize("theta", [0.0, 0.3, -2.0, math.pi - 1e-9, 3.5])
def test_pose_yaw_round_trip(theta):
    for cls in (Odometry, PoseStamped):
        msg = cls()
        set_pose(msg.pose.pose if cls is Odometry else msg.pose, 1.5, -0.25, theta)
        x, y, yaw = pose_of(msg)
        assert (x, y) == (1.5, -0.25)
        assert yaw == pytest.approx(math.remainder(theta, 2 * math.pi), abs=1e-12)
    q = PoseStamped().pose.orientation  # identity
    assert yaw_of(q) == 0.0


def test_unwrap_continues_the_heading_across_pi():
    assert unwrap(None, 3.0) == 3.0
    assert unwrap(3.1, -3.1) == pytest.approx(2 * math.pi - 3.1)  # crossed +pi
    assert unwrap(-3.1 + 4 * math.pi, 3.1) == pytest.approx(3.1 + 2 * math.pi)
    assert unwrap(0.2, 0.1) == pytest.approx(0.1)


def test_twist_and_twist_stamped():
    t = make_twist(Twist, 0.1, -0.5)
    assert twist_of(t) == (0.1, -0.5)
    ts = make_twist(TwistStamped, 0.2, 0.4, frame_id="base_footprint")
    assert twist_of(ts) == (0.2, 0.4) and ts.header.frame_id == "base_footprint"


def test_node_publishes_twist_stamped_when_asked(ros_context):
    cfg = parse_seek_config(
        {
            "node_name": "stamped_under_test",
            "design": {"scenario": "tb3-light"},
            "measurement": {"topic": "/stamped_light", "type": "std_msgs/Float32"},
            "pose": {"topic": None},
            "command": {
                "topic": "/stamped_cmd",
                "type": "geometry_msgs/TwistStamped",
                "frame_id": "base_footprint",
            },
        }
    )
    node = SeekNode(cfg, context=ros_context)
    driver = rclpy.create_node("stamped_driver", context=ros_context)
    got: list[TwistStamped] = []
    driver.create_subscription(TwistStamped, "/stamped_cmd", got.append, 10)
    pub = driver.create_publisher(Float32, "/stamped_light", 10)
    ex = SingleThreadedExecutor(context=ros_context)
    ex.add_node(node)
    ex.add_node(driver)
    try:
        assert spin_for(ex, 5.0, lambda: pub.get_subscription_count() > 0)
        for k in range(10):
            pub.publish(Float32(data=0.3 + 0.01 * k))
            spin_for(ex, 0.1)
        moving = [m for m in got if twist_of(m) != (0.0, 0.0)]
        assert moving and all(m.header.frame_id == "base_footprint" for m in got)
        assert moving[-1].header.stamp.sec > 0  # stamped with the node's clock
    finally:
        ex.shutdown()
        node.destroy_node()
        driver.destroy_node()
