"""The TurtleBot3 scenarios: what the issue asks of them, on fewer runs than the report's 100."""

import numpy as np

from sourceseek.scenarios.scenario import load_scenario
from sourceseek.sim.metrics import moves_reached
from sourceseek.studies.batch import make_specs, run_batch


def test_tb3_light_reaches_within_a_tenth_of_a_metre_in_120_s():
    sc = load_scenario("tb3-light")
    runs = run_batch(sc, make_specs(["gekf"], range(30)))
    reached = [r.metrics.reached and r.metrics.time_to_source_s <= 120.0 for r in runs]
    assert np.mean(reached) >= 0.9
    assert sc.metric_radius == 0.1 and sc.duration == 120.0


def test_tb3_light_respects_the_burger():
    sc = load_scenario("tb3-light")
    g = sc.controllers["gekf"]
    assert g["initial_amplitude"] * g["dither_frequency"] ** 0.5 <= 0.22  # dither speed
    assert g["dither_frequency"] * g["sample_time"] < np.pi / 4  # far below Nyquist
    run = sc.simulate(sc.make_controller("gekf"), seed=1)
    assert np.abs(run["v"]).max() <= 0.22 + 1e-12


def test_tb3_moving_light_follows_every_move():
    sc = load_scenario("tb3-moving-light")
    hits = []
    for seed in range(8):
        run = sc.simulate(sc.make_controller("gekf"), seed=seed, log_every=5)
        hits.append(all(moves_reached(run.time, run.position, run.source, 0.1)))
    assert np.mean(hits) >= 0.9


def test_paper_experiment_parameters_fail_under_burger_limits():
    """A finding, held so that it cannot silently change: the paper's raw experimental numbers
    (dither speed a sqrt(w) = 25 m/s, w dt = 5 rad) do not seek on a simulated Burger.
    """
    sc = load_scenario("paper-experiment-tb3")
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        run = sc.simulate(sc.make_controller("gekf"), duration=600.0)
    assert not run.metrics.reached
    assert run["limit_speed"][-1] > 0.5 * run.time.size  # saturated most of the time
