"""Light, Gaussian, map, sums, scaling and moving sources: hand values, peaks, bad input."""

import math

import numpy as np
import pytest

from sourceseek import ParameterError, ScenarioError, Unicycle, simulate
from sourceseek.designs import GekfEsc
from sourceseek.scenarios.scenario import load_scenario, parse_scenario
from sourceseek.world.fields import (
    GaussianField,
    LightField,
    MapField,
    MovingSource,
    QuadraticField,
    ScaledField,
    SumField,
)


def test_light_hand_values_and_peak():
    f = LightField(intensity=2.0, center=(1.0, 0.5), height=0.5, ambient=0.1)
    # under the light: I / H^2 + ambient = 2 / 0.25 + 0.1
    assert f.value((1.0, 0.5)) == pytest.approx(8.1)
    assert f.peak == pytest.approx(8.1)
    # 0.5 m to the side: d^2 = 0.25 + 0.25, E = I H / d^3 = 2 * 0.5 / 0.5^1.5
    assert f.value((1.5, 0.5)) == pytest.approx(1.0 / 0.5**1.5 + 0.1)
    np.testing.assert_allclose(f.source_position(), [1.0, 0.5])
    g = f.gradient((1.2, 0.5))
    assert g[0] < 0 and abs(g[1]) < 1e-6  # downhill away from the light


def test_gaussian_hand_value():
    f = GaussianField(peak=3.0, center=(0, 0), sigma=(1.0, 2.0))
    assert f.value((1.0, 2.0)) == pytest.approx(3.0 * math.exp(-1.0))


def test_sum_and_scaled_and_source_of_a_sum():
    a = LightField(1.0, (0.0, 0.0), 0.5)
    b = LightField(0.5, (2.0, 0.0), 0.5)
    s = SumField([a, b])
    assert s.value((0.3, 0.1)) == pytest.approx(a.value((0.3, 0.1)) + b.value((0.3, 0.1)))
    src = s.source_position()
    assert np.linalg.norm(src - [0.0, 0.0]) < 0.05  # the brighter light wins, nudged by b
    assert s.value(src) >= s.value((0.0, 0.0))
    n = ScaledField(s, scale=1 / s.value(src), offset=-0.1)
    assert n.value(src) == pytest.approx(0.9)
    np.testing.assert_allclose(n.source_position(), src, atol=1e-6)


def test_moving_source_jump_and_linear():
    base = QuadraticField(10, (0.0, 0.0), (1.0, 1.0))
    jump = MovingSource(base, [0.0, 10.0, 20.0], [(0, 0), (1, 0), (1, 1)], "jump")
    lin = MovingSource(base, [0.0, 10.0, 20.0], [(0, 0), (1, 0), (1, 1)], "linear")
    np.testing.assert_allclose(jump.source_position(5.0), [0, 0])
    np.testing.assert_allclose(jump.source_position(10.0), [1, 0])
    np.testing.assert_allclose(jump.source_position(25.0), [1, 1])
    np.testing.assert_allclose(lin.source_position(5.0), [0.5, 0])
    np.testing.assert_allclose(lin.source_position(15.0), [1, 0.5])
    assert jump.value((1.0, 0.0), 12.0) == 10.0 and jump.value((1.0, 0.0), 9.0) == 9.5
    track = lin.source_track(np.array([0.0, 5.0, 30.0]))
    np.testing.assert_allclose(track, [[0, 0], [0.5, 0], [1, 1]])


def test_moving_source_bad_schedules():
    base = QuadraticField()
    with pytest.raises(ParameterError, match="strictly increasing"):
        MovingSource(base, [0.0, 20.0, 10.0], [(1, 1), (2, 2), (3, 3)])
    with pytest.raises(ParameterError, match="positions"):
        MovingSource(base, [0.0, 1.0], [(1, 1)])
    with pytest.raises(ParameterError, match="mode"):
        MovingSource(base, [0.0], [(1, 1)], mode="teleport")


def test_map_bilinear_hand_value_and_clamping():
    v = np.array([[0.0, 1.0], [2.0, 3.0]])  # rows y = 0, 1; columns x = 0, 1
    f = MapField(v, origin=(0, 0), spacing=1.0)
    assert f.value((0.5, 0.5)) == pytest.approx(1.5)
    assert f.value((1.0, 0.25)) == pytest.approx(1.5)  # 1 + 0.25 * (3 - 1)
    assert f.value((5.0, 5.0)) == 3.0  # clamped at the far corner
    np.testing.assert_allclose(f.source_position(), [1.0, 1.0], atol=1e-6)


def test_map_files(tmp_path):
    grid = np.outer(np.hanning(7), np.hanning(9))
    np.save(tmp_path / "g.npy", grid)
    np.savetxt(tmp_path / "g.csv", grid, delimiter=",")
    a = MapField.from_file(tmp_path / "g.npy", spacing=0.1)
    b = MapField.from_file(tmp_path / "g.csv", spacing=0.1)
    assert a.value((0.4, 0.3)) == pytest.approx(b.value((0.4, 0.3)))
    grid[2, 3] = np.nan
    np.savetxt(tmp_path / "nan.csv", grid, delimiter=",")
    with pytest.raises(ParameterError, match="row 2, column 3"):
        MapField.from_file(tmp_path / "nan.csv")
    np.save(tmp_path / "flat.npy", np.ones(5))
    with pytest.raises(ParameterError, match="2-D grid"):
        MapField.from_file(tmp_path / "flat.npy")
    with pytest.raises(ParameterError, match="existing"):
        MapField.from_file(tmp_path / "missing.csv")
    for name, bad in (("complex", grid.astype(complex)), ("bool", grid > 0.5)):
        np.save(tmp_path / f"{name}.npy", np.nan_to_num(bad))
        with pytest.raises(ParameterError, match="real numbers"):
            MapField.from_file(tmp_path / f"{name}.npy")


def _scenario(field_toml: str, tmp_path, duration=20.0):
    base = load_scenario("paper-sim").to_toml()
    start = base.index("[field]")
    end = base.index("[robot]")
    p = tmp_path / "s.toml"
    p.write_text(
        base[:start]
        + field_toml
        + "\n"
        + base[end:].replace("duration = 600.0", f"duration = {duration}")
    )
    return p


def test_scenario_with_a_moving_light(tmp_path):
    p = _scenario(
        """[field]
type = "light"
intensity = 1.0
center = [1.0, 1.0]
height = 0.5
ambient = 0.05
scale = 0.25

[field.moving]
mode = "jump"
times = [0.0, 10.0]
positions = [[1.0, 1.0], [1.5, 1.0]]
""",
        tmp_path,
    )
    sc = load_scenario(p)
    f = sc.field.build()
    assert f.value((1.0, 1.0), 0.0) == pytest.approx(0.25 * 4.05)
    assert f.moving and parse_scenario(__import__("tomllib").loads(sc.to_toml())) == sc
    run = simulate(GekfEsc(), f, Unicycle((2.0, 2.0)), 20.0)
    assert run.source.shape == (run.time.size, 2)
    np.testing.assert_allclose(run.source[-1], [1.5, 1.0])


def test_scenario_with_a_sum_and_a_map(tmp_path):
    np.save(tmp_path / "room.npy", np.ones((4, 4)) * 0.1)
    p = _scenario(
        """[field]
type = "sum"
components = [
    {type = "map", path = "room.npy", spacing = 1.0},
    {type = "gaussian", peak = 1.0, center = [1.0, 1.0], sigma = 0.5},
]
""",
        tmp_path,
    )
    f = load_scenario(p).field.build()
    assert f.value((1.0, 1.0)) == pytest.approx(1.1)


def test_scenario_with_bad_field_fails_at_load(tmp_path):
    p = _scenario(
        """[field]
type = "light"
center = [1.0, 1.0]

[field.moving]
times = [5.0, 1.0]
positions = [[1.0, 1.0], [2.0, 2.0]]
""",
        tmp_path,
    )
    with pytest.raises(ScenarioError, match="strictly increasing"):
        load_scenario(p)
    p = _scenario('[field]\ntype = "map"\npath = "nowhere.csv"\n', tmp_path)
    with pytest.raises(ScenarioError, match="nowhere.csv"):
        load_scenario(p)
    p = _scenario('[field]\ntype = "lamp"\n', tmp_path)
    with pytest.raises(ScenarioError, match="field"):
        load_scenario(p)


def test_a_light_so_low_its_height_squared_underflows_is_refused_not_divided_by():
    from sourceseek.errors import ParameterError
    from sourceseek.world.fields import LightField

    with pytest.raises(ParameterError, match="intensity.*inf under it"):
        LightField(0.152, (0.6, 0.4), 1.3e-193, 0.05)
