"""Hostile files: any scenario or node parameter file either fails with a clear error (a
``SourceseekError``: exit code 2 on the command line) or loads and runs; never a traceback.
"""

from __future__ import annotations

import copy
import math

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from sourceseek.errors import SourceseekError
from sourceseek.scenarios.scenario import load_scenario, parse_scenario

VALUES = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(min_value=-(2**70), max_value=2**70),
    st.floats(allow_nan=True, allow_infinity=True),
    st.text(max_size=12),
    st.lists(st.floats(allow_nan=False, allow_infinity=False, width=32), max_size=4),
    st.dictionaries(st.text(max_size=6), st.integers(), max_size=2),
    st.sampled_from([0, -1, 1e-12, 1e9, 1e300, -0.0, "../x", "", [], {}, [1, 2, 3]]),
)


def _paths(data, prefix=()):
    for k, v in data.items():
        yield (*prefix, k)
        if isinstance(v, dict):
            yield from _paths(v, (*prefix, k))


def _mutate(data, draw):
    data = copy.deepcopy(data)
    paths = list(_paths(data))
    for _ in range(draw(st.integers(1, 3))):
        path = draw(st.sampled_from(paths))
        node = data
        for k in path[:-1]:
            node = node[k] if isinstance(node, dict) and isinstance(node.get(k), dict) else {}
        node[path[-1]] = copy.deepcopy(draw(VALUES))  # (never the shared {} and [] above)
    return data


SCENARIO = load_scenario("tb3-light").model_dump(mode="json", exclude_none=True)


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.data())
def test_a_mutated_scenario_fails_clearly_or_runs(data):
    mutated = _mutate(SCENARIO, data.draw)
    try:
        sc = parse_scenario(mutated)
    except SourceseekError:
        return
    try:
        for name in sc.controllers:
            run = sc.simulate(sc.make_controller(name), duration=min(sc.duration, 2.0))
            assert all(math.isfinite(v) for v in (run["v"][-1], run["omega"][-1]))
    except SourceseekError:
        return


@pytest.mark.slow
@settings(max_examples=2000, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.data())
def test_many_mutated_scenarios_fail_clearly_or_run(data):
    test_a_mutated_scenario_fails_clearly_or_runs.hypothesis.inner_test(data)


@pytest.fixture(scope="module")
def node_file():
    import yaml

    from sourceseek.ros.config import load_seek_config  # noqa: F401 (no rclpy needed)

    return yaml.safe_load(open("examples/ros/tb3-light.yaml").read())["sourceseek_seek"][
        "ros__parameters"
    ]


@settings(
    max_examples=150,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture],
)
@given(st.data())
def test_a_mutated_node_file_fails_clearly_or_loads(node_file, data):
    from sourceseek.ros.config import parse_seek_config

    mutated = _mutate(node_file, data.draw)
    try:
        cfg = parse_seek_config(mutated, "fuzz.yaml")
    except SourceseekError:
        return
    assert math.isfinite(cfg.measurement_timeout) and cfg.measurement_timeout > 0
    assert cfg.sample_time > 0
