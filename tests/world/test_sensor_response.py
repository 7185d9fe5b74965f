"""The sensor's first-order response (one time constant, or rise and decay): analytic step and
ramp responses of the exact discretisation, the loop against scipy's ODE solver, bad settings.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from sourceseek.errors import ParameterError
from sourceseek.scenarios.scenario import load_scenario, parse_scenario
from sourceseek.sim.plant import SteppedPlant
from sourceseek.world.sensors import R_IN, SensorModel, respond, sensor_work

DT = 0.1


def _step(tau_rise, tau_decay, inputs, start=0.0):
    """The response to ``inputs``, one per sample, after settling at ``start``; each input
    stands from just after the sample before (a step at the sample instants).
    """
    work = sensor_work(0)
    respond(work, start, DT, tau_rise, tau_decay)
    out = []
    for u in inputs:
        work[R_IN] = u  # the input stood at u through the whole sample
        out.append(respond(work, u, DT, tau_rise, tau_decay))
    return np.array(out)


@pytest.mark.parametrize("tau", [0.5, 1.0, 2.0])
def test_the_step_response_at_one_and_three_time_constants(tau):
    z = _step(tau, tau, np.ones(int(round(3 * tau / DT))))
    n1 = int(round(tau / DT))
    assert z[n1 - 1] == pytest.approx(1 - math.exp(-1), abs=1e-12)  # 0.632 at t = tau
    assert z[-1] == pytest.approx(1 - math.exp(-3), abs=1e-12)  # 0.950 at t = 3 tau


def test_a_ramp_is_followed_exactly_a_time_constant_behind():
    # u = a t from rest: z = a (t - tau (1 - exp(-t / tau))), at every sample, to rounding
    tau, a = 0.7, 2.0
    work = sensor_work(0)
    respond(work, 0.0, DT, tau, tau)
    for k in range(1, 60):
        t = k * DT
        z = respond(work, a * t, DT, tau, tau)
        assert z == pytest.approx(a * (t - tau * (1 - math.exp(-t / tau))), abs=1e-12)


def test_rise_and_decay_each_take_their_own_constant():
    rise, decay = 0.5, 2.0
    up = _step(rise, decay, np.ones(5))  # 0.5 s up
    assert up[-1] == pytest.approx(1 - math.exp(-0.5 / rise), abs=1e-12)
    level = up[-1]
    down = _step(rise, decay, np.zeros(20), start=0.0)
    assert down[-1] == 0.0  # settled at 0, it stays
    work = sensor_work(0)
    respond(work, level, DT, rise, decay)  # settled at the level, then the input drops to 0
    for _ in range(20):
        work[R_IN] = 0.0
        z = respond(work, 0.0, DT, rise, decay)
    assert z == pytest.approx(level * math.exp(-2.0 / decay), abs=1e-12)  # 2 s down


def test_no_time_constant_is_no_response():
    assert list(_step(0.0, 0.0, [3.0, -1.0])) == [3.0, -1.0]


def _moving_light(**sensor):
    """A lamp that passes over a parked Burger at 0.2 m/s (the input is smooth, not linear)."""
    data = load_scenario("tb3-light").model_dump(mode="json", exclude_none=True)
    data["field"]["moving"] = {
        "mode": "linear",
        "times": [0.0, 10.0],
        "positions": [[-0.7, 0.85], [1.3, 0.85]],
    }
    data["noise"] = {"std": 0.0}
    data["sensor"] = {"quantisation": 0.0, **sensor}
    return parse_scenario(data)


def test_the_loop_follows_the_ode_as_scipy_integrates_it():
    from scipy.integrate import solve_ivp

    tau = 0.8
    sc = _moving_light(time_constant=tau)
    robot = sc.robot.build()
    field = sc.built_field()
    plant = SteppedPlant(field, robot, DT, 10.0, sensor=sc.sensor.build())
    readings = []
    while not plant.done:
        readings.append(plant.read().value)
        plant.apply(0.0, 0.0)  # parked
    x, y, th = plant.pose
    sx, sy = x + robot.sensor_offset * math.cos(th), y + robot.sensor_offset * math.sin(th)

    def u(t):
        return float(field.value((sx, sy), t))

    sol = solve_ivp(
        lambda t, z: [(u(t) - z[0]) / tau],
        (0.0, 9.9),
        [u(0.0)],
        rtol=1e-10,
        atol=1e-12,
        t_eval=np.arange(100) * DT,
        max_step=0.01,
    )
    err = np.abs(np.array(readings) - sol.y[0])
    span = np.ptp(sol.y[0])
    assert err.max() < 2e-3 * span  # the first-order hold's error, O(dt^2)
    # and the lag is real: the reading peaks a time constant or so after the input
    t_in = np.arange(100)[np.argmax([u(k * DT) for k in range(100)])] * DT
    t_out = np.argmax(readings) * DT
    assert 0.5 * tau < t_out - t_in < 1.5 * tau


@pytest.mark.parametrize(
    "kwargs, key",
    [
        ({"time_constant": -1.0}, "time_constant"),
        ({"time_constant": math.nan}, "time_constant"),
        ({"time_constant": math.inf}, "time_constant"),
        ({"rise_time_constant": -0.1}, "rise_time_constant"),
        ({"decay_time_constant": 3.0}, "decay_time_constant"),
        ({"time_constant": 1.0, "rise_time_constant": 1.0}, "time_constant"),
    ],
)
def test_bad_response_settings_name_the_key(kwargs, key):
    with pytest.raises(ParameterError, match=f"invalid {key}"):
        SensorModel(**kwargs)
    with pytest.raises(Exception, match=key):
        _moving_light(**kwargs)


def test_a_family_varies_the_response():
    data = load_scenario("tb3-light").model_dump(mode="json", exclude_none=True)
    data["vary"] = {"sensor.time_constant": [0.2, 2.0]}
    fam = parse_scenario(data)
    taus = {fam.world(s).sensor.time_constant for s in range(5)}
    assert len(taus) == 5 and all(0.2 <= t <= 2.0 for t in taus)
    assert not fam.world(0).sensor.build().ideal


def test_the_python_source_gives_the_compiled_answers():
    from sourceseek.world.sensors import sense

    a, b = sensor_work(2), sensor_work(2)
    for k, u in enumerate([0.0, 0.5, 1.0, 1.0, 0.2, -0.3]):
        za = respond(a, u, DT, 0.4, 1.2)
        zb = respond.py_func(b, u, DT, 0.4, 1.2)
        assert za == pytest.approx(zb, abs=1e-15)
        ra = sense(za, 0.01, 0.001, -1.0, 1.0, a, k)
        rb = sense.py_func(zb, 0.01, 0.001, -1.0, 1.0, b, k)
        np.testing.assert_array_equal(ra, rb)  # (NaN while the delay of 2 fills)
