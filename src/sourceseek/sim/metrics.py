"""Metrics of one run, from its logged signals and the source position (never seen by control)."""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np
from numpy.typing import NDArray

DEFAULT_RADIUS = 0.05  # m
RESIDUAL_FRACTION = 0.10  # the residual oscillation is measured over the last 10 % of the run


@dataclass(frozen=True)
class Metrics:
    """What one run achieved.

    Attributes
    ----------
    time_to_source_s
        First time after which the robot stays within ``radius`` of the source to the end of the
        run (s), or None if it does not stay there for at least the last 10 % of the run.
    final_distance_m
        Distance to the source at the end of the run (m).
    stop_time_s
        First time after which the forward speed is identically zero (s), or None.
    residual_oscillation_m
        Largest distance from the source over the last 10 % of the run (m).
    path_length_m
        Distance travelled, the integral of ``|v|`` (m).
    reached, stopped
        Whether ``time_to_source_s`` and ``stop_time_s`` exist.
    collisions
        Contacts with an obstacle begun during the run (the robot stopped against one).
    collision_time_s
        The first contact's time (s), or None.
    min_clearance_m
        The least distance between the robot's footprint and an obstacle (m); None without
        obstacles.
    """

    time_to_source_s: float | None
    final_distance_m: float
    stop_time_s: float | None
    residual_oscillation_m: float
    path_length_m: float
    reached: bool
    stopped: bool
    collisions: int = 0
    collision_time_s: float | None = None
    min_clearance_m: float | None = None

    def as_dict(self) -> dict:
        return asdict(self)


def distance_to_source(position: NDArray, source: NDArray) -> NDArray:
    """Distance (m) of ``(n, 2)`` positions to the source, fixed ``(2,)`` or moving ``(n, 2)``."""
    return np.hypot(position[:, 0] - source[..., 0], position[:, 1] - source[..., 1])


def time_to_stay_within(
    t: NDArray, distance: NDArray, radius: float, min_dwell: float = 0.0
) -> float | None:
    """First time after which ``distance <= radius`` holds to the end, if it then holds for at
    least ``min_dwell`` seconds; else None.
    """
    outside = np.flatnonzero(distance > radius)
    if outside.size == 0:
        return float(t[0])
    last = outside[-1]
    if last == t.size - 1 or t[-1] - t[last + 1] < min_dwell:
        return None
    return float(t[last + 1])


def time_of_stop(t: NDArray, v: NDArray) -> float | None:
    """First time after which ``v`` is identically zero to the end, or None."""
    moving = np.flatnonzero(v != 0.0)
    if moving.size == 0:
        return float(t[0])
    last = moving[-1]
    return None if last == t.size - 1 else float(t[last + 1])


def compute_metrics(
    t: NDArray,
    position: NDArray,
    v: NDArray,
    path_length: float,
    source: NDArray,
    radius: float = DEFAULT_RADIUS,
) -> Metrics:
    """All metrics of a run sampled at times ``t`` (s), positions ``(n, 2)`` and speeds ``v``."""
    return metrics_of_distance(t, distance_to_source(position, source), v, path_length, radius)


def metrics_of_distance(
    t: NDArray, d: NDArray, v: NDArray, path_length: float, radius: float = DEFAULT_RADIUS
) -> Metrics:
    """:func:`compute_metrics` from the distances ``d`` to the source (m) at times ``t``."""
    if radius <= 0:
        raise ValueError(f"metric radius must be > 0 m; got {radius}")
    # "reached" must mean more than a lucky last sample of an oscillating robot: it has to stay
    # within the radius for the whole window the residual oscillation is measured over
    tts = time_to_stay_within(t, d, radius, min_dwell=RESIDUAL_FRACTION * (t[-1] - t[0]))
    stop = time_of_stop(t, v)
    tail = t >= t[0] + (1.0 - RESIDUAL_FRACTION) * (t[-1] - t[0])
    return Metrics(
        time_to_source_s=tts,
        final_distance_m=float(d[-1]),
        stop_time_s=stop,
        residual_oscillation_m=float(d[tail].max()),
        path_length_m=float(path_length),
        reached=tts is not None,
        stopped=stop is not None,
    )


def moves_reached(t: NDArray, position: NDArray, source: NDArray, radius: float) -> list[bool]:
    """For a moving source ``(n, 2)``: whether the robot came within ``radius`` of each of the
    source's positions while the source was there (one entry per stay, in order).
    """
    src = np.broadcast_to(source, position.shape)
    change = np.r_[0, np.flatnonzero(np.any(np.diff(src, axis=0) != 0, axis=1)) + 1, t.size]
    d = distance_to_source(position, src)
    return [
        bool(np.any(d[a:b] <= radius))
        for a, b in zip(change[:-1], change[1:], strict=True)
        if b > a
    ]


# the metrics a batch summarises (median and IQR) and its tables show, in their order
METRIC_FIELDS = (
    "time_to_source_s",
    "final_distance_m",
    "stop_time_s",
    "residual_oscillation_m",
    "path_length_m",
    "min_clearance_m",  # (shown only where a world has obstacles)
)
