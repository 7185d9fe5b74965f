# ruff: noqa: E402, I001 - ros_helpers first: it sets the ROS 2 environment and skips without rclpy
"""The safety layer on the ROS 2 path: the controller node reads ``/scan`` from the simulated
robot, keeps it off the furniture of ``tb3-room``, and gives the run the plain simulator gives.
"""

from __future__ import annotations

import math

import pytest

import ros_helpers

from rclpy.executors import SingleThreadedExecutor

from sourceseek.ros.config import parse_seek_config
from sourceseek.ros.seek_node import SeekNode
from sourceseek.ros.sim_node import SimNode
from sourceseek.scenarios.scenario import load_scenario

DURATION = 80.0
SEED = 2  # a run on which the layer acts and robust follows a boundary (tested below)


def _seek_config(**safety):
    return parse_seek_config(
        {
            "use_sim_time": True,
            "design": {"name": "robust", "scenario": "tb3-room"},
            "robot": {"preset": "burger", "sensor_offset": 0.05},
            "watchdog_timeout": 30.0,
            **({"safety": safety} if safety else {}),
        }
    )


def _run(ctx, config, duration=DURATION):
    seek = SeekNode(config, context=ctx)
    sc = load_scenario("tb3-room")
    sim = SimNode(sc, design="robust", context=ctx, duration=duration, seed=SEED)
    ex = SingleThreadedExecutor(context=ctx)
    for node in (seek, sim):
        ex.add_node(node)
    try:
        while sim.run_step(ex):
            pass
        summary = sim.finish()
        ros_helpers.spin_for(ex, 0.2)
        return summary, seek, sim.plant
    finally:
        ex.shutdown()
        sim.destroy_node()
        seek.destroy_node()


def test_robust_with_the_layer_reaches_the_lamp_untouched_as_the_plain_simulator(ros_context):
    config = _seek_config()
    assert config.safety_on  # from the scenario: obstacles and a lidar
    summary, seek, plant = _run(ros_context, config)
    assert plant.contacts == 0 and plant.min_clearance > 0.04
    assert summary["missed_commands"] == 0
    sc = load_scenario("tb3-room")
    plain = sc.simulate(sc.make_controller("robust"), seed=SEED, duration=DURATION)
    assert plain.signals["safety_changed"][-1] > 0  # the layer had work to do on this run
    assert plain.signals["follows"][-1] > 0
    m = summary["metrics"]
    assert m["reached"] and plain.metrics.reached
    # within one sample of the plain simulator (the heading's quaternion round trip aside)
    assert abs(m["time_to_source_s"] - plain.metrics.time_to_source_s) <= 0.1 + 1e-9
    assert m["final_distance_m"] == pytest.approx(plain.metrics.final_distance_m, abs=5e-3)
    counts = seek.diagnostic_values()
    assert counts["safety_changed_steps"] > 0


def test_no_scan_means_a_stopped_robot_and_a_warning(ros_context):
    # the lidar's scans on a topic nobody publishes: blind from the first step, never moving
    config = _seek_config(scan_topic="/nowhere")
    summary, seek, plant = _run(ros_context, config, duration=3.0)
    assert plant.path_length == 0.0
    assert any("no scan on /nowhere" in w for w in seek.warnings)
    assert seek.diagnostic_values()["safety_blind_steps"] > 20
    assert seek.status()[1].startswith("safety layer: no recent scan")


def test_a_scan_in_a_frame_it_does_not_know_is_refused_and_said(ros_context):
    config = _seek_config(scan_frame="laser")
    summary, seek, plant = _run(ros_context, config, duration=2.0)
    assert plant.path_length == 0.0
    assert any("'base_scan', not 'laser'" in w for w in seek.warnings)
    assert math.isfinite(seek.diagnostic_values()["safety_blind_steps"])
