"""Results: every signal of a run as arrays over time, its metrics, and export."""

from __future__ import annotations

import csv
import dataclasses
import shutil
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..errors import SourceseekError
from ..world.lidar import Scans
from .metrics import DEFAULT_RADIUS, Metrics, distance_to_source, metrics_of_distance

CSV_CHUNK = 10_000  # rows turned into text at once: memory stays flat however long the run
CSV_BYTES_PER_VALUE = 22  # a float64 as the shortest text that reads back exactly, and a comma


@dataclass
class RunResult:
    """One closed-loop run.

    ``signals`` maps each name to an array over the logged times ``signals["t"]``: the plant
    (``x, y, theta, path_length``), the applied command (``v, omega``), the true field value ``f``
    and every internal signal of the controller (``Controller.signal_names``); ``scans`` the
    lidar's kept scans (None without one).
    """

    controller: str
    params: dict[str, Any]
    scenario: str
    seed: int
    clock: str
    signals: dict[str, NDArray[np.float64]]
    source: NDArray[np.float64]
    metric_radius: float = DEFAULT_RADIUS
    scans: Scans | None = None
    _metrics: Metrics | None = field(default=None, repr=False)

    @property
    def time(self) -> NDArray[np.float64]:
        return self.signals["t"]

    # (computed once: a batch asks for both the metrics and the distance of every run)
    @cached_property
    def position(self) -> NDArray[np.float64]:
        return np.column_stack([self.signals["x"], self.signals["y"]])

    @cached_property
    def distance(self) -> NDArray[np.float64]:
        """Distance to the source at each logged time (m)."""
        return distance_to_source(self.position, self.source)

    def __getitem__(self, name: str) -> NDArray[np.float64]:
        return self.signals[name]

    @property
    def metrics(self) -> Metrics:
        if self._metrics is None:
            m = metrics_of_distance(
                self.time,
                self.distance,
                self.signals["v"],
                float(self.signals["path_length"][-1]),
                self.metric_radius,
            )
            if "contacts" in self.signals and np.isfinite(self.signals["min_clearance"][-1]):
                first = float(self.signals["first_contact_t"][-1])
                m = dataclasses.replace(
                    m,
                    collisions=int(self.signals["contacts"][-1]),
                    collision_time_s=first if np.isfinite(first) else None,
                    min_clearance_m=max(0.0, float(self.signals["min_clearance"][-1])),
                )
            self._metrics = m
        return self._metrics

    def to_json_dict(self) -> dict[str, Any]:
        """The run in the ``--json`` schema: controller, seed and metrics."""
        return {"controller": self.controller, "seed": self.seed, "metrics": self.metrics.as_dict()}

    def to_csv(self, path: str | Path) -> Path:
        """Write every signal as a CSV column (header = signal names)."""
        from ..output import atomic_path

        path = Path(path)
        names = list(self.signals)
        rows = len(self.signals[names[0]]) if names else 0
        need = rows * len(names) * CSV_BYTES_PER_VALUE
        path.parent.mkdir(parents=True, exist_ok=True)
        free = shutil.disk_usage(path.parent).free
        if need > free:
            raise SourceseekError(
                f"the CSV of {rows} rows x {len(names)} signals would take about "
                f"{need / 2**30:.2f} GiB and {path.parent} has {free / 2**30:.2f} GiB free: "
                "shorten the run or leave out --csv"
            )
        with atomic_path(path) as tmp, tmp.open("w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow(names)
            for start in range(0, rows, CSV_CHUNK):  # rows as text a chunk at a time
                chunk = [self.signals[n][start : start + CSV_CHUNK] for n in names]
                w.writerows(np.column_stack(chunk).tolist())
        return path
