"""Tuning and scaling out: the tuner on the tb3-light-anywhere family, batch throughput here and
on a two-worker dask cluster on loopback, and the cold start of a design.

Printed, never asserted (``make bench``, or ``python benchmarks/bench_scale.py``). The tuning
runs are the issue's: 100 trials x 50 runs from each design's declared ranges, then the best
parameters on 200 fresh seeds (gekf and durr, and robust beside them).
"""

from __future__ import annotations

import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from sourceseek.scenarios.scenario import load_scenario
from sourceseek.studies.batch import make_specs, run_batch
from sourceseek.studies.scoring import load_target, run_params, score

BIN = Path(sys.executable).parent


# start distances (m); the last band's end is past the family's largest start, 2.5 m
BANDS = ((0.3, 0.8), (0.8, 1.3), (1.3, 1.8), (1.8, 2.51))


def tuned(design: str, trials: int = 100, runs: int = 50, fresh: int = 200) -> None:
    from sourceseek.studies.tuning import FRESH_SEEDS, tune

    target = load_target("tb3-light-anywhere")
    sc = target.families["tb3-light-anywhere"]
    fresh_seeds = list(range(FRESH_SEEDS, FRESH_SEEDS + fresh))
    before = score(run_params(target, design, {}, fresh_seeds), target, "reach")
    t0 = time.perf_counter()
    res = tune(target, design, trials=trials, runs_per_trial=runs)
    # the validation (tune's own, done here to keep its runs for the bands below)
    checked = run_params(target, design, res.best_params, fresh_seeds)
    v = score(checked, target, "reach")
    wall = time.perf_counter() - t0
    print(
        f"  {design:<6} {sc.name}'s own parameters: reach {before.reach_rate:4.0%} on {fresh} "
        f"fresh seeds; tuned ({trials} trials x {runs} runs, {wall:.0f} s incl. validation): reach "
        f"{v.reach_rate:4.0%}, false stops {v.false_stop_rate:.0%}, median time / bound "
        f"{v.median_time_ratio or float('nan'):.1f}"
    )
    # where the tuned parameters fail: reach by start distance
    bands = []
    for lo, hi in BANDS:
        band = [r for r in checked if lo <= (r.start_distance_m or 0.0) < hi]
        hit = sum(r.metrics.reached for r in band) / max(len(band), 1)
        bands.append(f"{lo:.1f}-{hi:.1f} m {hit:4.0%} of {len(band)}")
    print(f"         reach by start distance: {'; '.join(bands)}")


def cluster_throughput(n_runs: int = 400) -> None:
    try:
        from distributed import LocalCluster
    except ImportError:
        print("  (dask.distributed not installed: pip install 'sourceseek[dask]')")
        return
    from sourceseek.studies.cluster import close_all

    sc = load_scenario("tb3-light-anywhere")
    specs = make_specs(["gekf", "robust"], range(n_runs // 2))
    run_batch(sc, specs[:4])
    t0 = time.perf_counter()
    here = run_batch(sc, specs)
    local = time.perf_counter() - t0
    # two worker processes of one thread each on loopback (the cluster test starts the same
    # from the dask command line)
    with LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
    ) as cluster:
        address = cluster.scheduler_address
        try:
            run_batch(sc, specs[:4], scheduler=address)  # each worker compiles (or loads) once
            t0 = time.perf_counter()
            there = run_batch(sc, specs, scheduler=address)
            remote = time.perf_counter() - t0
        finally:
            close_all()
    same = [r.metrics for r in here] == [r.metrics for r in there]
    print(
        f"  {len(specs)} runs of {sc.name} (gekf, robust): this machine's threads "
        f"{local:.2f} s ({len(specs) / local:.0f} runs/s), 2 loopback workers "
        f"{remote:.2f} s ({len(specs) / remote:.0f} runs/s); identical metrics: {same}"
    )


def cold_start() -> None:
    """``sourceseek run paper-sim -c scheinker -c single-integrator`` with an empty numba
    cache, as on a fresh clone.
    """
    with tempfile.TemporaryDirectory() as cache, tempfile.TemporaryDirectory() as out:
        env = {**os.environ, "NUMBA_CACHE_DIR": cache}
        cmd = [str(BIN / "sourceseek"), "run", "paper-sim", "-c", "scheinker"]
        cmd += ["-c", "single-integrator", "--no-plot", "--out", out]
        t0 = time.perf_counter()
        subprocess.run(cmd, env=env, check=True, capture_output=True)
        cold = time.perf_counter() - t0
        t0 = time.perf_counter()
        subprocess.run(cmd, env=env, check=True, capture_output=True)
        warm = time.perf_counter() - t0
    print(
        f"  sourceseek run paper-sim -c scheinker -c single-integrator: cold cache {cold:.1f} s, "
        f"warm {warm:.1f} s (compilation of the two designs: {cold - warm:.1f} s)"
    )


def tb3_throughput() -> None:
    sc = load_scenario("tb3-light")
    run_batch(sc, make_specs(["gekf"], range(2)))
    t0 = time.perf_counter()
    run_batch(sc, make_specs(["gekf"], range(100)))
    print(f"  tb3-light, 100 runs of gekf (120 s each): {time.perf_counter() - t0:.2f} s")


def paper_sim_run() -> None:
    sc = load_scenario("paper-sim")
    for name in ("gekf", "durr"):
        run_batch(sc, make_specs([name], range(1)), workers=1, duration=1.0)
        walls = []
        for _ in range(7):
            t0 = time.perf_counter()
            run_batch(sc, make_specs([name], range(1)), workers=1)
            walls.append(time.perf_counter() - t0)
        # the median: this machine's speed swings by half from one run to the next
        print(
            f"  paper-sim, one 600 s run of {name}, metrics only: median of 7 "
            f"{statistics.median(walls) * 1e3:.0f} ms (fastest {min(walls) * 1e3:.0f} ms)"
        )


# a child process per batch size, so each peak is that batch's alone
FLAT = """
import resource, sys, time
from sourceseek.scenarios.scenario import load_scenario
from sourceseek.studies.batch import Tally, make_specs, run_batch
n = int(sys.argv[1])
sc = load_scenario("tb3-light")
tally = Tally()
t0 = time.perf_counter()
run_batch(sc, make_specs(["gekf"], range(n), kept=False), duration=1.0, on_run=tally.add)
wall = time.perf_counter() - t0
assert tally.rows()["gekf"]["runs"] == n
print(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss, wall)
"""


def flat_memory() -> None:
    """Streamed batches of 10^3 and 10^6 runs (``SOURCESEEK_FLAT_RUNS`` to change the larger),
    metrics only: peak memory of each (the process's largest resident size).
    """
    sizes = (1000, int(os.environ.get("SOURCESEEK_FLAT_RUNS", 10**6)))
    peaks = {}
    for n in sizes:
        out = subprocess.run(
            [sys.executable, "-c", FLAT, str(n)], check=True, capture_output=True, text=True
        ).stdout.split()
        peaks[n] = (int(out[0]) / 1024, float(out[1]))
    small, large = sizes
    print(
        f"  tb3-light, gekf, 1 s runs, metrics only, streamed: {small} runs peak "
        f"{peaks[small][0]:.0f} MiB ({peaks[small][1]:.1f} s); {large:.0e} runs peak "
        f"{peaks[large][0]:.0f} MiB ({peaks[large][1]:.0f} s)"
    )


def main() -> None:
    print("batch engine")
    paper_sim_run()
    tb3_throughput()
    flat_memory()
    cold_start()
    print("dask: local threads vs a two-worker cluster on loopback")
    cluster_throughput()
    print("tune (optuna TPE, 2 cores): tb3-light-anywhere, Waffle Pi started 0.3-2.5 m away")
    for design in ("gekf", "durr", "robust"):
        tuned(design)


if __name__ == "__main__":
    main()
