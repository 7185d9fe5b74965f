"""Hostile input, re-run: bad files and arguments on the command line, hostile readings into every
design, and a bag writer killed with SIGKILL. Writes the table to ``docs/hardening.md`` and
prints it (``make bench``, or ``python benchmarks/bench_hardening.py``).

Each command case runs ``sourceseek`` in a fresh process in a scratch folder and records its
exit code, whether it printed a traceback, its wall time (a hang is > 120 s), the length of its
error message, and whether it wrote anything outside ``--out``.
"""

from __future__ import annotations

import math
import os
import signal
import socket
import subprocess
import sys
import tempfile
import threading
import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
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
    ("measurement delay: -1", YAML.format(params="", extra="measurement: {delay: -1.0}")),
    ("duplicate key", YAML.format(params="", extra="use_sim_time: false")),
    ("qos_depth: 2**70", YAML.format(params="", extra=f"qos_depth: {2**70}")),
    ("ros__parameters: 5", "sourceseek_seek:\n  ros__parameters: 5\n"),
    ("integer keys", YAML.format(params="", extra="1: 2")),
    ("invalid node name", YAML.format(params="", extra="").replace("sourceseek_seek", "9 bad")),
    ("design parameter inf", YAML.format(params=", objective_gain: .inf", extra="")),
    ("not UTF-8", "node_name: \udcff"),
]


def run_case(cmd: list[str], cwd: Path, out: Path, env: dict | None = None) -> dict:
    """Run ``cmd`` in ``cwd`` as a user would, in a process of its own: its exit code, whether
    it printed a traceback, its wall time, its error message's length, the files it wrote
    outside ``out`` and its peak memory (its own largest resident size, from ``wait4``).
    """
    before = {p for p in cwd.rglob("*")}
    t0 = time.monotonic()
    with tempfile.TemporaryFile() as log:
        child = subprocess.Popen(
            cmd, cwd=cwd, stdout=log, stderr=log, env={**os.environ, **(env or {})}
        )
        timer = threading.Timer(HANG, child.kill)
        timer.start()
        _, status, usage = os.wait4(child.pid, 0)
        child.returncode = os.waitstatus_to_exitcode(status)
        hung = not timer.is_alive()
        timer.cancel()
        log.seek(0)
        text = log.read().decode("utf-8", "replace")
    wall = time.monotonic() - t0
    code = None if hung else child.returncode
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
        "peak_mib": usage.ru_maxrss / 1024,
    }


@dataclass
class Case:
    """One hostile input: a command line (``{dir}`` is the case's own folder, ``{out}`` its
    ``--out``), the files it reads, and whether a refusal (exit 2) is the only right answer
    (``refuse``) or a clean run is right too (``either``: generated tables may be valid).
    """

    group: str
    what: str
    args: list[str]
    files: dict[str, str | bytes] = field(default_factory=dict)
    expect: str = "refuse"
    env: dict[str, str] = field(default_factory=dict)


GROUPS = {
    "paths": "names that become file names, and output paths",
    "vary": "[vary] tables: choices, ranges, joint constraints (hand-written and generated)",
    "sizes": "sizes nothing bounded: runs, files, fields",
    "scheduler": "--scheduler addresses",
    "ranges": "numbers that mean nothing: every design parameter at +-1e300, and the rest",
    "node": "the node's parameter file",
    "args": "arguments and older cases",
    "fixes": "smaller tracebacks",
    "world": "walls, maps, furniture, the lidar, the safety layer, the sensor's response",
}

PENTAGRAM = "[[1.0, 0.0], [-0.81, 0.59], [0.31, -0.95], [0.31, 0.95], [-0.81, -0.59]]"
HOSTILE_NAMES = ["../../escaped", "/tmp/sourceseek-escaped", "a/b", "..", "", "x" * 101, "-x"]
SWEEP = ["-c", "gekf", "--grid", "objective_gain=1,2", "--runs", "1"]
SUITE = """name = "{name}"
runs = 1
designs = {designs}
[base]
duration = 2.0
[base.field]
type = "light"
intensity = 0.152
center = [0.6, 0.4]
height = 0.4
[base.robot]
type = "differential"
preset = "burger"
start = [1.3, 0.85]
[families.{family}]
"""


def suite(name: str = "s", family: str = "f", designs: str = '["gekf"]') -> str:
    return SUITE.format(name=name, family=family, designs=designs)


def path_cases() -> list[Case]:
    cases = []
    for name in HOSTILE_NAMES:
        text = scenario(name=name.replace('"', ""), duration="2.0")
        for cmd, extra in (
            ("run", []),
            ("compare", ["--runs", "1"]),
            ("sweep", SWEEP),
            ("tune", ["-c", "gekf", "--trials", "1", "--runs-per-trial", "1"]),
        ):
            cases.append(
                Case(
                    "paths",
                    f"{cmd}: scenario name {name!r}",
                    [cmd, "{dir}/a.toml", *extra],
                    {"a.toml": text},
                )
            )
        cases.append(
            Case(
                "paths",
                f"benchmark: suite name {name!r}",
                ["benchmark", "{dir}/s.toml"],
                {"s.toml": suite(name=name)},
            )
        )
        fam = f'"{name}"'
        cases.append(
            Case(
                "paths",
                f"benchmark: family name {name!r}",
                ["benchmark", "{dir}/s.toml"],
                {"s.toml": suite(family=fam)},
            )
        )
        cases.append(
            Case(
                "paths",
                f"tune: --study {name!r}",
                ["tune", "tb3-light", "-c", "gekf", "--trials", "1", "--study", name],
            )
        )
    return cases


VARY_BAD = [
    ("a bad middle choice: [0.4, 'x', 0.5]", '"noise.std" = {choices = [0.004, "x", 0.005]}'),
    ("a NaN middle choice", '"noise.std" = {choices = [0.004, nan, 0.005]}'),
    (
        "an unknown preset between two",
        '"robot.preset" = {choices = ["burger", "bogus", "waffle_pi"]}',
    ),
    (
        "a negative gain between two",
        '"controllers.gekf.objective_gain" = {choices = [1.0, -2.0, 3.0]}',
    ),
    ("a name with a path among choices", 'name = {choices = ["a", "../b", "c"]}'),
    ("a float range into an integer key", "seed = [0, 5]"),
    (
        "a sensor range that can invert",
        '"sensor.range.0" = [0.0, 0.5]\n"sensor.range.1" = [0.3, 1.0]',
    ),
    ("a three-part list as a range", '"noise.std" = [0.4, "x", 0.5]'),
    ("an inverted range", '"field.height" = [0.5, 0.3]'),
    ("an infinite range", '"field.height" = [0.3, inf]'),
    ("a log range through zero", '"noise.std" = {low = 0.0, high = 0.01, log = true}'),
    ("no such setting", '"field.nosuch" = [0.1, 0.2]'),
    ("an index past the list", '"robot.start.2" = [0.1, 0.2]'),
    ("empty choices", '"noise.std" = {choices = []}'),
    ("start_bearing without start_distance", "start_bearing = [0.0, 1.0]"),
    ("a start distance of zero", "start_distance = [0.0, 1.0]"),
    ("a NaN start distance choice", "start_distance = {choices = [1.0, nan]}"),
]
FENCE_VARY = (
    "a fence box that can invert",
    '"fence.box.0" = [-1.0, 0.5]\n"fence.box.2" = [0.0, 2.0]',
)


def generated_vary_tables(n: int = 60) -> list[str]:
    """``n`` [vary] tables hypothesis draws (derandomised: the same tables every time)."""
    from hypothesis import HealthCheck, Phase, given, settings
    from hypothesis import strategies as st

    keys = [
        "noise.std",
        "sensor.range.0",
        "sensor.range.1",
        "robot.preset",
        "field.height",
        "field.intensity",
        "controllers.gekf.objective_gain",
        "start_distance",
        "heading",
        "seed",
    ]
    value = st.one_of(
        st.floats(-2, 3, allow_nan=False, width=32),
        st.sampled_from([0, 1, -1, 2, '"burger"', '"bogus"', '"../x"', "true", "nan", "inf"]),
    )
    spec = st.one_of(
        st.tuples(value, value).map(lambda t: f"[{t[0]}, {t[1]}]"),
        st.lists(value, min_size=0, max_size=4).map(
            lambda v: "{choices = [" + ", ".join(map(str, v)) + "]}"
        ),
    )
    tables: list[str] = []

    @settings(
        max_examples=n,
        derandomize=True,
        database=None,
        phases=[Phase.generate],
        suppress_health_check=list(HealthCheck),
    )
    @given(st.dictionaries(st.sampled_from(keys), spec, min_size=1, max_size=4))
    def collect(table):
        tables.append("\n".join(f'"{k}" = {v}' for k, v in table.items()))

    collect()
    return tables[:n]


def vary_cases() -> list[Case]:
    cases = []
    for what, body in VARY_BAD:
        cases.append(
            Case(
                "vary",
                what,
                ["run", "{dir}/a.toml", "--no-plot"],
                {"a.toml": scenario(top="", robot="") + "\n[vary]\n" + body + "\n"},
            )
        )
    fenced = (
        scenario() + "\n[fence]\nbox = [-1.0, -1.0, 3.0, 3.0]\n\n[vary]\n" + FENCE_VARY[1] + "\n"
    )
    cases.append(
        Case("vary", FENCE_VARY[0], ["run", "{dir}/a.toml", "--no-plot"], {"a.toml": fenced})
    )
    for i, body in enumerate(generated_vary_tables()):
        text = scenario(duration="2.0") + "\n[vary]\n" + body + "\n"
        cases.append(
            Case(
                "vary",
                f"generated table {i}",
                ["compare", "{dir}/a.toml", "--runs", "3", "--no-plot"],
                {"a.toml": text},
                expect="either",
            )
        )
    return cases


def _npy(shape: tuple[int, ...], data_bytes: int = 0) -> bytes:
    import io

    buf = io.BytesIO()
    np.lib.format.write_array_header_1_0(
        buf, {"descr": "<f8", "fortran_order": False, "shape": shape}
    )
    return buf.getvalue() + b"\0" * data_bytes


def _map_scenario(path: str) -> str:
    return (
        'name = "m"\nduration = 5.0\n[field]\ntype = "map"\npath = "' + path + '"\nspacing = 0.1\n'
        '[robot]\ntype = "unicycle"\nstart = [0.2, 0.2]\n[controllers.durr]\nsample_time = 0.1\n'
        "dither_frequency = 4.0\n"
    )


def _npy_of(values: np.ndarray) -> bytes:
    import io

    buf = io.BytesIO()
    np.save(buf, values)
    return buf.getvalue()


def size_cases() -> list[Case]:
    big = "1000000000"
    part = '{type = "gaussian", peak = 1.0, center = [0.0, 0.0], sigma = 1.0}'
    sum5000 = scenario().replace(
        'type = "light"\nintensity = 0.152\ncenter = [0.6, 0.4]\nheight = 0.4\n',
        'type = "sum"\ncomponents = [' + ", ".join([part] * 5000) + "]\n",
    )
    return [
        Case("sizes", "benchmark --runs 1e9", ["benchmark", "rooms", "--runs", big, "--no-plot"]),
        Case("sizes", "sweep --runs 1e9", ["sweep", "tb3-light", *SWEEP[:-1], big]),
        Case(
            "sizes",
            "tune --runs-per-trial 1e9",
            ["tune", "tb3-light", "-c", "gekf", "--runs-per-trial", big],
        ),
        Case(
            "sizes",
            "tune --validate 1e9",
            ["tune", "tb3-light", "-c", "gekf", "--trials", "1", "--validate", big],
        ),
        Case(
            "sizes",
            "compare --runs 1e9, metrics only",
            ["compare", "tb3-light", "--runs", big, "--no-plot"],
        ),
        Case(
            "sizes",
            "compare --runs 1e7 with figures",
            ["compare", "tb3-light", "--runs", "10000000"],
        ),
        Case(
            "sizes",
            "compare --runs 1e7 with --json",
            ["compare", "tb3-light", "--runs", "10000000", "--no-plot", "--json", "{dir}/m.json"],
        ),
        Case(
            "sizes",
            "a sweep grid of 1e8 points",
            [
                "sweep",
                "tb3-light",
                "-c",
                "gekf",
                "--grid",
                "objective_gain=" + ",".join(str(1 + i / 10**4) for i in range(10**4)),
                "--grid",
                "hpf_gain=" + ",".join(str(1 + i / 10**4) for i in range(10**4)),
                "--runs",
                "1",
            ],
        ),
        Case(
            "sizes",
            ".npy whose 128-byte header claims 1e5 x 1e5",
            ["run", "{dir}/a.toml"],
            {"a.toml": _map_scenario("m.npy"), "m.npy": _npy((100_000, 100_000))},
        ),
        Case(
            "sizes",
            "a 0-byte .npy",
            ["run", "{dir}/a.toml"],
            {"a.toml": _map_scenario("m.npy"), "m.npy": b""},
        ),
        Case(
            "sizes",
            "a truncated .npy",
            ["run", "{dir}/a.toml"],
            {"a.toml": _map_scenario("m.npy"), "m.npy": _npy((50, 50), 100)},
        ),
        Case(
            "sizes",
            "a TOML key of 50,000 dotted parts",
            ["run", "{dir}/a.toml"],
            {"a.toml": "a" + ".a" * 49_999 + " = 1\n"},
        ),
        Case(
            "sizes",
            "a 5 MiB TOML file",
            ["run", "{dir}/a.toml"],
            {"a.toml": scenario() + "# " + "x" * (5 * 2**20) + "\n"},
        ),
        Case("sizes", "a sum of 5,000 Gaussians", ["run", "{dir}/a.toml"], {"a.toml": sum5000}),
        Case(
            "sizes",
            "a map of zeros",
            ["run", "{dir}/a.toml"],
            {"a.toml": _map_scenario("m.npy"), "m.npy": _npy_of(np.zeros((20, 20)))},
        ),
        Case(
            "sizes",
            "a constant map",
            ["run", "{dir}/a.toml"],
            {"a.toml": _map_scenario("m.npy"), "m.npy": _npy_of(np.full((20, 20), 3.0))},
        ),
        Case(
            "sizes",
            "a map of 1e308",
            ["run", "{dir}/a.toml"],
            {"a.toml": _map_scenario("m.npy"), "m.npy": _npy_of(np.full((20, 20), 1e308))},
        ),
        Case(
            "sizes",
            "a map with one cell of 1e308",
            ["run", "{dir}/a.toml"],
            {
                "a.toml": _map_scenario("m.npy"),
                "m.npy": _npy_of(np.pad(np.ones((1, 1)) * 1e308, 5)),
            },
        ),
    ]


def scheduler_cases(port: int) -> list[Case]:
    urls = [
        "tcp://",
        "http://127.0.0.1:8786",
        "inproc://x",
        "ucx://127.0.0.1:8786",
        "tls://127.0.0.1:8786",
        f"tcp://127.0.0.1:{port}",
        "tcp://127.0.0.1:9",
        "tcp://256.1.1.1:8786",
        "tcp://127.0.0.1:99999",
        "127.0.0.1:8786",
    ]
    cases = []
    for url in urls:
        what = "a port that speaks first" if url.endswith(f":{port}") else url
        cases.append(
            Case(
                "scheduler",
                f"compare --scheduler {what}",
                ["compare", "tb3-light", "--runs", "2", "--no-plot", "--scheduler", url],
            )
        )
        cases.append(
            Case(
                "scheduler",
                f"tune --scheduler {what}",
                ["tune", "tb3-light", "-c", "gekf", "--trials", "1", "--scheduler", url],
            )
        )
    return cases


def range_cases() -> list[Case]:
    """Every numeric parameter of every design at +-1e300 in a scenario, then the rest."""
    from sourceseek.strict import numeric

    cases = []
    for name, cls in REGISTRY.items():
        robot = (
            '[robot]\ntype = "unicycle"\nstart = [1.0, 1.0]\n'
            if cls.robot_kind == "holonomic"
            else '[robot]\ntype = "differential"\npreset = "burger"\nstart = [1.0, 1.0]\n'
        )
        if cls.robot_kind == "holonomic":
            robot = '[robot]\ntype = "point"\nstart = [1.0, 1.0]\n'
        for pname, info in cls.Params.model_fields.items():
            if not numeric(info.annotation):
                continue
            for value in ("1e300", "-1e300"):
                body = f"sample_time = 0.1\n{pname} = {value}\n".replace(
                    "sample_time = 0.1\nsample_time", "sample_time"
                )
                text = (
                    f'name = "r"\nduration = 5.0\n[field]\ntype = "quadratic"\npeak = 1.0\n'
                    "center = [0.0, 0.0]\n"
                    f"curvature = [1.0, 1.0]\n{robot}[controllers.{name}]\n{body}"
                )
                cases.append(
                    Case(
                        "ranges",
                        f"{name}.{pname} = {value}",
                        ["run", "{dir}/a.toml", "--no-plot"],
                        {"a.toml": text},
                    )
                )
    more = [
        (
            "a light of intensity 1e308",
            scenario().replace("intensity = 0.152", "intensity = 1e308"),
        ),
        (
            "start = [1e300, 1e300]",
            scenario().replace("start = [1.3, 0.85]", "start = [1e300, 1e300]"),
        ),
        (
            "a moving source with a negative time",
            scenario(
                field='[field.moving]\nmode = "jump"\ntimes = [-1.0, 5.0]\n'
                "positions = [[0.6, 0.4], [1.0, 0.4]]"
            ),
        ),
        ("a light height of 1e6 m", scenario().replace("height = 0.4", "height = 1e6")),
        ("a light at 1e5 m", scenario().replace("center = [0.6, 0.4]", "center = [1e5, 0.4]")),
        ("ambient light 1e300", scenario(field="ambient = 1e300")),
        ("field scale 1e300", scenario(field="scale = 1e300")),
        ("noise std 1e300", scenario(noise="").replace("std = 0.005", "std = 1e300")),
        ("sensor offset 1e300", scenario(robot="sensor_offset = 1e300")),
        ("a wheel radius of 1e-9", scenario(robot="wheel_radius = 1e-9")),
        ("max_linear = 1e300", scenario(robot="max_linear = 1e300")),
        ("max_angular = -inf", scenario(robot="max_angular = -inf")),
        ("odometry drift 1e300", scenario(robot="odometry_drift = 1e300")),
        (
            "a pentagram fence",
            scenario() + f"\n[fence]\npolygon = {PENTAGRAM}\n",
        ),
        (
            "a crossed quadrilateral fence",
            scenario() + "\n[fence]\npolygon = [[0.0, 0.0], [2.0, 0.0], [2.0, 1.0], [1.0, -1.0]]\n",
        ),
        ("a fence at 1e300", scenario() + "\n[fence]\nbox = [0.0, 0.0, 1e300, 1.0]\n"),
    ]
    for what, text in more:
        cases.append(Case("ranges", what, ["run", "{dir}/a.toml", "--no-plot"], {"a.toml": text}))
    cases.append(
        Case("ranges", "--duration 1e-9", ["run", "tb3-light", "--duration", "1e-9", "--no-plot"])
    )
    return cases


def node_cases() -> list[Case]:
    extra = [
        ("measurement_timeout: 1e-9", YAML.format(params="", extra="measurement_timeout: 1.0e-9")),
        (
            "design.sample_time: 1e-9",
            YAML.format(params=", sample_time: 1.0e-9", extra="").replace("sample_time: 0.1, ", ""),
        ),
        ("robot.max_linear: 1e300", YAML.format(params="", extra="robot: {max_linear: 1.0e+300}")),
        ("robot.max_linear: .inf", YAML.format(params="", extra="robot: {max_linear: .inf}")),
        ("robot.wheel_radius: -.inf", YAML.format(params="", extra="robot: {wheel_radius: -.inf}")),
        (
            "use_sim_time: 1",
            YAML.format(params="", extra="").replace("use_sim_time: true", "use_sim_time: 1"),
        ),
        ("start_enabled: 'yes'", YAML.format(params="", extra="start_enabled: 'yes'")),
        (
            "design.objective_gain: 1e308",
            YAML.format(params=", objective_gain: 1.0e+308", extra=""),
        ),
        (
            "design.dither_frequency: 1e300",
            YAML.format(params="", extra="").replace(
                "dither_frequency: 4.0", "dither_frequency: 1.0e+300"
            ),
        ),
        (
            "a pentagram fence",
            YAML.format(
                params="",
                extra=f"fence: {{polygon: {PENTAGRAM}}}",
            ),
        ),
        (
            "a node name of 300 characters",
            YAML.format(params="", extra="").replace("sourceseek_seek", "n" * 300),
        ),
        (
            "safety.clearance: -0.1",
            YAML.format(params="", extra="safety: {enabled: true, clearance: -0.1}"),
        ),
        (
            "safety on with no pose topic",
            YAML.format(params="", extra="safety: {enabled: true}\npose: {topic: null}"),
        ),
        (
            "safety on with no robot preset or radius",
            YAML.format(
                params="",
                extra="safety: {enabled: true}\n"
                "robot: {preset: null, max_linear: 0.2, max_angular: 2.0}",
            ),
        ),
        (
            "robot: {preset: null}, limits unset",
            YAML.format(params="", extra="robot: {preset: null}"),
        ),
    ]
    cases = [
        Case(
            "node",
            what,
            ["ros", "seek", "--params", "{dir}/node.yaml", "--check"],
            {"node.yaml": text},
        )
        for what, text in NODE_CASES + extra
    ]
    cases[-1].expect = "either"  # a robot with no preset and no limits is allowed: unbounded
    return cases


def arg_cases() -> list[Case]:
    cases = []
    for what, fname, text, args in SCENARIO_CASES:
        args = [a.format(out="{out}", file="{dir}/file", bagparent="{dir}/bags") for a in args]
        cases.append(
            Case(
                "args",
                f"scenario: {what}",
                ["run", f"{{dir}}/{fname}", *args],
                {fname: text, "file": "x", "bags/case-gekf/.keep": ""},
            )
        )
    for what, args in (
        ("ros sim --wait -1", ["ros", "sim", "tb3-light", "--wait", "-1"]),
        ("ros sim --stop-within -1", ["ros", "sim", "tb3-light", "--stop-within", "-1"]),
        ("compare --noise 1e300", ["compare", "tb3-light", "--noise", "1e300", "--runs", "2"]),
        ("compare --runs 0", ["compare", "tb3-light", "--runs", "0"]),
        ("compare --runs -5", ["compare", "tb3-light", "--runs", "-5"]),
        ("tune --params nosuch=1:2", ["tune", "tb3-light", "-c", "gekf", "--params", "nosuch=1:2"]),
        (
            "tune --storage unopenable",
            ["tune", "tb3-light", "-c", "gekf", "--storage", "sqlite:////nonexistent/x.db"],
        ),
        ("tune --trials 0", ["tune", "tb3-light", "-c", "gekf", "--trials", "0"]),
        ("tune --objective nosuch", ["tune", "tb3-light", "-c", "gekf", "--objective", "nosuch"]),
        ("sweep --grid nosuch=1,2", ["sweep", "tb3-light", "-c", "gekf", "--grid", "nosuch=1,2"]),
        (
            "sweep --grid objective_gain=",
            ["sweep", "tb3-light", "-c", "gekf", "--grid", "objective_gain="],
        ),
        (
            "sweep --grid objective_gain=-1,1e300",
            ["sweep", "tb3-light", "-c", "gekf", "--grid", "objective_gain=-1,1e300"],
        ),
        ("benchmark nosuch", ["benchmark", "nosuch"]),
        ("run nosuch", ["run", "nosuch"]),
        ("run -c nosuch", ["run", "tb3-light", "-c", "nosuch"]),
        ("run --seed 2**32", ["run", "tb3-light", "--seed", str(2**32)]),
    ):
        cases.append(Case("args", what, args))
    return cases


MAP_YAML = (
    "image: {image}\nmode: trinary\nresolution: {resolution}\norigin: [0.0, 0.0, 0.0]\n"
    "negate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n"
)
PGM_4X4 = b"P5\n4 4\n255\n" + bytes([254] * 16)


# a 2.6 m x 1.7 m room round BASE's start (1.3, 0.85)
ROOM_WALLS = "".join(
    f'\n[[obstacles]]\ntype = "wall"\nfrom = {a}\nto = {b}\nthickness = 0.1\n'
    for a, b in [
        ([0.0, 0.0], [2.6, 0.0]),
        ([2.6, 0.0], [2.6, 1.7]),
        ([2.6, 1.7], [0.0, 1.7]),
        ([0.0, 1.7], [0.0, 0.0]),
    ]
)


def world_cases() -> list[Case]:
    """The world's own inputs: a map file, obstacles, furniture and the lidar."""
    room = scenario(duration="2.0")

    def run(what: str, extra: str, files: dict[str, str | bytes] | None = None) -> Case:
        return Case(
            "world", what, ["run", "{dir}/a.toml"], {"a.toml": room + extra, **(files or {})}
        )

    on_map = '\n[map]\npath = "m.yaml"\n'
    return [
        run(
            "a map whose image is missing",
            on_map,
            {"m.yaml": MAP_YAML.format(image="gone.pgm", resolution=0.05)},
        ),
        run(
            "a PGM shorter than its header says",
            on_map,
            {
                "m.yaml": MAP_YAML.format(image="m.pgm", resolution=0.05),
                "m.pgm": b"P5\n100 100\n255\n" + bytes(50),
            },
        ),
        run(
            "a map of negative resolution",
            on_map,
            {"m.yaml": MAP_YAML.format(image="m.pgm", resolution=-0.05), "m.pgm": PGM_4X4},
        ),
        run("a map YAML that is a list", on_map, {"m.yaml": "- 1\n- 2\n"}),
        run(
            "an obstacle on the start",
            '\n[[obstacles]]\ntype = "circle"\ncenter = [1.3, 0.85]\nradius = 0.2\n',
        ),
        run(
            "a polygon that crosses itself",
            f'\n[[obstacles]]\ntype = "polygon"\npoints = {PENTAGRAM}\n',
        ),
        run("an unknown obstacle type", '\n[[obstacles]]\ntype = "sofa"\ncenter = [3.0, 3.0]\n'),
        run(
            "a box of zero size",
            '\n[[obstacles]]\ntype = "box"\ncenter = [3.0, 3.0]\nsize = [0.0, 1.0]\n',
        ),
        run(
            "a wall of NaN thickness",
            '\n[[obstacles]]\ntype = "wall"\nfrom = [3.0, 0.0]\nto = [3.0, 2.0]\nthickness = nan\n',
        ),
        run("a lidar preset that does not exist", '\n[lidar]\npreset = "lds-03"\n'),
        run("a lidar at 0 Hz", "\n[lidar]\nrate = 0.0\n"),
        run(
            "a lidar whose range_min passes range_max",
            "\n[lidar]\nrange_min = 4.0\nrange_max = 3.0\n",
        ),
        run(
            "furniture in an inverted area", "\n[scatter]\ncount = 3\narea = [2.0, 0.0, 1.0, 2.0]\n"
        ),
        run(
            "furniture that cannot fit",
            "\n[scatter]\ncount = 1\narea = [1.29, 0.84, 1.31, 0.86]\nsize = [1.0, 2.0]\n",
        ),
        run("a negative safety clearance", ROOM_WALLS + "\n[lidar]\n[safety]\nclearance = -0.1\n"),
        run(
            "a safety clearance larger than the room",
            ROOM_WALLS + "\n[lidar]\n[safety]\nclearance = 1.0\n",
        ),
        run("the safety layer with no lidar", ROOM_WALLS + "\n[safety]\nenabled = true\n"),
        run(
            "a clearance inside the LDS-02's blind range",
            ROOM_WALLS + '\n[lidar]\npreset = "lds-02"\n[safety]\nclearance = 0.01\n',
        ),
        run(
            "a scan timeout shorter than the lidar's period",
            ROOM_WALLS + "\n[lidar]\n[safety]\nscan_timeout = 0.05\n",
        ),
        Case(
            "world",
            "a negative sensor time constant",
            ["run", "{dir}/a.toml"],
            {"a.toml": scenario(duration="2.0", sensor="time_constant = -1.0")},
        ),
        Case(
            "world",
            "a NaN rise time constant",
            ["run", "{dir}/a.toml"],
            {"a.toml": scenario(duration="2.0", sensor="rise_time_constant = nan")},
        ),
        Case(
            "world",
            "a decay time constant with no rise constant",
            ["run", "{dir}/a.toml"],
            {"a.toml": scenario(duration="2.0", sensor="decay_time_constant = 5.0")},
        ),
        Case(
            "world",
            "a sensor delay longer than the run",
            ["run", "{dir}/a.toml"],
            {"a.toml": scenario(duration="2.0", sensor="delay = 100")},
        ),
        Case(
            "world",
            'robust told sensor_delay = "soon"',
            ["run", "{dir}/a.toml", "-c", "robust"],
            {"a.toml": scenario(duration="2.0") + '[controllers.robust]\nsensor_delay = "soon"\n'},
        ),
        Case(
            "world",
            "robust told a sensor delay longer than the path it keeps",
            ["run", "{dir}/a.toml", "-c", "robust"],
            {
                "a.toml": scenario(duration="2.0")
                + "[controllers.robust]\nsample_time = 0.05\nsensor_delay = 19.0\n"
            },
        ),
    ]


def fix_cases() -> list[Case]:
    return [
        Case("fixes", "ros sim --seed -1", ["ros", "sim", "tb3-light", "--seed", "-1"]),
        Case("fixes", "tune --seed -1", ["tune", "tb3-light", "-c", "gekf", "--seed", "-1"]),
        Case(
            "fixes",
            "tune -c single-integrator on a wheeled robot",
            ["tune", "tb3-light", "-c", "single-integrator", "--trials", "1"],
        ),
        Case(
            "fixes",
            "suite: [families] burger = 5",
            ["benchmark", "{dir}/s.toml"],
            {"s.toml": suite().replace("[families.f]", "[families]\nburger = 5")},
        ),
        Case(
            "fixes",
            'suite: designs = "gekf"',
            ["benchmark", "{dir}/s.toml"],
            {"s.toml": suite(designs='"gekf"')},
        ),
        Case(
            "fixes",
            'suite: designs = ["nosuch"]',
            ["benchmark", "{dir}/s.toml"],
            {"s.toml": suite(designs='["nosuch"]')},
        ),
        Case(
            "fixes",
            "suite: base = 5",
            ["benchmark", "{dir}/s.toml"],
            {"s.toml": suite().replace("[base]\n", "base = 5\n[basex]\n")},
        ),
        Case(
            "fixes",
            "an unwritable numba cache: runs, with one warning",
            ["run", "tb3-light", "--duration", "2", "--no-plot"],
            expect="either",
            env={"NUMBA_CACHE_DIR": "/proc/sourceseek-cache"},
        ),
    ]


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


WRITERS = ("run", "compare", "sweep", "benchmark", "tune")


def run_one_case(i: int, case: Case, tmp: Path) -> dict:
    cwd = tmp / f"c{i}" / "a" / "b"
    cwd.mkdir(parents=True)
    out = cwd / "out"
    for name, text in case.files.items():
        path = cwd / name
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_bytes(
            text if isinstance(text, bytes) else text.encode("utf-8", "surrogateescape")
        )
    args = [a.replace("{dir}", str(cwd)).replace("{out}", str(out)) for a in case.args]
    if args[0] in WRITERS and "--out" not in args:
        args += ["--out", str(out)]
    return run_case([SOURCESEEK, *args], cwd, out, case.env)


def speaks_first() -> int:
    """A loopback port that sends bytes before it is asked anything (not a scheduler)."""
    server = socket.socket()
    server.bind(("127.0.0.1", 0))
    server.listen()

    def serve():
        while True:
            conn, _ = server.accept()
            conn.sendall(b"\xff" * 64)
            conn.close()

    threading.Thread(target=serve, daemon=True).start()
    return server.getsockname()[1]


LIVE = [
    ("robot.max_linear", math.inf),
    ("robot.max_linear", -math.inf),
    ("robot.max_linear", 1e300),
    ("robot.max_angular", math.inf),
    ("robot.wheel_radius", -math.inf),
    ("robot.wheel_separation", 0.0),
    ("robot.sensor_offset", 1e300),
    ("design.objective_gain", 1e308),
    ("design.dither_frequency", 1e300),
    ("design.adaptation_rate", math.nan),
    ("design.adaptation_rate", -1.0),
    ("design.turn_rate", 1e9),
    ("design.sample_time", 1e-9),
    ("measurement_timeout", 1e-9),
    ("measurement.scale", 0.0),
    ("watchdog_timeout", math.inf),
    ("fence.polygon", [1.0, 0.0, -0.81, 0.59, 0.31, -0.95, 0.31, 0.95, -0.81, -0.59]),
    ("fence.polygon", [0.0, 0.0, 2.0, 0.0, 2.0, 1.0, 1.0, -1.0]),
    ("fence.polygon", [0.0, 0.0, 1.0]),
    ("fence.box", [2.0, 0.0, 0.0, 2.0]),
    ("fence.box", [0.0, 0.0, 1e300, 1.0]),
    ("safety.clearance", -0.1),
    ("safety.scan_timeout", math.nan),
    ("safety.rate", 0.0),
    ("design.nosuch", 1.0),
]
LIVE_OK = [
    ("fence.polygon", [0.0, 0.0, 3.0, 0.0, 1.5, 3.0]),  # switch the box for a polygon
    ("fence.box", [0.0, 0.0, 2.0, 2.0]),  # and back
    ("fence.box", []),  # and clear it
    ("robot.max_linear", math.nan),  # back to the preset's
    ("safety.clearance", 0.08),
]


def live_cases() -> list[tuple[str, bool, bool, str]]:
    """``ros2 param set`` calls on a running controller node: each value, whether it was
    refused, whether that was right, and the reason given.
    """
    try:
        import rclpy
        from rcl_interfaces.msg import Parameter as ParameterMsg
        from rcl_interfaces.msg import ParameterType, ParameterValue
        from rcl_interfaces.srv import SetParameters
        from rclpy.executors import SingleThreadedExecutor
    except ImportError:
        return []
    from sourceseek.ros.config import parse_seek_config
    from sourceseek.ros.seek_node import SeekNode

    os.environ.setdefault("ROS_LOCALHOST_ONLY", "1")
    os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    ctx = rclpy.context.Context()
    rclpy.init(context=ctx)
    cfg = parse_seek_config(
        {
            "node_name": "hardening_seek",
            "design": {"name": "gekf", "sample_time": 0.1, "dither_frequency": 4.0},
            "fence": {"box": [0.0, 0.0, 2.0, 2.0]},
            "tick": "timer",
        }
    )
    node = SeekNode(cfg, context=ctx)
    me = rclpy.create_node("hardening_client", context=ctx)
    ex = SingleThreadedExecutor(context=ctx)
    ex.add_node(node)
    ex.add_node(me)
    client = me.create_client(SetParameters, "/hardening_seek/set_parameters")
    rows = []
    try:
        while not client.service_is_ready():
            ex.spin_once(timeout_sec=0.01)
        for (name, value), refuse in [(c, True) for c in LIVE] + [(c, False) for c in LIVE_OK]:
            if isinstance(value, list):
                v = ParameterValue(
                    type=ParameterType.PARAMETER_DOUBLE_ARRAY, double_array_value=value
                )
            else:
                v = ParameterValue(type=ParameterType.PARAMETER_DOUBLE, double_value=value)
            future = client.call_async(
                SetParameters.Request(parameters=[ParameterMsg(name=name, value=v)])
            )
            while not future.done():
                ex.spin_once(timeout_sec=0.01)
            (result,) = future.result().results
            rows.append(
                (
                    f"{name} = {value}",
                    not result.successful,
                    (not result.successful) == refuse,
                    result.reason,
                )
            )
    finally:
        ex.shutdown()
        me.destroy_node()
        node.destroy_node()
        rclpy.shutdown(context=ctx)
    return rows


# scans a lidar's driver should not send, into a running controller node with the safety layer
BAD_SCANS = [
    ("every beam NaN", {"ranges": [math.nan] * 360}),
    ("every beam zero (LDS-01: no return)", {"ranges": [0.0] * 360}),
    ("3 beams a turn", {"ranges": [1.0, 1.0, 1.0], "angle_increment": 2 * math.pi / 3}),
    ("a frame the node does not know", {"frame_id": "laser"}),
    ("a NaN angle_increment", {"angle_increment": math.nan}),
    ("720 beams a degree apart", {"ranges": [1.0] * 720}),
    ("1e308 in every beam, range_max inf", {"ranges": [1e308] * 360, "range_max": math.inf}),
]


def scan_cases() -> list[tuple[str, int, bool, str]]:
    """Each bad scan, sent at 5 Hz for a second (with odometry and readings at 10 Hz) to a
    running node whose safety layer has never had a good scan: the Twists it published, whether
    every one was a finite zero, and the warning it gave.
    """
    try:
        import rclpy
        from geometry_msgs.msg import Twist
        from nav_msgs.msg import Odometry
        from rclpy.executors import SingleThreadedExecutor
        from sensor_msgs.msg import Illuminance, LaserScan
    except ImportError:
        return []
    from sourceseek.ros.config import parse_seek_config
    from sourceseek.ros.seek_node import SeekNode

    os.environ.setdefault("ROS_LOCALHOST_ONLY", "1")
    os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    rows = []
    for what, change in BAD_SCANS:
        ctx = rclpy.context.Context()
        rclpy.init(context=ctx)
        cfg = parse_seek_config(
            {
                "node_name": "hardening_scan",
                "design": {"name": "robust"},
                "safety": {"enabled": True},
                "tick": "timer",
            }
        )
        node = SeekNode(cfg, context=ctx)
        me = rclpy.create_node("hardening_lidar", context=ctx)
        twists: list = []
        me.create_subscription(Twist, "/cmd_vel", twists.append, 50)
        scan_pub = me.create_publisher(LaserScan, "/scan", 10)
        odom_pub = me.create_publisher(Odometry, "/odom", 10)
        light_pub = me.create_publisher(Illuminance, "/light", 10)
        ex = SingleThreadedExecutor(context=ctx)
        ex.add_node(node)
        ex.add_node(me)
        try:
            t0 = time.monotonic()
            k = 0
            while time.monotonic() - t0 < 1.2:
                odom_pub.publish(Odometry())
                light_pub.publish(Illuminance(illuminance=1.0 + 0.01 * k))
                if k % 2 == 0:
                    msg = LaserScan()
                    msg.header.frame_id = change.get("frame_id", "base_scan")
                    msg.angle_increment = change.get("angle_increment", math.radians(1.0))
                    msg.range_min, msg.range_max = 0.12, change.get("range_max", 3.5)
                    msg.ranges = change.get("ranges", [1.0] * 360)
                    scan_pub.publish(msg)
                k += 1
                end = time.monotonic() + 0.1
                while time.monotonic() < end:
                    ex.spin_once(timeout_sec=0.01)
            said = [w for w in node.warnings if "safety" in w]
            zero = all(t.linear.x == 0.0 and t.angular.z == 0.0 for t in twists)
            rows.append((what, len(twists), zero, said[0] if said else ""))
        finally:
            ex.shutdown()
            me.destroy_node()
            node.destroy_node()
            rclpy.shutdown(context=ctx)
    return rows


def _cell(text: str, width: int) -> str:
    """A message as one table cell: on one line, cut at a word to ``width`` characters."""
    short = " ".join(text.split())
    short = short if len(short) <= width else short[: width - 3].rsplit(" ", 1)[0] + " ..."
    return short.replace("|", "/")


def main() -> None:
    port = speaks_first()
    cases = (
        path_cases()
        + vary_cases()
        + size_cases()
        + scheduler_cases(port)
        + range_cases()
        + node_cases()
        + arg_cases()
        + fix_cases()
        + world_cases()
    )
    # one run first, so that no case's time is the numba cache's first compilation
    subprocess.run(
        [SOURCESEEK, "run", "tb3-light", "--duration", "2", "--no-plot"],
        check=True,
        capture_output=True,
    )
    with tempfile.TemporaryDirectory() as tmp:
        with ThreadPoolExecutor(max_workers=os.cpu_count() or 2) as pool:
            rows = list(pool.map(lambda ic: run_one_case(*ic, Path(tmp)), enumerate(cases)))
        written, lost = kill_9(Path(tmp))
    live = live_cases()
    scans = scan_cases()
    designs = hostile_readings()
    refused = [r for c, r in zip(cases, rows, strict=True) if r["code"] == 2]
    tracebacks = sum(r["traceback"] for r in rows)
    hangs = sum(r["code"] is None for r in rows)
    silent = sum(r["code"] == 0 for c, r in zip(cases, rows, strict=True) if c.expect == "refuse")
    odd = sum(r["code"] not in (0, 2, None) for r in rows)
    outside = sum(r["outside"] for r in rows)
    longest = max(r["message"] for r in rows)
    slowest = max(r["wall"] for r in refused)
    peak = max(r["peak_mib"] for r in refused)
    live_wrong = sum(not right for _, _, right, _ in live)
    lines = [
        "# Hardening: hostile input, re-run",
        "",
        "Generated by `make bench` (`benchmarks/bench_hardening.py`): every case runs "
        "`sourceseek` in a fresh process in a scratch folder, as a user would run it.",
        "",
        f"**{len(cases)} bad files and arguments: {tracebacks} tracebacks, {hangs} hangs, "
        f"{silent} silent acceptances, {odd} other exit codes, {outside} files outside "
        f"`--out`.** The longest error message {longest} characters; the slowest refusal "
        f"{slowest:.1f} s; the largest memory of any refused case {peak:.0f} MiB. "
        f"{len(live)} live `ros2 param set` calls on a running node: {live_wrong} judged wrongly. "
        f"A bag writer killed with SIGKILL after {written} messages at 100 a second lost {lost} "
        f"({lost / 100:.2f} s) and read back after `sourceseek bag reindex`.",
        "",
        "Checked by the tests rather than here, because they need ROS 2 processes: both "
        "nodes killed with SIGKILL mid-run (`tests/ros/test_ros_e2e.py`: each bag reindexes and "
        "holds every reading but the last second's), a simulator killed under sim time (the "
        "wall-clock watchdog sends a zero Twist: `tests/ros/test_ros_ticks.py`), and 1e200, 1e308 "
        "and 1e30 into the node's input (`tests/ros/test_ros_nodes.py`: the design is seeking "
        "again within a second of good data).",
        "",
        "| group | cases | refused (exit 2) | ran (exit 0) | tracebacks | hangs | silent "
        "acceptances | largest memory, MiB |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for group, what in GROUPS.items():
        mine = [(c, r) for c, r in zip(cases, rows, strict=True) if c.group == group]
        lines.append(
            f"| {group}: {what} | {len(mine)} | {sum(r['code'] == 2 for _, r in mine)} | "
            f"{sum(r['code'] == 0 for _, r in mine)} | {sum(r['traceback'] for _, r in mine)} | "
            f"{sum(r['code'] is None for _, r in mine)} | "
            f"{sum(r['code'] == 0 for c, r in mine if c.expect == 'refuse')} | "
            f"{max(r['peak_mib'] for _, r in mine):.0f} |"
        )
    lines += [
        "",
        "## Live parameters",
        "",
        "| `ros2 param set` | refused | right | reason |",
        "|---|---|---|---|",
    ]
    for what, was_refused, right, reason in live:
        lines.append(
            f"| `{what}` | {'yes' if was_refused else 'no'} | {'yes' if right else 'NO'} | "
            f"{_cell(reason, 140)} |"
        )
    lines += [
        "",
        "## Scans a driver should not send",
        "",
        "Each sent at 5 Hz for a second, with odometry and readings at 10 Hz, to a running "
        "controller node whose safety layer has had no good scan: it must keep the robot "
        "stopped and say why.",
        "",
        "| scan | Twists published | every one a zero | what the node said |",
        "|---|---|---|---|",
    ]
    for what, n, zero, said in scans:
        lines.append(f"| {what} | {n} | {'yes' if zero else 'NO'} | {_cell(said, 160)} |")
    lines += [
        "",
        "## Every case",
        "",
        "| group | case | expected | exit code | traceback | s | message chars | MiB | files "
        "outside --out |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for c, r in zip(cases, rows, strict=True):
        code = "hang" if r["code"] is None else str(r["code"])
        what = c.what.replace("|", "/")
        lines.append(
            f"| {c.group} | {what} | {c.expect} | {code} | {'yes' if r['traceback'] else 'no'} | "
            f"{r['wall']:.1f} | {r['message']} | {r['peak_mib']:.0f} | {r['outside']} |"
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
    print("\n".join(lines[:6]))


if __name__ == "__main__":
    main()
