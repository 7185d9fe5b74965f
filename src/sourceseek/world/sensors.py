"""Sensors: what the robot measures.

:class:`MeasurementNoise`: additive Gaussian noise and random dropouts (a dropout is a NaN
sample: the controller gets no measurement and predicts only). :class:`SensorModel`: what the
sensor does to the value: a first-order response (one time constant, or a rise and a decay
constant as a metal-oxide gas sensor has), saturation to its range and quantisation (a lux
sensor reports integers), a fixed delay in samples, a sample rate of its own, and noise on the
position it is read at (an objective computed from a motion-capture pose). Random numbers are
drawn up front from an explicit ``numpy.random.Generator`` so a seed fixes a run bit for bit.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from .._jit import kernel
from ..errors import ParameterError
from ..kernels import MAX_READING
from ..layout import Layout
from .fields import field_value_kernel

# A sensor's settings as the compiled loop reads them (``kernel_config()``).
SENSOR = Layout()
S_QUANT = SENSOR.slot("quantisation")
S_MIN = SENSOR.slot("range_min")
S_MAX = SENSOR.slot("range_max")
S_DELAY = SENSOR.slot("delay")
S_PERIOD = SENSOR.slot("period")
S_POS_STD = SENSOR.slot("position_noise")
S_RISE = SENSOR.slot("rise_time_constant")
S_DECAY = SENSOR.slot("decay_time_constant")
# The sensor's work array: the response's state (its output, and its input at the last sample),
# then the readings waiting out the delay (a ring of ``delay + 1``).
R_OUT, R_IN, R_RING = 0, 1, 2
MAX_TIME_CONSTANT = 1e4  # s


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


@kernel
def sensor_value(spec, x, y, th, t, offset, pos_std, noise_x, noise_y):
    """The field at the sensor, ``offset`` m ahead of the axle, read at a position off by
    ``pos_std`` times the unit draws ``noise_x, noise_y``.
    """
    px = x + offset * math.cos(th) + pos_std * noise_x
    py = y + offset * math.sin(th) + pos_std * noise_y
    return field_value_kernel(spec, px, py, t)


@kernel
def respond(work, u, dt, rise, decay):
    """The sensor's first-order response to ``u`` after a sample of ``dt``: exact for an input
    that changes linearly between samples (a first-order hold), ``z' = (u - z) / tau``, with
    ``tau = rise`` while the output rises towards the input and ``decay`` while it falls (a
    crossing within one sample takes the constant it started with). The first call starts it
    settled at ``u``. State in ``work[R_OUT]``, ``work[R_IN]``.
    """
    z, u0 = work[R_OUT], work[R_IN]
    if z != z:
        z, u0 = u, u
    tau = rise if u >= z else decay
    if tau > 0.0:
        beta = math.exp(-dt / tau)
        # z(T) for u(t) = u0 + (u - u0) t / T: the step's part and the ramp's part
        z = beta * z + (1.0 - beta) * u0 + (u - u0) * (1.0 - tau / dt * (1.0 - beta))
    else:
        z = u
    work[R_OUT], work[R_IN] = z, u
    return z


# once a sample: a plain call, compiled once, not into every design's loop
@kernel
def sense(value, noise_value, quant, lo, hi, work, n_read):
    """One sensor sample: ``value`` (the response's output) plus ``noise_value`` (NaN:
    dropped), saturated and quantised, then queued in the ring of ``work`` (from ``R_RING``,
    length ``delay + 1``). Returns the reading that reaches the controller now (NaN while the
    delay fills); the caller counts ``n_read``. Shared by the compiled loop and the stepwise
    plant.
    """
    raw = value + noise_value
    n = work.shape[0] - R_RING
    work[R_RING + n_read % n] = sensor_reading(raw, quant, lo, hi)
    return work[R_RING + (n_read - (n - 1)) % n] if n_read >= n - 1 else np.nan


def sensor_work(delay: int) -> NDArray[np.float64]:
    """The work array of :func:`respond` and :func:`sense` for a sensor of ``delay`` samples."""
    return np.full(R_RING + delay + 1, np.nan)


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
    time_constant
        A first-order response (s): the reading follows the field through ``z' = (u - z) /
        tau`` (a photodiode's filter, a thermal sensor); 0: at once.
    rise_time_constant, decay_time_constant
        The same with one constant while the reading rises and another while it falls (a
        metal-oxide gas sensor answers in seconds and recovers several times slower); the decay
        one needs the rise one (alone, the rise one is both). Not with ``time_constant``.
    """

    quantisation: float = 0.0
    range: tuple[float, float] = (-math.inf, math.inf)
    delay: int = 0
    sample_time: float | None = None
    position_noise: float = 0.0
    time_constant: float = 0.0
    rise_time_constant: float | None = None
    decay_time_constant: float | None = None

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
        for name in ("time_constant", "rise_time_constant", "decay_time_constant"):
            v = getattr(self, name)
            if v is not None and not (
                isinstance(v, int | float) and math.isfinite(v) and 0 <= v <= MAX_TIME_CONSTANT
            ):
                raise ParameterError(
                    "SensorModel", name, v, f"a number in [0, {MAX_TIME_CONSTANT:g}] (s)"
                )
        if self.decay_time_constant is not None and self.rise_time_constant is None:
            raise ParameterError(
                "SensorModel",
                "decay_time_constant",
                self.decay_time_constant,
                "given with rise_time_constant (the response's constant while it rises)",
            )
        if self.time_constant > 0 and self.rise_time_constant is not None:
            raise ParameterError(
                "SensorModel",
                "time_constant",
                self.time_constant,
                "0 with rise_time_constant and decay_time_constant (one or the other)",
            )

    @property
    def response(self) -> tuple[float, float]:
        """``(rise, decay)`` time constants (s); ``(0, 0)``: the reading answers at once."""
        if self.rise_time_constant is None:
            return self.time_constant, self.time_constant
        decay = self.decay_time_constant
        return self.rise_time_constant, self.rise_time_constant if decay is None else decay

    @property
    def ideal(self) -> bool:
        return (
            self.quantisation == 0
            and self.range == (-math.inf, math.inf)
            and self.delay == 0
            and self.sample_time is None
            and self.position_noise == 0
            and self.response == (0.0, 0.0)
        )

    def delay_time(self, controller_sample_time: float) -> float:
        """The delay in seconds: its samples late, at its own period (or the controller's)."""
        period = self.sample_time if self.sample_time is not None else controller_sample_time
        return self.delay * period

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
        """The settings of ``SENSOR``, packed for the compiled loop."""
        rise, decay = self.response
        return SENSOR.pack(
            quantisation=self.quantisation,
            range_min=self.range[0],
            range_max=self.range[1],
            delay=float(self.delay),
            period=float(self.period(controller_sample_time)),
            position_noise=self.position_noise,
            rise_time_constant=rise,
            decay_time_constant=decay,
        )
