"""Shared set-up of the ROS 2 tests: loopback only, a domain of their own, skip without rclpy."""

from __future__ import annotations

import os
import time

import pytest

# Loopback only (Jazzy and newer; ROS_LOCALHOST_ONLY for Humble), and a domain per test run so
# that parallel runs on one machine do not hear each other.
os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
os.environ["ROS_LOCALHOST_ONLY"] = "1"
os.environ.setdefault("ROS_DOMAIN_ID", str(20 + os.getpid() % 80))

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
