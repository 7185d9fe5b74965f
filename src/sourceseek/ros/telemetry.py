"""What the controller node tells about itself: the state topic's row, the status a person reads
(``/diagnostics`` and the markers' label) and the numbers ``/diagnostics`` reports. Plain values
in, plain values out; the node (:mod:`sourceseek.ros.seek_node`) publishes them.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from typing import Any

import numpy as np
from numpy.typing import NDArray

# latency: wall s from the receipt of the reading a step used to its Twist's publication;
# step_time: wall s of the step itself (the design, the clamp, the publication)
NODE_SIGNALS = (
    "t",
    "measurement_used",
    "v",
    "omega",
    "enabled",
    "safety_stop",
    "dropout_step",
    "latency",
    "step_time",
)


def state_row(
    t: float,
    value: float | None,
    v: float,
    w: float,
    *,
    enabled: bool,
    safety_stop: bool,
    dropout: bool,
    latency: float,
    step_time: float,
    design: Mapping[str, float],
    design_names: Iterable[str],
) -> NDArray[np.float64]:
    """One row of the state topic: ``NODE_SIGNALS``, then the design's signals in its order."""
    node = (
        t,
        math.nan if value is None else value,
        v,
        w,
        float(enabled),
        float(safety_stop),
        float(dropout),
        latency,
        step_time,
    )
    return np.array(node + tuple(design[n] for n in design_names))


FOLLOWING = 5.0  # robust's mode while it follows a boundary (designs.robust.MODE_FOLLOW)


def status(
    *,
    safety: str | None,
    clock_stopped: bool,
    enabled: bool,
    started: bool,
    signals: Mapping[str, float],
    rearms_before: int | None,
    layer: str | None = None,
) -> tuple[str, str]:
    """``(level, message)``: ok/warn/error and what the node is doing, and why.
    ``rearms_before``: the design's re-arms at the last report (None: no report yet);
    ``layer``: what the safety layer did at the last step (None: no layer).
    """
    if safety is not None:
        return "warn", f"safety stop: {safety}"
    if clock_stopped:
        return "error", "safety stop: the clock stands still"
    if not enabled:
        return "ok", "disabled (~/enable to seek)"
    if not started:
        return "ok", "waiting for the first reading"
    rearms = int(signals.get("rearms", 0))
    if rearms_before is not None and rearms > rearms_before:
        return "ok", f"re-armed: seeking again ({rearms} re-arms so far)"
    if signals.get("stopped", 0.0) > 0.5:
        return "ok", "stopped at the source (the evidence says so)"
    if layer == "blind":
        return "warn", "safety layer: no recent scan, the robot is stopped until scans return"
    if layer == "stopped":
        return "warn", "safety layer: stopped, no safe motion towards the command"
    if signals.get("mode", 0.0) == FOLLOWING:
        return "ok", "seeking: following a boundary"
    if layer == "changed":
        return "ok", "seeking: slowed or turned by the safety layer"
    return "ok", "seeking"


def diagnostic_values(
    *,
    design: str,
    tick: str,
    sample_time: float,
    reading_rate: float,
    latencies: Iterable[float],
    counters: Mapping[str, int],
    rearms: int,
    safety: str | None,
    reading_age: float = math.nan,
    sensor_delay: float | None = None,
) -> dict[str, Any]:
    """The numbers ``/diagnostics`` reports: latency percentiles in ms, then the counters,
    the latest reading's age by its stamp (NaN: not known) and, for a design that models its
    sensor's delay, the delay in use (given or estimated).
    """
    lat = np.array(list(latencies), dtype=float)
    if lat.size == 0:
        lat = np.array([math.nan])
    return {
        "design": design,
        "tick": tick,
        "sample_time_s": sample_time,
        "reading_rate_hz": reading_rate,
        "latency_p50_ms": float(np.median(lat)) * 1e3,
        "latency_p99_ms": float(np.percentile(lat, 99)) * 1e3,
        **counters,
        "rearms": rearms,
        "safety_stop": safety or "",
        "reading_age_ms": reading_age * 1e3,
        **({} if sensor_delay is None else {"sensor_delay_s": sensor_delay}),
    }
