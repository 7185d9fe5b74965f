"""The one controller interface every design implements, shared by the simulator and ROS nodes.

A design is a *functional core* (numba step functions on plain arrays, collected in
:class:`ControllerKernels`) wrapped by an *object shell* (:class:`Controller`) that holds validated
parameters and state and calls those same functions. The compiled simulator calls the kernels
directly; ``Controller.step`` calls them once per sample. There is no second implementation.

The kernel contract (and the cache rule that shapes it) is in :mod:`sourceseek.kernels`.
"""

from __future__ import annotations

import math
import typing
import warnings
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np
from numpy.typing import NDArray
from pydantic import BaseModel, ConfigDict, Field, ValidationError

from ..errors import ParameterError
from ..kernels import (
    S_AGE,
    S_BEARING,
    S_GAP,
    S_GUARD,
    S_OMEGA,
    S_V,
    XC_SIZE,
    ControllerKernels,
    accept_measurement,
    gate_spike,
)
from ..strict import StrictModel, numeric


@dataclass(frozen=True)
class Command:
    """A velocity command: forward speed ``v`` (m/s) and turn rate ``omega`` (rad/s)."""

    v: float
    omega: float


@dataclass(frozen=True)
class PointCommand:
    """A holonomic point robot's velocity ``(vx, vy)`` (m/s)."""

    vx: float
    vy: float


class ParamsModel(StrictModel):
    """Base for parameter sets: keyword names that read as words, validated at construction."""

    model_config = ConfigDict(
        extra="forbid", frozen=True, validate_default=True, allow_inf_nan=False
    )

    @classmethod
    def build(cls, owner: str, **values: Any) -> ParamsModel:
        """Validate ``values``; on failure raise :class:`ParameterError` naming the parameter."""
        try:
            return cls(**values)
        except ValidationError as exc:
            err = exc.errors()[0]
            if not err["loc"]:  # the model's own check names the parameter in its message
                name = err["msg"].removeprefix("Value error, ").split(":")[0]
                raise ParameterError(
                    owner, name, values.get(name), "a number (not a string or a boolean)"
                ) from None
            name = ".".join(str(x) for x in err["loc"])
            if err["type"] == "extra_forbidden":
                known = ", ".join(cls.model_fields)
                raise ParameterError(
                    owner, name, err.get("input"), f"no such parameter; known parameters: {known}"
                ) from None
            field = cls.model_fields.get(str(err["loc"][0])) if err["loc"] else None
            allowed = _describe_allowed(field) if field is not None else err["msg"]
            raise ParameterError(owner, name, err.get("input"), allowed) from None


class SpikeGatedParams(ParamsModel):
    """The spike gate every design with a high-pass filter has (``kernels.gate_spike``)."""

    spike_gate: float = Field(
        50.0,
        ge=0,
        le=1e6,
        description="a reading that jumps from the last valid one by more than this many "
        "times the mean recent jump is a spike: a counted dropout (three in a row are a real "
        "change of level and the next is taken). Noise gives jumps of up to about 6 times the "
        "mean, and the paper's scenarios never trigger it; 0: no gate, the law as published",
    )


def _describe_allowed(field: Any) -> str:
    extra = field.json_schema_extra
    if isinstance(extra, dict) and "allowed" in extra:  # a field that says it in its own words
        return str(extra["allowed"])
    parts = []
    for m in field.metadata:
        for attr, sym in (("gt", ">"), ("ge", ">="), ("lt", "<"), ("le", "<=")):
            if getattr(m, attr, None) is not None:
                parts.append(f"{sym} {getattr(m, attr)}")
    ann = field.annotation
    choices = getattr(ann, "__args__", None)
    if choices and all(isinstance(c, str) for c in choices):
        return "one of " + ", ".join(repr(c) for c in choices)
    desc = (field.description or "").strip()
    rng = " and ".join(parts)
    what = (
        f"a finite number {rng}" if rng else "a finite number" if numeric(ann) else "a valid value"
    )
    return what + (f" ({desc})" if desc else "")


def tune_range(
    low: float, high: float, *, log: bool = False, per_sample: bool = False
) -> dict[str, Any]:
    """A parameter's default search range for ``sourceseek tune``, declared beside it (in its
    ``json_schema_extra["tune"]``, so the docs show it too): uniform on ``[low, high]``, or
    log-uniform; ``per_sample``: the bounds are per sample (rad per sample for a frequency)
    and are divided by the design's sample time, so one range serves a 100 Hz simulation and a
    10 Hz robot.
    """
    return {"low": low, "high": high, "log": log, "per_sample": per_sample}


def dither_frequency_field(default: float, note: str = "") -> Any:
    """The ``[w]`` dither frequency (rad/s) of a dithering design, with its default search range
    (rad per sample, so it serves every sample time); ``note`` qualifies the description.
    """
    return Field(
        default,
        gt=0,
        le=1e4,
        description=f"[w] dither frequency{note}, rad/s",
        json_schema_extra={"symbol": "w", "tune": tune_range(0.1, 1.5, log=True, per_sample=True)},
    )


def objective_gain_field(default: float, description: str, low: float, high: float) -> Any:
    """The ``[c]`` gain on the (filtered or demodulated) objective, searched log-uniformly on
    ``[low, high]``.
    """
    return Field(
        default,
        gt=0,
        le=1e6,
        description=f"[c] {description}",
        json_schema_extra={"symbol": "c", "tune": tune_range(low, high, log=True)},
    )


def option_code(params: BaseModel, name: str) -> float:
    """Index of an option's value among its allowed values, for packing into a kernel array."""
    choices = typing.get_args(type(params).model_fields[name].annotation)
    return float(choices.index(getattr(params, name)))


class Controller:
    """A controller: ``reset(...)``, then ``step(t, measurement) -> Command`` every sample.

    Subclasses set ``name``, ``Params``, ``kernels``, ``signal_names`` and implement ``pack``.
    Every internal signal is readable through :attr:`signals`.
    """

    name: ClassVar[str]
    summary: ClassVar[str]
    robot_kind: ClassVar[str] = "unicycle"  # or "holonomic": commands are (vx, vy)
    Params: ClassVar[type[ParamsModel]]
    kernels: ClassVar[ControllerKernels]
    signal_names: ClassVar[tuple[str, ...]]

    def __init_subclass__(cls, **kwargs: Any) -> None:
        super().__init_subclass__(**kwargs)
        k, names = getattr(cls, "kernels", None), getattr(cls, "signal_names", None)
        if k is not None and names is not None and k.n_log != len(names):
            raise TypeError(
                f"{cls.__name__}: its kernels log {k.n_log} signals but "
                f"signal_names has {len(names)}"
            )

    def __init__(self, params: ParamsModel | None = None, **values: Any) -> None:
        if params is not None and values:
            raise TypeError("pass either a Params object or keyword parameters, not both")
        self.params = (
            params if params is not None else self.Params.build(type(self).__name__, **values)
        )
        self.check(self.params)
        self.p = self.pack(self.params)
        k = self.kernels
        self.s = np.zeros(k.n_state)
        self.xc = np.zeros(XC_SIZE)
        self._row = np.zeros(k.n_log)
        self.reset()

    # -- subclass hooks -------------------------------------------------------------------------
    @classmethod
    def robot_defaults(cls, robot: Any) -> dict[str, Any]:
        """Parameters the robot supplies when a setting leaves them out (its limits, for a
        design that takes them); none by default.
        """
        return {}

    @classmethod
    def sensor_defaults(cls, delay: float | None, response: tuple[float, float]) -> dict[str, Any]:
        """Parameters the sensor supplies when a setting leaves them out, for a design that
        models them: its delay (s; None: not known) and its response's rise and decay time
        constants (s); none by default.
        """
        return {}

    @classmethod
    def pack(cls, params: Any) -> NDArray[np.float64]:  # pragma: no cover - abstract
        raise NotImplementedError

    @classmethod
    def check(cls, params: ParamsModel) -> None:
        """Cross-parameter checks and warnings beyond single-field validation."""
        dt = getattr(params, "sample_time", None)
        w = getattr(params, "dither_frequency", None)
        if dt is not None and w is not None and w * dt >= math.pi:
            warnings.warn(
                f"{cls.__name__}: dither_frequency * sample_time = {w * dt:.3g} rad >= pi: the "
                "dither is above the Nyquist rate of the sample clock and will alias on a robot "
                "that holds commands between samples",
                stacklevel=4,
            )

    # -- real-time interface --------------------------------------------------------------------
    def reset(self, t0: float = 0.0, heading: float = 0.0) -> None:
        """Start afresh at time ``t0`` (s) with the robot's heading (rad). The first valid
        measurement then starts the high-pass filter (and the estimator) at rest.
        """
        self.kernels.init(self.p, self.s, self.xc, float(t0), float(heading))

    def step(
        self,
        t: float,
        measurement: float | None,
        heading: float | None = None,
        age: float = 0.0,
    ) -> Command:
        """One sample: measurement at time ``t`` (s) in, command out (held until the next call).

        A ``None``, NaN or infinite measurement is a dropout: counted, never a crash, and never a
        non-finite command. ``heading`` is the robot's heading (rad) if measured; without it the
        design integrates its own turn-rate commands from the heading given to ``reset`` (so a
        stop that zeroes the turn rate is followed correctly). ``age`` is how old the reading
        already was when it arrived (s, from its stamp: a transport's delay), for a design that
        pairs readings with where they were taken; a non-finite or negative age counts as 0.
        """
        y = math.nan if measurement is None else float(measurement)
        a = float(age)
        self.s[S_AGE] = a if 0.0 <= a < math.inf else 0.0
        th = math.nan if heading is None else float(heading)  # NaN: the design integrates
        self.kernels.sample(self.p, self.s, self.xc, float(t), y, th, True)
        return Command(float(self.s[S_V]), float(self.s[S_OMEGA]))

    def guarded(
        self, status: int, gap: float, bearing: float, applied: tuple[float, float] | None
    ) -> None:
        """What a safety layer after the design did at this sample (the kernel contract's
        report, ``kernels.S_GUARD``): its status, the nearest return's gap beyond the keep
        distance (m) and bearing from the heading (rad), and the command the robot was given
        when the layer changed it (None: the design's own went through).
        """
        self.s[S_GUARD], self.s[S_GAP], self.s[S_BEARING] = status, gap, bearing
        if applied is not None:
            self.s[S_V], self.s[S_OMEGA] = applied

    def retune(self, params: ParamsModel) -> None:
        """Take new parameters (of this design) from the next sample on, keeping the state: a
        gain or a limit acts at once; a value the design reads only at ``reset`` (an initial
        amplitude, an initial covariance) at the next run.
        """
        if not isinstance(params, self.Params):
            raise TypeError(f"{type(self).__name__}.retune takes {self.Params.__name__}")
        self.check(params)
        self.p = self.pack(params)
        self.params = params

    @property
    def sample_time(self) -> float:
        """The design's sample time (s): every design has one."""
        return float(getattr(self.params, "sample_time"))  # noqa: B009

    @property
    def signals(self) -> dict[str, float]:
        """Every logged internal signal, by name."""
        self.kernels.log(self.p, self.s, self.xc, self._row)
        return {n: float(v) for n, v in zip(self.signal_names, self._row, strict=True)}

    def describe(self) -> str:
        """The parameters with their paper symbols, units and values, one per line."""
        lines = [f"{self.name}: {self.summary}"]
        for fname, field in type(self.params).model_fields.items():
            extra = field.json_schema_extra or {}
            sym = extra.get("symbol", "") if isinstance(extra, dict) else ""
            lines.append(
                f"  {fname:<24} {sym:<6} = {getattr(self.params, fname)!r:<12} "
                f"{field.description or ''}"
            )
        return "\n".join(lines)


# the kernel contract's names, re-exported for the design modules
__all__ = [
    "S_OMEGA",
    "S_V",
    "XC_SIZE",
    "Command",
    "Controller",
    "ControllerKernels",
    "ParamsModel",
    "PointCommand",
    "accept_measurement",
    "dither_frequency_field",
    "gate_spike",
    "objective_gain_field",
    "option_code",
]
