"""Circle fits (Kasa, Pratt, geometric) and the Taubin fit of a general conic."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike

from .inputs import Array, TooFewLinesError, _as_points, _check_not_collinear, _spread
from .lm import _levenberg_marquardt, f_upper_tail

#: Significance level of the straight-line test of :func:`fit_circle_or_line`: a line image whose
#: circle fit is not better than the straight-line fit at this level is straight.
STRAIGHT_ALPHA = 1e-3


@dataclass(frozen=True)
class Circle:
    """The circle ``|q - (cx, cy)| = r``; ``rms`` is the RMS geometric distance of the fitted points."""

    cx: float
    cy: float
    r: float
    rms: float = float("nan")
    #: first-order covariance of ``(cx, cy, r)`` of a geometric fit (``None`` when not fitted geometrically)
    cov: Array | None = field(default=None, compare=False, repr=False)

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

    x, J = _levenberg_marquardt(res, x, jac, iterations=iterations)
    if not (np.all(np.isfinite(x)) and x[2] > 0):
        raise ValueError("geometric circle fit diverged")
    r = res(x)
    cov = None
    if len(P) > 3:
        try:
            cov = np.linalg.inv(J.T @ J) * float(r @ r) / (len(P) - 3)
        except np.linalg.LinAlgError:
            cov = None
    return Circle(float(x[0]), float(x[1]), float(abs(x[2])), _circle_rms(P, x[0], x[1], abs(x[2])), cov)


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
# Circle or straight line: one parametrisation for both, and the test between them
# --------------------------------------------------------------------------------------------------


def _arc_residuals(Z: Array, v: Array) -> Array:
    """Signed geometric distances of ``Z`` to the curve ``(kappa, phi, d) = v`` (Karimaki's circle).

    The curve passes through ``d n``, ``n = (cos phi, sin phi)``, with normal ``n`` there and curvature
    ``kappa`` (centre ``(d + 1/kappa) n``); ``H = kappa/2 |z - d n|^2 - (z.n - d)`` and the distance is
    ``2 H / (1 + sqrt(1 + 2 kappa H))``: finite and smooth through ``kappa = 0``, the straight line
    ``z.n = d``.
    """
    kappa, phi, d = v
    n = np.array([math.cos(phi), math.sin(phi)])
    W = Z - d * n
    H = 0.5 * kappa * (W**2).sum(axis=1) - W @ n
    return 2 * H / (1 + np.sqrt(np.maximum(1 + 2 * kappa * H, 0.0)))


def _arc_jacobian(Z: Array, v: Array) -> Array:
    """Derivatives of :func:`_arc_residuals` with respect to ``(kappa, phi, d)``.

    With ``W = z - d n``, ``t = (-sin phi, cos phi)``: ``dH/dkappa = |W|^2 / 2``, ``dH/dphi = -(1 + kappa d)
    W.t``, ``dH/dd = 1 - kappa W.n``; ``e = 2H / (1 + w)``, ``w = sqrt(1 + 2 kappa H)``, so ``de = a dH - b
    dkappa`` with ``a = 2/(1+w) - 2 kappa H / (w (1+w)^2)`` and ``b = 2 H^2 / (w (1+w)^2)``.
    """
    kappa, phi, d = v
    n = np.array([math.cos(phi), math.sin(phi)])
    tg = np.array([-n[1], n[0]])
    W = Z - d * n
    W2, Wn, Wt = (W**2).sum(axis=1), W @ n, W @ tg
    H = 0.5 * kappa * W2 - Wn
    w = np.sqrt(np.maximum(1 + 2 * kappa * H, 1e-300))
    D = 1 + w
    a = 2 / D - 2 * kappa * H / (w * D * D)
    b = 2 * H * H / (w * D * D)
    return np.column_stack([a * W2 / 2 - b, -a * (1 + kappa * d) * Wt, a * (1 - kappa * Wn)])


@dataclass(frozen=True)
class CircleOrLine:
    """A line image fitted by a circle and by a straight line, and the test between them.

    Coordinates are those of the input. The circle is ``(kappa, phi, d)`` about ``origin`` (the centroid
    of the points, see :func:`_arc_residuals`; ``kappa = 1/r``, signed), ``cov`` its first-order
    covariance ``s^2 (J^T J)^-1`` with ``s^2 = rss_circle / (k - 3)``; the line is ``(phi, d)`` with
    ``kappa = 0`` (total least squares), ``line_cov`` its covariance (``s^2 = rss_line / (k - 2)``).

    The test: ``F = (rss_line - rss_circle) / (rss_circle / (k - 3))`` is, for a straight line image
    under Gaussian noise, ``F(1, k - 3)``-distributed (nested least squares, one extra parameter, the
    curvature); ``p`` is its upper tail and the line image is ``straight`` when ``p >= alpha``
    (:data:`STRAIGHT_ALPHA`), i.e. when the circle is not significantly better than the line. An exactly
    straight set of points is straight; with 3 points there is no test (``straight`` is False).
    """

    origin: Array
    kappa: float
    phi: float
    d: float
    cov: Array
    line_phi: float
    line_d: float
    line_cov: Array
    rss_circle: float
    rss_line: float
    k: int
    F: float
    p: float
    alpha: float
    straight: bool

    @property
    def normal(self) -> Array:
        """Unit normal ``n`` of the curve at its point closest to ``origin`` (of the line if straight)."""
        phi = self.line_phi if self.straight else self.phi
        return np.array([math.cos(phi), math.sin(phi)])

    def circle(self) -> Circle | None:
        """The fitted circle as a :class:`Circle` (None for ``kappa == 0``)."""
        if self.kappa == 0:
            return None
        n = np.array([math.cos(self.phi), math.sin(self.phi)])
        m = self.origin + (self.d + 1 / self.kappa) * n
        rms = math.sqrt(self.rss_circle / self.k)
        return Circle(float(m[0]), float(m[1]), abs(1 / self.kappa), rms)


def fit_circle_or_line(points: ArrayLike, alpha: float = STRAIGHT_ALPHA) -> CircleOrLine:
    """Geometric circle fit and straight-line fit of one line image, and the F-test between them.

    The circle fit is Levenberg-Marquardt on ``(kappa, phi, d)`` from the Pratt circle (and from the
    straight line if that does not fit better than the line), so a straight or nearly straight line image
    is fitted without the centre running off to infinity.
    """
    P = _as_points(points, "circle or line fit", 3)
    mean, rms, _ = _spread(P)
    if rms == 0:
        raise ValueError("circle or line fit: all points coincide")
    Z = (P - mean) / rms
    k = len(Z)
    _, sv, Vt = np.linalg.svd(Z, full_matrices=False)
    nl = Vt[-1]
    line_phi = math.atan2(nl[1], nl[0])
    rss_line = float(sv[-1] ** 2)
    line_start = np.array([0.0, line_phi, 0.0])
    starts = []
    try:
        c = fit_circle_pratt(Z)
        m = np.array([c.cx, c.cy])
        nm = float(np.hypot(*m))
        if nm > 0:
            starts.append(np.array([1 / c.r, math.atan2(m[1], m[0]), nm - c.r]))
    except ValueError:
        pass

    def res(v: Array) -> Array:
        return _arc_residuals(Z, v)

    def jac(v: Array) -> Array:
        return _arc_jacobian(Z, v)

    best = None
    for x0 in [*starts, line_start]:  # the straight line as a start only when the Pratt circle fails
        if best is not None and best[1] <= rss_line:
            break
        x, _ = _levenberg_marquardt(res, x0, jac, iterations=100)
        r = res(x)
        cost = float(r @ r)
        if np.all(np.isfinite(x)) and (best is None or cost < best[1]):
            best = (x, cost)
    assert best is not None
    x, rss_circle = best
    rss_circle = min(rss_circle, rss_line)
    exact = rss_line <= k * 1e-24
    if exact:
        F = 0.0
    elif k > 3 and rss_circle > 0:
        F = (rss_line - rss_circle) / (rss_circle / (k - 3))
    else:
        F = math.inf if k > 3 else math.nan
    pval = 1.0 if exact else (f_upper_tail(F, 1, k - 3) if k > 3 else math.nan)
    straight = bool(exact or (k > 3 and pval >= alpha))
    if x[0] < 0:  # one representative of (kappa, n, d) ~ (-kappa, -n, -d)
        x = np.array([-x[0], x[1] + math.pi, -x[2]])
    x[1] = math.remainder(x[1], 2 * math.pi)
    # covariances in the normalised coordinates, then of (kappa, phi, d) in input units
    Jc = jac(x)
    cov = _scaled_inverse(Jc.T @ Jc) * (rss_circle / (k - 3) if k > 3 else math.nan)
    Jl = _arc_jacobian(Z, np.array([0.0, line_phi, 0.0]))[:, 1:]
    line_cov = _scaled_inverse(Jl.T @ Jl) * rss_line / max(k - 2, 1)
    S = np.diag([1 / rms, 1.0, rms])
    return CircleOrLine(
        origin=mean,
        kappa=float(x[0]) / rms,
        phi=float(x[1]),
        d=float(x[2]) * rms,
        cov=S @ cov @ S,
        line_phi=line_phi,
        line_d=0.0,
        line_cov=S[1:, 1:] @ line_cov @ S[1:, 1:],
        rss_circle=rss_circle * rms**2,
        rss_line=rss_line * rms**2,
        k=k,
        F=float(F),
        p=pval,
        alpha=alpha,
        straight=straight,
    )


def _scaled_inverse(A: Array) -> Array:
    """Inverse of a symmetric positive semi-definite matrix, infinite along a null direction."""
    d = np.sqrt(np.maximum(np.diag(A), 1e-300))
    w, V = np.linalg.eigh(A / np.outer(d, d))
    w = np.where(w > 1e-14 * max(w.max(), 1e-300), w, 0.0)
    with np.errstate(divide="ignore"):
        inv_w = np.where(w > 0, 1 / np.where(w > 0, w, 1.0), np.inf)
    out = (V * inv_w) @ V.T if np.all(np.isfinite(inv_w)) else np.full(A.shape, np.inf)
    return out / np.outer(d, d)


def classify_line_images(
    lines: list[Array], what: str, lost: str
) -> tuple[list[CircleOrLine], tuple[int, ...], list[int]]:
    """Each line image fitted as a circle or a straight line: ``(arcs, straight indices, curved indices)``.

    Raises ``ValueError`` naming the line image whose fit fails, and :class:`.inputs.TooFewLinesError` when
    every image is straight (their planes contain the axis: they fix the image centre, never ``lost``).
    """
    arcs = []
    for i, P in enumerate(lines):
        try:
            arcs.append(fit_circle_or_line(P))
        except ValueError as exc:
            raise ValueError(f"line image {i}: {exc}") from None
    straight = tuple(i for i, a in enumerate(arcs) if a.straight)
    curved = [i for i, a in enumerate(arcs) if not a.straight]
    if not curved:
        raise TooFewLinesError(
            f"{what}: too few independent lines: all {len(lines)} line images are straight (lines whose "
            f"planes contain the axis): they fix the image centre, never {lost}"
        )
    return arcs, straight, curved
