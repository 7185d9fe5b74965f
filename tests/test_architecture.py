"""The import graph runs one way: designs know nothing of the simulator."""

from __future__ import annotations

import ast
import os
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
sys.path.insert(0, str(Path(__file__).parents[1] / "tools"))
import import_graph  # noqa: E402 - the graph and the layer rules, shared with the docs' drawing


def _imports(path: Path) -> set[str]:
    out = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom) and node.module:
            out.add(node.module.split(".")[-1] if node.level else node.module)
            out.update(a.name for a in node.names)
        elif isinstance(node, ast.Import):
            out.update(a.name.split(".")[-1] for a in node.names)
    return out


def test_no_import_breaks_a_layer_rule():
    graph = import_graph.imports(PKG)
    assert len(graph) > 50  # the whole package was read
    assert import_graph.violations(graph) == []


def test_no_import_circle():
    assert import_graph.cycles(import_graph.imports(PKG)) == []


def test_every_module_lives_in_a_layer():
    layers = {import_graph.layer(m) for m in import_graph.modules(PKG)}
    assert layers <= set(import_graph.LAYERS) | {"api"}
    folders = {p.name for p in PKG.iterdir() if p.is_dir() and (p / "__init__.py").exists()}
    assert folders <= set(import_graph.LAYERS)


def _package(tmp_path: Path, files: dict[str, str]) -> Path:
    pkg = tmp_path / "sourceseek"
    for rel, text in {"__init__.py": "", **files}.items():
        (pkg / rel).parent.mkdir(parents=True, exist_ok=True)
        (pkg / rel).write_text(text)
    return pkg


def test_a_deliberate_bad_import_is_caught(tmp_path):
    pkg = _package(
        tmp_path,
        {
            "designs/__init__.py": "",
            "designs/bad.py": "def f():\n    from ..sim.loop import x\n",  # deferred: counts
            "world/__init__.py": "",
            "world/up.py": "from ..scenarios import running\n",
            "sim/__init__.py": "",
            "sim/loop.py": "from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n"
            "    from ..studies import batch\n",  # annotations only: no arrow
            "scenarios/__init__.py": "",
            "scenarios/running.py": "from . import a\n",
            "scenarios/a.py": "from .running import y\n",
            "studies/__init__.py": "",
            "studies/batch.py": "from ..ros import bag\n",
            "ros/__init__.py": "",
            "ros/bag.py": "",
        },
    )
    graph = import_graph.imports(pkg)
    assert graph["sourceseek.sim.loop"] == set()
    bad = import_graph.violations(graph)
    assert any("designs.bad (designs) imports sourceseek.sim.loop" in b for b in bad)
    assert any("world.up (world) imports sourceseek.scenarios.running" in b for b in bad)
    assert any("studies/ never imports ros/" in b for b in bad)
    assert import_graph.cycles(graph) == [
        ["sourceseek.scenarios.a", "sourceseek.scenarios.running"]
    ]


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
        "layout",
        "Layout",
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
        common = len(gd.COMMON_STATE.names)
        assert mod.STATE.names[:common] == gd.COMMON_STATE.names
        assert mod.N_STATE == mod.STATE.size
        assert mod.PARAMS.names[: len(gd.COMMON_PARAMS.names)] == gd.COMMON_PARAMS.names
        assert mod.N_PARAMS == mod.PARAMS.size
    g = GekfEsc(stop_mode="latch")
    assert g.p.size == gekf_esc.N_PARAMS and g.s.size == gekf_esc.N_STATE
    assert g.p[gd.P_STOPMODE] == gd.STOP_LATCH
    from sourceseek.designs import SingleIntegrator

    si = SingleIntegrator(stop_mode="latch")
    assert si.p[gd.P_STOPMODE] == gd.STOP_LATCH  # latch is the same code in both designs
    assert si.p[gd.P_EPS] == si.params.stop_threshold and g.p[gd.P_DT] == g.params.sample_time


# an integer offset written into a kernel: s[3], row[25], s[S_SPIKE + 3], work[36:72]
_PACKED = {"s", "p", "row", "xc", "work"}


def _literal_offsets(path: Path) -> list[str]:
    out = []
    for node in ast.walk(ast.parse(path.read_text())):
        if not (isinstance(node, ast.Subscript) and isinstance(node.value, ast.Name)):
            continue
        if node.value.id not in _PACKED:
            continue
        parts = node.slice.elts if isinstance(node.slice, ast.Tuple) else [node.slice]
        ends = [
            e for p in parts for e in ((p.lower, p.upper) if isinstance(p, ast.Slice) else (p,))
        ]
        consts = [n for e in ends if e is not None for n in ast.walk(e)]
        if any(isinstance(n, ast.Constant) and isinstance(n.value, int) for n in consts):
            out.append(f"{path.name}:{node.lineno}: {ast.unparse(node)}")
    return out


@pytest.mark.parametrize(
    "path",
    sorted((PKG / "designs").rglob("*.py")) + [PKG / "kernels.py"],
    ids=lambda p: p.name,
)
def test_no_literal_offset_into_a_packed_array(path):
    assert _literal_offsets(path) == []


def test_a_literal_offset_is_found(tmp_path):
    bad = tmp_path / "bad.py"
    bad.write_text("def f(s, row, work):\n    row[25] = s[S + 3]\n    x = work[36:72]\n")
    assert len(_literal_offsets(bad)) == 3


def test_the_numba_cache_is_loaded_by_a_second_process(tmp_path):
    """A kernel compiled in one process is loaded from the cache by the next, not compiled."""
    code = (
        "from sourceseek import GekfEsc, QuadraticField, Unicycle, simulate\n"
        "from sourceseek.designs import robust\n"
        "from sourceseek.sim.runners import runner_for\n"
        "simulate(GekfEsc(), QuadraticField(), Unicycle((2.0, 2.0)), 0.05)\n"
        "r = runner_for(GekfEsc)\n"
        "print(sum(r.stats.cache_hits.values()), sum(r.stats.cache_misses.values()))\n"
    )
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path / "cache")}
    runs = [
        subprocess.run(
            [sys.executable, "-c", code], capture_output=True, text=True, env=env, check=True
        ).stdout.split()
        for _ in range(2)
    ]
    assert runs[0] == ["0", "1"]  # the first process compiles it
    assert runs[1] == ["1", "0"]  # the second loads it
