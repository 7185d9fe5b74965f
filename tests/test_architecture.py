"""The import graph runs one way: designs know nothing of the simulator."""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import sourceseek
from sourceseek import QuadraticField, Unicycle, simulate
from sourceseek.designs import Durr, GekfEsc
from sourceseek.designs.base import Controller
from sourceseek.sim.runners import runner_for

PKG = Path(sourceseek.__file__).parent
SIM_SIDE = {
    "loop",
    "sim",
    "runners",
    "batch",
    "plant",
    "scenario",
    "compare",
    "benchmark",
    "report",
    "experiments",
    "runs",
    "cluster",
    "scoring",
    "tuning",
    "sweep",
    "cli",
    "plotting",
}


def _imports(path: Path) -> set[str]:
    out = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom) and node.module:
            out.add(node.module.split(".")[-1] if node.level else node.module)
            out.update(a.name for a in node.names)
        elif isinstance(node, ast.Import):
            out.update(a.name.split(".")[-1] for a in node.names)
    return out


@pytest.mark.parametrize("path", sorted((PKG / "designs").glob("*.py")), ids=lambda p: p.name)
def test_no_design_module_imports_the_simulator(path):
    assert not (_imports(path) & SIM_SIDE), f"{path.name} imports simulation code"


def test_the_kernel_contract_is_a_leaf():
    assert _imports(PKG / "kernels.py") <= {
        "__future__",
        "annotations",
        "math",
        "typing",
        "Any",
        "NamedTuple",
        "_jit",
        "inline_kernel",
    }


def test_loop_imports_before_the_controllers():
    code = "import sourceseek.sim.loop, sourceseek.designs; print('ok')"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "ok"


def test_kernels_and_signal_names_must_agree():
    with pytest.raises(TypeError, match="log 5 signals but signal_names has 3"):
        type("Bad", (Controller,), {"kernels": Durr.kernels, "signal_names": ("a", "b", "c")})


@pytest.mark.slow  # compiles a whole closed loop, uncached
def test_a_design_defined_elsewhere_runs_through_a_built_runner():
    class MyDurr(Durr):  # the same kernels: the registered, cached runner
        name = "my-durr"

    assert runner_for(MyDurr) is runner_for(Durr)

    class Other(Controller):  # new kernels: a runner compiled for it
        name, summary = "other", "test"
        Params = GekfEsc.Params
        kernels = GekfEsc.kernels._replace(n_state=GekfEsc.kernels.n_state)
        signal_names = GekfEsc.signal_names
        pack = GekfEsc.pack

    assert runner_for(Other) is not runner_for(GekfEsc)
    f, u = QuadraticField(), Unicycle((2.0, 2.0))
    a = simulate(Other(), f, u, 5.0)
    b = simulate(GekfEsc(), f, u, 5.0)
    np.testing.assert_array_equal(a["x"], b["x"])


def test_gekf_designs_share_one_layout_and_one_stop_code_table():
    from sourceseek.designs import gekf_design as gd
    from sourceseek.designs import gekf_esc, single_integrator

    for mod in (gekf_esc, single_integrator):
        assert mod.N_STATE == gd.S_OWN + len(mod.STATE)
        assert mod.N_PARAMS == gd.P_OWN + len(mod.PARAMS)
    g = GekfEsc(stop_mode="latch")
    assert g.p.size == gekf_esc.N_PARAMS and g.s.size == gekf_esc.N_STATE
    assert g.p[gd.P_STOPMODE] == gd.STOP_LATCH
    from sourceseek.designs import SingleIntegrator

    si = SingleIntegrator(stop_mode="latch")
    assert si.p[gd.P_STOPMODE] == gd.STOP_LATCH  # latch is the same code in both designs
    assert si.p[gd.P_EPS] == si.params.stop_threshold and g.p[gd.P_DT] == g.params.sample_time
