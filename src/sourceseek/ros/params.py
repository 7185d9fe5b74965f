"""The controller node's settings as ROS 2 parameters: one dotted name per setting, with its type,
description, range and whether it may change during a run. Plain data, no rclpy.

Every key of the node's file (:mod:`sourceseek.ros.config`) is a parameter of the same dotted
name (``measurement.topic``, ``design.adaptation_rate``, ``fence.box``), so ``ros2 param
list/get/describe`` shows the whole setting and ``--params-file`` and ``-p`` set it. The values
are the ones in effect: the design's every parameter (after the scenario and the robot filled
in what the file left out), the robot's limits after its preset. ROS 2 parameters have no
"unset", so an unset optional number is NaN (a robot without a speed limit: infinity), an
unset name is ``""`` and an unset list is ``[]``.

:func:`config_with` applies changes by name (at start, the ``--ros-args`` overrides; during a
run, ``ros2 param set``) and validates the result by the same rules as the file, so a bad value
is refused with the reason whenever it comes.
"""

from __future__ import annotations

import array
import difflib
import json
import math
import types
import typing
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, Literal

from pydantic import BaseModel

from ..designs import controller_class
from ..scenarios.scenario import FenceConfig
from ..world.robots import RANGES
from .config import ConfigError, SeekConfig, parse_seek_config

Kind = Literal["bool", "integer", "double", "string", "double_array", "any"]

# names rclpy declares or reads itself: never ours to refuse
ROS_OWN = ("use_sim_time", "start_type_description_service")
ROS_OWN_PREFIXES = ("qos_overrides.",)
# the design parameters the node's clocks are built on: fixed once it runs
STRUCTURAL_DESIGN = ("sample_time",)


_DESIGN_SECTION: Any = SeekConfig.model_fields["design"].annotation
DESIGN_FIELDS = {name: _DESIGN_SECTION.model_fields[name] for name in ("name", "scenario")}


@dataclass(frozen=True)
class ParamSpec:
    """One ROS 2 parameter: its value now, and what ``ros2 param describe`` shows."""

    name: str
    value: Any
    kind: Kind
    description: str
    read_only: bool
    constraints: str = ""
    low: float | None = None  # an inclusive range, when the setting has one on both sides
    high: float | None = None


# the robot section's limits, in the order RobotSection.limits gives them
ROBOT_LIMITS = ("wheel_radius", "wheel_separation", "max_linear", "max_angular")


def _choices(ann: Any) -> tuple[str, ...] | None:
    if typing.get_origin(ann) is Literal:
        return tuple(str(c) for c in typing.get_args(ann))
    return None


def _strip_none(ann: Any) -> tuple[Any, bool]:
    """``X | None`` -> ``(X, True)``; ``X`` -> ``(X, False)``."""
    args = typing.get_args(ann)
    if typing.get_origin(ann) in (typing.Union, types.UnionType) and types.NoneType in args:
        rest = tuple(a for a in args if a is not types.NoneType)
        return (rest[0] if len(rest) == 1 else typing.Union[rest]), True  # noqa: UP007
    return ann, False


def _kind(ann: Any) -> Kind:
    ann, _ = _strip_none(ann)
    if typing.get_origin(ann) is typing.Annotated:
        ann = typing.get_args(ann)[0]
    if ann is bool:
        return "bool"
    if ann is int:
        return "integer"
    if ann is float:
        return "double"
    if ann is str or _choices(ann) is not None:
        return "string"
    origin = typing.get_origin(ann)
    if origin in (list, tuple) and all(a in (float, Ellipsis) for a in typing.get_args(ann)):
        return "double_array"
    return "any"  # a number or a list of numbers (process_noise): dynamically typed


def _bounds(field: Any) -> tuple[str, float | None, float | None]:
    parts, low, high = [], None, None
    for m in field.metadata:
        for attr, sym in (("gt", ">"), ("ge", ">="), ("lt", "<"), ("le", "<=")):
            v = getattr(m, attr, None)
            if v is not None:
                parts.append(f"{sym} {v:g}")
                if attr == "ge":
                    low = float(v)
                if attr == "le":
                    high = float(v)
    choices = _choices(_strip_none(field.annotation)[0])
    text = " and ".join(parts) if parts else ""
    if choices:
        text = "one of " + ", ".join(choices)
    if low is None or high is None:  # ROS 2 ranges are closed on both sides
        low = high = None
    return text, low, high


def _encode(value: Any, kind: Kind) -> Any:
    """A setting's value as a ROS 2 parameter value (None as NaN, '' or [])."""
    if value is None:
        return {"double": math.nan, "string": "", "double_array": []}.get(kind, math.nan)
    if kind == "double":
        return float(value)
    if kind == "double_array":
        return [float(x) for x in value]
    if isinstance(value, tuple):
        return [float(x) for x in value]
    return value


def _decode(value: Any, ann: Any) -> Any:
    """A ROS 2 parameter value back as the setting's (NaN, '' and [] as None where allowed)."""
    if isinstance(value, array.array):  # rclpy hands over double arrays as array('d')
        value = value.tolist()
    _, optional = _strip_none(ann)
    if optional and (
        (isinstance(value, float) and math.isnan(value))  # +-inf is a value, and refused
        or (isinstance(value, str | list | tuple) and len(value) == 0)
    ):
        return None
    return list(value) if isinstance(value, tuple) else value


def _spec(name: str, field: Any, value: Any, read_only: bool) -> ParamSpec:
    kind = _kind(field.annotation)
    text, low, high = _bounds(field)
    section, _, key = name.partition(".")
    if section == "robot" and key in RANGES:  # the robot's own ranges, declared once
        lo, hi, _ = RANGES[key]
        text = f">= {lo:g} and <= {hi:g}"
        # an optional limit is NaN when unset (and inf with no preset): no ROS 2 range then
        low, high = (None, None) if _strip_none(field.annotation)[1] else (lo, hi)
    _, optional = _strip_none(field.annotation)
    unset = {"double": "NaN", "string": "''", "double_array": "[]"}.get(kind)
    desc = (field.description or "").strip()
    if optional and unset:
        desc += f" ({unset}: unset)" if desc else f"{unset}: unset"
    return ParamSpec(name, _encode(value, kind), kind, desc, read_only, text, low, high)


def _live(field: Any) -> bool:
    extra = field.json_schema_extra
    return isinstance(extra, dict) and bool(extra.get("live"))


def parameter_specs(cfg: SeekConfig) -> dict[str, ParamSpec]:
    """Every setting of ``cfg`` as a ROS 2 parameter, by name (the values in effect)."""
    out: dict[str, ParamSpec] = {}

    def add(spec: ParamSpec) -> None:
        out[spec.name] = spec

    design = DESIGN_FIELDS
    add(_spec("design.name", design["name"], cfg.design.name, True))
    add(_spec("design.scenario", design["scenario"], cfg.design.scenario, True))
    params = cfg.make_controller().params
    for pname, field in type(params).model_fields.items():
        value = getattr(params, pname)
        add(_spec(f"design.{pname}", field, value, pname in STRUCTURAL_DESIGN))
    limits = dict(zip(ROBOT_LIMITS, cfg.robot.limits(), strict=True))
    for section in ("robot", "measurement", "pose", "command", "safety"):
        model: BaseModel = getattr(cfg, section)
        for fname, field in type(model).model_fields.items():
            value = getattr(model, fname)
            if section == "robot" and fname in limits:
                value = limits[fname]  # in effect, after the preset
            if section == "safety" and fname == "enabled":  # in effect (the scenario's, if unset)
                desc = field.description or ""
                add(ParamSpec("safety.enabled", cfg.safety_on, "bool", desc, True))
                continue
            if fname == "objective":
                value = "" if value is None else json.dumps(value.model_dump())
                desc = (field.description or "") + " (JSON; '': none)"
                add(ParamSpec(f"{section}.{fname}", value, "string", desc, True))
                continue
            add(_spec(f"{section}.{fname}", field, value, not _live(field)))
    fence = cfg.fence
    where = "the workspace fence, in the pose topic's frame"
    box = fence.box if fence is not None else None
    add(
        ParamSpec(
            "fence.box",
            _encode(box, "double_array"),
            "double_array",
            f"{where}: xmin, ymin, xmax, ymax in m ([]: none)",
            False,
        )
    )
    polygon = [c for vertex in fence.polygon for c in vertex] if fence and fence.polygon else []
    add(
        ParamSpec(
            "fence.polygon",
            polygon,
            "double_array",
            f"{where}: vertices x0, y0, x1, y1, ... in m, 3 to 16 ([]: none)",
            False,
        )
    )
    for fname in ("action", "turn_rate"):
        field = FenceConfig.model_fields[fname]
        value = getattr(fence, fname) if fence is not None else field.default
        add(_spec(f"fence.{fname}", field, value, False))
    for fname, field in SeekConfig.model_fields.items():
        if fname in ("node_name", "use_sim_time", "design", "fence") or fname in (
            "robot",
            "measurement",
            "pose",
            "command",
            "safety",
        ):
            continue
        add(_spec(fname, field, getattr(cfg, fname), not _live(field)))
    return out


def is_ros_own(name: str) -> bool:
    """A parameter rclpy handles itself (``use_sim_time``, QoS overrides)."""
    return name in ROS_OWN or name.startswith(ROS_OWN_PREFIXES)


def _annotation(cfg: SeekConfig, name: str) -> Any:
    section, _, rest = name.partition(".")
    if section == "design":
        if rest in DESIGN_FIELDS:
            return DESIGN_FIELDS[rest].annotation
        return controller_class(cfg.design.name).Params.model_fields[rest].annotation
    if section == "fence":
        return FenceConfig.model_fields[rest].annotation
    if rest:
        return type(getattr(cfg, section)).model_fields[rest].annotation
    return SeekConfig.model_fields[section].annotation


def config_with(cfg: SeekConfig, changes: Mapping[str, Any], what: str = "parameter") -> SeekConfig:
    """``cfg`` with the named parameters set to ``changes`` (ROS 2 parameter values), validated
    as a whole; a :class:`ConfigError` names an unknown name (with the closest ones) or the
    setting a value breaks.
    """
    specs = parameter_specs(cfg)
    values = {n: s.value for n, s in specs.items()}
    objective: dict[str, Any] = {}
    for name, value in changes.items():
        if is_ros_own(name):
            continue
        if name.startswith("measurement.objective."):  # a params file's nested field table
            objective[name.removeprefix("measurement.objective.")] = value
            continue
        if name not in specs:
            close = difflib.get_close_matches(name, specs, n=3, cutoff=0.6)
            hint = f"; did you mean {', '.join(close)}?" if close else ""
            raise ConfigError(
                f"unknown {what} {name!r}{hint} (`ros2 param list` on the node, or "
                "docs/ros.md, lists them)"
            )
        values[name] = value
    # a fence set to the other shape replaces the one in place (box and polygon exclude each
    # other); both set to [] removes it
    for shape, other in (("fence.box", "fence.polygon"), ("fence.polygon", "fence.box")):
        if changes.get(shape) is not None and len(changes[shape]) and other not in changes:
            values[other] = []
    for fname in ROBOT_LIMITS:  # a limit left as the preset (or no preset) gives stays unset
        if f"robot.{fname}" not in changes:
            values[f"robot.{fname}"] = getattr(cfg.robot, fname)
    data: dict[str, Any] = {"node_name": cfg.node_name, "use_sim_time": cfg.use_sim_time}
    fence: dict[str, Any] = {}
    for name, value in values.items():
        if name == "measurement.objective":
            try:
                table = json.loads(value) if isinstance(value, str) and value else None
            except json.JSONDecodeError as exc:
                raise ConfigError(f"measurement.objective: not JSON ({exc.msg})") from None
            value = table
            if objective:
                value = {**(table or {}), **objective}
        else:
            value = _decode(value, _annotation(cfg, name))
        if name == "design.scenario" and value is None:
            continue
        if name.startswith("fence."):
            fence[name.removeprefix("fence.")] = value
            continue
        data[name] = value
    if fence.get("polygon") is not None:
        flat = fence["polygon"]
        if len(flat) % 2:
            raise ConfigError(f"fence.polygon: x, y pairs, got {len(flat)} numbers")
        fence["polygon"] = [flat[i : i + 2] for i in range(0, len(flat), 2)]
    if fence.get("box") is not None or fence.get("polygon") is not None:
        data["fence"] = {k: v for k, v in fence.items() if v is not None}
    return parse_seek_config(data, title=f"the {what}s are invalid:")
