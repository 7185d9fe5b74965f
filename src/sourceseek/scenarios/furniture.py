"""Furniture placed at random for each seed (a scenario's ``[scatter]``): boxes and circles in
an area, none on the start or the source.

Each piece's kind, centre (uniform in ``area``), size (uniform in ``size``: a circle's diameter,
a box's two sides) and yaw come from the seed's own generator. A piece that comes within the
robot's radius plus ``keep_clear`` of the start or of the source is drawn again; the count of
such redraws is kept with the world, and a suite reports it.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ..errors import ScenarioError
from ..world import obstacles as shapes
from ..world.obstacles import Obstacles

SCATTER_STREAM = 0xF0AF  # the placement's generator: default_rng((SCATTER_STREAM, seed, attempt))
MAX_TRIES = 200  # draws per piece before the world is given up


def place(
    scatter: dict[str, Any],
    seed: int,
    attempt: int,
    radius: float,
    start: tuple[float, float],
    source: tuple[float, float],
) -> tuple[list[dict[str, Any]], int]:
    """The pieces for ``seed`` as ``[[obstacles]]`` tables, and how many were drawn again."""
    rng = np.random.default_rng((SCATTER_STREAM, seed, attempt))
    xmin, ymin, xmax, ymax = scatter["area"]
    lo, hi = scatter["size"]
    kinds = list(scatter["kinds"])
    height = scatter.get("height", math.inf)
    margin = radius + scatter["keep_clear"]
    pieces: list[dict[str, Any]] = []
    redraws = 0
    for _ in range(int(scatter["count"])):
        for _ in range(MAX_TRIES):
            kind = kinds[int(rng.integers(len(kinds)))]
            centre = [float(rng.uniform(xmin, xmax)), float(rng.uniform(ymin, ymax))]
            if kind == "circle":
                r = float(rng.uniform(lo, hi)) / 2
                table: dict[str, Any] = {"type": "circle", "center": centre, "radius": r}
                piece = shapes.circle(centre, r, height)
            else:
                size = [float(rng.uniform(lo, hi)), float(rng.uniform(lo, hi))]
                yaw = float(rng.uniform(0.0, math.pi))
                table = {"type": "box", "center": centre, "size": size, "yaw": yaw}
                piece = shapes.box(centre, size, yaw, height)
            one = Obstacles([piece])
            if one.clearance(*start) >= margin and one.clearance(*source) >= margin:
                if math.isfinite(height):
                    table["height"] = height
                pieces.append(table)
                break
            redraws += 1
        else:
            raise ScenarioError(
                f"[scatter], seed {seed}: no place for a piece clear of the start and the "
                f"source in {MAX_TRIES} draws; widen scatter.area or lower scatter.size"
            )
    return pieces, redraws
