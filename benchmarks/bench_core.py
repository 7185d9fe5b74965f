"""Speed of one paper-sim run: the compiled loop vs the same closed loop through scipy solve_ivp.

Printed, never asserted. Run with ``make bench`` (or ``python benchmarks/bench_core.py``).
"""

from __future__ import annotations

import math
import os
import statistics
import subprocess
import sys
import tempfile
import time

import numpy as np
from scipy.integrate import solve_ivp

from sourceseek import GekfEsc, simulate
from sourceseek.designs import gekf_esc as K
from sourceseek.scenarios.scenario import load_scenario


def compiled_run(scenario, duration):
    ctrl = scenario.make_controller("gekf")
    return simulate(
        ctrl,
        scenario.field.build(),
        scenario.robot.build(),
        duration,
        clock=scenario.clock,
        plant_step=scenario.plant_step,
    )


def solve_ivp_run(scenario, duration):
    """The paper's closed loop in the continuous clock with scipy doing the integration: the
    law, HPF and adaptation as an ODE solved by RK45 (max step = the plant step) between GEKF
    samples, the GEKF sample through the design's own kernel.
    """
    ctrl: GekfEsc = scenario.make_controller("gekf")
    pr = ctrl.params
    field = scenario.field.build()
    w, h = pr.dither_frequency, pr.hpf_gain
    dt = pr.sample_time
    p, s, xc = ctrl.p, ctrl.s, ctrl.xc
    ctrl.reset(0.0, scenario.robot.heading)
    X = np.array([*scenario.robot.start, scenario.robot.heading, xc[0], xc[1]])  # x y th e a

    def rhs(t, X):
        x, y, th, e, a = X
        f = field.value((x, y), t)
        c = s[K.S_CEFF]  # the objective gain c (a / a0)^kappa, held over the sample
        v = s[K.S_GATE] * math.sqrt(w) * (c * (f - h * e) * math.sin(w * t) + a * math.cos(w * t))
        return [
            v * math.cos(th),
            v * math.sin(th),
            s[K.S_OMEGA],
            -h * e + f,
            -s[K.S_RATE] * (a - s[K.S_J]),
        ]

    n = int(round(duration / dt))
    for k in range(n + 1):
        t = k * dt
        xc[0], xc[1] = X[3], X[4]
        K._sample(p, s, xc, t, field.value(X[:2], t), X[2], False)
        X[3], X[4] = xc[0], xc[1]
        if k == n:
            break
        sol = solve_ivp(
            rhs, (t, t + dt), X, method="RK45", max_step=scenario.plant_step, rtol=1e-8, atol=1e-10
        )
        X = sol.y[:, -1].copy()
    return X


def main() -> None:
    sc = load_scenario("paper-sim")
    t0 = time.perf_counter()
    compiled_run(sc, 1.0)
    first = time.perf_counter() - t0
    walls = []
    for _ in range(5):
        t0 = time.perf_counter()
        run = compiled_run(sc, sc.duration)
        walls.append(time.perf_counter() - t0)
    wall = statistics.median(walls)
    steps = int(round(sc.duration / sc.plant_step))
    print(
        f"paper-sim, proposed design, {sc.duration:.0f} s at a {sc.plant_step * 1e3:g} ms "
        f"RK4 plant step ({steps:,} steps), continuous clock"
    )
    print(
        f"  compiled loop: first call (compile or cache load) {first:.2f} s; "
        f"run median of 5 {wall * 1e3:.0f} ms ({steps / wall / 1e6:.1f} M plant steps/s)"
    )
    m = run.metrics
    print(f"    final distance {m.final_distance_m:.2e} m, stop at {m.stop_time_s} s")
    cold = cold_compile_seconds()
    print(f"  cold compile (empty numba cache, fresh process): {cold:.1f} s")
    t0 = time.perf_counter()
    X = solve_ivp_run(sc, sc.duration)
    ivp_wall = time.perf_counter() - t0
    print(
        f"  scipy solve_ivp (RK45, max_step {sc.plant_step:g} s) of the same loop: "
        f"{ivp_wall:.1f} s; ratio {ivp_wall / wall:.0f}x"
    )
    gap = np.hypot(X[0] - run["x"][-1], X[1] - run["y"][-1])
    print(f"    final positions agree to {gap:.1e} m")


def cold_compile_seconds() -> float:
    """Time to compile the proposed design's loop from nothing, in a fresh process."""
    code = (
        "import time; t0 = time.perf_counter(); from sourceseek import *; "
        "simulate(GekfEsc(), QuadraticField(), Unicycle((2, 2)), 1.0); "
        "print(time.perf_counter() - t0)"
    )
    with tempfile.TemporaryDirectory() as tmp:
        env = {**os.environ, "NUMBA_CACHE_DIR": tmp}
        out = subprocess.run(
            [sys.executable, "-c", code], env=env, check=True, capture_output=True, text=True
        )
    return float(out.stdout.strip().splitlines()[-1])


if __name__ == "__main__":
    main()
