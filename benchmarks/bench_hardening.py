"""Hostile input, re-run: bad files and arguments on the command line, hostile readings into every
design, and a bag writer killed with SIGKILL. Writes the table to ``docs/hardening.md`` and
prints it (``make bench``, or ``python benchmarks/bench_hardening.py``).

Each command case runs ``sourceseek`` in a fresh process in a scratch folder and records its
exit code, whether it printed a traceback, its wall time (a hang is > 120 s), the length of its
error message, and whether it wrote anything outside ``--out``.
"""

from __future__ import annotations

import math
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from sourceseek.designs import REGISTRY

ROOT = Path(__file__).resolve().parent.parent
DOCS = ROOT / "docs" / "hardening.md"
SOURCESEEK = str(Path(sys.executable).parent / "sourceseek")
HANG = 120.0  # s

BASE = """name = "{name}"
duration = {duration}
clock = "sampled"
metric_radius = 0.1
{top}
[field]
type = "light"
intensity = 0.152
center = [0.6, 0.4]
height = 0.4
{field}
[robot]
type = "differential"
preset = "burger"
start = [1.3, 0.85]
{robot}
[noise]
std = 0.005
{noise}
[sensor]
quantisation = 0.001
{sensor}
[controllers.gekf]
sample_time = 0.1
dither_frequency = 4.0
{gekf}
"""


def scenario(**parts: str) -> str:
    keys = ("name", "duration", "top", "field", "robot", "noise", "sensor", "gekf")
    values = {k: "" for k in keys} | {"name": "case", "duration": "10.0"} | parts
    return BASE.format(**values)


def nested_sum(depth: int) -> str:
    inner = '{type = "gaussian", peak = 1.0, center = [0.0, 0.0], width = [1.0, 1.0]}'
    for _ in range(depth):
        inner = '{type = "sum", components = [' + inner + "]}"
    return (
        'name = "deep"\nduration = 10.0\n[field]\ntype = "sum"\ncomponents = ['
        + inner
        + ']\n[robot]\ntype = "unicycle"\nstart = [1.0, 1.0]\n[controllers.durr]\n'
    )


YAML = """node_name: sourceseek_seek
use_sim_time: true
design: {{name: gekf, sample_time: 0.1, dither_frequency: 4.0{params}}}
{extra}
"""

# (what, file name, file text or bytes, arguments after the file; "{out}" is --out's folder)
SCENARIO_CASES: list[tuple[str, str, str | bytes, list[str]]] = [
    ("name climbs out of --out", "a.toml", scenario(name="../../escaped"), []),
    ("name is an absolute path", "a.toml", scenario(name="/tmp/sourceseek-escaped"), []),
    ("empty name", "a.toml", scenario(name=""), []),
    ("duration = inf", "a.toml", scenario(duration="inf"), []),
    ("duration = true", "a.toml", scenario(duration="true"), []),
    (
        'a number as text: objective_gain = "4.0"',
        "a.toml",
        scenario(gekf='objective_gain = "4.0"'),
        [],
    ),
    ("turn_rate = nan", "a.toml", scenario(gekf="turn_rate = nan"), []),
    ("initial_amplitude = inf", "a.toml", scenario(gekf="initial_amplitude = inf"), []),
    (
        "sample time 1e-9",
        "a.toml",
        scenario(gekf="sample_time = 1e-9").replace("sample_time = 0.1\n", "", 1),
        [],
    ),
    (
        "sample time inf",
        "a.toml",
        scenario(gekf="sample_time = inf").replace("sample_time = 0.1\n", "", 1),
        [],
    ),
    ("plant_step = 1e-12", "a.toml", scenario(top="plant_step = 1e-12"), []),
    ("sensor delay 1e9 samples", "a.toml", scenario(sensor="delay = 1000000000"), []),
    ("duration = 1e7 s (memory)", "a.toml", scenario(duration="1e7"), []),
    ("duration = 1e9 s", "a.toml", scenario(duration="1e9"), []),
    ("robot speed limit inf", "a.toml", scenario(robot="max_speed = inf"), []),
    ("negative seed", "a.toml", scenario(top="seed = -1"), []),
    ("offset nan", "a.toml", scenario(field="offset = nan"), []),
    ("a sum nested 500 deep", "a.toml", nested_sum(500), []),
    ("TOML nested 50,000 deep", "a.toml", "x = " + "[" * 50_000 + "]" * 50_000 + "\n", []),
    ("not UTF-8", "a.toml", b'name = "\xff\xfe"\n', []),
    ("binary file", "a.toml", bytes(range(256)) * 4, []),
    ("--out names a file", "a.toml", scenario(), ["--out", "{file}"]),
    ("--json names a folder", "a.toml", scenario(), ["--json", "{bagparent}"]),
    ("--out under a file", "a.toml", scenario(), ["--out", "{file}/sub"]),
    ("--bag names an existing folder", "a.toml", scenario(), ["--bag", "{bagparent}"]),
    ("--duration -1", "a.toml", scenario(), ["--duration", "-1"]),
]

NODE_CASES: list[tuple[str, str]] = [
    ("measurement_timeout: .inf", YAML.format(params="", extra="measurement_timeout: .inf")),
    ("measurement offset: .nan", YAML.format(params="", extra="measurement: {offset: .nan}")),
    ("duplicate key", YAML.format(params="", extra="use_sim_time: false")),
    ("qos_depth: 2**70", YAML.format(params="", extra=f"qos_depth: {2**70}")),
    ("ros__parameters: 5", "sourceseek_seek:\n  ros__parameters: 5\n"),
    ("integer keys", YAML.format(params="", extra="1: 2")),
    ("invalid node name", YAML.format(params="", extra="").replace("sourceseek_seek", "9 bad")),
    ("design parameter inf", YAML.format(params=", objective_gain: .inf", extra="")),
    ("not UTF-8", "node_name: \udcff"),
]


def run_case(cmd: list[str], cwd: Path, out: Path) -> dict:
    before = {p for p in cwd.rglob("*")}
    t0 = time.monotonic()
    try:
        res = subprocess.run(cmd, cwd=cwd, capture_output=True, text=True, timeout=HANG)
        code, text = res.returncode, res.stdout + res.stderr
    except subprocess.TimeoutExpired:
        code, text = None, ""
    wall = time.monotonic() - t0
    after = {p for p in cwd.rglob("*")}
    outside = [p for p in after - before if out not in p.parents and p != out]
    outside += list(Path(tempfile.gettempdir()).glob("sourceseek-escaped*"))
    outside += [p for p in cwd.parent.rglob("escaped*") if p not in before]
    msg = " ".join(text.split()) if code == 2 else ""
    return {
        "code": code,
        "traceback": "Traceback" in text,
        "wall": wall,
        "message": len(msg),
        "outside": len(outside),
    }


def command_cases(tmp: Path) -> list[tuple[str, dict]]:
    rows = []
    for i, (what, fname, text, args) in enumerate(SCENARIO_CASES):
        cwd = tmp / f"s{i}" / "a" / "b"
        cwd.mkdir(parents=True)
        out = cwd / "out"
        (cwd / "file").write_text("x")
        (cwd / "bags" / "case-gekf").mkdir(parents=True)
        path = cwd / fname
        path.write_bytes(text if isinstance(text, bytes) else text.encode())
        args = [a.format(out=out, file=cwd / "file", bagparent=cwd / "bags") for a in args] or []
        if "--out" not in args:
            args = [*args, "--out", str(out)]
        rows.append(
            (f"scenario: {what}", run_case([SOURCESEEK, "run", str(path), *args], cwd, out))
        )
    for i, (what, text) in enumerate(NODE_CASES):
        cwd = tmp / f"n{i}"
        cwd.mkdir()
        path = cwd / "node.yaml"
        path.write_bytes(text.encode("utf-8", "surrogateescape"))
        rows.append(
            (
                f"node file: {what}",
                run_case([SOURCESEEK, "ros", "seek", "--params", str(path)], cwd, cwd / "none"),
            )
        )
    cwd = tmp / "cli"
    cwd.mkdir()
    for what, args in (
        ("ros sim --wait -1", ["ros", "sim", "tb3-light", "--wait", "-1"]),
        ("ros sim --stop-within -1", ["ros", "sim", "tb3-light", "--stop-within", "-1"]),
        ("compare --noise 1e300", ["compare", "tb3-light", "--noise", "1e300", "--runs", "2"]),
        ("compare --runs 0", ["compare", "tb3-light", "--runs", "0"]),
        ("tune --params nosuch=1:2", ["tune", "tb3-light", "-c", "gekf", "--params", "nosuch=1:2"]),
        (
            "tune --storage unopenable",
            ["tune", "tb3-light", "-c", "gekf", "--storage", "sqlite:////nonexistent/x.db"],
        ),
        (
            "--scheduler unreachable",
            ["compare", "tb3-light", "--runs", "2", "--scheduler", "tcp://127.0.0.1:9"],
        ),
    ):
        rows.append(
            (
                f"argument: {what}",
                run_case(
                    [SOURCESEEK, *args, "--out", str(cwd / "out")]
                    if args[0] in ("compare", "tune")
                    else [SOURCESEEK, *args],
                    cwd,
                    cwd / "out",
                ),
            )
        )
    return rows


HOSTILE = [1e308, -1e308, 1e200, 1e30, -1e30, 5e-324, math.nan, math.inf, -math.inf]


def _burst(c, readings) -> tuple[int, int, list[list[float]]]:
    """Feed ``readings`` to controller ``c``; its non-finite commands, commands over 1e6, and
    every command.
    """
    bad = over = 0
    cmds = []
    for k, y in enumerate(readings):
        cmd = c.step(0.1 * k, y, 0.0)
        vals = [getattr(cmd, f) for f in cmd.__dataclass_fields__]
        bad += not all(math.isfinite(v) for v in vals)
        over += any(abs(v) > 1e6 for v in vals)
        cmds.append(vals)
    return bad, over, cmds


def hostile_readings() -> list[tuple[str, int, int, int]]:
    """Per design: non-finite commands, commands over 1e6, and the samples of good data after
    the burst until it moves again (within ten times its speed before the burst).
    """
    rows = []
    rng = np.random.default_rng(0)
    good = [0.5 + 0.002 * j + 0.001 * rng.standard_normal() for j in range(230)]
    readings = good[:30] + HOSTILE * 3 + good[30:]
    for name, cls in REGISTRY.items():
        kw = {"sample_time": 0.1}
        if "dither_frequency" in cls.Params.model_fields:
            kw["dither_frequency"] = 4.0
        c = cls(**kw)
        c.reset(0.0, 0.0)
        bad, over, cmds = _burst(c, readings)
        before = max(abs(v[0]) for v in cmds[:30])
        after = cmds[30 + 3 * len(HOSTILE) :]
        resumed = next(
            (j for j, v in enumerate(after) if 0 < abs(v[0]) <= 10 * max(before, 1e-9)), -1
        )
        rows.append((name, bad, over, resumed))
    return rows


# the writer to be killed, shared with tests/ros/test_bag_crash.py
VICTIM = Path(__file__).parent.parent / "tools" / "bag_writer_victim.py"


def kill_9(tmp: Path) -> tuple[int, int]:
    from sourceseek.ros.bag import read_bag, reindex_bag

    bag, progress = tmp / "bag", tmp / "progress"
    child = subprocess.Popen([sys.executable, str(VICTIM), str(bag), str(progress)])
    while not (progress.exists() and int(progress.read_text()) >= 500):
        time.sleep(0.05)
    child.send_signal(signal.SIGKILL)
    child.wait()
    written = int(progress.read_text())
    reindex_bag(bag, tmp / "recovered")
    kept = len(read_bag(tmp / "recovered")["/light"])
    return written, written - kept


def main() -> None:
    with tempfile.TemporaryDirectory() as tmp:
        rows = command_cases(Path(tmp))
        written, lost = kill_9(Path(tmp))
    designs = hostile_readings()
    tracebacks = sum(r["traceback"] for _, r in rows)
    hangs = sum(r["code"] is None for _, r in rows)
    silent = sum(r["code"] == 0 for _, r in rows)
    outside = sum(r["outside"] for _, r in rows)
    longest = max(r["message"] for _, r in rows)
    lines = [
        "# Hardening: hostile input, re-run",
        "",
        "Generated by `make bench` (`benchmarks/bench_hardening.py`): every case runs "
        "`sourceseek` in a fresh process in a scratch folder.",
        "",
        f"**{len(rows)} bad files and arguments: {tracebacks} tracebacks, {hangs} hangs, "
        f"{silent} silent acceptances, {outside} files outside `--out`; the longest error "
        f"message {longest} characters.** A bag writer killed with SIGKILL after {written} "
        f"messages at 100 a second lost {lost} ({lost / 100:.2f} s) and read back after "
        "`sourceseek bag reindex`.",
        "",
        "Checked by the tests rather than here, because they need ROS 2 processes: both "
        "nodes killed with SIGKILL mid-run (`tests/ros/test_ros_e2e.py`: each bag reindexes and "
        "holds every reading but the last second's), a simulator killed under sim time (the "
        "wall-clock watchdog sends a zero Twist: `tests/ros/test_ros_ticks.py`), and 1e200, 1e308 "
        "and 1e30 into the node's input (`tests/ros/test_ros_nodes.py`: the design is seeking "
        "again within a second of good data).",
        "",
        "| case | exit code | traceback | s | message chars | files outside --out |",
        "|---|---|---|---|---|---|",
    ]
    for what, r in rows:
        code = "hang" if r["code"] is None else str(r["code"])
        lines.append(
            f"| {what} | {code} | {'yes' if r['traceback'] else 'no'} | {r['wall']:.1f} | "
            f"{r['message']} | {r['outside']} |"
        )
    lines += [
        "",
        "## Hostile readings into every design",
        "",
        "Thirty good readings, then 1e308, -1e308, 1e200, ±1e30, a subnormal, NaN and ±inf three "
        "times over, then good readings again (the controller object: the code the ROS node "
        "runs).",
        "",
        "| design | non-finite commands | commands over 1e6 | good samples until it moves |",
        "|---|---|---|---|",
    ]
    for name, bad, over, resumed in designs:
        lines.append(f"| `{name}` | {bad} | {over} | {resumed if resumed >= 0 else 'never'} |")
    text = "\n".join(lines) + "\n"
    DOCS.write_text(text)
    print(text)


if __name__ == "__main__":
    main()
