"""ROS 2 front end: the controller node for a real robot and the simulated robot node.

``config`` (the parameter file) needs no ROS 2; the nodes need rclpy and the message packages,
from a ROS 2 install (Humble, Jazzy, ...) or ``pip install "sourceseek[ros]"``. :func:`require`
turns their absence into an error that says how to get them.
"""

from __future__ import annotations

from ..errors import SourceseekError

INSTALL_HINT = (
    "ROS 2's Python packages (rclpy, std_msgs, geometry_msgs, sensor_msgs, nav_msgs, "
    "std_srvs, rosgraph_msgs, rcl_interfaces, visualization_msgs, diagnostic_msgs) are not "
    "importable: on a robot, source the ROS 2 "
    "install (e.g. `source /opt/ros/jazzy/setup.bash`); elsewhere "
    '`pip install "sourceseek[ros]"`'
)


def available() -> bool:
    """Rclpy and the message packages import."""
    try:
        require()
    except SourceseekError:
        return False
    return True


def require() -> None:
    """Raise a :class:`SourceseekError` with the install hint unless ROS 2 is importable."""
    try:
        import diagnostic_msgs.msg  # noqa: F401
        import geometry_msgs.msg  # noqa: F401
        import nav_msgs.msg  # noqa: F401
        import rcl_interfaces.msg  # noqa: F401
        import rclpy  # noqa: F401
        import rosgraph_msgs.msg  # noqa: F401
        import sensor_msgs.msg  # noqa: F401
        import std_msgs.msg  # noqa: F401
        import std_srvs.srv  # noqa: F401
        import visualization_msgs.msg  # noqa: F401
    except ImportError as exc:
        raise SourceseekError(f"{INSTALL_HINT} ({exc})") from None
