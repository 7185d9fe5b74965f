"""Scenarios as data: a TOML file names the field, the robot, the controllers and their
parameters, the noise, the duration, the clock and the metric radius, with the same names as the
code. Files are validated on load: an unknown key or a wrong type fails naming the key.

Built-in scenarios ship as TOML files in ``sourceseek/scenarios/``; anywhere a scenario is asked
for, a built-in name or a path to a file will do.
"""

from __future__ import annotations

import math
import tomllib
from importlib import resources
from pathlib import Path
from typing import Annotated, Any, Literal

import numpy as np
import tomli_w
from pydantic import (
    ConfigDict,
    Field,
    PrivateAttr,
    ValidationError,
    field_validator,
    model_validator,
)

from ..designs import REGISTRY, Controller, controller_class
from ..errors import ParameterError, ScenarioError, UnknownNameError
from ..output import name_problem
from ..safety.barrier import G_KEEP, SafetyLayer
from ..sim.metrics import DEFAULT_RADIUS
from ..sim.results import RunResult
from ..strict import StrictModel
from ..world import obstacles
from ..world.fence import Fence
from ..world.fields import Field as ScalarField
from ..world.fields import (
    GaussianField,
    LightField,
    MapField,
    MovingSource,
    QuadraticField,
    ScaledField,
    ShadowedField,
    SumField,
)
from ..world.lidar import MOUNTS, Lidar
from ..world.maps import map_obstacles
from ..world.obstacles import Obstacle, Obstacles
from ..world.paths import shortest_path_length
from ..world.robots import DifferentialDrive, Unicycle
from ..world.sensors import MeasurementNoise, SensorModel
from . import furniture, variation


class _Strict(StrictModel):
    """Every table of a scenario (see :class:`sourceseek.strict.StrictModel`)."""


class MovingConfig(_Strict):
    """``[field.moving]``: the source follows a schedule (see :class:`MovingSource`)."""

    mode: Literal["jump", "linear"] = "jump"
    times: list[float]
    positions: list[tuple[float, float]]


class _FieldConfig(_Strict):
    """Keys every ``[field]`` table may have besides its own: scale and offset (normalised
    intensity) and a schedule that moves the source.
    """

    scale: float = 1.0
    offset: float = 0.0
    moving: MovingConfig | None = None

    def build(self) -> ScalarField:
        f = self.primitive()
        if self.scale != 1.0 or self.offset != 0.0:
            f = ScaledField(f, self.scale, self.offset)
        if self.moving is not None:
            f = MovingSource(f, self.moving.times, self.moving.positions, self.moving.mode)
        return f

    def primitive(self) -> ScalarField:  # pragma: no cover - abstract
        raise NotImplementedError


class QuadraticFieldConfig(_FieldConfig):
    """``type = "quadratic"``: see :class:`sourceseek.world.fields.QuadraticField`."""

    type: Literal["quadratic"] = "quadratic"
    peak: float = 10.0
    center: tuple[float, float] = (1.0, 1.0)
    curvature: tuple[float, float] | tuple[tuple[float, float], tuple[float, float]] = (1.0, 3.0)

    def primitive(self) -> ScalarField:
        return QuadraticField(self.peak, self.center, self.curvature)


class GaussianFieldConfig(_FieldConfig):
    """``type = "gaussian"``: see :class:`sourceseek.world.fields.GaussianField`."""

    type: Literal["gaussian"]
    peak: float = 1.0
    center: tuple[float, float] = (0.0, 0.0)
    sigma: float | tuple[float, float] = 0.5

    def primitive(self) -> ScalarField:
        return GaussianField(self.peak, self.center, self.sigma)


class LightFieldConfig(_FieldConfig):
    """``type = "light"``: see :class:`sourceseek.world.fields.LightField`."""

    type: Literal["light"]
    intensity: float = 1.0
    center: tuple[float, float] = (0.0, 0.0)
    height: float = 0.5
    ambient: float = 0.0

    def primitive(self) -> ScalarField:
        return LightField(self.intensity, self.center, self.height, self.ambient)


class MapFieldConfig(_FieldConfig):
    """``type = "map"``: a measured grid in a ``.csv`` or ``.npy`` file (path relative to the
    scenario file).
    """

    type: Literal["map"]
    path: str
    origin: tuple[float, float] = (0.0, 0.0)
    spacing: float | tuple[float, float] = 0.1

    def primitive(self) -> ScalarField:
        return MapField.from_file(self.path, self.origin, self.spacing)


class SumFieldConfig(_FieldConfig):
    """``type = "sum"`` with ``components = [{type = ...}, ...]``."""

    type: Literal["sum"]
    components: list[FieldConfig] = Field(min_length=1)

    def primitive(self) -> ScalarField:
        return SumField([c.build() for c in self.components])


FieldConfig = Annotated[
    QuadraticFieldConfig | GaussianFieldConfig | LightFieldConfig | MapFieldConfig | SumFieldConfig,
    Field(discriminator="type"),
]
SumFieldConfig.model_rebuild()


class UnicycleConfig(_Strict):
    """``[robot]`` with ``type = "unicycle"``: an ideal unicycle."""

    type: Literal["unicycle"] = "unicycle"
    start: tuple[float, float] = (0.0, 0.0)
    heading: float = 0.0
    sensor_offset: float = Field(0.0, description="sensor ahead of the axle centre, m")
    rated_speed: float | None = Field(
        None,
        gt=0,
        description="top speed for the straight-line "
        "bound and for designs that take the robot's limits, m/s "
        "(not enforced: the unicycle is ideal)",
    )
    radius: float = Field(0.0, description="footprint about the axle's centre, m (0: a point)")

    def build(self) -> Unicycle:
        return Unicycle(
            self.start, self.heading, self.sensor_offset, self.rated_speed, radius=self.radius
        )


class DifferentialConfig(_Strict):
    """``[robot]`` with ``type = "differential"``: see :class:`DifferentialDrive`."""

    type: Literal["differential"]
    start: tuple[float, float] = (0.0, 0.0)
    heading: float = 0.0
    sensor_offset: float = 0.0
    preset: Literal["burger", "waffle_pi"] | None = "burger"
    wheel_radius: float | None = None
    wheel_separation: float | None = None
    max_linear: float | None = None
    max_angular: float | None = None
    quantisation: float = 0.01
    actuator_lag: float = 0.0
    heading_noise: float = 0.0
    odometry_drift: float = 0.0
    radius: float | None = Field(
        None, description="footprint about the axle's centre, m (default: the preset's)"
    )

    def build(self) -> DifferentialDrive:
        return DifferentialDrive(**self.model_dump(exclude={"type"}))


RobotConfig = Annotated[UnicycleConfig | DifferentialConfig, Field(discriminator="type")]


class NoiseConfig(_Strict):
    """``[noise]``: additive Gaussian measurement noise and dropouts."""

    std: float = Field(0.0, ge=0)
    dropout_probability: float = Field(0.0, ge=0, lt=1)

    def build(self) -> MeasurementNoise:
        return MeasurementNoise(self.std, self.dropout_probability)


class SensorConfig(_Strict):
    """``[sensor]``: see :class:`sourceseek.world.sensors.SensorModel` (all optional)."""

    quantisation: float = 0.0
    range: tuple[float, float] | None = None
    delay: int = 0
    sample_time: float | None = None
    position_noise: float = 0.0
    time_constant: float = Field(0.0, description="s: a first-order response (0: at once)")
    rise_time_constant: float | None = Field(
        None, description="s: the response while the reading rises (with decay_time_constant)"
    )
    decay_time_constant: float | None = Field(
        None, description="s: the response while it falls (needs rise_time_constant)"
    )

    def build(self) -> SensorModel:
        lo, hi = self.range if self.range is not None else (-math.inf, math.inf)
        return SensorModel(
            self.quantisation,
            (lo, hi),
            self.delay,
            self.sample_time,
            self.position_noise,
            self.time_constant,
            self.rise_time_constant,
            self.decay_time_constant,
        )


class LidarConfig(_Strict):
    """``[lidar]``: a 2-D lidar on the robot (see :class:`sourceseek.world.lidar.Lidar`); every
    setting but the preset defaults to the preset's, and the mount to the robot preset's.
    """

    preset: Literal["lds-01", "lds-02"] = "lds-01"
    mount: tuple[float, float, float] | None = Field(
        None, description="base_scan's x, y, z in base_link, m (default: the robot preset's)"
    )
    rate: float | None = Field(None, description="scans a second, Hz")
    beams: int | None = Field(None, description="beams a turn")
    range_min: float | None = Field(None, description="nearest return the unit sees, m")
    range_max: float | None = Field(None, description="farthest return the unit sees, m")
    noise_std: float | None = Field(
        None, description="one range standard deviation, m (default: the datasheet's accuracy)"
    )
    no_return: Literal["zero", "nan", "inf"] | None = Field(
        None, description="what a beam with no return reads (default: the driver's)"
    )
    speed_jitter: float = Field(0.01, description="LDS-02 motor speed, relative std")
    log_every: int = Field(1, description="keep every n-th scan in a run's result")

    def build(self, robot: Unicycle | None = None) -> Lidar:
        mount = self.mount
        if mount is None:
            preset = getattr(robot, "preset", None)
            mount = MOUNTS.get(preset or "", (0.0, 0.0, MOUNTS["burger"][2]))
        rest = self.model_dump(exclude={"preset", "mount"})
        return Lidar(self.preset, mount=tuple(mount), **rest)  # type: ignore[arg-type]


class SafetyConfig(_Strict):
    """``[safety]``: the safety layer between the design and the driver (see
    :mod:`sourceseek.safety.barrier`): it keeps the footprint ``clearance`` beyond every return
    of the lidar's scan. On by default where the world has obstacles and the robot a lidar,
    off elsewhere (the paper's scenarios are unchanged).
    """

    enabled: bool | None = Field(
        None, description="on or off (default: on where there are obstacles and a lidar)"
    )
    clearance: float | None = Field(
        None, description="m kept beyond the footprint (default 0.05, or what the lidar needs)"
    )
    lookahead: float = Field(0.03, description="m ahead of the axle, the steering barrier's point")
    rate: float = Field(0.5, description="the share of the distance one sample may close")
    margin: float | None = Field(
        None, description="m added for the lidar's noise (default: its short-range accuracy)"
    )
    scan_timeout: float = Field(0.2, description="s: an older scan stops the robot")

    def build(self) -> SafetyLayer:
        return SafetyLayer(
            self.clearance, self.lookahead, self.rate, self.margin, self.scan_timeout
        )


class ScatterConfig(_Strict):
    """``[scatter]``: furniture placed at random for each seed (see
    :mod:`sourceseek.scenarios.furniture`); ``[vary]`` can vary any of its keys, such as
    ``"scatter.count"``.
    """

    count: int = Field(ge=0, le=100, description="pieces of furniture")
    kinds: list[Literal["box", "circle"]] = Field(["box", "circle"], min_length=1)
    area: tuple[float, float, float, float] = Field(
        description="xmin, ymin, xmax, ymax of their centres, m"
    )
    size: tuple[float, float] = Field(
        (0.1, 0.4), description="smallest and largest circle diameter or box side, m"
    )
    height: float | None = Field(None, gt=0, description="m (default: floor to ceiling)")
    keep_clear: float = Field(
        0.15, ge=0, le=10, description="m kept free beyond the footprint at the start and source"
    )

    @model_validator(mode="after")
    def _valid(self) -> ScatterConfig:
        xmin, ymin, xmax, ymax = self.area
        if not all(math.isfinite(v) and abs(v) <= 1e4 for v in self.area):
            raise ValueError(f"area {list(self.area)} must be finite, within 1e4 m")
        if not (xmin < xmax and ymin < ymax):
            raise ValueError(f"area {list(self.area)} must be [xmin, ymin, xmax, ymax], min < max")
        lo, hi = self.size
        if not (math.isfinite(hi) and 0 < lo <= hi <= 100):
            raise ValueError(f"size {list(self.size)} must be 0 < smallest <= largest <= 100 m")
        return self


class FenceConfig(_Strict):
    """``[fence]``: a workspace fence (see :class:`sourceseek.world.fence.Fence`): ``box = [xmin,
    ymin, xmax, ymax]`` or ``polygon = [[x, y], ...]`` (3 to 16 vertices), m.
    """

    box: tuple[float, float, float, float] | None = None
    polygon: list[tuple[float, float]] | None = None
    action: Literal["turn", "stop"] = Field(
        "turn", description="a command that would leave: turned back inside, or stopped"
    )
    turn_rate: float = Field(1.0, gt=0, description="turn rate back inside, rad/s")

    @model_validator(mode="after")
    def _valid(self) -> FenceConfig:
        try:
            self.build()
        except ParameterError as exc:
            raise ValueError(str(exc)) from None
        return self

    def build(self) -> Fence:
        return Fence(self.polygon, box=self.box, action=self.action, turn_rate=self.turn_rate)


def _first_error(exc: ValidationError) -> str:
    err = exc.errors()[0]
    where = _key(err["loc"])
    return f"{where}: {err['msg']}" if where else err["msg"]


def _draw_problem(base: dict[str, Any], values: dict[str, Any]) -> str | None:
    """Why the fixed scenario ``base`` with ``values`` drawn is invalid, or None."""
    drawn = " with ".join(f"vary.{k} = {v!r}" for k, v in values.items())
    try:
        Scenario(**variation.apply(base, values))
    except KeyError as exc:
        return f"vary.{next(iter(values))}: no such setting ({exc.args[0]})"
    except ValidationError as exc:
        hint = ""
        if exc.errors()[0]["type"] == "int_from_float":
            hint = " (a range draws real numbers: give an integer key {choices = [...]})"
        return f"{drawn} gives an invalid scenario: {_first_error(exc)}{hint}"
    return None


class _ObstacleConfig(_Strict):
    height: float | None = Field(
        None,
        gt=0,
        description="m, for shadows (a lamp above it lights what is beyond); "
        "default: floor to ceiling",
    )

    def _height(self) -> float:
        return math.inf if self.height is None else self.height


class BoxObstacle(_ObstacleConfig):
    """``type = "box"``: a rectangle (a box, a cabinet, a table top that reaches the floor)."""

    type: Literal["box"]
    center: tuple[float, float]
    size: tuple[float, float] = Field(description="length along yaw and width, m")
    yaw: float = Field(0.0, description="rad, counter-clockwise from the x axis")

    def build(self) -> Obstacle:
        return obstacles.box(self.center, self.size, self.yaw, self._height())


class CircleObstacle(_ObstacleConfig):
    """``type = "circle"``: a disc (a table leg, a bin, a person standing)."""

    type: Literal["circle"]
    center: tuple[float, float]
    radius: float

    def build(self) -> Obstacle:
        return obstacles.circle(self.center, self.radius, self._height())


class PolygonObstacle(_ObstacleConfig):
    """``type = "polygon"``: any simple polygon, 3 to 256 vertices."""

    type: Literal["polygon"]
    points: list[tuple[float, float]]

    def build(self) -> Obstacle:
        return obstacles.polygon(self.points, self._height())


class WallObstacle(_ObstacleConfig):
    """``type = "wall"``: a straight wall along its centre line from ``from`` to ``to``."""

    model_config = ConfigDict(serialize_by_alias=True)
    type: Literal["wall"]
    start: tuple[float, float] = Field(alias="from")
    end: tuple[float, float] = Field(alias="to")
    thickness: float = Field(0.05, description="m")

    def build(self) -> Obstacle:
        return obstacles.wall(self.start, self.end, self.thickness, self._height())


class OccupancyMapConfig(_Strict):
    """``[map]``: an occupancy map as map_server saves it (a YAML naming its image; the path
    relative to the scenario file); its occupied cells are obstacles, floor to ceiling.
    """

    path: str = Field(description="the map's YAML (image, resolution, origin, thresholds)")
    unknown: Literal["occupied", "free"] = Field(
        "occupied", description="what cells neither free nor occupied are"
    )

    def build(self) -> list[Obstacle]:
        return map_obstacles(self.path, self.unknown)


ObstacleConfig = Annotated[
    BoxObstacle | CircleObstacle | PolygonObstacle | WallObstacle, Field(discriminator="type")
]


MAX_WORLD_DRAWS = 100  # a family's draws for one seed before it is given up


class Scenario(_Strict):
    """A complete, runnable scenario."""

    name: str = Field(
        description="also the stem of every file written for "
        "it: letters, digits, '.', '_', '-' (no path separators, no '..')"
    )
    description: str = ""
    duration: float = Field(gt=0, description="run length, s")
    clock: Literal["continuous", "sampled"] = "continuous"
    plant_step: float = Field(1e-3, ge=1e-6, le=1e-2, description="largest plant step, s")
    metric_radius: float = Field(DEFAULT_RADIUS, gt=0, description="radius of 'at the source', m")
    seed: int = Field(0, ge=0, lt=2**63, description="the noise seed (and a family's draw)")
    field: FieldConfig
    robot: RobotConfig
    noise: NoiseConfig = NoiseConfig()
    sensor: SensorConfig = SensorConfig()
    fence: FenceConfig | None = Field(
        None, description="a workspace fence the robot must not leave (sampled clock)"
    )
    lidar: LidarConfig | None = Field(
        None, description="a 2-D lidar on the robot, cast against the obstacles (sampled clock)"
    )
    safety: SafetyConfig = SafetyConfig()
    map: OccupancyMapConfig | None = Field(
        None, description="an occupancy map (map_server YAML) whose walls are obstacles"
    )
    scatter: ScatterConfig | None = Field(
        None, description="furniture placed at random per seed (sampled clock)"
    )
    obstacles: list[ObstacleConfig] = Field(
        default_factory=list,
        description="walls and furniture ([[obstacles]] tables): the robot, a disc of its "
        "radius, never moves into one (sampled clock)",
        max_length=1000,
    )
    controllers: dict[str, dict[str, Any]] = Field(min_length=1)
    vary: dict[str, Any] = Field(
        default_factory=dict,
        description="what a family draws per seed (see sourceseek.scenarios.variation)",
    )
    _built: dict[str, Any] = PrivateAttr(default_factory=dict)  # the field, built once

    def built_field(self) -> ScalarField:
        """The field, built once per scenario (a map is read from its file once, not per run),
        casting the obstacles' shadows.
        """
        if "field" not in self._built:
            field = self.field.build()
            walls = self.built_obstacles()
            self._built["field"] = ShadowedField(field, walls) if len(walls) else field
        return self._built["field"]

    def built_obstacles(self) -> Obstacles:
        """The scenario's obstacles (built once)."""
        if "obstacles" not in self._built:
            self._built["obstacles"] = self._obstacles()
        return self._built["obstacles"]

    def _obstacles(self) -> Obstacles:
        items: list[Obstacle] = []
        if self.map is not None:
            try:
                items += self.map.build()
            except ParameterError as exc:
                raise ValueError(str(exc)) from None
        for i, o in enumerate(self.obstacles):
            try:
                items.append(o.build())
            except ParameterError as exc:
                raise ValueError(f"obstacles.{i}: {exc}") from None
        return Obstacles(items)

    def built_safety(self) -> SafetyLayer | None:
        """The safety layer the runs have (None: off): ``[safety]``'s, on by default where there
        are obstacles and a lidar.
        """
        on = self.safety.enabled
        if on is None:
            on = self.lidar is not None and (
                bool(self.obstacles) or self.map is not None or self.scatter is not None
            )
        return self.safety.build() if on else None

    def source_at_start(self) -> Any:
        """The source's position at time 0 (found once: for a sum it is a numerical search)."""
        if "source" not in self._built:
            self._built["source"] = self.built_field().source_position(0.0)
        return self._built["source"]

    @field_validator("name")
    @classmethod
    def _safe_name(cls, v: str) -> str:
        problem = name_problem(v)
        if problem:
            raise ValueError(problem)
        return v

    @field_validator("controllers")
    @classmethod
    def _known_and_valid(cls, value: dict[str, dict[str, Any]]) -> dict[str, dict[str, Any]]:
        resolved = {}
        for name, params in value.items():
            if name not in REGISTRY:
                raise ValueError(f"unknown controller {name!r}; known: {', '.join(REGISTRY)}")
            try:
                model = controller_class(name).Params.build(f"controllers.{name}", **params)
            except ParameterError as exc:
                raise ValueError(str(exc)) from None
            resolved[name] = model.model_dump(exclude_none=True)
        return resolved

    @model_validator(mode="after")
    def _parts_build(self) -> Scenario:
        # build every part once, so a bad map file, schedule, robot or sensor fails at load
        for name in ("field", "robot", "sensor"):
            try:
                part = getattr(self, name).build()
            except ParameterError as exc:
                raise ValueError(f"{name}: {exc}") from None
            if name == "field" and not part.varies():
                raise ValueError(
                    "field: every value is the same (a constant map?): there is no source to seek"
                )
        if self.lidar is not None:
            try:
                self.lidar.build(self.robot.build())
            except ParameterError as exc:
                raise ValueError(f"lidar: {exc}") from None
            if self.clock == "continuous":
                raise ValueError('a lidar needs clock = "sampled" (it is read between samples)')
        walls = self._obstacles()  # (not cached here: a cache would make equal scenarios differ)
        self._check_safety(walls)
        if len(walls):
            robot = self.robot.build()
            gap = walls.clearance(*robot.start)
            if gap < robot.radius:
                raise ValueError(
                    f"robot.start {[float(v) for v in robot.start]} is {gap:.3g} m from an "
                    "obstacle: give a "
                    f"start clear of every obstacle by the robot's radius ({robot.radius:.3g} m)"
                )
            if self.clock == "continuous":
                raise ValueError(
                    'obstacles need clock = "sampled" (they stop the robot between samples)'
                )
        self._check_vary()
        return self

    def safety_keep(self) -> float:
        """How far beyond the footprint the safety layer keeps the robot (its clearance plus the
        lidar's margin, m; 0 with the layer off). A bad setting is a ``ValueError``.
        """
        layer = self.built_safety()
        if layer is None:
            return 0.0
        if self.lidar is None:
            raise ValueError("safety: the layer reads the lidar's scans: add a [lidar]")
        robot = self.robot.build()
        try:
            cfg = layer.config_for(robot, self.lidar.build(robot), 0.1)
        except ParameterError as exc:
            raise ValueError(str(exc)) from None
        return float(cfg[G_KEEP]) - robot.radius

    def _check_safety(self, walls: Obstacles) -> None:
        """The safety layer holds for this robot and lidar, and the start leaves it room."""
        keep = self.safety_keep()
        if keep > 0.0 and len(walls):
            robot = self.robot.build()
            gap = walls.clearance(*robot.start) - robot.radius
            if gap < keep:
                raise ValueError(
                    f"safety.clearance: the start is {gap:.3g} m from the nearest obstacle, "
                    f"closer than the {keep:.3g} m the safety layer keeps (its clearance "
                    "plus the lidar's margin), so the robot could only back away: give a smaller "
                    "clearance or a start farther from the obstacles"
                )

    def _check_vary(self) -> None:
        """Every ``[vary]`` entry is a valid range whose both ends give a valid scenario."""
        if not self.vary:
            return
        for key, spec in self.vary.items():
            try:
                variation.describe(key, spec)
            except ValueError as exc:
                raise ValueError(f"vary.{key}: {exc}") from None
        if "start_bearing" in self.vary and "start_distance" not in self.vary:
            raise ValueError("vary.start_bearing: needs vary.start_distance")
        if "start_distance" in self.vary:
            d = variation.describe("start_distance", self.vary["start_distance"])
            for value in d[1] if d[0] == "choices" else d[1:2]:
                if not (variation.is_number(value) and value > 0):
                    raise ValueError(f"vary.start_distance: {value!r} must be > 0 m")
        base = self._fixed_data()
        for values in variation.trial_draws(self.vary):
            problem = _draw_problem(base, values)
            if problem:
                raise ValueError(problem)

    def _fixed_data(self) -> dict[str, Any]:
        data = self.model_dump(mode="json", exclude_none=True)
        data.pop("vary")
        return data

    def __eq__(self, other: object) -> bool:
        # what the scenario says (and how its world was drawn), not what it has cached
        return (
            isinstance(other, Scenario)
            and self.model_dump() == other.model_dump()
            and self.redraws == other.redraws
        )

    __hash__ = None  # type: ignore[assignment]  # (mutable, as every pydantic model)

    @property
    def family(self) -> bool:
        """Whether the scenario draws a world per seed (``[vary]``, ``[scatter]``)."""
        return bool(self.vary) or self.scatter is not None

    @property
    def redraws(self) -> int:
        """How many draws of this world (a family's, for its seed) were made again because they
        put the start or the source in an obstacle, or left no path between them.
        """
        return int(self._built.get("redraws", 0))

    def world(self, seed: int) -> Scenario:
        """The scenario for run ``seed``: itself, or for a family the world drawn for the seed
        (its ``[vary]`` values set, the start placed relative to the drawn source, its
        ``[scatter]`` furniture placed). Among obstacles, a draw that puts the start or the
        source within the robot's radius (plus ``scatter.keep_clear``) of one, or leaves no
        collision-free path between them, is drawn again (``redraws`` counts them).
        """
        if not self.family:
            return self
        redraws = 0
        for attempt in range(MAX_WORLD_DRAWS):
            values = variation.draw_values(self.vary, seed, attempt)
            data = variation.apply(self._fixed_data(), values)
            scatter = data.pop("scatter", None)  # (placed here: the world has the pieces)
            try:
                world = Scenario(**data)
                src = world.source_at_start()
                source = (float(src[0]), float(src[1]))
                drawn_start = variation.start_from_source(np.asarray(source), values)
                start = (
                    (float(world.robot.start[0]), float(world.robot.start[1]))
                    if drawn_start is None
                    else drawn_start
                )
                radius = world.robot.build().radius
                walls = world.built_obstacles()
                keep = float(scatter["keep_clear"]) if scatter is not None else 0.0
                keep = max(keep, world.safety_keep())
                if len(walls) and min(walls.clearance(*start), walls.clearance(*source)) < (
                    radius + keep
                ):
                    redraws += 1
                    continue
                if scatter is not None:
                    placed, n = furniture.place(
                        ScatterConfig(**scatter).model_dump(exclude_none=True),
                        seed,
                        attempt,
                        radius,
                        start,
                        source,
                    )
                    redraws += n
                    data["obstacles"] = [*data.get("obstacles", []), *placed]
                data["robot"]["start"] = list(start)
                world = Scenario(**data)
            except ValidationError as exc:
                drawn = ", ".join(f"vary.{k} = {v!r}" for k, v in sorted(values.items()))
                raise ScenarioError(
                    f"scenario {self.name!r}, seed {seed}: the draw {drawn} gives an invalid "
                    f"scenario: {_first_error(exc)}; narrow the [vary] ranges so they cannot "
                    "clash"
                ) from None
            if len(world.built_obstacles()) and world.time_bound() == math.inf:
                redraws += 1  # the source walled off from the start
                continue
            world._built["redraws"] = redraws
            return world
        raise ScenarioError(
            f"scenario {self.name!r}, seed {seed}: no world in {MAX_WORLD_DRAWS} draws keeps "
            "the start and the source clear of the obstacles and joined by a path; widen the "
            "free floor or narrow the [vary] ranges"
        )

    def start_distance(self) -> float:
        """Distance from the start to the source at time 0 (m)."""
        src = self.source_at_start()
        return float(math.hypot(self.robot.start[0] - src[0], self.robot.start[1] - src[1]))

    def time_bound(self) -> float | None:
        """No run can reach sooner (s): the shortest collision-free path from the start to the
        source at time 0 (the straight line in a world without obstacles; see
        :mod:`sourceseek.world.paths`) over the robot's top speed; None for a robot without a
        top speed, inf when the source cannot be reached.
        """
        walls = self.built_obstacles()
        if not len(walls):
            return self.straight_line_bound()
        robot = self.robot.build()
        if robot.top_speed is None:
            return None
        if "path" not in self._built:
            src = self.source_at_start()
            self._built["path"] = shortest_path_length(
                walls, robot.radius, tuple(robot.start), (float(src[0]), float(src[1])), 0.03
            )
        return self._built["path"] / robot.top_speed

    def straight_line_bound(self) -> float | None:
        """The start distance over the robot's top speed (s): no run can reach sooner; None
        for a robot without a top speed.
        """
        top = self.robot.build().top_speed
        return None if top is None else self.start_distance() / top

    def simulate(
        self,
        controller: Controller,
        *,
        seed: int | None = None,
        duration: float | None = None,
        noise: MeasurementNoise | None = None,
        log_every: int = 1,
        controller_signals: bool = True,
    ) -> RunResult:
        """One run of ``controller`` in this scenario:
        :func:`sourceseek.scenarios.running.simulate_scenario` (the running lives there; this module
        is the format).
        """
        from .running import simulate_scenario

        return simulate_scenario(
            self,
            controller,
            seed=seed,
            duration=duration,
            noise=noise,
            log_every=log_every,
            controller_signals=controller_signals,
        )

    def controller_params(self, name: str, **overrides: Any) -> dict[str, Any]:
        """The parameters of controller ``name`` here: what the robot supplies (its limits, for
        a design that takes them), then this scenario's section, then ``overrides``.
        """
        cls = controller_class(name)
        given = {**self.controllers.get(name, {}), **overrides}
        dt = given.get("sample_time", cls.Params.model_fields["sample_time"].default)
        if not isinstance(dt, int | float) or isinstance(dt, bool):  # the design will say why
            dt = cls.Params.model_fields["sample_time"].default
        sensor = self.sensor.build()
        return {
            **cls.robot_defaults(self.robot.build()),
            **cls.sensor_defaults(sensor.delay_time(float(dt)), sensor.response),
            **given,
        }

    def make_controller(self, name: str, **overrides: Any) -> Controller:
        """The controller ``name`` with this scenario's parameters (or its defaults)."""
        return controller_class(name)(**self.controller_params(name, **overrides))

    def to_toml(self) -> str:
        """The resolved scenario (every parameter explicit) as TOML that loads back as is."""
        data = self.model_dump(mode="json", exclude_none=True)
        if not data["vary"]:
            data.pop("vary")
        return tomli_w.dumps(data)


def builtin_names() -> list[str]:
    """Names of the scenarios shipped with sourceseek."""
    folder = resources.files("sourceseek") / "scenarios"
    return sorted(p.name[:-5] for p in folder.iterdir() if p.name.endswith(".toml"))


_UNION_TAGS = {"unicycle", "differential", "quadratic", "gaussian", "light", "map", "sum"}


def _key(loc: tuple) -> str:
    """A validation error's location as the key a user wrote: without the union tags pydantic
    inserts (``robot.unicycle.start`` is ``robot.start`` in the file).
    """
    parts = [
        str(x)
        for i, x in enumerate(loc)
        if not (
            x in _UNION_TAGS
            and i > 0
            and (loc[i - 1] in ("robot", "field", "objective") or isinstance(loc[i - 1], int))
        )
    ]
    return ".".join(parts)


def format_validation(exc: ValidationError, title: str, spelling_hint: str) -> str:
    """A pydantic error as one line per problem, each naming the key as the user wrote it
    (also used for the ROS 2 node's parameter file).
    """
    lines = [title]
    for err in exc.errors():
        key = _key(err["loc"])
        if err["type"] == "extra_forbidden":
            lines.append(f"  unknown key {key!r} ({spelling_hint})")
        elif err["type"] == "missing":
            lines.append(f"  missing key {key!r}")
        else:
            msg = err["msg"].removeprefix("Value error, ")
            if not key or isinstance(err.get("input"), dict):  # a table's own check
                lines.append(f"  {key + ': ' if key else ''}{msg}")
                continue
            got = repr(err.get("input"))
            got = got if len(got) <= 60 else got[:57] + "..."
            lines.append(f"  {key}: {msg} (got {got})")
    return "\n".join(lines)


def parse_scenario(data: dict[str, Any], source: str = "<data>") -> Scenario:
    """Validate a scenario given as a dict (e.g. parsed TOML)."""
    try:
        return Scenario(**data)
    except ValidationError as exc:
        raise ScenarioError(
            format_validation(
                exc,
                f"scenario {source} is invalid:",
                "check its spelling against `sourceseek show paper-sim`",
            )
        ) from None


# checked before a file is parsed: the parser's time and memory grow with both
MAX_TOML_BYTES = 4 * 2**20
MAX_KEY_PARTS = 32


def _key_parts(line: str) -> int:
    """How many dotted parts the key on ``line`` has, at most (quoted dots count too: an upper
    bound is enough to refuse a key tens of thousands of parts long before parsing it).
    """
    head = line.split("=", 1)[0] if "=" in line else line
    return head.count(".") + 1 if head.strip() else 0


def read_toml(
    name_or_path: str | Path, what: str, folder: str, builtin: list[str]
) -> tuple[dict[str, Any], str, Path]:
    """A built-in ``what`` (a TOML file in the package's ``folder``) by name, or a file by
    path: ``(data, source name for messages, path)``.
    """
    path = Path(name_or_path)
    # a built-in name wins over a folder of the same name (``--out paper-sim``), not a file
    builtin_name = str(name_or_path) in builtin and not path.is_file()
    if not builtin_name and (path.suffix == ".toml" or path.exists()):
        if not path.is_file():
            raise ScenarioError(
                f"{what} file {str(path)!r} does not exist; built-in {what}s: {', '.join(builtin)}"
            )
        try:
            size = path.stat().st_size
            if size > MAX_TOML_BYTES:
                raise ScenarioError(
                    f"{what} file {str(path)!r} is {size / 2**20:.1f} MiB; a {what} file is at "
                    f"most {MAX_TOML_BYTES / 2**20:.0f} MiB (a map belongs in a .npy or .csv "
                    "file that the field names)"
                )
            text, source = path.read_bytes().decode("utf-8"), str(path)
        except UnicodeDecodeError:
            raise ScenarioError(f"{what} file {str(path)!r} is not UTF-8 text") from None
        except OSError as exc:
            raise ScenarioError(
                f"{what} file {str(path)!r} cannot be read: {exc.strerror}"
            ) from None
    else:
        name = str(name_or_path)
        if name not in builtin:
            raise UnknownNameError(what, name, builtin)
        resource = resources.files("sourceseek") / folder / f"{name}.toml"
        text, source = resource.read_text(), name
        path = Path(str(resource))  # (a built-in's map is beside it, in the package)
    deepest = max((_key_parts(line) for line in text.splitlines()), default=0)
    if deepest > MAX_KEY_PARTS:
        raise ScenarioError(
            f"{what} {source} has a key of {deepest} dotted parts; at most {MAX_KEY_PARTS}"
        )
    try:
        return tomllib.loads(text), source, path
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(f"{what} {source} is not valid TOML: {exc}") from None
    except RecursionError:
        raise ScenarioError(f"{what} {source} is nested too deeply to read") from None


def load_scenario(name_or_path: str | Path) -> Scenario:
    """A built-in scenario by name, or a scenario file by path."""
    data, source, path = read_toml(name_or_path, "scenario", "scenarios", builtin_names())
    if path.is_file():
        _resolve_map_paths(data.get("field"), path.parent)
        occupancy = data.get("map")
        if isinstance(occupancy, dict) and isinstance(occupancy.get("path"), str):
            if not Path(occupancy["path"]).is_absolute():
                occupancy["path"] = str(path.parent / occupancy["path"])
    return parse_scenario(data, source)


def _resolve_map_paths(table: Any, base: Path) -> None:
    """Make a map field's relative ``path`` relative to the scenario file, not the shell."""
    if not isinstance(table, dict):
        return
    if table.get("type") == "map" and isinstance(table.get("path"), str):
        p = Path(table["path"])
        if not p.is_absolute():
            table["path"] = str(base / p)
    for comp in table.get("components", []) if isinstance(table.get("components"), list) else []:
        _resolve_map_paths(comp, base)
