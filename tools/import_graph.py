"""The package's import graph, read from its code: which module imports which, which layer
(folder) each module belongs to, the arrows that break the layer rules, and a Mermaid drawing.

The architecture test holds the rules (``tests/test_architecture.py``); ``make docs`` draws the
graph into the site (``tools/gen_docs.py``). Imports under ``if TYPE_CHECKING:`` are annotations,
not dependencies, and are left out; imports inside functions are dependencies and count.

Run it to print the drawing: ``python tools/import_graph.py``.
"""

from __future__ import annotations

import ast
from collections import Counter
from pathlib import Path

PKG = Path(__file__).resolve().parent.parent / "src" / "sourceseek"

# Lowest first. A module may import its own layer and the layers below it, never one above.
# "core" is the package's top-level modules (the compile policy, errors, validated models, the
# kernel contract, safe writing); the package's own __init__ (the public API) may import anything.
LAYERS = (
    "core",
    "world",
    "designs",
    "safety",
    "sim",
    "figures",
    "scenarios",
    "studies",
    "report",
    "ros",
    "cli",
)
WHAT = {
    "core": "compile policy, errors, strict models, the kernel contract, safe writing",
    "world": "fields, robots, sensors, the fence",
    "designs": "what the robot decides, and its estimators",
    "safety": "the safety layer: a barrier filter on the lidar's scan, its exact QP",
    "sim": "the compiled loop, its runners, one run, results, metrics",
    "figures": "figures and tables",
    "scenarios": "the TOML format, families, running a scenario",
    "studies": "batches, compare, suites, tuning, sweeps",
    "report": "the paper's reproduction",
    "ros": "the ROS 2 nodes and rosbag2 logs",
    "cli": "the command line",
}
# Stricter than the order, as the architecture promises (a layer never reaches these at all)
FORBIDDEN = {
    "designs": {"sim", "figures", "scenarios", "studies", "report", "ros", "cli"},
    "safety": {"designs", "sim", "figures", "scenarios", "studies", "report", "ros", "cli"},
    "studies": {"ros", "cli"},
}


def modules(pkg: Path = PKG) -> dict[str, Path]:
    """Every module of the package by dotted name (a package by its own name)."""
    out = {}
    for path in sorted(pkg.rglob("*.py")):
        parts = path.relative_to(pkg.parent).with_suffix("").parts
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out[".".join(parts)] = path
    return out


def _runtime_nodes(tree: ast.AST):
    """The import statements that run: those under ``if TYPE_CHECKING:`` are left out."""
    stack = [tree]
    while stack:
        node = stack.pop()
        if isinstance(node, ast.If) and "TYPE_CHECKING" in ast.unparse(node.test):
            stack.extend(node.orelse)
            continue
        if isinstance(node, ast.Import | ast.ImportFrom):
            yield node
        stack.extend(ast.iter_child_nodes(node))


def imports(pkg: Path = PKG) -> dict[str, set[str]]:
    """Module -> the package's modules it imports at run time."""
    mods = modules(pkg)
    graph: dict[str, set[str]] = {}
    for name, path in mods.items():
        is_pkg = path.name == "__init__.py"
        out: set[str] = set()
        for node in _runtime_nodes(ast.parse(path.read_text())):
            if isinstance(node, ast.Import):
                out.update(a.name for a in node.names if a.name in mods)
                continue
            if node.level:
                base = name.split(".")[: len(name.split(".")) - (not is_pkg) - (node.level - 1)]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module or ""
            for a in node.names:
                if f"{target}.{a.name}" in mods:  # `from . import variation`
                    out.add(f"{target}.{a.name}")
                elif target in mods:
                    out.add(target)
        graph[name] = out - {name}
    return graph


def layer(module: str) -> str:
    """The layer (folder) of a dotted module name."""
    parts = module.split(".")
    if len(parts) == 1:
        return "api"
    return parts[1] if parts[1] in LAYERS else "core"


def violations(graph: dict[str, set[str]]) -> list[str]:
    """Every arrow that breaks a layer rule, as readable lines."""
    rank = {name: i for i, name in enumerate(LAYERS)}
    bad = []
    for src, targets in sorted(graph.items()):
        a = layer(src)
        if a == "api":
            continue
        for dst in sorted(targets):
            b = layer(dst)
            if b == "api":
                bad.append(f"{src} imports the package's public API ({dst}): import the module")
            elif b in FORBIDDEN.get(a, set()):
                bad.append(f"{src} ({a}) imports {dst} ({b}): {a}/ never imports {b}/")
            elif rank[b] > rank[a]:
                bad.append(f"{src} ({a}) imports {dst} ({b}): an arrow up, from a lower layer")
    return bad


def cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The import circles (strongly connected components of more than one module)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on: set[str] = set()
    out: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in sorted(graph.get(v, ())):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return out


def mermaid(graph: dict[str, set[str]]) -> str:
    """The layers as boxes (their modules inside), one arrow per pair of layers that import."""
    by_layer: dict[str, list[str]] = {}
    for m in graph:
        if layer(m) != "api":
            by_layer.setdefault(layer(m), []).append(m)
    arrows: Counter[tuple[str, str]] = Counter()
    for src, targets in graph.items():
        for dst in targets:
            a, b = layer(src), layer(dst)
            if a != b and "api" not in (a, b):
                arrows[a, b] += 1
    lines = ["flowchart BT"]
    for name in LAYERS:
        short = sorted(
            m.split(".", 2)[-1] if layer(m) != "core" else m.split(".")[-1]
            for m in by_layer.get(name, [])
        )
        body = ", ".join(s for s in short if s != name) or name
        title = name if name in ("core", "cli") else f"{name}/"
        lines.append(f'    {name}["<b>{title}</b><br/>{WHAT[name]}<br/><small>{body}</small>"]')
    for (a, b), n in sorted(arrows.items(), key=lambda kv: (LAYERS.index(kv[0][0]), kv[0][1])):
        lines.append(f"    {a} -->|{n}| {b}")
    return "\n".join(lines)


if __name__ == "__main__":
    g = imports()
    print(mermaid(g))
    for line in violations(g) + [" <-> ".join(c) for c in cycles(g)]:
        print("BAD:", line)
