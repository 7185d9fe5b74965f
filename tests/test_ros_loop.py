# ruff: noqa: E402, I001 - ros_helpers first: it sets the ROS 2 environment and skips without rclpy
"""Both nodes in one process on one executor: lock-step until within 0.1 m (``stop_within``),
and free-running on /clock at a multiple of real time (the asynchrony of a real robot)."""

from __future__ import annotations

from pathlib import Path

import pytest


from rclpy.executors import SingleThreadedExecutor

from sourceseek.errors import SourceseekError
from sourceseek.ros.config import load_seek_config
from sourceseek.ros.seek_node import SeekNode
from sourceseek.ros.sim_node import SimNode
from sourceseek.scenario import load_scenario


EXAMPLE = Path(__file__).parent.parent / "examples" / "ros" / "tb3-light.yaml"


def _loop(context, timeout=None, **sim_options):
    cfg = load_seek_config(EXAMPLE)
    if timeout is not None:
        cfg = cfg.model_copy(update={"measurement_timeout": timeout})
    seek = SeekNode(cfg, context=context)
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
    assert s["sim_time"] < 60.0                      # stopped early (the scenario is 120 s)
    assert m["final_distance_m"] <= 0.1
    # the plain simulator's run, cut at the same time, is at the same place
    sc = load_scenario("tb3-light")
    plain = sc.simulate(sc.make_controller("gekf"), duration=s["sim_time"])
    assert m["final_distance_m"] == pytest.approx(plain.metrics.final_distance_m, abs=1e-3)


def test_free_running_at_five_times_real_time_still_seeks(ros_context):
    # The timeout is in sim seconds: at 5x real time 0.5 s would be 0.1 s of wall time, less
    # than a loaded machine's scheduling hiccups, so it is scaled with the rate.
    s = _loop(ros_context, timeout=2.5, lockstep=False, rate=5.0, duration=45.0)
    # asynchronous: a command may land a sample late, or two in one sample; the design copes
    assert s["commands"] >= 0.85 * s["samples"]
    assert s["metrics"]["final_distance_m"] < 0.1


def test_sim_node_refuses_what_it_cannot_run(ros_context):
    with pytest.raises(SourceseekError, match="continuous clock"):
        SimNode(load_scenario("paper-sim"), context=ros_context)
    with pytest.raises(SourceseekError, match="unsupported measurement"):
        SimNode(load_scenario("tb3-light"), context=ros_context, measurement_type="std_msgs/String")
    with pytest.raises(SourceseekError, match="rate"):
        SimNode(load_scenario("tb3-light"), context=ros_context, lockstep=False, rate=0.0)
