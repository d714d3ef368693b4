"""Circle fits (Kasa, Pratt, geometric) and the Taubin fit of a general conic."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from .inputs import Array, _as_points, _check_not_collinear
from .lm import _levenberg_marquardt


@dataclass(frozen=True)
class Circle:
    """The circle ``|q - (cx, cy)| = r``; ``rms`` is the RMS geometric distance of the fitted points."""

    cx: float
    cy: float
    r: float
    rms: float = float("nan")

    @property
    def centre(self) -> Array:
        return np.array([self.cx, self.cy])

    def matrix(self) -> Array:
        """Symmetric 3x3 matrix ``C`` with ``(q, 1) C (q, 1)^T = |q - d|^2 - r^2``."""
        return np.array(
            [
                [1.0, 0.0, -self.cx],
                [0.0, 1.0, -self.cy],
                [-self.cx, -self.cy, self.cx**2 + self.cy**2 - self.r**2],
            ]
        )


def _circle_rms(P: Array, cx: float, cy: float, r: float) -> float:
    return float(np.sqrt(np.mean((np.hypot(P[:, 0] - cx, P[:, 1] - cy) - r) ** 2)))


def _circle_from_algebraic(A: float, B: float, C: float, D: float, what: str) -> tuple[float, float, float]:
    """Circle ``A |q|^2 + B x + C y + D = 0`` -> (centre, radius)."""
    if abs(A) < 1e-12 * max(abs(B), abs(C), abs(D), 1e-300):
        raise ValueError(f"{what}: degenerate circle fit (the fitted 'circle' is a straight line)")
    cx, cy = -B / (2 * A), -C / (2 * A)
    r2 = (B * B + C * C - 4 * A * D) / (4 * A * A)
    if not r2 > 0:
        raise ValueError(f"{what}: degenerate circle fit (radius^2 = {r2:.3g})")
    return cx, cy, math.sqrt(r2)


def fit_circle_kasa(points: ArrayLike) -> Circle:
    """Kasa fit: minimise ``sum (|q_i|^2 + B x_i + C y_i + D)^2`` (linear least squares).

    Exact on exact data; biased towards small radii on short noisy arcs (use :func:`fit_circle_pratt`).
    """
    P = _as_points(points, "circle fit", 3)
    mean, rms = _check_not_collinear(P, "circle fit")
    Z = (P - mean) / rms
    M = np.column_stack([Z[:, 0], Z[:, 1], np.ones(len(Z))])
    sol, *_ = np.linalg.lstsq(M, -(Z**2).sum(axis=1), rcond=None)
    cx, cy, r = _circle_from_algebraic(1.0, sol[0], sol[1], sol[2], "Kasa circle fit")
    cx, cy, r = mean[0] + rms * cx, mean[1] + rms * cy, rms * r
    return Circle(cx, cy, r, _circle_rms(P, cx, cy, r))


def fit_circle_pratt(points: ArrayLike) -> Circle:
    """Pratt fit: minimise ``sum (A |q_i|^2 + B x_i + C y_i + D)^2`` subject to ``B^2 + C^2 - 4AD = 1``.

    The generalised eigenvector of ``(Z^T Z, N)`` with the smallest non-negative eigenvalue
    (``N`` the matrix of the constraint); exact on exact data, nearly unbiased for short arcs.
    """
    P = _as_points(points, "circle fit", 3)
    mean, rms = _check_not_collinear(P, "circle fit")
    Z = (P - mean) / rms
    W = np.column_stack([(Z**2).sum(axis=1), Z[:, 0], Z[:, 1], np.ones(len(Z))])
    M = W.T @ W / len(W)
    Ninv = np.array([[0, 0, 0, -0.5], [0, 1, 0, 0], [0, 0, 1, 0], [-0.5, 0, 0, 0]])
    vals, vecs = np.linalg.eig(Ninv @ M)
    vals, vecs = vals.real, vecs.real
    scale = max(abs(vals).max(), 1e-300)
    ok = np.flatnonzero(vals >= -1e-10 * scale)
    if len(ok) == 0:
        raise ValueError("Pratt circle fit: no admissible eigenvector (degenerate point set)")
    j = ok[np.argmin(vals[ok])]
    A, B, C, D = vecs[:, j]
    cx, cy, r = _circle_from_algebraic(A, B, C, D, "Pratt circle fit")
    cx, cy, r = mean[0] + rms * cx, mean[1] + rms * cy, rms * r
    return Circle(cx, cy, r, _circle_rms(P, cx, cy, r))


def refine_circle(points: ArrayLike, circle: Circle, iterations: int = 50) -> Circle:
    """Geometric fit: minimise ``sum (|q_i - d| - r)^2`` by Levenberg-Marquardt from ``circle``."""
    P = _as_points(points, "circle fit", 3)
    x = np.array([circle.cx, circle.cy, circle.r])

    def res(v: Array) -> Array:
        return np.hypot(P[:, 0] - v[0], P[:, 1] - v[1]) - v[2]

    def jac(v: Array) -> Array:
        rho = np.maximum(np.hypot(P[:, 0] - v[0], P[:, 1] - v[1]), 1e-300)
        return np.column_stack([-(P[:, 0] - v[0]) / rho, -(P[:, 1] - v[1]) / rho, -np.ones(len(P))])

    x, _ = _levenberg_marquardt(res, x, jac, iterations=iterations)
    if not (np.all(np.isfinite(x)) and x[2] > 0):
        raise ValueError("geometric circle fit diverged")
    return Circle(float(x[0]), float(x[1]), float(abs(x[2])), _circle_rms(P, x[0], x[1], abs(x[2])))


def fit_circle(points: ArrayLike, method: str = "pratt", geometric: bool = True) -> Circle:
    """Algebraic fit (``"kasa"`` or ``"pratt"``), optionally refined geometrically."""
    if method == "kasa":
        c = fit_circle_kasa(points)
    elif method == "pratt":
        c = fit_circle_pratt(points)
    else:
        raise ValueError(f"unknown circle fit method {method!r} (use 'kasa' or 'pratt')")
    return refine_circle(points, c) if geometric else c


def fit_conic(points: ArrayLike) -> Array:
    """Taubin fit of a general conic: symmetric 3x3 ``C`` (Frobenius norm 1) with ``(q,1) C (q,1)^T ~ 0``.

    Minimises ``sum (z_i . a)^2 / sum |grad (z_i . a)|^2`` over the 6 coefficients ``a`` (``z = (x^2, xy,
    y^2, x, y, 1)``) after centring and scaling the points; exact on exact data.
    """
    P = _as_points(points, "conic fit", 5)
    mean, rms = _check_not_collinear(P, "conic fit")
    Z = (P - mean) / rms
    x, y = Z[:, 0], Z[:, 1]
    one, zero = np.ones_like(x), np.zeros_like(x)
    D = np.column_stack([x * x, x * y, y * y, x, y, one])
    Dx = np.column_stack([2 * x, y, zero, one, zero, zero])
    Dy = np.column_stack([zero, x, 2 * y, zero, one, zero])
    M = D.T @ D / len(D)
    N = (Dx.T @ Dx + Dy.T @ Dy) / len(D)
    # eliminate the constant term (N has no weight on it): a6 = -m.a' / M66
    M11, m6, M66 = M[:5, :5], M[:5, 5], M[5, 5]
    Mr = M11 - np.outer(m6, m6) / M66
    N11 = N[:5, :5]
    try:
        G = np.linalg.cholesky(N11)
    except np.linalg.LinAlgError:
        raise ValueError("conic fit: degenerate point configuration") from None
    Gi = np.linalg.inv(G)
    w, V = np.linalg.eigh(Gi @ Mr @ Gi.T)
    a5 = Gi.T @ V[:, 0]
    a = np.append(a5, -(m6 @ a5) / M66)
    Cn = np.array([[a[0], a[1] / 2, a[3] / 2], [a[1] / 2, a[2], a[4] / 2], [a[3] / 2, a[4] / 2, a[5]]])
    T = np.array([[1 / rms, 0, -mean[0] / rms], [0, 1 / rms, -mean[1] / rms], [0, 0, 1]])
    C = T.T @ Cn @ T
    return C / np.linalg.norm(C)
