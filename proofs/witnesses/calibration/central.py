"""Hyperbolic / elliptic (central) calibration with unknown ``l`` (not in the paper)."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike

from .camera import camera_matrix, lift
from .fits import fit_circle, fit_conic
from .inputs import Array, _as_lines, _check_not_collinear
from .lm import _Model, identifiability
from .parabolic import _orient, eq4_closed_form

#: Line images with (a^2 - b^2)/a^2 below this are treated as circles when locating the centre by axes.
MIN_ECCENTRICITY = 0.01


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
    gs = float(vals["g"])
    ident = identifiability(J, r, model.free, [gs if k in ("cx", "cy", "g") else 1.0 for k in model.free])
    std = ident.std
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
