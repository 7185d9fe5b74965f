"""The safety layer in the compiled loop: it keeps every design off the furniture, changes nothing
where nothing is near, and hands the design what the wheels got.
"""

from __future__ import annotations

import numpy as np
import pytest

from sourceseek.scenarios.scenario import load_scenario, parse_scenario


def _far_walled_light(enabled: bool):
    """tb3-light in a 6 m x 6 m room: walls within the lidar's reach, never near the robot."""
    data = load_scenario("tb3-light").model_dump(mode="json", exclude_none=True)
    corners = [[-2.0, -2.5], [4.0, -2.5], [4.0, 3.5], [-2.0, 3.5]]
    data["obstacles"] = [
        {"type": "wall", "from": a, "to": b, "thickness": 0.1}
        for a, b in zip(corners, corners[1:] + corners[:1], strict=True)
    ]
    data["lidar"] = {"preset": "lds-01"}
    data["safety"] = {"enabled": enabled}
    return parse_scenario(data)


@pytest.mark.parametrize("design", ["robust", "gekf"])
def test_where_nothing_is_near_the_layer_changes_nothing(design):
    on, off = _far_walled_light(True), _far_walled_light(False)
    a = on.simulate(on.make_controller(design), duration=60.0)
    b = off.simulate(off.make_controller(design), duration=60.0)
    assert a["safety_changed"][-1] == a["safety_stopped"][-1] == a["safety_blind"][-1] == 0
    for name in ("x", "y", "theta", "v", "omega"):
        np.testing.assert_array_equal(a[name], b[name])


@pytest.mark.parametrize("design", ["robust", "gekf", "durr"])
def test_every_design_keeps_off_the_furniture_of_tb3_room(design):
    sc = load_scenario("tb3-room")
    for seed in range(3):
        r = sc.simulate(sc.make_controller(design), seed=seed, duration=90.0)
        assert r["contacts"][-1] == 0
        assert r["min_clearance"][-1] >= 0.05 - 0.01  # the clearance, less a centimetre


def test_the_design_dead_reckons_what_the_wheels_did():
    # robust integrates its held command; where the layer changed it, it gets the changed one:
    # its dead-reckoned sensor track (the sensor 5 cm ahead) is the true one, to rounding (with
    # the command it asked for it would be off by the travel the layer held back)
    sc = load_scenario("tb3-room")
    r = sc.simulate(sc.make_controller("robust"), seed=2, duration=60.0)
    assert r["safety_changed"][-1] > 0
    x0, y0, th0 = r["x"][0], r["y"][0], r["theta"][0]
    off = 0.05
    sx = r["x"] + off * np.cos(r["theta"]) - (x0 + off * np.cos(th0))
    sy = r["y"] + off * np.sin(r["theta"]) - (y0 + off * np.sin(th0))
    err = np.hypot(r["pos_x"] - sx, r["pos_y"] - sy)
    assert err.max() < 1e-9
