"""The comparison designs: each climbs the paper's field from (2, 2) without noise, and where a
published averaged system exists the trajectory follows it.
"""

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from sourceseek import ParameterError, PointCommand, Unicycle, simulate
from sourceseek.designs import Cochran, Scheinker, SingleIntegrator, Zhang


def _follow(run, field, rhs, t_end):
    sol = solve_ivp(
        rhs, (0.0, t_end), run.position[0], t_eval=run.time, rtol=1e-10, atol=1e-12, max_step=0.01
    )
    return np.hypot(run["x"] - sol.y[0], run["y"] - sol.y[1])


@pytest.mark.parametrize("cls", [Zhang, Scheinker, SingleIntegrator])
def test_climbs_to_the_source(cls, paper_field, paper_robot):
    run = simulate(cls(), paper_field, paper_robot, 120.0)
    assert run.distance[-1] < 0.06 < 0.5 * run.distance[0]
    assert run["f"][-1] > 9.99


def test_cochran_climbs_and_circles_with_the_sensor_ahead(paper_field):
    run = simulate(Cochran(), paper_field, Unicycle((2.0, 2.0), 0.0, sensor_offset=0.1), 300.0)
    assert run.distance[run.time >= 50].max() < 0.5 * run.distance[0]  # into a ring, and stays
    assert np.all(run["v"] == 0.05)  # never stops


def test_cochran_cannot_seek_with_the_sensor_on_the_axle(paper_field, paper_robot):
    """Its steering term comes from the sensor swinging sideways: none at R = 0."""
    run = simulate(Cochran(), paper_field, paper_robot, 300.0)
    assert run.distance[run.time >= 50].min() > 0.5


def test_zhang_follows_its_classic_average(paper_field, paper_robot):
    """Z' = (c a / 2) d d^T grad f; the deviation is the position dither, of amplitude a."""
    ctrl = Zhang()
    c, a, om = ctrl.params.objective_gain, ctrl.params.dither_amplitude, ctrl.params.turn_rate
    run = simulate(ctrl, paper_field, paper_robot, 10.0, plant_step=1e-4)

    def rhs(t, z):
        d = np.array([math.cos(om * t), math.sin(om * t)])
        return c * a / 2.0 * d * (d @ paper_field.gradient(z))

    y_hp_max = np.abs(run["y_out"]).max()
    tol = a + c * y_hp_max / ctrl.params.dither_frequency  # dither + f-term excursion
    assert _follow(run, paper_field, rhs, 10.0).max() <= tol
    assert run.distance[-1] < 0.7 * run.distance[0]


def test_scheinker_follows_its_lie_bracket_average_and_is_bounded(paper_field, paper_robot):
    """Z' = (alpha k / 2) d d^T grad f; the speed never exceeds sqrt(alpha w)."""
    ctrl = Scheinker()
    al, k, w = ctrl.params.amplitude, ctrl.params.gain, ctrl.params.dither_frequency
    om = ctrl.params.turn_rate
    run = simulate(ctrl, paper_field, paper_robot, 10.0, plant_step=1e-4)

    def rhs(t, z):
        d = np.array([math.cos(om * t), math.sin(om * t)])
        return al * k / 2.0 * d * (d @ paper_field.gradient(z))

    assert np.abs(run["v"]).max() <= math.sqrt(al * w) + 1e-12
    # LBS error is O(1/sqrt w): the dither excursion sqrt(alpha / w) times a safety factor of 3
    assert _follow(run, paper_field, rhs, 10.0).max() <= 3 * math.sqrt(al / w)
    assert run.distance[-1] < 0.4 * run.distance[0]


def test_single_integrator_follows_its_per_axis_average(paper_field, paper_robot):
    """z_i' = (c_i a_i / 2) d_i f with c_i = c (a_i / a0)^kappa: a diagonal gradient ascent."""
    ctrl = SingleIntegrator()
    pr = ctrl.params
    run = simulate(ctrl, paper_field, paper_robot, 10.0, plant_step=1e-4)
    t = run.time
    ca = {
        ax: pr.objective_gain
        * (run[f"a_{ax}"] / pr.initial_amplitude) ** pr.objective_gain_exponent
        * run[f"a_{ax}"]
        for ax in ("x", "y")
    }

    def rhs(tt, z):
        g = paper_field.gradient(z)
        return [np.interp(tt, t, ca["x"]) / 2 * g[0], np.interp(tt, t, ca["y"]) / 2 * g[1]]

    w_min = pr.dither_frequency * min(1.0, pr.frequency_ratio)
    tol = (
        (pr.initial_amplitude + pr.objective_gain * np.abs(run["y_out"]).max())
        / math.sqrt(w_min)
        * math.sqrt(2)
    )  # both axes' excursions
    assert _follow(run, paper_field, rhs, 10.0).max() <= tol
    assert run.distance[-1] < 0.2 * run.distance[0]


def test_single_integrator_stops_and_commands_velocities(paper_field, paper_robot):
    run = simulate(SingleIntegrator(), paper_field, paper_robot, 600.0)
    m = run.metrics
    assert m.stopped and m.reached and m.final_distance_m < 0.01
    assert {"vx", "vy", "v"} <= set(run.signals)
    np.testing.assert_allclose(run["v"], np.hypot(run["vx"], run["vy"]))
    ctrl = SingleIntegrator()
    assert isinstance(ctrl.step(0.0, 8.0), PointCommand)


def test_single_integrator_needs_distinct_frequencies():
    with pytest.raises(ParameterError, match="frequency_ratio"):
        SingleIntegrator(frequency_ratio=1.0)
