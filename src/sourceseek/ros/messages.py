"""ROS 2 messages in and out: readings, poses and velocity commands as plain numbers.

Needs the message packages (``rclpy`` and the ``*_msgs`` Python packages, from a ROS 2 install or
``pip install sourceseek[ros]``); nothing here depends on which.
"""

from __future__ import annotations

import importlib
import math
from typing import Any


def message_class(full_type: str) -> type:
    """``"sensor_msgs/msg/Illuminance"`` -> the class ``sensor_msgs.msg.Illuminance``."""
    pkg, sub, name = full_type.split("/")
    return getattr(importlib.import_module(f"{pkg}.{sub}"), name)


def reading_of(msg: Any) -> float:
    """The number a measurement message carries (lux, or the ``data`` of a std_msgs number)."""
    value = msg.illuminance if hasattr(msg, "illuminance") else msg.data
    return float(value)


def make_reading(cls: type, value: float, stamp: Any = None, frame_id: str = "light_sensor"):
    """A measurement message of class ``cls`` carrying ``value`` (an Int32 gets it rounded)."""
    msg = cls()
    if hasattr(msg, "illuminance"):
        msg.illuminance = float(value)
        if stamp is not None:
            msg.header.stamp = stamp
        msg.header.frame_id = frame_id
    elif isinstance(msg.data, int):
        msg.data = int(round(value))
    else:
        msg.data = float(value)
    return msg


def yaw_of(q: Any) -> float:
    """Heading (rad) of a quaternion about z (the robot's yaw; roll and pitch ignored)."""
    return math.atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z))


def pose_of(msg: Any) -> tuple[float, float, float]:
    """``(x, y, yaw)`` of an ``Odometry`` or a ``PoseStamped``."""
    pose = msg.pose.pose if hasattr(msg, "child_frame_id") else msg.pose
    return float(pose.position.x), float(pose.position.y), yaw_of(pose.orientation)


def set_pose(pose: Any, x: float, y: float, theta: float) -> None:
    """Fill a ``geometry_msgs/Pose`` with a planar pose."""
    pose.position.x, pose.position.y, pose.position.z = float(x), float(y), 0.0
    pose.orientation.x = pose.orientation.y = 0.0
    pose.orientation.z, pose.orientation.w = math.sin(theta / 2.0), math.cos(theta / 2.0)


def make_twist(cls: type, v: float, omega: float, stamp: Any = None, frame_id: str = "base_link"):
    """A ``Twist`` (or ``TwistStamped``) with forward speed ``v`` and turn rate ``omega``."""
    msg = cls()
    twist = msg.twist if hasattr(msg, "header") else msg
    if hasattr(msg, "header"):
        if stamp is not None:
            msg.header.stamp = stamp
        msg.header.frame_id = frame_id
    twist.linear.x = float(v)
    twist.angular.z = float(omega)
    return msg


def twist_of(msg: Any) -> tuple[float, float]:
    """``(v, omega)`` of a ``Twist`` or ``TwistStamped``."""
    twist = msg.twist if hasattr(msg, "header") else msg
    return float(twist.linear.x), float(twist.angular.z)


def unwrap(previous: float | None, wrapped: float) -> float:
    """The heading continued from ``previous`` (a pose message gives it in (-pi, pi])."""
    if previous is None or not math.isfinite(previous):
        return wrapped
    return previous + math.remainder(wrapped - previous, 2.0 * math.pi)


def make_scan(
    cls: type, scans: Any, i: int, stamp: Any, scan_time: float, frame_id: str = "base_scan"
):
    """Scan ``i`` of a :class:`~sourceseek.world.lidar.Scans` as a ``sensor_msgs/LaserScan``,
    as the TurtleBot3's drivers fill it (beam ``k`` at ``angle_min + k * angle_increment``).
    """
    msg = cls()
    n = int(scans.count[i])
    msg.header.stamp, msg.header.frame_id = stamp, frame_id
    msg.angle_min = float(scans.angle_min[i])
    msg.angle_increment = float(scans.increment[i])
    msg.angle_max = float(scans.angle_min[i] + (n - 1) * scans.increment[i])
    msg.scan_time = float(scan_time)
    msg.time_increment = float(scan_time / n)
    msg.range_min, msg.range_max = float(scans.range_min), float(scans.range_max)
    msg.ranges = [float(r) for r in scans.ranges[i, :n]]
    return msg
