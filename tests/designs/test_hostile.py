"""Hostile readings (1e308, 1e200, spikes, subnormals, NaN, inf) never break a design: every
command stays finite (and robust's within the robot's limits), the state bounded, and seeking
resumes on good data.
"""

from __future__ import annotations

import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from sourceseek.designs import REGISTRY

HOSTILE = st.lists(
    st.one_of(
        st.floats(allow_nan=True, allow_infinity=True),
        st.sampled_from([1e308, -1e308, 1e200, 1e30, -1e30, 1e3, 5e-324, math.nan, math.inf, 0.0]),
    ),
    min_size=1,
    max_size=40,
)
TB3 = {"dither_frequency": 4.0, "objective_gain": 4.0, "turn_rate": 0.6, "sample_time": 0.1}
SETTINGS = {
    "gekf": {
        **TB3,
        "initial_amplitude": 0.1,
        "adaptation_rate": 0.03,
        "stop_threshold": 0.005,
        "substeps": 20,
        "process_noise": 0.005,
        "measurement_noise": 0.001,
    },
    "durr": {**TB3, "amplitude": 0.1},
    "robust": {"sample_time": 0.1},
}


def _make(name):
    return REGISTRY[name](**SETTINGS.get(name, {}))


@pytest.mark.parametrize("name", sorted(REGISTRY))
@settings(max_examples=25, deadline=None)
@given(readings=HOSTILE)
def test_commands_stay_finite_and_seeking_resumes(name, readings):
    c = _make(name)
    c.reset(0.0, 0.0)
    dt = float(c.params.sample_time)
    k = 0
    for y in readings:
        cmd = c.step(k * dt, y, 0.0)
        assert all(math.isfinite(v) for v in (getattr(cmd, f) for f in cmd.__dataclass_fields__))
        k += 1
    good = []
    for j in range(60):  # good data: a gentle slope
        cmd = c.step(k * dt, 1.0 + 0.001 * j, 0.0)
        vals = [getattr(cmd, f) for f in cmd.__dataclass_fields__]
        assert all(math.isfinite(v) for v in vals)
        good.append(abs(vals[0]))
        k += 1
    sig = c.signals
    assert all(math.isfinite(v) or v != v for v in sig.values())  # NaN = "not yet"
    if "a" in sig:
        assert 0.0 <= sig["a"] <= c.params.amplitude_limit * c.params.initial_amplitude
    assert max(good) > 0.0, "the design does not move again on good data"


@settings(max_examples=30, deadline=None)
@given(readings=HOSTILE)
def test_robust_commands_stay_within_the_robots_limits(readings):
    c = REGISTRY["robust"](
        sample_time=0.1, max_speed=0.22, max_turn_rate=2.84, wheel_separation=0.16
    )
    c.reset(0.0, 0.0)
    for k, y in enumerate(readings + [0.5] * 20):
        cmd = c.step(0.1 * k, y, 0.0)
        assert math.isfinite(cmd.v) and math.isfinite(cmd.omega)
        assert abs(cmd.v) <= 0.22 + 1e-12 and abs(cmd.omega) <= 2.84 + 1e-12


def test_one_huge_reading_no_longer_disables_the_paper_design():
    c = _make("gekf")
    c.reset(0.0, 0.0)
    for k in range(20):
        c.step(0.1 * k, 0.5 + 0.01 * k, 0.0)
    a_before = c.signals["a"]
    c.step(2.0, 1e200, 0.0)  # was: a -> inf -> NaN, v = 0 from then on
    assert c.signals["dropouts"] == 1
    c.step(2.1, 1e30, 0.0)  # finite spike: a stays within its limit
    for k in range(22, 60):
        cmd = c.step(0.1 * k, 0.5 + 0.01 * k, 0.0)
    assert math.isfinite(c.signals["a"]) and c.signals["a"] <= 10 * 0.1
    assert cmd.v != 0.0 and c.signals["stopped"] == 0 and a_before > 0


def test_the_innovation_gate_skips_and_counts_outliers():
    c = REGISTRY["gekf"](**SETTINGS["gekf"], innovation_gate=5.0)
    c.reset(0.0, 0.0)
    for k in range(30):
        c.step(0.1 * k, 0.5, 0.0)
    updates = c.signals["updates"]
    c.step(3.0, 1e6, 0.0)
    assert c.signals["outliers"] == 1 and c.signals["updates"] == updates  # not fed in
    c.step(3.1, 0.5, 0.0)
    assert c.signals["updates"] == updates + 1


@pytest.mark.parametrize("name", ["durr", "gekf", "zhang", "scheinker", "single-integrator"])
def test_a_finite_spike_is_gated_not_held_in_the_filter(name):
    """A 1e30 reading would sit in the HPF state for many time constants (the robot driven at
    full speed for minutes); the spike gate drops it, counts it, and the command stays what
    good data asks for.
    """
    from sourceseek.kernels import SPIKE_WARMUP

    def run(gate):
        params = {"dither_frequency": 4.0, **SETTINGS.get(name, {}), "sample_time": 0.1}
        c = REGISTRY[name](**params, spike_gate=gate)
        c.reset(0.0, 0.0)
        speeds = []
        for k in range(120):
            y = 1e30 if k == 50 else 0.5 + 0.002 * k + 0.001 * math.sin(k)
            cmd = c.step(0.1 * k, y, 0.0)
            speeds.append(math.hypot(*(getattr(cmd, f) for f in cmd.__dataclass_fields__)))
        return c, max(speeds[:50]), max(speeds[51:])

    assert SPIKE_WARMUP < 50
    gated, before, after = run(50.0)
    assert gated.signals["spikes"] == 1 and gated.signals["dropouts"] == 1
    assert after <= 3 * before  # the same order as before the spike
    literal, _, after_literal = run(0.0)
    assert literal.signals["spikes"] == 0
    if name != "scheinker":  # its speed is bounded by design; the spike scrambles its phase
        assert after_literal > 1e20  # the law as published: the spike drives the robot


def test_a_real_change_of_level_is_taken_after_three_readings():
    from sourceseek.kernels import SPIKE_RUN

    c = REGISTRY["durr"](**SETTINGS["durr"])
    c.reset(0.0, 0.0)
    for k in range(30):
        c.step(0.1 * k, 0.5 + 0.001 * math.sin(k), 0.0)
    for k in range(30, 40):  # the light moved: the reading is 100x higher from now on
        c.step(0.1 * k, 50.0 + 0.001 * math.sin(k), 0.0)
    assert c.signals["spikes"] == SPIKE_RUN
    assert c.signals["measurement"] == pytest.approx(50.0, abs=0.01)


def test_garbage_that_disagrees_with_itself_is_never_taken_as_a_new_level():
    c = REGISTRY["durr"](**SETTINGS["durr"])
    c.reset(0.0, 0.0)
    for k in range(30):
        c.step(0.1 * k, 0.5 + 0.001 * math.sin(k), 0.0)
    k = 30
    for _ in range(10):
        for y in (1e30, -1e30, 5e-324, math.nan):
            cmd = c.step(0.1 * k, y, 0.0)
            k += 1
            assert abs(cmd.v) < 1.0
    assert c.signals["spikes"] == 30 and c.signals["measurement"] == pytest.approx(0.5, abs=0.01)
