"""Sensors: what the robot measures.

:class:`MeasurementNoise`: additive Gaussian noise and random dropouts (a dropout is a NaN
sample: the controller gets no measurement and predicts only). :class:`SensorModel`: what the
sensor does to the value, saturation to its range and quantisation (a lux sensor reports
integers), a fixed delay in samples, a sample rate of its own, and noise on the position it is
read at (an objective computed from a motion-capture pose). Random numbers are drawn up front
from an explicit ``numpy.random.Generator`` so a seed fixes a run bit for bit.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from .._jit import kernel
from ..errors import ParameterError
from ..kernels import MAX_READING
from .fields import field_value_kernel

# A sensor's settings as the compiled loop reads them (``kernel_config()``), by name.
SENSOR_CONFIG = ("quantisation", "range_min", "range_max", "delay", "period", "position_noise")
S_QUANT, S_MIN, S_MAX, S_DELAY, S_PERIOD, S_POS_STD = range(len(SENSOR_CONFIG))


@dataclass(frozen=True)
class MeasurementNoise:
    """Additive white Gaussian noise of standard deviation ``std`` (field units) and dropouts.

    Parameters
    ----------
    std
        Standard deviation of the noise added to every sample (>= 0).
    dropout_probability
        Probability in [0, 1) that a sample is lost (delivered as NaN).
    """

    std: float = 0.0
    dropout_probability: float = 0.0

    def __post_init__(self) -> None:
        if not (math.isfinite(self.std) and 0 <= self.std < MAX_READING):
            raise ParameterError(
                "MeasurementNoise",
                "std",
                self.std,
                f"a number >= 0 and below {MAX_READING:g} (field units; a reading beyond that "
                "is a dropout, so every reading would be lost)",
            )
        if not (0.0 <= self.dropout_probability < 1.0):
            raise ParameterError(
                "MeasurementNoise",
                "dropout_probability",
                self.dropout_probability,
                "a probability in [0, 1)",
            )

    def draw(self, rng: np.random.Generator, n: int) -> NDArray[np.float64]:
        """``n`` additive noise samples, NaN where the sample is dropped."""
        out = rng.standard_normal(n) * self.std if self.std > 0 else np.zeros(n)
        if self.dropout_probability > 0:
            out[rng.random(n) < self.dropout_probability] = np.nan
        return out


@kernel
def sensor_reading(raw: float, quant: float, lo: float, hi: float) -> float:
    """Saturate ``raw`` to ``[lo, hi]`` and round it to a multiple of ``quant`` (if > 0); a
    NaN (dropout) passes through.
    """
    if raw != raw:
        return raw
    v = min(max(raw, lo), hi)
    if quant > 0.0:
        v = round(v / quant) * quant
    return v


# once a sample: a plain call, compiled once, not into every design's loop
@kernel
def sense(
    spec: NDArray,
    x: float,
    y: float,
    th: float,
    t: float,
    offset: float,
    pos_std: float,
    noise_x: float,
    noise_y: float,
    noise_value: float,
    quant: float,
    lo: float,
    hi: float,
    ring: NDArray,
    n_read: int,
) -> float:
    """One sensor sample: the field at the sensor (``offset`` m ahead of the axle, read at a
    position off by ``pos_std`` times the unit draws ``noise_x, noise_y``) plus ``noise_value``
    (NaN: dropped), saturated and quantised, then queued in ``ring`` (length ``delay + 1``).
    Returns the reading that reaches the controller now (NaN while the delay fills); the caller
    counts ``n_read``. Shared by the compiled loop and the stepwise plant.
    """
    px = x + offset * math.cos(th) + pos_std * noise_x
    py = y + offset * math.sin(th) + pos_std * noise_y
    raw = field_value_kernel(spec, px, py, t) + noise_value
    n = ring.shape[0]
    ring[n_read % n] = sensor_reading(raw, quant, lo, hi)
    return ring[(n_read - (n - 1)) % n] if n_read >= n - 1 else np.nan


@dataclass(frozen=True)
class SensorModel:
    """What the sensor makes of the field's value (all optional; the default is ideal).

    Parameters
    ----------
    quantisation
        Readings are rounded to multiples of this (1 for an integer lux sensor); 0: none.
    range
        ``(min, max)``: readings saturate there; ``min < max``.
    delay
        Readings reach the controller this many sensor samples late.
    sample_time
        The sensor's own period (s), a multiple of the controller's; between its samples the
        controller gets no new measurement. None: every controller sample.
    position_noise
        Standard deviation (m) of the error in the position the value is read at (a
        motion-capture pose feeding a known objective).
    """

    quantisation: float = 0.0
    range: tuple[float, float] = (-math.inf, math.inf)
    delay: int = 0
    sample_time: float | None = None
    position_noise: float = 0.0

    def __post_init__(self) -> None:
        if not (math.isfinite(self.quantisation) and self.quantisation >= 0):
            raise ParameterError(
                "SensorModel", "quantisation", self.quantisation, "a finite number >= 0"
            )
        lo, hi = self.range
        if math.isnan(lo) or math.isnan(hi) or not lo < hi:
            raise ParameterError("SensorModel", "range", self.range, "(min, max) with min < max")
        if not isinstance(self.delay, int) or self.delay < 0:
            raise ParameterError("SensorModel", "delay", self.delay, "an integer >= 0 (samples)")
        if self.sample_time is not None and not (
            math.isfinite(self.sample_time) and self.sample_time > 0
        ):
            raise ParameterError(
                "SensorModel", "sample_time", self.sample_time, "a number > 0 (s) or None"
            )
        if not (math.isfinite(self.position_noise) and self.position_noise >= 0):
            raise ParameterError(
                "SensorModel", "position_noise", self.position_noise, "a finite number >= 0 (m)"
            )

    @property
    def ideal(self) -> bool:
        return (
            self.quantisation == 0
            and self.range == (-math.inf, math.inf)
            and self.delay == 0
            and self.sample_time is None
            and self.position_noise == 0
        )

    def period(self, controller_sample_time: float) -> int:
        """The sensor's period in controller samples."""
        if self.sample_time is None:
            return 1
        n = self.sample_time / controller_sample_time
        if abs(n - round(n)) > 1e-6 or round(n) < 1:
            raise ParameterError(
                "SensorModel",
                "sample_time",
                self.sample_time,
                f"a multiple of the controller's sample time {controller_sample_time:g} s",
            )
        return int(round(n))

    def kernel_config(self, controller_sample_time: float) -> NDArray[np.float64]:
        """The settings named by ``SENSOR_CONFIG``, in its order, for the compiled loop."""
        return np.array(
            [
                self.quantisation,
                self.range[0],
                self.range[1],
                float(self.delay),
                float(self.period(controller_sample_time)),
                self.position_noise,
            ]
        )
