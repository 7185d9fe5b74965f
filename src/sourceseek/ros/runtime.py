"""Running a node as a process: rclpy set up without its own signal handlers, so that SIGINT and
SIGTERM first let the node stop the robot (a zero Twist) and close its bag, then shut down.
"""

from __future__ import annotations

import signal
import threading
import time
from collections.abc import Callable
from typing import Any

import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.signals import SignalHandlerOptions

FLUSH = 0.2  # s to let the last messages leave before the node goes


class Stop:
    """Set by SIGINT/SIGTERM (or by the program) to end the spin loop."""

    def __init__(self) -> None:
        self.event = threading.Event()
        self.signal: int | None = None

    def __call__(self, signum: int, frame: Any) -> None:
        self.signal = signum
        self.event.set()

    def install(self) -> None:
        signal.signal(signal.SIGINT, self)
        signal.signal(signal.SIGTERM, self)


def init(args: list[str] | None = None) -> Stop:
    """``rclpy.init`` (with the command line ``args``, whose ``--ros-args`` part rclpy reads)
    without rclpy's signal handlers; ours set the returned :class:`Stop`.
    """
    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    stop = Stop()
    stop.install()
    return stop


def spin_until(
    node: Any, stop: Stop, step: Callable[[Any], bool] | None = None, period: float = 0.05
) -> None:
    """Spin ``node`` until ``stop`` is set (or ``step(executor)``, called instead of a plain spin,
    returns False), then call its
    ``on_stop`` (if any), let the last messages leave, destroy it and shut rclpy down.
    """
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    try:
        while not stop.event.is_set():
            if step is not None:
                if not step(executor):
                    break
            else:
                executor.spin_once(timeout_sec=period)
    finally:
        on_stop = getattr(node, "on_stop", None)
        if on_stop is not None:
            on_stop()
        deadline = time.monotonic() + FLUSH
        while time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.02)
        executor.remove_node(node)
        node.destroy_node()
        if rclpy.ok():
            rclpy.shutdown()
