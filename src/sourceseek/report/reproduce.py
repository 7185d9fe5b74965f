"""The paper reproduction's report: the runner's data (:mod:`sourceseek.report.experiments`) written
into the Markdown template ``templates/report.md``.

The template holds the prose and the paper's own numbers; this module only formats ours. The
report puts each of the paper's claims beside what this implementation measures, and shows what
every literal (``paper``) reading of an ambiguity does on its own, so a reader can see both
that the corrections matter and by how much.
"""

from __future__ import annotations

import json
import time
from importlib import resources
from pathlib import Path
from string import Template
from typing import Any

from ..output import write_text
from ..sim.metrics import Metrics, moves_reached
from ..sim.results import RunResult
from .experiments import EXPERIMENTS, ReproductionData, run_all


def _template(name: str) -> Template:
    return Template((resources.files("sourceseek.report") / "templates" / name).read_text())


def _fmt(x: float | None, digits: int = 1, unit: str = "") -> str:
    if x is None:
        return "never"
    return f"{x:.{digits}f}{unit}"


def _metrics_row(m: Metrics) -> str:
    if not m.final_distance_m < 1e3:  # a literal reading that blew up: say so, not 1e253 m
        return f"{_fmt(m.time_to_source_s)} | {_fmt(m.stop_time_s)} | diverged | diverged | -"
    return (
        f"{_fmt(m.time_to_source_s)} | {_fmt(m.stop_time_s)} | "
        f"{m.final_distance_m:.2g} | {m.residual_oscillation_m:.2g} | {m.path_length_m:.0f}"
    )


def _dist(run: RunResult) -> str:
    d = run.metrics.final_distance_m
    return f"{d:.3g} m" if d < 1e3 else "diverged"


def _reach_and_final(run: RunResult) -> str:
    return f"{_fmt(run.metrics.time_to_source_s, unit=' s')} (final distance {_dist(run)})"


def _reach_stop_final(run: RunResult) -> str:
    m = run.metrics
    return (
        f"reach {_fmt(m.time_to_source_s, unit=' s')}, stop {_fmt(m.stop_time_s, unit=' s')} "
        f"(final distance {_dist(run)})"
    )


def _stat(st: Any, digits: int) -> str:
    """A median with its interquartile range, or a dash where no run has the metric."""
    if st.median is None:
        return "-"
    return f"{st.median:.{digits}f} [{st.q1:.{digits}f}, {st.q3:.{digits}f}]"


EXPERIMENT_TABLE = (
    "paper-experiment-ideal",
    "paper-experiment-tb3",
    "paper-light-ideal",
    "paper-light-tb3",
)
FIGURE_SECTIONS = (*EXPERIMENT_TABLE, "paper-moving-light")


def summary_values(data: ReproductionData) -> dict[str, str]:
    """The values of the claims table (``templates/summary.md``, the README's table)."""
    sc = data.scenarios["paper-sim"]
    g, d = data.runs["paper-sim"]["gekf"].metrics, data.runs["paper-sim"]["durr"].metrics
    return {
        "radius": f"{sc.metric_radius}",
        "gekf_tts": _fmt(g.time_to_source_s, unit=" s"),
        "durr_tts": _fmt(d.time_to_source_s, unit=" s"),
        "gekf_residual": f"{g.residual_oscillation_m:.2g}",
        "durr_residual": f"{d.residual_oscillation_m:.2g}",
        "gekf_stop": _fmt(g.stop_time_s, unit=" s"),
        "gekf_final_mm": f"{g.final_distance_m * 1e3:.2g}",
    }


def report_values(data: ReproductionData, summary: str, wall: float) -> dict[str, str]:
    """Every value of ``templates/report.md``, formatted."""
    runs, scs = data.runs, data.scenarios
    sim = scs["paper-sim"]
    sampled = []
    for r in runs["paper-sim-sampled"].values():
        dt = sim.controllers[r.controller]["sample_time"]
        sampled.append(
            f"| {r.controller}, sampled clock (controller every {dt:g} s, zero-order hold) | "
            f"{_metrics_row(r.metrics)} |"
        )
    noisy = data.noisy
    noisy_rows = [
        f"| `{name}` | {row['reach_rate']:.0%} | {row['stop_rate']:.0%} | "
        f"{_stat(row['time_to_source_s'], 1)} | {_stat(row['residual_oscillation_m'], 4)} | "
        f"{_stat(row['final_distance_m'], 4)} | {_stat(row['path_length_m'], 0)} |"
        for name, row in noisy.stats.items()
    ]
    ratio = (
        noisy.stats["gekf"]["residual_oscillation_m"].median
        / noisy.stats["durr"]["residual_oscillation_m"].median
    )
    moving = runs["paper-moving-light"]["gekf"]
    hit = moves_reached(moving.time, moving.position, moving.source, moving.metric_radius)
    e, light = runs["paper-experiment-tb3"], runs["paper-light-tb3"]
    tb3 = data.tb3
    tb3_rows = []
    for c, v in tb3["designs"].items():
        med = v["median_time_s"]
        over_bound = "-" if med is None else f"{med / tb3['bound_s']:.1f}"
        tb3_rows.append(
            f"| `tb3-light` | {c} | {v['reached']} % | {_fmt(med)} | {over_bound} | "
            f"{v['median_final_m']:.3g} |"
        )
    figures = []
    for name in FIGURE_SECTIONS:
        figures += [
            f"### `{name}`",
            "",
            f"![{name}]({name}.png)",
            "",
            f"![{name} signals]({name}-signals.png)",
            "",
        ]
    return {
        "summary": summary,
        "radius": f"{sim.metric_radius}",
        "sim_duration": f"{sim.duration:.0f}",
        "sim_clock": sim.clock,
        "sim_step_ms": f"{sim.plant_step * 1e3:g}",
        "gekf_row": _metrics_row(runs["paper-sim"]["gekf"].metrics),
        "durr_row": _metrics_row(runs["paper-sim"]["durr"].metrics),
        "sampled_rows": "\n".join(sampled),
        "reading_rows": "\n".join(
            f"| {rr.ref} | {rr.reading} | {_metrics_row(rr.metrics)} | "
            f"{rr.gradient_rms_error:.3g} |"
            for rr in data.readings
        ),
        "noisy_runs": str(noisy.stats["gekf"]["runs"]),
        "noisy_std": f"{noisy.noise.std:g}",
        "noisy_duration": f"{noisy.scenario.duration:.0f}",
        "noisy_radius": f"{noisy.scenario.metric_radius}",
        "noisy_rows": "\n".join(noisy_rows),
        "noisy_ratio": f"{ratio:.2f}",
        "exp_gekf": _reach_and_final(e["gekf"]),
        "exp_durr": _reach_and_final(e["durr"]),
        "light_gekf": _reach_stop_final(light["gekf"]),
        "light_per_sample": _reach_stop_final(runs["light-per-sample"]["gekf"]),
        "light_durr_residual": f"{light['durr'].metrics.residual_oscillation_m:.3g}",
        "si_experiment": _reach_and_final(runs["si-experiment"]["single-integrator"]),
        "si_light": _reach_and_final(runs["si-light"]["single-integrator"]),
        "moving": f"{sum(hit)} of {len(hit)} positions reached",
        "experiment_rows": "\n".join(
            f"| `{name}` | {c} | {_metrics_row(r.metrics)} |"
            for name in EXPERIMENT_TABLE
            for c, r in runs[name].items()
        ),
        "experiment_figures": "\n".join(figures),
        "tb3_runs": str(tb3["runs"]),
        "tb3_rows": "\n".join(tb3_rows),
        "tb3_moving": str(tb3["moving_all_reached"]),
        "tb3_gap": f"{tb3['gap_m']:.2f}",
        "tb3_bound": f"{tb3['bound_s']:.1f}",
        "wall": f"{wall:.1f}",
    }


def reproduce(out: str | Path) -> Path:
    """Reproduce the paper into ``out``: figures, ``runs.json``, ``summary.md`` (the README's
    table) and ``report.md``.
    """
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    data = run_all(out)
    summary = _template("summary.md").substitute(summary_values(data))
    text = _template("report.md").substitute(report_values(data, summary, time.perf_counter() - t0))
    drawn = [exp.key for exp in EXPERIMENTS if exp.figures]
    write_text(
        out / "runs.json",
        json.dumps({k: [r.to_json_dict() for r in data.runs[k].values()] for k in drawn}, indent=2),
    )
    write_text(out / "summary.md", summary)
    return write_text(out / "report.md", text)
