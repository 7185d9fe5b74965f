"""The controller node's parameter file (YAML), validated before any ROS 2 call.

Plain data, no rclpy: a typo, a wrong type or an unsupported message type fails at start with a
message naming the key, on any machine. The file may be wrapped the way ``ros2 run --params-file``
files are (``node_name: {ros__parameters: {...}}``, or ``/**``); the wrapper is removed.

The file is a standard ROS 2 parameter file: every key is also the node's ROS 2 parameter of
that (dotted) name (:mod:`sourceseek.ros.params`), so ``--ros-args --params-file FILE`` and
``-p design.adaptation_rate:=0.02`` set the same things. Nested sections and dotted keys are
equivalent (``design: {name: gekf}`` is ``design.name: gekf``). The design's parameters sit
under ``design`` by the names scenario files and the Python API use (``dither_frequency``,
``sample_time``, ...); ``design.scenario`` takes a scenario's parameters and robot as the
starting point, which the file's own keys override.

A field marked ``live`` (``json_schema_extra``) may be changed during a run (``ros2 param
set``); the others are structural (topics, types, the design) and read-only once the node runs.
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
    ValidationInfo,
    field_validator,
    model_validator,
)

from ..designs import REGISTRY, Controller, controller_class
from ..errors import ParameterError, SourceseekError
from ..safety.barrier import SafetyLayer
from ..scenarios.scenario import FenceConfig, FieldConfig, format_validation, load_scenario
from ..strict import StrictModel
from ..world.lidar import MOUNTS as LIDAR_MOUNTS
from ..world.lidar import PRESETS as LIDAR_PRESETS
from ..world.robots import PRESETS, check_setting

# The message types each input and output takes; short forms (std_msgs/Float32) are accepted.
MEASUREMENT_TYPES = (
    "sensor_msgs/msg/Illuminance",
    "std_msgs/msg/Float32",
    "std_msgs/msg/Float64",
    "std_msgs/msg/Int32",
)
POSE_TYPES = ("nav_msgs/msg/Odometry", "geometry_msgs/msg/PoseStamped")
COMMAND_TYPES = ("geometry_msgs/msg/Twist", "geometry_msgs/msg/TwistStamped")
# the live views (sourceseek.ros.views): the node's own markers and path, and ROS 2's
# diagnostics topic
MARKERS_TOPIC, PATH_TOPIC, DIAGNOSTICS_TOPIC = "~/markers", "~/path", "/diagnostics"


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


NODE_NAME_MAX = 255  # rcl refuses a longer node name


def _ros_name(value: str, pattern: re.Pattern, what: str) -> str:
    if what == "node name" and len(value) > NODE_NAME_MAX:
        raise ValueError(f"a ROS 2 node name of {len(value)} characters: at most {NODE_NAME_MAX}")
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


class DesignSection(_Strict):
    """``design``: which design, the scenario to start from, and the design's parameters (every
    other key in the section, by the names scenarios and the Python API use).
    """

    name: str = Field(
        "gekf", description="the design: any wheeled one (`sourceseek designs` lists them)"
    )
    scenario: str | None = Field(
        None, description="a scenario whose parameters and robot are the starting point"
    )
    params: dict[str, Any] = Field(default_factory=dict)

    @model_validator(mode="before")
    @classmethod
    def _gather_params(cls, data: Any) -> Any:
        # ``design: {name: gekf, sample_time: 0.1}``: the keys that are not the section's own
        # are the design's parameters (a ROS 2 parameter ``design.sample_time``)
        if isinstance(data, dict):
            own = {k: v for k, v in data.items() if k in ("name", "scenario")}
            return {**own, "params": {k: v for k, v in data.items() if k not in own}}
        return data

    @field_validator("name")
    @classmethod
    def _known(cls, v: str) -> str:
        if v not in REGISTRY:
            raise ValueError(f"unknown design {v!r}; known: {', '.join(REGISTRY)}")
        if controller_class(v).robot_kind != "unicycle":
            raise ValueError(f"{v} commands a holonomic point, not a wheeled robot's Twist")
        return v


class RobotSection(_Strict):
    """``robot``: the limits every command is clamped to before it is published."""

    preset: Literal["burger", "waffle_pi"] | None = Field(
        "burger", description="TurtleBot3 limits to start from"
    )
    max_linear: float | None = Field(
        None, description="top forward speed, m/s", json_schema_extra={"live": True}
    )
    max_angular: float | None = Field(
        None, description="top turn rate, rad/s", json_schema_extra={"live": True}
    )
    wheel_radius: float | None = Field(None, description="m", json_schema_extra={"live": True})
    wheel_separation: float | None = Field(None, description="m", json_schema_extra={"live": True})
    sensor_offset: float = Field(
        0.0,
        description="sensor ahead of the axle centre, m "
        "(for a known objective evaluated at the pose)",
        json_schema_extra={"live": True},
    )

    @field_validator(
        "max_linear", "max_angular", "wheel_radius", "wheel_separation", "sensor_offset"
    )
    @classmethod
    def _in_range(cls, v: float | None, info: ValidationInfo) -> float | None:
        # the robot's own ranges, as a scenario's [robot] checks them (one declaration)
        if v is not None:
            try:
                check_setting("robot", str(info.field_name), v)
            except ParameterError as exc:
                raise ValueError(f"invalid {exc.name} = {v!r}; allowed: {exc.allowed}") from None
        return v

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

    topic: TopicName = Field("/light", description="the sensor's topic")
    type: MeasurementType = Field(  # type: ignore[valid-type]
        "sensor_msgs/msg/Illuminance", description="its message type"
    )
    reliability: Reliability = Field(
        "best_effort", description="best_effort hears every publisher; reliable only reliable ones"
    )
    scale: float = Field(
        1.0, description="value = scale * reading + offset", json_schema_extra={"live": True}
    )
    offset: float = Field(
        0.0, description="value = scale * reading + offset", json_schema_extra={"live": True}
    )
    objective: FieldConfig | None = Field(
        None, description="a known objective (a scenario's field table) evaluated at the pose"
    )
    delay: float | None = Field(
        None,
        ge=0,
        description="s the sensor's reading is older than its stamp says (a stamped message's "
        "transport delay is measured on top); default: a design that models it estimates it",
    )
    rise_time: float | None = Field(
        None, ge=0, description="s, the sensor's first-order response while the reading rises"
    )
    decay_time: float | None = Field(
        None, ge=0, description="s, the same while it falls (default: rise_time)"
    )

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

    topic: TopicName | None = Field("/odom", description="the pose's topic")
    type: PoseType = Field(  # type: ignore[valid-type]
        "nav_msgs/msg/Odometry", description="its message type"
    )
    reliability: Reliability = Field(
        "best_effort", description="best_effort hears every publisher; reliable only reliable ones"
    )


class CommandSection(_Strict):
    """``command``: the velocity output."""

    topic: TopicName = Field("/cmd_vel", description="the velocity command's topic")
    type: CommandType = Field(  # type: ignore[valid-type]
        "geometry_msgs/msg/Twist", description="its message type"
    )
    frame_id: str = Field("base_link", description="a TwistStamped's frame")


class SafetySection(_Strict):
    """``safety``: the safety layer between the design and the command
    (:mod:`sourceseek.safety.barrier`). On, the node reads the lidar's scans and keeps the
    robot's footprint ``clearance`` beyond every return; a scan older than ``scan_timeout``, or
    none yet, is a zero command until scans return.
    """

    enabled: bool | None = Field(
        None,
        description="on or off (default: design.scenario's, on where it has obstacles and a "
        "lidar; else off)",
    )
    scan_topic: TopicName = Field("/scan", description="the lidar's sensor_msgs/LaserScan")
    scan_frame: str = Field("base_scan", description="the frame the scans must be in")
    lidar: Literal["lds-01", "lds-02"] = Field(
        "lds-01", description="the unit: its minimum range, rate and accuracy"
    )
    mount: tuple[float, float] | None = Field(
        None, description="base_scan's x, y in base_link, m (default: the robot preset's)"
    )
    radius: float | None = Field(
        None, description="the footprint, a disc about the axle, m (default: the preset's)"
    )
    clearance: float | None = Field(
        None,
        description="m kept beyond the footprint (default 0.05, or what the lidar needs)",
        json_schema_extra={"live": True},
    )
    lookahead: float = Field(
        0.03,
        description="m ahead of the axle, the steering barrier's point",
        json_schema_extra={"live": True},
    )
    rate: float = Field(
        0.5,
        description="the share of the distance one sample may close",
        json_schema_extra={"live": True},
    )
    margin: float | None = Field(
        None,
        description="m added for the lidar's noise (default: its short-range accuracy)",
        json_schema_extra={"live": True},
    )
    scan_timeout: float = Field(
        0.2,
        description="s: an older scan stops the robot (Nav2's source_timeout)",
        json_schema_extra={"live": True},
    )

    @model_validator(mode="after")
    def _in_range(self) -> SafetySection:
        try:  # each setting's range, checked whether the layer is on or not
            self.layer()
        except ParameterError as exc:
            raise ValueError(
                f"invalid {exc.name} = {exc.value!r}; allowed: {exc.allowed}"
            ) from None
        return self

    def layer(self) -> SafetyLayer:
        return SafetyLayer(
            self.clearance, self.lookahead, self.rate, self.margin, self.scan_timeout
        )

    def geometry(self, robot: RobotSection) -> tuple[float, tuple[float, float]]:
        """``(footprint radius, mount)``, the preset's where not given."""
        preset = robot.preset or ""
        radius = self.radius if self.radius is not None else PRESETS.get(preset, {}).get("radius")
        if radius is None:
            raise ValueError("safety.radius: give the footprint's radius (no robot preset)")
        mount = self.mount or LIDAR_MOUNTS.get(preset, (0.0, 0.0, 0.0))[:2]
        return float(radius), (float(mount[0]), float(mount[1]))

    def kernel_config(self, robot: RobotSection, sample_time: float) -> Any:
        """The layer's settings for the compiled filter (``SafetyLayer.kernel_config``)."""
        radius, mount = self.geometry(robot)
        unit = LIDAR_PRESETS[self.lidar]
        _, sep, vmax, wmax = robot.limits()
        return self.layer().kernel_config(
            radius=radius,
            mount=mount,
            range_min=float(unit["range_min"]),
            accuracy=float(unit["near_accuracy"]),
            scan_period=1.0 / float(unit["rate"]),
            sample_time=sample_time,
            max_linear=vmax,
            max_angular=wmax,
            half_separation=0.5 * sep,
        )


class SeekConfig(_Strict):
    """Everything the controller node needs (see ``examples/ros/*.yaml``)."""

    node_name: NodeName = "sourceseek_seek"
    design: DesignSection = DesignSection()
    robot: RobotSection = RobotSection()
    measurement: MeasurementSection = MeasurementSection()
    pose: PoseSection = PoseSection()
    command: CommandSection = CommandSection()
    state_topic: TopicName = Field(
        "~/state", description="every step's numbers (Float64MultiArray, labelled)"
    )
    measurement_timeout: float = Field(
        0.5,
        gt=0,
        le=60,
        description="s without a valid reading before the robot is stopped",
        json_schema_extra={"live": True},
    )
    watchdog_timeout: float = Field(
        1.0,
        gt=0,
        le=60,
        description="s of wall time without a tick (the node's clock stood still: under sim "
        "time, a simulator that died) before the robot is stopped",
        json_schema_extra={"live": True},
    )
    tick: Literal["auto", "reading", "timer"] = Field(
        "auto",
        description="what clocks the design: each reading as it arrives (at its stamp), or a "
        "timer at the sample time; auto: readings when they are stamped or arrive at a steady "
        "rate near the sample time, else the timer",
    )
    jitter_tolerance: float = Field(
        0.25,
        gt=0,
        le=1,
        description="readings-driven: an interval between readings that differs from the "
        "sample time by more than this fraction of it is warned about",
        json_schema_extra={"live": True},
    )
    wait_fraction: float = Field(
        0.5,
        ge=0,
        lt=1,
        description="how long after a tick, as a fraction of the sample time, the step "
        "waits for that tick's reading (reading-driven: for a pose with the reading's stamp, "
        "or for a late reading before a dropout is stepped)",
        json_schema_extra={"live": True},
    )
    view_rate: float = Field(
        2.0,
        ge=0,
        le=50,
        description="Hz of wall time at which the markers (~/markers) and the path (~/path) "
        "are published; 0: none. Diagnostics go to /diagnostics once a second",
    )
    use_sim_time: bool = False
    start_enabled: bool = Field(True, description="seek from the start (else wait for ~/enable)")
    qos_depth: int = Field(10, ge=1, le=10000, description="history depth of every topic")
    fence: FenceConfig | None = Field(
        None,
        description="a workspace fence (box or polygon, in the pose topic's frame): a command "
        "that would leave it within a sample is turned back inside or stopped",
        json_schema_extra={"live": True},
    )
    safety: SafetySection = SafetySection()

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
        if self.safety_on:
            if self.pose.topic is None:
                raise ValueError(
                    "safety needs a pose topic (pose.topic): it places the scan's returns "
                    "with the odometry"
                )
            try:
                self.safety.kernel_config(self.robot, self.sample_time)
            except ParameterError as exc:
                raise ValueError(str(exc)) from None
        if self.measurement_timeout < self.sample_time:
            raise ValueError(
                f"measurement_timeout = {self.measurement_timeout:g} s is shorter than one "
                f"sample ({self.sample_time:g} s): every sample would time out; give at least "
                "the sample time"
            )
        return self

    def _scenario_values(self) -> tuple[dict[str, Any], dict[str, Any]]:
        if self.design.scenario is None:
            return {}, {}
        sc = load_scenario(self.design.scenario)
        return sc.controllers.get(self.design.name, {}), sc.robot.model_dump()

    def make_controller(self) -> Controller:
        """The design with the file's parameters, over the scenario's (if one is named), over
        what the robot section supplies to a design that takes the robot's limits.
        """
        base, _ = self._scenario_values()
        cls = controller_class(self.design.name)
        try:
            m = self.measurement
            rise = m.rise_time or 0.0
            sensor = cls.sensor_defaults(
                m.delay, (rise, rise if m.decay_time is None else m.decay_time)
            )
            return cls(
                **{
                    **cls.robot_defaults(self.robot.as_robot()),
                    **sensor,
                    **base,
                    **self.design.params,
                }
            )
        except ParameterError as exc:
            raise ValueError(f"design: {exc}") from None

    @property
    def sample_time(self) -> float:
        return self.make_controller().sample_time

    @property
    def safety_on(self) -> bool:
        """The safety layer is on: ``safety.enabled``, else the scenario's (on where it has
        obstacles and a lidar), else off.
        """
        if self.safety.enabled is not None:
            return self.safety.enabled
        if self.design.scenario is None:
            return False
        return load_scenario(self.design.scenario).built_safety() is not None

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


def nest(data: dict[str, Any], source: str = "<data>") -> dict[str, Any]:
    """Dotted keys as nested sections (``{"design.name": "gekf"}`` -> ``{"design": {"name":
    "gekf"}}``), as ROS 2 reads a parameter file; a key given both ways fails, naming it.
    """
    out: dict[str, Any] = {}
    for key, value in data.items():
        value = nest(value, source) if isinstance(value, dict) else value
        *path, last = key.split(".")
        node = out
        for i, part in enumerate(path):
            node = node.setdefault(part, {})
            if not isinstance(node, dict):
                raise ConfigError(
                    f"parameter file {source}: {'.'.join(path[: i + 1])!r} is a value and "
                    f"also a section (in {key!r})"
                )
        _merge(node, last, value, key, source)
    return out


def _merge(node: dict[str, Any], name: str, value: Any, key: str, source: str) -> None:
    if name not in node:
        node[name] = value
    elif isinstance(node[name], dict) and isinstance(value, dict):
        for k, v in value.items():
            _merge(node[name], k, v, f"{key}.{k}", source)
    else:
        raise ConfigError(f"parameter file {source}: key {key!r} is given twice")


def parse_seek_config(data: Any, source: str = "<data>", title: str | None = None) -> SeekConfig:
    """Validate a parameter set given as a dict (e.g. parsed YAML); ``title`` heads the list of
    problems (default: the file's name).
    """
    data = _unwrap_ros_parameters(data)
    if not isinstance(data, dict):
        raise ConfigError(
            f"parameter file {source}: expected a mapping of keys, got {type(data).__name__}"
        )
    bad = _non_text_key(data)
    if bad is not None:
        raise ConfigError(f"parameter file {source}: key {bad!r} is not text (keys are names)")
    data = nest(data, source)
    try:
        return SeekConfig(**data)
    except ValidationError as exc:
        raise ConfigError(
            format_validation(
                exc,
                title or f"parameter file {source} is invalid:",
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
