"""Parabolic calibration (Section 5): Eq. (4) in closed form, optional aspect ratio and skew, joint
refinement."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike

from .camera import camera_matrix
from .fits import Circle, fit_circle
from .inputs import DEGENERATE_TOL, Array, _as_lines, _spread
from .lm import _covariance, _Model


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
