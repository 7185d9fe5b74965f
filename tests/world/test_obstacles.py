"""Obstacles: their geometry checked against shapely, collisions against hand-computed contact
points, and the scenario keys that make them.
"""

from __future__ import annotations

import math
import tomllib

import numpy as np
import pytest
import shapely

from sourceseek.errors import ParameterError, ScenarioError
from sourceseek.scenarios.scenario import load_scenario, parse_scenario
from sourceseek.sim.plant import SteppedPlant
from sourceseek.world.fields import LightField
from sourceseek.world.obstacles import (
    Obstacles,
    blocked_move,
    box,
    circle,
    polygon,
    wall,
)
from sourceseek.world.robots import PRESETS, DifferentialDrive

ROOM = Obstacles(
    [
        box((1.0, 1.0), (0.5, 0.3), yaw=0.4),
        circle((3.0, 0.0), 0.2),
        wall((0.0, -1.0), (4.0, -1.0), 0.1),
        polygon([(2.0, 2.0), (3.0, 2.2), (2.6, 3.0), (2.2, 2.6)]),
    ]
)


def test_clearance_is_shapely_signed_distance_on_random_points():
    rng = np.random.default_rng(3)
    union = shapely.union_all([o.shape for o in ROOM.items if o.kind != "circle"])
    disc = shapely.Point(3.0, 0.0)
    for x, y in rng.uniform(-0.5, 4.5, size=(400, 2)):
        p = shapely.Point(x, y)
        poly = (
            union.exterior.distance(p)
            if union.geom_type == "Polygon"
            else min(g.exterior.distance(p) for g in union.geoms)
        )
        poly = -poly if union.contains(p) else poly
        expected = min(poly, p.distance(disc) - 0.2)
        assert ROOM.clearance(x, y) == pytest.approx(expected, abs=1e-12)


def test_no_obstacles_are_infinitely_far():
    assert Obstacles().clearance(0.0, 0.0) == math.inf


def test_a_move_into_a_wall_stops_touching_it_and_can_back_away():
    cfg = ROOM.kernel_config()
    # the wall's face is at y = -0.95; a disc of 0.1 driving straight down stops at y = -0.85
    x, y, blocked, _ = blocked_move(cfg, 0, 0.1, 0.5, -0.5, 0.5, -1.5)
    assert blocked and x == 0.5 and y == pytest.approx(-0.85, abs=1e-9)
    assert ROOM.clearance(x, y) - 0.1 >= -1e-12  # touching, not inside
    assert blocked_move(cfg, 0, 0.1, x, y, x, y - 0.01)[2]  # further in: refused
    assert blocked_move(cfg, 0, 0.1, x, y, x, y + 0.01)[:3] == (x, y + 0.01, False)  # away


def test_a_move_cannot_tunnel_through_a_thin_obstacle():
    thin = Obstacles([wall((1.0, -1.0), (1.0, 1.0), 0.001)])
    x, _, blocked, _ = blocked_move(thin.kernel_config(), 0, 0.05, 0.0, 0.0, 2.0, 0.0)
    assert blocked and x == pytest.approx(1.0 - 0.0005 - 0.05, abs=1e-9)


@pytest.mark.parametrize(
    ("make", "needle"),
    [
        (lambda: polygon([(0, 0), (2, 0), (2, 1), (1, -1)]), "edges crossing nowhere"),
        (lambda: box((0, 0), (0.0, 1.0)), "two lengths > 0"),
        (lambda: box((math.nan, 0), (1.0, 1.0)), "finite"),
        (lambda: circle((0, 0), -1.0), "radius"),
        (lambda: wall((0, 0), (0, 0)), "a point other than its start"),
        (lambda: polygon([(0, 0), (1, 0)]), "3 to 256"),
        (lambda: circle((0, 0), 0.1, height=0.0), "height"),
    ],
)
def test_bad_geometry_names_the_problem(make, needle):
    with pytest.raises(ParameterError, match=needle):
        make()


def test_the_presets_footprints_hold_their_collision_boxes():
    # Burger: a 0.140 m square 0.032 m behind base_link; Waffle Pi: 0.266 m, 0.064 m behind
    assert PRESETS["burger"]["radius"] == pytest.approx(math.hypot(0.102, 0.070))
    assert PRESETS["waffle_pi"]["radius"] == pytest.approx(math.hypot(0.197, 0.133))
    assert DifferentialDrive(preset="waffle_pi").radius == PRESETS["waffle_pi"]["radius"]
    assert DifferentialDrive(radius=0.2).radius == 0.2


def test_a_straight_drive_into_a_wall_stops_at_it_within_one_plant_step():
    robot = DifferentialDrive(start=(0.0, 0.0), heading=0.0)
    walls = Obstacles([wall((1.0, -1.0), (1.0, 1.0), thickness=0.1)])
    field = LightField(1.0, (3.0, 0.0), 0.5)
    plant = SteppedPlant(field, robot, 0.1, 12.0, obstacles=walls, plant_step=1e-3)
    while plant.t < 6.0:
        plant.read()
        plant.apply(0.2, 0.0)
    contact_x = 0.95 - robot.radius
    assert plant.pose[0] == pytest.approx(contact_x, abs=1e-9)
    assert plant.contacts == 1
    assert abs(plant.first_contact_t - contact_x / 0.2) <= 1e-3  # one plant step
    assert plant.min_clearance == pytest.approx(0.0, abs=1e-9)
    plant.read()
    plant.apply(0.0, 1.0)  # it can turn in place against the wall
    assert plant.pose[2] == pytest.approx(0.1) and plant.pose[0] == pytest.approx(contact_x)
    while plant.t < 8.0:  # and back away: no new contact
        plant.read()
        plant.apply(-0.2, 0.0)
    assert plant.pose[0] < contact_x - 0.3 and plant.contacts == 1


def _room(wall_height=0.05):
    """tb3-light with a wall between the start and the lamp (by default a 5 cm kerb: its
    shadow ends 5 cm behind it) and three other obstacles.
    """
    data = tomllib.loads(load_scenario("tb3-light").to_toml())
    data["obstacles"] = [
        {
            "type": "wall",
            "from": [0.9, -1.0],
            "to": [0.9, 2.0],
            "thickness": 0.05,
            "height": wall_height,
        },
        {"type": "circle", "center": [2.0, 2.0], "radius": 0.1},
        {"type": "box", "center": [0.0, 2.0], "size": [0.3, 0.2], "yaw": 0.3},
        {"type": "polygon", "points": [[2.5, 0.0], [3.0, 0.0], [2.8, 0.5]]},
    ]
    return data


def test_a_scenario_with_obstacles_loads_back_and_counts_its_collisions():
    sc = parse_scenario(_room(), "room")
    assert parse_scenario(tomllib.loads(sc.to_toml()), "again") == sc
    assert len(sc.built_obstacles()) == 4
    run = sc.simulate(sc.make_controller("gekf"), duration=40.0)
    m = run.metrics
    assert m.collisions >= 1 and m.collision_time_s is not None
    assert m.min_clearance_m is not None and m.min_clearance_m < 1e-6
    # the wall at x = 0.9 stands between the start and the lamp: the robot never passes it
    assert np.all(run["x"] >= 0.925 + sc.robot.build().radius - 1e-9)
    clear = load_scenario("tb3-light").simulate(load_scenario("tb3-light").make_controller("gekf"))
    assert clear.metrics.collisions == 0 and clear.metrics.min_clearance_m is None


def test_the_stepwise_plant_matches_simulate_among_obstacles():
    sc = parse_scenario(_room(), "room")
    res = sc.simulate(sc.make_controller("gekf"), duration=30.0)
    ctrl = sc.make_controller("gekf")
    robot = sc.robot.build()
    plant = SteppedPlant(
        sc.field.build(),
        robot,
        ctrl.sample_time,
        30.0,
        plant_step=sc.plant_step,
        noise=sc.noise.build(),
        sensor=sc.sensor.build(),
        seed=sc.seed,
        obstacles=sc.built_obstacles(),
    )
    ctrl.reset(0.0, robot.heading)
    xs = []
    while True:
        r = plant.read()
        xs.append(r.pose[0])
        if plant.done:
            break
        cmd = ctrl.step(r.t, None if math.isnan(r.value) else r.value, r.heading)
        plant.apply(cmd.v, cmd.omega)
    np.testing.assert_array_equal(np.array(xs), res["x"])
    assert plant.contacts == res.metrics.collisions
    assert plant.first_contact_t == res.metrics.collision_time_s


@pytest.mark.parametrize(
    ("change", "needle"),
    [
        ({"type": "polygon", "points": [[0, 0], [2, 0], [2, 1], [1, -1]]}, "obstacles.0"),
        ({"type": "box", "center": [0.0, 0.0], "size": [0.0, 1.0]}, "two lengths > 0"),
        ({"type": "box", "center": [math.nan, 0.0], "size": [1.0, 1.0]}, "finite"),
        ({"type": "sofa", "center": [0.0, 0.0]}, "obstacles.0"),
        ({"type": "circle", "center": [1.3, 0.85], "radius": 0.05}, "robot.start"),
    ],
)
def test_bad_obstacles_in_a_scenario_name_the_key(change, needle):
    data = tomllib.loads(load_scenario("tb3-light").to_toml())
    data["obstacles"] = [change]
    with pytest.raises(ScenarioError, match=needle):
        parse_scenario(data, "case")


def test_a_box_between_the_lamp_and_a_point_leaves_only_the_ambient_light():
    from sourceseek.world.fields import LightField, ShadowedField

    light = LightField(1.0, (0.0, 0.0), 1.0, ambient=0.1)
    tall = ShadowedField(light, Obstacles([box((1.0, 0.0), (0.2, 0.2))]))
    direct = lambda x, y: 1.0 * 1.0 / (x * x + y * y + 1.0) ** 1.5  # noqa: E731  I H / d^3
    assert tall.value([1.5, 0.0]) == pytest.approx(0.1)  # behind the box: ambient only
    assert tall.value([0.5, 0.0]) == pytest.approx(direct(0.5, 0.0) + 0.1)  # in front
    assert tall.value([1.5, 1.0]) == pytest.approx(direct(1.5, 1.0) + 0.1)  # beside it
    # a box 0.3 m high: the line from the lamp (1 m up) to (1.5, 0) passes x = 1.1 at
    # 0.4 / 1.5 = 0.27 m (below the top: shadow); to (2, 0) it passes x = 1.1 at 0.45 m (lit)
    low = ShadowedField(light, Obstacles([box((1.0, 0.0), (0.2, 0.2), height=0.3)]))
    assert low.value([1.5, 0.0]) == pytest.approx(0.1)
    assert low.value([2.0, 0.0]) == pytest.approx(direct(2.0, 0.0) + 0.1)
    leg = ShadowedField(light, Obstacles([circle((1.0, 0.0), 0.05)]))
    assert leg.value([2.0, 0.0]) == pytest.approx(0.1)
    assert leg.value([2.0, 0.2]) == pytest.approx(direct(2.0, 0.2) + 0.1)  # misses the leg
    assert tall.source_position().tolist() == [0.0, 0.0]  # the source is still the lamp's


def test_other_fields_cast_no_shadow():
    from sourceseek.world.fields import GaussianField, ShadowedField

    g = GaussianField(1.0, (0.0, 0.0), 1.0)
    shaded = ShadowedField(g, Obstacles([box((1.0, 0.0), (0.2, 0.2))]))
    assert shaded.value([1.5, 0.0]) == g.value([1.5, 0.0])


def test_a_scenario_with_obstacles_casts_its_lamps_shadow():
    sc = parse_scenario(_room(wall_height=0.2), "room")
    field = sc.built_field()
    # the wall, 0.2 m high with its far face at x = 0.925, between the lamp (0.4 m up above
    # (0.6, 0.4)) and the floor beyond: the line to (x, 0.4) passes the face at 0.4 (x - 0.925)
    # / (x - 0.6) m, below 0.2 m for x < 1.25: a shadow from the wall to x = 1.25
    plain = load_scenario("tb3-light").built_field()
    assert field.value([1.0, 0.4]) == pytest.approx(0.05)  # ambient only
    assert field.value([1.24, 0.4]) == pytest.approx(0.05)
    assert field.value([1.26, 0.4]) == pytest.approx(plain.value([1.26, 0.4]))
    assert field.value([0.7, 0.4]) == pytest.approx(plain.value([0.7, 0.4]))  # the lamp's side


def test_the_tables_show_collisions_only_where_there_are_obstacles():
    from rich.console import Console

    from sourceseek.figures.tables import stats_table
    from sourceseek.studies.benchmark import family_stats
    from sourceseek.studies.compare import compare

    def text(table):
        console = Console(width=250, record=True)
        console.print(table)
        return console.export_text()

    room = compare(parse_scenario(_room(), "room"), ["gekf"], 3, keep_runs=True)
    row = room.stats["gekf"]
    counts = [r.metrics.collisions for r in room.runs]
    assert row["collisions_per_run"] == pytest.approx(np.mean(counts))
    assert row["collision_rate"] == pytest.approx(np.mean([c > 0 for c in counts]))
    assert "collided" in text(stats_table(room, "room"))
    plain = compare(load_scenario("tb3-light"), ["gekf"], 2, keep_runs=False)
    assert "collided" not in text(stats_table(plain, "plain"))
    st = family_stats("f", "gekf", room.runs, 0.1)
    assert st.collisions_per_run == pytest.approx(np.mean(counts))
    assert st.median_min_clearance_m == pytest.approx(
        np.median([r.metrics.min_clearance_m for r in room.runs])
    )


def test_tb3_room_has_its_furniture_and_the_box_casts_the_shadow_its_comment_says():
    sc = load_scenario("tb3-room")
    assert [o.type for o in sc.obstacles].count("wall") == 4 and len(sc.obstacles) == 9
    field = sc.built_field()
    # lamp 0.4 m above (1, 2); box 0.3 m high, x 1.45-1.75: from (2.5, 2) the line passes the
    # far face at 0.4 x 0.75 / 1.5 = 0.2 m (shadow); from (3.9, 2) at 0.4 x 2.15 / 2.9 = 0.297 m
    assert field.value([2.5, 2.0]) == pytest.approx(0.05)
    assert field.value([3.9, 2.0]) == pytest.approx(0.05)
    lit = field.value([2.5, 1.0])
    assert lit > 0.05 and lit == pytest.approx(
        0.05 + 0.152 * 0.4 / ((1.5**2 + 1.0**2 + 0.4**2) ** 1.5), rel=1e-6
    )
    run = sc.simulate(sc.make_controller("durr"), duration=60.0)
    r = sc.robot.build().radius
    assert np.all((run["x"] >= 0.05 + r - 1e-9) & (run["x"] <= 3.95 - r + 1e-9))
