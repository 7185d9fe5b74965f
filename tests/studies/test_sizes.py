"""Sizes something bounds: batches refused up front with what they would need, batches that
stream their summaries, files checked before they are parsed, outputs checked before written.
"""

import collections
import csv
import io
import tomllib

import numpy as np
import pytest
from typer.testing import CliRunner

from sourceseek.cli import app
from sourceseek.errors import ParameterError, SourceseekError
from sourceseek.scenarios.scenario import load_scenario, parse_scenario
from sourceseek.sim.metrics import Metrics
from sourceseek.studies.batch import (
    MAX_KEPT_RUNS,
    MAX_RUNS,
    RunSpec,
    Specs,
    Tally,
    make_specs,
    run_batch,
    summarise,
)
from sourceseek.world.fields import MAX_COMPONENTS, MapField

runner = CliRunner()


def test_specs_are_made_on_demand_in_controller_major_order():
    specs = make_specs(["a", "b"], range(3, 6), {"x": {"k": 1}, "y": {"k": 2}})
    listed = [
        RunSpec(c, s, {"k": k}, label)
        for c in ("a", "b")
        for label, k in (("x", 1), ("y", 2))
        for s in (3, 4, 5)
    ]
    assert isinstance(specs, Specs) and len(specs) == 12
    assert list(specs) == listed
    assert specs[7] == listed[7] and specs[-1] == listed[-1]
    assert specs[2:9:3] == listed[2:9:3]
    with pytest.raises(IndexError):
        specs[12]
    specs[0].params["k"] = 99  # each spec has its own copy of the parameters
    assert specs[0].params == {"k": 1}


def test_a_billion_runs_are_refused_before_anything_is_allocated():
    with pytest.raises(ParameterError, match=r"would hold about 652 GiB"):
        make_specs(["gekf"], range(10**9))
    with pytest.raises(ParameterError, match="at most 1e\\+08 runs"):
        make_specs(["gekf"], range(10**9), kept=False)
    assert len(make_specs(["gekf"], range(MAX_KEPT_RUNS))) == MAX_KEPT_RUNS
    assert len(make_specs(["gekf"], range(MAX_RUNS), kept=False)) == MAX_RUNS


def test_a_streamed_batch_hands_over_the_same_runs_in_order_and_keeps_none():
    sc = load_scenario("tb3-light")
    specs = make_specs(["gekf", "durr"], range(6))
    kept = run_batch(sc, specs, duration=3.0, workers=2)
    seen = []
    assert run_batch(sc, specs, duration=3.0, workers=2, on_run=seen.append) == []
    assert [r.spec for r in seen] == list(specs)
    assert [r.metrics for r in seen] == [r.metrics for r in kept]


def test_the_tally_is_exact_within_its_capacity_and_close_beyond():
    rng = np.random.default_rng(1)
    values = rng.exponential(2.0, 20_000)
    Run = collections.namedtuple("Run", "name metrics")

    def metrics(v):
        return Metrics(None, float(v), None, float(v), 1.0, bool(v < 1), False)

    exact, sampled = Tally(), Tally(capacity=2_000)
    for v in values:
        exact.add(Run("d", metrics(v)))
        sampled.add(Run("d", metrics(v)))
    e, s = exact.rows()["d"], sampled.rows()["d"]
    assert e["final_distance_m"].median == pytest.approx(np.median(values), rel=1e-12)
    assert e["reach_rate"] == s["reach_rate"] == pytest.approx(np.mean(values < 1))
    assert s["final_distance_m"].count == 20_000 and s["runs"] == 20_000
    rank = np.mean(values <= s["final_distance_m"].median)
    assert abs(rank - 0.5) < 0.03  # a 2,000-value reservoir: rank error ~ 1 / sqrt(2000)
    assert e["stop_time_s"].median is None


def test_summarise_and_the_tally_agree_on_real_runs():
    sc = load_scenario("tb3-light")
    runs = run_batch(sc, make_specs(["gekf"], range(5)), duration=3.0)
    tally = Tally()
    for r in runs:
        tally.add(r)
    assert tally.rows() == summarise(runs)


@pytest.mark.parametrize(
    "args",
    [
        ["compare", "tb3-light", "--runs", "1000000000", "--no-plot"],
        ["compare", "tb3-light", "--runs", "10000000"],  # figures keep every run
        ["benchmark", "rooms", "--runs", "1000000000", "--no-plot"],
        ["sweep", "tb3-light", "-c", "gekf", "--grid", "objective_gain=1,2", "--runs", "10000000"],
    ],
)
def test_batches_too_large_are_exit_2_with_the_size_named(args, tmp_path):
    res = runner.invoke(app, [*args, "--out", str(tmp_path)])
    assert res.exit_code == 2, res.output
    assert "at most" in res.output and "runs" in res.output
    assert not list(tmp_path.iterdir())


def test_a_toml_file_too_large_or_too_deep_is_refused_before_parsing(tmp_path):
    big = tmp_path / "big.toml"
    big.write_text("# " + "x" * (5 * 2**20) + "\n")
    with pytest.raises(SourceseekError, match="MiB; a scenario file is at most 4 MiB"):
        load_scenario(big)
    deep = tmp_path / "deep.toml"
    deep.write_text("a" + ".a" * 49_999 + " = 1\n")
    with pytest.raises(SourceseekError, match="a key of 50000 dotted parts; at most 32"):
        load_scenario(deep)


def _npy_header(path, shape, data_bytes=0):
    with path.open("wb") as fh:
        np.lib.format.write_array_header_1_0(
            fh, {"descr": "<f8", "fortran_order": False, "shape": shape}
        )
        fh.write(b"\0" * data_bytes)


def test_a_npy_header_is_checked_before_its_data_is_allocated(tmp_path):
    huge = tmp_path / "huge.npy"
    _npy_header(huge, (100_000, 100_000))
    assert huge.stat().st_size == 128
    with pytest.raises(ParameterError, match=r"shape \(100000, 100000\).*at most 1e\+08 cells"):
        MapField.from_file(huge)
    short = tmp_path / "short.npy"
    _npy_header(short, (10, 10), data_bytes=16)
    with pytest.raises(ParameterError, match="claims .* 800 bytes, but the file has 16"):
        MapField.from_file(short)
    empty = tmp_path / "empty.npy"
    empty.write_bytes(b"")
    with pytest.raises(ParameterError, match="a .npy file with a valid header"):
        MapField.from_file(empty)


def test_the_csv_is_written_in_chunks_and_refused_when_the_disk_is_short(tmp_path, monkeypatch):
    from sourceseek.sim import results

    sc = load_scenario("tb3-light")
    run = sc.simulate(sc.make_controller("gekf"), duration=3.0)
    monkeypatch.setattr(results, "CSV_CHUNK", 7)
    path = run.to_csv(tmp_path / "r.csv")
    rows = list(csv.reader(io.StringIO(path.read_text())))
    assert rows[0] == list(run.signals)
    assert len(rows) == 1 + len(run.signals["t"])
    np.testing.assert_array_equal(
        [float(x) for x in rows[-1]], [float(run.signals[n][-1]) for n in rows[0]]
    )
    monkeypatch.setattr(results.shutil, "disk_usage", lambda p: type("U", (), {"free": 1000}))
    with pytest.raises(SourceseekError, match="GiB free: shorten the run or leave out --csv"):
        run.to_csv(tmp_path / "s.csv")
    assert not (tmp_path / "s.csv").exists()


def test_a_sum_of_thousands_of_parts_is_refused_with_the_limit():
    data = tomllib.loads(load_scenario("tb3-light").to_toml())
    part = {"type": "gaussian", "peak": 1.0, "center": [0.0, 0.0], "sigma": 1.0}
    data["field"] = {"type": "sum", "components": [part] * 5000}
    with pytest.raises(SourceseekError, match=f"a sum of 5000 parts.*at most {MAX_COMPONENTS}"):
        parse_scenario(data, "case")
