"""Without an extra, the commands that need it say which extra to install (exit 2, one line).

These run where the extra is missing: CI's second environment, `pip install .` with no extras
(`make test-bare`); where it is installed they are skipped.
"""

from __future__ import annotations

import importlib.util

import pytest
from typer.testing import CliRunner

from sourceseek.cli import app


def _missing(module: str) -> pytest.MarkDecorator:
    return pytest.mark.skipif(
        importlib.util.find_spec(module) is not None, reason=f"{module} is installed"
    )


def _run(args: list[str], tmp_path) -> tuple[int, str]:
    res = CliRunner().invoke(app, args, catch_exceptions=False)
    return res.exit_code, res.output


@_missing("optuna")
def test_tune_says_to_install_the_tune_extra(tmp_path):
    code, out = _run(
        ["tune", "paper-sim", "-c", "durr", "--trials", "2", "--out", str(tmp_path)], tmp_path
    )
    assert code == 2 and 'pip install "sourceseek[tune]"' in out
    assert "Traceback" not in out


@_missing("distributed")
def test_a_scheduler_says_to_install_the_dask_extra(tmp_path):
    code, out = _run(
        ["compare", "paper-sim", "--runs", "2", "--scheduler", "tcp://127.0.0.1:9", "--out",
         str(tmp_path)],
        tmp_path,
    )  # fmt: skip
    assert code == 2 and 'pip install "sourceseek[dask]"' in out


@_missing("rclpy")
def test_the_ros_nodes_say_to_install_the_ros_extra(tmp_path):
    for args in (["ros", "seek"], ["ros", "sim", "tb3-light"]):
        code, out = _run(args, tmp_path)
        assert code == 2 and 'pip install "sourceseek[ros]"' in out, out


@_missing("irsim")
def test_the_irsim_check_says_to_install_the_irsim_extra():
    from sourceseek.errors import SourceseekError
    from sourceseek.scenarios.scenario import load_scenario
    from sourceseek.studies.irsim_world import run_in_irsim

    with pytest.raises(SourceseekError, match=r'pip install "sourceseek\[irsim\]"'):
        run_in_irsim(load_scenario("tb3-room"), "gekf", duration=1.0)
