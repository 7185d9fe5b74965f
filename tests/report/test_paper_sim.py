"""The paper's simulation as a named scenario: the claims this implementation must meet."""

import numpy as np


def test_proposed_design_reaches_stays_and_stops(paper_sim_runs):
    run = paper_sim_runs["gekf"]
    m = run.metrics
    assert m.reached and m.time_to_source_s <= 150.0  # within 0.05 m and staying by 150 s
    assert m.stopped and m.stop_time_s < 600.0
    assert m.final_distance_m <= 0.01
    after = run.time >= m.stop_time_s
    assert np.all(run["v"][after] == 0.0)  # v identically zero after the stop
    assert np.all(run["stopped"][after] == 1.0)
    # the stop is the paper's rule: the amplitude crossed eps = 0.01 there
    i = np.searchsorted(run.time, m.stop_time_s)
    assert run["a"][i] <= 0.01 < run["a"][i - 1]


def test_baseline_never_stops_and_keeps_oscillating(paper_sim_runs):
    m = paper_sim_runs["durr"].metrics
    assert not m.stopped
    assert m.residual_oscillation_m >= 0.03


def test_proposed_beats_baseline_on_the_papers_counts(paper_sim_runs):
    g, d = paper_sim_runs["gekf"].metrics, paper_sim_runs["durr"].metrics
    assert g.residual_oscillation_m < d.residual_oscillation_m / 10  # attenuated oscillation
    assert g.path_length_m < d.path_length_m / 3  # far less motion


def test_amplitude_decays_no_slower_than_lambda_allows(paper_sim_runs):
    """With c|grad f|/2 < 1 on this field a' = -lambda a (1 - c G / 2) only decays, and never
    faster than lambda: a(t) >= a0 exp(-lambda t) while running.
    """
    run = paper_sim_runs["gekf"]
    t, a = run.time, run["a"]
    running = t < run.metrics.stop_time_s
    assert np.all(np.diff(a[running]) <= 1e-12)
    assert np.all(a[running] >= np.exp(-0.0105 * t[running]) - 1e-9)


def test_the_plant_step_is_converged(paper_sim_runs):
    """The scenario's 2.5 ms RK4 step gives the metrics of a 1 ms step: the same times to the
    sample, the same distances to a micrometre.
    """
    from sourceseek.scenarios.running import run_scenario
    from sourceseek.scenarios.scenario import load_scenario

    sc = load_scenario("paper-sim")
    assert sc.plant_step == 0.0025
    fine = run_scenario(sc.model_copy(update={"plant_step": 0.001}), log_every=1)
    for r in fine:
        a, b = paper_sim_runs[r.controller].metrics, r.metrics
        for t_a, t_b in ((a.time_to_source_s, b.time_to_source_s), (a.stop_time_s, b.stop_time_s)):
            assert (t_a is None) == (t_b is None)
            assert t_a is None or abs(t_a - t_b) < 0.005
        assert abs(a.final_distance_m - b.final_distance_m) < 1e-6
        assert abs(a.residual_oscillation_m - b.residual_oscillation_m) < 1e-6
        assert abs(a.path_length_m - b.path_length_m) < 1e-5 * b.path_length_m
