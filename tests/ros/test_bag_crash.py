"""A bag survives its writer's kill -9: at most the last second of messages is lost, and
``sourceseek bag reindex`` turns what is on disk into a complete bag that reads back.
"""

from __future__ import annotations

import signal
import subprocess
import sys
import time
from pathlib import Path

from typer.testing import CliRunner

from sourceseek.cli import app
from sourceseek.ros.bag import FLUSH_EVERY, read_bag

# the writer to be killed, shared with the hardening benchmark
VICTIM = Path(__file__).parents[2] / "tools" / "bag_writer_victim.py"


def test_kill_9_loses_at_most_a_second_and_the_bag_reindexes(tmp_path):
    bag, progress = tmp_path / "bag", tmp_path / "progress"
    child = subprocess.Popen([sys.executable, str(VICTIM), str(bag), str(progress)])
    try:
        deadline = time.monotonic() + 60
        while not (progress.exists() and int(progress.read_text()) >= 300):
            assert time.monotonic() < deadline and child.poll() is None
            time.sleep(0.05)
    finally:
        child.send_signal(signal.SIGKILL)
        child.wait()
    written = int(progress.read_text())
    assert not (bag / "metadata.yaml").exists()  # the writer never closed the bag
    out = tmp_path / "recovered"
    res = CliRunner().invoke(app, ["bag", "reindex", str(bag), "--out", str(out)])
    assert res.exit_code == 0, res.output
    msgs = read_bag(out)["/light"]
    values = [m.data for _, m in msgs]
    assert values == [float(k) for k in range(1, len(values) + 1)]  # in order, none missing
    # lost: at most what came in the last flush interval (100 messages a second), plus slack
    # for the child's own pace
    assert len(values) >= written - 100 * FLUSH_EVERY - 30


def test_reindex_refuses_what_is_not_a_bag(tmp_path):
    res = CliRunner().invoke(app, ["bag", "reindex", str(tmp_path), "--out", str(tmp_path / "o")])
    assert res.exit_code == 2 and "no .mcap file" in res.output
