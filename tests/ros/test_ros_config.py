"""The controller node's parameter file, and rosbag2 logs of plain runs: no ROS 2 needed."""

from __future__ import annotations

import math
from pathlib import Path

import pytest
import yaml
from typer.testing import CliRunner

from sourceseek.cli import app
from sourceseek.ros.bag import read_bag, write_run_bag
from sourceseek.ros.config import ConfigError, load_seek_config, parse_seek_config
from sourceseek.scenarios.scenario import load_scenario

EXAMPLES = Path(__file__).parents[2] / "examples" / "ros"


@pytest.mark.filterwarnings("ignore:GekfEsc")  # paper-light: as written
@pytest.mark.parametrize("name", ["tb3-light.yaml", "paper-light.yaml"])
def test_example_parameter_files_load_with_the_scenario_parameters(name):
    cfg = load_seek_config(EXAMPLES / name)
    scenario = {"tb3-light.yaml": "tb3-light", "paper-light.yaml": "paper-light-tb3"}[name]
    assert (
        cfg.make_controller().params.model_dump()
        == load_scenario(scenario).make_controller("gekf").params.model_dump()
    )
    assert cfg.robot.limits() == (0.033, 0.160, 0.22, 2.84)  # Burger
    assert cfg.measurement.type == "sensor_msgs/msg/Illuminance"


def _bad(tmp_path, data) -> str:
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(data))
    with pytest.raises(ConfigError) as info:
        load_seek_config(path)
    return str(info.value)


def test_unknown_key_is_named(tmp_path):
    msg = _bad(tmp_path, {"measurment": {"topic": "/light"}})
    assert "unknown key 'measurment'" in msg
    msg = _bad(tmp_path, {"measurement": {"topik": "/light"}})
    assert "unknown key 'measurement.topik'" in msg


def test_wrong_type_is_named(tmp_path):
    msg = _bad(tmp_path, {"measurement_timeout": "fast"})
    assert "measurement_timeout" in msg and "'fast'" in msg
    msg = _bad(tmp_path, {"measurement_timeout": -1.0})
    assert "measurement_timeout" in msg and "greater than 0" in msg


def test_unsupported_message_type_is_named_with_the_supported_ones(tmp_path):
    msg = _bad(tmp_path, {"measurement": {"type": "std_msgs/String"}})
    assert "measurement.type" in msg and "std_msgs/String" in msg
    assert "sensor_msgs/msg/Illuminance" in msg and "std_msgs/msg/Int32" in msg
    msg = _bad(tmp_path, {"command": {"type": "geometry_msgs/Accel"}})
    assert "command.type" in msg and "geometry_msgs/msg/TwistStamped" in msg


def test_bad_controller_parameter_is_named(tmp_path):
    msg = _bad(tmp_path, {"design": {"dither_frequency": -4.0}})
    assert "dither_frequency" in msg and "-4.0" in msg
    msg = _bad(tmp_path, {"design": {"dither_freq": 4.0}})
    assert "dither_freq" in msg and "known parameters" in msg
    msg = _bad(tmp_path, {"design": {"name": "single-integrator"}})
    assert "holonomic" in msg
    msg = _bad(tmp_path, {"design": {"name": "gekff"}})
    assert "unknown design 'gekff'" in msg
    msg = _bad(tmp_path, {"controller": {"design": "gekf"}})  # not a section of the file
    assert "unknown key 'controller'" in msg and "examples/ros/tb3-light.yaml" in msg


def test_objective_needs_a_pose_and_a_missing_file_is_named(tmp_path):
    msg = _bad(
        tmp_path, {"pose": {"topic": None}, "measurement": {"objective": {"type": "quadratic"}}}
    )
    assert "pose topic" in msg
    with pytest.raises(ConfigError, match="does not exist"):
        load_seek_config(tmp_path / "nope.yaml")
    (tmp_path / "list.yaml").write_text("- 1\n- 2\n")
    with pytest.raises(ConfigError, match="expected a mapping"):
        load_seek_config(tmp_path / "list.yaml")


def test_ros2_params_file_layout_is_unwrapped():
    cfg = parse_seek_config(
        {
            "my_seeker": {
                "ros__parameters": {
                    "measurement": {"type": "std_msgs/Int32"},
                    "design": {"scenario": "tb3-light"},
                }
            }
        }
    )
    assert cfg.node_name == "my_seeker"
    assert cfg.measurement.type == "std_msgs/msg/Int32"  # short form accepted
    assert cfg.sample_time == 0.1  # tb3-light's gekf parameters
    assert parse_seek_config({"/**": {"ros__parameters": {}}}).node_name == "sourceseek_seek"
    with pytest.raises(ConfigError, match="ros__parameters must be a mapping"):
        parse_seek_config({"my_seeker": {"ros__parameters": 5}})


def test_cli_rejects_a_bad_parameter_file_before_any_ros_call(tmp_path):
    path = tmp_path / "bad.yaml"
    path.write_text("measurement:\n  type: std_msgs/msg/Bool\n")
    res = CliRunner().invoke(app, ["ros", "seek", "--params", str(path)])
    assert res.exit_code == 2
    assert "unsupported measurement message type" in res.output


def test_run_writes_a_bag_that_reads_back(tmp_path):
    res = CliRunner().invoke(
        app,
        [
            "run",
            "tb3-light",
            "-c",
            "gekf",
            "--duration",
            "10",
            "--no-plot",
            "--bag",
            str(tmp_path / "bags"),
        ],
    )
    assert res.exit_code == 0, res.output
    bag = read_bag(tmp_path / "bags" / "tb3-light-gekf")
    assert {k: len(v) for k, v in bag.items()} == {
        "/cmd_vel": 101,
        "/light": 101,
        "/odom": 101,
        "/sim/pose": 101,
        "/sourceseek_seek/state": 101,
    }
    sc = load_scenario("tb3-light")
    run = sc.simulate(sc.make_controller("gekf"), duration=10.0)
    stamp, odom = bag["/odom"][50]
    assert stamp == 5_000_000_000
    assert odom.pose.pose.position.x == run["x"][50]
    state = bag["/sourceseek_seek/state"][50][1]
    names = state.layout.dim[0].label.split(",")
    assert state.data[names.index("a")] == run["a"][50]
    with pytest.raises(Exception, match="already exists"):
        write_run_bag(run, tmp_path / "bags" / "tb3-light-gekf")


def test_run_bag_refuses_a_holonomic_design(tmp_path):
    res = CliRunner().invoke(
        app,
        [
            "run",
            "paper-sim",
            "-c",
            "single-integrator",
            "--duration",
            "1",
            "--no-plot",
            "--bag",
            str(tmp_path / "b"),
        ],
    )
    assert res.exit_code == 2 and "holonomic" in res.output


def test_duplicate_keys_and_binary_files_are_refused(tmp_path):
    from sourceseek.ros.config import load_seek_config

    dup = tmp_path / "dup.yaml"
    dup.write_text("design:\n  name: gekf\ndesign:\n  name: durr\n")
    with pytest.raises(ConfigError, match="key 'design' is given twice"):
        load_seek_config(dup)
    # nested and dotted spellings of one key: also twice
    dup.write_text("design:\n  name: gekf\ndesign.name: durr\n")
    with pytest.raises(ConfigError, match="key 'design.name' is given twice"):
        load_seek_config(dup)
    binary = tmp_path / "bin.yaml"
    binary.write_bytes(b"\xff\xfe\x00\x01")
    with pytest.raises(ConfigError, match="not UTF-8 text"):
        load_seek_config(binary)


def test_binary_and_deeply_nested_scenario_files_are_exit_2(tmp_path):
    from typer.testing import CliRunner

    from sourceseek.cli import app

    binary = tmp_path / "bin.toml"
    binary.write_bytes(b"\xff\xfe\x00\x01")
    deep = tmp_path / "deep.toml"
    deep.write_text("a = " + "[" * 50000 + "]" * 50000)
    for path, needle in ((binary, "not UTF-8 text"), (deep, "nested too deeply")):
        res = CliRunner().invoke(app, ["run", str(path), "--no-plot"])
        assert res.exit_code == 2 and needle in " ".join(res.output.split())


@pytest.mark.parametrize(
    ("data", "needle"),
    [
        ({"qos_depth": 2**70}, "qos_depth"),
        ({1: 2}, "key 1 is not text"),
        ({"node_name": "bad name!"}, "not a valid ROS 2 node name"),
        ({"node_name": "n" * 256}, "node name of 256 characters: at most 255"),
        ({"command": {"topic": "no spaces"}}, "not a valid ROS 2 topic name"),
        ({"measurement": {"topic": "//x"}}, "not a valid ROS 2 topic name"),
        ({"measurement_timeout": float("inf")}, "measurement_timeout"),
        ({"measurement": {"offset": float("nan")}}, "measurement.offset"),
    ],
)
def test_bad_node_settings_fail_naming_them(data, needle):
    with pytest.raises(ConfigError, match=needle):
        parse_seek_config(data, "t.yaml")


def test_every_yaml_fragment_in_the_ros_docs_loads():
    """The parameter-file fragments docs/ros.md shows are valid sections of the node's file."""
    import re

    page = (Path(__file__).parents[2] / "docs" / "ros.md").read_text()
    blocks = re.findall(r"```yaml\n(.*?)```", page, re.S)
    assert len(blocks) >= 4
    for block in blocks:
        cfg = parse_seek_config(yaml.safe_load(block))
        assert cfg.node_name == "sourceseek_seek"


def test_a_fence_needs_the_pose_topic_and_a_valid_shape():
    assert parse_seek_config({"fence": {"box": [0, 0, 2, 2]}}).fence is not None
    with pytest.raises(ConfigError, match="fence needs a pose topic"):
        parse_seek_config({"fence": {"box": [0, 0, 2, 2]}, "pose": {"topic": None}})
    with pytest.raises(ConfigError, match="xmin < xmax"):
        parse_seek_config({"fence": {"box": [2, 0, 0, 2]}})


def test_robust_needs_only_its_sample_time_and_the_robot():
    cfg = load_seek_config(EXAMPLES / "robust.yaml")
    assert set(cfg.design.params) == {"sample_time"} and cfg.measurement.scale == 1.0
    ctrl = cfg.make_controller()
    assert ctrl.name == "robust" and ctrl.sample_time == 0.1
    # the preset's limits are the design's own
    assert (ctrl.params.max_speed, ctrl.params.max_turn_rate) == (0.22, 2.84)
    waffle = cfg.model_copy(update={"robot": cfg.robot.model_copy(update={"preset": "waffle_pi"})})
    assert waffle.make_controller().params.max_speed == waffle.robot.limits()[2] == 0.26


def test_a_robot_without_a_preset_round_trips_through_its_parameters():
    from sourceseek.ros.params import config_with

    cfg = parse_seek_config({"robot": {"preset": None}})
    again = config_with(cfg, {})  # what the node does at start with no override
    assert again.robot == cfg.robot and again.robot.limits() == (1.0, 0.0, math.inf, math.inf)
    assert config_with(cfg, {"robot.max_linear": 0.3}).robot.limits()[2] == 0.3
    burger = parse_seek_config({})
    slow = config_with(burger, {"robot.max_linear": 0.1})
    assert slow.robot.limits() == (0.033, 0.16, 0.1, 2.84)
    # a later change elsewhere keeps the limit set before, and leaves the preset's unset
    later = config_with(slow, {"design.adaptation_rate": 0.02})
    assert later.robot.max_linear == 0.1 and later.robot.max_angular is None
