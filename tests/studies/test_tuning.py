"""The tuner: declared search ranges, the loss, studies that resume, and what bad input gets."""

import contextlib
import json
import os
import signal
import sqlite3
import subprocess
import sys
import time
import tomllib
import warnings

import numpy as np
import pytest
import yaml
from typer.testing import CliRunner

from sourceseek.cli import app
from sourceseek.designs import REGISTRY
from sourceseek.errors import SourceseekError
from sourceseek.ros.config import parse_seek_config
from sourceseek.sim.metrics import Metrics
from sourceseek.studies.batch import RunSpec, RunSummary
from sourceseek.studies.scoring import load_target, score
from sourceseek.studies.tuning import (
    SearchParam,
    declared_space,
    parse_param,
    tune,
)

optuna = pytest.importorskip("optuna")
runner = CliRunner()


@pytest.mark.parametrize("design", list(REGISTRY))
@pytest.mark.parametrize("dt", [0.01, 0.1])
def test_every_declared_range_is_valid_at_both_ends(design, dt):
    cls = REGISTRY[design]
    space = declared_space(design, dt)
    assert space, f"{design} declares no search range"
    for p in space:
        assert p.low < p.high and (p.low > 0 or not p.log)
        for v in (p.low, p.high):
            params = {"sample_time": dt, p.name: int(v) if p.integer else v}
            if p.name != "dither_frequency" and "dither_frequency" in cls.Params.model_fields:
                params = {"dither_frequency": 0.5 / dt, **params}
            with warnings.catch_warnings():
                warnings.simplefilter("error")  # and a declared dither range never aliases
                cls(**params)  # raises if a declared end is outside the parameter's limits


def test_per_sample_ranges_scale_with_the_sample_time():
    fast = {p.name: p for p in declared_space("gekf", 0.01)}["dither_frequency"]
    slow = {p.name: p for p in declared_space("gekf", 0.1)}["dither_frequency"]
    assert (fast.low, fast.high) == pytest.approx((10.0, 150.0))
    assert (slow.low, slow.high) == pytest.approx((1.0, 15.0))


def test_parse_param_ranges_and_choices():
    assert parse_param("objective_gain=0.1:10:log", "gekf") == SearchParam(
        "objective_gain", 0.1, 10.0, True
    )
    assert parse_param("substeps=5:40", "gekf") == SearchParam("substeps", 5, 40, False, True)
    assert parse_param("stop_mode=rearm,latch", "gekf").choices == ("rearm", "latch")


@pytest.mark.parametrize(
    ("text", "says"),
    [
        ("gain=1:2", "gekf has no parameter 'gain'; its parameters: substeps"),
        ("objective_gain=5:1", "empty or inverted"),
        ("objective_gain=2:2", "empty or inverted"),
        ("objective_gain=0:2:log", "LOW > 0"),
        ("objective_gain=a:b", "must be numbers"),
        ("objective_gain=1:inf", "finite"),
        ("objective_gain", "expected NAME=LOW:HIGH"),
        ("stop_mode=rearm", "at least two choices"),
    ],
)
def test_parse_param_refuses(text, says):
    with pytest.raises(SourceseekError) as exc:
        parse_param(text, "gekf")
    assert says in str(exc.value)


def _summary(reached, t=None, final=0.01, stopped=True, bound=10.0, family="f"):
    m = Metrics(
        t if reached else None, final, 1.0 if stopped else None, final, 1.0, reached, stopped
    )
    return RunSummary(RunSpec("gekf", 0), m, None, 1.0, bound, family)


def test_reach_loss_by_hand():
    target = type("T", (), {"radius": {"f": 0.1}, "duration": {"f": 100.0}})()
    runs = [
        _summary(True, 20.0),  # ratio 2
        _summary(True, 60.0),  # ratio 6
        _summary(False, final=0.5, stopped=True),  # a false stop (0.5 > 2 x 0.1)
        _summary(False, final=0.15, stopped=False),  # a miss, still moving
    ]
    s = score(runs, target, "reach")
    # reach 1/2, false stops 1/4, median ratio 4: 0.5 + 0.25 + (4 / 14) / 5
    assert s.loss == pytest.approx(0.5 + 0.25 + (4 / 14) / 5)
    assert (s.reach_rate, s.false_stop_rate, s.median_time_ratio) == (0.5, 0.25, 4.0)
    # time: ratios 2, 6 and 100 / 10 twice for the misses -> median (6 + 10) / 2
    assert score(runs, target, "time").loss == pytest.approx(8.0)
    assert score(runs, target, "distance").loss == pytest.approx((0.01 + 0.15) / 2)


def test_reach_comes_first():
    """One more run reached is worth more than any time gain."""
    target = type("T", (), {"radius": {"f": 0.1}, "duration": {"f": 100.0}})()
    slow_more = [_summary(True, 990.0)] * 3 + [_summary(False, stopped=False, final=1.0)]
    fast_fewer = [_summary(True, 10.0)] * 2 + [_summary(False, stopped=False, final=1.0)] * 2
    assert score(slow_more, target, "reach").loss < score(fast_fewer, target, "reach").loss


def test_tune_starts_from_the_users_setting_and_never_returns_worse(tmp_path):
    target = load_target("tb3-light")
    res = tune(target, "durr", trials=4, runs_per_trial=4, sampler="random", chunks=2)
    first = res.study.trials[0]
    sc = target.families["tb3-light"]
    for name, v in first.params.items():  # trial 0 is the scenario's own setting
        assert v == pytest.approx(sc.controllers["durr"].get(name, v))
    done = [t for t in res.study.trials if t.value is not None]
    assert res.best_score.loss == min(t.value for t in done) <= first.value
    assert res.trials_done == 4


def test_hopeless_trials_are_pruned_after_a_partial_batch():
    """The median pruner on the partial batches: a pruned trial ran fewer than all its
    seeds, and its loss at the step it stopped was above the median of the complete trials
    before it at that step.
    """
    res = tune(
        load_target("tb3-light-anywhere"), "durr", trials=20, runs_per_trial=8, sampler="random"
    )
    trials = res.study.trials
    pruned = [t for t in trials if t.state == optuna.trial.TrialState.PRUNED]
    assert pruned and len(pruned) < len(trials)
    for t in pruned:
        step = max(t.intermediate_values)
        assert t.user_attrs["score"]["runs"] == 2 * (step + 1) < 8  # 4 chunks of 2 seeds
        done = optuna.trial.TrialState.COMPLETE
        before = [u.intermediate_values[step] for u in trials[: t.number] if u.state == done]
        assert t.intermediate_values[step] > np.median(before)
    assert res.trials_done == 20  # pruned trials count towards --trials


def test_outputs_load_back(tmp_path):
    from sourceseek.studies.tuning import write_outputs

    target = load_target("tb3-light")
    res = tune(
        target,
        "gekf",
        trials=3,
        runs_per_trial=3,
        sampler="random",
        space=[parse_param("objective_gain=1:8", "gekf"), parse_param("turn_rate=0.3:1", "gekf")],
    )
    paths = write_outputs(res, tmp_path, "t", plots=True)
    assert {p.name for p in paths} >= {"t-best.toml", "t-best.yaml", "t.json", "t-history.png"}
    section = tomllib.loads((tmp_path / "t-best.toml").read_text())["controllers"]["gekf"]
    assert section["objective_gain"] == pytest.approx(res.best_params["objective_gain"])
    assert section["sample_time"] == 0.1  # the scenario's own section, tuned values in it
    target.families["tb3-light"].make_controller("gekf", **section)
    ros = yaml.safe_load((tmp_path / "t-best.yaml").read_text())["design"]
    assert ros.pop("name") == "gekf"
    REGISTRY["gekf"](**ros)
    parse_seek_config({"design": {"name": "gekf", **ros}})  # the node's file takes it as is
    summary = json.loads((tmp_path / "t.json").read_text())
    assert len(summary["trials"]) == 3 and summary["best_params"] == res.best_params


def test_a_study_in_storage_continues(tmp_path):
    url = f"sqlite:///{tmp_path / 'study.db'}"
    target = load_target("tb3-light")
    kw = dict(runs_per_trial=2, storage=url, study_name="s", sampler="random", chunks=1)
    tune(target, "durr", trials=2, **kw)
    res = tune(target, "durr", trials=5, **kw)  # three more, not five
    assert res.trials_done == 5
    assert [t.number for t in res.study.trials] == [0, 1, 2, 3, 4]
    with pytest.raises(SourceseekError, match="tunes durr on tb3-light"):
        tune(target, "durr", trials=6, **{**kw, "runs_per_trial": 3})


def _finished_trials(db):
    """Finished trials in a study file, read only: opening it through optuna while the tuner
    creates it would race the tuner's schema creation.
    """
    if not db.exists():
        return 0
    try:
        with contextlib.closing(sqlite3.connect(f"file:{db}?mode=ro", uri=True)) as con:
            q = "SELECT COUNT(*) FROM trials WHERE state IN ('COMPLETE', 'PRUNED', 'FAIL')"
            return con.execute(q).fetchone()[0]
    except sqlite3.Error:  # the tables are not there yet
        return 0


def _tune_command(url, out, *extra):
    return [
        sys.executable,
        "-m",
        "sourceseek.cli",
        "tune",
        "tb3-light",
        "-c",
        "durr",
        "--runs-per-trial",
        "2",
        "--storage",
        url,
        "--study",
        "s",
        "--no-plot",
        "--sampler",
        "random",
        "--out",
        str(out),
        *extra,
    ]


def test_two_processes_share_one_new_study(tmp_path):
    # both start on a storage that does not exist yet: they race to create its tables
    url = f"sqlite:///{tmp_path / 'shared.db'}"
    procs = [
        subprocess.Popen(
            _tune_command(url, tmp_path / f"out{i}", "--trials", "4"),
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
        )
        for i in range(2)
    ]
    for p in procs:
        _, err = p.communicate(timeout=180)
        assert p.returncode == 0, err.decode()
    st = optuna.load_study(study_name="s", storage=url)
    finished = [t for t in st.trials if t.state.is_finished()]
    assert len(finished) >= 4  # each stops at 4 finished trials, counting the other's
    assert len({t.number for t in finished}) == len(finished)


def test_ctrl_c_then_restart_continues_from_the_last_trial(tmp_path):
    db = tmp_path / "study.db"
    url = f"sqlite:///{db}"
    cmd = _tune_command(url, tmp_path / "out")
    proc = subprocess.Popen(
        [*cmd, "--trials", "400"], stdout=subprocess.PIPE, stderr=subprocess.PIPE
    )
    deadline = time.monotonic() + 120
    done = 0
    while time.monotonic() < deadline and done < 3:
        time.sleep(0.5)
        done = _finished_trials(db)
    assert done >= 3, proc.communicate()
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err.decode()
    assert b"run the same command again" in err
    st = optuna.load_study(study_name="s", storage=url)
    finished = [
        t
        for t in st.trials
        if t.state in (optuna.trial.TrialState.COMPLETE, optuna.trial.TrialState.PRUNED)
    ]
    n = len(finished)
    assert (tmp_path / "out" / "tune-s-best.toml").exists()  # what was done is written
    again = subprocess.run([*cmd, "--trials", str(n + 2)], capture_output=True, timeout=120)
    assert again.returncode == 0, again.stderr.decode()
    st = optuna.load_study(study_name="s", storage=url)
    finished2 = [
        t
        for t in st.trials
        if t.state in (optuna.trial.TrialState.COMPLETE, optuna.trial.TrialState.PRUNED)
    ]
    assert len(finished2) == n + 2
    assert max(t.number for t in finished2) > max(t.number for t in finished)


@pytest.mark.parametrize(
    ("args", "says"),
    [
        (["--params", "nosuch=1:2"], "has no parameter 'nosuch'"),
        (["--params", "objective_gain=5:1"], "empty or inverted"),
        (["--params", "objective_gain=-1:2"], "refuses"),
        (["--storage", "sqlite:////nonexistent-dir/x/study.db"], "cannot open the study storage"),
        (["--objective", "speed"], "one of reach, time, distance"),
        (["--sampler", "grid"], "one of tpe, cmaes, random"),
        (["--trials", "0"], "--trials must be an integer >= 1"),
        (["-c", "nosuch"], "nosuch"),
    ],
)
def test_cli_bad_input_exits_2_and_writes_nothing(tmp_path, args, says):
    out = tmp_path / "out"
    base = ["tune", "tb3-light", "-c", "durr", "--trials", "2", "--runs-per-trial", "2"]
    res = runner.invoke(app, [*base, "--out", str(out), *args])
    assert res.exit_code == 2, res.output
    assert says in " ".join(res.output.split())
    assert not out.exists() or not any(out.iterdir())


def test_cli_tune_prints_the_best_and_writes_the_sections(tmp_path):
    res = runner.invoke(
        app,
        [
            "tune",
            "tb3-light",
            "-c",
            "durr",
            "--trials",
            "3",
            "--runs-per-trial",
            "2",
            "--sampler",
            "random",
            "--no-plot",
            "--validate",
            "4",
            "--out",
            str(tmp_path),
        ],
    )
    assert res.exit_code == 0, res.output
    assert "fresh seeds (4 runs)" in res.output
    assert (tmp_path / "tune-tb3-light-durr-best.toml").exists()
    assert not list(tmp_path.glob("*.png"))


def test_suite_targets_have_every_family():
    t = load_target("rooms")
    assert set(t.families) == {"rooms-burger", "rooms-waffle-pi", "rooms-lagging"}
    assert np.isclose(t.radius["rooms-burger"], 0.1)
    assert os.path.basename(load_target("tb3-light-anywhere").name) == "tb3-light-anywhere"
