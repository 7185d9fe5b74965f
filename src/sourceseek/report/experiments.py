"""The paper reproduction's experiments, declared as data, and the runner that returns their
results as data (:mod:`sourceseek.report.reproduce` turns them into Markdown through a template).

Each :class:`Experiment` names a scenario, the designs to run, their parameter overrides and
whether its figures are drawn; the readings of the paper's ambiguities are overrides of the
proposed design; the noisy comparison and the TurtleBot3 statistics are batches.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..figures import plotting
from ..scenarios.scenario import Scenario, load_scenario
from ..sim.metrics import Metrics, moves_reached
from ..sim.results import RunResult
from ..world.fields import Field
from ..world.robots import DifferentialDrive

# Alternative readings of the paper's ambiguities (the ambiguity table on the gekf design's
# page), as overrides of the proposed design: (ambiguity, reading, overrides).
READINGS: list[tuple[str, str, dict[str, Any]]] = [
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
# The proposed design's parameters the single integrator shares (its reconstruction runs with
# the experiment's numbers)
SHARED_WITH_SI = {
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
TB3_RUNS = 100
NOISY_RUNS = 200


@dataclass(frozen=True)
class Experiment:
    """One scenario run once per design: ``designs`` (default: the scenario's) with
    ``overrides`` per design; ``clock`` replaces the scenario's; ``figures`` draws the paper's
    figure and the signals figure as ``<key>.png`` and ``<key>-signals.png``. ``shared_from``:
    each design takes the parameters in ``SHARED_WITH_SI`` from that design's section.
    """

    key: str
    scenario: str
    designs: tuple[str, ...] | None = None
    overrides: dict[str, dict[str, Any]] = field(default_factory=dict)
    clock: str | None = None
    figures: bool = True
    shared_from: str | None = None


EXPERIMENTS = (
    Experiment("paper-sim", "paper-sim"),
    Experiment("paper-sim-sampled", "paper-sim", clock="sampled", figures=False),
    Experiment("paper-experiment-ideal", "paper-experiment-ideal"),
    Experiment("paper-experiment-tb3", "paper-experiment-tb3"),
    Experiment("paper-light-ideal", "paper-light-ideal"),
    Experiment("paper-light-tb3", "paper-light-tb3"),
    Experiment(
        "si-experiment",
        "paper-experiment-ideal",
        ("single-integrator",),
        figures=False,
        shared_from="gekf",
    ),
    Experiment(
        "si-light", "paper-light-ideal", ("single-integrator",), figures=False, shared_from="gekf"
    ),
    Experiment(
        "light-per-sample",
        "paper-light-tb3",
        ("gekf",),
        {"gekf": {"adaptation_units": "per_sample"}},
        figures=False,
    ),
    Experiment("paper-moving-light", "paper-moving-light"),
    Experiment("tb3-moving-light", "tb3-moving-light"),
    Experiment("tb3-light", "tb3-light"),
)


@dataclass(frozen=True)
class ReadingResult:
    """One reading of one of the paper's ambiguities, measured."""

    ref: str
    reading: str
    metrics: Metrics
    gradient_rms_error: float  # GEKF gradient estimate vs the true gradient, 5 s to 60 s


@dataclass
class ReproductionData:
    """Everything the report shows, as data."""

    scenarios: dict[str, Scenario]  # by experiment key
    runs: dict[str, dict[str, RunResult]]  # by experiment key, then design
    readings: list[ReadingResult]
    noisy: Any  # a compare.Comparison of paper-sim-noisy
    tb3: dict[str, Any]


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
    variants: list[tuple[str, str, dict[str, Any]]] = (
        [("", "default (corrected) readings", {})]
        + READINGS
        + [("all", "every literal reading together", ALL_PAPER)]
    )
    out = []
    for ref, label, overrides in variants:
        run = scenario.simulate(scenario.make_controller(controller, **overrides))
        out.append(ReadingResult(ref, label, run.metrics, gradient_rms_error(run, field)))
    return out


def run_experiment(exp: Experiment, out: Path) -> tuple[Scenario, dict[str, RunResult]]:
    """One declared experiment: its runs by design (and its figures in ``out``)."""
    sc = load_scenario(exp.scenario)
    if exp.clock is not None:
        sc = sc.model_copy(update={"clock": exp.clock})
    runs = []
    for name in exp.designs or list(sc.controllers):
        params = dict(exp.overrides.get(name, {}))
        if exp.shared_from is not None:
            shared = sc.controllers[exp.shared_from]
            params = {k: v for k, v in shared.items() if k in SHARED_WITH_SI} | params
        with warnings.catch_warnings():  # the paper's w dt >= pi is reported, not warned about
            warnings.simplefilter("ignore", UserWarning)
            ctrl = sc.make_controller(name, **params)
        with np.errstate(all="ignore"):
            runs.append(sc.simulate(ctrl))
    if exp.figures:
        field = sc.built_field()
        title = (
            "paper-sim: proposed (red) vs baseline (blue)" if exp.key == "paper-sim" else exp.key
        )
        plotting.save(plotting.paper_figure(runs, field, title), out / f"{exp.key}.png")
        robot = sc.robot.build()
        limits = (
            (robot.max_linear, robot.max_angular) if isinstance(robot, DifferentialDrive) else None
        )
        plotting.save(plotting.signals_figure(runs, limits), out / f"{exp.key}-signals.png")
    return sc, {r.controller: r for r in runs}


def tb3_statistics() -> dict[str, Any]:
    """``tb3-light`` (proposed and baseline) and ``tb3-moving-light`` over 100 noisy runs."""
    from ..studies.batch import make_specs, run_batch

    sc = load_scenario("tb3-light")
    runs = run_batch(sc, make_specs(["gekf", "durr"], range(TB3_RUNS)))
    start = np.asarray(sc.robot.start)
    gap = float(np.linalg.norm(start - sc.built_field().source_position()))
    per_design = {}
    for c in ("gekf", "durr"):
        rs = [r for r in runs if r.controller == c]
        tts = [r.metrics.time_to_source_s for r in rs if r.metrics.time_to_source_s is not None]
        per_design[c] = {
            "reached": len(tts),
            "median_time_s": float(np.median(tts)) if tts else None,
            "median_final_m": float(np.median([r.metrics.final_distance_m for r in rs])),
        }
    msc = load_scenario("tb3-moving-light")
    all_hit = 0
    for seed in range(TB3_RUNS):
        run = msc.simulate(
            msc.make_controller("gekf"), seed=seed, log_every=5, controller_signals=False
        )
        all_hit += all(moves_reached(run.time, run.position, run.source, msc.metric_radius))
    return {
        "runs": TB3_RUNS,
        "gap_m": gap,
        "bound_s": gap / 0.22,
        "designs": per_design,
        "moving_all_reached": all_hit,
    }


def run_all(out: Path) -> ReproductionData:
    """Every declared experiment, the readings, the noisy comparison and the TurtleBot3
    statistics; figures into ``out``.
    """
    from ..studies.compare import compare, write_figures

    scenarios, runs = {}, {}
    for exp in EXPERIMENTS:
        scenarios[exp.key], runs[exp.key] = run_experiment(exp, out)
    noisy = compare(load_scenario("paper-sim-noisy"), None, NOISY_RUNS)
    write_figures(noisy, out)
    return ReproductionData(
        scenarios, runs, readings(scenarios["paper-sim"]), noisy, tb3_statistics()
    )
