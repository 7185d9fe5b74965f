"""The safety layer's exact two-input QP: hand-solved cases, and a well-kept solver (DAQP, through
qpsolvers) on random instances, feasible and not.
"""

import math

import numpy as np
import pytest

from sourceseek.safety.qp import QP_INFEASIBLE, QP_OK, nearest

qpsolvers = pytest.importorskip("qpsolvers", reason="the [test] extra's qpsolvers checks the QP")


def test_a_feasible_reference_is_its_own_answer():
    assert nearest(np.array([[1.0, 0.0]]), np.array([-1.0]), (0.5, 0.3)) == (0.5, 0.3, QP_OK)


def test_one_half_plane_projects_onto_its_line():
    # x + y >= 2 from the origin: (1, 1)
    u1, u2, status = nearest(np.array([[1.0, 1.0]]), np.array([2.0]), (0.0, 0.0))
    assert status == QP_OK and (u1, u2) == pytest.approx((1.0, 1.0), abs=1e-12)


def test_a_corner_of_two_half_planes():
    # x >= 1 and y >= 2 from the origin: the corner (1, 2); a third, slack, changes nothing
    a = np.array([[1.0, 0.0], [0.0, 1.0], [1.0, 1.0]])
    u1, u2, status = nearest(a, np.array([1.0, 2.0, 0.0]), (0.0, 0.0))
    assert status == QP_OK and (u1, u2) == pytest.approx((1.0, 2.0), abs=1e-12)


def test_a_constraint_dropped_on_the_way():
    # y >= x - 1 and y <= -x + 1 from (3, 0): the corner (1, 0)
    a = np.array([[-1.0, 1.0], [-1.0, -1.0]])
    u1, u2, status = nearest(a, np.array([-1.0, -1.0]), (3.0, 0.0))
    assert status == QP_OK and (u1, u2) == pytest.approx((1.0, 0.0), abs=1e-12)


def test_contradictory_half_planes_are_infeasible():
    a = np.array([[1.0, 0.0], [-1.0, 0.0]])  # x >= 1 and x <= -1
    assert nearest(a, np.array([1.0, 1.0]), (0.0, 0.0))[2] == QP_INFEASIBLE
    assert nearest(np.zeros((1, 2)), np.array([0.5]), (0.0, 0.0))[2] == QP_INFEASIBLE


@pytest.mark.parametrize("seed", range(4))
def test_the_solver_agrees_with_daqp_on_random_programs(seed):
    rng = np.random.default_rng(seed)
    solved = infeasible = 0
    for trial in range(500):
        m = int(rng.integers(1, 60))
        a = rng.normal(size=(m, 2)) * rng.choice([0.01, 1.0, 100.0], size=(m, 1))
        if trial % 5:  # feasible: a point inside, some constraints through it (degenerate)
            inside = rng.normal(size=2)
            c = a @ inside - np.abs(rng.normal(size=m)) * rng.choice([0.0, 0.1, 1.0], size=m)
        else:
            c = rng.normal(size=m) * 3
        ref = rng.normal(size=2) * 3
        u1, u2, status = nearest(a, c, ref)
        # the same program with unit rows: DAQP's tolerance is on the rows as given, so a row
        # scaled by 0.01 would be met only to within 1e-4 of its length
        n = np.hypot(a[:, 0], a[:, 1])[:, None]
        x = qpsolvers.solve_qp(np.eye(2), -ref, G=-a / n, h=-c / n[:, 0], solver="daqp")
        if x is None:
            infeasible += 1
            assert status == QP_INFEASIBLE
            continue
        solved += 1
        assert status == QP_OK
        # feasible, no farther than DAQP's answer (give or take what DAQP's own answer
        # violates: to 1e-6 where nearly parallel rows make the corner uncertain), and at it
        assert np.all((a @ [u1, u2] - c) / n[:, 0] >= -1e-9)  # (the solver's tolerance)
        theirs = max(0.0, -float(np.min((a @ x - c) / n[:, 0])))
        assert math.dist((u1, u2), ref) <= math.dist(x, ref) + 1e-9 + 10 * theirs
        assert math.hypot(u1 - x[0], u2 - x[1]) <= 1e-5
    assert solved > 300 and infeasible > 10  # both kinds were tried


def test_the_python_source_gives_the_compiled_answers():
    # the kernel's own Python (what coverage sees; numba compiles the same lines)
    from sourceseek.safety.qp import nearest_in_polygon

    rng = np.random.default_rng(7)
    for _ in range(50):
        m = int(rng.integers(1, 12))
        a = rng.normal(size=(m, 2))
        c = a @ rng.normal(size=2) - np.abs(rng.normal(size=m))
        ax, ay = np.ascontiguousarray(a[:, 0]), np.ascontiguousarray(a[:, 1])
        norm = np.hypot(ax, ay)
        ref = tuple(rng.normal(size=2) * 3)
        compiled = nearest_in_polygon(ax, ay, c, norm, m, *ref)
        python = nearest_in_polygon.py_func(ax, ay, c, norm, m, *ref)
        assert python[2:] == compiled[2:]
        assert python[:2] == pytest.approx(compiled[:2], abs=1e-12)
