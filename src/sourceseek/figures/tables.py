"""The tables the command line prints (rich): one run's metrics, a comparison's statistics,
a benchmark's figures per family and design.
"""

from __future__ import annotations

from typing import Any

from rich.table import Table
from rich.text import Text

from ..sim.metrics import METRIC_FIELDS
from ..sim.results import RunResult


def metrics_table(runs: list[RunResult], title: str) -> Table:
    """One row per run: the metrics of ``run``."""
    t = Table(title=title, title_justify="left")
    for col in (
        "controller",
        "time to source (s)",
        "stop (s)",
        "final dist (m)",
        "residual (m)",
        "path (m)",
        "reached",
        "stopped",
    ):
        t.add_column(col, justify="right" if col != "controller" else "left")

    def f(x: float | None, d: int = 2) -> str:
        return "-" if x is None else f"{x:.{d}f}"

    walls = any(r.metrics.min_clearance_m is not None for r in runs)
    if walls:
        t.add_column("collisions", justify="right")
        t.add_column("min clear (m)", justify="right")
    for r in runs:
        m = r.metrics
        t.add_row(
            r.controller,
            f(m.time_to_source_s),
            f(m.stop_time_s),
            f"{m.final_distance_m:.4f}",
            f"{m.residual_oscillation_m:.4f}",
            f(m.path_length_m, 1),
            "yes" if m.reached else "no",
            "yes" if m.stopped else "no",
            *((str(m.collisions), f(m.min_clearance_m, 3)) if walls else ()),
        )
    return t


def stats_table(cmp: Any, title: str) -> Table:
    """One row per design of a comparison: reach and stop rates, median [IQR] of each metric."""
    t = Table(title=title, title_justify="left")
    t.add_column("controller")
    t.add_column("reach", justify="right")
    t.add_column("stop", justify="right")
    heads = {
        "time_to_source_s": "time to source (s)",
        "final_distance_m": "final dist (m)",
        "stop_time_s": "stop (s)",
        "residual_oscillation_m": "residual (m)",
        "path_length_m": "path (m)",
        "min_clearance_m": "min clear (m)",
    }
    walls = any(row["min_clearance_m"].count for row in cmp.stats.values())
    shown = [m for m in METRIC_FIELDS if walls or m != "min_clearance_m"]
    for m in shown:
        t.add_column(f"{heads.get(m, m)}\nmedian [IQR]", justify="right")
    if walls:
        t.add_column("collided", justify="right")
        t.add_column("collisions\nper run", justify="right")
    for name, row in cmp.stats.items():
        cells = []
        for m in shown:
            st = row[m]
            if st.median is None:
                cells.append("-")
            else:
                d = 1 if m in ("time_to_source_s", "stop_time_s", "path_length_m") else 4
                cells.append(f"{st.median:.{d}f} [{st.q1:.{d}f}, {st.q3:.{d}f}]")
        if walls:
            cells += [f"{row['collision_rate']:.0%}", f"{row['collisions_per_run']:.2f}"]
        t.add_row(name, f"{row['reach_rate']:.0%}", f"{row['stop_rate']:.0%}", *cells)
    return t


def benchmark_table(stats: Any, title: str) -> Table:
    """One row per family and design: the suite's figures."""
    t = Table(title=title, title_justify="left")
    for col in (
        "family",
        "design",
        "runs",
        "reach",
        "stop",
        "false stop",
        "time / bound\n(median)",
        "time to source\n(median, s)",
        "final dist\n(median, m)",
    ):
        t.add_column(col, justify="left" if col in ("family", "design") else "right")
    walls = any(st.median_min_clearance_m is not None for st in stats)
    if walls:
        t.add_column("collided", justify="right")
        t.add_column("collisions\nper run", justify="right")
        t.add_column("min clear\n(median, m)", justify="right")
        t.add_column("redrawn\nworlds", justify="right")

    def f(x: float | None) -> str:
        return "-" if x is None else f"{x:.1f}"

    for st in stats:
        t.add_row(
            st.family,
            st.design,
            str(st.runs),
            f"{st.reach_rate:.0%}",
            f"{st.stop_rate:.0%}",
            f"{st.false_stop_rate:.0%}",
            f(st.median_time_ratio),
            f(st.median_time_to_source_s),
            f"{st.median_final_distance_m:.3f}",
            *(
                (
                    f"{st.collision_rate:.0%}",
                    f"{st.collisions_per_run:.2f}",
                    "-"
                    if st.median_min_clearance_m is None
                    else f"{st.median_min_clearance_m:.3f}",
                    str(st.redraws),
                )
                if walls
                else ()
            ),
        )
    return t


def tune_table(result: Any) -> Table:
    """A study's best parameters, their search ranges and importances, and how they did on the
    tuning seeds (and on fresh ones, if validated).
    """
    t = Table(
        title=f"{result.study.study_name}: best of {result.trials_done} trials "
        f"({result.design} on {result.target.name})",
        title_justify="left",
    )
    for col in ("parameter", "best", "searched", "importance"):
        t.add_column(col, justify="left" if col in ("parameter", "searched") else "right")
    space = {p.name: p for p in result.space}
    for name, value in result.best_params.items():
        imp = result.importances.get(name)
        t.add_row(
            name,
            f"{value:.4g}" if isinstance(value, float) else str(value),
            Text(space[name].describe() if name in space else ""),  # no ":100:" emoji
            "-" if imp is None else f"{imp:.2f}",
        )
    rows = [("tuning seeds", result.best_score)]
    if result.validation is not None:
        rows.append(("fresh seeds", result.validation))
    for label, s in rows:
        ratio = "-" if s.median_time_ratio is None else f"{s.median_time_ratio:.1f}"
        t.add_section()
        t.add_row(
            f"{label} ({s.runs} runs)",
            f"reach {s.reach_rate:.0%}",
            f"false stops {s.false_stop_rate:.0%}, time / bound {ratio}",
            f"loss {s.loss:.3f}",
        )
    return t


def sweep_table(result: Any, title: str) -> Table:
    """One row per grid point: its values and its score."""
    t = Table(title=title, title_justify="left")
    for a in result.axes:
        t.add_column(a.name, justify="right")
    for col in (
        "reach",
        "stop",
        "false stop",
        "time / bound\n(median)",
        "final dist\n(median, m)",
        "loss",
    ):
        t.add_column(col, justify="right")
    for p, s in zip(result.points, result.scores, strict=True):
        ratio = "-" if s.median_time_ratio is None else f"{s.median_time_ratio:.1f}"
        t.add_row(
            *(Text(f"{v:g}" if isinstance(v, float) else str(v)) for v in p.values()),
            f"{s.reach_rate:.0%}",
            f"{s.stop_rate:.0%}",
            f"{s.false_stop_rate:.0%}",
            ratio,
            f"{s.median_final_distance_m:.3f}",
            f"{s.loss:.3f}",
        )
    return t
