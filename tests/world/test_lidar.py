"""The lidar: scans against hand-computed ranges (a polygonal room seen from its centre, a wall
at a known angle and distance, the mount offset), against shapely's ray intersections on
random worlds, the noise's standard deviation, and each real driver's conventions.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely

from sourceseek.errors import ParameterError
from sourceseek.world.lidar import MOUNTS, Lidar
from sourceseek.world.obstacles import Obstacles, box, circle, polygon, wall

EXACT = {"noise_std": 0.0, "mount": (0.0, 0.0, 0.2)}  # no noise, on the axle


def regular_room(sides: int, apothem: float) -> Obstacles:
    """A room whose inner walls are a regular polygon of ``sides`` about the origin."""
    walls = []
    for k in range(sides):
        a0, a1 = (k - 0.5) * 2 * math.pi / sides, (k + 0.5) * 2 * math.pi / sides
        r = (apothem + 0.05) / math.cos(math.pi / sides)  # the wall's centre line
        walls.append(
            wall((r * math.cos(a0), r * math.sin(a0)), (r * math.cos(a1), r * math.sin(a1)), 0.1)
        )
    return Obstacles(walls)


def test_the_centre_of_a_polygonal_room_sees_apothem_over_cosine():
    sides, apothem = 12, 1.5
    scan = Lidar("lds-01", **EXACT).scan_at(regular_room(sides, apothem), (0.0, 0.0, 0.0))
    angles = scan.angles(0)
    sector = 2 * math.pi / sides
    off = (angles + sector / 2) % sector - sector / 2  # from the nearest wall's normal
    expected = apothem / np.cos(off)
    assert scan.count[0] == 360
    # each wall's face is its centre line's offset: exact to the millimetre of the report
    np.testing.assert_allclose(scan.ranges[0], expected, atol=0.0006)


@pytest.mark.parametrize("normal_deg", [0.0, 30.0, 137.0, -100.0])
def test_a_wall_at_a_known_angle_and_distance(normal_deg):
    d, a = 1.2, math.radians(normal_deg)
    n = np.array([math.cos(a), math.sin(a)])
    t = np.array([-n[1], n[0]])
    centre = (d + 0.05) * n
    far_wall = Obstacles([wall(tuple(centre - 5 * t), tuple(centre + 5 * t), 0.1)])
    heading = 0.3
    scan = Lidar("lds-01", **EXACT).scan_at(far_wall, (0.0, 0.0, heading))
    world = heading + scan.angles(0)
    cos = np.cos(world - a)
    hit = cos > 0.25  # beams that meet the 10 m wall within 3.5 m
    expected = d / cos[hit]
    seen = expected <= 3.5
    np.testing.assert_allclose(scan.ranges[0][hit][seen], expected[seen], atol=0.0006)
    assert np.all(scan.ranges[0][cos < 0] == 0.0)  # LDS-01: no return reads 0


@pytest.mark.parametrize("heading", [0.0, 0.7, -2.5])
def test_the_mount_offset_is_where_the_ranges_start(heading):
    # the Burger's lidar is 0.032 m behind its axle: a wall 1 m ahead of the axle reads 1.032
    f = np.array([math.cos(heading), math.sin(heading)])
    side = np.array([-f[1], f[0]])
    centre = 1.05 * f
    ahead = Obstacles([wall(tuple(centre - 2 * side), tuple(centre + 2 * side), 0.1)])
    lidar = Lidar("lds-01", noise_std=0.0, mount=MOUNTS["burger"])
    scan = lidar.scan_at(ahead, (0.0, 0.0, heading))
    assert scan.ranges[0][0] == pytest.approx(1.032, abs=0.0006)
    # every return lies on the wall's face, 1 m ahead of the axle
    assert np.all(np.abs(scan.points(0) @ f - 1.0) < 0.001)
    sideways = Lidar("lds-01", noise_std=0.0, mount=(0.0, 0.1, 0.2))  # 0.1 m to the left
    assert sideways.scan_at(ahead, (0.0, 0.0, heading)).ranges[0][0] == pytest.approx(1.0, abs=6e-4)


def test_ranges_agree_with_shapely_on_random_worlds():
    rng = np.random.default_rng(7)
    for trial in range(6):
        items = [
            box(tuple(rng.uniform(-2, 2, 2)), tuple(rng.uniform(0.1, 0.8, 2)), rng.uniform(0, 3)),
            circle(tuple(rng.uniform(-2, 2, 2)), rng.uniform(0.05, 0.4)),
            polygon(rng.uniform(-0.4, 0.4, (3, 2)) + rng.uniform(-2, 2, 2)),
            wall(tuple(rng.uniform(-3, 3, 2)), tuple(rng.uniform(-3, 3, 2)), 0.05),
        ]
        world = Obstacles(items)
        fine = [
            o.shape if o.kind != "circle" else shapely.Point(o.center).buffer(o.radius, 512)
            for o in items
        ]
        union = shapely.union_all(fine)
        while True:
            x, y = rng.uniform(-2.5, 2.5, 2)
            if world.clearance(x, y) > 0.05:
                break
        th = rng.uniform(-math.pi, math.pi)
        lidar = Lidar("lds-01", noise_std=0.0, mount=(0.0, 0.0, 0.2), range_max=10.0)
        scan = lidar.scan_at(world, (x, y, th))
        for b, r in enumerate(scan.ranges[0]):
            a = th + scan.angles(0)[b]
            ray = shapely.LineString([(x, y), (x + 20 * math.cos(a), y + 20 * math.sin(a))])
            hit = ray.intersection(union.boundary)
            expected = 0.0 if hit.is_empty else shapely.Point(x, y).distance(hit)
            if expected > 10.0:
                expected = 0.0
            # the report's millimetre, and the circle as a 2048-gon (a grazing ray's error)
            assert r == pytest.approx(expected, abs=0.0006 + 0.0005), (trial, b)


def test_the_noise_has_the_datasheets_standard_deviation():
    far = Obstacles([wall((2.05, -3.0), (2.05, 3.0), 0.1)])
    near = Obstacles([wall((0.35, -0.02), (0.35, 0.02), 0.1)])
    lidar = Lidar("lds-01", mount=(0.0, 0.0, 0.2))
    far_r = np.array([lidar.scan_at(far, (0, 0, 0), index=j).ranges[0][0] for j in range(3000)])
    near_r = np.array([lidar.scan_at(near, (0, 0, 0), index=j).ranges[0][0] for j in range(3000)])
    # +-5 % of 2 m read as two sigma: 0.05 m; +-15 mm read as two sigma: 7.5 mm
    assert far_r.std() == pytest.approx(lidar.std(2.0), rel=0.06)
    assert lidar.std(2.0) == pytest.approx(0.05)
    assert far_r.mean() == pytest.approx(2.0, abs=3 * 0.05 / math.sqrt(3000))
    assert near_r.std() == pytest.approx(0.0075, rel=0.08)
    assert np.all(np.round(near_r * 1000) == near_r * 1000)  # whole millimetres


def test_lds01_conventions():
    lidar = Lidar("lds-01")
    scan = lidar.scan_at(Obstacles([circle((0.05, 0.0), 0.01)]), (0.0, 0.0, 0.0))
    assert scan.count[0] == 360 and scan.angle_min[0] == 0.0
    assert scan.increment[0] == pytest.approx(2 * math.pi / 360)
    assert (scan.range_min, scan.range_max) == (0.12, 3.5)
    # the post 0.08 m ahead of the lidar (0.032 behind the axle) is nearer than 0.12: 0, as
    # is every beam that meets nothing
    assert np.all(scan.ranges[0] == 0.0)


def test_lds02_conventions_and_its_varying_beam_count():
    lidar = Lidar("lds-02")
    room = regular_room(8, 1.0)
    scans = [lidar.scan_at(room, (0.0, 0.0, 0.0), index=j) for j in range(40)]
    counts = {int(s.count[0]) for s in scans}
    assert len(counts) > 3 and min(counts) >= 430 and max(counts) <= 490
    first = scans[0]
    assert (first.range_min, first.range_max) == (0.0, 100.0)
    assert 0.0 <= first.angle_min[0] < first.increment[0]
    assert np.all(np.isfinite(first.ranges[0][: first.count[0]]))
    empty = lidar.scan_at(Obstacles([circle((9.0, 0.0), 0.5)]), (0.0, 0.0, 0.0))
    assert np.all(np.isnan(empty.ranges[0][: empty.count[0]]))  # 8.4 m: beyond the unit's 8 m


def test_an_obstacle_lower_than_the_lidar_is_not_seen():
    low = Obstacles([box((1.0, 0.0), (0.2, 0.2), height=0.1)])
    tall = Obstacles([box((1.0, 0.0), (0.2, 0.2), height=0.3)])
    lidar = Lidar("lds-01", noise_std=0.0, mount=MOUNTS["burger"])  # 0.172 m up
    assert lidar.scan_at(low, (0, 0, 0)).ranges[0][0] == 0.0
    assert lidar.scan_at(tall, (0, 0, 0)).ranges[0][0] == pytest.approx(0.932, abs=0.0006)


def test_same_seed_same_scan_and_each_scan_its_own_noise():
    far = Obstacles([wall((2.05, -3.0), (2.05, 3.0), 0.1)])
    lidar = Lidar("lds-01")
    a = lidar.scan_at(far, (0, 0, 0), index=5, seed=1).ranges
    np.testing.assert_array_equal(a, lidar.scan_at(far, (0, 0, 0), index=5, seed=1).ranges)
    assert not np.array_equal(a, lidar.scan_at(far, (0, 0, 0), index=6, seed=1).ranges)
    assert not np.array_equal(a, lidar.scan_at(far, (0, 0, 0), index=5, seed=2).ranges)


@pytest.mark.parametrize(
    ("kwargs", "key"),
    [
        ({"preset": "lds-03"}, "preset"),
        ({"rate": 0.0}, "rate"),
        ({"rate": math.nan}, "rate"),
        ({"beams": 2}, "beams"),
        ({"beams": 360.5}, "beams"),
        ({"range_min": 4.0, "range_max": 3.0}, "range_min"),
        ({"noise_std": -0.01}, "noise_std"),
        ({"mount": (0.0, 0.0)}, "mount"),
        ({"no_return": "none"}, "no_return"),
        ({"log_every": 0}, "log_every"),
    ],
)
def test_bad_settings_name_the_key(kwargs, key):
    with pytest.raises(ParameterError, match=key):
        Lidar(**kwargs)


def _room_with_lidar(**lidar):
    from sourceseek.scenarios.scenario import Scenario, load_scenario

    data = load_scenario("tb3-room").model_dump(mode="json", exclude_none=True)
    data.pop("lidar")
    data["safety"] = {"enabled": False}  # (the layer would act on the scans: tested elsewhere)
    if lidar:
        data["lidar"] = lidar
    return Scenario(**data)


def test_a_run_keeps_its_scans_and_a_lidar_changes_nothing_else():
    plain = _room_with_lidar()
    seen = _room_with_lidar(preset="lds-01", log_every=2)
    ctl = plain.make_controller("robust")
    a = plain.simulate(ctl, duration=20.0)
    b = seen.simulate(ctl, duration=20.0)
    assert a.scans is None
    for name in a.signals:
        np.testing.assert_array_equal(a[name], b[name])
    # 5 Hz for 20 s: scans 0..100, every 2nd kept
    assert len(b.scans) == 51
    np.testing.assert_allclose(np.diff(b.scans.t), 0.4, atol=1e-9)
    # each kept scan is the one taken from the pose logged at its time
    i = 10
    k = int(np.argmin(np.abs(b.time - b.scans.t[i])))
    np.testing.assert_allclose(b.scans.pose[i], [b["x"][k], b["y"][k], b["theta"][k]])
    lidar = seen.lidar.build(seen.robot.build())
    again = lidar.scan_at(seen.built_obstacles(), tuple(b.scans.pose[i]), index=2 * i, seed=0)
    np.testing.assert_array_equal(again.ranges[0], b.scans.ranges[i, : again.count[0]])
    # every return lies on an obstacle's outline (within the noise)
    pts = b.scans.points(i)
    walls = seen.built_obstacles()
    assert len(pts) > 300
    assert np.median([abs(walls.clearance(*p)) for p in pts]) < 0.05


def test_a_scenario_lidar_is_checked_at_load():
    from sourceseek.errors import ScenarioError

    with pytest.raises((ScenarioError, ValueError), match="lidar"):
        _room_with_lidar(preset="lds-01", rate=-1.0)
    with pytest.raises((ScenarioError, ValueError), match="preset"):
        _room_with_lidar(preset="lds-9")
