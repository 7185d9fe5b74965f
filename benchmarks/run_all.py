"""Every benchmark, printed, and the printout kept as ``docs/bench-output.md`` (``make bench``).

The docs quote no benchmark figure by hand: the benchmarks page describes what each measures,
and this file is where the figures are, as the last ``make bench`` printed them.
"""

import contextlib
import io
import platform
import sys
import time
from pathlib import Path

import bench_compare
import bench_core
import bench_hardening
import bench_irsim
import bench_lag
import bench_ros
import bench_safety
import bench_scale
import bench_suites
import bench_tb3
import bench_world

OUTPUT = Path(__file__).resolve().parent.parent / "docs" / "bench-output.md"


class _Tee(io.TextIOBase):
    """Print and keep."""

    def __init__(self, *streams):
        self.streams = streams

    def write(self, s):
        for st in self.streams:
            st.write(s)
            st.flush()
        return len(s)


if __name__ == "__main__":
    kept = io.StringIO()
    started = time.strftime("%Y-%m-%d")
    with contextlib.redirect_stdout(_Tee(sys.stdout, kept)):
        for bench in (
            bench_core,
            bench_tb3,
            bench_world,
            bench_safety,
            bench_compare,
            bench_ros,
            bench_suites,
            bench_lag,
            bench_irsim,
            bench_scale,
            bench_hardening,
        ):
            bench.main()
            print()
    OUTPUT.write_text(
        "# Benchmark output\n\n"
        f"What `make bench` printed on {started} ({platform.machine()}, "
        f"{platform.python_implementation()} {platform.python_version()}); the "
        "[benchmarks page](benchmarks.md) says what each line measures.\n\n"
        "```text\n" + kept.getvalue().rstrip() + "\n```\n"
    )
