"""The paper reproduction: run the paper's scenarios, write figures and ``report.md``.

The report puts each of the paper's claims beside what this implementation measures, and shows
what every literal (``paper``) reading of an ambiguity does on its own, so a reader can see both
that the corrections matter and by how much.
"""

from __future__ import annotations

import json
import math
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from . import plotting
from .controllers import controller_class
from .fields import Field
from .metrics import Metrics
from .results import RunResult
from .scenario import Scenario, load_scenario, run_scenario

# Alternative readings of the paper's ambiguities (DESIGN.md section 2), as GEKF-design overrides.
READINGS: list[tuple[str, str, dict]] = [
    ("#1", "J = x1 + x2 (literal signed sum, a clamped at 0)", {"j_mode": "signed_sum"}),
    ("#1", "J = |x1| + |x2|", {"j_mode": "abs_sum"}),
    ("#2", "printed pairing (f-term with K cos, a-term with K sin)", {"pairing": "paper"}),
    ("#3", "GEKF states = LBS entries, divided by cos, sin (clamped to >= 0.2) and a",
     {"parametrisation": "paper"}),
    ("#3", "the same with the clamp at 0.05", {"parametrisation": "paper",
                                               "singularity_guard": 0.05}),
    ("#4", "innovation y - C X", {"innovation": "paper"}),
    ("#6", "no HPF drift term in the measurement model", {"hpf_drift": "paper"}),
    ("#7", "lambda per sample", {"adaptation_units": "per_sample"}),
    ("#10", "e(0) = 0 (HPF not at rest)", {"hpf_init": "zero"}),
    ("-", "a scales the dither only, objective gain c (eq. extended_system, kappa = 0)",
     {"objective_gain_exponent": 0.0}),
    ("-", "a scales both terms, objective gain c a / a0 (the class of Section 2, kappa = 1)",
     {"objective_gain_exponent": 1.0}),
    ("-", "x5 filtered, not reset to the latest output", {"output_state": "paper"}),
    ("-", "one-sample displacement from K even when commands are held",
     {"dither_integral": "paper"}),
]
ALL_PAPER = {"j_mode": "signed_sum", "pairing": "paper", "parametrisation": "paper",
             "objective_gain_exponent": 0.0,
             "innovation": "paper", "hpf_drift": "paper", "hpf_init": "zero",
             "output_state": "paper", "dither_integral": "paper", "stop_turning": "paper"}


@dataclass
class ReadingResult:
    ref: str
    reading: str
    metrics: Metrics
    gradient_rms_error: float   # GEKF gradient estimate vs the true gradient, 5 s to 60 s


def gradient_rms_error(run: RunResult, field: Field, t0: float = 5.0, t1: float = 60.0) -> float:
    """RMS norm of (estimated - true) gradient over ``[t0, t1]``: how well the GEKF tracks."""
    sel = (run.time >= t0) & (run.time <= t1)
    est = np.column_stack([run["grad_x"][sel], run["grad_y"][sel]])
    err = est - field.gradient(run.position[sel])
    with np.errstate(over="ignore", invalid="ignore"):
        val = float(np.sqrt(np.mean(np.sum(err * err, axis=1))))
    return val if np.isfinite(val) else math.inf


def readings(scenario: Scenario, controller: str = "gekf") -> list[ReadingResult]:
    """Run the scenario's design with the default reading, each literal reading alone, and all
    literal readings together."""
    field = scenario.field.build()
    base = dict(scenario.controllers.get(controller, {}))
    variants = [("", "default (corrected) readings", {})] + READINGS + \
        [("all", "every literal reading together", ALL_PAPER)]
    out = []
    for ref, label, overrides in variants:
        ctrl = controller_class(controller)(**{**base, **overrides})
        run = scenario.simulate(ctrl)
        # keep the numbers, drop the arrays
        out.append(ReadingResult(ref, label, run.metrics, gradient_rms_error(run, field)))
    return out


def _fmt(x: float | None, digits: int = 1, unit: str = "") -> str:
    if x is None:
        return "never"
    return f"{x:.{digits}f}{unit}"


def _metrics_row(m: Metrics) -> str:
    if not m.final_distance_m < 1e3:   # a literal reading that blew up: say so, not 1e253 m
        return f"{_fmt(m.time_to_source_s)} | {_fmt(m.stop_time_s)} | diverged | diverged | -"
    return (f"{_fmt(m.time_to_source_s)} | {_fmt(m.stop_time_s)} | "
            f"{m.final_distance_m:.2g} | {m.residual_oscillation_m:.2g} | {m.path_length_m:.0f}")


def reproduce(out: str | Path) -> Path:
    """Reproduce the paper's simulation into ``out``: figures, ``runs.json`` and ``report.md``."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    lines = ["# sourceseek: the paper reproduced", "",
             "Elgohary, Eisa, Bajpai, *Model-Free and Real-Time Unicycle-Based Source Seeking "
             "with Differential Wheeled Robotic Experiments* (arXiv 2501.02184), reproduced on "
             "the built-in simulator. Made by `make run` (`sourceseek reproduce --out out`).", ""]

    sc = load_scenario("paper-sim")
    runs = run_scenario(sc)
    by = {r.controller: r for r in runs}
    field = sc.field.build()
    plotting.save(plotting.paper_figure(runs, field, "paper-sim: proposed (red) vs baseline "
                                        "(blue)"), out / "paper-sim.png")
    plotting.save(plotting.signals_figure(runs), out / "paper-sim-signals.png")
    g, d = by["gekf"].metrics, by["durr"].metrics
    lines += [
        "## Simulation (`paper-sim`)", "",
        f"Quadratic field, start (2, 2), {sc.duration:.0f} s, {sc.clock} clock, plant RK4 at "
        f"{sc.plant_step * 1e3:g} ms, metric radius {sc.metric_radius} m.", "",
        "![paper-sim](paper-sim.png)", "", "![signals](paper-sim-signals.png)", "",
        "| the paper says | paper | ours (default readings) |", "|---|---|---|",
        f"| proposed design converges faster than the baseline | figure only | proposed within "
        f"{sc.metric_radius} m for good at {_fmt(g.time_to_source_s, unit=' s')}; baseline "
        f"{_fmt(d.time_to_source_s, unit=' s')} |",
        f"| with less oscillation | figure only | residual oscillation (last 10 %) "
        f"{g.residual_oscillation_m:.2g} m vs {d.residual_oscillation_m:.2g} m |",
        f"| the robot fully stops at the source | stated | stop at "
        f"{_fmt(g.stop_time_s, unit=' s')}, final distance {g.final_distance_m * 1e3:.2g} mm; "
        f"baseline never stops |", "",
        "| controller | time to source (s) | stop (s) | final distance (m) | residual (m) "
        "| path (m) |", "|---|---|---|---|---|---|",
        f"| proposed (gekf) | {_metrics_row(g)} |",
        f"| baseline (durr) | {_metrics_row(d)} |"]
    sampled = run_scenario(sc.model_copy(update={"clock": "sampled"}))
    for r in sampled:
        dt = sc.controllers[r.controller]["sample_time"]
        lines.append(f"| {r.controller}, sampled clock (controller every {dt:g} s, zero-order "
                     f"hold) | {_metrics_row(r.metrics)} |")
    lines += ["",
        "### Each literal reading of the paper on its own", "",
        "The proposed design on `paper-sim` with the default readings, then with one literal "
        "(`paper`) reading at a time, then with all of them (see the README's ambiguity table).",
        "The last column is the RMS error of the GEKF's gradient estimate from 5 s to 60 s (the "
        "true gradient there has norm 0.3 to 2.5): it is where the readings differ most.", "",
        "| # | reading | time to source (s) | stop (s) | final distance (m) | residual (m) "
        "| path (m) | gradient error |", "|---|---|---|---|---|---|---|---|"]
    for rr in readings(sc):
        lines.append(f"| {rr.ref} | {rr.reading} | {_metrics_row(rr.metrics)} | "
                     f"{rr.gradient_rms_error:.3g} |")
    lines += ["", f"Wall time of this report: {time.perf_counter() - t0:.1f} s.", ""]
    (out / "runs.json").write_text(json.dumps(
        {"scenario": sc.name, "runs": [r.to_json_dict() for r in runs]}, indent=2))
    path = out / "report.md"
    path.write_text("\n".join(lines))
    return path
