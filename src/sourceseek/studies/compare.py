"""Compare designs on one scenario over many noisy runs: statistics and figures."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ..errors import ParameterError
from ..output import file_in
from ..scenarios.scenario import Scenario
from ..world.sensors import MeasurementNoise
from .batch import RunSummary, Tally, make_specs, run_batch, summarise


@dataclass
class Comparison:
    """Many noisy runs of several designs on one scenario, and their statistics."""

    scenario: Scenario
    noise: MeasurementNoise
    runs: list[RunSummary]
    stats: dict[str, dict[str, Any]]
    noise_override: bool = True  # False: every run had its own world's noise

    def to_json_dict(self) -> dict[str, Any]:
        return {
            "scenario": self.scenario.name,
            "noise_std": self.noise.std,
            "runs": [r.to_json_dict() for r in self.runs],
        }


def compare(
    scenario: Scenario,
    controllers: Sequence[str] | None = None,
    runs: int = 100,
    *,
    noise_std: float | None = None,
    first_seed: int = 0,
    progress: Callable[[int], None] | None = None,
    workers: int | None = None,
    scheduler: str | None = None,
    keep_runs: bool = True,
) -> Comparison:
    """``runs`` seeds of every controller (default: the scenario's) on ``scenario``, on this
    machine's threads or on the dask cluster at ``scheduler``. ``keep_runs=False`` keeps only
    the statistics (no per-run records, for figures or JSON): memory does not grow with
    ``runs``.
    """
    if not isinstance(runs, int) or runs < 1:
        raise ParameterError("compare", "runs", runs, "an integer >= 1")
    if noise_std is not None and not noise_std >= 0:
        raise ParameterError("compare", "noise", noise_std, "a standard deviation >= 0")
    noise = (
        scenario.noise.build()
        if noise_std is None
        else MeasurementNoise(noise_std, scenario.noise.dropout_probability)
    )
    names = list(controllers or scenario.controllers)
    specs = make_specs(names, range(first_seed, first_seed + runs), kept=keep_runs)
    tally = Tally()
    res = run_batch(
        scenario,
        specs,
        noise=noise if noise_std is not None else None,
        keep=("distance",) if keep_runs else (),
        keep_every=1.0,
        progress=progress,
        workers=workers,
        scheduler=scheduler,
        on_run=None if keep_runs else tally.add,
    )
    stats = summarise(res) if keep_runs else tally.rows()
    return Comparison(scenario, noise, res, stats, noise_std is not None)


def write_figures(cmp: Comparison, out: str | Path) -> list[Path]:
    """Distance band, time-to-source box plots and one trajectory per controller, as PNG."""
    from ..figures import plotting

    out = Path(out)
    sc = cmp.scenario
    name = sc.name
    groups: dict[str, list[dict]] = {}
    tts: dict[str, list[float]] = {}
    for r in cmp.runs:
        groups.setdefault(r.name, []).append(r.signals or {})
        tts.setdefault(r.name, [])
        if r.metrics.time_to_source_s is not None:
            tts[r.name].append(r.metrics.time_to_source_s)
    n_runs = {k: len(v) for k, v in groups.items()}
    paths = [
        plotting.save(
            plotting.distance_band_figure(groups, sc.metric_radius),
            file_in(out, name, "distance", suffix=".png"),
        ),
        plotting.save(
            plotting.time_to_source_boxplot(tts, n_runs),
            file_in(out, name, "time-to-source", suffix=".png"),
        ),
    ]
    first = sc.world(cmp.runs[0].spec.seed)  # a family's: the first world's
    field = first.built_field()
    trajs = {}
    for r in cmp.runs:
        if r.name in trajs:
            continue
        world = sc.world(r.spec.seed)
        ctrl = world.make_controller(r.controller, **r.spec.params)
        run = world.simulate(
            ctrl, seed=r.spec.seed, log_every=5, noise=cmp.noise if cmp.noise_override else None
        )
        trajs[r.name] = {"x": run["x"], "y": run["y"]}
    paths.append(
        plotting.save(
            plotting.trajectories_figure(
                trajs, field, field.source_position(), first.built_obstacles()
            ),
            file_in(out, name, "trajectories", suffix=".png"),
        )
    )
    return paths
