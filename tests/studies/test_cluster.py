"""Batches on a dask.distributed cluster on loopback: a scheduler and two worker processes.

The same seeds give the same metrics, bit for bit, as this machine's threads; a worker killed
mid-batch loses no run; an unreachable scheduler is a clear error within seconds.
"""

import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest
from typer.testing import CliRunner

from sourceseek.cli import app
from sourceseek.errors import SourceseekError
from sourceseek.scenarios.scenario import load_scenario
from sourceseek.studies.batch import make_specs, run_batch
from sourceseek.studies.benchmark import load_suite, run_suite
from sourceseek.studies.compare import compare

pytest.importorskip("distributed")
pytestmark = pytest.mark.slow
BIN = Path(sys.executable).parent
runner = CliRunner()


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _start_worker(address: str) -> subprocess.Popen:
    return subprocess.Popen(
        [str(BIN / "dask"), "worker", address, "--nthreads", "1", "--no-dashboard"],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )


@pytest.fixture(scope="module")
def cluster():
    from distributed import Client

    port = _free_port()
    address = f"tcp://127.0.0.1:{port}"
    env = {**os.environ, "DASK_DISTRIBUTED__SCHEDULER__ALLOWED_FAILURES": "5"}
    scheduler = subprocess.Popen(
        [str(BIN / "dask"), "scheduler", "--host", "127.0.0.1", "--port", str(port)]
        + ["--no-dashboard"],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        env=env,
    )
    workers = [_start_worker(address) for _ in range(2)]
    deadline = time.monotonic() + 60
    while True:
        try:
            with Client(address, timeout=2) as c:
                if len(c.nthreads()) == 2:
                    break
        except OSError:
            pass
        assert time.monotonic() < deadline, "the loopback cluster did not start"
        time.sleep(0.5)
    yield {"address": address, "workers": workers}
    from sourceseek.studies.cluster import close_all

    close_all()
    for p in [*workers, scheduler]:
        p.terminate()
    for p in [*workers, scheduler]:
        try:
            p.wait(timeout=30)
        except subprocess.TimeoutExpired:  # a worker still busy (a cold compile) is killed
            p.kill()
            p.wait(timeout=30)


def test_compare_on_the_cluster_equals_local(cluster):
    sc = load_scenario("tb3-light")
    here = compare(sc, ["gekf", "durr"], 6)
    there = compare(sc, ["gekf", "durr"], 6, scheduler=cluster["address"])
    assert [r.metrics for r in there.runs] == [r.metrics for r in here.runs]
    assert [r.spec for r in there.runs] == [r.spec for r in here.runs]
    for a, b in zip(here.runs, there.runs, strict=True):  # the kept envelopes too
        assert (a.signals["distance"] == b.signals["distance"]).all()


def test_a_family_on_the_cluster_equals_local(cluster):
    suite = load_suite("rooms")
    here = run_suite(suite, ["robust"], 4, families=["waffle-pi"])
    there = run_suite(suite, ["robust"], 4, families=["waffle-pi"], scheduler=cluster["address"])
    assert [s.as_dict() for s in here.stats] == [s.as_dict() for s in there.stats]
    assert [r.start_distance_m for r in there.runs["waffle-pi"]] == [
        r.start_distance_m for r in here.runs["waffle-pi"]
    ]


def test_tune_on_the_cluster_equals_local(cluster):
    from sourceseek.studies.scoring import load_target
    from sourceseek.studies.tuning import tune

    target = load_target("tb3-light")
    kw = dict(trials=3, runs_per_trial=3, sampler="random", seed=5, chunks=1)
    here = tune(target, "durr", **kw)
    there = tune(target, "durr", scheduler=cluster["address"], **kw)
    assert [t.value for t in there.study.trials] == [t.value for t in here.study.trials]
    assert there.best_params == here.best_params


def test_a_worker_killed_mid_batch_loses_no_run(cluster):
    sc = load_scenario("tb3-light-anywhere")
    specs = make_specs(["gekf"], range(48))
    here = run_batch(sc, specs)
    killed = []

    def kill_one(n):
        if not killed:
            victim = cluster["workers"][0]
            victim.send_signal(signal.SIGKILL)
            killed.append(victim)

    there = run_batch(sc, specs, scheduler=cluster["address"], progress=kill_one)
    assert killed and killed[0].wait(timeout=10) == -signal.SIGKILL
    assert [r.metrics for r in there] == [r.metrics for r in here]
    cluster["workers"][0] = _start_worker(cluster["address"])  # for the tests after this one


def test_cli_compare_through_the_scheduler(cluster, tmp_path):
    res = runner.invoke(
        app,
        ["compare", "tb3-light", "--runs", "3", "--no-plot", "--scheduler", cluster["address"]],
    )
    assert res.exit_code == 0, res.output
    assert "gekf" in res.output


def test_an_unreachable_scheduler_fails_fast():
    from sourceseek.studies.cluster import connect

    started = time.monotonic()
    with pytest.raises(SourceseekError, match="cannot reach the dask scheduler"):
        connect(f"tcp://127.0.0.1:{_free_port()}")
    assert time.monotonic() - started < 1  # nothing listens: refused at once, not retried
    # a port that accepts and never answers: dask's own timeout
    with socket.socket() as silent:
        silent.bind(("127.0.0.1", 0))
        silent.listen()
        started = time.monotonic()
        with pytest.raises(SourceseekError, match="within 3 s"):
            connect(f"tcp://127.0.0.1:{silent.getsockname()[1]}")
        assert time.monotonic() - started < 5
    res = runner.invoke(
        app, ["compare", "tb3-light", "--runs", "2", "--no-plot", "--scheduler", "nonsense"]
    )
    assert res.exit_code == 2 and "tcp://HOST:PORT" in res.output
