"""The paper reproduction: run the paper's scenarios, write figures and ``report.md``.

The report puts each of the paper's claims beside what this implementation measures, and shows
what every literal (``paper``) reading of an ambiguity does on its own, so a reader can see both
that the corrections matter and by how much.
"""

from __future__ import annotations

import json
import math
import time
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from . import plotting
from .fields import Field
from .metrics import Metrics, moves_reached
from .output import write_text
from .results import RunResult
from .robots import DifferentialDrive
from .runs import run_scenario
from .scenario import Scenario, load_scenario

# Alternative readings of the paper's ambiguities (the ambiguity table of docs/paper.md), as
# GEKF-design overrides.
READINGS: list[tuple[str, str, dict]] = [
    ("#1", "J = x1 + x2 (literal signed sum, a clamped at 0)", {"j_mode": "signed_sum"}),
    ("#1", "J = |x1| + |x2|", {"j_mode": "abs_sum"}),
    ("#2", "printed pairing (f-term with K cos, a-term with K sin)", {"pairing": "paper"}),
    (
        "#3",
        "GEKF states = LBS entries, divided by cos, sin (clamped to >= 0.2) and a",
        {"parametrisation": "paper"},
    ),
    (
        "#3",
        "the same with the clamp at 0.05",
        {"parametrisation": "paper", "singularity_guard": 0.05},
    ),
    ("#4", "innovation y - C X", {"innovation": "paper"}),
    ("#6", "no HPF drift term in the measurement model", {"hpf_drift": "paper"}),
    ("#7", "lambda per sample", {"adaptation_units": "per_sample"}),
    ("#10", "e(0) = 0 (HPF not at rest)", {"hpf_init": "zero"}),
    (
        "-",
        "a scales the dither only, objective gain c (eq. extended_system, kappa = 0)",
        {"objective_gain_exponent": 0.0},
    ),
    (
        "-",
        "a scales both terms, objective gain c a / a0 (the class of Section 2, kappa = 1)",
        {"objective_gain_exponent": 1.0},
    ),
    ("-", "x5 filtered, not reset to the latest output", {"output_state": "paper"}),
    (
        "-",
        "one-sample displacement from K even when commands are held",
        {"dither_integral": "paper"},
    ),
]
ALL_PAPER = {
    "j_mode": "signed_sum",
    "pairing": "paper",
    "parametrisation": "paper",
    "objective_gain_exponent": 0.0,
    "innovation": "paper",
    "hpf_drift": "paper",
    "hpf_init": "zero",
    "output_state": "paper",
    "dither_integral": "paper",
    "stop_turning": "paper",
}


@dataclass
class ReadingResult:
    """One reading of one of the paper's ambiguities, measured."""

    ref: str
    reading: str
    metrics: Metrics
    gradient_rms_error: float  # GEKF gradient estimate vs the true gradient, 5 s to 60 s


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
    literal readings together.
    """
    field = scenario.built_field()
    variants = (
        [("", "default (corrected) readings", {})]
        + READINGS
        + [("all", "every literal reading together", ALL_PAPER)]
    )
    out = []
    for ref, label, overrides in variants:
        ctrl = scenario.make_controller(controller, **overrides)
        run = scenario.simulate(ctrl)
        # keep the numbers, drop the arrays
        out.append(ReadingResult(ref, label, run.metrics, gradient_rms_error(run, field)))
    return out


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


def reproduce(out: str | Path) -> Path:
    """Reproduce the paper's simulation into ``out``: figures, ``runs.json`` and ``report.md``."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    lines = [
        "# sourceseek: the paper reproduced",
        "",
        "Elgohary, Eisa, Bajpai, *Model-Free and Real-Time Unicycle-Based Source Seeking "
        "with Differential Wheeled Robotic Experiments* (arXiv 2501.02184), reproduced on "
        "the built-in simulator. Made by `make run` (`sourceseek reproduce --out out`).",
        "",
    ]

    sc = load_scenario("paper-sim")
    runs = run_scenario(sc)
    by = {r.controller: r for r in runs}
    field = sc.built_field()
    plotting.save(
        plotting.paper_figure(runs, field, "paper-sim: proposed (red) vs baseline (blue)"),
        out / "paper-sim.png",
    )
    plotting.save(plotting.signals_figure(runs), out / "paper-sim-signals.png")
    g, d = by["gekf"].metrics, by["durr"].metrics
    lines += [
        "## Simulation (`paper-sim`)",
        "",
        f"Quadratic field, start (2, 2), {sc.duration:.0f} s, {sc.clock} clock, plant RK4 at "
        f"{sc.plant_step * 1e3:g} ms, metric radius {sc.metric_radius} m.",
        "",
        "![paper-sim](paper-sim.png)",
        "",
        "![signals](paper-sim-signals.png)",
        "",
    ]
    claims = [
        "| the paper says | paper | ours (default readings) |",
        "|---|---|---|",
        f"| proposed design converges faster than the baseline | figure only | proposed within "
        f"{sc.metric_radius} m for good at {_fmt(g.time_to_source_s, unit=' s')}; baseline "
        f"{_fmt(d.time_to_source_s, unit=' s')} |",
        f"| with less oscillation | figure only | residual oscillation (last 10 %) "
        f"{g.residual_oscillation_m:.2g} m vs {d.residual_oscillation_m:.2g} m |",
        f"| the robot fully stops at the source | stated | stop at "
        f"{_fmt(g.stop_time_s, unit=' s')}, final distance {g.final_distance_m * 1e3:.2g} mm; "
        f"baseline never stops |",
    ]
    lines += [
        *claims,
        "",
        "| controller | time to source (s) | stop (s) | final distance (m) | residual (m) "
        "| path (m) |",
        "|---|---|---|---|---|---|",
        f"| proposed (gekf) | {_metrics_row(g)} |",
        f"| baseline (durr) | {_metrics_row(d)} |",
    ]
    sampled = run_scenario(sc.model_copy(update={"clock": "sampled"}))
    for r in sampled:
        dt = sc.controllers[r.controller]["sample_time"]
        lines.append(
            f"| {r.controller}, sampled clock (controller every {dt:g} s, zero-order "
            f"hold) | {_metrics_row(r.metrics)} |"
        )
    lines += [
        "",
        "### Each literal reading of the paper on its own",
        "",
        "The proposed design on `paper-sim` with the default readings, then with one literal "
        "(`paper`) reading at a time, then with all of them (see the ambiguity table of "
        "docs/paper.md).",
        "The last column is the RMS error of the GEKF's gradient estimate from 5 s to 60 s (the "
        "true gradient there has norm 0.3 to 2.5): it is where the readings differ most.",
        "",
        "| # | reading | time to source (s) | stop (s) | final distance (m) | residual (m) "
        "| path (m) | gradient error |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for rr in readings(sc):
        lines.append(
            f"| {rr.ref} | {rr.reading} | {_metrics_row(rr.metrics)} | "
            f"{rr.gradient_rms_error:.3g} |"
        )
    all_runs = {sc.name: runs}
    lines += [""] + noisy_statistics(out)
    lines += [""] + experiments(out, all_runs)
    lines += ["", f"Wall time of this report: {time.perf_counter() - t0:.1f} s.", ""]
    write_text(
        out / "runs.json",
        json.dumps(
            {name: [r.to_json_dict() for r in rs] for name, rs in all_runs.items()}, indent=2
        ),
    )
    # the table the README shows (make run puts it there, with tools/readme_results.py)
    write_text(out / "summary.md", "\n".join(claims) + "\n")
    path = write_text(out / "report.md", "\n".join(lines))
    return path


def _scenario_runs(
    name: str, out: Path, all_runs: dict | None, controllers=None, **overrides
) -> tuple[Scenario, dict[str, RunResult]]:
    """Run a scenario's controllers; unless ``all_runs`` is None (a variant run with other
    controllers or parameters), save the scenario's figures and remember its runs.
    """
    sc = load_scenario(name)
    runs = []
    for c in controllers or list(sc.controllers):
        with warnings.catch_warnings():  # the paper's w dt >= pi is reported, not warned about
            warnings.simplefilter("ignore", UserWarning)
            ctrl = sc.make_controller(c, **overrides.get(c, {}))
        with np.errstate(all="ignore"):
            runs.append(sc.simulate(ctrl))
    if all_runs is None:
        return sc, {r.controller: r for r in runs}
    all_runs[name] = runs
    field = sc.built_field()
    plotting.save(plotting.paper_figure(runs, field, name), out / f"{name}.png")
    robot = sc.robot.build()
    limits = (robot.max_linear, robot.max_angular) if isinstance(robot, DifferentialDrive) else None
    plotting.save(plotting.signals_figure(runs, limits), out / f"{name}-signals.png")
    return sc, {r.controller: r for r in runs}


def _moves(run: RunResult) -> str:
    hit = moves_reached(run.time, run.position, run.source, run.metric_radius)
    return f"{sum(hit)} of {len(hit)} positions reached"


def experiments(out: Path, all_runs: dict) -> list[str]:
    """The paper's robot experiments, in simulation, and our TurtleBot3 parameter sets."""
    lines = [
        "## The experiments, in simulation",
        "",
        "Each experiment runs as the paper ran it, with its own numbers, at 10 Hz with a "
        "zero-order hold: on an ideal unicycle (`-ideal`) and on a TurtleBot3 Burger "
        "(`-tb3`: 0.22 m/s, 2.84 rad/s, wheel limits, 0.01 truncation). Metric radius "
        "0.1 m. The light layout is ours (the paper gives none): see docs/paper.md.",
        "",
    ]
    rows = ["| the paper reports | paper | ours | scenario, reading |", "|---|---|---|---|"]
    per = [
        "| scenario | controller | time to source (s) | stop (s) | final distance (m) | "
        "residual (m) | path (m) |",
        "|---|---|---|---|---|---|---|",
    ]
    results = {}
    for name in (
        "paper-experiment-ideal",
        "paper-experiment-tb3",
        "paper-light-ideal",
        "paper-light-tb3",
    ):
        sc, by = _scenario_runs(name, out, all_runs)
        results[name] = by
        for c, r in by.items():
            per.append(f"| `{name}` | {c} | {_metrics_row(r.metrics)} |")
    si_exp = _scenario_runs(
        "paper-experiment-ideal",
        out,
        None,
        ["single-integrator"],
        **{
            "single-integrator": {
                k: v
                for k, v in load_scenario("paper-experiment-ideal").controllers["gekf"].items()
                if k in _SI_KEYS
            }
        },
    )[1]
    si_light = _scenario_runs(
        "paper-light-ideal",
        out,
        None,
        ["single-integrator"],
        **{
            "single-integrator": {
                k: v
                for k, v in load_scenario("paper-light-ideal").controllers["gekf"].items()
                if k in _SI_KEYS
            }
        },
    )[1]
    per_sample = _scenario_runs(
        "paper-light-tb3", out, None, ["gekf"], gekf={"adaptation_units": "per_sample"}
    )[1]["gekf"]
    e, l_ = results["paper-experiment-tb3"], results["paper-light-tb3"]
    rows += [
        f"| known objective: proposed reaches (1, 1) | about 350 s | "
        f"{_fmt(e['gekf'].metrics.time_to_source_s, unit=' s')} "
        f"(final distance {_dist(e['gekf'])}) | `paper-experiment-tb3`, default |",
        f"| known objective: baseline | about 2000 s | "
        f"{_fmt(e['durr'].metrics.time_to_source_s, unit=' s')} "
        f"(final distance {_dist(e['durr'])}) | `paper-experiment-tb3` |",
        f"| light: proposed reaches the source and stops | under 24 s | reach "
        f"{_fmt(l_['gekf'].metrics.time_to_source_s, unit=' s')}, stop "
        f"{_fmt(l_['gekf'].metrics.stop_time_s, unit=' s')} (final distance "
        f"{_dist(l_['gekf'])}) | `paper-light-tb3`, lambda per second |",
        f"| the same with lambda per sample (ambiguity #7) | under 24 s | reach "
        f"{_fmt(per_sample.metrics.time_to_source_s, unit=' s')}, stop "
        f"{_fmt(per_sample.metrics.stop_time_s, unit=' s')} (final distance "
        f"{_dist(per_sample)}) | `paper-light-tb3`, `adaptation_units = per_sample` |",
        f"| light: baseline oscillates | noisy, prolonged | residual "
        f"{l_['durr'].metrics.residual_oscillation_m:.3g} m | `paper-light-tb3` |",
        f"| single integrator, known objective | about 40,000 s | "
        f"{_fmt(si_exp['single-integrator'].metrics.time_to_source_s, unit=' s')} (final "
        f"distance {_dist(si_exp['single-integrator'])}) | `paper-experiment-ideal`, our "
        f"reconstruction with the experiment's numbers, ideal point robot |",
        f"| single integrator, light | about 3,000 s | "
        f"{_fmt(si_light['single-integrator'].metrics.time_to_source_s, unit=' s')} (final "
        f"distance {_dist(si_light['single-integrator'])}) | `paper-light-ideal`, as above |",
    ]
    sc, by = _scenario_runs("paper-moving-light", out, all_runs)
    rows.append(
        f"| moving light: the robot follows the light over three moves | yes (figure) | "
        f"{_moves(by['gekf'])} | `paper-moving-light`, `stop_mode = rearm` |"
    )
    lines += rows + ["", "Every run of these scenarios:", ""] + per + [""]
    for name in (
        "paper-experiment-ideal",
        "paper-experiment-tb3",
        "paper-light-ideal",
        "paper-light-tb3",
        "paper-moving-light",
    ):
        lines += [
            f"### `{name}`",
            "",
            f"![{name}]({name}.png)",
            "",
            f"![{name} signals]({name}-signals.png)",
            "",
        ]
    lines += tb3_statistics(out, all_runs)
    return lines


_SI_KEYS = {
    "dither_frequency",
    "objective_gain",
    "hpf_gain",
    "initial_amplitude",
    "adaptation_rate",
    "stop_threshold",
    "sample_time",
    "substeps",
    "process_noise",
    "measurement_noise",
    "initial_covariance",
}


def _dist(run: RunResult) -> str:
    d = run.metrics.final_distance_m
    return f"{d:.3g} m" if d < 1e3 else "diverged"


TB3_RUNS = 100
NOISY_RUNS = 200


def _stat(st, digits: int) -> str:
    """A median with its interquartile range, or a dash where no run has the metric."""
    if st.median is None:
        return "-"
    return f"{st.median:.{digits}f} [{st.q1:.{digits}f}, {st.q3:.{digits}f}]"


def noisy_statistics(out: Path) -> list[str]:
    """Every design of ``paper-sim-noisy`` over 200 seeds: the paper's three claims under
    noise (``sourceseek compare paper-sim-noisy --runs 200``).
    """
    from .compare import compare, write_figures

    sc = load_scenario("paper-sim-noisy")
    cmp = compare(sc, None, NOISY_RUNS)
    write_figures(cmp, out)
    lines = [
        f"## Many noisy runs (`paper-sim-noisy`, {NOISY_RUNS} seeds)",
        "",
        f"Noise std {cmp.noise.std:g} on every sample, {sc.duration:.0f} s per run; medians "
        "with the interquartile range; a run has reached when it stays within "
        f"{sc.metric_radius} m for at least the last 10 % of the run.",
        "",
        "| controller | reach | stop | time to source (s) | residual oscillation (m) | "
        "final distance (m) | path (m) |",
        "|---|---|---|---|---|---|---|",
    ]
    for name, row in cmp.stats.items():
        lines.append(
            f"| `{name}` | {row['reach_rate']:.0%} | {row['stop_rate']:.0%} | "
            f"{_stat(row['time_to_source_s'], 1)} | {_stat(row['residual_oscillation_m'], 4)} | "
            f"{_stat(row['final_distance_m'], 4)} | {_stat(row['path_length_m'], 0)} |"
        )
    g, d = cmp.stats["gekf"], cmp.stats["durr"]
    ratio = g["residual_oscillation_m"].median / d["residual_oscillation_m"].median
    lines += [
        "",
        f"The proposed design's median residual is {ratio:.2f} times the baseline's.",
        "",
        f"![distance to the source, {NOISY_RUNS} noisy runs]({sc.name}-distance.png)",
        "",
    ]
    return lines


def tb3_statistics(out: Path, all_runs: dict) -> list[str]:
    """``tb3-light`` and ``tb3-moving-light`` over 100 noisy runs each."""
    from .batch import make_specs, run_batch

    lines = ["## TurtleBot3 parameter sets (ours), 100 noisy runs each", ""]
    sc = load_scenario("tb3-light")
    runs = run_batch(sc, make_specs(["gekf", "durr"], range(TB3_RUNS)))
    start = np.asarray(sc.robot.start)
    gap = float(np.linalg.norm(start - sc.built_field().source_position()))
    bound = gap / 0.22
    lines += [
        "| scenario | controller | reached within 0.1 m by 120 s | median time (s) | "
        "median / straight-line bound | median final distance (m) |",
        "|---|---|---|---|---|---|",
    ]
    for c in ("gekf", "durr"):
        rs = [r for r in runs if r.controller == c]
        tts = [r.metrics.time_to_source_s for r in rs if r.metrics.time_to_source_s is not None]
        med = float(np.median(tts)) if tts else None
        lines.append(
            f"| `tb3-light` | {c} | {len(tts)} % | {_fmt(med)} | "
            f"{'-' if med is None else f'{med / bound:.1f}'} | "
            f"{np.median([r.metrics.final_distance_m for r in rs]):.3g} |"
        )
    msc = load_scenario("tb3-moving-light")
    all_hit = 0
    for seed in range(TB3_RUNS):
        run = msc.simulate(
            msc.make_controller("gekf"), seed=seed, log_every=5, controller_signals=False
        )
        all_hit += all(moves_reached(run.time, run.position, run.source, msc.metric_radius))
    _scenario_runs("tb3-moving-light", out, all_runs)
    _scenario_runs("tb3-light", out, all_runs)
    lines += [
        f"| `tb3-moving-light` | gekf | {all_hit} % of runs reach all four positions of "
        f"the light | | | |",
        "",
        f"Straight-line bound: {gap:.2f} m at 0.22 m/s = {bound:.1f} s.",
        "",
        "![tb3-light](tb3-light.png)",
        "",
        "![tb3-light signals](tb3-light-signals.png)",
        "",
        "![tb3-moving-light](tb3-moving-light.png)",
        "",
        "![tb3-moving-light signals](tb3-moving-light-signals.png)",
        "",
    ]
    return lines
