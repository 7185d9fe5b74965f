"""Furniture placed per seed, and the redraws of worlds that put an obstacle on the start or the
source or wall the source off.
"""

from __future__ import annotations

import math

import pytest

from sourceseek.errors import ScenarioError
from sourceseek.scenarios.scenario import load_scenario, parse_scenario
from sourceseek.studies.benchmark import family_stats, load_suite, run_suite


def _room(**over):
    data = load_scenario("tb3-room").model_dump(mode="json", exclude_none=True)
    data.update(over)
    return parse_scenario(data)


SCATTER = {"count": 5, "area": [0.3, 0.3, 3.7, 2.7], "size": [0.1, 0.5], "keep_clear": 0.15}


def test_pieces_are_placed_per_seed_clear_of_the_start_and_the_source():
    family = _room(scatter=SCATTER)
    assert family.family
    fixed = len(family.built_obstacles())
    worlds = [family.world(seed) for seed in range(8)]
    radius = family.robot.build().radius
    for seed, w in enumerate(worlds):
        pieces = w.built_obstacles().items[fixed:]
        assert len(pieces) == 5
        assert w.scatter is None and not w.family  # the world holds its pieces, no recipe
        src = w.source_at_start()
        from sourceseek.world.obstacles import Obstacles

        placed = Obstacles(pieces)
        assert placed.clearance(*w.robot.start) >= radius + 0.15 - 1e-12
        assert placed.clearance(float(src[0]), float(src[1])) >= radius + 0.15 - 1e-12
        assert math.isfinite(w.time_bound())
        again = family.world(seed)  # the same seed, the same room
        assert again.model_dump() == w.model_dump() and again.redraws == w.redraws
    assert worlds[0].model_dump() != worlds[1].model_dump()


def test_a_crowded_area_is_redrawn_and_counted():
    # big pieces in a small area round the start: most draws hit it
    crowded = {**SCATTER, "count": 3, "area": [2.2, 0.7, 3.0, 1.3], "size": [0.2, 0.3]}
    family = _room(scatter=crowded)
    redraws = [family.world(seed).redraws for seed in range(5)]
    assert sum(redraws) > 0
    hopeless = {**SCATTER, "count": 1, "area": [2.55, 0.95, 2.65, 1.05], "size": [0.3, 0.4]}
    with pytest.raises(ScenarioError, match="no place for a piece"):
        _room(scatter=hopeless).world(0)


def test_a_start_drawn_outside_the_room_is_drawn_again():
    # any bearing from the lamp at (1, 2): many starts 2 m away are outside the 4 x 3 m room
    family = _room(vary={"start_distance": [1.5, 2.0]})
    for seed in range(10):
        w = family.world(seed)
        x, y = w.robot.start
        assert 0.05 < x < 3.95 and 0.05 < y < 2.95
        assert math.isfinite(w.time_bound())
    assert sum(family.world(seed).redraws for seed in range(10)) > 0


def test_the_count_varies_like_any_other_key():
    family = _room(scatter=SCATTER, vary={"scatter.count": {"choices": [1, 6]}})
    fixed = len(family.built_obstacles())
    counts = {len(family.world(s).built_obstacles()) - fixed for s in range(12)}
    assert counts == {1, 6}


@pytest.mark.parametrize(
    ("bad", "needle"),
    [
        ({"area": [1.0, 0.0, 0.5, 2.0]}, "area"),
        ({"size": [0.5, 0.1]}, "size"),
        ({"count": -1}, "count"),
        ({"kinds": ["sofa"]}, "kinds"),
    ],
)
def test_bad_scatter_is_refused_at_load(bad, needle):
    with pytest.raises(ScenarioError, match=needle):
        _room(scatter={**SCATTER, **bad})


def test_the_clutter_suite_counts_its_redraws_and_bounds_by_the_path():
    su = load_suite("clutter")
    assert set(su.families) == {"furniture", "lamp-behind-box", "two-rooms"}
    res = run_suite(su, ["gekf"], runs=4, families=["lamp-behind-box", "furniture"])
    for fam, runs in res.runs.items():
        sc = su.families[fam]
        for r in runs:
            w = sc.world(r.spec.seed)
            assert r.redraws == w.redraws
            # the bound is the path's, never shorter than the straight line's
            assert r.bound_s == pytest.approx(w.time_bound())
            assert r.bound_s >= w.straight_line_bound() - 1e-12
    st = family_stats("furniture", "gekf", res.runs["furniture"], 0.1)
    assert st.redraws == sum(r.redraws for r in res.runs["furniture"])
    # the box stands on the straight line: every path goes round it
    assert all(
        r.bound_s > 1.04 * su.families["lamp-behind-box"].world(r.spec.seed).straight_line_bound()
        for r in res.runs["lamp-behind-box"]
    )
