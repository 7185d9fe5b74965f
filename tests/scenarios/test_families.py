"""Scenario families ([vary]) and benchmark suites: deterministic draws, starts relative to the
source, load-time checks of every range, the suite's figures and its JSON.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from typer.testing import CliRunner

from sourceseek.cli import app
from sourceseek.errors import ScenarioError
from sourceseek.scenarios.scenario import load_scenario, parse_scenario
from sourceseek.sim.metrics import Metrics
from sourceseek.studies.batch import RunSpec, RunSummary
from sourceseek.studies.benchmark import (
    builtin_suites,
    false_stop,
    family_stats,
    load_suite,
    run_suite,
)


def _family(**vary):
    data = load_scenario("tb3-light").model_dump(mode="json", exclude_none=True)
    data["vary"] = vary or {
        "start_distance": [0.5, 2.0],
        "field.height": [0.2, 0.8],
        "robot.preset": {"choices": ["burger", "waffle_pi"]},
        "noise.std": {"low": 0.001, "high": 0.01, "log": True},
    }
    return parse_scenario(data)


def test_a_seed_fixes_the_world_and_the_start_is_relative_to_the_source():
    fam = _family()
    a, b, c = fam.world(7), fam.world(7), fam.world(8)
    assert a == b and a != c
    for k in range(30):
        w = fam.world(k)
        assert 0.5 <= w.start_distance() <= 2.0
        assert 0.2 <= w.field.height <= 0.8 and 0.001 <= w.noise.std <= 0.01
        assert w.robot.preset in ("burger", "waffle_pi") and not w.family
    heights = [fam.world(k).field.height for k in range(200)]
    assert 0.45 < np.mean(heights) < 0.55  # uniform on [0.2, 0.8]
    stds = np.log([fam.world(k).noise.std for k in range(200)])
    assert abs(np.mean(stds) - 0.5 * (math.log(0.001) + math.log(0.01))) < 0.2  # log-uniform


def test_same_seed_same_run_bit_for_bit():
    fam = _family()
    w = fam.world(3)
    r1 = w.simulate(w.make_controller("robust"), seed=3, duration=10.0)
    r2 = fam.simulate(fam.world(3).make_controller("robust"), seed=3, duration=10.0)
    np.testing.assert_array_equal(r1["x"], r2["x"])


def test_straight_line_bound_uses_the_drawn_robot():
    fam = _family(start_distance=[1.0, 1.5], **{"robot.preset": {"choices": ["waffle_pi"]}})
    w = fam.world(0)
    assert w.straight_line_bound() == pytest.approx(w.start_distance() / 0.26)


@pytest.mark.parametrize(
    ("vary", "needle"),
    [
        (
            {"field.height": [0.8, 0.2]},
            "vary.field.height: the range [0.8, 0.2] is empty or inverted",
        ),
        ({"field.height": [0.5, 0.5]}, "empty or inverted"),
        ({"field.height": [-1.0, 0.5]}, "vary.field.height = -1.0 gives an invalid scenario"),
        ({"noise.std": {"low": 0.0, "high": 0.1, "log": True}}, "log-uniform range needs low > 0"),
        (
            {"field.components.0.peak": [0.1, 1.0]},
            "vary.field.components.0.peak = 0.1 gives an invalid",
        ),
        ({"field.hieght": [0.2, 0.8]}, "vary.field.hieght = 0.2 gives an invalid scenario"),
        ({"robot.preset": {"choices": []}}, "choices must be a non-empty list"),
        ({"start_bearing": [0.0, 1.0]}, "vary.start_bearing: needs vary.start_distance"),
        ({"start_distance": [0.0, 1.0]}, "vary.start_distance: 0.0 must be > 0 m"),
        ({"noise.std": "wide"}, "expected [low, high]"),
    ],
)
def test_bad_ranges_fail_at_load_naming_the_key(vary, needle):
    with pytest.raises(ScenarioError) as exc:
        _family(**vary)
    assert needle in str(exc.value)


def test_bad_range_is_exit_2_on_the_command_line(tmp_path):
    sc = load_scenario("tb3-light").to_toml() + '\n[vary]\n"field.height" = [0.8, 0.2]\n'
    path = tmp_path / "bad.toml"
    path.write_text(sc)
    res = CliRunner().invoke(app, ["run", str(path), "--no-plot"])
    assert res.exit_code == 2 and "vary.field.height" in res.output


def test_show_prints_the_vary_table():
    res = CliRunner().invoke(app, ["show", "tb3-light"])
    assert res.exit_code == 0 and "[vary]" not in res.output  # a plain scenario has none
    fam = _family()
    assert "[vary]" in fam.to_toml() and "start_distance" in fam.to_toml()


def _summary(reached, stopped, final):
    m = Metrics(
        10.0 if reached else None, final, 5.0 if stopped else None, final, 1.0, reached, stopped
    )
    return RunSummary(RunSpec("robust", 0), m, None, 1.0, 4.0, "f")


def test_family_figures_hand_computed():
    runs = [
        _summary(True, True, 0.05),
        _summary(False, True, 0.5),
        _summary(False, False, 0.3),
        _summary(True, False, 0.08),
    ]
    st = family_stats("f", "robust", runs, radius=0.1)
    assert (st.reach_rate, st.stop_rate, st.false_stop_rate) == (0.5, 0.5, 0.25)
    assert st.median_time_ratio == pytest.approx(10.0 / 4.0)
    assert st.median_final_distance_m == pytest.approx(0.19)
    assert false_stop(runs[1], 0.1) and not false_stop(runs[0], 0.1)


def test_builtin_suites_load_and_write_their_solvability_notes():
    assert set(builtin_suites()) >= {"rooms", "plumes", "quadratic"}
    for name in builtin_suites():
        su = load_suite(name)
        assert su.families and "olvable" in su.notes
        for fam in su.families.values():
            assert fam.family and "robust" in fam.controllers


def test_small_suite_runs_and_writes_the_json_schema(tmp_path):
    suite = tmp_path / "tiny.toml"
    suite.write_text("""
name = "tiny"
runs = 3
designs = ["robust", "durr"]
[base]
duration = 30.0
clock = "sampled"
metric_radius = 0.1
[base.field]
type = "light"
intensity = 0.15
height = 0.4
[base.robot]
type = "differential"
[base.controllers.robust]
sample_time = 0.1
[base.controllers.durr]
sample_time = 0.1
dither_frequency = 4.0
objective_gain = 4.0
turn_rate = 0.6
amplitude = 0.1
[base.vary]
start_distance = [0.3, 0.8]
[families.a]
description = "a"
""")
    res = run_suite(load_suite(suite))
    assert [(s.family, s.design, s.runs) for s in res.stats] == [
        ("a", "robust", 3),
        ("a", "durr", 3),
    ]
    out = tmp_path / "b.json"
    cli = CliRunner().invoke(
        app, ["benchmark", str(suite), "--runs", "2", "--json", str(out), "--out", str(tmp_path)]
    )
    assert cli.exit_code == 0, cli.output
    data = json.loads(out.read_text())["suites"][0]
    run = data["runs"][0]
    assert run["family"] == "a" and 0.3 <= run["start_distance_m"] <= 0.8
    assert run["bound_s"] == pytest.approx(run["start_distance_m"] / 0.22)
    assert {"controller", "seed", "metrics"} <= set(run)
    assert (tmp_path / "benchmark-tiny.png").exists()


def test_unknown_suite_is_exit_2():
    res = CliRunner().invoke(app, ["benchmark", "kitchen", "--no-plot"])
    assert res.exit_code == 2 and "unknown suite 'kitchen'" in res.output
