"""robust among obstacles, behind the safety layer: it follows a wall that blocks the way up round
to the lamp, never certifies a peak at an obstacle's face, and is unchanged where nothing is near.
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


def _world(obstacles, **safety):
    """A lamp 1 m above the origin, a Burger with its LDS-01 1.6 m east facing it."""
    return parse_scenario(
        {
            "name": "t",
            "duration": 150.0,
            "clock": "sampled",
            "metric_radius": 0.1,
            "field": {"type": "light", "center": [0.0, 0.0], "height": 1.0, "intensity": 1.0},
            "robot": {
                "type": "differential",
                "preset": "burger",
                "start": [1.6, 0.0],
                "heading": 3.14159,
                "sensor_offset": 0.05,
            },
            "noise": {"std": 0.005},
            "sensor": {"quantisation": 0.001},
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
