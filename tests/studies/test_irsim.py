"""Our world against IR-SIM's (an independent simulator: its own kinematics, lidar and
collision checks): a scripted drive into a wall, and the scans of one pose beam by beam.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

pytest.importorskip("irsim", reason="IR-SIM is not installed (pip install 'sourceseek[irsim]')")

from sourceseek.scenarios.scenario import load_scenario  # noqa: E402
from sourceseek.sim.plant import SteppedPlant  # noqa: E402
from sourceseek.studies.irsim_world import IrsimWorld, run_in_irsim  # noqa: E402


def _our_first_contact(sc, v, w, seconds):
    robot = sc.robot.build()
    plant = SteppedPlant(sc.built_field(), robot, 0.1, seconds, obstacles=sc.built_obstacles())
    while not plant.done:
        plant.apply(v, w)
        if plant.contacts:
            return plant.pose
    raise AssertionError("no contact")


def _irsim_first_contact(sc, v, w, seconds):
    with IrsimWorld(sc, lidar=False) as sim:
        for _ in range(int(seconds / sim.step_time)):
            sim.step(v, w)
            if sim.collided:
                return sim.pose
    raise AssertionError("no collision in IR-SIM")


@pytest.mark.parametrize(
    ("heading", "v", "w"),
    [(0.0, 0.2, 0.0), (math.pi / 2, 0.15, 0.0), (2.6, 0.22, 0.0), (-0.5, 0.2, 0.25)],
)
def test_a_drive_into_an_obstacle_stops_at_the_same_place_in_both(heading, v, w):
    data = load_scenario("tb3-room").model_dump(mode="json", exclude_none=True)
    data["robot"]["heading"] = heading
    from sourceseek.scenarios.scenario import parse_scenario

    sc = parse_scenario(data)
    ours = _our_first_contact(sc, v, w, 30.0)
    theirs = _irsim_first_contact(sc, v, w, 30.0)
    # ours stops touching it, IR-SIM flags the first step that overlaps it (10 ms of travel)
    assert math.dist(ours[:2], theirs[:2]) < 0.01
    assert sc.built_obstacles().clearance(*theirs[:2]) - sc.robot.build().radius < 1e-9


def test_scans_of_one_pose_agree_beam_by_beam():
    sc = load_scenario("tb3-room")  # (every obstacle taller than the Burger's lidar)
    robot = sc.robot.build()
    lidar = sc.lidar.build(robot)
    pose = (robot.start[0], robot.start[1], robot.heading)
    exact = type(lidar)("lds-01", mount=lidar.mount, noise_std=0.0)
    ours = exact.scan_at(sc.built_obstacles(), pose).ranges[0]
    ours = np.where(ours > 0, ours, np.nan)  # LDS-01: 0 is no return
    with IrsimWorld(sc) as sim:
        sim.step(0.0, 0.0)  # (IR-SIM casts its lidar in a step)
        theirs = sim.scan()
    both = np.isfinite(ours) & np.isfinite(theirs)
    assert both.sum() > 300
    np.testing.assert_array_equal(np.isfinite(ours), np.isfinite(theirs))
    diff = np.abs(ours[both] - theirs[both])
    assert np.median(diff) < 0.0006  # our report's millimetre
    # every beam within the LDS-01's own noise (IR-SIM draws circles as polygons)
    assert np.all(diff < np.array([lidar.std(r) for r in theirs[both]]))


@pytest.mark.slow
def test_a_run_in_irsim_keeps_our_metrics_schema():
    sc = load_scenario("tb3-room")
    run = run_in_irsim(sc, "gekf", duration=10.0)
    ours = sc.simulate(sc.make_controller("gekf"), duration=10.0)
    assert run.t.size == ours.time.size
    # same reading, same design, two integrators of the same kinematics: the paths agree
    assert np.max(np.hypot(run.pose[:, 0] - ours["x"], run.pose[:, 1] - ours["y"])) < 0.005
    assert run.collided_at is None and run.min_clearance_m > 0.2
