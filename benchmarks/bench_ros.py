"""Control-step latency of the ROS 2 controller node (``make bench``).

The node runs as its own process on wall time at 10 Hz and at 100 Hz (the design's sample time
set to match), in each of its two clocks; this process publishes readings as a sensor would,
0.5 % slower than the sample time (so that in timer mode their phase against the ticks sweeps
every value during the run), and reads the node's state topic, where every step reports
``latency`` (wall time from the receipt of the reading it used to the publication of its Twist)
and ``step_time`` (the step itself). Reading-driven, each reading steps the design as it
arrives. Timer-driven, a reading that arrives within ``wait_fraction`` (0.5) of a sample after a
tick is used at once; one that arrives later waits for the next tick, so the latency spreads over
[0, 0.5 sample]. Then the lock-step loop with the simulated robot: samples per wall second.
"""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import yaml

os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
os.environ.setdefault("ROS_LOCALHOST_ONLY", "1")
os.environ.setdefault("ROS_DOMAIN_ID", str(20 + os.getpid() % 80))
CLI = [sys.executable, "-m", "sourceseek.cli"]
EXAMPLE = Path(__file__).parent.parent / "examples" / "ros" / "tb3-light.yaml"


def _latency(rate: float, seconds: float, folder: Path, tick: str) -> tuple[np.ndarray, np.ndarray]:
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from std_msgs.msg import Float32, Float64MultiArray

    params = folder / f"bench-{rate:g}-{tick}.yaml"
    params.write_text(
        yaml.safe_dump(
            {
                "node_name": "seek_bench",
                "design": {"scenario": "tb3-light", "sample_time": 1.0 / rate},
                "measurement": {"topic": "/bench_light", "type": "std_msgs/msg/Float32"},
                "pose": {"topic": None},
                "command": {"topic": "/bench_cmd"},
                "tick": tick,
            }
        )
    )
    proc = subprocess.Popen(
        [*CLI, "ros", "seek", "--params", str(params)],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    ctx = rclpy.context.Context()
    rclpy.init(context=ctx)
    node = rclpy.create_node("bench_driver", context=ctx)
    states: list[list[float]] = []
    names: list[str] = []

    def on_state(m):
        names[:] = m.layout.dim[0].label.split(",")
        states.append(list(m.data))

    node.create_subscription(Float64MultiArray, "/seek_bench/state", on_state, 100)
    pub = node.create_publisher(Float32, "/bench_light", 10)
    ex = SingleThreadedExecutor(context=ctx)
    ex.add_node(node)
    try:
        deadline = time.monotonic() + 60
        while pub.get_subscription_count() == 0 and time.monotonic() < deadline:
            ex.spin_once(timeout_sec=0.05)
        t0 = time.monotonic()
        k = 0
        while time.monotonic() - t0 < seconds + 1.0:
            pub.publish(Float32(data=0.3 + 0.01 * math.sin(0.3 * k)))
            k += 1
            nxt = t0 + k / (0.995 * rate)
            while time.monotonic() < nxt:
                ex.spin_once(timeout_sec=max(0.0, nxt - time.monotonic()))
    finally:
        proc.send_signal(2)
        proc.wait(timeout=20)
        ex.shutdown()
        node.destroy_node()
        rclpy.shutdown(context=ctx)
    data = np.array(states[int(rate) :])  # skip the first second (start-up)
    lat, step = data[:, names.index("latency")], data[:, names.index("step_time")]
    return lat[np.isfinite(lat)], step[np.isfinite(step)]


def _lockstep(folder: Path) -> dict:
    seek = subprocess.Popen(
        [*CLI, "ros", "seek", "--params", str(EXAMPLE)],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    try:
        subprocess.run(
            [*CLI, "ros", "sim", "tb3-light", "--summary", str(folder / "summary.json")],
            check=True,
            capture_output=True,
            timeout=300,
        )
    finally:
        seek.send_signal(2)
        seek.wait(timeout=20)
    return json.loads((folder / "summary.json").read_text())


def main() -> None:
    try:
        import rclpy  # noqa: F401
    except ImportError:
        print("ROS 2 node latency: skipped (rclpy not installed)")
        return
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        for tick in ("reading", "timer"):
            for rate, seconds in ((10.0, 30.0), (100.0, 10.0)):
                _report(rate, tick, *_latency(rate, seconds, folder, tick))
        s = _lockstep(folder)
        print(
            f"ROS 2 lock-step loop, tb3-light ({s['samples']} samples, {s['sim_time']:.0f} s "
            f"sim): {s['wall_time']:.1f} s wall = {s['samples'] / s['wall_time']:.0f} samples/s"
            f" ({s['sim_time'] / s['wall_time']:.0f}x real time)"
        )


def _report(rate: float, tick: str, lat: np.ndarray, step: np.ndarray) -> None:
    print(
        f"ROS 2 controller node, {tick}-driven, at {rate:g} Hz ({lat.size} steps, wall "
        f"clock{', reading phase swept' if tick == 'timer' else ''}): receipt -> Twist "
        f"median {np.median(lat) * 1e3:.2f} ms, mean "
        f"{np.mean(lat) * 1e3:.2f} ms, served on arrival (< 1 ms) "
        f"{np.mean(lat < 1e-3):.0%}, p99 "
        f"{np.percentile(lat, 99) * 1e3:.2f} ms; the step itself median "
        f"{np.median(step) * 1e3:.3f} ms, p99 {np.percentile(step, 99) * 1e3:.3f} ms"
    )


if __name__ == "__main__":
    main()
