"""The kernels' counter-based normal draws, against scipy: the quantile function, the
distribution of the draws, their independence of order.
"""

from __future__ import annotations

import numba
import numpy as np
import pytest
from scipy import stats
from scipy.special import ndtr, ndtri

from sourceseek.world.streams import (
    coarse_normals,
    fast_normal_quantile,
    key_halves,
    key_of,
    normal,
    normal_quantile,
    stream_key,
    uniform,
)


def test_the_exact_quantile_is_scipys_to_rounding():
    p = np.concatenate([np.random.default_rng(0).random(20000), [1e-300, 1e-20, 1e-9, 0.975]])
    got = np.array([normal_quantile(v) for v in p])
    np.testing.assert_allclose(got, ndtri(p), rtol=1e-14, atol=1e-14)


def test_the_tabled_quantile_is_within_its_stated_error():
    p = np.linspace(1e-6, 1 - 1e-6, 200_001)
    got = np.array([fast_normal_quantile(v) for v in p])
    err = np.abs(got - ndtri(p))
    assert err.max() < 1.1e-5  # the module's stated bound
    assert err.max() > 1e-7  # (and the table is what is used inside: not the exact branch)


@numba.njit
def _draws(key, n):
    out = np.empty(n)
    for i in range(n):
        out[i] = normal(key, i)
    return out


def test_draws_are_standard_normal_and_independent():
    z = _draws(stream_key(3, 1), 200_000)
    assert stats.kstest(z, "norm").pvalue > 1e-3
    assert abs(z.mean()) < 4 / np.sqrt(z.size)
    assert z.std() == pytest.approx(1.0, abs=0.01)
    assert abs(np.corrcoef(z[:-1], z[1:])[0, 1]) < 0.01  # neighbours uncorrelated


def test_a_draw_depends_only_on_its_key_and_index():
    key = stream_key(5, 2)
    assert normal(key, 12345) == _draws(key, 12346)[-1]
    assert uniform(key, 7) != uniform(stream_key(6, 2), 7)
    assert 0.0 < uniform(key, 0) < 1.0
    assert key_of(*key_halves(key)) == key


@numba.njit
def _coarse(key, n):
    out = np.empty(4 * n)
    for i in range(n):
        a, b, c, d = coarse_normals(key, i)
        out[4 * i], out[4 * i + 1], out[4 * i + 2], out[4 * i + 3] = a, b, c, d
    return out


def test_coarse_draws_are_the_quantiles_of_their_slices_and_normal():
    z = _coarse(stream_key(4, 1), 50_000)
    # every value is the quantile of the centre of one of 2**16 slices of probability
    slices = np.round(ndtr(z.astype(np.float64)) * 2**16 - 0.5)
    np.testing.assert_allclose(z, ndtri((slices + 0.5) / 2**16), rtol=1e-6, atol=1e-6)
    assert stats.kstest(z, "norm").pvalue > 1e-3
    assert z.std() == pytest.approx(1.0, abs=0.01) and abs(z.max()) < 4.4
    assert abs(np.corrcoef(z[0::4], z[1::4])[0, 1]) < 0.02  # the four of a draw: independent
