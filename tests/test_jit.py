"""The compile policy's cache folder: one that cannot be written never stops the package."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

import pytest

# (the package's smallest cached kernel: a field's values at points)
RUN = "from sourceseek import QuadraticField\nprint(*QuadraticField().value([[0, 0], [1, 1]]))\n"


@pytest.mark.slow  # compiles a kernel into a fresh temporary cache
@pytest.mark.parametrize("variable", ["XDG_CACHE_HOME", "NUMBA_CACHE_DIR"])
def test_an_unwritable_cache_folder_falls_back_to_a_temporary_one(tmp_path, variable):
    blocker = tmp_path / "a-file"
    blocker.write_text("")  # a folder below a file can never be made, even by root
    env = {k: v for k, v in os.environ.items() if k != "NUMBA_CACHE_DIR"}
    env[variable] = str(blocker / "cache")
    res = subprocess.run(
        [sys.executable, "-W", "default", "-c", RUN], capture_output=True, text=True, env=env
    )
    assert res.returncode == 0, res.stderr
    assert res.stdout.split() == ["8.0", "10.0"]  # the paper's 10 - (x-1)^2/2 - 3 (y-1)^2/2
    assert res.stderr.count("cannot be written: compiling into") == 1, res.stderr


def test_another_versions_cache_goes_once_unused_for_a_day_not_at_once(tmp_path):
    root = tmp_path / "sourceseek"
    old, recent = root / "numba-0ld", root / "numba-recent"
    for folder in (old, recent):
        folder.mkdir(parents=True)
    two_days_ago = time.time() - 2 * 86400
    os.utime(old, (two_days_ago, two_days_ago))
    env = {k: v for k, v in os.environ.items() if k != "NUMBA_CACHE_DIR"}
    env["XDG_CACHE_HOME"] = str(tmp_path)
    code = "import numba, sourceseek._jit; print(numba.config.CACHE_DIR)"
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env)
    assert res.returncode == 0, res.stderr
    here = res.stdout.strip()
    assert here.startswith(str(root / "numba-")) and os.path.isdir(here)
    assert not old.exists()  # unused for two days
    assert recent.exists()  # perhaps another checkout's, in use


PROBE = (
    "import sourceseek\n"
    "from sourceseek import QuadraticField\n"
    "from sourceseek.world.fields import _field_values\n"
    "QuadraticField().value([[0, 0], [1, 1]])\n"
    "s = _field_values.stats\n"
    "print(sourceseek.__file__, sum(s.cache_hits.values()), sum(s.cache_misses.values()))\n"
)


@pytest.mark.slow  # compiles a kernel into a fresh cache
def test_a_copy_of_the_same_sources_elsewhere_loads_the_compiled_cache(tmp_path):
    import sourceseek

    here = Path(sourceseek.__file__).parent
    shutil.copytree(here, tmp_path / "copy" / "sourceseek", ignore=shutil.ignore_patterns("*.pyc"))
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path / "cache")}
    env.pop("PYTHONPATH", None)

    def probe(path: Path | None) -> list[str]:
        run_env = env if path is None else {**env, "PYTHONPATH": str(path)}
        res = subprocess.run(
            [sys.executable, "-c", PROBE],
            capture_output=True,
            text=True,
            env=run_env,
            cwd=tmp_path,
        )
        assert res.returncode == 0, res.stderr
        return res.stdout.split()

    first, second = probe(None), probe(tmp_path / "copy")
    assert first[0] == str(here / "__init__.py") and first[1:] == ["0", "1"]  # compiled
    assert second[0] == str(tmp_path / "copy" / "sourceseek" / "__init__.py")
    assert second[1:] == ["1", "0"]  # loaded: the cache is the sources', not the folder's
    (tmp_path / "copy" / "sourceseek" / "world" / "fields.py").write_text(
        (here / "world" / "fields.py").read_text() + "\n# changed\n"
    )
    assert probe(tmp_path / "copy")[1:] == ["0", "1"]  # other sources: compiled afresh
