"""The compile policy's cache folder: one that cannot be written never stops the package."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest

RUN = (
    "from sourceseek import Durr, QuadraticField, Unicycle, simulate\n"
    "r = simulate(Durr(), QuadraticField(), Unicycle((2.0, 2.0)), 0.05)\n"
    "print(r.time.size)\n"
)


@pytest.mark.slow  # compiles a design into a fresh temporary cache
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
    assert res.stdout.split() == ["6"]
    assert res.stderr.count("cannot be written: compiling into") == 1, res.stderr
