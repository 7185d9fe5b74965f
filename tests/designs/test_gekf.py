"""The GEKF, equation by equation: K, the prediction, the update, the measurement model."""

import math

import numpy as np
import pytest
from scipy.integrate import quad, solve_ivp

from sourceseek import GekfEsc
from sourceseek.designs.estimators.gekf import gekf_predict, gekf_update
from sourceseek.designs.gekf_esc import _measurement_model

W, C_GAIN, H, OMEGA, A, DT = 120.0, 0.3, 1.0, 3.0, 0.8, 0.01


def K(w, dt):
    return 2.0 / math.sqrt(w) * math.sin(w * dt / 2.0)


def test_K_hand_value_and_limit():
    # K = (2 / sqrt 120) sin(0.6) = 0.182574 * 0.564642
    assert K(120.0, 0.01) == pytest.approx(0.1030891, rel=1e-6)
    # small w dt: K -> sqrt(w) dt
    assert K(120.0, 1e-6) == pytest.approx(math.sqrt(120.0) * 1e-6, rel=1e-9)
    # K is negative in the light experiment (w dt = 10 rad): fine, it is an integral
    assert K(100.0, 0.1) < 0


@pytest.mark.parametrize("t1", [0.0, 0.0137, 0.5, 3.3])
def test_K_is_the_exact_one_sample_dither_integral(t1):
    tm = t1 + DT / 2
    s, _ = quad(lambda t: math.sqrt(W) * math.sin(W * t), t1, t1 + DT, epsabs=1e-14)
    c, _ = quad(lambda t: math.sqrt(W) * math.cos(W * t), t1, t1 + DT, epsabs=1e-14)
    assert s == pytest.approx(K(W, DT) * math.sin(W * tm), abs=1e-12)
    assert c == pytest.approx(K(W, DT) * math.cos(W * tm), abs=1e-12)


def test_predict_euler_substeps_hand_computed():
    # A couples x1 <- x3, x2 <- x4. From P = I, Q = 0, two Euler steps of 0.05:
    # step 1: P13 = P31 = 0.05; step 2: P11 = 1 + 0.05 * 2 * 0.05 = 1.005, P13 = 0.1
    xi = np.array([1.0, 2.0, 0.5, -1.0, 7.0])
    P = np.eye(5)
    gekf_predict(xi, P, 0.1, 2, np.zeros(5))
    np.testing.assert_allclose(xi, [1.05, 1.9, 0.5, -1.0, 7.0])
    assert P[0, 0] == pytest.approx(1.005)
    assert P[0, 2] == pytest.approx(0.1)
    assert P[1, 1] == pytest.approx(1.005)
    assert P[4, 4] == 1.0
    np.testing.assert_array_equal(P, P.T)
    # with Q: each step adds h q on the diagonal
    P2 = np.zeros((5, 5))
    gekf_predict(np.zeros(5), P2, 0.1, 10, np.full(5, 0.5))
    assert P2[4, 4] == pytest.approx(0.05)


def test_update_hand_computed():
    xi = np.zeros(5)
    P = np.eye(5)
    C = np.array([1.0, 0.0, 0.0, 0.0, 0.0])
    var = gekf_update(xi, P, 2.0, C, 1.0, np.zeros(10))
    assert var == 2.0  # C P C^T + R
    assert xi[0] == pytest.approx(1.0)  # gain 1/2 times innovation 2
    assert P[0, 0] == pytest.approx(0.5)
    assert P[1, 1] == 1.0


@pytest.mark.parametrize("bad", [np.nan, np.inf])
def test_update_skips_non_finite_innovation(bad):
    xi, P = np.ones(5), np.eye(5)
    assert gekf_update(xi, P, bad, np.ones(5), 1.0, np.zeros(10)) == 0.0
    np.testing.assert_array_equal(xi, np.ones(5))
    np.testing.assert_array_equal(P, np.eye(5))


def _true_output_change(field, p1, th1, t1, y_out1):
    """Integrate the paper's closed loop exactly over one sample from (p1, th1, e1)."""
    e1 = (field.value(p1) - y_out1) / H

    def rhs(t, X):
        x, y, th, e = X
        fv = field.value((x, y))
        v = math.sqrt(W) * (C_GAIN * (fv - H * e) * math.sin(W * t) + A * math.cos(W * t))
        return [v * math.cos(th), v * math.sin(th), OMEGA, -H * e + fv]

    sol = solve_ivp(rhs, (t1, t1 + DT), [p1[0], p1[1], th1, e1], rtol=1e-12, atol=1e-14)
    x2, y2, _, e2 = sol.y[:, -1]
    return field.value((x2, y2)) - H * e2


def _cs(theta):
    """The heading as the measurement model takes it: its cosine and sine."""
    return math.cos(theta), math.sin(theta)


def _predicted(field, p1, th1, t1, y_out1, **options):
    ctrl = GekfEsc(objective_gain_exponent=0.0, **options)  # the law integrated above
    g = field.gradient(p1)
    xi = np.array([g[0], g[1], 0.0, 0.0, y_out1])
    return _measurement_model(ctrl.p, xi, DT, t1, *_cs(th1), A, 0.0, False, np.zeros(5))


T1S = np.linspace(0.1, 0.2, 7)


def test_measurement_model_predicts_the_true_one_step_output(paper_field):
    """With the true gradient in the states, h(X) matches the exact output change to second
    order: the neglected term is 1/2 d^T Hess d phi^2 <= 1/2 * 3 * ((c|y_out| + a) K)^2.
    """
    p1, th1, y_out1 = np.array([1.6, 1.4]), 0.7, 0.4
    bound = 0.5 * 3.0 * ((C_GAIN * y_out1 + A) * K(W, DT)) ** 2
    changes, errors = [], []
    for t1 in T1S:
        y2 = _true_output_change(paper_field, p1, th1, t1, y_out1)
        changes.append(abs(y2 - y_out1))
        errors.append(abs(_predicted(paper_field, p1, th1, t1, y_out1) - y2))
    assert max(errors) <= bound
    assert max(changes) > 5 * max(errors)  # the first-order signal is really there


def test_printed_pairing_mispredicts(paper_field):
    """The paper's printed pairing (f-term with K cos) is off by as much as the signal."""
    p1, th1, y_out1 = np.array([1.6, 1.4]), 0.7, 0.4
    errs = [
        abs(
            _predicted(paper_field, p1, th1, t1, y_out1, pairing="paper")
            - _true_output_change(paper_field, p1, th1, t1, y_out1)
        )
        for t1 in T1S
    ]
    assert max(errs) > 0.05


def test_drift_term_is_h_dt_y_out(paper_field):
    p1, th1, y_out1 = np.array([1.6, 1.4]), 0.7, 0.4
    with_drift = _predicted(paper_field, p1, th1, 0.1, y_out1)
    without = _predicted(paper_field, p1, th1, 0.1, y_out1, hpf_drift="paper")
    assert without - with_drift == pytest.approx(H * DT * y_out1, rel=1e-12)


def test_paper_parametrisation_is_the_same_model_when_consistent(paper_field):
    """The literal LBS-entry states, built from the true gradient, predict what the gradient
    states predict (away from the cos/sin singularities): the reparametrisation loses nothing.
    """
    p1, th1, y_out1, t1 = np.array([1.6, 1.4]), 0.7, 0.4, 0.13
    g = paper_field.gradient(p1)
    x1 = C_GAIN * A / 2 * g[0] * math.cos(th1) ** 2
    x2 = C_GAIN * A / 2 * g[1] * math.sin(th1) ** 2
    lit = GekfEsc(parametrisation="paper", objective_gain_exponent=0.0)
    hx_lit = _measurement_model(
        lit.p, np.array([x1, x2, 0, 0, y_out1]), DT, t1, *_cs(th1), A, 0.0, False, np.zeros(5)
    )
    assert hx_lit == pytest.approx(_predicted(paper_field, p1, th1, t1, y_out1), rel=1e-12)


def test_jacobian_matches_finite_differences(paper_field):
    ctrl = GekfEsc()
    xi = np.array([-0.6, -1.2, 0.1, 0.2, 0.4])
    C = np.zeros(5)
    args = (DT, 0.13, *_cs(0.7), A, 0.0, False)
    _measurement_model(ctrl.p, xi, *args, C)
    for i in range(5):
        e = np.zeros(5)
        e[i] = 1e-6
        fd = (
            _measurement_model(ctrl.p, xi + e, *args, np.zeros(5))
            - _measurement_model(ctrl.p, xi - e, *args, np.zeros(5))
        ) / 2e-6
        assert C[i] == pytest.approx(fd, abs=1e-8)


def test_objective_gain_scales_with_the_amplitude():
    """C (a / a0)^kappa: with c = 0.3, a0 = 1, a = 0.25, kappa = 1/2 the gain is 0.15; kappa = 0
    gives c for any amplitude, a NaN one included.
    """
    from sourceseek.designs.gekf_design import objective_gain

    assert objective_gain(GekfEsc(objective_gain_exponent=0.5).p, 0.25) == pytest.approx(0.15)
    assert objective_gain(GekfEsc(objective_gain_exponent=0.0).p, 0.25) == 0.3
    assert objective_gain(GekfEsc(objective_gain_exponent=0.0).p, math.nan) == 0.3
    assert objective_gain(GekfEsc(objective_gain_exponent=1.0).p, 0.25) == pytest.approx(0.075)


def test_closed_form_prediction_equals_the_euler_substeps():
    """The closed form sums Algorithm 1's N Euler steps of X' = A X, P' = A P + P A^T + Q."""
    from sourceseek.designs.estimators.gekf import gekf_predict

    A = np.zeros((5, 5))
    A[0, 2] = A[1, 3] = 1.0
    rng = np.random.default_rng(1)
    for _ in range(50):
        m = rng.standard_normal((5, 5))
        P = m @ m.T + np.eye(5)
        xi, q = rng.standard_normal(5), rng.uniform(0.0, 1.0, 5)
        n, dt = int(rng.integers(1, 40)), float(rng.uniform(0.001, 1.0))
        x_ref, P_ref = xi.copy(), P.copy()
        for _ in range(n):
            h = dt / n
            x_ref = x_ref + h * A @ x_ref
            P_ref = P_ref + h * (A @ P_ref + P_ref @ A.T + np.diag(q))
        gekf_predict(xi, P, dt, n, q)
        np.testing.assert_allclose(P, P_ref, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(xi, x_ref, rtol=1e-12, atol=1e-12)
        assert np.array_equal(P, P.T)
