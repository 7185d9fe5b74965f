"""The records of a batch, shared by both backends (this machine's threads and a Dask cluster):
what one run is (:class:`RunSpec`), what a batch keeps of it (:class:`RunSummary`), and the one
call that makes a run wherever it runs (:func:`run_one`).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..scenarios.scenario import Scenario
from ..sim.metrics import Metrics
from ..world.sensors import MeasurementNoise


@dataclass(frozen=True)
class RunSpec:
    """One run of a batch: a controller, its parameter overrides (named by ``label``), a seed."""

    controller: str
    seed: int
    params: dict[str, Any] = field(default_factory=dict)
    label: str = ""


@dataclass
class RunSummary:
    """What a batch keeps of one run."""

    spec: RunSpec
    metrics: Metrics
    signals: dict[str, NDArray[np.float64]] | None = None
    start_distance_m: float | None = None
    bound_s: float | None = None
    family: str | None = None
    redraws: int = 0  # draws of its world made again (start or source in an obstacle, no path)

    @property
    def controller(self) -> str:
        return self.spec.controller

    @property
    def name(self) -> str:
        """Controller name, with the parameter-set label if there is one."""
        return (
            f"{self.spec.controller}[{self.spec.label}]"
            if self.spec.label
            else self.spec.controller
        )

    def to_json_dict(self) -> dict[str, Any]:
        """The per-run schema shared with ``sourceseek run --json``."""
        d = {
            "controller": self.spec.controller,
            "seed": self.spec.seed,
            "metrics": self.metrics.as_dict(),
        }
        if self.spec.label:
            d["params"] = self.spec.label
        if self.family is not None:
            d["family"] = self.family
        if self.start_distance_m is not None:
            d["start_distance_m"] = self.start_distance_m
            d["bound_s"] = self.bound_s
        if self.redraws:
            d["redraws"] = self.redraws
        return d


def run_one(
    scenario: Scenario,
    spec: RunSpec,
    noise: MeasurementNoise | None = None,
    duration: float | None = None,
    keep: Sequence[str] = (),
    keep_every: float = 1.0,
) -> RunSummary:
    """One run of a batch (the same call wherever it runs: a thread here or a cluster's
    worker).
    """
    world = scenario.world(spec.seed)
    ctrl = world.make_controller(spec.controller, **spec.params)
    run = world.simulate(
        ctrl,
        seed=spec.seed,
        duration=duration,
        noise=noise,
        controller_signals=any(k in ctrl.signal_names for k in keep),
    )
    kept = None
    if keep:
        step = max(1, int(round(keep_every / ctrl.sample_time)))
        idx = np.r_[np.arange(0, run.time.size - 1, step), run.time.size - 1]
        kept = {"t": run.time[idx].copy()}
        for name in keep:
            if name == "distance":  # the envelope: the largest distance in each window, so
                # the dither's own oscillation is not aliased by the coarse sampling
                kept[name] = np.maximum.reduceat(run.distance, idx)
            else:
                kept[name] = run[name][idx].copy()
    return RunSummary(
        spec,
        run.metrics,
        kept,
        world.start_distance(),
        world.time_bound(),
        scenario.name if scenario.family else None,
        world.redraws,
    )
