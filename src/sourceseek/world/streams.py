"""Counter-based random draws for the compiled kernels: draw ``i`` of a stream is a pure function
of the stream's key and ``i``, so a kernel draws exactly what it needs where it needs it.

A lidar needs hundreds of thousands of standard normal draws a run (360 beams, 5 scans a
second); drawn up front by numpy they cost as much as the rest of the run. Here a draw is the
SplitMix64 finaliser of ``key + i * golden`` (Steele, Lea and Flood, "Fast splittable
pseudorandom number generators", 2014: the mixer of ``java.util.SplittableRandom``, which
passes BigCrush), its top 53 bits a uniform in (0, 1), and the normal is its inverse CDF:
inside the central 97 % from a table of 4096 quantiles, linearly interpolated (within 1.1e-5
of a standard deviation), and in the tails by Wichura's AS 241 (``PPND16``, accurate to about
1e-16), both checked against ``scipy.special.ndtri`` in the tests. A draw then costs a few
nanoseconds, a tenth of numpy's. Same key, same draws, in any order and on any thread. Where
the noise is rounded far coarser than that (a lidar's millimetres), :func:`coarse_normals` makes
four normals of each draw, 16 bits each, by one look-up.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.special import ndtri

from .._jit import kernel

GOLDEN = np.uint64(0x9E3779B97F4A7C15)
_M1 = np.uint64(0xBF58476D1CE4E5B9)
_M2 = np.uint64(0x94D049BB133111EB)
_S30, _S27, _S31, _S11 = np.uint64(30), np.uint64(27), np.uint64(31), np.uint64(11)
_ULP = 1.0 / 9007199254740992.0  # 2**-53

# AS 241 (PPND16): rational approximations of the normal quantile in three regions
_A = (
    3.3871328727963666080e0,
    1.3314166789178437745e2,
    1.9715909503065514427e3,
    1.3731693765509461125e4,
    4.5921953931549871457e4,
    6.7265770927008700853e4,
    3.3430575583588128105e4,
    2.5090809287301226727e3,
)
_B = (
    1.0,
    4.2313330701600911252e1,
    6.8718700749205790830e2,
    5.3941960214247511077e3,
    2.1213794301586595867e4,
    3.9307895800092710610e4,
    2.8729085735721942674e4,
    5.2264952788528545610e3,
)
_C = (
    1.42343711074968357734e0,
    4.63033784615654529590e0,
    5.76949722146069140550e0,
    3.64784832476320460504e0,
    1.27045825245236838258e0,
    2.41780725177450611770e-1,
    2.27238449892691845833e-2,
    7.74545014278341407640e-4,
)
_D = (
    1.0,
    2.05319162663775882187e0,
    1.67638483018380384940e0,
    6.89767334985100004550e-1,
    1.48103976427480074590e-1,
    1.51986665636164571966e-2,
    5.47593808499534494600e-4,
    1.05075007164441684324e-9,
)
_E = (
    6.65790464350110377720e0,
    5.46378491116411436990e0,
    1.78482653991729133580e0,
    2.96560571828504891230e-1,
    2.65321895265761230930e-2,
    1.24266094738807843860e-3,
    2.71155556874348757815e-5,
    2.01033439929228813265e-7,
)
_F = (
    1.0,
    5.99832206555887937690e-1,
    1.36929880922735805310e-1,
    1.48753612908506148525e-2,
    7.86869131145613259100e-4,
    1.84631831751005468180e-5,
    1.42151175831644588870e-7,
    2.04426310338993978564e-15,
)


@kernel
def _poly(c: tuple, x: float) -> float:
    return c[0] + x * (
        c[1] + x * (c[2] + x * (c[3] + x * (c[4] + x * (c[5] + x * (c[6] + x * c[7])))))
    )


@kernel
def normal_quantile(p: float) -> float:
    """The standard normal's inverse CDF at ``p`` in (0, 1) (AS 241)."""
    q = p - 0.5
    if abs(q) <= 0.425:
        r = 0.180625 - q * q
        return q * _poly(_A, r) / _poly(_B, r)
    r = math.sqrt(-math.log(p if q < 0.0 else 1.0 - p))
    if r <= 5.0:
        v = _poly(_C, r - 1.6) / _poly(_D, r - 1.6)
    else:
        v = _poly(_E, r - 5.0) / _poly(_F, r - 5.0)
    return -v if q < 0.0 else v


TABLE_SIZE = 4096
_TABLE = ndtri(np.arange(TABLE_SIZE + 1) / TABLE_SIZE)  # (its ends, +-inf, are never read)
_TAIL = TABLE_SIZE // 64  # below 1/64 and above 63/64 the curvature needs the exact quantile


@kernel
def fast_normal_quantile(p: float) -> float:
    """The standard normal's inverse CDF at ``p`` in (0, 1): interpolated in the table inside
    ``[1/64, 63/64]``, exact (AS 241) outside.
    """
    x = p * TABLE_SIZE
    i = int(x)
    if i < _TAIL or i >= TABLE_SIZE - _TAIL:
        return normal_quantile(p)
    return _TABLE[i] + (_TABLE[i + 1] - _TABLE[i]) * (x - i)


@kernel
def _mix(z: np.uint64) -> np.uint64:
    z = (z ^ (z >> _S30)) * _M1
    z = (z ^ (z >> _S27)) * _M2
    return z ^ (z >> _S31)


@kernel
def uniform(key: np.uint64, i: int) -> float:
    """Draw ``i`` of the stream ``key``: a uniform in (0, 1), never 0 or 1."""
    z = _mix(key + np.uint64(i + 1) * GOLDEN)
    return ((z >> _S11) + 0.5) * _ULP


COARSE_BITS = 16
# the normal quantile at the centre of each of 2**16 equal slices of probability: a draw of 16
# bits is one look-up (its tails end at 4.3 standard deviations, its steps are 4e-5 of one
# near the centre): four draws from each 64 bits, for noise that is rounded coarser anyway
_COARSE = ndtri((np.arange(2**COARSE_BITS) + 0.5) / 2**COARSE_BITS).astype(np.float32)
_M16 = np.uint64(0xFFFF)
_S16, _S32, _S48 = np.uint64(16), np.uint64(32), np.uint64(48)


@kernel
def coarse_normals(key: np.uint64, i: int) -> tuple[float, float, float, float]:
    """Four standard normals from draw ``i`` of the stream ``key``, each from 16 of its bits
    (the quantile of the slice of probability they name: ``_COARSE``).
    """
    z = _mix(key + np.uint64(i + 1) * GOLDEN)
    return (
        float(_COARSE[z & _M16]),
        float(_COARSE[(z >> _S16) & _M16]),
        float(_COARSE[(z >> _S32) & _M16]),
        float(_COARSE[z >> _S48]),
    )


@kernel
def normal(key: np.uint64, i: int) -> float:
    """Draw ``i`` of the stream ``key``: a standard normal."""
    return fast_normal_quantile(uniform(key, i))


def stream_key(seed: int, stream: int) -> np.uint64:
    """The key of stream ``stream`` of run ``seed`` (numpy's seed sequence spreads the bits)."""
    state = np.random.SeedSequence([seed, stream]).generate_state(1, np.uint64)
    return np.uint64(state[0])


def key_halves(key: np.uint64) -> tuple[float, float]:
    """A key as two floats (exact: 32 bits each), for a settings array of floats."""
    k = int(key)
    return float(k >> 32), float(k & 0xFFFFFFFF)


@kernel
def key_of(hi: float, lo: float) -> np.uint64:
    """The key from :func:`key_halves`."""
    return (np.uint64(hi) << np.uint64(32)) | np.uint64(lo)
