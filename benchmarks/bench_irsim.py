"""The same designs, worlds and seeds in our simulator and in IR-SIM; writes docs/irsim.md.

IR-SIM (an independent 2-D robot simulator: its own kinematics and collision checks) moves the
robot; our design is stepped on its pose with our field, sensor and noise draws
(``sourceseek.studies.irsim_world``). Every number in docs/irsim.md comes from this run
(``python benchmarks/bench_irsim.py``, part of ``make bench``).
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from sourceseek.scenarios.scenario import load_scenario
from sourceseek.studies.benchmark import load_suite
from sourceseek.studies.irsim_world import run_in_irsim

DOC = Path(__file__).resolve().parent.parent / "docs" / "irsim.md"
SEEDS = range(10)
DURATION = 120.0
DESIGNS = ("robust", "gekf", "durr")


def worlds():
    clutter = load_suite("clutter")
    return {
        "tb3-room": load_scenario("tb3-room"),
        "tb3-map": load_scenario("tb3-map"),
        "clutter/furniture": clutter.families["furniture"],
        "clutter/lamp-behind-box": clutter.families["lamp-behind-box"],
    }


def main() -> None:
    rows = []
    t0 = time.perf_counter()
    for name, sc in worlds().items():
        for design in DESIGNS:
            ours, theirs = [], []
            for seed in SEEDS:
                world = sc.world(seed)
                run = world.simulate(world.make_controller(design), seed=seed, duration=DURATION)
                ours.append((run.metrics.reached, run.metrics.collisions > 0))
                other = run_in_irsim(sc, design, seed=seed, duration=DURATION)
                theirs.append((other.metrics.reached, other.collided_at is not None))
            o, t = np.array(ours), np.array(theirs)
            rows.append(
                (name, design, o[:, 0].mean(), t[:, 0].mean(), o[:, 1].mean(), t[:, 1].mean())
            )
            print(
                f"  {name:<24} {design:<7} reach ours {o[:, 0].mean():4.0%} IR-SIM "
                f"{t[:, 0].mean():4.0%}; touched ours {o[:, 1].mean():4.0%} IR-SIM "
                f"{t[:, 1].mean():4.0%}"
            )
    wall = time.perf_counter() - t0
    lines = [
        "# Our simulator beside IR-SIM",
        "",
        "Written by `benchmarks/bench_irsim.py` (part of `make bench`). The same designs, worlds "
        f"and seeds ({len(SEEDS)} seeds, {DURATION:.0f} s runs) in our simulator and in IR-SIM "
        "(`pip install 'sourceseek[irsim]'`), an independent 2-D robot simulator with its own "
        "differential-drive kinematics and collision checks: IR-SIM moves the robot, our "
        "design is stepped on its pose, the reading is our field there (with its shadows) through "
        "our sensor model and noise draws. Reach: within the metric radius to the end of the "
        "run; touched: runs with a contact (ours: the robot stops against the obstacle and "
        "can turn and back away; IR-SIM's `collision_mode: stop` halts it for good at its "
        "first contact, so a touch there often ends the run). Every design runs behind the "
        "safety layer, which in IR-SIM reads IR-SIM's own lidar scans; each simulator counts "
        "contacts by its own checks.",
        "",
        "| world | design | reach (ours) | reach (IR-SIM) | touched (ours) | touched (IR-SIM) |",
        "|---|---|---|---|---|---|",
    ]
    for name, design, ro, rt, co, ct in rows:
        lines.append(f"| {name} | {design} | {ro:.0%} | {rt:.0%} | {co:.0%} | {ct:.0%} |")
    lines += [
        "",
        "The two simulators agree on where a straight or curved drive into a wall stops (within "
        "1 cm) and on every beam of a scan (tests/studies/test_irsim.py); a design's path in one "
        "and the other separates once a reading rounds differently (the sensor's quantisation): "
        "the rates, not the runs, are what compare.",
        "",
        f"{len(rows) * len(SEEDS) * 2} runs in {wall:.0f} s on the machine that wrote this page.",
    ]
    DOC.write_text("\n".join(lines) + "\n")
    print(f"written: {DOC.relative_to(DOC.parents[1]).as_posix()}")


if __name__ == "__main__":
    main()
