"""Parabolic calibration (Section 5): Eq. (4) in closed form, optional aspect ratio and skew, joint
refinement, and the decision whether the data determine the camera at all.

No confident wrong answer. Each line image is first tested against the noise for being straight
(:func:`.fits.fit_circle_or_line`: circle against line, an F-test). A straight line image of the parabolic
camera is the image of a line whose plane contains the axis (``n_z = 0``): it passes through the image
centre, and enters the initialisation as exactly that constraint; the joint refinement then treats it
like any other line image (its ``n_z`` is free). After the refinement the linearised problem decides
identifiability (:func:`.lm.identifiability`): when the worst-determined combination of the intrinsics
has a first-order standard deviation above :data:`.lm.MAX_REL_STD` of the focal scale, the data admit a
family of cameras and a :class:`.inputs.DegenerateDataError` naming the degeneracy is raised instead of a
point of the family. Otherwise the reported standard deviations are the first-order ones with the noise
estimated from the residuals (honest: see ``tests/test_calibration_honesty.py``).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike

from .camera import camera_matrix
from .fits import Circle, CircleOrLine, classify_line_images, f_upper_tail, fit_circle_or_line
from .inputs import (
    DEGENERATE_TOL,
    Array,
    CollinearCentresError,
    ConcurrentLinesError,
    DegenerateDataError,
    TooFewLinesError,
    _as_lines,
    _spread,
)
from .lm import (
    GreatCircleTest,
    Identifiability,
    _Model,
    great_circle_test,
    identifiability,
    normal_covariances,
)

#: Normals within this distance (``max |n_i . v|``) of one great circle ``v^perp`` count as lying on it
#: when a failed identifiability test is named (naming only; the decision is the test).
GREAT_CIRCLE_TOL = 0.05
#: Two line images whose normals are closer than this (radians, either orientation) are the same line
#: when a failed identifiability test is named.
SAME_LINE_TOL = 0.02


def eq4_closed_form(circles: Sequence[Circle], tol: float = DEGENERATE_TOL) -> tuple[float, float, float]:
    """Minimiser ``(c_x, c_y, f)`` of Eq. (4), ``sum ((d_x^i - c_x)^2 + (d_y^i - c_y)^2 + 4f^2 - r_i^2)^2``.

    With ``u = c_x^2 + c_y^2 + 4 f^2`` each term is ``(A x - b)_i``, ``A_i = (-2 d_x^i, -2 d_y^i, 1)``,
    ``b_i = r_i^2 - |d_i|^2``, ``x = (c_x, c_y, u)``: the minimiser with ``f > 0`` solves the normal equations
    ``A^T A x = A^T b`` and ``f = sqrt(u - |c|^2) / 2`` (claims ``calibration.eq4.*``). Needs 3 circles
    with non-collinear centres (``det A = 16 f^2 det[n_1; n_2; n_3] / (n_1z n_2z n_3z)``).
    """
    if len(circles) < 3:
        raise TooFewLinesError(
            f"Eq. (4) needs at least 3 circles, got {len(circles)}: two spheres meet in a circle, "
            "a one-parameter family of (c_x, c_y, f)"
        )
    d = np.array([[c.cx, c.cy] for c in circles], dtype=float)
    r = np.array([c.r for c in circles], dtype=float)
    if not (np.all(np.isfinite(d)) and np.all(np.isfinite(r))):
        raise ValueError("Eq. (4): circle data with NaN or infinite values")
    mean, rms, ratio = _spread(d)
    if rms == 0 or ratio < tol**0.5:
        raise CollinearCentresError(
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
    normals of the planes of the lines (``n_z >= 0``); ``rms`` the RMS distance of the points to their
    line images (pixels);
    ``closed_form`` the initial ``(c_x, c_y, f)`` (Eq. (4) with every row weighted by its standard
    deviation and the straight line images as constraints, :func:`weighted_closed_form`; on exact data
    the paper's Eq. (4)); ``circles`` the circle fitted to each line image (NaN centre and infinite radius
    for a straight one); ``straight`` the indices of the line images found straight; ``std`` the
    first-order standard deviations of ``(c_x, c_y, f[, aspect, skew])``, ``noise`` the noise estimated
    from the residuals and ``identifiability`` the test that accepted the solution.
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
    straight: tuple[int, ...] = ()
    noise: float = float("nan")
    identifiability: Identifiability | None = field(default=None, repr=False)
    great_circle: GreatCircleTest | None = field(default=None, repr=False)
    goodness: FitTest | None = field(default=None, repr=False)

    @property
    def K(self) -> Array:
        return camera_matrix(self.cx, self.cy, 2 * self.f, self.aspect, self.skew)


def _orient(n: Array) -> Array:
    return n * np.where(n[:, 2:3] < 0, -1.0, 1.0)


# --------------------------------------------------------------------------------------------------
# The initialisation: Eq. (4), one row per line image, weighted; straight line images as constraints
# --------------------------------------------------------------------------------------------------


def _arc_params(a: CircleOrLine) -> tuple[float, float, float, Array, bool]:
    """``(kappa, phi, d, cov, straight)``; a straight line image has ``kappa = 0`` and the line's
    covariance of ``(phi, d)``."""
    if a.straight:
        return 0.0, a.line_phi, a.line_d, a.line_cov, True
    return a.kappa, a.phi, a.d, a.cov, False


def _rows(arcs: Sequence[CircleOrLine], c: Array, f2: float, weighted: bool) -> tuple[Array, Array]:
    """Rows ``a . (c_x, c_y, u) = b`` of Eq. (4) multiplied by ``kappa_i / 2`` (``u = |c|^2 + 4 f^2``).

    Row ``i`` of Eq. (4) is ``|c - m_i|^2 + 4 f^2 - r_i^2``; times ``kappa_i / 2`` (``kappa = 1/r``) and
    with the circle through ``p = O + d n`` (normal ``n`` there, centre ``m = p + n / kappa``) it is
    ``rho = kappa/2 (|c - p|^2 + 4 f^2) - (c - p) . n``, linear in ``(c, u)`` and finite through
    ``kappa = 0``, where it is the straight-line constraint ``(c - p) . n = 0``. With ``weighted`` each
    row is divided by its first-order standard deviation at ``(c, f^2)``, from the covariance of the
    fitted ``(kappa, phi, d)`` (or ``(phi, d)`` for a straight line image).
    """
    A, b = [], []
    for a in arcs:
        kappa, phi, d, cov, straight = _arc_params(a)
        n = np.array([math.cos(phi), math.sin(phi)])
        tng = np.array([-n[1], n[0]])
        p = a.origin + d * n
        row = np.array([-(kappa * p[0] + n[0]), -(kappa * p[1] + n[1]), kappa / 2])
        rhs = -(kappa / 2 * float(p @ p) + float(p @ n))
        sd = 1.0
        if weighted:
            w = c - p
            g_phi = -(1 + kappa * d) * float(w @ tng)
            g_d = 1 - kappa * float(w @ n)
            if straight:
                g = np.array([g_phi, g_d])
            else:
                g = np.array([(float(w @ w) + 4 * f2) / 2, g_phi, g_d])
            var = float(g @ cov @ g)
            sd = math.sqrt(var) if math.isfinite(var) and var > 0 else math.inf
        A.append(row / sd if math.isfinite(sd) else np.zeros(3))
        b.append(rhs / sd if math.isfinite(sd) else 0.0)
    return np.array(A), np.array(b)


def weighted_closed_form(
    arcs: Sequence[CircleOrLine], iterations: int = 4
) -> tuple[float, float, float, Array]:
    """Initial ``(c_x, c_y, f)`` from the fitted line images, and the covariance of ``(c_x, c_y, u)``.

    Eq. (4), row ``i`` multiplied by ``kappa_i / 2`` (see :func:`_rows`), solved by linear least squares;
    then re-solved ``iterations`` times with every row divided by its standard deviation at the current
    estimate (a straight or nearly straight line image -- a huge circle whose centre the data do not fix
    -- can then no longer dominate the solution). On exact data every row vanishes at the camera: the
    solution is that of the paper's Eq. (4). Coordinates are centred and scaled by the points' spread
    for conditioning. ``ValueError`` when ``u - |c|^2 <= 0``.
    """
    if not arcs:
        raise TooFewLinesError("weighted_closed_form: no line image")
    origins = np.array([a.origin for a in arcs])
    mu = origins.mean(axis=0)
    sig = max(float(np.sqrt(((origins - mu) ** 2).sum(axis=1).mean())), 1.0)
    scaled = []
    for a in arcs:
        S = np.diag([sig, 1.0, 1 / sig])
        scaled.append(
            dataclasses.replace(
                a,
                origin=(a.origin - mu) / sig,
                kappa=a.kappa * sig,
                d=a.d / sig,
                line_d=a.line_d / sig,
                cov=S @ a.cov @ S,
                line_cov=S[1:, 1:] @ a.line_cov @ S[1:, 1:],
            )
        )
    c, f2 = np.zeros(2), 1.0
    cov = np.full((3, 3), np.inf)
    x = np.array([0.0, 0.0, 1.0])
    for it in range(iterations + 1):
        A, b = _rows(scaled, c, f2, weighted=it > 0)
        x, *_ = np.linalg.lstsq(A, b, rcond=None)
        c = x[:2]
        h2 = float(x[2] - c @ c)
        f2 = h2 / 4 if h2 > 0 else 1.0
        try:
            cov = np.linalg.inv(A.T @ A) if it > 0 else cov
        except np.linalg.LinAlgError:
            cov = np.full((3, 3), np.inf)
    h2 = float(x[2] - c @ c)
    T = np.array([sig, sig, sig * sig])
    cov = cov * np.outer(T, T)
    if not h2 > 0:
        err = ValueError(
            f"no real focal length (u - |c|^2 = {h2 * sig * sig:.3g} <= 0): the line images are not those of "
            "one parabolic camera, or the noise is too large"
        )
        err.cov = cov  # type: ignore[attr-defined]
        err.centre = mu + sig * c  # type: ignore[attr-defined]
        raise err
    cx, cy = mu + sig * c
    return float(cx), float(cy), float(sig * math.sqrt(h2) / 2), cov


def _initial_normals(arcs: Sequence[CircleOrLine], cx: float, cy: float, f: float) -> Array:
    """``n ~ (kappa (c - O) - (1 + kappa d) n_O, 2 f kappa)`` (``n ~ ((c - m)/2f, 1)``, claim
    ``calibration.parabolic.converse``, times ``2 f kappa``): ``(-n_O, 0)`` for a straight line image."""
    c = np.array([cx, cy])
    out = []
    for a in arcs:
        kappa, phi, d, _, _ = _arc_params(a)
        n = np.array([math.cos(phi), math.sin(phi)])
        v = kappa * (c - a.origin) - (1 + kappa * d) * n
        out.append([v[0], v[1], 2 * f * kappa])
    N = np.array(out)
    return N / np.linalg.norm(N, axis=1)[:, None]


# --------------------------------------------------------------------------------------------------
# Naming a degeneracy
# --------------------------------------------------------------------------------------------------


def _distinct_lines(normals: Array, tol: float = SAME_LINE_TOL) -> int:
    reps: list[Array] = []
    for n in normals:
        if all(np.linalg.norm(np.cross(n, r)) > tol for r in reps):
            reps.append(n)
    return len(reps)


def _great_circle(normals: Array) -> tuple[Array, float]:
    """The direction ``v`` whose great circle the normals are closest to, and ``max |n_i . v|``."""
    _, _, Vt = np.linalg.svd(normals)
    v = Vt[-1]
    return v, float(np.abs(normals @ v).max())


def degeneracy_error(
    what: str, normals: Array, ident: Identifiability, needed: int, family: str, central: bool = False
) -> DegenerateDataError:
    """The :class:`DegenerateDataError` for a failed identifiability test, named from the normals.

    Fewer than ``needed`` distinct normals: :class:`TooFewLinesError`; normals on one great circle:
    :class:`ConcurrentLinesError` (for ``central`` calibration and a great circle through the axis:
    :class:`CollinearCentresError`); otherwise the generic :class:`DegenerateDataError`.
    """
    combo = ", ".join(f"{v:+.2f} {k}" for k, v in zip(ident.names, ident.direction, strict=True))
    detail = (
        f"the worst-determined combination of the intrinsics ({combo}, scaled by the focal scale) has a "
        f"first-order standard deviation of {ident.worst:.3g} > {ident.threshold:g} at a noise of "
        f"{ident.s:.3g} px: {family} fits the data"
    )
    kw = {"worst_std": ident.worst, "direction": ident.direction, "names": ident.names}
    distinct = _distinct_lines(normals)
    if distinct < needed:
        return TooFewLinesError(
            f"{what}: too few independent lines: {distinct} distinct line(s) among {len(normals)} line "
            f"images, {needed} needed; {detail}",
            **kw,
        )
    v, spread = _great_circle(normals)
    if len(normals) >= 3 and spread < GREAT_CIRCLE_TOL:  # (any two normals lie on a great circle)
        meridian = abs(v[2]) < GREAT_CIRCLE_TOL
        cls = CollinearCentresError if meridian and central else ConcurrentLinesError
        where = (
            "on a great circle through the axis (a meridian plane): the line images' centres are collinear "
            "with the image centre"
            if cls is CollinearCentresError
            else "on one great circle: the lines are concurrent (or parallel) in space, the circle "
            "centres are collinear"
        )
        return cls(
            f"{what}: {cls.kind}: the normals of the {len(normals)} lines lie (within {spread:.2g}) {where}; "
            f"{detail}",
            **kw,
        )
    return DegenerateDataError(f"{what}: the data do not determine the camera: {detail}", **kw)


def concurrent_error(
    what: str, normals: Array, test: GreatCircleTest, ident: Identifiability
) -> ConcurrentLinesError:
    """The error for normals that lie on one great circle within their noise (``test`` not rejected);
    :class:`TooFewLinesError` when fewer than 3 of them are distinct (any two lie on a great circle)."""
    v = test.v
    distinct = _distinct_lines(normals)
    if distinct < 3:
        return TooFewLinesError(
            f"{what}: too few independent lines: {distinct} distinct line(s) among {len(normals)} line "
            f"images (normals closer than {SAME_LINE_TOL} rad are the same line), at least 3 needed",
            worst_std=ident.worst,
            direction=ident.direction,
            names=ident.names,
        )
    return ConcurrentLinesError(
        f"{what}: concurrent lines: the normals of the {len(normals)} lines lie on one great circle within "
        f"their noise (perpendicular to v = {np.round(v, 4).tolist()}; chi^2 = {test.T:.3g} on {test.dof} "
        f"degree(s) of freedom, p = {test.p:.3g} >= {test.alpha:g}): the lines are concurrent (or "
        "parallel) in space, the circle centres are collinear, and a one-parameter family of (c_x, c_y, f) "
        "fits the data (worst-determined combination of the intrinsics: relative standard deviation "
        f"{ident.worst:.3g})",
        worst_std=ident.worst,
        direction=ident.direction,
        names=ident.names,
    )


def _initial_camera(arcs: Sequence[CircleOrLine], points: Array) -> tuple[float, float, float, str]:
    """``(c_x, c_y, f, note)`` to start the refinement from; never fails.

    :func:`weighted_closed_form` with the straight line images as constraints; if that gives no real
    focal length, with every line image as fitted (no constraint); if neither does, the centre of the
    first attempt and ``f`` = half the RMS distance of the points from it (the horizon radius ``2 f`` is
    of the order of the image). ``note`` says why the closed form was not used ('' if it was); the
    refinement and the tests after it decide.
    """
    try:
        cx, cy, f, _ = weighted_closed_form(arcs)
        return cx, cy, f, ""
    except ValueError as exc:
        note = str(exc)
        centre = getattr(exc, "centre", points.mean(axis=0))
    try:
        cx, cy, f, _ = weighted_closed_form([dataclasses.replace(a, straight=False) for a in arcs])
        return cx, cy, f, note
    except ValueError:
        pass
    rms = float(np.sqrt(((points - centre) ** 2).sum(axis=1).mean()))
    return float(centre[0]), float(centre[1]), max(rms, 1e-9) / 2, note


@dataclass(frozen=True)
class FitTest:
    """Goodness of fit: do the line images belong to one camera?

    The joint model (shared intrinsics, 2 parameters per line) is nested in the per-line circle fits (3
    parameters each): ``F = ((rss_joint - rss_lines) / d1) / (rss_lines / d2)``, ``d1 = max(N - 3, 1)``
    (``N`` lines; for ``N = 3`` the models have equally many parameters and any excess is misfit),
    ``d2 = m - 3 N`` (``m`` points), is ``F(d1, d2)`` when they do; ``p`` its upper tail, ``rejected``
    when ``p < alpha``.
    """

    F: float
    d1: int
    d2: int
    p: float
    alpha: float

    @property
    def rejected(self) -> bool:
        return bool(self.p < self.alpha)


#: Significance level of the goodness-of-fit test (:class:`FitTest`).
FIT_ALPHA = 1e-3


def fit_test(rss_joint: float, rss_lines: float, n_lines: int, m: int, floor: float) -> FitTest | None:
    """:class:`FitTest`, or None when there is no residual degree of freedom (3 points per line)."""
    d1, d2 = max(n_lines - 3, 1), m - 3 * n_lines
    if d2 < 1:
        return None
    s2 = max(rss_lines / d2, floor * floor)
    F = max(rss_joint - rss_lines, 0.0) / d1 / s2
    return FitTest(F, d1, d2, f_upper_tail(F, d1, d2), FIT_ALPHA)


# --------------------------------------------------------------------------------------------------
# Calibration
# --------------------------------------------------------------------------------------------------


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

    1. each line image: a circle and a straight line fitted geometrically, and the F-test between them
       (:func:`.fits.fit_circle_or_line`); with ``aspect_skew``, first a joint conic fit of the curved line
       images with one shared quadratic part ``Q ~ L^-T L^-1`` gives ``L`` (Cholesky), and the fits are
       repeated on the undistorted points ``L^-1 q``;
    2. ``(c_x, c_y, f)`` from Eq. (4), every row weighted by its standard deviation, the straight line
       images as lines through the centre (:func:`weighted_closed_form`);
    3. initial normals ``n_i ~ ((c - d_i) / 2f, 1)`` (``(n_line, 0)`` for a straight line image);
    4. if ``refine``: Levenberg-Marquardt on ``(c_x, c_y, f[, alpha, tau])`` and all normals, minimising
       the distances of the points to their line images (:func:`.camera.lift_distances`);
    5. the identifiability test at the solution (:func:`.lm.identifiability`).

    ``ValueError`` for bad input (fewer than 3 line images or 3 points on one, non-finite points, a
    non-real ``f``); :class:`.inputs.DegenerateDataError` (a ``ValueError``) when the data do not determine
    the camera: :class:`.inputs.TooFewLinesError` (e.g. no curved line image: straight ones say nothing
    about ``f``), :class:`.inputs.ConcurrentLinesError` (normals on one great circle: concurrent or
    parallel lines), or the generic class. ``circle_method`` is accepted for compatibility (the fits are
    geometric, started from the straight line and the Pratt circle).
    """
    if circle_method not in ("kasa", "pratt"):
        raise ValueError(f"unknown circle fit method {circle_method!r} (use 'kasa' or 'pratt')")
    what = "calibrate_parabolic"
    L = _as_lines(lines, 3, 3, what)
    arcs, straight, curved = classify_line_images(L, what, "the focal length")
    aspect, skew = 1.0, 0.0
    if aspect_skew:
        if any(len(L[i]) < 5 for i in curved):
            raise ValueError("calibrate_parabolic(aspect_skew=True): every line image needs >= 5 points")
        aspect, skew = _aspect_skew_from_ellipses([L[i] for i in curved])
        Bm = np.linalg.inv(np.array([[1.0, skew], [0.0, aspect]]))  # undistortion: q' = B q
        arcs = [
            dataclasses.replace(fit_circle_or_line(P @ Bm.T), straight=a.straight)
            for P, a in zip(L, arcs, strict=True)
        ]
    cxu, cyu, f0, note = _initial_camera(
        arcs, np.vstack([P @ Bm.T for P in L]) if aspect_skew else np.vstack(L)
    )
    Am = np.array([[1.0, skew], [0.0, aspect]])
    c0 = Am @ np.array([cxu, cyu])
    normals = _initial_normals(arcs, cxu, cyu, f0)
    closed = (float(c0[0]), float(c0[1]), f0)
    none = [Circle(math.nan, math.nan, math.inf, math.sqrt(a.rss_line / a.k)) for a in arcs]
    circles = tuple(None if a.straight else a.circle() for a in arcs)
    circles = tuple(c if c is not None else e for c, e in zip(circles, none, strict=True))
    start = {"cx": c0[0], "cy": c0[1], "g": 2 * f0, "aspect": aspect, "skew": skew}
    fixed: dict[str, float] = {"l": 1.0}
    if not aspect_skew:
        fixed.update(aspect=1.0, skew=0.0)
    model = _Model(L, fixed, start, normals, residual="lift")
    x = model.x0()
    if refine:
        vals, n, r, J = model.solve(iterations)
        x = model.x_opt
    else:
        vals, n = model.unpack(x)
        r, J = model.residuals(x), model.jacobian(x)
    if not (vals["g"] > 0 and np.all(np.isfinite(list(vals.values()))) and np.all(np.isfinite(r))):
        x0 = model.x0()
        J0, r0 = model.jacobian(x0), model.residuals(x0)
        i0 = identifiability(
            J0, r0, model.free, [2 * f0 if k in ("cx", "cy", "g") else 1.0 for k in model.free]
        )
        test0 = great_circle_test(model.unpack(x0)[1], normal_covariances(model, x0, J0, i0.s))
        if not test0.rejected:
            raise concurrent_error(what, model.unpack(x0)[1], test0, i0)
        raise ValueError(
            f"{what}: the refinement diverged (non-positive or non-finite focal length)"
            + (f"; the closed form had found {note}" if note else "")
        )
    g = float(vals["g"])
    scales = [g if k in ("cx", "cy", "g") else 1.0 for k in model.free]
    ident = identifiability(J, r, model.free, scales, noise_floor=1e-9 * g)
    goodness = None
    if refine and not aspect_skew:  # (goodness of fit only at the optimum)
        rss_lines = sum(a.rss_circle for a in arcs)
        goodness = fit_test(float(r @ r), rss_lines, len(L), len(r), 1e-9 * g)
        if goodness is not None and goodness.rejected:
            gt = goodness
            rms_joint, rms_lines = math.sqrt(float(r @ r) / len(r)), math.sqrt(rss_lines / len(r))
            raise ValueError(
                f"{what}: the line images are not those of one parabolic camera: the joint fit leaves "
                f"residuals (RMS {rms_joint:.3g} px) beyond those of the separate circle fits (RMS "
                f"{rms_lines:.3g} px; F = {gt.F:.3g} on ({gt.d1}, {gt.d2}) degrees of freedom, "
                f"p = {gt.p:.2g} "
                f"< {gt.alpha:g})" + (f"; the closed form had found {note}" if note else "")
            )
    circle_test = great_circle_test(n, normal_covariances(model, x, J, ident.s))
    if not circle_test.rejected:
        raise concurrent_error(what, n, circle_test, ident)
    if not ident.identified:
        raise degeneracy_error(what, _orient(n), ident, 3, "a one-parameter family of (c_x, c_y, f)")
    std = {("f" if k == "g" else k): (v / 2 if k == "g" else v) for k, v in ident.std.items()}
    return ParabolicCalibration(
        cx=float(vals["cx"]),
        cy=float(vals["cy"]),
        f=g / 2,
        aspect=float(vals["aspect"]),
        skew=float(vals["skew"]),
        normals=_orient(n),
        rms=float(np.sqrt(np.mean(r**2))),
        closed_form=closed,
        circles=circles,
        std=std,
        straight=straight,
        noise=ident.s,
        identifiability=ident,
        great_circle=circle_test,
        goodness=goodness,
    )
