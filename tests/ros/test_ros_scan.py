# ruff: noqa: E402, I001 - ros_helpers first: it sets the ROS 2 environment and skips without rclpy
"""The simulated robot's ``/scan``: what an LDS-01 driver would publish, beam for beam the scan
the plain simulator casts from the pose the node reports, and on the room's walls.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

import ros_helpers  # noqa: F401 - sets the ROS 2 environment; skips without rclpy

from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile
from geometry_msgs.msg import PoseStamped
from sensor_msgs.msg import LaserScan
from visualization_msgs.msg import MarkerArray

from sourceseek.ros.config import load_seek_config
from sourceseek.ros.messages import yaw_of
from sourceseek.ros.seek_node import SeekNode
from sourceseek.ros.sim_node import OBSTACLES_TOPIC, SCAN_TOPIC, SimNode
from sourceseek.scenarios.scenario import load_scenario, parse_scenario

EXAMPLE = Path(__file__).parents[2] / "examples" / "ros" / "tb3-light.yaml"


def test_scan_beams_match_the_geometry(ros_context):
    data = load_scenario("tb3-room").model_dump(mode="json", exclude_none=True)
    data["lidar"] = {"preset": "lds-01"}
    sc = parse_scenario(data)
    scans, poses, worlds = [], {}, []
    listener = Node("scan_listener", context=ros_context)
    listener.create_subscription(LaserScan, SCAN_TOPIC, scans.append, 50)
    listener.create_subscription(
        PoseStamped,
        "/sim/pose",
        lambda m: poses.__setitem__(
            (m.header.stamp.sec, m.header.stamp.nanosec),
            (m.pose.position.x, m.pose.position.y, yaw_of(m.pose.orientation)),
        ),
        50,
    )
    latched = QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL)
    listener.create_subscription(MarkerArray, OBSTACLES_TOPIC, worlds.append, latched)
    seek = SeekNode(load_seek_config(EXAMPLE), context=ros_context)
    sim = SimNode(sc, context=ros_context, duration=3.0)
    ex = SingleThreadedExecutor(context=ros_context)
    for node in (listener, seek, sim):
        ex.add_node(node)
    try:
        while sim.run_step(ex):
            pass
        ros_helpers.spin_for(ex, 0.5)
    finally:
        ex.shutdown()
        for node in (sim, seek, listener):
            node.destroy_node()
    assert 14 <= len(scans) <= 16  # 5 Hz for 3 s
    assert len(worlds) == 1 and len(worlds[0].markers) == len(sc.built_obstacles())
    lidar = sc.lidar.build(sc.robot.build())
    walls = sc.built_obstacles()
    for j, msg in enumerate(scans):
        assert msg.header.frame_id == "base_scan"
        assert (msg.range_min, msg.range_max) == (pytest.approx(0.12), pytest.approx(3.5))
        assert len(msg.ranges) == 360 and msg.angle_min == 0.0
        assert msg.angle_increment == pytest.approx(math.radians(1.0))
        pose = poses[(msg.header.stamp.sec, msg.header.stamp.nanosec)]
        expected = lidar.scan_at(walls, pose, index=j, seed=sc.seed).ranges[0]
        # the scan the simulator casts from that pose (float32 on the wire)
        np.testing.assert_allclose(np.array(msg.ranges), expected, rtol=1e-6, atol=1e-7)
        # and each return is on an outline, within five standard deviations (5400 beams)
        r = np.array(msg.ranges)
        keep = r > 0
        a = pose[2] + msg.angle_min + np.arange(360)[keep] * msg.angle_increment
        ox = pose[0] - 0.032 * math.cos(pose[2])
        oy = pose[1] - 0.032 * math.sin(pose[2])
        for rk, ak in zip(r[keep], a, strict=True):
            gap = abs(walls.clearance(ox + rk * math.cos(ak), oy + rk * math.sin(ak)))
            assert gap <= 5 * lidar.std(rk) + 0.002
