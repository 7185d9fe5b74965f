# ruff: noqa: E402, I001 - ros_helpers first: it sets the ROS 2 environment and skips without rclpy
"""Both nodes in one process on one executor: lock-step until within 0.1 m (``stop_within``).

And what the simulated robot node refuses. Free-running is tested as two processes, in
test_ros_e2e.py: one Python thread serving both nodes faster than real time falls behind.
"""

from __future__ import annotations

from pathlib import Path

import pytest

import ros_helpers  # noqa: F401 - sets the ROS 2 environment; skips without rclpy

from rclpy.executors import SingleThreadedExecutor

from sourceseek.errors import SourceseekError
from sourceseek.ros.config import load_seek_config
from sourceseek.ros.seek_node import SeekNode
from sourceseek.ros.sim_node import SimNode
from sourceseek.scenarios.scenario import load_scenario

EXAMPLE = Path(__file__).parents[2] / "examples" / "ros" / "tb3-light.yaml"


def _loop(context, **sim_options):
    seek = SeekNode(load_seek_config(EXAMPLE), context=context)
    sim = SimNode(load_scenario("tb3-light"), context=context, **sim_options)
    ex = SingleThreadedExecutor(context=context)
    ex.add_node(seek)
    ex.add_node(sim)
    try:
        while sim.run_step(ex):
            pass
    finally:
        ex.shutdown()
        sim.destroy_node()
        seek.destroy_node()
    return sim.summary


def test_lockstep_until_within_stops_early_at_the_source(ros_context):
    s = _loop(ros_context, stop_within=0.1)
    m = s["metrics"]
    assert s["missed_commands"] == 0
    assert s["sim_time"] < 60.0  # stopped early (the scenario is 120 s)
    assert m["final_distance_m"] <= 0.1
    # the plain simulator's run, cut at the same time, is at the same place
    sc = load_scenario("tb3-light")
    plain = sc.simulate(sc.make_controller("gekf"), duration=s["sim_time"])
    assert m["final_distance_m"] == pytest.approx(plain.metrics.final_distance_m, abs=1e-3)


def test_sim_node_refuses_what_it_cannot_run(ros_context):
    with pytest.raises(SourceseekError, match="continuous clock"):
        SimNode(load_scenario("paper-sim"), context=ros_context)
    with pytest.raises(SourceseekError, match="unsupported measurement"):
        SimNode(load_scenario("tb3-light"), context=ros_context, measurement_type="std_msgs/String")
    with pytest.raises(SourceseekError, match="rate"):
        SimNode(load_scenario("tb3-light"), context=ros_context, lockstep=False, rate=0.0)
