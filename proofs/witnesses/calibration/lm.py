"""Levenberg-Marquardt (dense; the Jacobian by central differences with grouped line columns), the joint
model of all line images of one camera, and the Gauss-Newton covariance."""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from .camera import camera_matrix, lift_distances, line_image_conics, sampson_distances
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


#: Relative decrease of the cost below which the joint refinement stops (a change of the parameters far
#: below their standard deviations: ``Delta chi^2 = FTOL * #points``).
FTOL = 1e-10


class _Model:
    """Residuals of all image points against the line images of one camera.

    Parameters: the free intrinsics (a subset of ``c_x, c_y, g, l, alpha, tau``), then 2 per line: the
    unit normal ``n_i = normalise(n0_i + u e1_i + v e2_i)`` in a tangent frame of its starting value.
    ``residual``: ``"sampson"`` (the Sampson distance to the conic, :func:`.camera.sampson_distances`) or
    ``"lift"`` (the distance to the visible part of the line image, :func:`.camera.lift_distances`).
    ``horizon`` (with ``g`` and ``l`` free): the parameter in the place of ``g`` is the horizon radius
    ``R = g / l``, well determined where ``g`` and ``l`` are not (the refinement follows the valley);
    :meth:`jacobian_in_g` converts a Jacobian back to ``(g, l)``.
    """

    NAMES = ("cx", "cy", "g", "l", "aspect", "skew")

    def __init__(
        self,
        lines: list[Array],
        fixed: dict[str, float],
        start: dict[str, float],
        normals: Array,
        residual: str = "lift",
        horizon: bool = False,
    ):
        if residual not in ("sampson", "lift"):
            raise ValueError(f"unknown residual {residual!r}")
        self.residual = residual
        self.P = np.vstack(lines)
        self.idx = np.concatenate([np.full(len(L), i) for i, L in enumerate(lines)])
        self.N = len(lines)
        self.fixed = dict(fixed)
        self.free = [k for k in self.NAMES if k not in fixed]
        self.horizon = horizon and "g" in self.free and "l" in self.free
        self.start = start
        n0 = normals / np.linalg.norm(normals, axis=1)[:, None]
        self.n0 = n0
        helper = np.where(np.abs(n0[:, 2:3]) < 0.9, np.array([[0, 0, 1.0]]), np.array([[1.0, 0, 0]]))
        e1 = np.cross(n0, helper)
        self.e1 = e1 / np.linalg.norm(e1, axis=1)[:, None]
        self.e2 = np.cross(n0, self.e1)

    def x0(self) -> Array:
        start = dict(self.start)
        if self.horizon:
            start["g"] = start["g"] / start["l"]
        return np.concatenate([[start[k] for k in self.free], np.zeros(2 * self.N)])

    def unpack(self, x: Array) -> tuple[dict[str, float], Array]:
        vals = dict(self.fixed)
        vals.update(zip(self.free, x[: len(self.free)], strict=True))
        if self.horizon:
            vals["g"] = vals["g"] * vals["l"]
        uv = x[len(self.free) :].reshape(self.N, 2)
        n = self.n0 + uv[:, :1] * self.e1 + uv[:, 1:] * self.e2
        return vals, n / np.linalg.norm(n, axis=1)[:, None]

    def residuals(self, x: Array) -> Array:
        with np.errstate(all="ignore"):  # a trial step may leave the model's domain: non-finite, refused
            return self._residuals(x)

    def _residuals(self, x: Array) -> Array:
        vals, n = self.unpack(x)
        K = camera_matrix(vals["cx"], vals["cy"], vals["g"], vals["aspect"], vals["skew"])
        if self.residual == "lift":
            return lift_distances(self.P, n[self.idx], vals["l"], K)
        C = line_image_conics(n, vals["l"], K)
        return sampson_distances(C[self.idx], self.P)

    def jacobian(self, x: Array) -> Array:
        if self.residual == "lift":
            return self._jacobian_lift(x)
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

    def _jacobian_lift(self, x: Array) -> Array:
        """Forward differences for the intrinsics, the exact derivatives for the normals."""
        nf = len(self.free)
        vals, n = self.unpack(x)
        K = camera_matrix(vals["cx"], vals["cy"], vals["g"], vals["aspect"], vals["skew"])
        with np.errstate(all="ignore"):
            r, dn = lift_distances(self.P, n[self.idx], vals["l"], K, normal_gradient=True)
        J = np.zeros((len(self.P), len(x)))
        for j in range(nf):
            h = 1e-7 * max(1.0, abs(x[j]))
            e = np.zeros_like(x)
            e[j] = h
            J[:, j] = (self.residuals(x + e) - r) / h
        uv = x[nf:].reshape(self.N, 2)
        m = self.n0 + uv[:, :1] * self.e1 + uv[:, 1:] * self.e2
        nm = np.linalg.norm(m, axis=1)[:, None]
        rows = np.arange(len(self.P))
        for j, e in enumerate((self.e1, self.e2)):
            dnde = (e - n * (n * e).sum(axis=1)[:, None]) / nm  # d n / d (u or v), per line
            J[rows, nf + 2 * self.idx + j] = (dn * dnde[self.idx]).sum(axis=1)
        return J

    def jacobian_in_g(self, x: Array, J: Array) -> Array:
        """``J`` with the columns of ``(R, l)`` turned into those of ``(g, l)`` (``g = R l``)."""
        if not self.horizon:
            return J
        ig, il = self.free.index("g"), self.free.index("l")
        R, l = x[ig], x[il]
        out = J.copy()
        out[:, ig] = J[:, ig] / l
        out[:, il] = J[:, il] - J[:, ig] * R / l
        return out

    def solve(
        self, iterations: int = 100, x0: Array | None = None
    ) -> tuple[dict[str, float], Array, Array, Array]:
        """Levenberg-Marquardt from ``x0`` (default :meth:`x0`); the solution is kept in ``x_opt``."""
        start = self.x0() if x0 is None else x0
        x, J = _levenberg_marquardt(self.residuals, start, self.jacobian, iterations=iterations, ftol=FTOL)
        self.x_opt = x
        vals, n = self.unpack(x)
        return vals, n, self.residuals(x), J


#: Identifiability threshold: the data determine the intrinsics when the worst-determined combination
#: of them (scaled: the centre and the focal scale relative to the focal scale; ``l``, the aspect ratio
#: and the skew as they are) has a first-order standard deviation of at most this (see
#: :func:`identifiability`). Chosen from a Monte Carlo over good, near-degenerate and degenerate
#: configurations (``tests/test_calibration_honesty.py``): up to about 0.1 the first-order standard
#: deviations are honest (|err|/std < 4 in 500 accepted trials), beyond it the linearisation starts to fail
#: (|err|/std = 6.4 at 0.11). Exactly concurrent lines, which noise makes look determined (0.09 and more),
#: are caught first by :func:`great_circle_test`.
MAX_REL_STD = 0.1
#: Significance level of the great-circle test (:func:`great_circle_test`): the normals must lie off every
#: great circle at this level, or the lines count as concurrent (or parallel).
GREAT_CIRCLE_ALPHA = 1e-3


@dataclass(frozen=True)
class Identifiability:
    """The linearised problem at a solution: noise, covariance, and whether the data determine it.

    ``s`` is the noise estimated from the residuals (``|r|^2 / (m - p)``, ``m`` residuals, ``p``
    parameters), ``std`` the first-order standard deviations of the free intrinsics (normals
    eliminated: the intrinsics block of ``s^2 (J^T J)^-1``), ``worst`` the largest standard deviation of a
    unit combination of the scaled intrinsics, ``direction`` that combination, ``sv_min = s / worst`` the
    smallest singular value of the scaled Jacobian with the normals eliminated (the Schur complement).
    ``identified`` is ``worst <= threshold``.
    """

    s: float
    names: tuple[str, ...]
    cov: Array
    std: dict[str, float]
    worst: float
    direction: Array
    sv_min: float
    threshold: float

    @property
    def identified(self) -> bool:
        return bool(self.worst <= self.threshold)


def identifiability(
    J: Array,
    r: Array,
    names: Sequence[str],
    scales: Sequence[float],
    *,
    noise_floor: float = 0.0,
    threshold: float = MAX_REL_STD,
) -> Identifiability:
    """Covariance and identifiability test at a least-squares solution (see :class:`Identifiability`).

    ``J`` (m, p) has the free intrinsics ``names`` first (scaled by ``scales``: the parameter
    ``theta_j = x_j / scales[j]``), then the normals. ``noise_floor`` bounds ``s`` from below (exact data:
    rounding noise would otherwise make a singular problem look determined).
    """
    nf = len(names)
    m, p = J.shape
    dof = m - p
    if dof < 1:
        s = math.inf
    else:
        s = max(math.sqrt(float(r @ r) / dof), noise_floor)
    sc = np.asarray(scales, dtype=float)
    Js = J.copy()
    Js[:, :nf] *= sc
    col = np.linalg.norm(Js, axis=0)
    col[col == 0] = 1.0
    _, S, Vt = np.linalg.svd(Js / col, full_matrices=False)
    if not (S[-1] > 1e-13 * S[0] and math.isfinite(s)):
        inf = np.full((nf, nf), np.inf)
        return Identifiability(
            s,
            tuple(names),
            inf,
            dict.fromkeys(names, math.inf),
            math.inf,
            np.ones(nf) / math.sqrt(nf),
            0.0,
            threshold,
        )
    W = (Vt[:, :].T / S) / col[:, None]  # (J^T J)^-1 = W W^T in the scaled parameters
    M = (W[:nf] @ W[:nf].T) * s * s
    w, V = np.linalg.eigh(M)
    worst = math.sqrt(max(float(w[-1]), 0.0))
    cov = M * np.outer(sc, sc)
    std = {k: math.sqrt(max(float(cov[i, i]), 0.0)) for i, k in enumerate(names)}
    return Identifiability(
        s, tuple(names), cov, std, worst, V[:, -1], s / worst if worst > 0 else math.inf, threshold
    )


def normal_covariances(model: _Model, x: Array, J: Array, s: float) -> Array:
    """First-order covariances (N, 3, 3) of the fitted unit normals with the intrinsics held fixed.

    Line ``i``'s residuals depend on the intrinsics and its own normal only, so given the intrinsics its
    two tangent parameters have the covariance ``s^2 (J_i^T J_i)^-1`` (``J_i`` its own rows and columns);
    mapped to the normal by ``dn / d(u, v)``.
    """
    nf = len(model.free)
    uv = x[nf:].reshape(model.N, 2)
    out = np.zeros((model.N, 3, 3))
    for i in range(model.N):
        rows = model.idx == i
        Ji = J[np.ix_(rows, [nf + 2 * i, nf + 2 * i + 1])]
        try:
            cov_uv = np.linalg.inv(Ji.T @ Ji) * s * s
        except np.linalg.LinAlgError:
            out[i] = np.inf
            continue
        m = model.n0[i] + uv[i, 0] * model.e1[i] + uv[i, 1] * model.e2[i]
        nm = np.linalg.norm(m)
        n = m / nm
        D = np.column_stack([(e - n * (n @ e)) / nm for e in (model.e1[i], model.e2[i])])
        out[i] = D @ cov_uv @ D.T
    return out


# --------------------------------------------------------------------------------------------------
# Tail probabilities of the tests (continued fractions, as in Numerical Recipes; checked against mpmath
# in tests/test_calibration_honesty.py)
# --------------------------------------------------------------------------------------------------


def _continued_fraction(a: float, b: float, x: float) -> float:
    """Lentz's evaluation of the continued fraction of the incomplete beta function."""
    tiny, qab, qap, qam = 1e-300, a + b, a + 1, a - 1
    c, d = 1.0, 1 - qab * x / qap
    d = 1 / (d if abs(d) > tiny else tiny)
    h = d
    for m in range(1, 500):
        m2 = 2 * m
        for num in (
            m * (b - m) * x / ((qam + m2) * (a + m2)),
            -(a + m) * (qab + m) * x / ((a + m2) * (qap + m2)),
        ):
            d = 1 + num * d
            d = 1 / (d if abs(d) > tiny else tiny)
            c = 1 + num / c
            c = c if abs(c) > tiny else tiny
            h *= d * c
        if abs(d * c - 1) < 1e-15:
            break
    return h


def beta_regularized(a: float, b: float, x: float) -> float:
    """The regularised incomplete beta function ``I_x(a, b)``."""
    if x <= 0:
        return 0.0
    if x >= 1:
        return 1.0
    front = math.exp(
        math.lgamma(a + b) - math.lgamma(a) - math.lgamma(b) + a * math.log(x) + b * math.log1p(-x)
    )
    if x < (a + 1) / (a + b + 2):
        return front * _continued_fraction(a, b, x) / a
    return 1 - front * _continued_fraction(b, a, 1 - x) / b


def gamma_upper_regularized(a: float, x: float) -> float:
    """The regularised upper incomplete gamma function ``Q(a, x)``."""
    if x <= 0:
        return 1.0
    log_front = -x + a * math.log(x) - math.lgamma(a)
    if x < a + 1:  # series for P
        term = total = 1 / a
        ap = a
        for _ in range(1000):
            ap += 1
            term *= x / ap
            total += term
            if abs(term) < abs(total) * 1e-16:
                break
        return max(0.0, 1 - total * math.exp(log_front))
    tiny = 1e-300  # continued fraction for Q
    b = x + 1 - a
    c, d = 1 / tiny, 1 / b
    h = d
    for i in range(1, 1000):
        an = -i * (i - a)
        b += 2
        d = an * d + b
        d = 1 / (d if abs(d) > tiny else tiny)
        c = b + an / c
        c = c if abs(c) > tiny else tiny
        h *= d * c
        if abs(d * c - 1) < 1e-16:
            break
    return math.exp(log_front) * h


def f_upper_tail(x: float, d1: int, d2: int) -> float:
    """``P(F > x)`` for Fisher's ``F(d1, d2)``: ``I_{d2 / (d2 + d1 x)}(d2/2, d1/2)``."""
    if not x > 0:
        return 1.0
    if math.isinf(x):
        return 0.0
    return beta_regularized(d2 / 2, d1 / 2, d2 / (d2 + d1 * x))


def chi2_upper_tail(x: float, dof: int) -> float:
    """``P(chi^2_dof > x)``: ``Q(dof/2, x/2)``."""
    if not x > 0:
        return 1.0
    if math.isinf(x):
        return 0.0
    return gamma_upper_regularized(dof / 2, x / 2)


@dataclass(frozen=True)
class GreatCircleTest:
    """Are the normals on one great circle ``v^perp`` within their noise (the lines concurrent or parallel)?

    ``T = min_v sum_i (n_i . v)^2 / (v^T Sigma_i v)`` (``Sigma_i`` the covariance of ``n_i``), under that
    hypothesis ``chi^2`` with ``N - 2`` degrees of freedom; ``p`` its upper tail. ``rejected`` (the normals
    are significantly off every great circle) when ``p < alpha``.
    """

    T: float
    dof: int
    p: float
    v: Array
    alpha: float

    @property
    def rejected(self) -> bool:
        return bool(self.p < self.alpha)


def great_circle_test(normals: Array, covs: Array, alpha: float = GREAT_CIRCLE_ALPHA) -> GreatCircleTest:
    """The test of :class:`GreatCircleTest` (the weighted problem solved by reweighted eigenvectors)."""
    N = len(normals)
    if N < 3:
        return GreatCircleTest(0.0, max(N - 2, 0), 1.0, np.array([0.0, 0.0, 1.0]), alpha)
    _, _, Vt = np.linalg.svd(normals)
    best = (math.inf, Vt[-1])
    starts = [Vt[-1], Vt[-2]]
    for v in starts:
        nv = np.linalg.norm(v)
        if not nv > 1e-12:
            continue
        v = v / nv
        for _ in range(20):
            var = np.einsum("i,nij,j->n", v, covs, v)
            w = 1 / np.maximum(var, 1e-300)
            M = np.einsum("n,ni,nj->ij", w, normals, normals)
            _, V = np.linalg.eigh(M)
            v_new = V[:, 0]
            if abs(abs(v_new @ v) - 1) < 1e-15:
                v = v_new
                break
            v = v_new
        var = np.einsum("i,nij,j->n", v, covs, v)
        T = float(((normals @ v) ** 2 / np.maximum(var, 1e-300)).sum())
        if T < best[0]:
            best = (T, v)
    T, v = best
    return GreatCircleTest(T, N - 2, chi2_upper_tail(T, N - 2), v, alpha)
