"""Every batch command takes a scenario whose sensor is several samples late (their warm-up
run, one sample long, used to refuse it: "at most the run's 1 samples").
"""

from __future__ import annotations

import importlib.util
import re
import tomllib

import pytest
import tomli_w
from typer.testing import CliRunner

from sourceseek.cli import app
from sourceseek.scenarios.scenario import load_scenario, parse_scenario
from sourceseek.studies.batch import make_specs, run_batch

DELAY = 3


def _delayed() -> dict:
    data = tomllib.loads(load_scenario("tb3-light").to_toml())
    data["name"] = "tb3-light-delayed"
    data["duration"] = 4.0
    data.setdefault("sensor", {})["delay"] = DELAY
    return data


@pytest.fixture()
def delayed_file(tmp_path):
    path = tmp_path / "delayed.toml"
    path.write_text(tomli_w.dumps(_delayed()))
    return path


def test_a_batch_runs_a_delayed_sensor_as_single_runs_do():
    sc = parse_scenario(_delayed())
    runs = run_batch(sc, make_specs(["durr"], [1, 2]), workers=1)
    for r in runs:
        single = sc.simulate(sc.make_controller("durr"), seed=r.spec.seed)
        assert r.metrics.final_distance_m == single.metrics.final_distance_m


@pytest.mark.parametrize(
    "command",
    [
        ["compare", "{file}", "-c", "durr", "--runs", "2"],
        pytest.param(
            ["tune", "{file}", "-c", "durr", "--trials", "2", "--runs-per-trial", "1"],
            marks=pytest.mark.skipif(
                importlib.util.find_spec("optuna") is None, reason="needs the [tune] extra"
            ),
        ),
        ["sweep", "{file}", "-c", "durr", "--grid", "turn_rate=0.5,1.0", "--runs", "1"],
        ["benchmark", "{suite}", "-c", "durr", "--runs", "1"],
    ],
    ids=lambda c: c[0],
)
def test_every_batch_command_takes_a_delayed_sensor(tmp_path, delayed_file, command):
    suite = tmp_path / "suite.toml"
    suite.write_text(tomli_w.dumps({"base": _delayed(), "families": {"near": {}}}))
    args = [a.format(file=delayed_file, suite=suite) for a in command]
    out = tmp_path / "out"
    res = CliRunner().invoke(app, [*args, "--no-plot", "--out", str(out)])
    assert res.exit_code == 0, res.output
    assert not re.search(r"sensor\.delay", res.output)
