"""Occupancy maps as map_server saves them: hand-made PGMs with known cells, the conventions
(first row on top, origin at the lower-left pixel, negate, thresholds, modes, a yawed origin)
and the errors a user's file can hold.
"""

from __future__ import annotations

import math
import shutil
import tomllib
from pathlib import Path

import numpy as np
import pytest
import shapely
from PIL import Image

from sourceseek.errors import ParameterError, ScenarioError
from sourceseek.scenarios.scenario import load_scenario, parse_scenario
from sourceseek.world.maps import load_map
from sourceseek.world.obstacles import Obstacles

LAB = Path(__file__).resolve().parents[2] / "examples" / "maps" / "lab.yaml"

# rows from the top: 0 occupied, 254 free, 205 unknown, 100 (occupancy 0.61: unknown at the
# default thresholds, occupied above 0.6)
PIXELS = np.array(
    [
        [0, 254, 254, 205],
        [254, 100, 254, 254],
        [254, 254, 254, 0],
    ],
    dtype=np.uint8,
)


def _map(tmp_path: Path, pixels=PIXELS, **keys) -> Path:
    Image.fromarray(pixels, mode="L").save(tmp_path / "m.pgm")
    data = {"image": "m.pgm", "resolution": 0.5, "origin": [0.0, 0.0, 0.0], "negate": 0}
    data.update(keys)
    lines = [
        f"{k}: {v!r}".replace("'", "") if k != "image" else f"{k}: {v}" for k, v in data.items()
    ]
    (tmp_path / "m.yaml").write_text("\n".join(lines) + "\n")
    return tmp_path / "m.yaml"


def test_trinary_cells_thresholds_and_unknown(tmp_path):
    path = _map(tmp_path)
    occupied = load_map(path, unknown="free").occupied
    assert occupied.tolist() == (PIXELS == 0).tolist()
    with_unknown = load_map(path).occupied  # unknown counts as occupied by default
    assert with_unknown.tolist() == np.isin(PIXELS, (0, 205, 100)).tolist()
    lower = load_map(_map(tmp_path, occupied_thresh=0.6), unknown="free").occupied
    assert lower.tolist() == np.isin(PIXELS, (0, 100)).tolist()


def test_negate_and_raw_mode(tmp_path):
    negated = load_map(_map(tmp_path, negate=1), unknown="free").occupied
    assert negated.tolist() == np.isin(PIXELS, (254, 205)).tolist()  # p = value / 255
    raw = np.array([[0, 100], [70, 255]], dtype=np.uint8)  # raw: the value is a percentage
    cells = load_map(_map(tmp_path, raw, mode="raw"), unknown="free").occupied
    assert cells.tolist() == [[False, True], [True, False]]


def test_the_first_row_is_the_top_and_the_origin_its_lower_left_pixel(tmp_path):
    m = load_map(_map(tmp_path, origin=[1.0, 2.0, 0.0]), unknown="free")
    parts = sorted((p.bounds for p in m.outlines().geoms), key=lambda b: b[0])
    # row 0 col 0 is the top-left cell: x 1.0-1.5, y 2.0 + 2 * 0.5 = 3.0-3.5
    assert parts[0] == pytest.approx((1.0, 3.0, 1.5, 3.5))
    # row 2 col 3: x 1.0 + 1.5 = 2.5-3.0, y 2.0-2.5
    assert parts[1] == pytest.approx((2.5, 2.0, 3.0, 2.5))


def test_a_yawed_origin_turns_the_map_about_it(tmp_path):
    pixels = np.full((2, 2), 254, dtype=np.uint8)
    pixels[1, 1] = 0  # the lower-right cell: x 0.5-1.0, y 0-0.5 before the turn
    m = load_map(_map(tmp_path, pixels, origin=[0.0, 0.0, math.pi / 2]), unknown="free")
    # a quarter turn about the origin takes it to x -0.5-0, y 0.5-1.0
    assert m.outlines().bounds == pytest.approx((-0.5, 0.5, 0.0, 1.0))


def test_the_example_lab_merges_its_cells_into_a_few_outlines():
    m = load_map(LAB)
    walls = Obstacles(m.obstacles())
    assert len(walls) == 6  # the walls and cabinet (split across the room), four table legs
    assert all(len(o.vertices) <= 12 for o in walls.items)
    union = shapely.union_all([o.shape for o in walls.items])
    assert union.area == pytest.approx(m.outlines().area)  # the split loses nothing
    # hand-computed: the west wall's inner face at x = 0.3, a leg at (2.5-2.55, 1.7-1.75)
    assert walls.clearance(0.35, 1.0) == pytest.approx(0.05)
    assert walls.clearance(2.0, 1.5) == pytest.approx(math.hypot(0.5, 0.2))
    assert walls.clearance(2.52, 0.92) < 0  # inside a leg


@pytest.mark.parametrize(
    ("edit", "needle"),
    [
        (lambda d: d.pop("image"), "image"),
        (lambda d: d.update(image="missing.pgm"), "a readable image"),
        (lambda d: d.update(resolution=-0.05), "resolution"),
        (lambda d: d.update(free_thresh=0.7), "free_thresh"),
        (lambda d: d.update(mode="fancy"), "mode"),
        (lambda d: d.update(origin=[0.0, 0.0]), "origin"),
        (lambda d: d.update(negate=2), "negate"),
    ],
)
def test_bad_map_files_name_the_key(tmp_path, edit, needle):
    data = {"image": "m.pgm", "resolution": 0.5, "origin": [0.0, 0.0, 0.0]}
    edit(data)
    Image.fromarray(PIXELS, mode="L").save(tmp_path / "m.pgm")
    import yaml

    (tmp_path / "m.yaml").write_text(yaml.safe_dump(data))
    with pytest.raises(ParameterError, match=needle):
        load_map(tmp_path / "m.yaml")


def test_a_truncated_pgm_is_refused(tmp_path):
    (tmp_path / "m.pgm").write_bytes(b"P5\n10 10\n255\n" + b"\x00" * 20)  # 100 pixels claimed
    (tmp_path / "m.yaml").write_text("image: m.pgm\nresolution: 0.05\norigin: [0, 0, 0]\n")
    with pytest.raises(ParameterError, match="a readable image"):
        load_map(tmp_path / "m.yaml")


def _lab_scenario(tmp_path: Path, start=(2.0, 1.5)) -> Path:
    shutil.copy(LAB, tmp_path / "lab.yaml")
    shutil.copy(LAB.with_suffix(".pgm"), tmp_path / "lab.pgm")
    data = tomllib.loads(load_scenario("tb3-light").to_toml())
    data["name"] = "lab"
    data["map"] = {"path": "lab.yaml"}
    data["robot"]["start"] = list(start)
    data["field"]["center"] = [3.0, 2.5]
    import tomli_w

    (tmp_path / "lab.toml").write_text(tomli_w.dumps(data))
    return tmp_path / "lab.toml"


def test_a_scenario_reads_its_map_relative_to_its_file(tmp_path, monkeypatch):
    path = _lab_scenario(tmp_path)
    monkeypatch.chdir(tmp_path.parent)  # not where the map is
    sc = load_scenario(path)
    assert len(sc.built_obstacles()) == 6
    run = sc.simulate(sc.make_controller("gekf"), duration=30.0)
    r = sc.robot.build().radius
    assert np.all(run["x"] >= 0.3 + r - 1e-9) and np.all(run["y"] >= 0.3 + r - 1e-9)


def test_a_start_in_a_wall_of_the_map_is_refused(tmp_path):
    with pytest.raises(ScenarioError, match="robot.start"):
        load_scenario(_lab_scenario(tmp_path, start=(0.25, 1.0)))


def test_a_bad_map_in_a_scenario_names_the_map_key(tmp_path):
    data = tomllib.loads(load_scenario("tb3-light").to_toml())
    data["map"] = {"path": str(tmp_path / "nosuch.yaml")}
    with pytest.raises(ScenarioError, match="map: invalid path"):
        parse_scenario(data, "case")
