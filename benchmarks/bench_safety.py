"""The safety layer, measured (``make bench``, or ``python benchmarks/bench_safety.py``); writes
``docs/safety-results.md`` and its figure.

- **The adversarial check**: full speed straight at the nearest obstacle from 1,000 random poses
  in the ``clutter`` families' worlds, Burger and Waffle Pi (``studies.charge``): contacts and
  the least clearance against the clearance setting; then 100 of those poses in IR-SIM, with
  IR-SIM's own lidar and collision checks.
- **Every design with the layer**: 100 runs per design on every family of ``clutter`` and on
  ``tb3-room`` and ``tb3-map``: contacts, least clearance, reach and false stops.
- **The cost**: a ``clutter`` batch of 100 runs per design with the layer against the same
  batch without it (metrics only, best of 3).
- **Pictures**: a few runs per family: the world, the path, and where the layer acted.
"""

from __future__ import annotations

import time
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from sourceseek.scenarios.scenario import Scenario, load_scenario, parse_scenario  # noqa: E402
from sourceseek.studies.batch import make_specs, run_batch  # noqa: E402
from sourceseek.studies.benchmark import false_stop, load_suite  # noqa: E402
from sourceseek.studies.charge import charge, charge_poses  # noqa: E402

DOCS = Path(__file__).resolve().parent.parent / "docs"
PAGE = DOCS / "safety-results.md"
FIGURE = DOCS / "safety-runs.png"
RUNS = 100
DESIGNS = ("robust", "gekf", "durr")
POSES_PER_WORLD = 25


def _without_layer(sc: Scenario) -> Scenario:
    data = sc.model_dump(mode="json", exclude_none=True)
    data["safety"] = {"enabled": False}
    return parse_scenario(data)


def adversarial(lines: list[str]) -> None:
    families = load_suite("clutter").families
    by_preset: dict[str, list] = {"burger": [], "waffle_pi": []}
    worlds = []
    seed = 0
    while min(len(v) for v in by_preset.values()) < 500 // POSES_PER_WORLD:
        for fam in families.values():
            w = fam.world(seed)
            if len(by_preset[w.robot.preset]) < 500 // POSES_PER_WORLD:
                by_preset[w.robot.preset].append(w)
                worlds.append((w, seed))
        seed += 1
    t0 = time.perf_counter()
    rows = []
    for w, s in worlds:
        poses = charge_poses(w, POSES_PER_WORLD, seed=s)
        rows.append((w, s, poses, charge(w, poses, seed=s)))
    wall = time.perf_counter() - t0
    lines += [
        "## Full speed at the nearest obstacle",
        "",
        f"{sum(len(r[2]) for r in rows)} random poses in {len(rows)} worlds of the `clutter` "
        f"families ({POSES_PER_WORLD} each), facing the nearest obstacle within 0.3 rad, the "
        "design commanding the robot's top speed straight ahead for 4 s; the layer reads only "
        f"the lidar's scans ({wall:.0f} s):",
        "",
        "| robot | trials | contacts | least clearance (m) | clearance setting (m) |",
        "|---|---|---|---|---|",
    ]
    for preset in by_preset:
        mine = [r[3] for r in rows if r[0].robot.preset == preset]
        lines.append(
            f"| {preset} | {sum(len(t.contacts) for t in mine)} | "
            f"{sum(int(t.contacts.sum()) for t in mine)} | "
            f"{min(float(t.min_clearance.min()) for t in mine):.3f} | {mine[0].clearance:.3f} |"
        )
    t0 = time.perf_counter()
    n_irsim, contacts, least = 0, 0, np.inf
    for w, s, poses, _ in rows[:: max(1, len(rows) // 10)]:
        t = charge(w, poses[:10], seed=s, irsim=True)
        n_irsim += len(t.contacts)
        contacts += int(t.contacts.sum())
        least = min(least, float(t.min_clearance.min()))
    wall = time.perf_counter() - t0
    lines += [
        "",
        f"The same in IR-SIM (its lidar's scans, its collision flag), {n_irsim} of those poses: "
        f"**{contacts} contacts**, least clearance {least:.3f} m ({wall:.0f} s).",
        "",
    ]


def every_design(lines: list[str]) -> None:
    worlds = dict(load_suite("clutter").families)
    worlds["tb3-room"] = load_scenario("tb3-room")
    worlds["tb3-map"] = load_scenario("tb3-map")
    lines += [
        "## Every design with the layer",
        "",
        f"{RUNS} runs per design and world (a family draws a world per seed). A contact is the "
        "footprint touching an obstacle; the least clearance is the smallest over all runs.",
        "",
        "| world | design | contacts | least clearance (m) | reach | false stop |",
        "|---|---|---|---|---|---|",
    ]
    for name, sc in worlds.items():
        for design in DESIGNS:
            if design not in sc.controllers:
                continue
            runs = run_batch(sc, make_specs([design], range(RUNS)))
            touched = sum(r.metrics.collisions for r in runs)
            least = min(
                r.metrics.min_clearance_m for r in runs if r.metrics.min_clearance_m is not None
            )
            reach = np.mean([r.metrics.reached for r in runs])
            fs = np.mean([false_stop(r, sc.metric_radius) for r in runs])
            lines.append(
                f"| {name} | {design} | {touched} | {least:.3f} | {reach:.0%} | {fs:.0%} |"
            )
    lines.append("")


def cost(lines: list[str]) -> None:
    lines += [
        "## What the layer costs",
        "",
        f"A batch of {RUNS} runs (metrics only) per design and `clutter` family, with the layer "
        "and without it (the same worlds), best of 3:",
        "",
        "| family | design | with (s) | without (s) | ratio |",
        "|---|---|---|---|---|",
    ]
    for name, fam in load_suite("clutter").families.items():
        bare = _without_layer(fam)
        for design in DESIGNS:
            times = []
            for sc in (fam, bare):
                run_batch(sc, make_specs([design], range(2)))  # compiled
                best = np.inf
                for _ in range(3):
                    t0 = time.perf_counter()
                    run_batch(sc, make_specs([design], range(RUNS)))
                    best = min(best, time.perf_counter() - t0)
                times.append(best)
            lines.append(
                f"| {name} | {design} | {times[0]:.2f} | {times[1]:.2f} | "
                f"{times[0] / times[1]:.2f} |"
            )
    lines.append("")


def pictures(lines: list[str]) -> None:
    families = load_suite("clutter").families
    fig, axes = plt.subplots(len(families), 3, figsize=(13, 3.4 * len(families)))
    for row, (name, fam) in zip(axes, families.items(), strict=True):
        for ax, seed in zip(row, range(3), strict=True):
            w = fam.world(seed)
            r = w.simulate(w.make_controller("robust"), seed=seed)
            s = r.signals
            for o in w.built_obstacles().items:
                xs, ys = o.shape.exterior.xy
                ax.fill(xs, ys, color="0.75")
            ax.plot(s["x"], s["y"], lw=0.8, color="tab:blue", label="path")
            acted = np.diff(s["safety_changed"] + s["safety_stopped"], prepend=0.0) > 0
            ax.plot(s["x"][acted], s["y"][acted], ".", ms=3, color="tab:red", label="layer acted")
            following = s["mode"] == 5
            ax.plot(
                s["x"][following],
                s["y"][following],
                ".",
                ms=1.5,
                color="tab:orange",
                label="following a boundary",
            )
            src = np.atleast_2d(r.source)[-1]
            ax.plot(*src, "*", ms=12, color="gold", mec="k")
            ax.plot(s["x"][0], s["y"][0], "o", color="tab:green")
            ax.set_title(f"{name}, seed {seed} ({w.robot.preset})", fontsize=9)
            ax.set_aspect("equal")
            ax.tick_params(labelsize=7)
    axes[0][0].legend(fontsize=7, loc="lower left")
    fig.tight_layout()
    fig.savefig(FIGURE, dpi=80)
    plt.close(fig)
    lines += [
        "## Runs of robust with the layer",
        "",
        "Three seeds per `clutter` family: the path (blue) from the start (green) to the lamp "
        "(star), the samples where the layer changed or stopped the command (red) and where "
        "robust followed a boundary, an obstacle's or a shadow's edge (orange).",
        "",
        f"![robust with the safety layer on the clutter families]({FIGURE.name})",
        "",
    ]


def main() -> None:
    lines = [
        "# The safety layer, measured",
        "",
        "Written by `python benchmarks/bench_safety.py` (part of `make bench`); nothing here is "
        "typed by hand. How the layer works and why it is safe: [the safety layer](safety.md).",
        "",
    ]
    for part in (adversarial, every_design, cost, pictures):
        part(lines)
        print("\n".join(lines[-12:]), flush=True)
    PAGE.write_text("\n".join(lines))
    print(f"wrote {PAGE}")


if __name__ == "__main__":
    main()
