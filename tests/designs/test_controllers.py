"""The controller objects: validation, bad measurements, the real-time interface, the sign."""

import math
import warnings

import numpy as np
import pytest

from sourceseek import (
    Durr,
    GekfEsc,
    ParameterError,
    Unicycle,
    UnknownNameError,
    controller_class,
    simulate,
)


@pytest.mark.parametrize("cls", [GekfEsc, Durr])
@pytest.mark.parametrize(
    "name,value,allowed",
    [
        ("dither_frequency", -1.0, "> 0"),
        ("dither_frequency", 0.0, "> 0"),
        ("objective_gain", 0.0, "> 0"),
        ("hpf_gain", -0.5, ">= 0"),
        ("sample_time", 0.0, ">= 0.0001"),
        ("sample_time", 1e-9, ">= 0.0001"),
        ("dither_frequency", 1e300, "<= 10000"),
        ("objective_gain", 1e308, "<= 1000000"),
        ("turn_rate", -1e3, ">= -100"),
    ],
)
def test_invalid_parameter_names_parameter_and_range(cls, name, value, allowed):
    with pytest.raises(ParameterError) as exc:
        cls(**{name: value})
    msg = str(exc.value)
    assert name in msg and allowed in msg and cls.__name__ in msg


@pytest.mark.parametrize(
    "kw,needle",
    [
        ({"adaptation_rate": 0.0}, "adaptation_rate"),
        ({"substeps": 0}, "substeps"),
        ({"measurement_noise": -1.0}, "measurement_noise"),
        ({"process_noise": [1.0, 2.0]}, "process_noise"),
        ({"initial_covariance": [1, 1, 1, 1, -1]}, "initial_covariance"),
        ({"j_mode": "max"}, "'norm', 'abs_sum', 'signed_sum'"),
        ({"pairing": "swapped"}, "'fixed', 'paper'"),
        ({"dither_frequency": "fast"}, "dither_frequency"),
    ],
)
def test_invalid_gekf_parameters(kw, needle):
    with pytest.raises(ParameterError, match=needle):
        GekfEsc(**kw)


def test_unknown_parameter_lists_known_ones():
    with pytest.raises(ParameterError) as exc:
        GekfEsc(dither_freq=100.0)
    assert "dither_freq" in str(exc.value) and "dither_frequency" in str(exc.value)


def test_unknown_controller_name():
    with pytest.raises(UnknownNameError, match="gekf, durr|durr, gekf"):
        controller_class("gekff")


def test_dither_above_nyquist_warns():
    with pytest.warns(UserWarning, match="Nyquist"):
        GekfEsc(dither_frequency=100.0, sample_time=0.1)  # w dt = 10 rad, the light experiment
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        GekfEsc(dither_frequency=120.0, sample_time=0.01)  # w dt = 1.2 rad: fine


def test_describe_lists_symbols():
    text = GekfEsc().describe()
    assert "dither_frequency" in text and "lambda" in text and "0.0105" in text


@pytest.mark.parametrize("cls", [GekfEsc, Durr])
@pytest.mark.parametrize("bad", [None, math.nan, math.inf, -math.inf])
def test_bad_measurements_are_dropouts_never_non_finite(cls, bad):
    ctrl = cls()
    ctrl.reset(0.0, 0.0)
    dt = ctrl.params.sample_time
    rng = np.random.default_rng(0)
    n_bad = 0
    for k in range(300):
        y = bad if rng.random() < 0.3 else 8.0 + 0.01 * rng.standard_normal()
        n_bad += y is None or not math.isfinite(y)
        cmd = ctrl.step(k * dt, y)
        assert math.isfinite(cmd.v) and math.isfinite(cmd.omega)
    assert ctrl.signals["dropouts"] == n_bad
    assert all(math.isfinite(v) for k, v in ctrl.signals.items() if k != "stop_time")


@pytest.mark.parametrize("cls", [GekfEsc, Durr])
def test_no_measurement_yet_means_no_motion(cls):
    ctrl = cls()
    assert ctrl.step(0.0, None).v == 0.0


@pytest.mark.parametrize("cls", [GekfEsc, Durr])
def test_huge_measurement_gives_finite_command(cls):
    ctrl = cls()
    for k, y in enumerate([8.0, 1e308, -1e308, 8.0]):
        assert math.isfinite(ctrl.step(k * 0.01, y).v)


def test_signals_expose_every_internal_state():
    ctrl = GekfEsc()
    for k in range(50):
        ctrl.step(k * 0.01, 8.0 - 0.01 * k)
    s = ctrl.signals
    for name in ("e", "a", "J", "y_out", "x1", "x5", "P11", "stopped", "dropouts", "grad_x"):
        assert name in s
    assert ctrl.covariance.shape == (5, 5)
    np.testing.assert_allclose(ctrl.covariance, ctrl.covariance.T)
    assert ctrl.gekf_state.shape == (5,)
    assert s["updates"] == 49  # every sample after the first updates the GEKF


def test_hpf_starts_at_rest_or_zero():
    rest, zero = GekfEsc(), GekfEsc(hpf_init="zero")
    rest.step(0.0, 8.0)
    zero.step(0.0, 8.0)
    # at rest e = y / h = 8 and stays there for a constant input: e += dt (-h e + y) = 0
    assert rest.signals["y_out"] == 0.0 and rest.signals["e"] == 8.0
    # from zero the output is the raw measurement, and e takes one Euler step: 0.01 * 8
    assert zero.signals["y_out"] == 8.0 and zero.signals["e"] == pytest.approx(0.08)


def test_stop_rule_latches_and_zeroes_the_command():
    ctrl = GekfEsc(initial_amplitude=0.02, adaptation_rate=5.0, stop_threshold=0.01)
    cmds = [ctrl.step(k * 0.01, 8.0) for k in range(200)]
    assert ctrl.stopped
    t_stop = ctrl.signals["stop_time"]
    after = [c for k, c in enumerate(cmds) if k * 0.01 >= t_stop]
    assert after and all(c.v == 0.0 and c.omega == 0.0 for c in after)
    keep = GekfEsc(initial_amplitude=0.02, adaptation_rate=5.0, stop_turning="paper")
    last = [keep.step(k * 0.01, 8.0) for k in range(200)][-1]
    assert last.v == 0.0 and last.omega == 3.0  # the literal stop only zeroes v


def test_reset_gives_the_same_commands_again():
    ctrl = GekfEsc()
    ys = 8.0 + 0.1 * np.sin(np.arange(100) * 0.3)
    first = [ctrl.step(k * 0.01, y) for k, y in enumerate(ys)]
    ctrl.reset()
    assert [ctrl.step(k * 0.01, y) for k, y in enumerate(ys)] == first


@pytest.mark.parametrize("name", ["gekf", "durr"])
@pytest.mark.parametrize("clock", ["continuous", "sampled"])
def test_maximisation_climbs(name, clock, paper_field, paper_robot):
    run = simulate(controller_class(name)(), paper_field, paper_robot, 30.0, clock=clock)
    assert run["f"][-1] > run["f"][0] + 1.0
    assert run.distance[-1] < 0.5 * run.distance[0]
    # and minimising -f instead is the same as maximising f: the law only sees numbers
    assert np.all(np.isfinite(run["v"]))


def test_rearm_restarts_when_the_measurement_departs_and_latch_does_not():
    kw = dict(
        initial_amplitude=0.02,
        adaptation_rate=5.0,
        stop_threshold=0.01,
        rearm_threshold=0.05,
        rearm_time_constant=0.1,
    )
    re, la = GekfEsc(**kw), GekfEsc(stop_mode="latch", **kw)
    for k in range(100):  # stops on a constant reading
        re.step(k * 0.01, 8.0)
        la.step(k * 0.01, 8.0)
    assert re.stopped and la.stopped
    for k in range(100, 200):  # noise-sized wiggles do not restart it
        assert re.step(k * 0.01, 8.0 + 0.02 * (-1) ** k).v == 0.0
    assert re.stopped and re.signals["rearms"] == 0
    for k in range(200, 300):  # the source moved: the reading drops by 0.3
        re.step(k * 0.01, 7.7)
        la.step(k * 0.01, 7.7)
    assert re.signals["rearms"] >= 1 and la.stopped and la.signals["rearms"] == 0


def test_rearm_tracks_a_moved_source(paper_field):
    from sourceseek.world.fields import MovingSource

    moved = MovingSource(paper_field, [0.0, 500.0], [(1.0, 1.0), (1.5, 0.6)])
    rearm = simulate(GekfEsc(), moved, Unicycle((2.0, 2.0)), 1100.0)
    latch = simulate(GekfEsc(stop_mode="latch"), moved, Unicycle((2.0, 2.0)), 1100.0)
    assert rearm["rearms"][-1] == 1 and rearm.metrics.stopped
    assert rearm.metrics.final_distance_m < 0.01  # at the new position, stopped again
    assert latch.metrics.final_distance_m > 0.5  # the literal stop stays behind


def test_a_one_number_list_covariance_is_that_number_on_every_diagonal_entry():
    # (found by the scenario fuzzer: process_noise = [1.0] packed one value where five go)
    one, listed = GekfEsc(process_noise=0.02), GekfEsc(process_noise=[0.02])
    np.testing.assert_array_equal(one.p, listed.p)
    five = GekfEsc(process_noise=[0.02, 0.03, 0.04, 0.05, 0.06])
    assert not np.array_equal(one.p, five.p)
