"""The closed loop: determinism, object path = compiled path, model-freeness, the average."""

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from sourceseek import (
    Durr,
    GekfEsc,
    MeasurementNoise,
    ParameterError,
    QuadraticField,
    Unicycle,
    simulate,
)


@pytest.mark.parametrize("clock", ["continuous", "sampled"])
def test_same_seed_bit_identical_other_seed_differs(clock, paper_field, paper_robot):
    noise = MeasurementNoise(std=0.03, dropout_probability=0.05)
    a = simulate(GekfEsc(), paper_field, paper_robot, 20.0, clock=clock, noise=noise, seed=7)
    b = simulate(GekfEsc(), paper_field, paper_robot, 20.0, clock=clock, noise=noise, seed=7)
    c = simulate(GekfEsc(), paper_field, paper_robot, 20.0, clock=clock, noise=noise, seed=8)
    for name in a.signals:
        np.testing.assert_array_equal(a[name], b[name])
    assert not np.array_equal(a["x"], c["x"])
    assert a["dropouts"][-1] > 0


@pytest.mark.parametrize("cls", [GekfEsc, Durr])
def test_object_path_equals_compiled_path(cls, paper_field):
    """The controller object stepped from Python, driving the robot object, gives the very same
    trajectory as the compiled simulator in the sampled clock.
    """
    ctrl, robot = cls(), Unicycle((2.0, 2.0), 0.3)
    duration, seed, std = 5.0, 3, 0.02
    compiled = simulate(
        ctrl, paper_field, robot, duration, clock="sampled", noise=MeasurementNoise(std), seed=seed
    )
    dt = ctrl.params.sample_time
    n = int(round(duration / dt))
    noise = MeasurementNoise(std).draw(np.random.default_rng(seed), n + 1)
    ctrl.reset(0.0, robot.heading)
    robot.reset()
    xs, vs = [], []
    for k in range(n + 1):
        t = k * dt
        x, y, th = robot.pose
        xs.append((x, y))
        cmd = ctrl.step(t, paper_field.value((x, y), t) + noise[k], heading=th)
        vs.append(cmd.v)
        if k < n:
            robot.step(cmd.v, cmd.omega, dt)
    np.testing.assert_array_equal(np.array(xs), compiled.position)
    np.testing.assert_array_equal(np.array(vs), compiled["v"])


class _LyingField(QuadraticField):
    """Same values as the paper's field, but a wrong gradient and source position."""

    def gradient(self, points, t=0.0):
        return np.full(np.shape(points), 1e6)

    def source_position(self, t=0.0):
        return np.array([-50.0, 50.0])


def test_controllers_are_model_free(paper_field, paper_robot):
    """Only measured values reach the controller: a field that lies about its gradient and its
    source produces exactly the same run.
    """
    honest = simulate(GekfEsc(), paper_field, paper_robot, 10.0)
    lying = simulate(GekfEsc(), _LyingField(10.0, (1.0, 1.0), (1.0, 3.0)), paper_robot, 10.0)
    for name in honest.signals:
        np.testing.assert_array_equal(honest[name], lying[name])


def _lbs_reference(run, field, turn_rate, c, averaged):
    t = run.time
    if "a" in run.signals:  # the paper's design: objective gain c (a / a0)^kappa
        a = run["a"]
        ca = c * (a / run.params["initial_amplitude"]) ** run.params["objective_gain_exponent"] * a
    else:
        ca = c * np.full(t.size, run.params["amplitude"])

    def rhs(tt, z):
        cai, g = np.interp(tt, t, ca), field.gradient(z)
        if averaged:
            return cai / 4.0 * g  # over a turn: (c a / 4) grad f
        d = np.array([math.cos(turn_rate * tt), math.sin(turn_rate * tt)])
        return cai / 2.0 * d * (d @ g)  # (c a / 2) d d^T grad f

    sol = solve_ivp(
        rhs, (t[0], t[-1]), run.position[0], t_eval=t, rtol=1e-10, atol=1e-12, max_step=0.01
    )
    return np.hypot(run["x"] - sol.y[0], run["y"] - sol.y[1])


@pytest.mark.parametrize("cls", [GekfEsc, Durr])
def test_trajectory_follows_the_lie_bracket_average(cls, paper_field, paper_robot):
    """Durr et al.: the ESC stays within O(1/sqrt w) of its LBS. The leading deviation is the
    dither's own excursion, at most (a + c |y_out|) / sqrt(w) (the integral of v over half a
    dither period); the turn-averaged system (c a / 4) grad f adds the excursion of the 2 Omega
    ripple of d d^T, at most (c a / 4) |grad f| / (2 Omega).
    """
    w, c, om = 120.0, 0.3, 3.0
    run = simulate(cls(), paper_field, paper_robot, 10.0, plant_step=1e-4)
    dither = (1.0 + c * np.abs(run["y_out"]).max()) / math.sqrt(w)
    ripple = c * 1.0 / 4.0 * np.linalg.norm(paper_field.gradient((2.0, 2.0))) / (2.0 * om)
    assert _lbs_reference(run, paper_field, om, c, averaged=False).max() <= dither
    assert _lbs_reference(run, paper_field, om, c, averaged=True).max() <= dither + ripple
    # and it is not trivially satisfied: the robot moved much further than the tolerance
    assert np.linalg.norm(run.position[-1] - run.position[0]) > 4 * (dither + ripple)


def test_plant_step_divides_the_sample_time(paper_field, paper_robot):
    # 0.01 s samples with a 3 ms plant bound -> 4 steps of 2.5 ms; must match a 2.5 ms bound
    a = simulate(Durr(), paper_field, paper_robot, 2.0, clock="sampled", plant_step=3e-3)
    b = simulate(Durr(), paper_field, paper_robot, 2.0, clock="sampled", plant_step=2.5e-3)
    np.testing.assert_array_equal(a["x"], b["x"])


def test_continuous_and_sampled_clocks_agree_for_fine_samples(paper_field, paper_robot):
    kw = dict(dither_frequency=20.0, sample_time=0.001)
    a = simulate(Durr(**kw), paper_field, paper_robot, 5.0, clock="continuous")
    b = simulate(Durr(**kw), paper_field, paper_robot, 5.0, clock="sampled")
    assert np.abs(a.position - b.position).max() < 0.01


@pytest.mark.parametrize(
    "kw,name",
    [
        ({"clock": "discrete"}, "clock"),
        ({"plant_step": 0.0}, "plant_step"),
        ({"plant_step": 0.1}, "plant_step"),
        ({"log_every": 0}, "log_every"),
    ],
)
def test_bad_simulation_arguments(kw, name, paper_field, paper_robot):
    with pytest.raises(ParameterError, match=name):
        simulate(GekfEsc(), paper_field, paper_robot, 1.0, **kw)


def test_bad_duration(paper_field, paper_robot):
    with pytest.raises(ParameterError, match="duration"):
        simulate(GekfEsc(), paper_field, paper_robot, -1.0)


def test_log_every_decimates_but_keeps_the_final_sample(paper_field, paper_robot):
    full = simulate(Durr(), paper_field, paper_robot, 3.0)
    dec = simulate(Durr(), paper_field, paper_robot, 3.0, log_every=7)
    assert dec.time[-1] == full.time[-1] == pytest.approx(3.0)
    np.testing.assert_array_equal(dec.time[:-1], full.time[::7])
    assert dec.metrics.final_distance_m == full.metrics.final_distance_m


def test_noise_parameters_validated():
    with pytest.raises(ParameterError, match="std"):
        MeasurementNoise(std=-0.1)
    with pytest.raises(ParameterError, match="dropout_probability"):
        MeasurementNoise(dropout_probability=1.0)
