# ruff: noqa: E402, I001 - ros_helpers first: it sets the ROS 2 environment and skips without rclpy
"""The whole ROS 2 loop as separate processes on loopback: the simulated robot and the controller
node on sim time, and the controller node's shutdown under SIGINT and SIGTERM.
"""

from __future__ import annotations

import json
import math
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml

from ros_helpers import rclpy, spin_for

from geometry_msgs.msg import Twist
from rclpy.executors import SingleThreadedExecutor
from std_msgs.msg import Float32

from sourceseek.ros.bag import read_bag
from sourceseek.scenarios.scenario import load_scenario

EXAMPLE = Path(__file__).parents[2] / "examples" / "ros" / "tb3-light.yaml"


def _patient(folder: Path) -> Path:
    """The example's parameters with a watchdog that a loaded test machine cannot trip (these
    tests compare runs sample for sample; the watchdog has its own test).
    """
    params = yaml.safe_load(EXAMPLE.read_text())["sourceseek_seek"]["ros__parameters"]
    params["watchdog_timeout"] = 30.0
    path = folder / "patient.yaml"
    path.write_text(yaml.safe_dump(params))
    return path


CLI = [sys.executable, "-m", "sourceseek.cli"]


def _stop(proc: subprocess.Popen, sig=signal.SIGINT, timeout=20.0) -> str:
    if proc.poll() is None:
        proc.send_signal(sig)
    try:
        out, _ = proc.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        proc.kill()
        out, _ = proc.communicate()
    return out


@pytest.fixture(scope="module")
def ros_run(tmp_path_factory):
    """``sourceseek ros seek`` and ``sourceseek ros sim tb3-light`` (lock-step, sim time) as two
    processes, each writing a bag; the sim writes its metrics.
    """
    d = tmp_path_factory.mktemp("ros_e2e")
    seek = subprocess.Popen(
        [*CLI, "ros", "seek", "--params", str(_patient(d)), "--bag", str(d / "seek_bag")],
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
    )
    runs = {"1": [], "2": ["--seed", "1", "--duration", "60"]}  # the second: a restart
    try:
        sims = [
            subprocess.run(
                [
                    *CLI,
                    "ros",
                    "sim",
                    "tb3-light",
                    "--bag",
                    str(d / f"sim_bag{k}"),
                    "--summary",
                    str(d / f"summary{k}.json"),
                    *extra,
                ],
                capture_output=True,
                text=True,
                timeout=240,
            )
            for k, extra in runs.items()
        ]
    finally:
        seek_out = _stop(seek)
    for sim in sims:
        assert sim.returncode == 0, sim.stdout + sim.stderr
    assert seek.returncode == 0, seek_out
    return {
        "dir": d,
        "seek_out": seek_out,
        "summary": [json.loads((d / f"summary{k}.json").read_text()) for k in runs],
    }


def test_ros_loop_reaches_the_source_on_sim_time(ros_run):
    s = ros_run["summary"][0]
    assert s["samples"] == 1201 and s["sim_time"] == pytest.approx(120.0)
    assert s["missed_commands"] == 0  # lock-step: every sample answered
    m = s["metrics"]
    assert m["reached"] and m["time_to_source_s"] < 120.0
    assert m["final_distance_m"] < 0.1


def _notes(log: str) -> list[str]:
    """The controller node's warnings and notes (its log lines but the periodic ones)."""
    return [line for line in log.splitlines() if "WARN" in line or "no pose" in line]


def test_ros_loop_and_plain_simulator_agree(ros_run):
    # Same kernels on both paths (tests/sim/test_plant.py holds the stepwise world to the compiled
    # loop bit for bit); the ROS path adds the heading's round trip through a quaternion and its
    # unwrapping (~1e-16 rad per sample), which the driver's 0.01 m/s truncation can turn into
    # a quantum here and there. The loop is not bit-reproducible from run to run: in about one
    # full run in three the final distance differs by 1-3 mm and the path by up to 15 mm
    # (8.96 vs 7.66 mm, 7.201 vs 7.186 m, measured), with every sample answered and none
    # resent. What tells a lost or delayed sample is the time to source: a one-sample shift of
    # the first command moves it by 0.3 s on this scenario, against a tolerance of one sample.
    sc = load_scenario("tb3-light")
    # the second run restarted the simulator under the same controller process: the clock
    # jumped back and the design started afresh, as a new process would
    for summary, seed, duration in zip(ros_run["summary"], (0, 1), (120.0, 60.0), strict=True):
        plain = sc.simulate(sc.make_controller("gekf"), seed=seed, duration=duration).metrics
        ros = summary["metrics"]
        # (what to look at if they part: the sim's counts and the controller's notes)
        why = f"sim: {summary}; controller: {_notes(ros_run['seek_out'])}"
        assert summary["missed_commands"] == 0, why
        assert plain.time_to_source_s is not None
        assert abs(ros["time_to_source_s"] - plain.time_to_source_s) <= 0.1 + 1e-9, why
        assert ros["final_distance_m"] == pytest.approx(plain.final_distance_m, abs=5e-3), why
        assert ros["path_length_m"] == pytest.approx(plain.path_length_m, abs=0.05), why
    assert "clock jumped back" in ros_run["seek_out"]


def test_bags_hold_the_expected_topics_and_counts(ros_run):
    d = ros_run["dir"]
    # the controller's bag: one per run (its clock jumped back at the restart)
    for k, summary, seek_dir in zip(
        "12", ros_run["summary"], ("seek_bag", "seek_bag-2"), strict=True
    ):
        n = summary["samples"]
        seek, sim = read_bag(d / seek_dir), read_bag(d / f"sim_bag{k}")
        assert set(seek) == {
            "/light",
            "/odom",
            "/cmd_vel",
            "/sourceseek_seek/state",
            "/sourceseek_seek/markers",
            "/sourceseek_seek/path",
            "/diagnostics",
        }
        assert len(seek["/light"]) == len(seek["/odom"]) == n
        # one state message and one command per step (the last sample may go unanswered as
        # the simulator closes); the last run's bag ends with the shutdown's two zeros
        steps = len(seek["/sourceseek_seek/state"])
        assert n - 1 <= steps <= n
        # and, where the simulator stopped for more than the watchdog's second of wall time
        # before the next one started (or the shutdown came), the watchdog's one zero
        zeros = 2 if k == "2" else 0
        extra = len(seek["/cmd_vel"]) - steps
        assert extra in (zeros, zeros + 1)
        assert all(
            (m.linear.x, m.angular.z) == (0.0, 0.0)
            for _, m in seek["/cmd_vel"][len(seek["/cmd_vel"]) - extra :]
        )
        counts = {t: len(v) for t, v in sim.items()}
        assert n - 1 <= counts.pop("/cmd_vel") <= steps
        assert counts == {"/light": n, "/odom": n, "/sim/pose": n}
        # the commands the robot got are the ones the controller sent, in order
        sent = [(m.linear.x, m.angular.z) for _, m in seek["/cmd_vel"][:steps]]
        got = [(m.linear.x, m.angular.z) for _, m in sim["/cmd_vel"]]
        assert got == sent[: len(got)]
        # sim time in the stamps: sample k at (k + 1.5) * 0.1 s
        assert sim["/odom"][0][0] == 150_000_000
        assert sim["/odom"][-1][0] == round((n - 1 + 1.5) * 1e8)


def test_free_running_at_five_times_real_time_still_seeks(tmp_path):
    # The timeout is in sim seconds: at 5x real time 0.5 s would be 0.1 s of wall time, less
    # than a loaded machine's scheduling hiccups, so it is scaled with the rate.
    params = yaml.safe_load(_patient(tmp_path).read_text())
    params["measurement_timeout"] = 2.5
    (tmp_path / "params.yaml").write_text(yaml.safe_dump(params))
    seek = subprocess.Popen(
        [*CLI, "ros", "seek", "--params", str(tmp_path / "params.yaml")],
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
    )
    try:
        sim = subprocess.run(
            [
                *CLI,
                "ros",
                "sim",
                "tb3-light",
                "--rate",
                "5",
                "--duration",
                "60",  # gekf's time to source on tb3-light: median 31 s, 3rd quartile 37 s
                "--summary",
                str(tmp_path / "summary.json"),
            ],
            capture_output=True,
            text=True,
            timeout=240,
        )
    finally:
        seek_out = _stop(seek)
    assert sim.returncode == 0, sim.stdout + sim.stderr
    s = json.loads((tmp_path / "summary.json").read_text())
    assert s["wall_time"] == pytest.approx(60.0 / 5, rel=0.25)  # paced, not lock-step
    # asynchronous: a command may land a sample late, or two in one sample; the design copes
    assert s["commands"] >= 0.85 * s["samples"], seek_out
    # it seeks: from 0.83 m to within 0.3 m (a loaded machine drops samples, which slows the
    # design down; the lock-step tests hold the node to the plain simulator exactly)
    assert s["metrics"]["final_distance_m"] < 0.3, seek_out


def _node_params(tmp_path: Path, topic: str) -> Path:
    path = tmp_path / "params.yaml"
    path.write_text(
        yaml.safe_dump(
            {
                "node_name": "seek_shutdown",
                "design": {"scenario": "tb3-light"},
                "measurement": {"topic": f"/{topic}_light", "type": "std_msgs/msg/Float32"},
                "pose": {"topic": None},
                "command": {"topic": f"/{topic}_cmd"},
            }
        )
    )
    return path


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_node_publishes_zero_on_shutdown(tmp_path, sig):
    topic = f"shutdown_{sig.name.lower()}"
    ctx = rclpy.context.Context()
    rclpy.init(context=ctx)
    node = rclpy.create_node("shutdown_driver", context=ctx)
    cmds: list[tuple[float, float]] = []
    node.create_subscription(
        Twist, f"/{topic}_cmd", lambda m: cmds.append((m.linear.x, m.angular.z)), 10
    )
    pub = node.create_publisher(Float32, f"/{topic}_light", 10)
    ex = SingleThreadedExecutor(context=ctx)
    ex.add_node(node)
    proc = subprocess.Popen(
        [*CLI, "ros", "seek", "--params", str(_node_params(tmp_path, topic))],
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
    )
    try:
        assert spin_for(ex, 60.0, lambda: pub.get_subscription_count() > 0)
        k = 0
        deadline = time.monotonic() + 30.0
        while time.monotonic() < deadline and sum(c != (0.0, 0.0) for c in cmds) < 5:
            pub.publish(Float32(data=0.3 + 0.01 * math.sin(k)))
            k += 1
            spin_for(ex, 0.1)
        assert any(c != (0.0, 0.0) for c in cmds), "the node never moved the robot"
        pub.publish(Float32(data=0.3))
        spin_for(ex, 0.05)
        out = _stop(proc, sig)
        spin_for(ex, 1.0)
    finally:
        if proc.poll() is None:
            proc.kill()
        ex.shutdown()
        node.destroy_node()
        rclpy.shutdown(context=ctx)
    assert proc.returncode == 0, out
    assert cmds[-1] == (0.0, 0.0), out
    assert "zero Twist published" in out


@pytest.mark.parametrize(
    "command",
    [["ros", "seek", "--params", str(EXAMPLE)], ["ros", "sim", "tb3-light"]],
    ids=["seek", "sim"],
)
def test_an_existing_bag_folder_fails_at_start_naming_it(tmp_path, command):
    res = subprocess.run(
        [*CLI, *command, "--bag", str(tmp_path)], capture_output=True, text=True, timeout=120
    )
    assert res.returncode == 2, res.stdout + res.stderr
    said = " ".join(res.stderr.split())  # (the console wraps a long path's line anywhere)
    assert "already exists" in said and "Traceback" not in said


def test_kill_9_of_both_nodes_loses_at_most_a_second_of_either_bag(tmp_path, ros_context):
    """Both nodes killed mid-run with SIGKILL (no chance to close their bags): reindexed, each
    bag reads back, and holds every reading a third node heard but the last second's.
    """
    from sensor_msgs.msg import Illuminance

    from sourceseek.ros.bag import FLUSH_EVERY

    seek = subprocess.Popen(
        [*CLI, "ros", "seek", "--params", str(_patient(tmp_path)), "--bag", str(tmp_path / "seek")],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    sim = subprocess.Popen(  # free-running at real time: 10 readings per wall second
        [*CLI, "ros", "sim", "tb3-light", "--rate", "1", "--bag", str(tmp_path / "sim")],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    node = rclpy.create_node("kill_9_watcher", context=ros_context)
    heard: list[int] = []
    node.create_subscription(
        Illuminance,
        "/light",
        lambda m: heard.append(m.header.stamp.sec * 10**9 + m.header.stamp.nanosec),
        10,
    )
    executor = SingleThreadedExecutor(context=ros_context)
    executor.add_node(node)
    try:
        assert spin_for(executor, 90.0, until=lambda: len(heard) >= 60), "the loop did not start"
    finally:
        for proc in (sim, seek):
            proc.send_signal(signal.SIGKILL)
        for proc in (sim, seek):
            proc.wait(timeout=30)
        spin_for(executor, 0.3)
        node.destroy_node()
    assert sim.returncode == seek.returncode == -signal.SIGKILL
    per_second = 10  # readings per second of wall time at --rate 1
    for name in ("sim", "seek"):
        assert not (tmp_path / name / "metadata.yaml").exists()  # never closed
        out = tmp_path / f"{name}-recovered"
        res = subprocess.run(
            [*CLI, "bag", "reindex", str(tmp_path / name), "--out", str(out)],
            capture_output=True,
            text=True,
            timeout=60,
        )
        assert res.returncode == 0, res.stdout + res.stderr
        stamps = [
            m.header.stamp.sec * 10**9 + m.header.stamp.nanosec for _, m in read_bag(out)["/light"]
        ]
        assert stamps == sorted(stamps)
        # what is there is what was sent, in order (the watcher may have joined a little late)
        first = stamps.index(heard[0])
        assert stamps[first:] == heard[: len(stamps) - first]
        lost = sum(1 for t in heard if t > stamps[-1])
        assert lost <= per_second * FLUSH_EVERY + 3, f"{name}: {lost} of {len(heard)} lost"
