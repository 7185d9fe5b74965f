"""Scenario families: what varies from seed to seed, and one world drawn per seed.

A scenario's ``[vary]`` table names what to draw for each run, keyed by the path of the setting
as written in the file (``"field.height"``, ``"noise.std"``, ``"robot.preset"``,
``"field.components.1.peak"``), or by one of the start keys below. Each value is

* ``[low, high]``: uniform on the range;
* ``{low = ..., high = ..., log = true}``: log-uniform (``log = false`` is uniform);
* ``{choices = [...]}``: one of the values, with equal probability.

Start keys, relative to the source of the drawn field (so a family's starts are as far from the
source as it says, wherever the source is): ``start_distance`` (m), ``start_bearing`` (rad, the
direction from the source to the start; default any) and ``heading`` (rad, the robot's).

The draw for seed ``k`` comes from its own generator (not the measurement noise's), so the same
seed gives the same world and the same noise, bit for bit, and adding a key does not change the
noise. The table is checked when the scenario loads: every choice, both ends of every range and a
point inside it, and every pair of keys at their corners must give a valid scenario, and
``low < high``. A draw that is still invalid (three keys that clash together) is an error naming
the seed and the drawn values, never a traceback.
"""

from __future__ import annotations

import copy
import math
from typing import Any

import numpy as np

START_KEYS = ("start_distance", "start_bearing", "heading")
DRAW_STREAM = 0x5EED  # the draw's generator is default_rng((DRAW_STREAM, seed))


def describe(key: str, spec: Any) -> tuple[Any, ...]:
    """``("range", low, high, log)`` or ``("choices", values)`` for a ``[vary]`` entry; raise
    ValueError with the reason if it is not one.
    """
    if isinstance(spec, list) and len(spec) == 2 and all(is_number(v) for v in spec):
        low, high, log = float(spec[0]), float(spec[1]), False
    elif isinstance(spec, dict) and set(spec) == {"choices"}:
        values = spec["choices"]
        if not isinstance(values, list) or len(values) < 1:
            raise ValueError("choices must be a non-empty list")
        return ("choices", list(values))
    elif isinstance(spec, dict) and {"low", "high"} <= set(spec) <= {"low", "high", "log"}:
        if not (is_number(spec["low"]) and is_number(spec["high"])):
            raise ValueError("low and high must be numbers")
        if not isinstance(spec.get("log", False), bool):
            raise ValueError("log must be true or false")
        low, high, log = float(spec["low"]), float(spec["high"]), spec.get("log", False)
    else:
        raise ValueError("expected [low, high], {low, high, log} or {choices = [...]}")
    if not (math.isfinite(low) and math.isfinite(high)):
        raise ValueError(f"the range [{low}, {high}] must be finite")
    if not low < high:
        raise ValueError(f"the range [{low}, {high}] is empty or inverted (low must be < high)")
    if log and low <= 0:
        raise ValueError(f"a log-uniform range needs low > 0 (got {low})")
    return ("range", low, high, log)


def is_number(v: Any) -> bool:
    """A TOML number (an int or a float, not a bool)."""
    return isinstance(v, int | float) and not isinstance(v, bool)


def draw_values(vary: dict[str, Any], seed: int, attempt: int = 0) -> dict[str, Any]:
    """One value per key for ``seed`` (keys in sorted order, so the draw does not depend on the
    order they were written in); ``attempt`` > 0 draws again, for a world whose first draw put
    the start or the source in an obstacle.
    """
    if seed < 0:
        raise ValueError(f"seed must be >= 0 (got {seed})")
    rng = np.random.default_rng(
        (DRAW_STREAM, seed) if attempt == 0 else (DRAW_STREAM, seed, attempt)
    )
    out: dict[str, Any] = {}
    for key in sorted(vary):
        d = describe(key, vary[key])
        if d[0] == "choices":
            out[key] = d[1][int(rng.integers(len(d[1])))]
        else:
            _, low, high, log = d
            u = rng.random()
            out[key] = float(
                math.exp(math.log(low) + u * (math.log(high) - math.log(low)))
                if log
                else low + u * (high - low)
            )
    if "start_distance" in vary and "start_bearing" not in vary:  # any bearing
        out["start_bearing"] = float(rng.uniform(-math.pi, math.pi))
    return out


def trial_draws(vary: dict[str, Any], budget: int = 1000) -> list[dict[str, Any]]:
    """The draws a load-time check builds: every key alone at each of its choices, or at its
    range's ends and a point inside (a float range into an integer key fails there); then every
    pair of keys at their corners, so two ranges that clash in some draws (a low end that can
    pass a high end) fail at load. Past ``budget`` draws only pairs within one table are tried.
    """
    points = {}
    for key, spec in vary.items():
        d = describe(key, spec)
        if d[0] == "choices":
            points[key] = (d[1], d[1])
        else:
            _, low, high, log = d
            inside = (
                math.exp(math.log(low) + INSIDE * (math.log(high) - math.log(low)))
                if log
                else low + INSIDE * (high - low)
            )
            points[key] = ([low, inside, high], [low, high])
    draws = [{key: v} for key, (alone, _) in points.items() for v in alone]
    keys = sorted(points)
    pairs = [(a, b) for i, a in enumerate(keys) for b in keys[i + 1 :]]
    if sum(len(points[a][1]) * len(points[b][1]) for a, b in pairs) > budget:
        pairs = [(a, b) for a, b in pairs if a.split(".")[0] == b.split(".")[0]]
    for a, b in pairs:
        draws += [{a: u, b: v} for u in points[a][1] for v in points[b][1]]
    return draws


INSIDE = 0.6180339887  # a point inside a range that is no round number


def set_path(data: dict[str, Any], key: str, value: Any) -> None:
    """Set ``data[a][b][c] = value`` for ``key = "a.b.c"`` (integer parts index lists); raise
    KeyError naming the part that does not exist.
    """
    parts = key.split(".")
    node: Any = data
    for i, part in enumerate(parts[:-1]):
        node = _child(node, part, ".".join(parts[: i + 1]), create=True)
    last = parts[-1]
    if isinstance(node, list):
        idx = _index(node, last, key)
        node[idx] = value
    elif isinstance(node, dict):
        node[last] = value
    else:
        raise KeyError(f"{key!r}: {'.'.join(parts[:-1])!r} is not a table")


def has_path(data: dict[str, Any], key: str) -> bool:
    """Whether ``data`` holds a value at ``key = "a.b.c"`` (integer parts index lists)."""
    parts = key.split(".")
    node: Any = data
    try:
        for i, part in enumerate(parts):
            node = _child(node, part, ".".join(parts[: i + 1]), create=False)
    except KeyError:
        return False
    return True


def _index(node: list, part: str, key: str) -> int:
    try:
        idx = int(part)
    except ValueError:
        raise KeyError(f"{key!r}: {part!r} must be an index into a list") from None
    if not 0 <= idx < len(node):
        raise KeyError(f"{key!r}: index {idx} is outside the list of {len(node)}")
    return idx


def _child(node: Any, part: str, path: str, create: bool) -> Any:
    if isinstance(node, list):
        return node[_index(node, part, path)]
    if not isinstance(node, dict):
        raise KeyError(f"{path!r} is not a table")
    if part not in node:
        if not create:
            raise KeyError(f"{path!r} does not exist")
        node[part] = {}
    return node[part]


def apply(data: dict[str, Any], values: dict[str, Any]) -> dict[str, Any]:
    """A copy of the scenario data with the drawn values set (start keys excepted)."""
    out = copy.deepcopy(data)
    for key, value in values.items():
        if key == "heading":
            set_path(out, "robot.heading", value)
        elif key not in START_KEYS:
            set_path(out, key, value)
    return out


def start_from_source(source: np.ndarray, values: dict[str, Any]) -> tuple[float, float] | None:
    """The start for the drawn ``start_distance`` and ``start_bearing``; None when the start
    does not vary.
    """
    if "start_distance" not in values:
        return None
    d = float(values["start_distance"])
    b = float(values.get("start_bearing", 0.0))
    return (float(source[0] + d * math.cos(b)), float(source[1] + d * math.sin(b)))
