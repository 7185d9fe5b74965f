"""A suite file of the wrong shape fails naming the key and the fix, never with a traceback."""

from __future__ import annotations

import re
import tomllib

import pytest
import tomli_w

from sourceseek.errors import SourceseekError
from sourceseek.scenarios.scenario import load_scenario
from sourceseek.studies.benchmark import load_suite


def _suite(**top) -> str:
    base = tomllib.loads(load_scenario("tb3-light").to_toml())
    return tomli_w.dumps({"base": base, "families": {"near": {}}, **top})


@pytest.mark.parametrize(
    ("text", "needle"),
    [
        ("[families]\nburger = 5\n", "families.burger must be a table ([families.burger])"),
        (_suite(designs="gekf"), "designs must be a list of design names"),
        (_suite(designs=[]), "designs must be a list of design names"),
        (_suite(designs=[1]), "designs must be a list of design names"),
        (_suite(designs=["gekff"]), "unknown controller 'gekff'"),
        ("base = 3\n[families.near]\n", "[base] must be a table"),
    ],
)
def test_a_suite_of_the_wrong_shape_is_refused_naming_the_key(tmp_path, text, needle):
    path = tmp_path / "suite.toml"
    path.write_text(text)
    with pytest.raises(SourceseekError, match=re.escape(needle)):
        load_suite(path)


def test_a_suite_of_the_right_shape_loads(tmp_path):
    path = tmp_path / "suite.toml"
    path.write_text(_suite(designs=["gekf", "robust"], runs=3))
    suite = load_suite(path)
    assert suite.designs == ("gekf", "robust") and list(suite.families) == ["near"]


def test_a_familys_vary_adds_to_the_bases_and_its_own_settings_hold_still(tmp_path):
    base = tomllib.loads(load_scenario("tb3-light").to_toml())
    base["vary"] = {"field.height": [0.2, 0.8], "noise.std": [0.001, 0.01]}
    families = {
        "more": {"vary": {"sensor.delay": {"choices": [1, 2]}}},  # the base's, and a delay
        "other": {"vary": {"field.height": {"choices": [0.5, 0.6]}}},  # its own range
        "held": {"field": {"height": 0.33}},  # set in its tables: no longer drawn
    }
    path = tmp_path / "suite.toml"
    path.write_text(tomli_w.dumps({"base": base, "families": families}))
    fams = load_suite(path).families
    more = [fams["more"].world(k) for k in range(40)]
    assert {w.sensor.delay for w in more} == {1, 2}
    assert len({w.field.height for w in more}) == 40 and len({w.noise.std for w in more}) == 40
    assert all(0.2 <= w.field.height <= 0.8 for w in more)
    other = [fams["other"].world(k) for k in range(40)]
    assert {w.field.height for w in other} == {0.5, 0.6} and len({w.noise.std for w in other}) == 40
    held = [fams["held"].world(k) for k in range(40)]
    assert {w.field.height for w in held} == {0.33} and len({w.noise.std for w in held}) == 40
