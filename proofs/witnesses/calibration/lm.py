"""Levenberg-Marquardt (dense; the Jacobian by central differences with grouped line columns), the joint
model of all line images of one camera, and the Gauss-Newton covariance."""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from .camera import camera_matrix, line_image_conics, sampson_distances
from .inputs import Array


def _levenberg_marquardt(
    fun: Callable[[Array], Array],
    x0: Array,
    jac: Callable[[Array], Array],
    iterations: int = 100,
    ftol: float = 1e-15,
    xtol: float = 1e-14,
) -> tuple[Array, Array]:
    """Minimise ``|fun(x)|^2``; returns ``(x, J(x))``."""
    x = np.array(x0, dtype=float)
    r = fun(x)
    cost = float(r @ r)
    lam = 1e-3
    J = jac(x)
    for _ in range(iterations):
        A = J.T @ J
        gvec = J.T @ r
        d = np.diag(A).copy()
        d[d <= 0] = 1.0
        improved = False
        while lam < 1e16:
            try:
                dx = -np.linalg.solve(A + lam * np.diag(d), gvec)
            except np.linalg.LinAlgError:
                lam *= 10
                continue
            r_new = fun(x + dx)
            c_new = float(r_new @ r_new) if np.all(np.isfinite(r_new)) else math.inf
            if c_new <= cost:
                improved = True
                break
            lam *= 10
        if not improved:
            break
        x = x + dx
        r, old, cost = r_new, cost, c_new
        lam = max(lam / 10, 1e-15)
        J = jac(x)
        if old - cost <= ftol * max(old, 1e-300) or np.linalg.norm(dx) <= xtol * (np.linalg.norm(x) + xtol):
            break
    return x, J


class _Model:
    """Residuals of all image points against the line images of one camera.

    Parameters: the free intrinsics (a subset of ``c_x, c_y, g, l, alpha, tau``), then 2 per line: the
    unit normal ``n_i = normalise(n0_i + u e1_i + v e2_i)`` in a tangent frame of its starting value.
    """

    NAMES = ("cx", "cy", "g", "l", "aspect", "skew")

    def __init__(self, lines: list[Array], fixed: dict[str, float], start: dict[str, float], normals: Array):
        self.P = np.vstack(lines)
        self.idx = np.concatenate([np.full(len(L), i) for i, L in enumerate(lines)])
        self.N = len(lines)
        self.fixed = dict(fixed)
        self.free = [k for k in self.NAMES if k not in fixed]
        self.start = start
        n0 = normals / np.linalg.norm(normals, axis=1)[:, None]
        self.n0 = n0
        helper = np.where(np.abs(n0[:, 2:3]) < 0.9, np.array([[0, 0, 1.0]]), np.array([[1.0, 0, 0]]))
        e1 = np.cross(n0, helper)
        self.e1 = e1 / np.linalg.norm(e1, axis=1)[:, None]
        self.e2 = np.cross(n0, self.e1)

    def x0(self) -> Array:
        return np.concatenate([[self.start[k] for k in self.free], np.zeros(2 * self.N)])

    def unpack(self, x: Array) -> tuple[dict[str, float], Array]:
        vals = dict(self.fixed)
        vals.update(zip(self.free, x[: len(self.free)], strict=True))
        uv = x[len(self.free) :].reshape(self.N, 2)
        n = self.n0 + uv[:, :1] * self.e1 + uv[:, 1:] * self.e2
        return vals, n / np.linalg.norm(n, axis=1)[:, None]

    def residuals(self, x: Array) -> Array:
        vals, n = self.unpack(x)
        K = camera_matrix(vals["cx"], vals["cy"], vals["g"], vals["aspect"], vals["skew"])
        C = line_image_conics(n, vals["l"], K)
        return sampson_distances(C[self.idx], self.P)

    def jacobian(self, x: Array) -> Array:
        nf = len(self.free)
        J = np.zeros((len(self.P), len(x)))
        for j in range(nf):
            h = 1e-6 * max(1.0, abs(x[j]))
            e = np.zeros_like(x)
            e[j] = h
            J[:, j] = (self.residuals(x + e) - self.residuals(x - e)) / (2 * h)
        rows = np.arange(len(self.P))
        for j in range(2):  # all lines at once: line i's residuals depend on its own normal only
            h = 1e-6
            e = np.zeros_like(x)
            e[nf + j :: 2] = h
            col = (self.residuals(x + e) - self.residuals(x - e)) / (2 * h)
            J[rows, nf + 2 * self.idx + j] = col
        return J

    def solve(self, iterations: int = 100) -> tuple[dict[str, float], Array, Array, Array]:
        x, J = _levenberg_marquardt(self.residuals, self.x0(), self.jacobian, iterations=iterations)
        vals, n = self.unpack(x)
        return vals, n, self.residuals(x), J


def _covariance(J: Array, r: Array, n_free: int) -> Array:
    """``s^2 (J^T J)^-1`` on the first ``n_free`` parameters, ``s^2 = |r|^2 / (#residuals - #params)``."""
    dof = max(len(r) - J.shape[1], 1)
    s2 = float(r @ r) / dof
    cov = np.linalg.pinv(J.T @ J) * s2
    return cov[:n_free, :n_free]
