"""The controller node's parameter file (YAML), validated before any ROS 2 call.

Plain data, no rclpy: a typo, a wrong type or an unsupported message type fails at start with a
message naming the key, on any machine. The file may be wrapped the way ``ros2 run --params-file``
files are (``node_name: {ros__parameters: {...}}``, or ``/**``); the wrapper is removed.

The controller's parameters use the same names as the scenario files and the Python API
(``dither_frequency``, ``sample_time``, ...); ``controller.scenario`` takes a scenario's
parameters and robot as the starting point, which ``controller.params`` and ``robot`` override.
"""

from __future__ import annotations

import math
import re
from pathlib import Path
from types import SimpleNamespace
from typing import Annotated, Any, Literal

from pydantic import (
    AfterValidator,
    BeforeValidator,
    Field,
    ValidationError,
    field_validator,
    model_validator,
)

from ..controllers import REGISTRY, Controller, controller_class
from ..errors import ParameterError, SourceseekError
from ..robots import PRESETS
from ..scenario import FenceConfig, FieldConfig, format_validation, load_scenario
from ..strict import StrictModel

# The message types each input and output takes; short forms (std_msgs/Float32) are accepted.
MEASUREMENT_TYPES = (
    "sensor_msgs/msg/Illuminance",
    "std_msgs/msg/Float32",
    "std_msgs/msg/Float64",
    "std_msgs/msg/Int32",
)
POSE_TYPES = ("nav_msgs/msg/Odometry", "geometry_msgs/msg/PoseStamped")
COMMAND_TYPES = ("geometry_msgs/msg/Twist", "geometry_msgs/msg/TwistStamped")


class ConfigError(SourceseekError, ValueError):
    """A parameter file that cannot be read or does not validate."""


def full_message_type(value: Any, allowed: tuple[str, ...], what: str) -> str:
    """``value`` as a full message type name (``std_msgs/Float32`` -> ``std_msgs/msg/Float32``)
    if it is one of ``allowed``; else a ValueError that lists them.
    """
    if not isinstance(value, str):
        raise ValueError(f"a message type name, one of {', '.join(allowed)}")
    full = value if "/msg/" in value else value.replace("/", "/msg/", 1)
    if full not in allowed:
        raise ValueError(
            f"unsupported {what} message type {value!r}; supported: {', '.join(allowed)}"
        )
    return full


def _message_type(allowed: tuple[str, ...], what: str) -> Any:
    """A ``str`` field holding one of ``allowed`` message types (short forms expanded)."""
    return Annotated[str, BeforeValidator(lambda v: full_message_type(v, allowed, what))]


# A best-effort subscription matches both best-effort publishers (most sensor drivers, the
# sensor-data QoS) and reliable ones; a reliable one hears only reliable publishers.
Reliability = Literal["best_effort", "reliable"]
MeasurementType = _message_type(MEASUREMENT_TYPES, "measurement")
PoseType = _message_type(POSE_TYPES, "pose")
CommandType = _message_type(COMMAND_TYPES, "command")


# ROS 2 names (rcl's rules, simplified): a node name is one token; a topic is tokens joined by
# "/", optionally absolute ("/x") or private ("~/x")
_TOKEN = r"[A-Za-z_][A-Za-z0-9_]*"
_NODE_RE = re.compile(rf"{_TOKEN}")
_TOPIC_RE = re.compile(rf"(~/|/)?{_TOKEN}(/{_TOKEN})*")


def _ros_name(value: str, pattern: re.Pattern, what: str) -> str:
    if not pattern.fullmatch(value):
        raise ValueError(
            f"{value!r} is not a valid ROS 2 {what} (letters, digits and '_', not starting "
            "with a digit" + (", joined by '/'" if what == "topic name" else "") + ")"
        )
    return value


TopicName = Annotated[str, AfterValidator(lambda v: _ros_name(v, _TOPIC_RE, "topic name"))]
NodeName = Annotated[str, AfterValidator(lambda v: _ros_name(v, _NODE_RE, "node name"))]


class _Strict(StrictModel):
    """Every section of the node's file (see :class:`sourceseek.strict.StrictModel`)."""


class ControllerSection(_Strict):
    """``controller``: which design, and its parameters."""

    design: str = "gekf"
    scenario: str | None = Field(None, description="take parameters and robot from a scenario")
    params: dict[str, Any] = Field(default_factory=dict)

    @field_validator("design")
    @classmethod
    def _known(cls, v: str) -> str:
        if v not in REGISTRY:
            raise ValueError(f"unknown design {v!r}; known: {', '.join(REGISTRY)}")
        if controller_class(v).robot_kind != "unicycle":
            raise ValueError(f"{v} commands a holonomic point, not a wheeled robot's Twist")
        return v


class RobotSection(_Strict):
    """``robot``: the limits every command is clamped to before it is published."""

    preset: Literal["burger", "waffle_pi"] | None = "burger"
    max_linear: float | None = Field(None, gt=0, description="m/s")
    max_angular: float | None = Field(None, gt=0, description="rad/s")
    wheel_radius: float | None = Field(None, gt=0, description="m")
    wheel_separation: float | None = Field(None, gt=0, description="m")
    sensor_offset: float = Field(
        0.0,
        description="sensor ahead of the axle centre, m "
        "(for a known objective evaluated at the pose)",
    )

    def limits(self) -> tuple[float, float, float, float]:
        """``(wheel_radius, wheel_separation, max_linear, max_angular)``; without a preset the
        unset ones are unbounded.
        """
        base = PRESETS.get(self.preset or "", {})

        def pick(name: str, default: float) -> float:
            v = getattr(self, name)
            return float(v if v is not None else base.get(name, default))

        return (
            pick("wheel_radius", 1.0),
            pick("wheel_separation", 0.0),
            pick("max_linear", math.inf),
            pick("max_angular", math.inf),
        )

    def as_robot(self) -> SimpleNamespace:
        """The robot as a design's ``robot_defaults`` reads it: the finite limits, the sensor
        mount, and the TurtleBot3 driver's 0.01 truncation for a preset.
        """
        _, sep, v, w = self.limits()
        robot = SimpleNamespace(sensor_offset=self.sensor_offset)
        if math.isfinite(v) and math.isfinite(w):
            robot.max_linear, robot.max_angular, robot.wheel_separation = v, w, sep
            robot.quantisation = 0.01 if self.preset else 0.0
        return robot


class MeasurementSection(_Strict):
    """``measurement``: where the objective comes from.

    From a sensor topic, ``value = scale * reading + offset`` (``scale < 0`` minimises); or,
    with ``objective`` (a field table as in a scenario), the known objective evaluated at the
    sensor's position from the pose topic, as in the paper's motion-capture experiment.
    """

    topic: TopicName = "/light"
    type: MeasurementType = "sensor_msgs/msg/Illuminance"  # type: ignore[valid-type]
    reliability: Reliability = "best_effort"
    scale: float = 1.0
    offset: float = 0.0
    objective: FieldConfig | None = None

    @field_validator("scale")
    @classmethod
    def _scale(cls, v: float) -> float:
        if v == 0 or not math.isfinite(v):
            raise ValueError("a finite non-zero number")
        return v


class PoseSection(_Strict):
    """``pose``: the robot's pose (the heading for the design; the position for a known
    objective). ``topic: null`` runs without one (the design integrates its own turn rate).
    """

    topic: TopicName | None = "/odom"
    type: PoseType = "nav_msgs/msg/Odometry"  # type: ignore[valid-type]
    reliability: Reliability = "best_effort"


class CommandSection(_Strict):
    """``command``: the velocity output."""

    topic: TopicName = "/cmd_vel"
    type: CommandType = "geometry_msgs/msg/Twist"  # type: ignore[valid-type]
    frame_id: str = "base_link"


class SeekConfig(_Strict):
    """Everything the controller node needs (see ``examples/ros/*.yaml``)."""

    node_name: NodeName = "sourceseek_seek"
    controller: ControllerSection = ControllerSection()
    robot: RobotSection = RobotSection()
    measurement: MeasurementSection = MeasurementSection()
    pose: PoseSection = PoseSection()
    command: CommandSection = CommandSection()
    state_topic: TopicName = "~/state"
    measurement_timeout: float = Field(
        0.5, gt=0, le=60, description="s without a valid reading before the robot is stopped"
    )
    watchdog_timeout: float = Field(
        1.0,
        gt=0,
        le=60,
        description="s of wall time without a tick (the node's clock stood still: under sim "
        "time, a simulator that died) before the robot is stopped",
    )
    wait_fraction: float = Field(
        0.5,
        ge=0,
        lt=1,
        description="how long after a tick, as a "
        "fraction of the sample time, the step waits for that tick's "
        "reading",
    )
    use_sim_time: bool = False
    start_enabled: bool = True
    qos_depth: int = Field(10, ge=1, le=10000)
    fence: FenceConfig | None = Field(
        None,
        description="a workspace fence (box or polygon, in the pose topic's frame): a command "
        "that would leave it within a sample is turned back inside or stopped",
    )

    @model_validator(mode="after")
    def _consistent(self) -> SeekConfig:
        if self.measurement.objective is not None and self.pose.topic is None:
            raise ValueError("measurement.objective needs a pose topic (pose.topic)")
        if self.fence is not None:
            if self.pose.topic is None:
                raise ValueError("fence needs a pose topic (pose.topic): it acts on the pose")
            try:
                self.fence.build()
            except ParameterError as exc:
                raise ValueError(f"fence: {exc}") from None
        self.make_controller()  # the design's own validation, naming the parameter
        return self

    def _scenario_values(self) -> tuple[dict[str, Any], dict[str, Any]]:
        if self.controller.scenario is None:
            return {}, {}
        sc = load_scenario(self.controller.scenario)
        return sc.controllers.get(self.controller.design, {}), sc.robot.model_dump()

    def make_controller(self) -> Controller:
        """The design with the file's parameters, over the scenario's (if one is named), over
        what the robot section supplies to a design that takes the robot's limits.
        """
        base, _ = self._scenario_values()
        cls = controller_class(self.controller.design)
        try:
            return cls(
                **{**cls.robot_defaults(self.robot.as_robot()), **base, **self.controller.params}
            )
        except ParameterError as exc:
            raise ValueError(f"controller.params: {exc}") from None

    @property
    def sample_time(self) -> float:
        return self.make_controller().sample_time

    def objective_field(self):
        return None if self.measurement.objective is None else self.measurement.objective.build()


def _unwrap_ros_parameters(data: Any) -> Any:
    """``{node: {ros__parameters: {...}}}`` (the ``ros2 --params-file`` layout) -> ``{...}``."""
    if isinstance(data, dict) and len(data) == 1:
        ((name, inner),) = data.items()
        if isinstance(inner, dict) and set(inner) == {"ros__parameters"}:
            params = inner["ros__parameters"]
            if not isinstance(params, dict):
                raise ConfigError(
                    f"{name}: ros__parameters must be a mapping of the node's parameters "
                    f"(key: value lines under it); got {type(params).__name__} {params!r:.40}"
                )
            out = dict(params)
            if name != "/**":
                out.setdefault("node_name", name.lstrip("/"))
            return out
    return data


def _non_text_key(data: Any) -> Any:
    """The first key, at any depth, that is not a string (YAML allows ``1: 2``)."""
    if isinstance(data, dict):
        for k, v in data.items():
            if not isinstance(k, str):
                return k
            bad = _non_text_key(v)
            if bad is not None:
                return bad
    return None


def parse_seek_config(data: Any, source: str = "<data>") -> SeekConfig:
    """Validate a parameter set given as a dict (e.g. parsed YAML)."""
    data = _unwrap_ros_parameters(data)
    if not isinstance(data, dict):
        raise ConfigError(
            f"parameter file {source}: expected a mapping of keys, got {type(data).__name__}"
        )
    bad = _non_text_key(data)
    if bad is not None:
        raise ConfigError(f"parameter file {source}: key {bad!r} is not text (keys are names)")
    try:
        return SeekConfig(**data)
    except ValidationError as exc:
        raise ConfigError(
            format_validation(
                exc,
                f"parameter file {source} is invalid:",
                "see docs/turtlebot3.md or examples/ros/tb3-light.yaml for the keys",
            )
        ) from None
    except SourceseekError as exc:  # a named scenario that does not exist
        raise ConfigError(f"parameter file {source}: {exc}") from None


def load_seek_config(path: str | Path) -> SeekConfig:
    """Read and validate a YAML parameter file."""
    import yaml

    class _UniqueKeys(yaml.SafeLoader):
        """A YAML loader that refuses a key written twice (the last would silently win)."""

    def _mapping(loader: yaml.SafeLoader, node: yaml.MappingNode) -> dict:
        seen = set()
        for key_node, _ in node.value:
            key = loader.construct_object(key_node)
            if key in seen:
                raise yaml.constructor.ConstructorError(
                    None, None, f"key {key!r} is given twice", key_node.start_mark
                )
            seen.add(key)
        return loader.construct_mapping(node)

    _UniqueKeys.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, _mapping)
    path = Path(path)
    if not path.is_file():
        raise ConfigError(f"parameter file {str(path)!r} does not exist")
    try:
        data = yaml.load(path.read_bytes().decode("utf-8"), Loader=_UniqueKeys)  # noqa: S506
    except UnicodeDecodeError:
        raise ConfigError(f"parameter file {path} is not UTF-8 text") from None
    except (yaml.YAMLError, RecursionError) as exc:
        raise ConfigError(
            f"parameter file {path} is not valid YAML: "
            f"{str(exc).splitlines()[0] if str(exc) else type(exc).__name__}"
        ) from None
    return parse_seek_config(data, str(path))
