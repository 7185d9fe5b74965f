"""The adversarial check: full speed straight at the nearest obstacle, through the safety layer,
from random poses in cluttered worlds, Burger and Waffle Pi; in our simulator and in IR-SIM.
"""

import numpy as np
import pytest

from sourceseek.studies.benchmark import load_suite
from sourceseek.studies.charge import charge, charge_poses


def _worlds(preset, n=3):
    fam = load_suite("clutter").families["furniture"]
    out = [w for w in (fam.world(s) for s in range(12)) if w.robot.preset == preset]
    assert len(out) >= n
    return out[:n]


@pytest.mark.parametrize("preset", ["burger", "waffle_pi"])
@pytest.mark.parametrize("turn", [0.0, 0.6])
def test_charging_the_nearest_obstacle_never_touches_it(preset, turn):
    least = []
    for i, world in enumerate(_worlds(preset)):
        poses = charge_poses(world, 12, seed=i)
        trials = charge(world, poses, turn=turn, seed=i)
        assert trials.contacts.sum() == 0
        least.append(trials.min_clearance.min())
        if turn == 0.0:  # it came close (the layer stopped it, not the room being large): to
            # the clearance plus the lidar's margin, the point ahead's 3 cm and a few cm more
            assert np.median(trials.min_clearance) < trials.clearance + 0.08
    assert min(least) >= trials.clearance - 0.01


def test_the_poses_face_the_nearest_obstacle_and_keep_clear():
    world = _worlds("burger", 1)[0]
    poses = charge_poses(world, 20, seed=5, spread=0.0)
    walls = world.built_obstacles()
    for x, y, th in poses:
        assert walls.clearance(x, y) > world.robot.build().radius + world.safety_keep()
        # a small step along the heading brings it nearer the obstacles
        d = 0.01
        assert walls.clearance(x + d * np.cos(th), y + d * np.sin(th)) < walls.clearance(x, y)


def test_charging_in_irsim_never_collides():
    pytest.importorskip("irsim", reason="the [irsim] extra runs the check in IR-SIM")
    world = _worlds("burger", 1)[0]
    poses = charge_poses(world, 6, seed=2)
    trials = charge(world, poses, seed=2, irsim=True)
    assert trials.contacts.sum() == 0
    assert trials.min_clearance.min() >= trials.clearance - 0.01
