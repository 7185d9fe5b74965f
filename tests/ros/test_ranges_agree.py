"""One range per parameter, declared once beside it: a scenario, the node's file and a live
``ros2 param set`` accept and refuse each parameter's boundary values alike, with the same
reason. The live set is :func:`config_with`, the function the node's callback calls (no rclpy).
"""

import math
import re
import tomllib

import pytest

from sourceseek.designs import REGISTRY
from sourceseek.errors import SourceseekError
from sourceseek.ros.config import parse_seek_config
from sourceseek.ros.params import config_with
from sourceseek.scenarios.scenario import load_scenario, parse_scenario
from sourceseek.strict import numeric
from sourceseek.world.robots import RANGES

SCENARIO = tomllib.loads(load_scenario("tb3-light").to_toml())
DESIGN = {"sample_time": 0.1, "dither_frequency": 4.0}


def _base(design: str) -> dict:
    return {k: v for k, v in DESIGN.items() if k in REGISTRY[design].Params.model_fields}


NODE = {"measurement_timeout": 60.0}  # so that any sample time up to the largest is allowed


def _edges(field) -> list[float]:
    """Each declared bound, and a value just past it on either side."""
    values = []
    for m in field.metadata:
        for attr in ("gt", "ge", "lt", "le"):
            b = getattr(m, attr, None)
            if b is not None:
                step = max(abs(b), 1.0) * 1e-6
                values += [float(b), float(b) - step, float(b) + step]
    return values + [math.inf, -math.inf]


def _design_cases():
    for design in ("gekf", "robust"):
        for name, field in REGISTRY[design].Params.model_fields.items():
            if numeric(field.annotation) and field.metadata:
                for v in _edges(field):
                    yield design, name, v


def _robot_cases():
    for name in ("wheel_radius", "wheel_separation", "max_linear", "max_angular", "sensor_offset"):
        low, high, _ = RANGES[name]
        for v in (low, high, low - 1e-6, high * (1 + 1e-6), math.inf, -math.inf, 1e300):
            yield name, v


def _outcome(make) -> str:
    """``accepted``, or ``refused:`` and the reason (the range it states, or the problem),
    without the heading that names where the value came from.
    """
    try:
        make()
    except SourceseekError as exc:
        last = str(exc).strip().splitlines()[-1]
        reason = last[last.index("allowed:") :] if "allowed:" in last else last.split(": ", 1)[-1]
        return "refused: " + re.sub(r" \(got [^()]*\)$", "", reason)
    return "accepted"


def _three_ways(section: str, name: str, value: float, design: str = "gekf"):
    base = _base(design)
    if section == "design":
        params = {**base, name: value}
        scenario = {**SCENARIO, "controllers": {design: params}}
        node = {**NODE, "design": {"name": design, **params}}
    else:
        scenario = {**SCENARIO, "robot": {**SCENARIO["robot"], name: value}}
        node = {**NODE, "robot": {name: value}, "design": {"name": design, **base}}
    live_base = {**NODE, "design": {"name": design, **base}}

    def live():
        cfg = parse_seek_config(live_base)
        return config_with(cfg, {f"{section}.{name}": value})

    return (
        _outcome(lambda: parse_scenario(scenario, "case")),
        _outcome(lambda: parse_seek_config(node)),
        live,
    )


@pytest.mark.parametrize(("design", "name", "value"), list(_design_cases()))
def test_a_design_parameter_is_judged_alike_everywhere(design, name, value):
    scenario, node, live = _three_ways("design", name, value, design)
    assert scenario == node, (scenario, node)
    if name != "sample_time":  # the node's clocks: fixed once it runs (read-only), not live
        assert _outcome(live) == scenario


@pytest.mark.parametrize(("name", "value"), list(_robot_cases()))
def test_a_robot_setting_is_judged_alike_everywhere(name, value):
    scenario, node, live = _three_ways("robot", name, value)
    assert scenario == node == _outcome(live), (scenario, node)


def test_the_edges_really_are_edges():
    """The boundaries fed above include accepted and refused values for every parameter."""
    cases = list(_design_cases())
    outcomes = {}
    for design, name, v in cases:
        outcomes.setdefault((design, name), set()).add(
            _outcome(
                lambda design=design, name=name, v=v: parse_seek_config(
                    {**NODE, "design": {"name": design, **_base(design), name: v}}
                )
            )
            == "accepted"
        )
    assert len(outcomes) > 30
    two_sided = [k for k, seen in outcomes.items() if seen == {True, False}]
    assert len(two_sided) >= len(outcomes) - 3, set(outcomes) - set(two_sided)


def test_a_live_infinite_limit_is_refused_not_taken_as_unset():
    cfg = parse_seek_config({"design": {"name": "gekf", **DESIGN}})
    for name in ("robot.max_linear", "robot.max_angular", "robot.wheel_radius"):
        for v in (math.inf, -math.inf):
            with pytest.raises(SourceseekError, match="finite"):
                config_with(cfg, {name: v})
    assert config_with(cfg, {"robot.max_linear": math.nan}).robot.limits()[2] == 0.22


def test_a_live_fence_can_be_switched_and_cleared():
    cfg = parse_seek_config({"design": {"name": "gekf", **DESIGN}, "fence": {"box": [0, 0, 2, 2]}})
    poly = config_with(cfg, {"fence.polygon": [0.0, 0.0, 2.0, 0.0, 1.0, 2.0]})
    assert poly.fence is not None and poly.fence.box is None and len(poly.fence.polygon) == 3
    back = config_with(poly, {"fence.box": [0.0, 0.0, 1.0, 1.0]})
    assert back.fence is not None and back.fence.box == (0.0, 0.0, 1.0, 1.0)
    assert config_with(back, {"fence.box": []}).fence is None


def test_a_self_intersecting_fence_is_refused_in_all_three():
    star = [
        c for k in range(5) for c in (math.cos(4 * math.pi * k / 5), math.sin(4 * math.pi * k / 5))
    ]
    pairs = [star[i : i + 2] for i in range(0, len(star), 2)]
    with pytest.raises(SourceseekError, match="edges crossing nowhere"):
        parse_scenario({**SCENARIO, "fence": {"polygon": pairs}}, "case")
    with pytest.raises(SourceseekError, match="edges crossing nowhere"):
        parse_seek_config({"design": {"name": "gekf", **DESIGN}, "fence": {"polygon": pairs}})
    cfg = parse_seek_config({"design": {"name": "gekf", **DESIGN}})
    with pytest.raises(SourceseekError, match="edges crossing nowhere"):
        config_with(cfg, {"fence.polygon": star})
