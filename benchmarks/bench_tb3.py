"""Speed of the TurtleBot3 light scenario: one 120 s run and 100 batched (``make bench``)."""

from __future__ import annotations

import statistics
import time

from sourceseek.scenarios.scenario import load_scenario
from sourceseek.studies.batch import make_specs, run_batch


def main() -> None:
    sc = load_scenario("tb3-light")
    ctrl = sc.make_controller("gekf")
    sc.simulate(ctrl, duration=1.0)
    walls = []
    for seed in range(5):
        t0 = time.perf_counter()
        sc.simulate(ctrl, seed=seed)
        walls.append(time.perf_counter() - t0)
    print(
        f"tb3-light (Burger, 10 Hz, 1 ms plant step, 120 s): one run "
        f"{statistics.median(walls) * 1e3:.0f} ms (median of 5)"
    )
    t0 = time.perf_counter()
    runs = run_batch(sc, make_specs(["gekf"], range(100)))
    wall = time.perf_counter() - t0
    reached = sum(r.metrics.reached for r in runs)
    print(f"  100 runs batched: {wall:.1f} s ({100 / wall:.0f} runs/s), {reached} reached")


if __name__ == "__main__":
    main()
