import numpy as np
import pytest

from sourceseek import ParameterError, QuadraticField


def test_paper_objective_hand_values(paper_field):
    # f = 10 - (x-1)^2/2 - 3 (y-1)^2/2
    assert paper_field.value((1.0, 1.0)) == 10.0
    assert paper_field.value((2.0, 2.0)) == pytest.approx(8.0)
    assert paper_field.value((0.0, 3.0)) == pytest.approx(10 - 0.5 - 6.0)
    np.testing.assert_allclose(paper_field.gradient((2.0, 2.0)), [-1.0, -3.0])
    np.testing.assert_array_equal(paper_field.source_position(), [1.0, 1.0])


def test_vectorised_value_matches_pointwise(paper_field):
    pts = np.random.default_rng(1).uniform(-2, 4, size=(50, 2))
    many = paper_field.value(pts)
    assert many.shape == (50,)
    np.testing.assert_allclose(many, [paper_field.value(p) for p in pts], rtol=0, atol=1e-12)


def test_gradient_matches_finite_differences(paper_field):
    p = np.array([0.3, 1.7])
    eps = 1e-6
    fd = [
        (paper_field.value(p + eps * e) - paper_field.value(p - eps * e)) / (2 * eps)
        for e in np.eye(2)
    ]
    np.testing.assert_allclose(paper_field.gradient(p), fd, atol=1e-6)


def test_full_hessian_cross_term():
    f = QuadraticField(peak=1.0, center=(0, 0), curvature=[[2.0, 0.5], [0.5, 1.0]])
    # 1 - (2 x^2 + 2 * 0.5 x y + y^2) / 2 at (1, 1) = 1 - 4 / 2
    assert f.value((1.0, 1.0)) == pytest.approx(-1.0)


@pytest.mark.parametrize("curv", [(1.0, -1.0), (0.0, 1.0), [[1, 2], [2, 1]], [[1, 0.1], [0, 1]]])
def test_curvature_must_be_positive_definite_and_symmetric(curv):
    with pytest.raises(ParameterError, match="curvature"):
        QuadraticField(curvature=curv)


def test_bad_center_names_parameter():
    with pytest.raises(ParameterError, match="center"):
        QuadraticField(center=(np.nan, 0.0))


def test_bad_point_shape():
    with pytest.raises(ValueError, match="shape"):
        QuadraticField().value(np.zeros((3, 3)))
