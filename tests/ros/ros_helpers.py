"""Shared set-up of the ROS 2 tests: loopback only, a domain of their own, skip without rclpy."""

from __future__ import annotations

import os
import time

import pytest


def _domain() -> int:
    """A domain per test run (20-99), and within a run one per pytest-xdist worker: the run's
    id picks a block of as many domains as there are workers.
    """
    worker = os.environ.get("PYTEST_XDIST_WORKER", "")
    run = os.environ.get("PYTEST_XDIST_TESTRUNUID")
    count = int(os.environ.get("PYTEST_XDIST_WORKER_COUNT", "0") or 0)
    if not (run and worker.startswith("gw") and worker[2:].isdigit() and 0 < count <= 80):
        return 20 + os.getpid() % 80
    return 20 + (int(run, 16) % (80 // count)) * count + int(worker[2:]) % count


# Loopback only (Jazzy and newer; ROS_LOCALHOST_ONLY for Humble), and a domain of their own so
# that parallel runs on one machine, and the workers of one run, do not hear each other.
os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
os.environ["ROS_LOCALHOST_ONLY"] = "1"
os.environ.setdefault("ROS_DOMAIN_ID", str(_domain()))

# ImportError too: a half-sourced ROS 2 install fails to load rclpy's C extension
rclpy = pytest.importorskip(
    "rclpy",
    reason="rclpy cannot be imported (pip install 'sourceseek[ros]', or source a ROS 2 install)",
    exc_type=ImportError,
)


def spin_for(executor, seconds: float, until=None) -> bool:
    """Spin for ``seconds`` (wall), or until ``until()`` is true; return whether it became true."""
    deadline = time.monotonic() + seconds
    while time.monotonic() < deadline:
        executor.spin_once(timeout_sec=0.005)
        if until is not None and until():
            return True
    return until is not None and until()
