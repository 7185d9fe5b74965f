"""The docs hold true: every Python block in the README and docs/ runs; every `sourceseek ...`
command in their shell blocks names a real command; no docstring cites a file the project
lacks; the README stays a short front page.
"""

from __future__ import annotations

import importlib.util
import re
import shlex
from pathlib import Path

import pytest
from typer.testing import CliRunner

from sourceseek.cli import app

ROOT = Path(__file__).resolve().parent.parent
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
BLOCK = re.compile(r"```(\w+)\n(.*?)```", re.S)


def _blocks(lang: set[str]):
    for page in PAGES:
        for m in BLOCK.finditer(page.read_text()):
            if m.group(1) in lang:
                yield page.name, m.group(2)


@pytest.mark.parametrize(
    "page", [p for p in PAGES if "```python" in p.read_text()], ids=lambda p: p.name
)
def test_python_blocks_run(page, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # what an example writes lands here, never in the repository
    text = page.read_text()
    for module, extra in (("optuna", "tune"), ("distributed", "dask"), ("rclpy", "ros")):
        if f"import {module}" in text or (extra == "tune" and "studies.tuning" in text):
            if importlib.util.find_spec(module) is None:
                pytest.skip(f"an example of {page.name} needs the [{extra}] extra")
    namespace: dict = {}
    for m in BLOCK.finditer(page.read_text()):
        if m.group(1) == "python":
            exec(compile(m.group(2), f"{page.name} block", "exec"), namespace)  # noqa: S102


def _commands():
    out = []
    for name, code in _blocks({"sh", "bash", "console"}):
        for line in code.splitlines():
            line = line.split("#")[0].strip().removeprefix("$ ").removesuffix("&").strip()
            m = re.search(r"(?:^|/)sourceseek (.*)$", line)
            if m and not line.startswith(("export", "kill")):
                words = [w for w in shlex.split(m.group(1)) if not w.startswith("-")]
                sub = words[:2] if words[:1] == ["ros"] else words[:1]
                if sub and not sub[0].isupper():
                    out.append((name, tuple(sub)))
    return sorted(set(out))


@pytest.mark.parametrize(("page", "sub"), _commands())
def test_shell_commands_name_real_commands(page, sub):
    res = CliRunner().invoke(app, [*sub, "--help"])
    assert res.exit_code == 0, f"{page}: `sourceseek {' '.join(sub)}` is not a command"


def test_no_docstring_cites_a_file_the_project_lacks():
    cited = re.compile(r"\b((?:docs|examples|tools|benchmarks|tests)/[A-Za-z0-9_./-]+\.\w+)")
    for path in (ROOT / "src").rglob("*.py"):
        text = path.read_text()
        assert "DESIGN.md" not in text, f"{path.name} cites DESIGN.md"
        for name in cited.findall(text):
            if "*" not in name:
                assert (ROOT / name).exists(), f"{path.name} cites {name}, which is missing"


def test_the_readme_is_a_short_front_page():
    assert len((ROOT / "README.md").read_bytes()) <= 8 * 1024
