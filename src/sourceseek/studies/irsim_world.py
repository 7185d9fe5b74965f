"""The same world in IR-SIM, an independent 2-D robot simulator (the ``[irsim]`` extra).

IR-SIM (``ir-sim`` on the package index) has its own differential-drive kinematics, its own
lidar (shapely ray casting) and its own collision checks. A scenario's robot, obstacles and lidar
are described to it as a world file; our design is stepped by ``Controller.step`` on IR-SIM's
pose, the reading taken from our field there, with our sensor model and our noise draws
(:class:`~sourceseek.sim.plant.SteppedPlant` reads the instruments). IR-SIM has no light
sensor and no shadows of its own: the field, shaded by the obstacles, is ours.

What differs, by design of the check: IR-SIM's ``collision_mode: stop`` halts a robot for good
at its first contact (it can neither turn nor back away), and it flags the contact at the
first step whose footprint overlaps an obstacle (so within one step's travel inside it); every
obstacle blocks IR-SIM's lidar whatever its height; the driver's limits are applied to the
command before IR-SIM gets it, and the actuator lag is not modelled there.
"""

from __future__ import annotations

import math
import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from ..errors import SourceseekError
from ..safety.barrier import SafetyFilter
from ..scenarios.scenario import Scenario
from ..sim.metrics import Metrics, compute_metrics
from ..sim.plant import SteppedPlant
from ..world.lidar import Lidar
from ..world.robots import DifferentialDrive

STEP = 0.01  # s: IR-SIM's step (ten a controller sample at 10 Hz)


def _irsim() -> Any:
    try:
        import irsim
    except ImportError:
        raise SourceseekError(
            'IR-SIM is not installed: pip install "sourceseek[irsim]" (or pip install ir-sim)'
        ) from None
    return irsim


def world_description(
    scenario: Scenario, *, lidar: bool = True, step_time: float = STEP
) -> dict[str, Any]:
    """The scenario's world, robot and lidar as an IR-SIM world file's contents."""
    robot = scenario.robot.build()
    walls = scenario.built_obstacles()
    points = [tuple(robot.start)]
    for o in walls.items:
        points += [tuple(p) for p in np.asarray(o.shape.exterior.coords)]
    xs, ys = [p[0] for p in points], [p[1] for p in points]
    body: dict[str, Any] = {
        "kinematics": {"name": "diff"},
        "shape": {"name": "circle", "radius": float(robot.radius)},
        "state": [float(robot.start[0]), float(robot.start[1]), float(robot.heading)],
        "vel_max": [100.0, 100.0],
        "vel_min": [-100.0, -100.0],
        "acce": [1e6, 1e6],
    }
    if lidar and scenario.lidar is not None:
        unit = scenario.lidar.build(robot)
        body["sensors"] = [lidar_description(unit)]
    obstacles: list[dict[str, Any]] = []
    for o in walls.items:
        if o.vertices is not None:
            shape = {"name": "polygon", "vertices": o.vertices.tolist()}
            obstacles.append({"shape": shape, "state": [0.0, 0.0, 0.0]})
        else:
            assert o.center is not None and o.radius is not None
            shape = {"name": "circle", "radius": o.radius}
            obstacles.append({"shape": shape, "state": [*o.center, 0.0]})
    return {
        "world": {
            "width": float(max(xs) - min(xs) + 2.0),
            "height": float(max(ys) - min(ys) + 2.0),
            "offset": [float(min(xs) - 1.0), float(min(ys) - 1.0)],
            "step_time": step_time,
            "sample_time": step_time,
            "collision_mode": "stop",
        },
        "robot": [body],
        "obstacle": obstacles,
    }


def lidar_description(lidar: Lidar) -> dict[str, Any]:
    """An IR-SIM ``lidar2d`` with the lidar's beams: IR-SIM spreads ``number`` beams over
    ``angle_range`` including both ends, centred on the sensor's heading, so ``360`` beams over
    ``2 pi (359 / 360)`` turned by half a beam fall on whole degrees (``-180 .. 179``).
    """
    inc = 2 * math.pi / lidar.beams
    return {
        "type": "lidar2d",
        "range_min": lidar.range_min,
        "range_max": lidar.range_max,
        "angle_range": inc * (lidar.beams - 1),
        "number": lidar.beams,
        "offset": [lidar.mount[0], lidar.mount[1], -inc / 2 if lidar.beams % 2 == 0 else 0.0],
        "noise": False,
    }


class IrsimWorld:
    """A scenario's world opened in IR-SIM (a context manager: its world file lives in a
    temporary folder until it closes).
    """

    def __init__(self, scenario: Scenario, *, lidar: bool = True, step_time: float = STEP):
        self.scenario = scenario
        self._description = world_description(scenario, lidar=lidar, step_time=step_time)
        self.step_time = step_time
        self._heading: float | None = None

    def __enter__(self) -> IrsimWorld:
        irsim = _irsim()
        self._folder = tempfile.TemporaryDirectory(prefix="sourceseek-irsim-")
        path = Path(self._folder.name) / "world.yaml"
        path.write_text(yaml.safe_dump(self._description))
        self.env = irsim.make(str(path), display=False, log_level="ERROR")
        self.robot = self.env.robot
        return self

    def __exit__(self, *exc: object) -> None:
        self.env.end(0) if hasattr(self.env, "end") else None
        self._folder.cleanup()

    @property
    def pose(self) -> tuple[float, float, float]:
        """IR-SIM's pose, its heading continued across the turns IR-SIM wraps to (-pi, pi]."""
        x, y, th = np.asarray(self.robot.state, dtype=float).ravel()[:3]
        if self._heading is not None:
            th = self._heading + math.remainder(th - self._heading, 2 * math.pi)
        self._heading = float(th)
        return float(x), float(y), float(th)

    def step(self, v: float, omega: float) -> None:
        self.env.step(np.array([[v], [omega]]))

    @property
    def collided(self) -> bool:
        return bool(self.robot.collision)

    def scan(self) -> np.ndarray:
        """The lidar's ranges in our beam order (beam ``k`` at ``k`` increments from forward,
        counter-clockwise), NaN where IR-SIM has no valid return.
        """
        data = self.robot.get_lidar_scan()
        ranges = np.where(data["valid"], data["ranges"], np.nan)
        n = len(ranges)
        inc = 2 * math.pi / n
        angles = data["angle_min"] + inc * np.arange(n) - inc / 2 * (n % 2 == 0)
        index = np.round(np.mod(angles, 2 * math.pi) / inc).astype(int) % n
        out = np.full(n, np.nan)
        out[index] = ranges
        return out


class IrsimGuard:
    """The safety layer of a scenario's robot on IR-SIM's side: fed IR-SIM's own lidar scans
    at the lidar's rate, placed at IR-SIM's pose, as the ROS node feeds it ``/scan``.
    """

    def __init__(self, world: Scenario, sample_time: float) -> None:
        layer = world.built_safety()
        if layer is None or world.lidar is None:
            raise SourceseekError(f"{world.name}: no safety layer (it needs obstacles and a lidar)")
        robot = world.robot.build()
        self.lidar = world.lidar.build(robot)
        self.filter = SafetyFilter(layer.config_for(robot, self.lidar, sample_time))
        self._last = -math.inf

    def command(
        self, sim: IrsimWorld, t: float, v: float, omega: float
    ) -> tuple[float, float, int]:
        """The command the layer lets through at time ``t`` (a scan taken first when due)."""
        pose = sim.pose
        if t - self._last >= 1.0 / self.lidar.rate - 1e-9:
            self._last = t
            self.filter.take_scan(
                stamp=t,
                pose=pose,
                mount=(self.lidar.mount[0], self.lidar.mount[1]),
                angle_min=0.0,
                increment=2 * math.pi / self.lidar.beams,
                ranges=sim.scan(),
                range_min=self.lidar.range_min,
                range_max=self.lidar.range_max,
            )
        return self.filter.command(t, pose, v, omega)


@dataclass
class IrsimRun:
    """One run in IR-SIM: the logged samples, IR-SIM's first contact, and the metrics."""

    t: np.ndarray
    pose: np.ndarray  # (n, 3)
    collided_at: float | None  # s: IR-SIM's first contact (it stops the robot there)
    min_clearance_m: float
    metrics: Metrics


def run_in_irsim(
    scenario: Scenario,
    design: str,
    *,
    seed: int | None = None,
    duration: float | None = None,
    step_time: float = STEP,
) -> IrsimRun:
    """One run of ``design`` in the scenario's world (a family's world for ``seed``) in IR-SIM;
    behind the safety layer where the scenario has one, fed IR-SIM's own lidar.
    """
    seed = scenario.seed if seed is None else seed
    world = scenario.world(seed)
    ctrl = world.make_controller(design)
    if ctrl.robot_kind != "unicycle":
        raise SourceseekError(f"{design} drives a holonomic point, not IR-SIM's wheeled robot")
    robot = world.robot.build()
    dt = ctrl.sample_time
    n_sub = int(round(dt / step_time))
    if not math.isclose(n_sub * step_time, dt):
        raise SourceseekError(f"IR-SIM's step {step_time} s must divide the sample time {dt} s")
    plant = SteppedPlant(
        world.built_field(),
        robot,
        dt,
        duration or world.duration,
        noise=world.noise.build(),
        sensor=world.sensor.build(),
        seed=seed,
    )
    walls = world.built_obstacles()
    guard = IrsimGuard(world, dt) if world.built_safety() is not None else None
    ctrl.reset(0.0, robot.heading)
    t_log, poses, speeds = [], [], []
    path, collided_at, least = 0.0, None, math.inf
    with IrsimWorld(world, lidar=guard is not None, step_time=step_time) as sim:
        while True:
            x, y, th = sim.pose  # (the plant's pose: its start, then moved_to IR-SIM's)
            r = plant.read()
            t_log.append(r.t)
            poses.append((x, y, th))
            if len(walls):
                least = min(least, walls.clearance(x, y) - robot.radius)
            if plant.done:
                speeds.append(0.0)
                break
            cmd = ctrl.step(r.t, None if math.isnan(r.value) else r.value, r.heading)
            v, w = cmd.v, cmd.omega
            if guard is not None:
                v, w, status = guard.command(sim, r.t, v, w)
                gap, bearing = guard.filter.nearest
                ctrl.guarded(status, gap, bearing, (v, w) if status else None)
            if isinstance(robot, DifferentialDrive):
                v, w = robot.drive(v, w)
            speeds.append(0.0 if sim.collided else v)
            for j in range(n_sub):
                before = sim.pose
                sim.step(v, w)
                after = sim.pose
                path += math.hypot(after[0] - before[0], after[1] - before[1])
                if sim.collided and collided_at is None:
                    collided_at = r.t + (j + 1) * step_time
            plant.moved_to(*sim.pose, path)
    t = np.array(t_log)
    pose = np.array(poses)
    source = np.broadcast_to(world.built_field().source_track(t), (t.size, 2))
    m = compute_metrics(t, pose[:, :2], np.array(speeds), path, source, world.metric_radius)
    return IrsimRun(t, pose, collided_at, max(0.0, least), m)
