"""Each registered design's kernels bound into its own cached copy of the closed loop.

The simulator's side of the kernel contract (:mod:`sourceseek.kernels`, cache rule): a wrapper
that names a design's kernels as globals is a function numba can cache across processes, so
each built-in design has one here, three lines long. A design module knows nothing of the
simulator; :func:`runner_for` finds the wrapper for a controller class, and builds an uncached
one (compiled once per process) for a design defined elsewhere.
"""

from __future__ import annotations

from typing import Any

import numba as nb

from .._jit import kernel
from ..designs import (
    Cochran,
    Controller,
    Durr,
    GekfEsc,
    Robust,
    Scheinker,
    SingleIntegrator,
)
from ..designs.hpf_design import deriv_hpf, init_hpf, log_hpf
from .loop import closed_loop

# Each design's kernels as module globals (numba compiles calls to globals into the cached
# wrapper; a tuple of functions passed in would not cache).
g_init, g_sample, g_command, g_deriv, g_log = GekfEsc.kernels[:5]
si_init, si_sample, si_command, si_deriv, si_log = SingleIntegrator.kernels[:5]
r_init, r_sample, r_command, r_deriv, r_log = Robust.kernels[:5]
d_sample, d_command = Durr.kernels.sample, Durr.kernels.command
c_sample, c_command = Cochran.kernels.sample, Cochran.kernels.command
s_sample, s_command = Scheinker.kernels.sample, Scheinker.kernels.command


@kernel
def _run_gekf(cp, spec, start, cfg, noise, out, scans, s, xc, ring, row, scan, guard):
    return closed_loop(
        g_init,
        g_sample,
        g_command,
        g_deriv,
        g_log,
        cp,
        spec,
        start,
        cfg,
        noise,
        out,
        scans,
        s,
        xc,
        ring,
        row,
        scan,
        guard,
    )


@kernel
def _run_single_integrator(cp, spec, start, cfg, noise, out, scans, s, xc, ring, row, scan, guard):
    return closed_loop(
        si_init,
        si_sample,
        si_command,
        si_deriv,
        si_log,
        cp,
        spec,
        start,
        cfg,
        noise,
        out,
        scans,
        s,
        xc,
        ring,
        row,
        scan,
        guard,
    )


@kernel
def _run_robust(cp, spec, start, cfg, noise, out, scans, s, xc, ring, row, scan, guard):
    return closed_loop(
        r_init,
        r_sample,
        r_command,
        r_deriv,
        r_log,
        cp,
        spec,
        start,
        cfg,
        noise,
        out,
        scans,
        s,
        xc,
        ring,
        row,
        scan,
        guard,
    )


@kernel
def _run_durr(cp, spec, start, cfg, noise, out, scans, s, xc, ring, row, scan, guard):
    return closed_loop(
        init_hpf,
        d_sample,
        d_command,
        deriv_hpf,
        log_hpf,
        cp,
        spec,
        start,
        cfg,
        noise,
        out,
        scans,
        s,
        xc,
        ring,
        row,
        scan,
        guard,
    )


@kernel
def _run_cochran(cp, spec, start, cfg, noise, out, scans, s, xc, ring, row, scan, guard):
    return closed_loop(
        init_hpf,
        c_sample,
        c_command,
        deriv_hpf,
        log_hpf,
        cp,
        spec,
        start,
        cfg,
        noise,
        out,
        scans,
        s,
        xc,
        ring,
        row,
        scan,
        guard,
    )


@kernel
def _run_scheinker(cp, spec, start, cfg, noise, out, scans, s, xc, ring, row, scan, guard):
    return closed_loop(
        init_hpf,
        s_sample,
        s_command,
        deriv_hpf,
        log_hpf,
        cp,
        spec,
        start,
        cfg,
        noise,
        out,
        scans,
        s,
        xc,
        ring,
        row,
        scan,
        guard,
    )


# a design is run by the wrapper of the kernels it uses (Zhang et al. runs on Durr's)
_BY_KERNELS: dict[int, Any] = {
    id(GekfEsc.kernels): _run_gekf,
    id(SingleIntegrator.kernels): _run_single_integrator,
    id(Robust.kernels): _run_robust,
    id(Durr.kernels): _run_durr,
    id(Cochran.kernels): _run_cochran,
    id(Scheinker.kernels): _run_scheinker,
}
_BUILT: dict[int, Any] = {}


def runner_for(cls: type[Controller]) -> Any:
    """The compiled closed loop for a design: ``run(p, spec, start, cfg, noise, out, scans,
    *work) -> rows``, ``work`` from :func:`sourceseek.sim.loop.loop_work`.
    """
    key = id(cls.kernels)
    if key in _BY_KERNELS:
        return _BY_KERNELS[key]
    if key not in _BUILT:
        k = cls.kernels
        init, sample, cmd, deriv, log = k.init, k.sample, k.command, k.deriv, k.log

        @nb.njit(error_model="numpy", nogil=True)
        def run(cp, spec, start, cfg, noise, out, scans, s, xc, ring, row, scan, guard):
            return closed_loop(  # pragma: no cover - numba
                init,
                sample,
                cmd,
                deriv,
                log,
                cp,
                spec,
                start,
                cfg,
                noise,
                out,
                scans,
                s,
                xc,
                ring,
                row,
                scan,
                guard,
            )

        _BUILT[key] = run
    return _BUILT[key]
