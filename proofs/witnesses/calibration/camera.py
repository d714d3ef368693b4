"""The camera model: ``K``, projection, lifting to the sphere, line-image conics, Sampson distances."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from .inputs import Array


def camera_matrix(cx: float, cy: float, g: float, aspect: float = 1.0, skew: float = 0.0) -> Array:
    """``K = [[g, skew g, c_x], [0, aspect g, c_y], [0, 0, 1]]``."""
    return np.array([[g, skew * g, cx], [0.0, aspect * g, cy], [0.0, 0.0, 1.0]])


def project(X: ArrayLike, l: float, K: Array) -> Array:
    """Pixel images ``K (x_n, 1)``, ``x_n = (X_x, X_y) / (l |X| - X_z)``, of scene points ``X`` (k, 3)."""
    X = np.atleast_2d(np.asarray(X, dtype=float))
    den = l * np.linalg.norm(X, axis=1) - X[:, 2]
    xn = X[:, :2] / den[:, None]
    return xn @ K[:2, :2].T + K[:2, 2]


def lift(q: ArrayLike, l: float, K: Array) -> Array:
    """Unit-sphere points with pixel images ``q`` (the branch in front of ``(0, 0, l)``).

    ``x_n = K^-1 q``, ``t = (l + sqrt(1 + |x_n|^2 (1 - l^2))) / (1 + |x_n|^2)``, ``X = (t x_n, l - t)``.
    """
    q = np.atleast_2d(np.asarray(q, dtype=float))
    Ki = np.linalg.inv(K)
    xn = q @ Ki[:2, :2].T + Ki[:2, 2]
    r2 = (xn**2).sum(axis=1)
    t = (l + np.sqrt(1 + r2 * (1 - l * l))) / (1 + r2)
    return np.column_stack([t[:, None] * xn, l - t])


def line_image_conics(normals: ArrayLike, l: float, K: Array) -> Array:
    """Pixel conics ``K^-T C_n K^-1`` of the unit normals (N, 3) -> (N, 3, 3) (see the module docstring)."""
    n = np.atleast_2d(np.asarray(normals, dtype=float))
    nx, ny, nz = n[:, 0], n[:, 1], n[:, 2]
    N = len(n)
    if l == 1.0:
        C = np.zeros((N, 3, 3))
        C[:, 0, 0] = C[:, 1, 1] = nz
        C[:, 2, 2] = -nz
        C[:, 0, 2] = C[:, 2, 0] = nx
        C[:, 1, 2] = C[:, 2, 1] = ny
    else:
        L = np.column_stack([nx, ny, -nz])
        e3 = np.zeros((N, 3))
        e3[:, 2] = 1
        C = (l * l - 1) * np.einsum("ni,nj->nij", L, L)
        C += (l * l * nz)[:, None, None] * (np.einsum("ni,nj->nij", e3, L) + np.einsum("ni,nj->nij", L, e3))
        C += (l * l * nz * nz)[:, None, None] * np.eye(3)
    Ki = np.linalg.inv(K)
    return np.einsum("ji,njk,kl->nil", Ki, C, Ki)


def sampson_distances(C: Array, q: Array) -> Array:
    """First-order geometric distances of the points ``q`` (k, 2) to the conics ``C`` (k, 3, 3).

    ``e = h^T C h / |2 (C h)_{1,2}|``, ``h = (q, 1)``; for a circle ``(rho^2 - r^2) / (2 rho)``.
    """
    h = np.column_stack([q, np.ones(len(q))])
    Ch = np.einsum("kij,kj->ki", C, h)
    val = np.einsum("ki,ki->k", h, Ch)
    grad = 2 * np.hypot(Ch[:, 0], Ch[:, 1])
    return val / np.maximum(grad, 1e-300)
