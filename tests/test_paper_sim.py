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
