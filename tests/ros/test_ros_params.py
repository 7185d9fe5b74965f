# ruff: noqa: E402, I001 - ros_helpers first: it sets the ROS 2 environment and skips without rclpy
"""The controller node's settings as ROS 2 parameters, through the parameter services a client
node (``ros2 param``) calls: listed, described, got and set during a run, a bad value refused
with the reason; and set at start by ``--ros-args`` (``-p``, ``--params-file``) over the file.
"""

from __future__ import annotations

import math

import pytest

from ros_helpers import rclpy, spin_for

from rcl_interfaces.msg import Parameter as ParameterMsg
from rcl_interfaces.msg import ParameterType, ParameterValue
from rcl_interfaces.srv import (
    DescribeParameters,
    GetParameters,
    ListParameters,
    SetParameters,
)
from geometry_msgs.msg import Twist
from rclpy.executors import SingleThreadedExecutor
from std_msgs.msg import Float32

from sourceseek.ros.config import ConfigError, parse_seek_config
from sourceseek.ros.seek_node import SeekNode

NAME = "param_under_test"


def _config(**over):
    data = {
        "node_name": NAME,
        "design": {"scenario": "tb3-light", "sample_time": 0.05},
        "measurement": {"topic": "/param_light", "type": "std_msgs/Float32"},
        "pose": {"topic": None},
        "command": {"topic": "/param_cmd"},
        "tick": "reading",
    }
    data.update(over)
    return parse_seek_config(data)


class Client:
    """What ``ros2 param`` does: calls the node's parameter services."""

    def __init__(self, context, node):
        self.node = node
        self.me = rclpy.create_node("param_client", context=context)
        self.ex = SingleThreadedExecutor(context=context)
        self.ex.add_node(node)
        self.ex.add_node(self.me)
        self.clients = {
            kind: self.me.create_client(srv, f"/{NAME}/{kind}")
            for kind, srv in (
                ("list_parameters", ListParameters),
                ("get_parameters", GetParameters),
                ("set_parameters", SetParameters),
                ("describe_parameters", DescribeParameters),
            )
        }
        assert spin_for(
            self.ex, 10.0, lambda: all(c.service_is_ready() for c in self.clients.values())
        )

    def call(self, kind, request):
        future = self.clients[kind].call_async(request)
        assert spin_for(self.ex, 10.0, future.done)
        return future.result()

    def names(self):
        return list(self.call("list_parameters", ListParameters.Request()).result.names)

    def get(self, *names):
        values = self.call("get_parameters", GetParameters.Request(names=list(names))).values
        return [_plain(v) for v in values]

    def set(self, name, value):
        msg = ParameterMsg(name=name, value=_value(value))
        (result,) = self.call("set_parameters", SetParameters.Request(parameters=[msg])).results
        return result

    def describe(self, name):
        req = DescribeParameters.Request(names=[name])
        return self.call("describe_parameters", req).descriptors[0]

    def close(self):
        self.ex.shutdown()
        self.me.destroy_node()
        self.node.destroy_node()


def _value(v):
    if isinstance(v, bool):
        return ParameterValue(type=ParameterType.PARAMETER_BOOL, bool_value=v)
    if isinstance(v, int):
        return ParameterValue(type=ParameterType.PARAMETER_INTEGER, integer_value=v)
    if isinstance(v, float):
        return ParameterValue(type=ParameterType.PARAMETER_DOUBLE, double_value=v)
    if isinstance(v, str):
        return ParameterValue(type=ParameterType.PARAMETER_STRING, string_value=v)
    return ParameterValue(type=ParameterType.PARAMETER_DOUBLE_ARRAY, double_array_value=list(v))


def _plain(v):
    return {
        ParameterType.PARAMETER_BOOL: lambda: v.bool_value,
        ParameterType.PARAMETER_INTEGER: lambda: v.integer_value,
        ParameterType.PARAMETER_DOUBLE: lambda: v.double_value,
        ParameterType.PARAMETER_STRING: lambda: v.string_value,
        ParameterType.PARAMETER_DOUBLE_ARRAY: lambda: list(v.double_array_value),
    }[v.type]()


@pytest.fixture
def client(ros_context):
    c = Client(ros_context, SeekNode(_config(), context=ros_context))
    yield c
    c.close()


def test_every_setting_is_listed_with_its_value_and_descriptor(client):
    names = set(client.names())
    design = client.node.controller.params
    assert {f"design.{n}" for n in type(design).model_fields} <= names
    assert {
        "design.name",
        "design.scenario",
        "robot.max_linear",
        "measurement.topic",
        "measurement.scale",
        "pose.topic",
        "fence.box",
        "fence.polygon",
        "tick",
        "measurement_timeout",
        "use_sim_time",
    } <= names
    assert client.get(
        "design.name", "design.adaptation_rate", "robot.max_linear", "pose.topic"
    ) == [
        "gekf",
        pytest.approx(design.adaptation_rate),
        pytest.approx(0.22),  # the Burger preset, in effect
        "",  # no pose topic
    ]
    topic = client.describe("measurement.topic")
    assert topic.read_only and "topic" in topic.description
    rate = client.describe("design.adaptation_rate")
    assert not rate.read_only and "> 0" in rate.additional_constraints
    assert "adaptation rate" in rate.description
    gate = client.describe("design.spike_gate")  # a closed range: a ROS 2 range too
    assert gate.floating_point_range[0].from_value == 0.0
    assert gate.floating_point_range[0].to_value == 1e6


def test_a_good_value_applies_at_the_next_sample_and_a_bad_one_is_refused(client):
    node = client.node
    pub = client.me.create_publisher(Float32, "/param_light", 10)
    cmds: list[float] = []
    client.me.create_subscription(Twist, "/param_cmd", lambda m: cmds.append(m.linear.x), 10)
    assert spin_for(client.ex, 5.0, lambda: pub.get_subscription_count() > 0)

    bad = client.set("design.adaptation_rate", -1.0)
    assert not bad.successful
    assert "adaptation_rate" in bad.reason and "> 0" in bad.reason
    assert node.controller.params.adaptation_rate == pytest.approx(0.03)  # unchanged
    assert client.get("design.adaptation_rate") == [pytest.approx(0.03)]

    ok = client.set("design.adaptation_rate", 0.02)
    assert ok.successful, ok.reason
    assert node.controller.params.adaptation_rate == 0.02
    assert client.get("design.adaptation_rate") == [0.02]

    ro = client.set("measurement.topic", "/elsewhere")
    assert not ro.successful and "read-only" in ro.reason
    typed = client.set("design.adaptation_rate", 1)  # an integer for a double
    assert not typed.successful and "type" in typed.reason.lower()
    unknown = client.set("design.adaptaton_rate", 0.1)
    assert not unknown.successful
    cross = client.set("fence.polygon", [0.0, 0.0, 1.0])  # odd count: refused by the rules
    assert not cross.successful and "pairs" in cross.reason
    for hostile in (math.nan, math.inf, -math.inf):
        assert not client.set("design.adaptation_rate", hostile).successful
    # an unset limit (NaN) falls back to the preset's, never to no limit at all
    assert client.set("robot.max_linear", math.nan).successful
    assert node.limits[2] == 0.22

    # a limit set during the run holds from the next command on
    assert client.set("robot.max_linear", 0.05).successful
    for k in range(40):
        pub.publish(Float32(data=0.3 + 0.2 * math.sin(0.7 * k)))
        spin_for(client.ex, 0.02)
    assert spin_for(client.ex, 5.0, lambda: len(cmds) >= 20)
    assert max(abs(v) for v in cmds) <= 0.05 + 1e-12
    assert node.limits[2] == 0.05


def test_ros_args_override_the_file_at_start(ros_context, tmp_path):
    params_file = tmp_path / "over.yaml"
    params_file.write_text(
        f"{NAME}:\n  ros__parameters:\n    design:\n      objective_gain: 7.5\n"
        "    measurement:\n      scale: 2.0\n"
    )
    node = SeekNode(
        _config(),
        context=ros_context,
        cli_args=[
            "--ros-args",
            "--params-file",
            str(params_file),
            "-p",
            "design.adaptation_rate:=0.02",
            "-p",
            "robot.max_linear:=0.1",
        ],
    )
    try:
        p = node.controller.params
        assert (p.adaptation_rate, p.objective_gain) == (0.02, 7.5)
        assert node.config.measurement.scale == 2.0 and node.limits[2] == 0.1
        assert node.get_parameter("design.objective_gain").value == 7.5
    finally:
        node.destroy_node()
    for args, expected in (
        (["-p", "design.adaptaton_rate:=0.02"], "did you mean design.adaptation_rate"),
        (["-p", "design.adaptation_rate:=-1.0"], "adaptation_rate"),
        (["-p", "measurement_timeout:=fast"], "measurement_timeout"),
    ):
        with pytest.raises(ConfigError, match=expected) as info:
            SeekNode(_config(), context=ros_context, cli_args=["--ros-args", *args])
        assert NAME in str(info.value)


def test_the_command_line_takes_ros_args_and_refuses_a_bad_one_with_exit_2(ros_context):
    import subprocess
    import sys
    from pathlib import Path

    example = Path(__file__).parents[2] / "examples" / "ros" / "tb3-light.yaml"
    cli = [sys.executable, "-m", "sourceseek.cli", "ros", "seek"]
    bad = subprocess.run(
        [*cli, "--ros-args", "--params-file", str(example), "-p", "design.adaptaton_rate:=0.1"],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert bad.returncode == 2
    assert "did you mean design.adaptation_rate" in " ".join(bad.stderr.split())
    stray = subprocess.run([*cli, "-p", "x:=1"], capture_output=True, text=True, timeout=60)
    assert stray.returncode == 2 and "follow --ros-args" in " ".join(stray.stderr.split())

    proc = subprocess.Popen(
        [
            *cli,
            "--ros-args",
            "--params-file",
            str(example),
            "-r",
            f"__node:={NAME}",
            "-p",
            "design.adaptation_rate:=0.02",
            "-p",
            "use_sim_time:=false",
        ],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    try:
        # renamed, the node takes -p (for every node) but not the file's sourceseek_seek section
        node = rclpy.create_node("cli_probe", context=ros_context)
        ex = SingleThreadedExecutor(context=ros_context)
        ex.add_node(node)
        get = node.create_client(GetParameters, f"/{NAME}/get_parameters")
        assert spin_for(ex, 30.0, get.service_is_ready)
        future = get.call_async(
            GetParameters.Request(names=["design.adaptation_rate", "use_sim_time", "design.name"])
        )
        assert spin_for(ex, 10.0, future.done)
        assert [_plain(v) for v in future.result().values] == [0.02, False, "gekf"]
        ex.shutdown()
        node.destroy_node()
    finally:
        proc.send_signal(2)
        proc.wait(timeout=20)


def test_a_live_fence_is_set_switched_and_cleared_through_the_service(ros_context):
    node = SeekNode(_config(pose={"topic": "/param_odom"}), context=ros_context)
    client = Client(ros_context, node)
    assert node.fence is None
    assert client.set("fence.box", [0.0, 0.0, 2.0, 2.0]).successful
    assert node.fence is not None and len(node.fence.polygon) == 4
    switched = client.set("fence.polygon", [0.0, 0.0, 3.0, 0.0, 1.5, 3.0])
    assert switched.successful, switched.reason
    assert len(node.fence.polygon) == 3 and client.get("fence.box") == [[]]
    star = [1.0, 0.0, -0.81, 0.59, 0.31, -0.95, 0.31, 0.95, -0.81, -0.59]
    crossed = client.set("fence.polygon", star)
    assert not crossed.successful and "edges crossing nowhere" in crossed.reason
    assert len(node.fence.polygon) == 3  # unchanged
    cleared = client.set("fence.polygon", [])
    assert cleared.successful, cleared.reason
    assert node.fence is None
    for bad in (math.inf, -math.inf, 1e300):
        refused = client.set("robot.max_linear", bad)
        assert not refused.successful and "max_linear" in refused.reason
    client.close()
