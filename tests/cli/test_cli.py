import json
import tomllib

import numpy as np
import pytest
from typer.testing import CliRunner

from sourceseek.cli import app

runner = CliRunner()


def test_list_shows_scenarios_and_controllers():
    res = runner.invoke(app, ["list"])
    assert res.exit_code == 0
    assert "paper-sim" in res.output and "gekf" in res.output and "durr" in res.output


def test_show_prints_loadable_toml():
    res = runner.invoke(app, ["show", "paper-sim"])
    assert res.exit_code == 0
    data = tomllib.loads(res.output)
    assert data["controllers"]["gekf"]["pairing"] == "fixed"


def test_run_writes_json_csv_and_figure(tmp_path):
    js = tmp_path / "m.json"
    res = runner.invoke(
        app,
        ["run", "paper-sim", "--duration", "3", "--json", str(js), "--out", str(tmp_path), "--csv"],
    )
    assert res.exit_code == 0, res.output
    data = json.loads(js.read_text())
    assert data["scenario"] == "paper-sim"
    assert [r["controller"] for r in data["runs"]] == ["gekf", "durr"]
    keys = {
        "time_to_source_s",
        "final_distance_m",
        "stop_time_s",
        "residual_oscillation_m",
        "path_length_m",
        "reached",
        "stopped",
        "collisions",
        "collision_time_s",
        "min_clearance_m",
    }
    assert set(data["runs"][0]["metrics"]) == keys
    assert data["runs"][0]["metrics"]["stop_time_s"] is None  # 3 s: not stopped yet
    assert (tmp_path / "paper-sim.png").stat().st_size > 10_000
    header = (tmp_path / "paper-sim-gekf.csv").read_text().splitlines()[0].split(",")
    assert {"t", "x", "y", "v", "a", "J", "x5"} <= set(header)


def test_run_one_controller_no_plot(tmp_path):
    res = runner.invoke(
        app,
        [
            "run",
            "paper-sim",
            "-c",
            "durr",
            "--duration",
            "1",
            "--no-plot",
            "--out",
            str(tmp_path),
            "--seed",
            "3",
        ],
    )
    assert res.exit_code == 0
    assert "durr" in res.output and "gekf" not in res.output
    assert not (tmp_path / "paper-sim.png").exists()


def test_run_bad_inputs_exit_2_with_message():
    res = runner.invoke(app, ["run", "paper-sim", "-c", "nope", "--duration", "1"])
    assert res.exit_code == 2 and "unknown controller 'nope'" in res.output
    res = runner.invoke(app, ["run", "no-such-scenario"])
    assert res.exit_code == 2 and "unknown scenario" in res.output
    res = runner.invoke(app, ["run", "paper-sim", "--duration", "-1"])
    assert res.exit_code == 2 and "duration" in res.output


def test_run_scenario_file_with_typo(tmp_path):
    text = runner.invoke(app, ["show", "paper-sim"]).output
    text = text.replace("[noise]\n", "[noise]\nsdt = 1\n")
    p = tmp_path / "typo.toml"
    p.write_text(text)
    res = runner.invoke(app, ["run", str(p), "--duration", "1"])
    assert res.exit_code == 2 and "noise.sdt" in res.output


@pytest.mark.slow
def test_run_animate_writes_a_gif(tmp_path):
    from PIL import Image

    res = runner.invoke(
        app,
        [
            "run",
            "paper-sim",
            "-c",
            "gekf",
            "--duration",
            "5",
            "--animate",
            "--no-plot",
            "--out",
            str(tmp_path),
        ],
    )
    assert res.exit_code == 0, res.output
    gif = Image.open(tmp_path / "paper-sim-gekf.gif")
    assert gif.n_frames == 120


@pytest.mark.slow
def test_run_animate_draws_the_lidars_rays_and_refuses_them_without_one(tmp_path):
    from PIL import Image

    p = tmp_path / "room.toml"  # (tb3-room's Burger carries its LDS-01)
    p.write_text(runner.invoke(app, ["show", "tb3-room"]).output)
    args = ["run", "-c", "gekf", "--duration", "3", "--animate", "--no-plot", "--out"]
    res = runner.invoke(app, [*args[:1], str(p), *args[1:], str(tmp_path), "--rays"])
    assert res.exit_code == 0, res.output
    plain = runner.invoke(app, [*args[:1], str(p), *args[1:], str(tmp_path / "plain")])
    assert plain.exit_code == 0, plain.output
    with_rays = Image.open(tmp_path / "tb3-room-gekf.gif")
    without = Image.open(tmp_path / "plain" / "tb3-room-gekf.gif")
    with_rays.seek(with_rays.n_frames - 1)
    without.seek(without.n_frames - 1)
    diff = np.abs(
        np.asarray(with_rays.convert("RGB"), dtype=int)
        - np.asarray(without.convert("RGB"), dtype=int)
    )
    assert diff.sum(axis=-1).astype(bool).mean() > 0.05  # the rays cover part of the frame
    refused = runner.invoke(
        app, ["run", "tb3-light", "--animate", "--rays", "--out", str(tmp_path)]
    )
    assert refused.exit_code == 2 and "no [lidar]" in refused.output


def test_outputs_are_checked_before_any_work(tmp_path):
    a_file = tmp_path / "a-file"
    a_file.write_text("x")
    runner = CliRunner()
    for args, needle in (
        (["--out", str(a_file)], "--out"),
        (["--no-plot", "--json", str(tmp_path)], "is a folder"),
        (["--no-plot", "--csv", "--out", str(a_file / "sub")], "cannot be created"),
    ):
        res = runner.invoke(app, ["run", "tb3-light", "--duration", "1", *args])
        assert res.exit_code == 2 and needle in " ".join(res.output.split()), res.output
    (tmp_path / "bags" / "tb3-light-gekf").mkdir(parents=True)
    res = runner.invoke(
        app,
        [
            "run",
            "tb3-light",
            "--duration",
            "1",
            "--out",
            str(tmp_path / "o"),
            "--json",
            str(tmp_path / "o" / "m.json"),
            "--bag",
            str(tmp_path / "bags"),
        ],
    )
    assert res.exit_code == 2 and "already exists" in " ".join(res.output.split())
    assert not (tmp_path / "o").exists()  # the refusal wrote nothing


def test_written_files_are_whole_or_absent(tmp_path, monkeypatch):
    from sourceseek.output import write_with

    def broken(tmp):
        tmp.write_text("half")
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        write_with(tmp_path / "out.csv", broken)
    assert list(tmp_path.iterdir()) == []


def test_a_long_run_draws_its_figure(tmp_path):
    res = CliRunner().invoke(
        app, ["run", "paper-sim", "-c", "durr", "--duration", "3000", "--out", str(tmp_path)]
    )
    assert res.exit_code == 0, res.output
    assert (tmp_path / "paper-sim.png").stat().st_size > 10_000


@pytest.mark.parametrize(
    "args",
    [
        ["run", "paper-sim", "--seed", "-1"],
        ["tune", "paper-sim", "-c", "durr", "--seed", "-1"],
        ["ros", "sim", "tb3-light", "--seed", "-1"],
        ["run", "paper-sim", "--seed", str(2**32)],
    ],
)
def test_a_seed_out_of_range_is_refused_by_its_option(args):
    res = CliRunner().invoke(app, args)
    assert res.exit_code == 2 and "Invalid value for '--seed'" in res.output


def test_ros_seek_check_validates_the_file_without_ros(tmp_path):
    good = tmp_path / "good.yaml"
    good.write_text("design: {name: robust, sample_time: 0.1}\nrobot: {preset: waffle_pi}\n")
    res = runner.invoke(app, ["ros", "seek", "--params", str(good), "--check"])
    assert res.exit_code == 0, res.output
    assert "valid" in res.output and "robust every 0.1 s" in res.output
    assert "|v| <= 0.26 m/s" in " ".join(res.output.split())
    bad = tmp_path / "bad.yaml"
    bad.write_text("design: {name: gekf, sample_time: 0.1}\nrobot: {max_linear: 1.0e+300}\n")
    res = runner.invoke(app, ["ros", "seek", "--params", str(bad), "--check"])
    assert res.exit_code == 2 and "max_linear" in res.output
    res = runner.invoke(app, ["ros", "seek", "--params", str(good), "--check", "--ros-args"])
    assert res.exit_code == 2 and "without --ros-args" in res.output


def test_show_plot_draws_the_world_and_files_get_the_usual_mode(tmp_path):
    import os
    import stat

    res = runner.invoke(app, ["show", "tb3-light-anywhere", "--plot", "--out", str(tmp_path)])
    assert res.exit_code == 0, res.output
    png = tmp_path / "tb3-light-anywhere-world.png"
    assert png.stat().st_size > 10_000
    assert tomllib.loads(res.stdout)["name"] == "tb3-light-anywhere"  # stdout stays TOML
    mask = os.umask(0o022)
    os.umask(mask)
    assert stat.S_IMODE(png.stat().st_mode) == 0o666 & ~mask
