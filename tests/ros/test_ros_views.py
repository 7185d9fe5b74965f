# ruff: noqa: E402, I001 - ros_helpers first: it sets the ROS 2 environment and skips without rclpy
"""The controller node's live views: markers (path, gradient arrow, dither ring, fence, state),
the path, and ``/diagnostics`` (state, reading rate, latency, counters), published and in the bag.
"""

from __future__ import annotations

import math
import time

from ros_helpers import rclpy, spin_for

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Path as PathMsg
from rclpy.executors import SingleThreadedExecutor
from std_msgs.msg import Float32
from visualization_msgs.msg import Marker, MarkerArray

from sourceseek.ros.bag import read_bag
from sourceseek.ros.config import parse_seek_config
from sourceseek.ros.messages import set_pose
from sourceseek.ros.seek_node import SeekNode
from sourceseek.ros.views import MARKER_IDS


def test_markers_path_and_diagnostics_are_published_and_bagged(ros_context, tmp_path):
    cfg = parse_seek_config(
        {
            "node_name": "views_under_test",
            "design": {"scenario": "tb3-light"},
            "measurement": {"topic": "/views_light", "type": "std_msgs/Float32"},
            "pose": {"topic": "/views_pose", "type": "geometry_msgs/PoseStamped"},
            "command": {"topic": "/views_cmd"},
            "tick": "reading",
            "view_rate": 10.0,
            "fence": {"box": [-2.0, -1.0, 2.0, 1.0]},
        }
    )
    node = SeekNode(cfg, context=ros_context, bag=tmp_path / "bag")
    driver = rclpy.create_node("views_driver", context=ros_context)
    light = driver.create_publisher(Float32, "/views_light", 10)
    pose = driver.create_publisher(PoseStamped, "/views_pose", 10)
    got: dict[str, list] = {"markers": [], "path": [], "diag": []}
    driver.create_subscription(MarkerArray, "/views_under_test/markers", got["markers"].append, 10)
    driver.create_subscription(PathMsg, "/views_under_test/path", got["path"].append, 10)
    driver.create_subscription(DiagnosticArray, "/diagnostics", got["diag"].append, 10)
    ex = SingleThreadedExecutor(context=ros_context)
    ex.add_node(node)
    ex.add_node(driver)
    try:
        assert spin_for(ex, 10.0, lambda: light.get_subscription_count() > 0)
        sent: list[float] = []
        for k in range(25):  # a robot driving along x at 0.1 m/s, readings at 10 Hz
            msg = PoseStamped()
            msg.header.frame_id = "map"
            msg.header.stamp = node.get_clock().now().to_msg()
            set_pose(msg.pose, 0.01 * k, 0.0, 0.0)
            pose.publish(msg)
            spin_for(ex, 0.005)
            light.publish(Float32(data=0.3 + 0.01 * k))
            sent.append(time.monotonic())
            spin_for(ex, 0.1)
        assert spin_for(ex, 5.0, lambda: len(got["diag"]) >= 2 and got["markers"] and got["path"])
        by_id = {m.id: m for m in got["markers"][-1].markers}
        assert set(by_id) == set(MARKER_IDS.values())
        path = by_id[MARKER_IDS["path"]]
        assert path.type == Marker.LINE_STRIP and path.header.frame_id == "map"
        assert len(path.points) >= 10 and path.points[-1].x > 0.1
        fence = by_id[MARKER_IDS["fence"]]
        assert [(p.x, p.y) for p in fence.points] == [
            (-2.0, -1.0),
            (2.0, -1.0),
            (2.0, 1.0),
            (-2.0, 1.0),
            (-2.0, -1.0),
        ]
        arrow = by_id[MARKER_IDS["gradient"]]  # gekf estimates a gradient: drawn from the robot
        assert arrow.action == Marker.ADD and len(arrow.points) == 2
        assert math.hypot(arrow.points[0].x - 0.24, arrow.points[0].y) < 0.05
        ring = by_id[MARKER_IDS["dither"]]
        radius = math.hypot(ring.points[0].x - arrow.points[0].x, ring.points[0].y)
        assert radius > 0 and len(ring.points) > 10
        assert by_id[MARKER_IDS["state"]].text == "seeking"
        assert len(got["path"][-1].poses) == len(path.points)

        # a status of the run while the readings came (once a second; the first has no rate)
        status = got["diag"][-1].status[0]
        values = {kv.key: kv.value for kv in status.values}
        assert status.level == DiagnosticStatus.OK and status.message == "seeking"
        assert values["design"] == "gekf" and values["tick"] == "reading"
        # the rate the readings really came at (a loaded machine publishes slower than 10 Hz)
        actual = (len(sent) - 1) / (sent[-1] - sent[0])
        assert 0.5 * actual < float(values["reading_rate_hz"]) < 1.5 * actual
        assert float(values["latency_p99_ms"]) < 100.0
        # (the readings come on wall time: a loaded machine may hold one past its sample)
        assert int(values["readings"]) >= 5 and int(values["dropout_steps"]) <= 3

        # the sensor goes quiet: a safety stop, said with its reason
        assert spin_for(ex, 3.0, lambda: "safety stop" in got["diag"][-1].status[0].message)
        (status,) = got["diag"][-1].status
        assert status.level == DiagnosticStatus.WARN and "no valid measurement" in status.message
        values = {kv.key: kv.value for kv in status.values}
        assert values["readings"] == "25" and int(values["dropout_steps"]) >= 1
    finally:
        ex.shutdown()
        node.destroy_node()
        driver.destroy_node()
    topics = set(read_bag(tmp_path / "bag"))
    assert {"/views_under_test/markers", "/views_under_test/path", "/diagnostics"} <= topics


def test_the_foxglove_layout_shows_what_the_node_publishes_by_default(ros_context):
    import json
    import re
    from pathlib import Path

    from sourceseek.ros.sim_node import SimNode
    from sourceseek.ros.telemetry import NODE_SIGNALS
    from sourceseek.scenarios.scenario import load_scenario, parse_scenario

    layout = json.loads(
        (Path(__file__).parents[2] / "docs" / "assets" / "foxglove-layout.json").read_text()
    )
    data = load_scenario("tb3-room").model_dump(mode="json", exclude_none=True)
    data["lidar"] = {"preset": "lds-01"}
    published = set()
    # the controller's topics, and the simulated robot's world and scan (a real TurtleBot3's
    # driver publishes /scan)
    for node in (
        SeekNode(parse_seek_config({}), context=ros_context),  # every default
        SimNode(parse_scenario(data), context=ros_context),
    ):
        try:
            published |= {
                name
                for name, _ in node.get_publisher_names_and_types_by_node(
                    node.get_name(), node.get_namespace()
                )
            }
        finally:
            node.destroy_node()
    text = json.dumps(layout["configById"])
    shown = set(re.findall(r'"(/[a-z_/]+?)(?:\.[a-z_\[\]0-9.]+)?"', text))
    shown -= {"/odom"}  # the robot's own odometry, hidden by default
    assert shown and shown <= published, shown - published
    # the reading plot is the state's measurement_used column
    assert "/sourceseek_seek/state.data[1]" in text and NODE_SIGNALS[1] == "measurement_used"
