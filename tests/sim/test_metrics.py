import numpy as np
import pytest

from sourceseek.sim.metrics import compute_metrics, time_of_stop, time_to_stay_within

T = np.arange(10.0)


def test_time_to_stay_within():
    d = np.array([5, 4, 0.01, 3, 0.02, 0.01, 0.0, 0.04, 0.01, 0.0])
    assert time_to_stay_within(T, d, 0.05) == 4.0  # entered at 2, left at 3, back at 4
    assert time_to_stay_within(T, d, 10.0) == 0.0
    assert time_to_stay_within(T, d, 0.05, min_dwell=5.0) == 4.0  # stays exactly 5 s
    assert time_to_stay_within(T, d, 0.05, min_dwell=5.5) is None  # not long enough
    d[-1] = 1.0
    assert time_to_stay_within(T, d, 0.05) is None  # not within at the end


def test_time_of_stop():
    v = np.array([1, -1, 0, 1, 0, 0, 0, 0, 0, 0.0])
    assert time_of_stop(T, v) == 4.0
    assert time_of_stop(T, np.ones(10)) is None
    assert time_of_stop(T, np.zeros(10)) == 0.0


def test_compute_metrics_hand_values():
    pos = np.column_stack([np.linspace(2, 1, 10), np.ones(10)])  # straight to (1, 1)
    v = np.r_[np.ones(8), 0.0, 0.0]
    m = compute_metrics(T, pos, v, 1.0, np.array([1.0, 1.0]), radius=0.2)
    assert m.final_distance_m == 0.0
    assert m.time_to_source_s == 8.0  # 1/9 m at t = 8 is within 0.2, and stays 1 s >= 0.9 s
    assert m.stop_time_s == 8.0 and m.stopped and m.reached
    assert m.residual_oscillation_m == 0.0  # last 10 %: t >= 8.1, i.e. t = 9 only
    assert m.path_length_m == 1.0


def test_residual_oscillation_is_the_largest_distance_in_the_last_tenth():
    t = np.arange(20.0)
    d = np.r_[np.full(17, 0.05), 0.5, 0.3, 0.1]  # t >= 17.1: t = 18, 19
    pos = np.column_stack([1.0 + d, np.ones(20)])
    m = compute_metrics(t, pos, np.ones(20), 0.0, np.array([1.0, 1.0]))
    assert m.residual_oscillation_m == pytest.approx(0.3)
    assert not m.stopped and m.stop_time_s is None


def test_bad_radius():
    with pytest.raises(ValueError, match="radius"):
        compute_metrics(T, np.zeros((10, 2)), np.zeros(10), 0.0, np.zeros(2), radius=0.0)


def test_moves_reached():
    from sourceseek.sim.metrics import moves_reached

    t = np.arange(6.0)
    src = np.array([[0, 0], [0, 0], [1, 0], [1, 0], [2, 0], [2, 0]], dtype=float)
    pos = np.array([[0.5, 0], [0.05, 0], [0.5, 0], [0.6, 0], [1.9, 0], [2.0, 0]])
    assert moves_reached(t, pos, src, 0.1) == [True, False, True]
    assert moves_reached(t, pos, np.array([0.0, 0.0]), 0.1) == [True]  # a fixed source
