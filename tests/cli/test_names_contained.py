"""Every name that becomes part of a file name goes through one rule: each command that writes
files, given hostile names, refuses with exit 2 and writes nothing outside ``--out``.
"""

import importlib.util
from pathlib import Path

import pytest
from typer.testing import CliRunner

from sourceseek.cli import app
from sourceseek.errors import SourceseekError
from sourceseek.output import check_name, file_in

runner = CliRunner()

HOSTILE = ["../../x", "/abs/x", "..", "a/b", "", " lead", "a" * 101, "-dash", "x\nz", "é"]

SCENARIO = """name = "{name}"
duration = 2.0
[field]
type = "light"
intensity = 0.152
center = [0.6, 0.4]
height = 0.4
[robot]
type = "differential"
preset = "burger"
start = [1.3, 0.85]
[controllers.gekf]
sample_time = 0.1
dither_frequency = 4.0
"""

SUITE = """name = "{name}"
runs = 1
designs = ["gekf"]
[base]
duration = 2.0
[base.field]
type = "light"
intensity = 0.152
center = [0.6, 0.4]
height = 0.4
[base.robot]
type = "differential"
preset = "burger"
start = [1.3, 0.85]
[families."{family}"]
"""


@pytest.mark.parametrize("name", HOSTILE)
def test_the_rule_refuses_every_hostile_name(name):
    with pytest.raises(SourceseekError, match="names the files written under --out"):
        check_name(name, "--study")


@pytest.mark.parametrize("name", ["a", "tb3-light", "x.y_z-1", "A" * 100])
def test_the_rule_keeps_good_names(name, tmp_path):
    assert check_name(name, "x") == name
    assert file_in(tmp_path, name, "best", suffix=".toml") == tmp_path / f"{name}-best.toml"


def _everything(root: Path) -> set[Path]:
    return set(root.rglob("*"))


def _refused_and_contained(args: list[str], root: Path, out: Path) -> None:
    before = _everything(root)
    res = runner.invoke(app, [*args, "--out", str(out)])
    assert res.exit_code == 2, res.output
    assert "Traceback" not in res.output
    assert "names the files written under --out" in " ".join(res.output.split()), res.output
    made = {p for p in _everything(root) - before if out not in p.parents and p != out}
    assert not made, made


@pytest.mark.parametrize("name", ["../../escaped", "/tmp/sourceseek-escaped-name", "a/b"])
@pytest.mark.parametrize("command", ["run", "compare", "sweep"])
def test_hostile_scenario_names_write_nothing_outside_out(name, command, tmp_path):
    work = tmp_path / "a" / "b"
    work.mkdir(parents=True)
    path = work / "s.toml"
    path.write_text(SCENARIO.format(name=name))
    extra = {
        "run": [],
        "compare": ["--runs", "1"],
        "sweep": ["-c", "gekf", "--grid", "objective_gain=1,2", "--runs", "1"],
    }[command]
    _refused_and_contained([command, str(path), *extra], tmp_path, work / "out")
    assert not Path("/tmp/sourceseek-escaped-name").exists()


@pytest.mark.parametrize(
    ("suite", "family"), [("../../escaped", "f"), ("ok", "../../escaped"), ("/tmp/x", "f")]
)
def test_hostile_suite_and_family_names_write_nothing_outside_out(suite, family, tmp_path):
    work = tmp_path / "a" / "b"
    work.mkdir(parents=True)
    path = work / "suite.toml"
    path.write_text(SUITE.format(name=suite, family=family))
    _refused_and_contained(["benchmark", str(path)], tmp_path, work / "out")


@pytest.mark.skipif(importlib.util.find_spec("optuna") is None, reason="needs the tune extra")
@pytest.mark.parametrize("study", ["../../../x", "/abs/path/x", "..", "a/b"])
def test_hostile_study_names_write_nothing_outside_out(study, tmp_path):
    work = tmp_path / "a" / "b"
    work.mkdir(parents=True)
    args = ["tune", "tb3-light", "-c", "gekf", "--trials", "1", "--study", study]
    _refused_and_contained(args, tmp_path, work / "out")
    assert not (work / "out").exists()
