"""The adversarial check of the safety layer: a design that drives at full speed straight at the
nearest obstacle, from random poses in a cluttered world.

Each trial puts the robot at a random pose clear of every obstacle by the layer's keep distance,
turns it towards the nearest obstacle (give or take ``spread``), and commands the robot's top
speed straight ahead (or on an arc, ``turn``) for ``duration`` seconds; the layer, reading only
the lidar's scans, stands between that command and the driver. What counts: contacts, and the
least clearance of the footprint. Run in our simulator (:class:`~sourceseek.sim.plant.
SteppedPlant`), or in IR-SIM with IR-SIM's own lidar and collision checks.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import shapely
from numpy.typing import NDArray

from ..errors import ScenarioError
from ..safety.barrier import G_KEEP, SafetyFilter
from ..scenarios.scenario import Scenario
from ..sim.plant import SteppedPlant
from ..world.robots import DifferentialDrive
from .irsim_world import IrsimGuard, IrsimWorld


@dataclass(frozen=True)
class ChargeTrials:
    """The trials' poses ``(n, 3)``, and per trial the contacts begun, the least clearance of
    the footprint (m), and the samples the layer stopped the robot in.
    """

    poses: NDArray[np.float64]
    contacts: NDArray[np.int64]
    min_clearance: NDArray[np.float64]
    stopped: NDArray[np.int64]
    clearance: float  # the layer's clearance setting (m), resolved for this robot and lidar


def charge_poses(world: Scenario, n: int, seed: int, spread: float = 0.3) -> NDArray[np.float64]:
    """``n`` poses clear of every obstacle by the layer's keep distance plus 2 cm, each facing
    the nearest obstacle within ``spread`` rad, inside the obstacles' bounding box.
    """
    robot = world.robot.build()
    walls = world.built_obstacles()
    layer = world.built_safety()
    if not len(walls) or layer is None or world.lidar is None:
        raise ScenarioError(f"{world.name}: the charge trials need obstacles, a lidar and safety")
    keep = float(layer.config_for(robot, world.lidar.build(robot), 0.1)[G_KEEP])
    union = walls.union()
    xmin, ymin, xmax, ymax = union.bounds
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(1000 * n):
        x, y = rng.uniform(xmin, xmax), rng.uniform(ymin, ymax)
        if walls.clearance(x, y) < keep + 0.02:
            continue
        p = shapely.Point(x, y)
        if union.contains(p):
            continue
        near = shapely.ops.nearest_points(union, p)[0]
        heading = math.atan2(near.y - y, near.x - x) + rng.uniform(-spread, spread)
        out.append((x, y, heading))
        if len(out) == n:
            return np.array(out)
    raise ScenarioError(f"{world.name}: no room for {n} clear poses")


def charge(
    world: Scenario,
    poses: NDArray[np.float64],
    *,
    duration: float = 4.0,
    sample_time: float = 0.1,
    turn: float = 0.0,
    seed: int = 0,
    irsim: bool = False,
) -> ChargeTrials:
    """Drive at ``world``'s robot's top speed (turn rate ``turn`` times its top turn rate) from
    each pose for ``duration`` s through the safety layer, in our simulator or in IR-SIM.
    """
    base = world.robot.build()
    if not isinstance(base, DifferentialDrive) or world.lidar is None:
        raise ScenarioError(f"{world.name}: the charge trials need a differential drive and lidar")
    layer = world.built_safety()
    if layer is None:
        raise ScenarioError(f"{world.name}: the safety layer is off")
    lidar = world.lidar.build(base)
    cfg = layer.config_for(base, lidar, sample_time)
    clearance = layer.resolved(base.radius, lidar.mount, lidar.range_min, lidar.accuracy)[0]
    v_cmd, w_cmd = base.max_linear, turn * base.max_angular
    contacts, least, stopped = [], [], []
    for i, (x, y, th) in enumerate(poses):
        pose = {"start": (float(x), float(y)), "heading": float(th)}
        trial = world.model_copy(update={"robot": world.robot.model_copy(update=pose)})
        trial._built = {k: world._built[k] for k in ("field", "obstacles") if k in world._built}
        robot = trial.robot.build()
        filt = SafetyFilter(cfg, lidar.max_beams)
        plant = SteppedPlant(
            world.built_field(),
            robot,
            sample_time,
            duration,
            seed=seed + i,
            obstacles=world.built_obstacles(),
            lidar=lidar,
        )
        n_stop = 0
        if irsim:
            c, lo, n_stop = _charge_irsim(trial, plant, v_cmd, w_cmd)
        else:
            while not plant.done:
                r = plant.read()
                if r.scan is not None:
                    _take(filt, r.scan, lidar)
                v, w, status = filt.command(r.t, r.pose, v_cmd, w_cmd, plant.wheels)
                n_stop += status == 2
                plant.apply(v, w)
            c, lo = plant.contacts, plant.min_clearance
        contacts.append(c)
        least.append(lo)
        stopped.append(n_stop)
    return ChargeTrials(
        np.asarray(poses), np.array(contacts), np.array(least), np.array(stopped), clearance
    )


def _take(filt: SafetyFilter, scan, lidar) -> None:  # type: ignore[no-untyped-def]
    """Give the layer scan 0 of ``scan`` (a :class:`~sourceseek.world.lidar.Scans`)."""
    problem = filt.take_scan(
        stamp=float(scan.t[0]),
        pose=(float(scan.pose[0, 0]), float(scan.pose[0, 1]), float(scan.pose[0, 2])),
        mount=scan.mount,
        angle_min=float(scan.angle_min[0]),
        increment=float(scan.increment[0]),
        ranges=scan.ranges[0, : scan.count[0]],
        range_min=scan.range_min,
        range_max=scan.range_max,
    )
    assert problem is None or "no beam" in problem, problem


def _charge_irsim(trial, plant, v_cmd, w_cmd):  # type: ignore[no-untyped-def]
    """One trial in IR-SIM: its pose, its lidar's scans, its collision flag; the driver's
    limits applied to the command before IR-SIM gets it.
    """
    robot = trial.robot.build()
    walls = trial.built_obstacles()
    guard = IrsimGuard(trial, plant.dt)
    contacts, least, n_stop = 0, math.inf, 0
    with IrsimWorld(trial, lidar=True) as sim:
        n_sub = int(round(plant.dt / sim.step_time))
        for k in range(plant.n_samples):
            v, w, status = guard.command(sim, k * plant.dt, v_cmd, w_cmd)
            n_stop += status == 2
            v, w = robot.drive(v, w)
            for _ in range(n_sub):
                sim.step(v, w)
                x, y, _th = sim.pose
                least = min(least, walls.clearance(x, y) - robot.radius)
                contacts = max(contacts, int(sim.collided))
            if contacts:
                break
    return contacts, least, n_stop
