"""Shared fixtures: the paper's field and robot, and the paper-sim runs (computed once)."""

from __future__ import annotations

import pytest

from sourceseek import QuadraticField, Unicycle
from sourceseek.scenarios.running import run_scenario
from sourceseek.scenarios.scenario import load_scenario


@pytest.fixture(scope="session")
def paper_field() -> QuadraticField:
    return QuadraticField(peak=10.0, center=(1.0, 1.0), curvature=(1.0, 3.0))


@pytest.fixture()
def paper_robot() -> Unicycle:
    return Unicycle(start=(2.0, 2.0), heading=0.0)


@pytest.fixture(scope="session")
def paper_sim_runs():
    """The built-in ``paper-sim`` scenario, both controllers, full 600 s."""
    runs = run_scenario(load_scenario("paper-sim"))
    return {r.controller: r for r in runs}


@pytest.fixture()
def ros_context():
    """An rclpy context of the test's own (ROS tests only: they import ``ros_helpers`` first,
    which sets the loopback environment and skips without rclpy).
    """
    import rclpy

    ctx = rclpy.context.Context()
    rclpy.init(context=ctx)
    yield ctx
    rclpy.shutdown(context=ctx)


def pytest_collection_modifyitems(config, items):
    """Every test in a ``test_ros_*`` module is a ``ros`` test (``make test-fast`` skips them,
    with the ``slow`` ones).
    """
    for item in items:
        if item.module.__name__.split(".")[-1].startswith("test_ros_"):
            item.add_marker(pytest.mark.ros)
