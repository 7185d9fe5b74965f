"""The stepwise plant (what the ROS 2 simulated robot runs) is the compiled loop, bit for bit."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sourceseek.errors import ParameterError
from sourceseek.scenarios.scenario import load_scenario, parse_scenario
from sourceseek.sim.plant import SteppedPlant


def _stepwise(scenario, name, duration):
    ctrl = scenario.make_controller(name)
    robot = scenario.robot.build()
    plant = SteppedPlant(
        scenario.field.build(),
        robot,
        ctrl.params.sample_time,
        duration,
        plant_step=scenario.plant_step,
        noise=scenario.noise.build(),
        sensor=scenario.sensor.build(),
        seed=scenario.seed,
    )
    ctrl.reset(0.0, robot.heading)
    xs = []
    while True:
        r = plant.read()
        xs.append((r.t, *r.pose, r.heading))
        if plant.done:
            break
        value = None if math.isnan(r.value) else r.value
        cmd = ctrl.step(r.t, value, r.heading)
        plant.apply(cmd.v, cmd.omega)
    return np.array(xs), plant


@pytest.mark.parametrize(
    ("name", "design"),
    [("tb3-light", "gekf"), ("tb3-moving-light", "gekf"), ("tb3-light", "robust")],
)
def test_stepwise_plant_and_controller_reproduce_simulate_exactly(name, design):
    sc = load_scenario(name)
    res = sc.simulate(sc.make_controller(design), duration=30.0)
    steps, _ = _stepwise(sc, design, 30.0)
    assert steps.shape[0] == res.time.size
    np.testing.assert_array_equal(steps[:, 0], res.time)
    np.testing.assert_array_equal(steps[:, 1], res["x"])
    np.testing.assert_array_equal(steps[:, 2], res["y"])
    np.testing.assert_array_equal(steps[:, 4], res["heading_measured"])


def test_stepwise_plant_with_lag_delay_rate_and_odometry_errors_matches_simulate():
    data = load_scenario("tb3-light").model_dump(mode="json", exclude_none=True)
    data["robot"].update(actuator_lag=0.05, heading_noise=0.01, odometry_drift=0.002)
    data["sensor"].update(delay=2, sample_time=0.2, position_noise=0.01)
    data["noise"]["dropout_probability"] = 0.1
    sc = parse_scenario(data)
    res = sc.simulate(sc.make_controller("gekf"), duration=20.0)
    steps, plant = _stepwise(sc, "gekf", 20.0)
    np.testing.assert_array_equal(steps[:, 1], res["x"])
    np.testing.assert_array_equal(steps[:, 4], res["heading_measured"])
    assert plant.path_length == res["path_length"][-1]


def test_plant_clamps_commands_and_treats_non_finite_as_zero():
    sc = load_scenario("tb3-light")
    plant = SteppedPlant(sc.field.build(), sc.robot.build(), 0.1, 1.0)
    plant.apply(5.0, 0.0)  # Burger: 0.22 m/s
    assert plant.applied == (pytest.approx(0.22), 0.0)
    x0 = plant.pose
    plant.apply(math.nan, math.inf)
    assert plant.applied == (0.0, 0.0) and plant.pose == x0
    with pytest.raises(ParameterError, match="sample_time"):
        SteppedPlant(sc.field.build(), sc.robot.build(), 0.0, 1.0)


def test_stepwise_plant_scans_are_the_loops_scans():
    data = load_scenario("tb3-room").model_dump(mode="json", exclude_none=True)
    data["lidar"] = {"preset": "lds-02"}  # (its beam count changes from scan to scan)
    sc = parse_scenario(data)
    ctrl = sc.make_controller("robust")
    res = sc.simulate(ctrl, duration=10.0)
    robot = sc.robot.build()
    plant = SteppedPlant(
        sc.built_field(),
        robot,
        ctrl.params.sample_time,
        10.0,
        plant_step=sc.plant_step,
        noise=sc.noise.build(),
        sensor=sc.sensor.build(),
        seed=sc.seed,
        obstacles=sc.built_obstacles(),
        lidar=sc.lidar.build(robot),
    )
    ctrl.reset(0.0, robot.heading)
    scans = []
    while True:
        r = plant.read()
        if r.scan is not None:
            scans.append(r.scan)
        if plant.done:
            break
        cmd = ctrl.step(r.t, None if math.isnan(r.value) else r.value, r.heading)
        plant.apply(cmd.v, cmd.omega)
    assert len(scans) == len(res.scans) == 51
    for i, one in enumerate(scans):
        n = int(one.count[0])
        assert n == res.scans.count[i]
        np.testing.assert_array_equal(one.ranges[0], res.scans.ranges[i, :n])
        np.testing.assert_array_equal(one.pose[0], res.scans.pose[i])
