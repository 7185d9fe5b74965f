"""Running a scenario: the one place a scenario's settings reach the simulator.

:mod:`sourceseek.scenarios.scenario` is the format (the schema, loading, families);
``Scenario.simulate`` calls :func:`simulate_scenario` here.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from ..designs import Controller
from ..sim.results import RunResult
from ..sim.simulation import simulate
from ..world.sensors import MeasurementNoise

if TYPE_CHECKING:  # annotations only: the format (scenario.py) calls the running, not back
    from .scenario import Scenario


def simulate_scenario(
    scenario: Scenario,
    controller: Controller,
    *,
    seed: int | None = None,
    duration: float | None = None,
    noise: MeasurementNoise | None = None,
    log_every: int = 1,
    controller_signals: bool = True,
) -> RunResult:
    """One run of ``controller`` in ``scenario`` (its field, robot, sensor, noise, clock, plant
    step and metric radius). A family runs in the world drawn for the seed (make the controller
    with ``world(seed).make_controller`` so that it gets that world's robot).
    """
    if scenario.family:
        seed = scenario.seed if seed is None else seed
        return simulate_scenario(
            scenario.world(seed),
            controller,
            seed=seed,
            duration=duration,
            noise=noise,
            log_every=log_every,
            controller_signals=controller_signals,
        )
    return simulate(
        controller,
        scenario.built_field(),
        scenario.robot.build(),
        duration or scenario.duration,
        clock=scenario.clock,
        plant_step=scenario.plant_step,
        noise=noise or scenario.noise.build(),
        sensor=scenario.sensor.build(),
        seed=scenario.seed if seed is None else seed,
        log_every=log_every,
        metric_radius=scenario.metric_radius,
        scenario=scenario.name,
        controller_signals=controller_signals,
        fence=None if scenario.fence is None else scenario.fence.build(),
        obstacles=scenario.built_obstacles(),
        lidar=None if scenario.lidar is None else scenario.lidar.build(scenario.robot.build()),
        safety=scenario.built_safety(),
    )


def run_scenario(
    scenario: Scenario,
    controllers: list[str] | None = None,
    *,
    seed: int | None = None,
    duration: float | None = None,
    log_every: int = 1,
) -> list[RunResult]:
    """Run the named controllers (default: all the scenario configures) once each (in a
    family, in the world drawn for the seed).
    """
    names = controllers or list(scenario.controllers)
    seed = scenario.seed if seed is None else seed
    world = scenario.world(seed)
    ctrls = [world.make_controller(n) for n in names]  # fail on a bad name before running
    return [
        simulate_scenario(world, c, seed=seed, duration=duration, log_every=log_every)
        for c in ctrls
    ]
