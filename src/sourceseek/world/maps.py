"""Occupancy maps as users have them: the map_server YAML that SLAM Toolbox and Cartographer save
(``image``, ``resolution``, ``origin``, ``negate``, ``occupied_thresh``, ``free_thresh``,
``mode``), read with Pillow, its occupied cells merged into outlines (shapely) and handed over as
obstacles: a few polygons, not one box per cell, so that clearance and ray casting stay fast.

Conventions (nav2_map_server): the image's first row is the top of the map; ``origin`` is the
pose ``[x, y, yaw]`` of its lower-left pixel; a pixel's occupancy is ``(255 - value) / 255``
(``value / 255`` with ``negate``); above ``occupied_thresh`` it is occupied, below
``free_thresh`` free, else unknown. ``mode: raw`` reads the value itself as a percentage.
Unknown cells count as occupied (a robot never plans into what nobody has seen), unless the
scenario says ``unknown = "free"``.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import shapely
import shapely.affinity
import shapely.ops
from numpy.typing import NDArray

from ..errors import ParameterError
from .obstacles import Obstacle, polygon

MODES = ("trinary", "scale", "raw")
MAX_CELLS = 4 * 10**6  # 2000 x 2000 px: a 100 m x 100 m building at 5 cm
MAP_VERTICES = 8192  # an outline of a scanned wall can be long


@dataclass(frozen=True)
class OccupancyMap:
    """A map's cells (``occupied``: True where occupied, rows from the top) and where they are."""

    occupied: NDArray[np.bool_]
    resolution: float
    origin: tuple[float, float, float]
    source: str

    def outlines(self) -> shapely.Geometry:
        """The occupied cells merged, in the map frame (rotated by the origin's yaw)."""
        rows, _ = self.occupied.shape
        ox, oy, yaw = self.origin
        boxes = []
        for row in range(rows):  # runs of occupied cells along each row, then one union
            edges = np.flatnonzero(np.diff(np.r_[0, self.occupied[row].astype(np.int8), 0]))
            y0 = rows - 1 - row
            for a, b in zip(edges[::2], edges[1::2], strict=True):
                boxes.append(shapely.box(a, y0, b, y0 + 1))
        if not boxes:
            return shapely.Polygon()
        # merged in whole cells (exact: neighbouring cells share their edges bit for bit), the
        # cell corners along straight edges dropped, then scaled and placed at the origin
        merged = shapely.union_all(boxes).simplify(0.0)
        merged = shapely.affinity.scale(merged, self.resolution, self.resolution, origin=(0, 0))
        merged = shapely.affinity.translate(merged, ox, oy)
        if yaw:
            merged = shapely.affinity.rotate(merged, yaw, origin=(ox, oy), use_radians=True)
        return merged

    def obstacles(self) -> list[Obstacle]:
        """The outlines as obstacles without holes (a ring of wall around a room becomes pieces
        split across each hole), floor to ceiling.
        """
        pieces = []
        for part in _parts(self.outlines()):
            for simple in _without_holes(part):
                ring = np.asarray(simple.exterior.coords)[:-1]
                pieces.append(polygon(ring, max_vertices=MAP_VERTICES))
        return pieces


def _parts(geom: shapely.Geometry) -> list[shapely.Polygon]:
    if geom.is_empty:
        return []
    if geom.geom_type == "Polygon":
        return [geom]
    return [g for g in getattr(geom, "geoms", []) if g.geom_type == "Polygon" and g.area > 0]


def _without_holes(poly: shapely.Polygon) -> list[shapely.Polygon]:
    """``poly`` cut into pieces that have no holes: split by a vertical line through a hole until
    none is left (the cut edges lie inside the obstacle, so the clearance outside is unchanged).
    """
    if not poly.interiors:
        return [shapely.Polygon(poly.exterior)]
    hole = shapely.Polygon(poly.interiors[0])
    x = hole.representative_point().x
    lo, hi = poly.bounds[1] - 1.0, poly.bounds[3] + 1.0
    halves = shapely.ops.split(poly, shapely.LineString([(x, lo), (x, hi)]))
    out = []
    for piece in _parts(halves):
        out += _without_holes(piece)
    return out


def _number(data: dict[str, Any], key: str, source: str, default: float | None = None) -> float:
    value = data.get(key, default)
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise ParameterError("map", key, value, f"a finite number (in {source})")
    return float(value)


UNKNOWN = ("occupied", "free")


def load_map(path: str | Path, unknown: str = "occupied") -> OccupancyMap:
    """Read a map_server YAML and its image, unknown cells counted as ``unknown`` says; every
    bad key is a :class:`ParameterError`.
    """
    if unknown not in UNKNOWN:
        raise ParameterError("map", "unknown", unknown, f"one of {', '.join(UNKNOWN)}")
    import yaml
    from PIL import Image, UnidentifiedImageError

    path = Path(path)
    source = str(path)
    try:
        data = yaml.safe_load(path.read_text())
    except (OSError, UnicodeDecodeError, yaml.YAMLError) as exc:
        raise ParameterError("map", "path", source, f"a readable map YAML ({exc})") from None
    if not isinstance(data, dict):
        raise ParameterError("map", "path", source, "a YAML mapping of the map_server keys")
    if not isinstance(data.get("image"), str) or not data["image"]:
        raise ParameterError("map", "image", data.get("image"), f"the image's file (in {source})")
    resolution = _number(data, "resolution", source)
    if not 1e-4 <= resolution <= 10.0:
        raise ParameterError("map", "resolution", resolution, "m per pixel, from 1e-4 to 10")
    origin = data.get("origin", [0.0, 0.0, 0.0])
    if (
        not isinstance(origin, list)
        or len(origin) != 3
        or not all(isinstance(v, int | float) and not isinstance(v, bool) for v in origin)
        or not all(math.isfinite(v) and abs(v) <= 1e4 for v in origin)
    ):
        raise ParameterError("map", "origin", origin, "[x, y, yaw]: three finite numbers")
    negate = data.get("negate", 0)
    if negate not in (0, 1, True, False):
        raise ParameterError("map", "negate", negate, "0 or 1")
    occ = _number(data, "occupied_thresh", source, 0.65)
    free = _number(data, "free_thresh", source, 0.196)
    if not 0.0 <= free < occ <= 1.0:
        raise ParameterError(
            "map", "free_thresh", free, f"0 <= free_thresh < occupied_thresh ({occ}) <= 1"
        )
    mode = data.get("mode", "trinary")
    if mode not in MODES:
        raise ParameterError("map", "mode", mode, f"one of {', '.join(MODES)}")
    image = (path.parent / data["image"]).resolve()
    try:
        with Image.open(image) as im:
            if im.width * im.height > MAX_CELLS:
                raise ParameterError(
                    "map",
                    "image",
                    f"{image} of {im.width} x {im.height}",
                    f"at most {MAX_CELLS:.0e} pixels",
                )
            pixels = np.asarray(im.convert("L"), dtype=float)
    except (OSError, UnidentifiedImageError, ValueError) as exc:
        raise ParameterError("map", "image", str(image), f"a readable image ({exc})") from None
    if mode == "raw":
        p = pixels / 100.0  # the value is the occupancy in percent (255: unknown)
        unseen = pixels > 100
    else:
        p = pixels / 255.0 if negate else (255.0 - pixels) / 255.0
        unseen = (p >= free) & (p <= occ)
    occupied = (p > occ) & ~unseen
    if unknown == "occupied":
        occupied |= unseen
    x, y, yaw = (float(v) for v in origin)
    return OccupancyMap(occupied, resolution, (x, y, yaw), source)


def map_obstacles(path: str | Path, unknown: str = "occupied") -> list[Obstacle]:
    """The obstacles of the map at ``path`` (:func:`load_map` and :meth:`OccupancyMap.obstacles`),
    read once per file version: a scenario is validated, built and drawn per family draw, and a
    map's image should not be read and merged again each time.
    """
    p = Path(path)
    try:
        stamp = p.stat().st_mtime_ns
    except OSError:
        stamp = -1  # load_map names the problem
    return list(_obstacles_of(str(p.resolve()), stamp, unknown))


@functools.lru_cache(maxsize=16)
def _obstacles_of(path: str, stamp: int, unknown: str) -> tuple[Obstacle, ...]:
    return tuple(load_map(path, unknown).obstacles())
