"""Speed of ``compare paper-sim-noisy --runs 200``: wall time, runs per second, peak memory.

Each measurement runs in a fresh process; "cold" gives it an empty numba cache, so compilation is
included. Printed, never asserted (``make bench``).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

CHILD = r"""
import json, resource, sys, time
t0 = time.perf_counter()
from sourceseek.studies.compare import compare
from sourceseek.scenarios.scenario import load_scenario
names = sys.argv[1].split(",") if sys.argv[1] else None
cmp = compare(load_scenario("paper-sim-noisy"), names, int(sys.argv[2]))
wall = time.perf_counter() - t0
print(json.dumps({"wall": wall, "runs": len(cmp.runs),
                  "peak_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,
                  "reach": {k: v["reach_rate"] for k, v in cmp.stats.items()}}))
"""


def measure(controllers: str, runs: int, cold: bool) -> dict:
    with tempfile.TemporaryDirectory() as tmp:
        env = dict(os.environ)
        if cold:
            env["NUMBA_CACHE_DIR"] = tmp
        out = subprocess.run(
            [sys.executable, "-c", CHILD, controllers, str(runs)],
            env=env,
            check=True,
            capture_output=True,
            text=True,
        )
    return json.loads(out.stdout.strip().splitlines()[-1])


def command_line_seconds() -> float:
    """``sourceseek compare paper-sim-noisy -c gekf -c durr --runs 200`` as a user types it
    (warm cache): start-up, the runs and its three figures.
    """
    exe = Path(sys.executable).parent / "sourceseek"
    with tempfile.TemporaryDirectory() as out:
        cmd = [str(exe), "compare", "paper-sim-noisy", "-c", "gekf", "-c", "durr"]
        t0 = time.perf_counter()
        subprocess.run([*cmd, "--runs", "200", "--out", out], check=True, capture_output=True)
        return time.perf_counter() - t0


def main() -> None:
    print(
        f"compare paper-sim-noisy --runs 200 on {os.cpu_count()} cores "
        "(600 s runs, the scenario's plant step, per-run metrics at full rate)"
    )
    for label, names, cold in (
        ("gekf + durr, cold (compile included)", "gekf,durr", True),
        ("gekf + durr, warm cache", "gekf,durr", False),
        ("all six designs, warm cache", "", False),
    ):
        r = measure(names, 200, cold)
        print(
            f"  {label:<40} {r['wall']:6.1f} s  {r['runs'] / r['wall']:5.1f} runs/s  "
            f"peak {r['peak_mb']:.0f} MB  ({r['runs']} runs)"
        )
    label = "the command, warm, with its figures"
    print(f"  {label:<40} {command_line_seconds():6.1f} s  (gekf + durr, 400 runs)")


if __name__ == "__main__":
    main()
