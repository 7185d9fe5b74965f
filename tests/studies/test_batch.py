import json

import numpy as np
import pytest
from typer.testing import CliRunner

from sourceseek import (
    MeasurementNoise,
    ParameterError,
    UnknownNameError,
    controller_class,
    simulate,
)
from sourceseek.cli import app
from sourceseek.scenarios.scenario import load_scenario
from sourceseek.studies.batch import RunSpec, make_specs, run_batch, summarise
from sourceseek.studies.compare import compare

NOISY = load_scenario("paper-sim-noisy")


def test_batch_run_equals_single_run():
    specs = [RunSpec("gekf", 11), RunSpec("durr", 4), RunSpec("gekf", 12, {"hpf_gain": 2.0}, "h2")]
    batch = run_batch(NOISY, specs, duration=30.0, workers=2)
    for spec, res in zip(specs, batch, strict=True):
        ctrl = controller_class(spec.controller)(
            **{**NOISY.controllers[spec.controller], **spec.params}
        )
        single = simulate(
            ctrl,
            NOISY.field.build(),
            NOISY.robot.build(),
            30.0,
            clock=NOISY.clock,
            plant_step=NOISY.plant_step,
            noise=NOISY.noise.build(),
            seed=spec.seed,
        )
        assert res.metrics == single.metrics
        assert res.spec == spec


def test_threads_do_not_change_results():
    specs = make_specs(["gekf", "durr"], range(3))
    one = run_batch(NOISY, specs, duration=10.0, workers=1)
    two = run_batch(NOISY, specs, duration=10.0, workers=2)
    assert [r.metrics for r in one] == [r.metrics for r in two]


def test_kept_signals_are_decimated_envelopes():
    res = run_batch(
        NOISY, [RunSpec("durr", 0)], duration=20.0, keep=("distance", "x"), keep_every=2.0
    )[0]
    assert set(res.signals) == {"t", "distance", "x"}
    assert res.signals["t"].size == 11  # 0, 2, ..., 18 and the final sample
    full = simulate(
        NOISY.make_controller("durr"),
        NOISY.field.build(),
        NOISY.robot.build(),
        20.0,
        clock=NOISY.clock,
        plant_step=NOISY.plant_step,
        noise=NOISY.noise.build(),
        seed=0,
    )
    assert res.signals["distance"][0] == pytest.approx(full.distance[:200].max())
    np.testing.assert_array_equal(res.signals["x"][:3], full["x"][[0, 200, 400]])


def test_make_specs_grid():
    specs = make_specs(["gekf", "durr"], [1, 2], {"a": {"hpf_gain": 1.0}, "b": {"hpf_gain": 2.0}})
    assert len(specs) == 8 and specs[0] == RunSpec("gekf", 1, {"hpf_gain": 1.0}, "a")


def test_summarise_rates_and_quartiles():
    runs = run_batch(NOISY, make_specs(["gekf"], range(4)), duration=5.0, workers=2)
    row = summarise(runs)["gekf"]
    assert row["runs"] == 4 and row["reach_rate"] == 0.0 and row["stop_rate"] == 0.0
    st = row["final_distance_m"]
    vals = [r.metrics.final_distance_m for r in runs]
    assert st.count == 4 and st.median == pytest.approx(np.median(vals))
    assert st.q1 <= st.median <= st.q3
    assert row["time_to_source_s"].median is None


def test_bad_batch_and_compare_inputs():
    with pytest.raises(UnknownNameError, match="controller"):
        run_batch(NOISY, [RunSpec("zang", 0)], duration=1.0)
    with pytest.raises(ParameterError, match="runs"):
        compare(NOISY, runs=0)
    with pytest.raises(ParameterError, match="noise"):
        compare(NOISY, runs=2, noise_std=-0.1)
    with pytest.raises(ParameterError, match="hpf_gain"):
        run_batch(NOISY, [RunSpec("gekf", 0, {"hpf_gain": -1.0})], duration=1.0)


runner = CliRunner()


def test_compare_cli(tmp_path):
    js = tmp_path / "c.json"
    res = runner.invoke(
        app,
        [
            "compare",
            "paper-sim-noisy",
            "--runs",
            "3",
            "--out",
            str(tmp_path),
            "--json",
            str(js),
            "--noise",
            "0.05",
            "-c",
            "gekf",
            "-c",
            "durr",
        ],
    )
    assert res.exit_code == 0, res.output
    data = json.loads(js.read_text())
    assert data["scenario"] == "paper-sim-noisy" and data["noise_std"] == 0.05
    assert len(data["runs"]) == 6 and {"controller", "seed", "metrics"} <= set(data["runs"][0])
    for fig in ("distance", "time-to-source", "trajectories"):
        assert (tmp_path / f"paper-sim-noisy-{fig}.png").stat().st_size > 10_000
    assert "reach" in res.output and "gekf" in res.output


@pytest.mark.parametrize(
    "args,needle",
    [
        (["--runs", "0"], "runs"),
        (["--runs", "-3"], "runs"),
        (["--noise", "-1"], "noise"),
        (["-c", "nobody"], "unknown controller"),
    ],
)
def test_compare_cli_bad_input(args, needle):
    res = runner.invoke(app, ["compare", "paper-sim-noisy", "--no-plot", *args])
    assert res.exit_code == 2 and needle in res.output


def test_compare_cli_scenario_with_unknown_key(tmp_path):
    text = NOISY.to_toml().replace("[noise]\n", "[noise]\nstdd = 0.1\n")
    p = tmp_path / "bad.toml"
    p.write_text(text)
    res = runner.invoke(app, ["compare", str(p), "--runs", "2", "--no-plot"])
    assert res.exit_code == 2 and "noise.stdd" in res.output


def test_noise_override_keeps_the_dropouts():
    sc = NOISY.model_copy(
        update={"noise": NOISY.noise.model_copy(update={"dropout_probability": 0.1})}
    )
    cmp = compare(sc, ["durr"], runs=1, noise_std=0.0)
    assert cmp.noise == MeasurementNoise(0.0, 0.1)
