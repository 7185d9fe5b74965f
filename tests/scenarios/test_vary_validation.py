"""``[vary]`` is checked as a whole at load: every choice as a fixed value would be, ranges at
their ends and inside, pairs of keys at their corners; a draw that is still bad is an error
naming the seed, never a traceback.
"""

import math
import tomllib

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from sourceseek.errors import ScenarioError, SourceseekError
from sourceseek.scenarios import variation
from sourceseek.scenarios.scenario import load_scenario, parse_scenario

BASE = tomllib.loads(load_scenario("tb3-light").to_toml())
FENCED = {**BASE, "fence": {"box": [-1.0, -1.0, 3.0, 3.0]}}


def _load(vary, base=BASE):
    return parse_scenario({**base, "vary": vary}, "case")


@pytest.mark.parametrize(
    ("vary", "named"),
    [
        ({"noise.std": {"choices": [0.004, "x", 0.005]}}, "vary.noise.std = 'x'"),
        ({"noise.std": {"choices": [0.004, math.nan, 0.005]}}, "vary.noise.std = nan"),
        ({"robot.preset": {"choices": ["burger", "bogus", "waffle_pi"]}}, "'bogus'"),
        ({"controllers.gekf.objective_gain": {"choices": [1.0, -2.0, 3.0]}}, "= -2.0"),
        ({"name": {"choices": ["a", "../b", "c"]}}, "'../b'"),
        ({"seed": [0, 5]}, "give an integer key {choices"),
        ({"start_distance": {"choices": [1.0, -0.5]}}, "vary.start_distance: -0.5"),
        ({"sensor.range.0": [0.0, 0.5], "sensor.range.1": [0.3, 1.0]}, "with vary.sensor.range"),
    ],
)
def test_a_bad_middle_choice_or_a_clash_fails_at_load_naming_it(vary, named):
    with pytest.raises(ScenarioError) as err:
        _load(vary)
    assert named in str(err.value)


def test_a_fence_box_that_can_invert_fails_at_load():
    with pytest.raises(ScenarioError, match=r"vary.fence.box.0 = 0.5 with vary.fence.box.2 = 0.0"):
        _load({"fence.box.0": [-1.0, 0.5], "fence.box.2": [0.0, 2.0]}, FENCED)


def test_ranges_that_cannot_clash_load_and_draw():
    fam = _load(
        {"sensor.range.0": [0.0, 0.2], "sensor.range.1": [0.3, 1.0], "seed": {"choices": [1, 2]}}
    )
    worlds = [fam.world(k) for k in range(20)]
    assert all(w.sensor.range[0] < w.sensor.range[1] for w in worlds)
    assert {w.seed for w in worlds} == {1, 2}


def test_trial_draws_cover_every_choice_and_every_corner():
    draws = variation.trial_draws({"a": {"choices": [1, 2, 3]}, "b": [0.0, 1.0]})
    alone = [d for d in draws if len(d) == 1]
    assert [d["a"] for d in alone if "a" in d] == [1, 2, 3]
    assert [d["b"] for d in alone if "b" in d] == [0.0, pytest.approx(0.618034), 1.0]
    corners = {(d["a"], d["b"]) for d in draws if len(d) == 2}
    assert corners == {(a, b) for a in (1, 2, 3) for b in (0.0, 1.0)}


def test_past_the_budget_only_pairs_within_a_table_are_tried():
    vary = {f"t{i}.k": [0.0, 1.0] for i in range(3)} | {"t0.j": [0.0, 1.0]}
    pairs = [d for d in variation.trial_draws(vary, budget=4) if len(d) == 2]
    assert {tuple(sorted(d)) for d in pairs} == {("t0.j", "t0.k")}


def test_a_draw_that_is_still_bad_names_the_seed(monkeypatch):
    monkeypatch.setattr(variation, "trial_draws", lambda vary: [])
    fam = _load({"sensor.range.0": [0.0, 0.5], "sensor.range.1": [0.3, 1.0]})
    bad = None
    for seed in range(50):
        try:
            fam.world(seed)
        except ScenarioError as exc:
            bad = (seed, str(exc))
            break
    assert bad is not None
    assert f"seed {bad[0]}" in bad[1] and "vary.sensor.range.0 = " in bad[1]


KEYS = [
    "noise.std",
    "sensor.range.0",
    "sensor.range.1",
    "robot.preset",
    "field.height",
    "field.intensity",
    "controllers.gekf.objective_gain",
    "start_distance",
    "heading",
    "seed",
    "nosuch.key",
]
VALUES = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True, width=32),
    st.integers(-3, 3),
    st.sampled_from(["burger", "waffle_pi", "bogus", "../x", ""]),
    st.booleans(),
)
SPEC = st.one_of(
    st.lists(st.floats(-2, 3, allow_nan=False), min_size=2, max_size=2),
    st.fixed_dictionaries({"choices": st.lists(VALUES, min_size=0, max_size=4)}),
    st.fixed_dictionaries(
        {"low": st.floats(-1, 2), "high": st.floats(-1, 3), "log": st.booleans()}
    ),
    VALUES,
)


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.dictionaries(st.sampled_from(KEYS), SPEC, min_size=1, max_size=4))
def test_any_vary_table_is_refused_at_load_or_draws_valid_worlds(vary):
    try:
        fam = _load(vary)
    except SourceseekError:
        return
    for seed in range(8):
        w = fam.world(seed)  # pairwise constraints only: every accepted table draws cleanly
        assert w.sensor.range[0] < w.sensor.range[1]
        assert w.noise.std >= 0 and math.isfinite(w.built_field().value([0.0, 0.0]))
