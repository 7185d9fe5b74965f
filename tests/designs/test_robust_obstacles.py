"""robust among obstacles, behind the safety layer: it follows a wall that blocks the way up round
to the lamp, and a shadow's edge round to a lamp behind a box, never certifies a peak at an
obstacle's face or a shadow's edge, takes no sharp peak for a shadow, and is unchanged where
nothing is near.
"""

from __future__ import annotations

import numpy as np
import pytest

from sourceseek.scenarios.scenario import load_scenario, parse_scenario

WALL = [{"type": "wall", "from": [0.6, -0.6], "to": [0.6, 0.6], "thickness": 0.05, "height": 0.25}]
CORNERS = [[-0.5, -0.5], [0.5, -0.5], [0.5, 0.5], [-0.5, 0.5]]
WALLED_OFF = [
    {"type": "wall", "from": a, "to": b, "thickness": 0.05, "height": 0.25}
    for a, b in zip(CORNERS, CORNERS[1:] + CORNERS[:1], strict=True)
]


BOX = [{"type": "box", "center": [0.5, 0.0], "size": [0.3, 0.8], "height": 0.35}]


def _world(obstacles, field=None, sensor=None, start=1.6, **safety):
    """A lamp 1 m above the origin, a Burger with its LDS-01 ``start`` m east facing it."""
    return parse_scenario(
        {
            "name": "t",
            "duration": 150.0,
            "clock": "sampled",
            "metric_radius": 0.1,
            "field": {
                "type": "light",
                "center": [0.0, 0.0],
                "height": 1.0,
                "intensity": 1.0,
                **(field or {}),
            },
            "robot": {
                "type": "differential",
                "preset": "burger",
                "start": [start, 0.0],
                "heading": 3.14159,
                "sensor_offset": 0.05,
            },
            "noise": {"std": 0.005},
            "sensor": {"quantisation": 0.001, **(sensor or {})},
            "lidar": {"preset": "lds-01"},
            "obstacles": obstacles,
            "safety": safety,
            "controllers": {"robust": {"sample_time": 0.1}},
        }
    )


@pytest.mark.parametrize("seed", range(3))
def test_a_wall_across_the_way_up_is_followed_round_to_the_lamp(seed):
    world = _world(WALL)
    run = world.simulate(world.make_controller("robust"), seed=seed)
    s = run.signals
    assert s["contacts"][-1] == 0
    assert s["follows"][-1] >= 1  # it followed the wall
    assert (s["mode"] == 5).sum() > 20
    assert run.metrics.reached and s["stopped"][-1] == 1.0
    # without the layer it drives into the wall
    bare = _world(WALL, enabled=False)
    assert bare.simulate(bare.make_controller("robust"), seed=seed).signals["contacts"][-1] > 0


@pytest.mark.parametrize("seed", range(4))
def test_a_lamp_behind_a_box_is_found_round_its_shadows_edge(seed):
    # the box's shadow reaches 1 m east of the lamp's foot, across the way up from 1.6 m: the
    # reading drops to the ambient light, and the robot follows the edge round to the lit side
    world = _world(BOX)
    run = world.simulate(world.make_controller("robust"), seed=seed)
    s = run.signals
    assert s["shadow_edge"].sum() >= 5 and s["contacts"][-1] == 0
    assert run.metrics.reached and run.metrics.time_to_source_s < 40.0


@pytest.mark.parametrize("seed", range(2))
def test_a_sharp_peak_passed_on_a_slow_clock_is_no_shadow(seed):
    # a low light read at 2 Hz through a 0.6 s response: passing its peak the readings fall
    # far below the fit for several readings in a row, but keep falling (no step to a level)
    world = _world(
        [],
        field={"height": 0.54, "intensity": 0.755, "ambient": 0.17},
        sensor={"sample_time": 0.5, "time_constant": 0.6},
        start=0.8,
    )
    run = world.simulate(world.make_controller("robust"), seed=seed)
    assert run.signals["follows"][-1] == 0
    assert run.metrics.reached and run.metrics.time_to_source_s < 60.0


def test_the_lit_side_of_a_shadow_by_a_wall_is_never_certified():
    # clutter/two-rooms' world 22: the robot works along an obstacle in the partition's shadow;
    # a fit of the lit readings alone peaks at the shadow's edge, 2.8 m from the lamp
    from sourceseek.studies.benchmark import load_suite

    world = load_suite("clutter").families["two-rooms"].world(22)
    run = world.simulate(world.make_controller("robust"), seed=22)
    assert not (run.metrics.stopped and run.metrics.final_distance_m > 0.2)


@pytest.mark.parametrize("seed", range(2))
def test_a_walled_off_lamp_is_never_certified_at_the_wall(seed):
    # the brightest reachable floor is at the walls' faces: the fit's peak lies beyond them
    world = _world(WALLED_OFF)
    s = world.simulate(world.make_controller("robust"), seed=seed, duration=200.0).signals
    assert s["contacts"][-1] == 0
    assert s["stopped"].max() == 0.0


def test_where_nothing_is_near_nothing_changes():
    sc = load_scenario("tb3-light")  # no obstacles, no layer
    assert sc.built_safety() is None
    for seed in range(4):
        s = sc.simulate(sc.make_controller("robust"), seed=seed).signals
        assert s["follows"][-1] == 0 and np.isnan(s["obstacle_gap"]).all()
