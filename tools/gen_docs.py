"""Write the generated pages of the docs site: the CLI reference (from the typer app), every
scenario key, every design parameter and every ROS 2 parameter of the controller node (from the
pydantic models), and the Results page (a copy of ``make run``'s report). ``make docs`` runs
this before ``mkdocs build --strict``.
"""

import re
import shutil
import subprocess
import sys
import typing
from pathlib import Path

from pydantic import BaseModel

from sourceseek.designs import REGISTRY
from sourceseek.scenarios.scenario import (
    BoxObstacle,
    CircleObstacle,
    DifferentialConfig,
    FenceConfig,
    GaussianFieldConfig,
    LidarConfig,
    LightFieldConfig,
    MapFieldConfig,
    MovingConfig,
    NoiseConfig,
    OccupancyMapConfig,
    PolygonObstacle,
    QuadraticFieldConfig,
    SafetyConfig,
    ScatterConfig,
    Scenario,
    SensorConfig,
    SumFieldConfig,
    UnicycleConfig,
    WallObstacle,
)
from sourceseek.world.robots import RANGES

ROBOT_MODELS = (UnicycleConfig, DifferentialConfig)
DOCS = Path(__file__).resolve().parent.parent / "docs"
REF = DOCS / "reference"


def _type(ann) -> str:
    text = str(ann).replace("typing.", "").replace("<class '", "").replace("'>", "")
    return text.replace("sourceseek.scenarios.scenario.", "").replace("|", "\\|")


def _range(field) -> str:
    parts = []
    for m in field.metadata:
        for attr, sym in (("gt", ">"), ("ge", ">="), ("lt", "<"), ("le", "<=")):
            if getattr(m, attr, None) is not None:
                parts.append(f"{sym} {getattr(m, attr)}")
    if typing.get_origin(field.annotation) is typing.Literal:
        parts.append("one of " + ", ".join(f"`{v}`" for v in typing.get_args(field.annotation)))
    return ", ".join(parts)


def _search(field) -> str:
    """The range ``sourceseek tune`` searches by default (declared beside the parameter)."""
    extra = field.json_schema_extra if isinstance(field.json_schema_extra, dict) else {}
    t = extra.get("tune")
    if not isinstance(t, dict):
        return ""
    text = f"{t['low']:g} to {t['high']:g}" + (", log" if t.get("log") else "")
    return text + (" (per sample: / dt)" if t.get("per_sample") else "")


def model_table(model: type[BaseModel], search: bool = False) -> list[str]:
    head = "| key | type | default | allowed | meaning |"
    rule = "|---|---|---|---|---|"
    if search:
        head, rule = head + " tune searches |", rule + "---|"
    out = [head, rule]
    for name, f in model.model_fields.items():
        default = "required" if f.is_required() else f"`{f.default!r}`"
        desc = (f.description or "").replace("|", "\\|")
        allowed = _range(f)
        if name in RANGES and model in ROBOT_MODELS:  # the robot's ranges, declared once
            low, high, unit = RANGES[name]
            allowed = f"{low:g} to {high:g} ({unit})"
        row = f"| `{name}` | {_type(f.annotation)} | {default} | {allowed} | {desc} |"
        out.append(row + (f" {_search(f)} |" if search else ""))
    return out


def scenario_keys() -> str:
    lines = [
        "# Scenario keys",
        "",
        "Generated from the models that validate a scenario file "
        "(`sourceseek show NAME` prints a complete one). Every number must be finite and a "
        "number (not a string or a boolean); unknown keys fail, naming the key.",
        "",
    ]
    for title, model in (
        ("Top level", Scenario),
        ('[field], type = "quadratic"', QuadraticFieldConfig),
        ('[field], type = "gaussian"', GaussianFieldConfig),
        ('[field], type = "light"', LightFieldConfig),
        ('[field], type = "map"', MapFieldConfig),
        ('[field], type = "sum"', SumFieldConfig),
        ("[field.moving]", MovingConfig),
        ('[robot], type = "unicycle"', UnicycleConfig),
        ('[robot], type = "differential"', DifferentialConfig),
        ("[noise]", NoiseConfig),
        ("[sensor]", SensorConfig),
        ("[fence]", FenceConfig),
        ("[lidar]", LidarConfig),
        ("[safety]", SafetyConfig),
        ("[scatter]", ScatterConfig),
        ("[map]", OccupancyMapConfig),
        ('[[obstacles]], type = "box"', BoxObstacle),
        ('[[obstacles]], type = "circle"', CircleObstacle),
        ('[[obstacles]], type = "polygon"', PolygonObstacle),
        ('[[obstacles]], type = "wall"', WallObstacle),
    ):
        lines += [f"## {title}", "", *model_table(model), ""]
    lines += [
        "## [vary]",
        "",
        "A family's draws per seed: see "
        "[the `robust` design's page](../designs/robust.md) and the module "
        "`sourceseek.scenarios.variation`.",
        "",
    ]
    return "\n".join(lines)


def design_parameters() -> str:
    lines = [
        "# Design parameters",
        "",
        "Generated from each design's parameter model "
        "(`[controllers.NAME]` in a scenario, `design.NAME` in the ROS node's parameters). "
        "The last column is the range `sourceseek tune` searches by default; a range marked "
        "per sample is divided by the design's sample time (rad per sample for a frequency).",
        "",
    ]
    for name, cls in REGISTRY.items():
        lines += [
            f"## `{name}`",
            "",
            cls.summary + ".",
            "",
            *model_table(cls.Params, search=True),
            "",
        ]
    return "\n".join(lines)


def ros_parameters() -> str:
    """Every ROS 2 parameter of the controller node, with the defaults of ``SeekConfig()``."""
    from sourceseek.ros.config import SeekConfig
    from sourceseek.ros.params import parameter_specs

    lines = [
        "# ROS 2 parameters",
        "",
        "Generated from the controller node's settings (`sourceseek.ros.params`): every key of its "
        "parameter file is a ROS 2 parameter of the same dotted name, listed by `ros2 param "
        "list`, set at start by `--ros-args --params-file FILE` or `-p NAME:=VALUE`, and, where "
        "the last column says live, by `ros2 param set` during a run (validated by the same "
        "rules; applied from the next sample). The values are those in effect with the default "
        "file (the `gekf` design's own defaults): a node shows the ones in effect for its file. "
        "Each design's parameters are `design.NAME` "
        "([design parameters](design-parameters.md)); `design.sample_time` is fixed once the node "
        "runs (its clocks are built on it). NaN, `''` and `[]` mean unset.",
        "",
        "| parameter | type | default | allowed | set | description |",
        "|---|---|---|---|---|---|",
    ]
    for spec in parameter_specs(SeekConfig()).values():
        if spec.name.startswith("design.") and spec.name not in ("design.name", "design.scenario"):
            continue
        value = f"`{spec.value!r}`".replace("|", "\\|")
        lines.append(
            f"| `{spec.name}` | {spec.kind} | {value} | {spec.constraints} | "
            f"{'at start' if spec.read_only else 'live'} | {spec.description} |"
        )
    lines += [
        "| `design.NAME` | by the design | the design's "
        "| [design parameters](design-parameters.md) "
        "| live (`sample_time`: at start) | the design's parameters |",
        "",
    ]
    return "\n".join(lines)


# A page embeds a section of `make run`'s report between these markers; the section (from its
# heading to the next heading) replaces whatever was there, so its numbers are never typed.
REPORT_BLOCK = re.compile(r"(<!-- report: (.+?) -->\n)(.*?)(<!-- /report -->)", re.S)
HEADING = re.compile(r"^(#+) (.+)$", re.M)


def report_sections(report: str) -> dict[str, str]:
    """Each section of the report by its heading's text: the lines under it, to the next
    heading of any level.
    """
    marks = list(HEADING.finditer(report))
    out = {}
    for m, nxt in zip(marks, [*marks[1:], None], strict=True):
        end = nxt.start() if nxt is not None else len(report)
        out[m.group(2).strip()] = report[m.end() : end].strip() + "\n"
    return out


def embed_report(report_dir: Path) -> list[Path]:
    """Fill every page's report blocks from ``report_dir/report.md``; the pages changed."""
    sections = report_sections((report_dir / "report.md").read_text())
    changed = []
    for page in sorted(DOCS.rglob("*.md")):
        if REF in page.parents or DOCS / "results" in page.parents:
            continue
        text = page.read_text()
        rel = Path("results") if page.parent == DOCS else Path("..") / "results"

        def fill(m: re.Match, rel: Path = rel, page: Path = page) -> str:
            title = m.group(2).strip()
            if title not in sections:
                raise SystemExit(f"{page}: the report has no section {title!r}")
            body = re.sub(r"\]\(([\w.-]+\.png)\)", rf"]({rel.as_posix()}/\1)", sections[title])
            return m.group(1) + body + m.group(4)

        new = REPORT_BLOCK.sub(fill, text)
        if new != text:
            page.write_text(new)
            changed.append(page)
    return changed


def import_graph_page() -> str:
    """The layers and their imports, drawn from the code (``tools/import_graph.py``)."""
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    import import_graph

    graph = import_graph.imports()
    bad = import_graph.violations(graph) + [" <-> ".join(c) for c in import_graph.cycles(graph)]
    lines = [
        "# The import graph",
        "",
        "Drawn by `make docs` from the package's imports (annotation-only imports left out). Each",
        "box is a layer (a folder), lowest at the bottom; an arrow is a layer importing a lower",
        "one, labelled with the number of module pairs. A module imports only its own layer and",
        "the layers below it; `designs/` imports nothing from the simulator, the studies or the",
        "front ends, and `studies/` never imports `ros/` or `cli`. The architecture test",
        "(`tests/test_architecture.py`) holds these rules and finds no circle.",
        "",
        "```mermaid",
        import_graph.mermaid(graph),
        "```",
        "",
        f"{len(graph)} modules; rule violations and circles: {len(bad)}.",
        "",
    ]
    return "\n".join(lines + [f"- {b}" for b in bad])


def main() -> None:
    REF.mkdir(parents=True, exist_ok=True)
    subprocess.run(
        [
            str(Path(sys.executable).parent / "typer"),
            "sourceseek.cli",
            "utils",
            "docs",
            "--name",
            "sourceseek",
            "--title",
            "Command-line reference",
            "--output",
            str(REF / "cli.md"),
        ],
        check=True,
        capture_output=True,
    )
    (REF / "scenario-keys.md").write_text(scenario_keys())
    (REF / "design-parameters.md").write_text(design_parameters())
    (REF / "ros-parameters.md").write_text(ros_parameters())
    (REF / "import-graph.md").write_text(import_graph_page())
    report = Path(sys.argv[1]) if len(sys.argv) > 1 else None
    results = DOCS / "results"
    if report is not None:
        shutil.rmtree(results, ignore_errors=True)
        results.mkdir()
        for f in report.iterdir():
            if f.suffix in (".md", ".png"):
                shutil.copy(f, results / f.name)
        embed_report(report)


if __name__ == "__main__":
    main()
