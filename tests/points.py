"""Point sets shared by the tests of the generated code.

The accuracy tests assert a worst case over these points, so the points must be the same doubles on every
machine and numpy version: they are built from the generator's integer and uniform draws (bit-stable across
platforms) with correctly rounded operations only (+, -, *, /, sqrt, ldexp).  numpy's transcendental ufuncs
(``10.0 ** x``, ``cos``, ``sin``) are avoided: on AVX-512 CPUs numpy dispatches them to SVML kernels that
differ from libm in the last bit, which once moved a worst case across a bound between two machines.
"""

from __future__ import annotations

import math

import numpy as np

_LOG2_10 = math.log2(10.0)


def decades(rng: np.random.Generator, lo: float, hi: float, size: int | tuple[int, ...] = ()) -> np.ndarray:
    """Log-uniform magnitudes in [10^lo, 10^hi): ``m 2^e``, e uniform over the binades inside, m in [1, 2).

    >>> v = decades(np.random.default_rng(0), -200, -1, 1000)
    >>> bool((v >= 1e-200).all() and (v < 0.1).all())
    True
    """
    e_lo, e_hi = math.ceil(lo * _LOG2_10), math.floor(hi * _LOG2_10)
    return np.ldexp(1.0 + rng.random(size), rng.integers(e_lo, e_hi, size))


def signs(rng: np.random.Generator, size: int | tuple[int, ...]) -> np.ndarray:
    """Random signs +-1.0."""
    return rng.choice([-1.0, 1.0], size)


def circle(rng: np.random.Generator, n: int) -> tuple[np.ndarray, np.ndarray]:
    """(cos phi, sin phi) of ``n`` random angles, as the rational parametrisation by t = tan(phi/2).

    >>> c, s = circle(np.random.default_rng(0), 500)
    >>> bool(np.allclose(c * c + s * s, 1.0, rtol=2e-15, atol=0))
    True
    """
    t = rng.uniform(-1.0, 1.0, n)  # phi in [-pi/2, pi/2]; the sign of cos covers the other half
    d = 1.0 + t * t
    return signs(rng, n) * (1.0 - t * t) / d, 2.0 * t / d


def cube(rng: np.random.Generator, shape: tuple[int, ...]) -> np.ndarray:
    """Uniform in [-1, 1)^d (a bit-stable stand-in for normal samples where only the spread matters)."""
    return rng.uniform(-1.0, 1.0, shape)


def directions(rng: np.random.Generator, n: int) -> np.ndarray:
    """``n`` random unit vectors (rows), uniform on the sphere (rejection from the cube).

    >>> d = directions(np.random.default_rng(0), 100)
    >>> d.shape, bool(np.allclose(np.linalg.norm(d, axis=1), 1.0))
    ((100, 3), True)
    """
    out: list[np.ndarray] = []
    while sum(len(v) for v in out) < n:
        v = cube(rng, (2 * n, 3))
        r2 = (v * v).sum(axis=1)
        v = v[(r2 > 1e-6) & (r2 <= 1.0)]
        out.append(v / np.sqrt((v * v).sum(axis=1))[:, None])
    return np.concatenate(out)[:n]
