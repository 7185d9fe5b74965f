"""Sensors that lag, measured (``make bench``, or ``python benchmarks/bench_lag.py``); writes
``docs/sensor-lag-results.md``.

- **The lagging families** (``rooms/lagging``, ``plumes/lagging``): every design, and ``robust``
  on the same worlds with an instant sensor (each world's twin, ``studies.lag.without_lag``),
  read at the controller's rate and at the sensor's own: reach, the share stopped, false
  stops, and the median time over the bound with the ratios between them (the lag's cost, and
  its two parts); where that time goes (to near the source, and from there to reaching it,
  mode by mode) with each sensor; and the cost and its parts on the worlds of each sensor clock.
- **The gas suite**: every design.
- **Slower clocks**: ``robust`` with its sample time at 10, 5 and 2 Hz on ``rooms`` and
  ``plumes``, the time against its 10 Hz figure on the same worlds; and where the time goes
  between first coming near the source and reaching it, mode by mode.
- **The delay estimate**: ``robust`` told nothing of its sensor's delay (``sensor_delay =
  "estimate"``) on the lagging families: reach, false stops, and how far its estimate is from
  the true delay at the end of each run.
"""

from __future__ import annotations

import time
from pathlib import Path

from sourceseek.designs.robust import MODE_NAMES
from sourceseek.studies.batch import make_specs, run_batch
from sourceseek.studies.benchmark import FamilyStats, family_stats, load_suite
from sourceseek.studies.lag import Endgame, delay_errors, endgame, run_twins
from sourceseek.studies.records import RunSummary

DOCS = Path(__file__).resolve().parent.parent / "docs"
PAGE = DOCS / "sensor-lag-results.md"
RUNS = 300  # (the page takes seconds, and a 100-run rate moves by 2 points from seed to seed)
NEAR = 2.5  # "near the source": within this many metric radii
LAGGING = (("rooms", "lagging"), ("plumes", "lagging"))
CLOCKS = {"10 Hz": 0.1, "5 Hz": 0.2, "2 Hz": 0.5}
CLOCK_FAMILIES = (
    ("rooms", "burger"),
    ("rooms", "waffle-pi"),
    ("plumes", "gaussian"),
    ("plumes", "decoy"),
)
KEPT = ["distance", "mode"]  # (what ``endgame`` reads)
KEEP_EVERY = 0.1  # s: the controller's period
SHOWN = [name for name in MODE_NAMES.values() if name != "stopped"]  # (the modes' columns)
ENDGAME_HEADER = (
    "runs | to near: median, s | near to reached: median, s | mean, s | " + " | ".join(SHOWN) + " |"
)


def _pct(x: float) -> str:
    return f"{100 * x:.0f} %"


def _ratio(st: FamilyStats) -> str:
    return "-" if st.median_time_ratio is None else f"{st.median_time_ratio:.1f}"


def _row(name: str, st: FamilyStats) -> str:
    return (
        f"| {name} | {st.design} | {st.runs} | {_pct(st.reach_rate)} | {_pct(st.stop_rate)} | "
        f"{_pct(st.false_stop_rate)} | {_ratio(st)} |"
    )


def _endgame_cells(eg: Endgame) -> str:
    """The runs, the median time to come near, the median and mean time from near to reached,
    and each mode's mean.
    """
    return (
        f"{eg.runs} | {eg.near_median_s:.1f} | {eg.median_s:.1f} | {eg.mean_s:.1f} | "
        + " | ".join(f"{eg.mean_by_mode[m]:.1f}" for m in SHOWN)
        + " |"
    )


def _by_clock(runs: list[RunSummary], clock: dict[int, float], period: float) -> list[RunSummary]:
    """The runs on the worlds whose sensor is read every ``period`` s (``clock``: each seed's)."""
    return [r for r in runs if clock[r.spec.seed] == period]


def _costs(lagged: FamilyStats, clocked: FamilyStats, ideal: FamilyStats) -> list[str]:
    """The lag's cost (the lagging sensor against the instant one at 10 Hz), the clock's (the
    instant one at the sensor's rate against 10 Hz) and the rest's (lagging against that one).
    """
    t_lag, t_clock, t_ideal = (s.median_time_ratio for s in (lagged, clocked, ideal))
    if not (t_lag and t_clock and t_ideal):
        return ["-", "-", "-"]
    return [f"{t_lag / t_ideal:.2f}x", f"{t_clock / t_ideal:.2f}x", f"{t_lag / t_clock:.2f}x"]


def lagging(lines: list[str]) -> None:
    lines += [
        "## The lagging families",
        "",
        "Light sensors read at 2, 5 or 10 Hz, 0-2 samples late (up to 1 s), through a "
        "first-order response of up to 2 s; `robust` takes the delay and the response from the "
        "scenario's sensor. The last rows of each family are `robust` on the same worlds with an "
        "instant sensor read at the controller's 10 Hz, and with one still read at the sensor's "
        "own rate. The lag's cost is the first ratio; it is the product of the slow clock's "
        "(the instant sensor at its own rate against 10 Hz) and the delay's and response's "
        "(the lagging sensor against the instant one at the same rate). A run reaches when "
        "the robot stays within the radius, stopped there or still circling the peak; "
        "`stopped` is the share of runs that ended stopped (at the source or not).",
        "",
        "| family | design | runs | reach | stopped | false stops | time / bound (median) |",
        "|---|---|---|---|---|---|---|",
    ]
    time_rows, clock_rows = [], []
    for suite_name, fam in LAGGING:
        suite = load_suite(suite_name)
        family = suite.families[fam]
        radius = family.metric_radius
        name = f"{suite_name}/{fam}"
        for design in suite.designs:
            keep = KEPT if design == "robust" else ()
            runs = run_batch(
                family, make_specs([design], range(RUNS)), keep=keep, keep_every=KEEP_EVERY
            )
            st = family_stats(name, design, runs, radius)
            print(
                f"  {name} {design}: reach {st.reach_rate:.2f} stopped {st.stop_rate:.2f} "
                f"time/bound {_ratio(st)}"
            )
            lines.append(_row(name, st))
            if design == "robust":
                lagged_runs, lagged = runs, st
        sensors = {"lagging": lagged_runs}
        for label, keep_clock in (("instant, at its own rate", True), ("instant, 10 Hz", False)):
            sensors[label] = run_twins(
                family,
                "robust",
                range(RUNS),
                ideal=True,
                keep_clock=keep_clock,
                keep=KEPT,
                keep_every=KEEP_EVERY,
            )
        clocked, ideal = (
            family_stats(name, "robust", sensors[k], radius)
            for k in ("instant, at its own rate", "instant, 10 Hz")
        )
        lines.append(_row(f"{name}, instant sensor", ideal))
        lines.append(_row(f"{name}, instant sensor at its own rate", clocked))
        cost, clock, rest = _costs(lagged, clocked, ideal)
        lines.append(
            f"| | **the lag's cost** | | | | **{cost}**: the clock's {clock}, the delay's and "
            f"response's {rest} |"
        )
        near = NEAR * radius
        for label, runs in sensors.items():
            eg = endgame(runs, near, MODE_NAMES)
            print(f"  {name} {label}: to near {eg.near_median_s:.1f} s, then {eg.median_s:.1f} s")
            time_rows.append(f"| {name} | {label} | {near:g} m | {_endgame_cells(eg)}")
        clock = {seed: family.world(seed).sensor.sample_time for seed in range(RUNS)}
        for label, period in CLOCKS.items():
            part = [
                family_stats(name, "robust", _by_clock(runs, clock, period), radius)
                for runs in sensors.values()  # (lagging, at its own rate, at 10 Hz)
            ]
            clock_rows.append(
                f"| {name} | {label} | {part[0].runs} | "
                + " | ".join([_ratio(st) for st in part] + _costs(*part))
                + " |"
            )
    lines += [
        "",
        "Where the time goes, on the same runs of `robust`: the median time to come within "
        f"{NEAR:g} metric radii of the source, and from there to the time to source (the runs "
        "that reached), its median and mean, and the mean seconds in each mode (as in the "
        "slower clocks' table below).",
        "",
        "| family | sensor | near | " + ENDGAME_HEADER,
        "|---|" + "---|" * (6 + len(SHOWN)),
        *time_rows,
        "",
        "The lag's cost by the sensor's own clock, on the same runs: the worlds whose sensor is "
        "read at each rate, their median time over the bound with each sensor, and the ratios.",
        "",
        "| family | sensor's clock | worlds | time / bound: lagging | instant, at its own rate "
        "| instant, 10 Hz | the lag's cost | the clock's | the delay's and response's |",
        "|---|" + "---|" * 8,
        *clock_rows,
        "",
    ]


def gas(lines: list[str]) -> None:
    suite = load_suite("gas")
    lines += [
        "## The gas suite",
        "",
        suite.description + ".",
        "",
        "| family | design | runs | reach | stopped | false stops | time / bound (median) |",
        "|---|---|---|---|---|---|---|",
    ]
    for fam, family in suite.families.items():
        for design in suite.designs:
            runs = run_batch(family, make_specs([design], range(RUNS)))
            st = family_stats(fam, design, runs, family.metric_radius)
            print(
                f"  gas/{fam} {design}: reach {st.reach_rate:.2f} stopped {st.stop_rate:.2f} "
                f"time/bound {_ratio(st)}"
            )
            lines.append(_row(f"gas/{fam}", st))
    lines.append("")


def clocks(lines: list[str]) -> None:
    lines += [
        "## Slower clocks",
        "",
        "`robust` with its `sample_time` set (the controller and the sensor read once a "
        "sample), on the same worlds at each rate:",
        "",
        "| family | "
        + " | ".join(f"{k}: reach, time / bound" for k in CLOCKS)
        + " | 5 Hz / 10 Hz | 2 Hz / 10 Hz |",
        "|---|" + "---|" * (len(CLOCKS) + 2),
    ]
    near_rows = []
    for suite_name, fam in CLOCK_FAMILIES:
        family = load_suite(suite_name).families[fam]
        stats = {}
        for label, dt in CLOCKS.items():
            runs = run_batch(
                family,
                make_specs(["robust"], range(RUNS), {label: {"sample_time": dt}}),
                keep=KEPT,
                keep_every=KEEP_EVERY,
            )
            stats[label] = family_stats(fam, "robust", runs, family.metric_radius)
            near = NEAR * family.metric_radius
            eg = endgame(runs, near, MODE_NAMES)
            print(
                f"  {suite_name}/{fam} {label}: near to reached median {eg.median_s:.1f} s, "
                + ", ".join(f"{m} {eg.mean_by_mode[m]:.1f}" for m in SHOWN)
            )
            near_rows.append(f"| {suite_name}/{fam} | {label} | {near:g} m | {_endgame_cells(eg)}")
        cells = [f"{_pct(s.reach_rate)}, {_ratio(s)}" for s in stats.values()]
        base = stats["10 Hz"].median_time_ratio
        rel = [
            "-"
            if not (base and stats[k].median_time_ratio)
            else f"{stats[k].median_time_ratio / base:.2f}x"
            for k in ("5 Hz", "2 Hz")
        ]
        print(f"  {suite_name}/{fam}: " + ", ".join(cells) + " ratios " + " ".join(rel))
        lines.append(f"| {suite_name}/{fam} | " + " | ".join(cells + rel) + " |")
    lines += [
        "",
        "Where the time goes near the source, on the same runs: the median time to come within "
        f"{NEAR:g} metric radii of it, and from there to the time to source (the runs that "
        "reached), its median and mean, and the mean seconds in each of `robust`'s modes "
        "(`newton`: approaching and circling the fitted peak; `boundary`: following an "
        "obstacle's or a shadow's edge; `return`: back to where the best reading was taken, "
        "where no fit explains it).",
        "",
        "| family | clock | near | " + ENDGAME_HEADER,
        "|---|" + "---|" * (6 + len(SHOWN)),
        *near_rows,
        "",
    ]


def estimate(lines: list[str]) -> None:
    lines += [
        "## The delay, estimated",
        "",
        '`robust` with `sensor_delay = "estimate"`: it knows its sensor\'s response but not '
        "its delay, and finds the delay among nine hypotheses from 0 to `max_sensor_delay` "
        "(2 s) by their fits' residuals. The error is its estimate's at the end of each run "
        "against the world's true delay.",
        "",
        "| family | runs | reach | false stops | time / bound | error: median | 90th pct | worst |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for suite_name, fam in LAGGING:
        family = load_suite(suite_name).families[fam]
        runs = run_twins(
            family, "robust", range(RUNS), {"sensor_delay": "estimate"}, keep=["sensor_delay"]
        )
        st = family_stats(fam, "robust", runs, family.metric_radius)
        dt = family.make_controller("robust").sample_time
        err = delay_errors(family, runs, dt)
        print(
            f"  {suite_name}/{fam} estimate: reach {st.reach_rate:.2f} error median "
            f"{err.median_s:.3f} worst {err.worst_s:.3f}"
        )
        lines.append(
            f"| {suite_name}/{fam} | {st.runs} | {_pct(st.reach_rate)} | "
            f"{_pct(st.false_stop_rate)} | {_ratio(st)} | {err.median_s:.2f} s | "
            f"{err.p90_s:.2f} s | {err.worst_s:.2f} s |"
        )
    lines.append("")


def main() -> None:
    print("sensors that lag")
    t0 = time.perf_counter()
    lines = [
        "# Sensors that lag: results",
        "",
        "Written by `python benchmarks/bench_lag.py` (part of `make bench`); every figure is "
        f"over {RUNS} seeded runs per row. See [sensors that lag](sensor-lag.md) for what "
        "`robust` does with a lagging sensor and why.",
        "",
    ]
    lagging(lines)
    gas(lines)
    clocks(lines)
    estimate(lines)
    lines.append(f"The whole page took {time.perf_counter() - t0:.0f} s to measure.")
    PAGE.write_text("\n".join(lines) + "\n")
    print(f"  wrote {PAGE.relative_to(DOCS.parent)} ({time.perf_counter() - t0:.0f} s)")


if __name__ == "__main__":
    main()
