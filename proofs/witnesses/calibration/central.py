"""Hyperbolic / elliptic (central) calibration with unknown ``l`` (not in the paper).

No confident wrong answer, as for the parabolic camera (:mod:`.parabolic`): straight line images (lines
whose planes contain the axis; for ``l < 1`` the conic degenerates to a double line through the centre)
are recognised by the F-test of :func:`.fits.fit_circle_or_line` and enter the initialisation as lines
through the image centre; the refinement measures each point's distance to the *visible* part of its
line image (:func:`.camera.lift_distances`: smooth through ``n_z = 0``, and a point can never be
explained by the branch of a hyperbola that images the part of the great circle behind the projection
centre); at the solution the identifiability test (:func:`.lm.identifiability`, the same threshold)
decides, and the standard deviations are the first-order ones -- with ``l`` free also when the optimum
sits at the bound ``l = 1``. Only ``l`` is identifiable, not the mirror: ``eps`` and ``1/eps`` give the
same images. A hyperbolic mirror with this ``l`` sees only the directions ``s_z < 1/eps_h``;
:attr:`CentralCalibration.eps_hyperbolic` raises :class:`.inputs.NotVisibleError` when the calibration puts
image points outside them (scene points that mirror cannot see).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike

from .camera import camera_matrix, lift
from .fits import CircleOrLine, classify_line_images, fit_conic
from .inputs import Array, NotVisibleError, _as_lines
from .lm import Identifiability, _Model, identifiability
from .parabolic import _initial_camera, _orient, degeneracy_error

#: Line images with (a^2 - b^2)/a^2 below this are treated as circles when locating the centre by axes.
MIN_ECCENTRICITY = 0.01
#: Iterations each initialisation is refined for; those within :data:`RACE_FACTOR` of the lowest cost are
#: then refined to convergence and the best kept (a narrow valley in ``(g, l)``: a start that is behind
#: after a few iterations may end lower).
RACE_ITERATIONS = 25
RACE_FACTOR = 10.0
#: The values of ``l`` the circle initialisation is started from (a narrow valley in ``(g, l)`` has local
#: minima near ``l = 0``; starting from several ``l`` finds the global one).
CIRCLE_L = (1.0, 0.8, 0.5)


@dataclass(frozen=True)
class CentralCalibration:
    """Result of :func:`calibrate_central`.

    ``g`` is the focal scale of ``K`` (``f_K (l + m)``; horizon radius ``g / l``), ``l`` the sphere-model
    parameter; ``eps_hyperbolic = (1 + sqrt(1 - l^2)) / l`` and ``eps_elliptic = 1 / eps_hyperbolic`` are
    the two mirrors with this ``l`` (indistinguishable from images). ``init`` holds the closed-form
    initial ``(c_x, c_y, g, l)``; ``l_at_bound`` says the unconstrained optimum had ``l > 1`` and ``l`` was
    fixed to 1 (``std['l']`` is then that of ``l`` free at the bound). ``straight`` lists the straight
    line images, ``noise`` the noise estimated from the residuals, ``max_sz`` the largest ``s_z`` of the
    points lifted to the sphere.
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
    straight: tuple[int, ...] = ()
    noise: float = float("nan")
    max_sz: float = float("nan")
    identifiability: Identifiability | None = field(default=None, repr=False)

    @property
    def K(self) -> Array:
        return camera_matrix(self.cx, self.cy, self.g, self.aspect, self.skew)

    @property
    def hyperbolic_sees_all(self) -> bool:
        """Whether the hyperbolic mirror with this ``l`` sees every lifted point (``s_z < 1/eps_h``)."""
        return bool(self.max_sz < 1 / ((1 + math.sqrt(max(1 - self.l**2, 0.0))) / self.l))

    @property
    def eps_hyperbolic(self) -> float:
        """The hyperbolic mirror's eccentricity; :class:`NotVisibleError` when that mirror cannot see
        some of the calibration's points (it sees ``s_z < 1/eps_h`` only; the elliptic mirror sees them)."""
        eps = (1 + math.sqrt(max(1 - self.l**2, 0.0))) / self.l
        if not self.max_sz < 1 / eps:
            raise NotVisibleError(
                f"no hyperbolic mirror with l = {self.l:.6g} images these points: lifted to the sphere they "
                f"reach s_z = {self.max_sz:.4g} >= 1/eps = {1 / eps:.4g}, directions that mirror cannot see "
                "(the elliptic mirror with the same l can)"
            )
        return eps

    @property
    def eps_elliptic(self) -> float:
        return 1 / ((1 + math.sqrt(max(1 - self.l**2, 0.0))) / self.l)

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
    """Weighted least-squares intersection of the major axes (and of the straight line images, which pass
    through the centre: weight 1); returns (c, conditioning in [0, 1])."""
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


def _straight_as_axes(arcs: Sequence[CircleOrLine]) -> list[_ConicData]:
    """A straight line image is a line through the centre, like a major axis (weight 1)."""
    out = []
    for a in arcs:
        n = np.array([math.cos(a.line_phi), math.sin(a.line_phi)])
        out.append(_ConicData(a.origin + a.line_d * n, np.array([-n[1], n[0]]), math.nan, math.nan, 1.0))
    return out


def _init_from_axes(
    lines: list[Array], straight: Sequence[CircleOrLine], centre_guess: Array | None
) -> tuple[float, float, float, float]:
    """The closed forms of :mod:`proofs.paper.sec5_calibration` (Sec. 5 of the module) from conic fits of
    the curved line images ``lines``; the straight ones locate the centre only."""
    data = []
    for i, P in enumerate(lines):
        d = _conic_data(fit_conic(P), f"line image {i}")
        if d is not None:
            data.append(d)
    if centre_guess is not None:
        c = np.asarray(centre_guess, dtype=float)
    else:
        eccentric = [d for d in data if d.weight > MIN_ECCENTRICITY] + _straight_as_axes(straight)
        if len(eccentric) < 2:
            raise ValueError(
                f"calibrate_central: fewer than 2 line images are visibly eccentric ((a^2 - b^2)/a^2 > "
                f"{MIN_ECCENTRICITY}) or straight: their axes do not locate the image centre (l close to 1?)"
            )
        c, cond = _centre_from_axes(eccentric)
        if not np.all(np.isfinite(c)) or cond < 1e-3:
            raise ValueError(
                f"calibrate_central: the major axes of the line images do not determine the image centre "
                f"(conditioning {cond:.1e}: parallel axes, or near-circular line images); pass centre_guess"
            )
    R2s = []
    for d in data:
        delta2 = float(((d.centre - c) ** 2).sum())
        R2 = d.B2 * (1 - delta2 / d.A2)
        if R2 > 0:
            R2s.append(R2)
    if not R2s:
        raise ValueError("calibrate_central: no line image gives a real horizon radius (bad centre?)")
    R2 = float(np.median(R2s))
    l2s = []
    for d in data:
        den = d.B2 * (d.B2 - R2)
        if abs(den) > 0 and d.weight > 1e-3:
            l2s.append((d.B2**2 - R2 * d.A2) / den)
    l2 = float(np.clip(np.median(l2s), 1e-4, 1.0)) if l2s else 1.0
    ll = math.sqrt(l2)
    return float(c[0]), float(c[1]), ll * math.sqrt(R2), ll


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
    each. Each line image is first tested for being straight (:func:`.fits.fit_circle_or_line`).
    Initialisations (both are tried when possible and the better refined one is kept):

    * ``axes``: conic fits of the curved line images; the image centre as the intersection of their major
      axes and of the straight line images; per conic ``R^2 = B2 (1 - delta^2 / A2)``, ``l^2 = (B2^2 -
      R^2 A2) / (B2 (B2 - R^2))``; medians; ``g = l R``;
    * ``circles`` (>= 3 lines, or when ``axes`` fails): the parabolic closed form with ``l = 1``
      (:func:`.parabolic.weighted_closed_form`), and with ``g`` scaled for the other ``l`` of
      :data:`CIRCLE_L`.

    Each is refined for :data:`RACE_ITERATIONS` iterations, the promising ones to convergence.

    Then the normals by lifting the points to the sphere and a Levenberg-Marquardt refinement of all
    parameters minimising the distances to the visible parts of the line images, and the identifiability
    test. ``ValueError`` for bad input or when no initialisation applies; :class:`.inputs.TooFewLinesError`
    when all line images are straight (they fix the centre only) or fewer than 2 lines are distinct, the
    other :class:`.inputs.DegenerateDataError` when the data do not determine the camera.
    """
    what = "calibrate_central"
    L = _as_lines(lines, 2, 5, what)
    arcs, straight, curved = classify_line_images(L, what, "g or l")
    cg = None if centre_guess is None else np.asarray(centre_guess, dtype=float)
    if cg is not None and (cg.shape != (2,) or not np.all(np.isfinite(cg))):
        raise ValueError(f"centre_guess must be 2 finite numbers, got {centre_guess!r}")
    inits: list[tuple[str, tuple[float, float, float, float]]] = []
    errors = []
    try:
        inits.append(("axes", _init_from_axes([L[i] for i in curved], [arcs[i] for i in straight], cg)))
    except (ValueError, np.linalg.LinAlgError) as exc:
        errors.append(f"axes: {exc}")
    if len(L) >= 3 or not inits:  # the line images as circles (l = 1); the horizon radius g / l ~ 2 f
        cx, cy, f, _ = _initial_camera(arcs, np.vstack(L))
        inits += [
            ("circles" if ll == 1 else f"circles, l = {ll}", (cx, cy, 2 * f * ll, ll)) for ll in CIRCLE_L
        ]
    if not inits:
        raise ValueError(f"{what}: no initialisation applies (" + "; ".join(errors) + ")")
    fixed = {} if aspect_skew else {"aspect": 1.0, "skew": 0.0}
    # every initialisation is refined for a few iterations, the best one to convergence
    trial = []
    for name, (cx, cy, g, ll) in inits:
        K = camera_matrix(cx, cy, g)
        normals = _normals_by_lifting(L, ll, K)
        start = {"cx": cx, "cy": cy, "g": g, "l": ll, "aspect": 1.0, "skew": 0.0}
        model = _Model(L, fixed, start, normals, residual="lift", horizon=True)
        vals, n, r, J = model.solve(RACE_ITERATIONS)
        cost = float(r @ r)
        if np.isfinite(cost) and vals["g"] > 0 and vals["l"] > 0:
            trial.append((cost, name, (cx, cy, g, ll), model))
    best = None
    if trial:
        lowest = min(e[0] for e in trial)
    for cost, name, init, model in sorted(trial, key=lambda e: e[0]):
        if cost > RACE_FACTOR * lowest:
            continue
        vals, n, r, J = model.solve(iterations, model.x_opt)
        at_bound = False
        if vals["l"] > 1:
            at_bound = True
            model = _Model(L, {**fixed, "l": 1.0}, dict(vals), n, residual="lift")
            vals, n, r, J = model.solve(iterations)
        final = float(r @ r)
        if np.isfinite(final) and vals["g"] > 0 and vals["l"] > 0 and (best is None or final < best[0]):
            best = (final, name, init, vals, n, r, J, model, at_bound)
    if best is None:
        raise ValueError(f"{what}: the refinement diverged from every initialisation")
    _, name, init, vals, n, r, J, model, at_bound = best
    if at_bound:  # the covariance with l free, at the bound
        model = _Model(L, fixed, dict(vals), n, residual="lift")
        x = model.x0()
        r, J = model.residuals(x), model.jacobian(x)
    else:
        J = model.jacobian_in_g(model.x_opt, J)
    gs = float(vals["g"])
    scales = [gs if k in ("cx", "cy", "g") else 1.0 for k in model.free]
    ident = identifiability(J, r, model.free, scales, noise_floor=1e-9 * gs)
    if not ident.identified:
        raise degeneracy_error(what, _orient(n), ident, 2, "a family of cameras", central=True)
    K = camera_matrix(vals["cx"], vals["cy"], gs, vals["aspect"], vals["skew"])
    max_sz = float(lift(np.vstack(L), float(vals["l"]), K)[:, 2].max())
    return CentralCalibration(
        cx=float(vals["cx"]),
        cy=float(vals["cy"]),
        g=gs,
        l=float(vals["l"]),
        aspect=float(vals["aspect"]),
        skew=float(vals["skew"]),
        normals=_orient(n),
        rms=float(np.sqrt(np.mean(r**2))),
        init=init,
        init_method=name,
        l_at_bound=at_bound,
        std=ident.std,
        straight=straight,
        noise=ident.s,
        max_sz=max_sz,
        identifiability=ident,
    )
