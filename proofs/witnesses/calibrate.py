"""Numeric calibration of central catadioptric cameras from line images (Section 5), numpy only.

Camera model (the sphere model ``s_{l,m}`` of Theorem 1 with ``l + m = 1`` absorbed in the focal scale,
the same model as :mod:`proofs.paper.sec5_calibration`). A scene point ``X`` has the *normalised* image
``x_n = (X_x, X_y) / (l |X| - X_z)`` and the pixel image ``q = K (x_n, 1)`` with

    K = [[g, tau g, c_x], [0, alpha g, c_y], [0, 0, 1]],

``c`` the image centre, ``g`` the focal scale (the radius of the fronto-parallel horizon is ``g / l``),
``alpha`` the aspect ratio and ``tau`` the skew. Parabolic: ``l = 1`` and ``g = 2 f`` with ``f`` the
paper's (combined) focal length; perspective: ``l = 0``; hyperbolic and elliptic mirrors: ``0 < l < 1``,
``l = 2 eps / (1 + eps^2)``. The line in space whose plane through the viewpoint has the unit normal
``n`` is imaged on the conic (normalised coordinates, ``L = (n_x, n_y, -n_z)``)

    C_n = (l^2 - 1) L L^T + l^2 n_z (e_3 L^T + L e_3^T) + l^2 n_z^2 I     (claim ``line_image.conic``),

for ``l = 1`` divided by ``n_z``: ``[[n_z, 0, n_x], [0, n_z, n_y], [n_x, n_y, -n_z]]``, the circle with
centre ``-(n_x, n_y)/n_z`` and radius ``1/|n_z|`` (valid for ``n_z = 0`` too: a line through the
centre). In pixels the conic is ``K^-T C_n K^-1``.

Algorithms.

* :func:`calibrate_parabolic` (the paper's, Sec. 5): circle fits (Kasa or Pratt, then geometric), the
  closed form of Eq. (4) -- *exactly* a linear least-squares problem in ``(c_x, c_y, u)``,
  ``u = |c|^2 + 4 f^2`` (claims ``calibration.eq4.*``) -- then Levenberg-Marquardt on all parameters
  (intrinsics and normals) minimising the Sampson distances of the image points to their line images.
  Optional aspect ratio and skew: all line images share the quadratic part ``Q ~ L^-T L^-1``
  (claim ``calibration.affine.same_quadratic_part``); a joint linear conic fit with one shared ``Q``
  gives ``L`` by a Cholesky factorisation (unique with a positive diagonal, claim
  ``calibration.affine.restorer_upper_triangular``), then the circles are fitted to ``L^-1 q``.
* :func:`calibrate_central` (hyperbolic and elliptic mirrors; not in the paper): general conic fits;
  the image centre as the least-squares intersection of the major axes (the foci, hence the axes, of a
  line image pass through the centre: claims ``line_image.foci_collinear_with_centre``,
  ``line_image.a_is_major``); then from each conic the horizon radius ``R^2 = B2 (1 - delta^2/A2)`` and
  ``l^2 = (B2^2 - R^2 A2) / (B2 (B2 - R^2))`` (claims ``calibration.hyperbolic.*``), combined by medians;
  ``g = l R``; normals from the lifted points; joint refinement. Only ``l`` is identifiable, so the
  eccentricity is returned as the pair ``eps`` and ``1/eps`` (Theorem 1, Corollary 3).

  It works when ``0 < l < 1`` is not close to 0 (near-perspective line images are near-straight and the
  calibration degenerates), when at least two line images are visibly eccentric with non-parallel major
  axes (lines whose normals are not all in one meridian plane), and when the arcs are long enough for a
  conic fit (a few tens of degrees of the great circle, >= 5 points). For ``l`` close to 1 the line
  images are almost circles and the axes are unreliable: the initialisation then falls back to the
  parabolic one (``l = 1``) and the refinement frees ``l``. With aspect ratio and skew the refinement
  starts from ``alpha = 1, tau = 0``: small distortions only.

Bad input raises ``ValueError`` with a message that says what is wrong (too few lines or points,
non-finite coordinates, collinear points, degenerate or wrong-type conic fits, collinear circle centres,
no real focal length).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

Array = NDArray[np.float64]

__all__ = [
    "CentralCalibration",
    "Circle",
    "GridScene",
    "ParabolicCalibration",
    "calibrate_central",
    "calibrate_parabolic",
    "camera_matrix",
    "demo",
    "demo_central",
    "demo_images",
    "demo_table",
    "eq4_closed_form",
    "fit_circle",
    "fit_circle_kasa",
    "fit_circle_pratt",
    "fit_conic",
    "lift",
    "optics_witness",
    "plane_from_pencils",
    "line_image_conics",
    "project",
    "rectify_image",
    "rectify_points",
    "refine_circle",
    "render_grid",
    "render_image",
    "sampson_distances",
]

#: Relative tolerance below which a configuration counts as degenerate (collinear points or centres).
DEGENERATE_TOL = 1e-9
#: Line images with (a^2 - b^2)/a^2 below this are treated as circles when locating the centre by axes.
MIN_ECCENTRICITY = 0.01


# --------------------------------------------------------------------------------------------------
# Input checking
# --------------------------------------------------------------------------------------------------


def _as_points(points: ArrayLike, what: str, min_points: int) -> Array:
    try:
        P = np.asarray(points, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{what}: not an array of numbers ({exc})") from None
    if P.ndim != 2 or P.shape[1] != 2:
        raise ValueError(f"{what}: expected an array of shape (k, 2) of image points, got shape {P.shape}")
    if not np.all(np.isfinite(P)):
        bad = int(np.count_nonzero(~np.isfinite(P).all(axis=1)))
        raise ValueError(f"{what}: {bad} point(s) with NaN or infinite coordinates")
    if len(P) < min_points:
        raise ValueError(f"{what}: {len(P)} point(s), at least {min_points} needed")
    return P


def _as_lines(lines: Sequence[ArrayLike], min_lines: int, min_points: int, what: str) -> list[Array]:
    if isinstance(lines, np.ndarray) and lines.ndim == 2:
        raise ValueError(f"{what}: expected a sequence of point arrays (one per line image), got one array")
    try:
        lines = list(lines)
    except TypeError:
        raise ValueError(f"{what}: expected a sequence of point arrays, one per line image") from None
    if len(lines) < min_lines:
        raise ValueError(f"{what}: {len(lines)} line image(s) given, at least {min_lines} needed")
    return [_as_points(P, f"line image {i}", min_points) for i, P in enumerate(lines)]


def _spread(P: Array) -> tuple[Array, float, float]:
    """Centroid, RMS distance to it, and the ratio of the smaller to the larger principal spread."""
    mean = P.mean(axis=0)
    D = P - mean
    sv = np.linalg.svd(D, compute_uv=False)
    rms = float(np.sqrt((D**2).sum(axis=1).mean()))
    ratio = float(sv[-1] / sv[0]) if sv[0] > 0 else 0.0
    return mean, rms, ratio


# --------------------------------------------------------------------------------------------------
# Circle and conic fits
# --------------------------------------------------------------------------------------------------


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


def _check_not_collinear(P: Array, what: str) -> tuple[Array, float]:
    mean, rms, ratio = _spread(P)
    if rms == 0:
        raise ValueError(f"{what}: all points coincide")
    if ratio < 1e-7:
        raise ValueError(
            f"{what}: the points are collinear (spread ratio {ratio:.1e}): a straight line image (a line "
            "through the image centre) or too short an arc; no circle through them"
        )
    return mean, rms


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


# --------------------------------------------------------------------------------------------------
# The camera model
# --------------------------------------------------------------------------------------------------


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


# --------------------------------------------------------------------------------------------------
# Levenberg-Marquardt (dense; the Jacobian by central differences with grouped line columns)
# --------------------------------------------------------------------------------------------------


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


# --------------------------------------------------------------------------------------------------
# Parabolic calibration (Section 5)
# --------------------------------------------------------------------------------------------------


def eq4_closed_form(circles: Sequence[Circle], tol: float = DEGENERATE_TOL) -> tuple[float, float, float]:
    """Minimiser ``(c_x, c_y, f)`` of Eq. (4), ``sum ((d_x^i - c_x)^2 + (d_y^i - c_y)^2 + 4f^2 - r_i^2)^2``.

    With ``u = c_x^2 + c_y^2 + 4 f^2`` each term is ``(A x - b)_i``, ``A_i = (-2 d_x^i, -2 d_y^i, 1)``,
    ``b_i = r_i^2 - |d_i|^2``, ``x = (c_x, c_y, u)``: the minimiser with ``f > 0`` solves the normal equations
    ``A^T A x = A^T b`` and ``f = sqrt(u - |c|^2) / 2`` (claims ``calibration.eq4.*``). Needs 3 circles
    with non-collinear centres (``det A = 16 f^2 det[n_1; n_2; n_3] / (n_1z n_2z n_3z)``).
    """
    if len(circles) < 3:
        raise ValueError(
            f"Eq. (4) needs at least 3 circles, got {len(circles)}: two spheres meet in a circle, "
            "a one-parameter family of (c_x, c_y, f)"
        )
    d = np.array([[c.cx, c.cy] for c in circles], dtype=float)
    r = np.array([c.r for c in circles], dtype=float)
    if not (np.all(np.isfinite(d)) and np.all(np.isfinite(r))):
        raise ValueError("Eq. (4): circle data with NaN or infinite values")
    mean, rms, ratio = _spread(d)
    if rms == 0 or ratio < tol**0.5:
        raise ValueError(
            f"Eq. (4): the circle centres are collinear (spread ratio {ratio:.1e}): the lines are parallel "
            "or concurrent in space (their normals lie on one great circle), so the spheres meet in a "
            "circle and (c_x, c_y, f) is a one-parameter family; add lines of another direction"
        )
    # solve in centred, scaled coordinates for conditioning: d' = (d - mean)/s, r' = r/s
    s = rms
    dp, rp = (d - mean) / s, r / s
    A = np.column_stack([-2 * dp, np.ones(len(dp))])
    b = rp**2 - (dp**2).sum(axis=1)
    x, *_ = np.linalg.lstsq(A, b, rcond=None)
    cxp, cyp, u = x
    h2 = u - cxp**2 - cyp**2
    if not h2 > 0:
        raise ValueError(
            f"Eq. (4): no real focal length (u - |c|^2 = {h2 * s * s:.3g} <= 0): the circles are not line "
            "images of one parabolic camera, or the noise is too large"
        )
    return float(mean[0] + s * cxp), float(mean[1] + s * cyp), float(s * math.sqrt(h2) / 2)


@dataclass(frozen=True)
class ParabolicCalibration:
    """Result of :func:`calibrate_parabolic`.

    ``f`` is the paper's focal length (horizon radius ``2 f``, ``g = 2 f`` in ``K``); ``normals`` the unit
    normals of the planes of the lines (``n_z >= 0``); ``rms`` the RMS Sampson distance (pixels);
    ``closed_form`` the ``(c_x, c_y, f)`` of Eq. (4) before refinement; ``std`` the first-order standard
    deviations of ``(c_x, c_y, f[, aspect, skew])`` from the Gauss-Newton covariance.
    """

    cx: float
    cy: float
    f: float
    aspect: float
    skew: float
    normals: Array
    rms: float
    closed_form: tuple[float, float, float]
    circles: tuple[Circle, ...]
    std: dict[str, float] = field(default_factory=dict)

    @property
    def K(self) -> Array:
        return camera_matrix(self.cx, self.cy, 2 * self.f, self.aspect, self.skew)


def _unit_normals_from_circles(circles: Sequence[Circle], cx: float, cy: float, h: float) -> Array:
    """``n ~ ((c - d) / h, 1)`` (claim ``calibration.parabolic.converse``)."""
    n = np.array([[(cx - c.cx) / h, (cy - c.cy) / h, 1.0] for c in circles])
    return n / np.linalg.norm(n, axis=1)[:, None]


def _orient(n: Array) -> Array:
    return n * np.where(n[:, 2:3] < 0, -1.0, 1.0)


def _aspect_skew_from_ellipses(lines: list[Array]) -> tuple[float, float]:
    """``(alpha, tau)`` from the quadratic part common to all line images (claim
    ``calibration.affine.same_quadratic_part``): ``Q ~ L^-T L^-1``, ``L = [[1, tau], [0, alpha]]``.

    Joint linear fit of the conics ``q^T Q q + 2 b_i . q + c_i = 0`` with one shared ``Q``
    (``trace Q = 1``) and per-line ``b_i, c_i`` (robust where separate ellipse fits of short noisy arcs
    turn into hyperbolas); then the Cholesky factor ``Q = U^T U`` gives ``L ~ U^-1``.
    """
    P = np.vstack(lines)
    mean = P.mean(axis=0)
    s = float(np.sqrt(((P - mean) ** 2).sum(axis=1).mean()))
    N = len(lines)
    rows, rhs = [], []
    for i, Pi in enumerate(lines):
        Z = (Pi - mean) / s
        x, y = Z[:, 0], Z[:, 1]
        block = np.zeros((len(Z), 3 * N))
        block[:, 3 * i] = 2 * x
        block[:, 3 * i + 1] = 2 * y
        block[:, 3 * i + 2] = 1
        rows.append(np.column_stack([x * x - y * y, 2 * x * y, block]))
        rhs.append(-(y * y))
    sol, *_ = np.linalg.lstsq(np.vstack(rows), np.concatenate(rhs), rcond=None)
    q00, q01 = sol[0], sol[1]
    Qm = np.array([[q00, q01], [q01, 1 - q00]])
    if not (np.linalg.det(Qm) > 0 and q00 > 0):
        raise ValueError(
            f"aspect ratio and skew: the common quadratic part of the line images is not that of an ellipse "
            f"(Q = {Qm.round(6).tolist()}); the points are not parabolic line images under an affine map"
        )
    U = np.linalg.cholesky(Qm).T
    Lm = np.linalg.inv(U)
    Lm = Lm / Lm[0, 0]
    return float(Lm[1, 1]), float(Lm[0, 1])


def calibrate_parabolic(
    lines: Sequence[ArrayLike],
    *,
    aspect_skew: bool = False,
    refine: bool = True,
    circle_method: str = "pratt",
    iterations: int = 100,
) -> ParabolicCalibration:
    """Calibrate a parabolic catadioptric camera from points on >= 3 line images (Sec. 5).

    1. fit a circle to each line image (``circle_method`` Kasa or Pratt, then geometric refinement);
       with ``aspect_skew``, first a joint conic fit with one shared quadratic part ``Q ~ L^-T L^-1``
       gives ``L`` (Cholesky), and the circles are fitted to the undistorted points ``L^-1 q``;
    2. ``(c_x, c_y, f)`` from the closed form of Eq. (4) (:func:`eq4_closed_form`);
    3. initial normals ``n_i ~ ((c - d_i) / 2f, 1)``;
    4. if ``refine``: Levenberg-Marquardt on ``(c_x, c_y, f[, alpha, tau])`` and all normals, minimising
       the Sampson distances of the points to their line images.

    ``ValueError`` for fewer than 3 line images, fewer than 3 points on one, non-finite points, collinear
    points, degenerate fits, collinear circle centres (parallel or concurrent lines) or a non-real ``f``.
    """
    L = _as_lines(lines, 3, 3, "calibrate_parabolic")
    aspect, skew = 1.0, 0.0
    if aspect_skew:
        if any(len(P) < 5 for P in L):
            raise ValueError("calibrate_parabolic(aspect_skew=True): every line image needs >= 5 points")
        aspect, skew = _aspect_skew_from_ellipses(L)
    Bm = np.linalg.inv(np.array([[1.0, skew], [0.0, aspect]]))  # undistortion: q' = B q
    Lu = [P @ Bm.T for P in L]
    circles_list = []
    for i, P in enumerate(Lu):
        try:
            circles_list.append(fit_circle(P, circle_method))
        except ValueError as exc:
            raise ValueError(f"line image {i}: {exc}") from None
    circles = tuple(circles_list)
    cxu, cyu, f0 = eq4_closed_form(circles)
    c0 = np.array([[1.0, skew], [0.0, aspect]]) @ np.array([cxu, cyu])
    normals = _unit_normals_from_circles(circles, cxu, cyu, 2 * f0)
    closed = (float(c0[0]), float(c0[1]), f0)
    start = {"cx": c0[0], "cy": c0[1], "g": 2 * f0, "aspect": aspect, "skew": skew}
    fixed: dict[str, float] = {"l": 1.0}
    if not aspect_skew:
        fixed.update(aspect=1.0, skew=0.0)
    model = _Model(L, fixed, start, normals)
    if refine:
        vals, n, r, J = model.solve(iterations)
    else:
        x0 = model.x0()
        vals, n = model.unpack(x0)
        r, J = model.residuals(x0), model.jacobian(x0)
    cov = _covariance(J, r, len(model.free))
    std = {}
    for i, k in enumerate(model.free):
        sd = math.sqrt(max(cov[i, i], 0.0))
        std["f" if k == "g" else k] = sd / 2 if k == "g" else sd
    if not (vals["g"] > 0 and np.all(np.isfinite(list(vals.values())))):
        raise ValueError(
            "calibrate_parabolic: the refinement diverged (non-positive or non-finite focal length)"
        )
    return ParabolicCalibration(
        cx=float(vals["cx"]),
        cy=float(vals["cy"]),
        f=float(vals["g"]) / 2,
        aspect=float(vals["aspect"]),
        skew=float(vals["skew"]),
        normals=_orient(n),
        rms=float(np.sqrt(np.mean(r**2))),
        closed_form=closed,
        circles=circles,
        std=std,
    )


# --------------------------------------------------------------------------------------------------
# Hyperbolic / elliptic calibration (not in the paper)
# --------------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class CentralCalibration:
    """Result of :func:`calibrate_central`.

    ``g`` is the focal scale of ``K`` (``f_K (l + m)``; horizon radius ``g / l``), ``l`` the sphere-model
    parameter; ``eps_hyperbolic = (1 + sqrt(1 - l^2)) / l`` and ``eps_elliptic = 1 / eps_hyperbolic`` are
    the two mirrors with this ``l`` (indistinguishable from images). ``init`` holds the closed-form
    initial ``(c_x, c_y, g, l)``; ``l_at_bound`` says the unconstrained optimum had ``l > 1`` and ``l`` was
    fixed to 1.
    """

    cx: float
    cy: float
    g: float
    l: float
    aspect: float
    skew: float
    normals: Array
    rms: float
    init: tuple[float, float, float, float]
    init_method: str
    l_at_bound: bool = False
    std: dict[str, float] = field(default_factory=dict)

    @property
    def K(self) -> Array:
        return camera_matrix(self.cx, self.cy, self.g, self.aspect, self.skew)

    @property
    def eps_hyperbolic(self) -> float:
        return (1 + math.sqrt(max(1 - self.l**2, 0.0))) / self.l

    @property
    def eps_elliptic(self) -> float:
        return 1 / self.eps_hyperbolic

    @property
    def horizon_radius(self) -> float:
        return self.g / self.l


@dataclass(frozen=True)
class _ConicData:
    centre: Array
    axis: Array  # unit direction of the major ("along") axis
    A2: float  # signed squared semi-axis along
    B2: float  # signed squared semi-axis across
    weight: float


def _conic_data(C: Array, what: str) -> _ConicData | None:
    """Centre, major axis and signed squared semi-axes of a central conic (None if not central)."""
    Qm, b = C[:2, :2], C[:2, 2]
    scale = np.abs(Qm).max()
    if abs(np.linalg.det(Qm)) < 1e-10 * scale**2:
        return None  # a parabola (n_x^2 + n_y^2 = l^2): no centre
    x0 = -np.linalg.solve(Qm, b)
    gamma = C[2, 2] + b @ x0
    if abs(gamma) < 1e-14 * np.abs(C).max():
        raise ValueError(f"{what}: the fitted conic is degenerate (a pair of lines)")
    w, V = np.linalg.eigh(Qm)
    sq = -gamma / w
    j = int(np.argmax(sq))
    A2, B2 = float(sq[j]), float(sq[1 - j])
    if not A2 > 0:
        raise ValueError(f"{what}: the fitted conic has no real points (an imaginary ellipse)")
    ecc = (A2 - B2) / A2  # 0 for a circle
    return _ConicData(x0, V[:, j], A2, B2, float(ecc))


def _centre_from_axes(data: list[_ConicData]) -> tuple[Array, float]:
    """Weighted least-squares intersection of the major axes; returns (c, conditioning in [0, 1])."""
    M = np.zeros((2, 2))
    v = np.zeros(2)
    for d in data:
        nrm = np.array([-d.axis[1], d.axis[0]])
        w = d.weight
        M += w * np.outer(nrm, nrm)
        v += w * nrm * (nrm @ d.centre)
    ev = np.linalg.eigvalsh(M)
    cond = float(ev[0] / ev[1]) if ev[1] > 0 else 0.0
    if cond < 1e-6:
        return np.full(2, np.nan), cond
    return np.linalg.solve(M, v), cond


def _init_from_axes(lines: list[Array], centre_guess: Array | None) -> tuple[float, float, float, float]:
    data = []
    for i, P in enumerate(lines):
        d = _conic_data(fit_conic(P), f"line image {i}")
        if d is not None:
            data.append(d)
    if centre_guess is not None:
        c = np.asarray(centre_guess, dtype=float)
    else:
        eccentric = [d for d in data if d.weight > MIN_ECCENTRICITY]
        if len(eccentric) < 2:
            raise ValueError(
                f"calibrate_central: fewer than 2 line images are visibly eccentric ((a^2 - b^2)/a^2 > "
                f"{MIN_ECCENTRICITY}): their axes do not locate the image centre (l close to 1?)"
            )
        c, cond = _centre_from_axes(eccentric)
        if not np.all(np.isfinite(c)) or cond < 1e-3:
            raise ValueError(
                f"calibrate_central: the major axes of the line images do not determine the image centre "
                f"(conditioning {cond:.1e}: parallel axes, or near-circular line images); pass centre_guess"
            )
    R2s, l2s, ws = [], [], []
    for d in data:
        delta2 = float(((d.centre - c) ** 2).sum())
        R2 = d.B2 * (1 - delta2 / d.A2)
        if R2 > 0:
            R2s.append(R2)
            ws.append(d.weight)
    if not R2s:
        raise ValueError("calibrate_central: no line image gives a real horizon radius (bad centre?)")
    R2 = float(np.median(R2s))
    for d in data:
        den = d.B2 * (d.B2 - R2)
        if abs(den) > 0 and d.weight > 1e-3:
            l2s.append((d.B2**2 - R2 * d.A2) / den)
    l2 = float(np.clip(np.median(l2s), 1e-4, 1.0)) if l2s else 1.0
    ll = math.sqrt(l2)
    return float(c[0]), float(c[1]), ll * math.sqrt(R2), ll


def _init_from_circles(lines: list[Array]) -> tuple[float, float, float, float]:
    circles = [fit_circle(P) for P in lines]
    cx, cy, f = eq4_closed_form(circles)
    return cx, cy, 2 * f, 1.0


def _normals_by_lifting(lines: list[Array], l: float, K: Array) -> Array:
    out = []
    for P in lines:
        X = lift(P, l, K)
        _, _, Vt = np.linalg.svd(X, full_matrices=False)
        out.append(Vt[-1])
    return np.array(out)


def calibrate_central(
    lines: Sequence[ArrayLike],
    *,
    aspect_skew: bool = False,
    centre_guess: ArrayLike | None = None,
    iterations: int = 200,
) -> CentralCalibration:
    """Calibrate a central catadioptric camera with unknown ``l`` (hyperbolic or elliptic mirror).

    Unknowns ``(c_x, c_y, g, l[, alpha, tau])``; >= 2 line images (3 or more recommended), >= 5 points
    each. Initialisations (both are tried when possible and the better refined one is kept):

    * ``axes``: conic fits; the image centre as the intersection of the major axes; per conic
      ``R^2 = B2 (1 - delta^2 / A2)``, ``l^2 = (B2^2 - R^2 A2) / (B2 (B2 - R^2))``; medians; ``g = l R``;
    * ``circles`` (>= 3 lines): the parabolic closed form with ``l = 1``.

    Then the normals by lifting the points to the sphere and a Levenberg-Marquardt refinement of all
    parameters. ``ValueError`` for bad input, or when no initialisation applies.
    """
    L = _as_lines(lines, 2, 5, "calibrate_central")
    for i, P in enumerate(L):
        _check_not_collinear(P, f"line image {i}")
    cg = None if centre_guess is None else np.asarray(centre_guess, dtype=float)
    if cg is not None and (cg.shape != (2,) or not np.all(np.isfinite(cg))):
        raise ValueError(f"centre_guess must be 2 finite numbers, got {centre_guess!r}")
    inits: list[tuple[str, tuple[float, float, float, float]]] = []
    errors = []
    try:
        inits.append(("axes", _init_from_axes(L, cg)))
    except (ValueError, np.linalg.LinAlgError) as exc:
        errors.append(f"axes: {exc}")
    if len(L) >= 3:
        try:
            inits.append(("circles", _init_from_circles(L)))
        except (ValueError, np.linalg.LinAlgError) as exc:
            errors.append(f"circles: {exc}")
    if not inits:
        raise ValueError("calibrate_central: no initialisation applies (" + "; ".join(errors) + ")")
    best = None
    for name, (cx, cy, g, ll) in inits:
        K = camera_matrix(cx, cy, g)
        normals = _normals_by_lifting(L, ll, K)
        fixed = {} if aspect_skew else {"aspect": 1.0, "skew": 0.0}
        start = {"cx": cx, "cy": cy, "g": g, "l": ll, "aspect": 1.0, "skew": 0.0}
        model = _Model(L, fixed, start, normals)
        vals, n, r, J = model.solve(iterations)
        at_bound = False
        if vals["l"] > 1:
            at_bound = True
            start2 = dict(vals)
            model = _Model(L, {**fixed, "l": 1.0}, start2, n)
            vals, n, r, J = model.solve(iterations)
        cost = float(r @ r)
        if not np.isfinite(cost) or vals["g"] <= 0 or vals["l"] <= 0:
            continue
        if best is None or cost < best[0]:
            best = (cost, name, (cx, cy, g, ll), vals, n, r, J, model, at_bound)
    if best is None:
        raise ValueError("calibrate_central: the refinement diverged from every initialisation")
    _, name, init, vals, n, r, J, model, at_bound = best
    cov = _covariance(J, r, len(model.free))
    std = {k: math.sqrt(max(cov[i, i], 0.0)) for i, k in enumerate(model.free)}
    return CentralCalibration(
        cx=float(vals["cx"]),
        cy=float(vals["cy"]),
        g=float(vals["g"]),
        l=float(vals["l"]),
        aspect=float(vals["aspect"]),
        skew=float(vals["skew"]),
        normals=_orient(n),
        rms=float(np.sqrt(np.mean(r**2))),
        init=init,
        init_method=name,
        l_at_bound=at_bound,
        std=std,
    )


# --------------------------------------------------------------------------------------------------
# Synthetic demonstration (Fig. 10): a planar grid, calibration, rectification
# --------------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class GridScene:
    """A planar grid seen by a camera: the image points of each grid line and the ground truth."""

    lines: list[Array]  # pixel points of each grid line (noise-free)
    grid_coords: list[Array]  # (s, t) plane coordinates of the same points
    family: Array  # 0 or 1 per line (direction U or V)
    normal: Array  # unit normal of the grid plane
    axes: tuple[Array, Array]  # in-plane unit directions U, V
    origin: Array  # a point of the plane (grid coordinate (0, 0))
    K: Array
    l: float


def _rotation(axis: Sequence[float], angle: float) -> Array:
    a = np.asarray(axis, dtype=float)
    a = a / np.linalg.norm(a)
    Kx = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
    return np.eye(3) + math.sin(angle) * Kx + (1 - math.cos(angle)) * Kx @ Kx


def render_grid(
    K: Array,
    l: float = 1.0,
    n_lines: int = 9,
    points_per_line: int = 40,
    half_size: float = 1.0,
    tilt_deg: float = 35.0,
    origin: Sequence[float] = (0.25, -0.15, -0.9),
) -> GridScene:
    """Image points of a planar ``n_lines x n_lines`` grid below the mirror (all points have ``z < 0``).

    The grid plane passes through ``origin`` and is tilted by ``tilt_deg`` about the axis (1, 1, 0) from
    the horizontal; grid lines run along the plane directions ``U`` and ``V`` over ``[-half_size,
    half_size]``.
    """
    R = _rotation((1.0, 1.0, 0.0), math.radians(tilt_deg))
    U, V, N = R[:, 0], R[:, 1], R[:, 2]
    O = np.asarray(origin, dtype=float)
    ts = np.linspace(-half_size, half_size, n_lines)
    ss = np.linspace(-half_size, half_size, points_per_line)
    lines, coords, fam = [], [], []
    for family, (A, B) in enumerate(((U, V), (V, U))):
        for t in ts:
            X = O + np.outer(ss, A) + t * B
            if np.any(X[:, 2] >= 0):
                raise ValueError("render_grid: the grid reaches z >= 0 (outside the horizon)")
            lines.append(project(X, l, K))
            st = (
                np.column_stack([ss, np.full_like(ss, t)])
                if family == 0
                else np.column_stack([np.full_like(ss, t), ss])
            )
            coords.append(st)
            fam.append(family)
    if N @ O < 0:
        N = -N
    return GridScene(lines, coords, np.array(fam), N, (U, V), O, K, l)


def optics_witness(scene: GridScene, lam: float = 2.0, n_points: int = 5) -> float:
    """Largest pixel distance between the sphere-model image and the ray-traced image
    (proofs.witnesses.optics,
    paraboloid ``|X| = z + lam`` seen orthographically with pixel scale ``g / lam``) of a few grid points.
    """
    from .optics import ConicMirror, trace

    if scene.l != 1.0:
        raise ValueError("optics_witness: the parabolic scene only (l = 1)")
    mirror = ConicMirror(eps=1, lam=lam)
    K = scene.K
    worst = 0.0
    rng = np.random.default_rng(0)
    for _ in range(n_points):
        i = int(rng.integers(len(scene.lines)))
        j = int(rng.integers(len(scene.lines[i])))
        s, t = scene.grid_coords[i][j]
        X = scene.origin + s * scene.axes[0] + t * scene.axes[1]
        im = trace(mirror, [float(v) for v in X]).image
        xn = np.array([float(im[0]), float(im[1])]) / lam
        q = K[:2, :2] @ xn + K[:2, 2]
        worst = max(worst, float(np.linalg.norm(q - scene.lines[i][j])))
    return worst


def rectify_points(q: ArrayLike, l: float, K: Array, normal: Array, u_axis: Array) -> Array:
    """Fronto-parallel coordinates of image points: lift to the sphere, meet the plane ``normal . X = 1``,
    coordinates along ``u_axis`` (projected into the plane) and ``normal x u``."""
    X = lift(q, l, K)
    n = np.asarray(normal, dtype=float)
    n = n / np.linalg.norm(n)
    P = X / (X @ n)[:, None]
    u = np.asarray(u_axis, dtype=float)
    u = u - (u @ n) * n
    u = u / np.linalg.norm(u)
    v = np.cross(n, u)
    return np.column_stack([P @ u, P @ v])


def plane_from_pencils(normals: Array, family: Array) -> tuple[Array, Array]:
    """Grid plane normal ``D_1 x D_2`` and the direction ``D_1``: ``D_k`` is the common direction of the
    lines of family ``k`` (orthogonal to all their normals: smallest singular vector)."""
    dirs = []
    for k in (0, 1):
        _, _, Vt = np.linalg.svd(normals[family == k])
        dirs.append(Vt[-1])
    N = np.cross(dirs[0], dirs[1])
    return N / np.linalg.norm(N), dirs[0]


def _angle_deg(a: Array, b: Array, unoriented: bool = False) -> float:
    """Angle between two vectors in degrees (``atan2(|a x b|, a . b)``: accurate near 0 and 180);
    ``unoriented``: between the lines they span (in [0, 90])."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    if len(a) == 2:
        a, b = np.append(a, 0.0), np.append(b, 0.0)
    ang = math.degrees(math.atan2(float(np.linalg.norm(np.cross(a, b))), float(a @ b)))
    return min(ang, 180 - ang) if unoriented else ang


def _similarity_rms(A: Array, B: Array) -> float:
    """RMS of ``|s R A + t - B|`` minimised over similarities (rotations and reflections) (Umeyama)."""
    a, b = A - A.mean(axis=0), B - B.mean(axis=0)
    U, S, Vt = np.linalg.svd(b.T @ a)
    R = U @ Vt
    s = S.sum() / (a**2).sum()
    return float(np.sqrt(((s * a @ R.T - b) ** 2).sum(axis=1).mean()))


def render_image(
    scene: GridScene, shape: tuple[int, int] = (1024, 1024), samples: int = 400
) -> NDArray[np.uint8]:
    """A grey image of the grid lines (dense sphere-model samples splatted with a Gaussian, sigma 0.7 px)."""
    img = np.zeros(shape)
    ss = np.linspace(-1, 1, samples)
    U, V = scene.axes
    half = max(float(np.abs(c).max()) for c in scene.grid_coords)
    for coords in scene.grid_coords:
        fixed_s = np.ptp(coords[:, 0]) == 0
        t = coords[0, 0] if fixed_s else coords[0, 1]
        pts = (
            scene.origin + np.outer(half * ss, V) + t * U
            if fixed_s
            else scene.origin + np.outer(half * ss, U) + t * V
        )
        q = project(pts, scene.l, scene.K)
        for dx in (-1, 0, 1):
            for dy in (-1, 0, 1):
                ix = np.round(q[:, 0]).astype(int) + dx
                iy = np.round(q[:, 1]).astype(int) + dy
                w = np.exp(-((ix - q[:, 0]) ** 2 + (iy - q[:, 1]) ** 2) / (2 * 0.7**2))
                ok = (ix >= 0) & (iy >= 0) & (ix < shape[1]) & (iy < shape[0])
                np.add.at(img, (iy[ok], ix[ok]), w[ok])
    return (255 * np.clip(img, 0, 1)).astype(np.uint8)


def rectify_image(
    image: NDArray[np.generic],
    l: float,
    K: Array,
    normal: Array,
    u_axis: Array,
    extent: float,
    size: int = 512,
    centre: tuple[float, float] = (0.0, 0.0),
) -> NDArray[np.uint8]:
    """The fronto-parallel view: for each output pixel the plane point (``normal . X = 1``, coordinates
    ``centre + [-extent, extent]^2`` in the frame of :func:`rectify_points`), projected into ``image``,
    bilinear interpolation; black outside the image."""
    n = np.asarray(normal, dtype=float)
    n = n / np.linalg.norm(n)
    u = np.asarray(u_axis, dtype=float)
    u = u - (u @ n) * n
    u = u / np.linalg.norm(u)
    v = np.cross(n, u)
    a = np.linspace(-extent, extent, size)
    A, B = np.meshgrid(centre[0] + a, centre[1] + a)
    X = n[None, :] + A.reshape(-1, 1) * u + B.reshape(-1, 1) * v
    q = project(X, l, K)
    img = np.asarray(image, dtype=float)
    x, y = q[:, 0], q[:, 1]
    x0, y0 = np.floor(x).astype(int), np.floor(y).astype(int)
    ok = (x0 >= 0) & (y0 >= 0) & (x0 < img.shape[1] - 1) & (y0 < img.shape[0] - 1)
    out = np.zeros(len(q))
    fx, fy = x[ok] - x0[ok], y[ok] - y0[ok]
    i0, j0 = y0[ok], x0[ok]
    out[ok] = (
        img[i0, j0] * (1 - fx) * (1 - fy)
        + img[i0, j0 + 1] * fx * (1 - fy)
        + img[i0 + 1, j0] * (1 - fx) * fy
        + img[i0 + 1, j0 + 1] * fx * fy
    )
    return np.clip(out.reshape(size, size), 0, 255).astype(np.uint8)


#: Ground truth of the demonstration: 1024 x 1024 image, centre off the middle, f = 200 px (horizon 400).
DEMO_TRUTH = {"cx": 517.3, "cy": 503.9, "f": 200.0}


def demo(noise: float, trials: int = 10, seed: int = 2001, aspect_skew: bool = False) -> dict[str, float]:
    """Calibrate and rectify the synthetic grid ``trials`` times with Gaussian pixel noise ``noise``.

    Returns the mean over trials of: ``|dc|`` (px), ``|df|/f`` (%), the angle error of the grid-plane
    normal (deg), the RMS of the rectified grid points after the best similarity, as % of the grid
    spacing, and the error of the angle between the two rectified families (deg, 0 = perpendicular).
    """
    K = camera_matrix(DEMO_TRUTH["cx"], DEMO_TRUTH["cy"], 2 * DEMO_TRUTH["f"])
    scene = render_grid(K)
    spacing = 2.0 / (9 - 1)
    rng = np.random.default_rng(seed)
    acc: dict[str, list[float]] = {
        k: [] for k in ("dc", "df", "normal", "rect", "angle", "rms", "std_c", "std_f")
    }
    for _ in range(trials):
        noisy = [P + noise * rng.standard_normal(P.shape) for P in scene.lines]
        cal = calibrate_parabolic(noisy, aspect_skew=aspect_skew)
        acc["dc"].append(math.hypot(cal.cx - DEMO_TRUTH["cx"], cal.cy - DEMO_TRUTH["cy"]))
        acc["df"].append(100 * abs(cal.f - DEMO_TRUTH["f"]) / DEMO_TRUTH["f"])
        N, D1 = plane_from_pencils(cal.normals, scene.family)
        acc["normal"].append(_angle_deg(N, scene.normal, unoriented=True))
        rect = [rectify_points(P, 1.0, cal.K, N, D1) for P in scene.lines]  # calibration error only
        pts, truth = np.vstack(rect), np.vstack(scene.grid_coords)
        acc["rect"].append(100 * _similarity_rms(pts, truth) / spacing)
        dirs = []
        for k in (0, 1):
            fam = [R - R.mean(axis=0) for R, fk in zip(rect, scene.family, strict=True) if fk == k]
            _, _, Vt = np.linalg.svd(np.vstack(fam))
            dirs.append(Vt[0])
        acc["angle"].append(abs(90 - _angle_deg(dirs[0], dirs[1], unoriented=True)))
        acc["rms"].append(cal.rms)
        acc["std_c"].append(math.hypot(cal.std.get("cx", 0.0), cal.std.get("cy", 0.0)))
        acc["std_f"].append(100 * cal.std.get("f", 0.0) / DEMO_TRUTH["f"])
    return {k: float(np.mean(v)) for k, v in acc.items()}


def demo_images(
    noise: float = 0.5, seed: int = 0, size: int = 512
) -> tuple[NDArray[np.uint8], NDArray[np.uint8]]:
    """(synthetic catadioptric image of the grid, its rectification with a calibration from noisy points)."""
    K = camera_matrix(DEMO_TRUTH["cx"], DEMO_TRUTH["cy"], 2 * DEMO_TRUTH["f"])
    scene = render_grid(K)
    rng = np.random.default_rng(seed)
    cal = calibrate_parabolic([P + noise * rng.standard_normal(P.shape) for P in scene.lines])
    N, D1 = plane_from_pencils(cal.normals, scene.family)
    rect = np.vstack([rectify_points(P, 1.0, cal.K, N, D1) for P in scene.lines])
    mid = 0.5 * (rect.min(axis=0) + rect.max(axis=0))
    extent = 0.55 * float(np.ptp(rect, axis=0).max())
    img = render_image(scene)
    return img, rectify_image(img, 1.0, cal.K, N, D1, extent, size, (float(mid[0]), float(mid[1])))


def demo_central(noise: float, l: float = 0.9, trials: int = 5, seed: int = 7) -> dict[str, float]:
    """:func:`calibrate_central` on the synthetic grid (horizon radius 300 px): mean ``|dc|`` (px),
    ``|dg|/g`` (%), ``|dl|``, and the mean predicted standard deviations of ``c`` and ``l``."""
    g = 300.0 * l
    K = camera_matrix(DEMO_TRUTH["cx"], DEMO_TRUTH["cy"], g)
    scene = render_grid(K, l=l)
    rng = np.random.default_rng(seed)
    acc: dict[str, list[float]] = {k: [] for k in ("dc", "dg", "dl", "std_c", "std_l")}
    for _ in range(trials):
        cal = calibrate_central([P + noise * rng.standard_normal(P.shape) for P in scene.lines])
        acc["dc"].append(math.hypot(cal.cx - DEMO_TRUTH["cx"], cal.cy - DEMO_TRUTH["cy"]))
        acc["dg"].append(100 * abs(cal.g - g) / g)
        acc["dl"].append(abs(cal.l - l))
        acc["std_c"].append(math.hypot(cal.std.get("cx", 0.0), cal.std.get("cy", 0.0)))
        acc["std_l"].append(cal.std.get("l", 0.0))
    return {k: float(np.mean(v)) for k, v in acc.items()}


def demo_table(noises: Sequence[float] = (0.0, 0.1, 0.5, 1.0), trials: int = 10, seed: int = 2001) -> str:
    """Markdown table of :func:`demo` for the noise levels (prints it and returns it)."""
    K = camera_matrix(DEMO_TRUTH["cx"], DEMO_TRUTH["cy"], 2 * DEMO_TRUTH["f"])
    scene = render_grid(K)
    witness = optics_witness(scene)
    n_pts = sum(len(P) for P in scene.lines)
    head = (
        f"Synthetic Fig. 10: parabolic camera, c = ({DEMO_TRUTH['cx']}, {DEMO_TRUTH['cy']}) px, "
        f"f = {DEMO_TRUTH['f']} px (horizon radius {2 * DEMO_TRUTH['f']} px); a 9 x 9 planar grid tilted "
        f"35 deg, {len(scene.lines)} lines, {n_pts} points; Gaussian noise per coordinate; mean of "
        f"{trials} trials. Sphere model vs ray tracer (proofs.witnesses.optics, 50 digits): "
        f"max {witness:.1e} px.\n\n"
    )
    rows = [
        "| noise (px) | \\|Δc\\| (px) | \\|Δf\\|/f (%) | predicted σ_c (px) | predicted σ_f (%) "
        "| plane normal (deg) | rectification (% of spacing) | right angle error (deg) "
        "| residual RMS (px) |",
        "|---:|---:|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for s in noises:
        r = demo(s, trials=trials, seed=seed)
        rows.append(
            f"| {s:g} | {r['dc']:.3g} | {r['df']:.3g} | {r['std_c']:.3g} | {r['std_f']:.3g} "
            f"| {r['normal']:.3g} | {r['rect']:.3g} | {r['angle']:.3g} | {r['rms']:.3g} |"
        )
    out = head + "\n".join(rows)
    print(out)
    return out


if __name__ == "__main__":  # pragma: no cover
    demo_table()
