"""The camera model: ``K``, projection, lifting to the sphere, line-image conics, distances to them."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from .inputs import Array, NotVisibleError


def camera_matrix(cx: float, cy: float, g: float, aspect: float = 1.0, skew: float = 0.0) -> Array:
    """``K = [[g, skew g, c_x], [0, aspect g, c_y], [0, 0, 1]]``."""
    return np.array([[g, skew * g, cx], [0.0, aspect * g, cy], [0.0, 0.0, 1.0]])


def project(X: ArrayLike, l: float, K: Array) -> Array:
    """Pixel images ``K (x_n, 1)``, ``x_n = (X_x, X_y) / (l |X| - X_z)``, of scene points ``X`` (k, 3).

    :class:`.inputs.NotVisibleError` for a point with ``X_z >= l |X|`` (on or behind the projection centre
    ``(0, 0, l)`` of the sphere model: the image would be at infinity or on the other branch of a line
    image, which no calibration here models; for ``l = 1`` only the points straight up the axis).
    """
    X = np.atleast_2d(np.asarray(X, dtype=float))
    den = l * np.linalg.norm(X, axis=1) - X[:, 2]
    bad = ~(den > 0)
    if np.any(bad):
        i = int(np.flatnonzero(bad)[0])
        raise NotVisibleError(
            f"project: {int(bad.sum())} scene point(s) the mirror cannot see (X_z >= l |X| with l = {l:g}, "
            f"e.g. X = {X[i].round(6).tolist()}): on or behind the projection centre of the sphere model"
        )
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


def lift_distances(q: Array, normals: Array, l: float, K: Array, normal_gradient: bool = False):
    """First-order pixel distances of the points ``q`` (k, 2) to the *visible* part of their line images.

    ``phi(q) = lift(q) . n`` (the sine of the angle of the lifted point from the great circle of the unit
    normal ``n``, one per point: ``normals`` (k, 3)) and the distance ``phi / |grad_q phi|``. Unlike the
    Sampson distance to the conic it is smooth where the conic degenerates (``n_z = 0``, ``l < 1``: a
    double line) and it never accepts a point on the branch of the conic that is the image of the part
    of the great circle behind the projection centre (``lift`` takes the front point).
    With ``normal_gradient`` also the derivatives (k, 3) of each distance with respect to its normal.
    """
    Ki = np.linalg.inv(K)
    A = Ki[:2, :2]
    xn = q @ A.T + Ki[:2, 2]
    r2 = (xn**2).sum(axis=1)
    with np.errstate(invalid="ignore"):  # l > 1 (a step of the refinement): NaN, the step is refused
        w = np.sqrt(1 + r2 * (1 - l * l))
    t = (l + w) / (1 + r2)
    dt = ((1 - l * l) / (2 * w) * (1 + r2) - (l + w)) / (1 + r2) ** 2  # dt / d(r^2)
    nxy, nz = normals[:, :2], normals[:, 2]
    u = (xn * nxy).sum(axis=1) - nz
    phi = t * u + l * nz
    grad_xn = t[:, None] * nxy + (u * dt * 2)[:, None] * xn
    grad_q = grad_xn @ A
    G = np.maximum(np.hypot(grad_q[:, 0], grad_q[:, 1]), 1e-300)
    d = phi / G
    if not normal_gradient:
        return d
    # d phi / dn = lift(q); dG / dn through grad_xn = t n_xy + 2 u dt x_n (u = x_n . n_xy - n_z)
    X = np.column_stack([t[:, None] * xn, l - t])
    v = (grad_q @ A.T) / G[:, None]  # dG / d grad_xn
    vx = (v * xn).sum(axis=1)
    dG = np.column_stack([t[:, None] * v + (2 * dt * vx)[:, None] * xn, -2 * dt * vx])
    return d, X / G[:, None] - (phi / G**2)[:, None] * dG
