"""The grid sweep: every point on the same seeds, scored as the tuner scores, and bad grids."""

import json

import pytest
from typer.testing import CliRunner

from sourceseek.cli import app
from sourceseek.errors import SourceseekError
from sourceseek.studies.batch import make_specs, run_batch
from sourceseek.studies.scoring import load_target, score
from sourceseek.studies.sweep import parse_axis, sweep

runner = CliRunner()


def test_each_point_scores_as_its_own_batch():
    target = load_target("tb3-light")
    axes = [parse_axis("objective_gain=2,8", "gekf"), parse_axis("turn_rate=0.6", "gekf")]
    res = sweep(target, "gekf", axes, runs=3)
    assert res.points == [
        {"objective_gain": 2, "turn_rate": 0.6},
        {"objective_gain": 8, "turn_rate": 0.6},
    ]
    sc = target.families["tb3-light"]
    for p, s in zip(res.points, res.scores, strict=True):
        alone = run_batch(sc, make_specs(["gekf"], range(3), {"": p}))
        for r in alone:
            r.family = "tb3-light"
        assert s == score(alone, target, "reach")
    # the gain matters on this light: tb3-light's own 4 reaches, 8 overshoots (measured)
    assert res.scores[0].reach_rate > res.scores[1].reach_rate


@pytest.mark.parametrize(
    ("text", "says"),
    [
        ("gain=1,2", "gekf has no parameter 'gain'"),
        ("objective_gain=", "expected NAME=V1,V2"),
        ("objective_gain=1,1", "given twice"),
    ],
)
def test_bad_axes(text, says):
    with pytest.raises(SourceseekError) as exc:
        parse_axis(text, "gekf")
    assert says in str(exc.value)


def test_a_refused_value_fails_before_any_run():
    target = load_target("tb3-light")
    with pytest.raises(SourceseekError, match="objective_gain=-1"):
        sweep(target, "gekf", [parse_axis("objective_gain=1,-1", "gekf")], runs=2)


def test_cli_sweep_one_axis_writes_a_line_plot_and_json(tmp_path):
    out = tmp_path / "figs"
    res = runner.invoke(
        app,
        [
            "sweep",
            "tb3-light",
            "-c",
            "durr",
            "--grid",
            "amplitude=0.05,0.1",
            "--runs",
            "2",
            "--out",
            str(out),
            "--json",
            str(tmp_path / "s.json"),
        ],
    )
    assert res.exit_code == 0, res.output
    assert (out / "sweep-tb3-light-durr.png").exists()
    data = json.loads((tmp_path / "s.json").read_text())
    assert [p["params"] for p in data["points"]] == [{"amplitude": 0.05}, {"amplitude": 0.1}]
    assert all(p["runs"] == 2 for p in data["points"])


def test_cli_sweep_bad_input_exits_2(tmp_path):
    res = runner.invoke(
        app,
        ["sweep", "tb3-light", "-c", "durr", "--grid", "nosuch=1,2", "--out", str(tmp_path / "o")],
    )
    assert res.exit_code == 2 and "no parameter 'nosuch'" in res.output
    assert not (tmp_path / "o").exists()
