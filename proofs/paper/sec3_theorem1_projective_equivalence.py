"""Theorem 1 (Projective Equivalence) and its corollaries (Section 3).

Each case takes the mirror of the paper (mu = 0, lambda = 2p unless stated), builds its catadioptric
projection in 3D, and obtains (l, m) of s_{l,m} from the solution of Lemma 2, Step 3:

* elliptic (0 < eps < 1) and hyperbolic (eps > 1): substitution lambda = 2p, mu = 0;
* parabolic (eps = 1): the same at eps = 1, with F2 the point at infinity of the axis (the limit of
  the homogeneous second focus);
* perspective: the limit eps -> oo with lambda = 2 f (eps^2 - 1)/eps and mu = -3f; the mirror is the
  limit of Q/(1 - eps^2), a double plane, and F2 the limit of the second focus.

The 3D claims re-check each case independently of the 2D lemma: the 3D construction with the case's own
mirror, camera centre and image plane equals s_{l,m}.
"""

from __future__ import annotations

import sympy as sp

from ..kernel import symbols as S
from ..kernel.domains import (
    ECC_ELLIPTIC,
    ECC_HYPERBOLIC,
    FOCAL,
    MIRROR_P,
    ORTHONORMAL,
    SPACE,
    SPHERE_L1,
    Factor,
    domain,
    rational_between,
)
from ..kernel.engine import Relation
from ..kernel.geometry import drop_axis, point_on_hyperplane, vec
from ..kernel.registry import claim, quantity
from .sec3_lemma2_sphere_equivalence import (
    SIGN_M,
    catadioptric_images_3d,
    latus_rectum_2d,
    lemma2_l,
    lemma2_m,
    quadric_3d,
    second_focus_2d,
    second_focus_3d,
    spherical_projection_pair,
)

eps, lam, mu, p, f = S.eps, S.lam, S.mu, S.p, S.f

D_ELL = domain("elliptic mirror", ECC_ELLIPTIC, MIRROR_P)
D_HYP = domain("hyperbolic mirror", ECC_HYPERBOLIC, MIRROR_P)
D_PAR = domain("parabolic mirror", MIRROR_P)
D_PER = domain("planar mirror, perspective camera", FOCAL)
D3 = {
    "elliptic": domain("space point, elliptic mirror", SPACE, ECC_ELLIPTIC, MIRROR_P),
    "parabolic": domain("space point, parabolic mirror", SPACE, MIRROR_P),
    "hyperbolic": domain("space point, hyperbolic mirror", SPACE, ECC_HYPERBOLIC, MIRROR_P),
    "perspective": domain("space point, perspective", SPACE, FOCAL),
}
DOMAIN = {"elliptic": D_ELL, "parabolic": D_PAR, "hyperbolic": D_HYP, "perspective": D_PER}
STANDARD = {lam: 2 * p, mu: 0}
PERSPECTIVE = {lam: 2 * f * (eps**2 - 1) / eps, mu: -3 * f}


def _at(e: sp.Expr, case: str) -> sp.Expr:
    if case in ("elliptic", "hyperbolic"):
        return sp.factor(e.subs(STANDARD))
    if case == "parabolic":
        return sp.factor(e.subs(STANDARD).subs(eps, 1))
    return sp.factor(sp.limit(sp.factor(e.subs(PERSPECTIVE)), eps, sp.oo))


def sphere_parameters(case: str) -> tuple[sp.Expr, sp.Expr]:
    """(l, m) of s_{l,m} for a case of Theorem 1; m in the s_{l,m} sign convention."""
    return _at(lemma2_l(), case), _at(-lemma2_m(), case)


def mirror(case: str) -> tuple[sp.Matrix, sp.Matrix, sp.Matrix]:
    """(quadric, F2, image plane) of the case's catadioptric projection, in 3D homogeneous coordinates."""
    if case in ("elliptic", "hyperbolic"):
        return quadric_3d().subs(STANDARD), second_focus_3d().subs(STANDARD), vec(0, 0, 1, 0)
    if case == "parabolic":
        F2h = (second_focus_3d().subs(STANDARD) * (1 - eps**2)).applyfunc(sp.cancel)
        F2 = F2h.applyfunc(lambda e: sp.limit(e, eps, 1))
        return quadric_3d().subs(STANDARD).subs(eps, 1), F2, vec(0, 0, 1, 0)
    Q = (
        (quadric_3d() / (1 - eps**2))
        .subs(PERSPECTIVE)
        .applyfunc(lambda e: sp.limit(sp.cancel(e), eps, sp.oo))
    )
    F2 = second_focus_3d().subs(PERSPECTIVE).applyfunc(sp.cancel)
    F2 = F2.applyfunc(lambda e: sp.limit(e, eps, sp.oo))
    return Q, F2, vec(0, 0, 1, -mu).subs(PERSPECTIVE)


CASES = ("elliptic", "parabolic", "hyperbolic", "perspective")
WHERE = {c: f"Sec. 3, Theorem 1, case {i + 1}" for i, c in enumerate(CASES)}


def _register(case: str) -> None:
    """The quantities l, m, F2, mirror and the equivalence claim of one case of Theorem 1 (table CASES)."""
    quantity(
        f"theorem1.{case}.l",
        WHERE[case],
        f"l of s_(l,m) for the {case} case",
        Relation.EQUAL,
        DOMAIN[case],
    )(lambda: sphere_parameters(case)[0])
    quantity(
        f"theorem1.{case}.m",
        WHERE[case],
        f"m of s_(l,m) for the {case} case",
        Relation.EQUAL,
        DOMAIN[case],
        convention=SIGN_M,
    )(lambda: sphere_parameters(case)[1])
    quantity(
        f"theorem1.{case}.F2",
        WHERE[case],
        f"second focus F2 of the {case} mirror",
        Relation.PROPORTIONAL,
        DOMAIN[case],
    )(lambda: mirror(case)[1])
    quantity(
        f"theorem1.{case}.mirror",
        WHERE[case],
        f"quadric of the {case} mirror",
        Relation.PROPORTIONAL,
        DOMAIN[case],
    )(lambda: mirror(case)[0])
    claim(
        f"theorem1.{case}.equivalence",
        where=WHERE[case],
        statement=f"the {case} catadioptric projection q(c, F1, F2, p) equals s_(l,m) with the derived l, m",
        relation=Relation.SAME_PAIR,
        on=D3[case],
        derived=lambda: catadioptric_images_3d(*mirror(case)),
        candidate=lambda: spherical_projection_pair(*sphere_parameters(case)),
        convention=SIGN_M,
        labelled=True,
    )


for _case in CASES:
    _register(_case)


claim(
    "theorem1.corollary3.reciprocal",
    where="Sec. 3, Theorem 1, Corollary 3",
    statement="reciprocal eccentricities give the same l: l(1/eps) = l(eps)",
    relation=Relation.EQUAL,
    on=D_HYP,
    derived=lambda: lemma2_l().subs(eps, 1 / eps),
    candidate=lemma2_l,
)


# -- further statements of Theorem 1 and its figure ---------------------------------------------------


def _latus_rectum(case: str) -> sp.Expr:
    Q, _, _ = mirror(case)
    X = sp.Matrix([S.x, 0, 0, 1])  # the chord through F1 perpendicular to the axis (plane z = 0)
    xs = sp.solve(sp.expand((X.T * Q * X)[0]), S.x)
    return sp.factor(abs(xs[0] - xs[1]))


for _case in ("elliptic", "parabolic", "hyperbolic"):
    quantity(
        f"theorem1.{_case}.latus_rectum",
        WHERE[_case],
        f"latus rectum of the {_case} mirror",
        Relation.EQUAL,
        DOMAIN[_case],
    )((lambda c: lambda: _latus_rectum(c))(_case))


D_EPSD = domain(
    "eccentricity eps'", Factor((S.epsd,), lambda rng: {S.epsd: rational_between(rng, 0, 6)}, "eps' > 0")
)
quantity(
    "theorem1.corollary3.l_prime",
    "Sec. 3, Theorem 1, Corollary 3",
    "l for the eccentricity eps'",
    Relation.EQUAL,
    D_EPSD,
)(lambda: lemma2_l().subs(eps, S.epsd))


@quantity(
    "theorem1.perspective.mirror_plane",
    WHERE["perspective"],
    "the plane of the limit double-plane mirror",
    Relation.PROPORTIONAL,
    D_PER,
)
def perspective_mirror_plane() -> sp.Matrix:
    Q = mirror("perspective")[0]
    if Q.rank() != 1:
        raise AssertionError("the perspective mirror is not a double plane")
    k = next(j for j in range(4) if Q[j, j] != 0)
    return Q[:, k]


# -- each case's lambda and mu, and the catadioptric map itself -----------------------------------------

_lam_s, _mu_s = sp.Symbol("lambda_s", positive=True), sp.Symbol("mu_s", real=True)


def mirror_parameters(case: str) -> tuple[sp.Expr, sp.Expr]:
    """(lambda, mu) of the case, solved from its set-up (not read from the STANDARD/PERSPECTIVE tables):

    * a conic mirror whose latus rectum is 4p (Lemma 2's latus rectum, solved for lambda) and the image
      plane through F1 perpendicular to the axis (the paper's p = [0, 0, 1, 0], i.e. z = mu = 0);
    * perspective: the planar mirror a distance 2f from F1, so that F2 is the reflection of F1 in it,
      z = -4f, for every eps (Lemma 2's F2 solved for lambda); the image plane of the camera at F2 with
      focal length f, between F2 and the mirror: z = mu = -4f + f.
    """
    if case in ("elliptic", "parabolic", "hyperbolic"):
        rectum = latus_rectum_2d().subs(lam, _lam_s)
        lam_ = sp.solve(sp.Eq(rectum, 4 * p), _lam_s)
        plane = mirror(case)[2]
        mu_ = sp.solve(sp.Eq(plane[3] / plane[2], -_mu_s), _mu_s)
        if len(lam_) != 1 or len(mu_) != 1:
            raise AssertionError(f"{case}: expected one lambda and one mu, got {lam_}, {mu_}")
        return sp.factor(lam_[0]), sp.factor(mu_[0])
    if case != "perspective":
        raise ValueError(f"unknown case {case!r}")
    F2 = second_focus_3d().subs(lam, _lam_s)
    mirror_z = -2 * f
    lam_ = sp.solve(sp.Eq(F2[2] / F2[3], 2 * mirror_z), _lam_s)
    if len(lam_) != 1:
        raise AssertionError(f"perspective: expected one lambda, got {lam_}")
    return sp.factor(lam_[0]), sp.factor(2 * mirror_z + f)


D_PER_EPS = domain("perspective camera, eccentricity eps > 1 (before the limit)", FOCAL, ECC_HYPERBOLIC)
PARAMETER_DOMAIN = {**DOMAIN, "perspective": D_PER_EPS}


def _register_parameters(case: str) -> None:
    """The quantities lambda and mu of one case of Theorem 1 (table CASES)."""
    quantity(
        f"theorem1.{case}.lambda",
        WHERE[case],
        f"lambda (semi-latus rectum) of the {case} mirror |X| = eps z + lambda"
        + (" as eps -> oo (F2 kept at z = -4f)" if case == "perspective" else ""),
        Relation.EQUAL,
        PARAMETER_DOMAIN[case],
    )(lambda: mirror_parameters(case)[0])
    quantity(
        f"theorem1.{case}.mu",
        WHERE[case],
        f"mu of the {case} case: the image plane is z = mu (p = [0, 0, 1, -mu])",
        Relation.EQUAL,
        DOMAIN[case],
    )(lambda: mirror_parameters(case)[1])


for _case in CASES:
    _register_parameters(_case)


@quantity(
    "theorem1.perspective.F2_2d",
    WHERE["perspective"],
    "second focus F2 of Lemma 2's conic (2D, (0, y, w)) in the perspective limit: lambda = 2f(eps^2 - 1)"
    "/eps, mu = -3f, eps -> oo",
    Relation.PROPORTIONAL,
    D_PER,
)
def perspective_second_focus_2d() -> sp.Matrix:
    lam_, mu_ = mirror_parameters("perspective")
    F2 = second_focus_2d().subs({lam: lam_, mu: mu_}).applyfunc(sp.cancel)
    return F2.applyfunc(lambda e: sp.factor(sp.limit(e, eps, sp.oo)))


def mirror_image(case: str) -> sp.Matrix:
    """The image the mirror forms of the scene point X = (x, y, z): the point R = theta X of the ray from
    F1 towards X on the mirror |R| = eps R_z + lambda (theta = lambda / (|X| - eps z); for the
    perspective case its limit), projected from F2 to the image plane; image-plane coordinates (x, y, w)."""
    r = sp.sqrt(S.x**2 + S.y**2 + S.z**2)
    lam_, _ = mirror_parameters(case)
    theta = lam_ / (r - eps * S.z)
    if case == "parabolic":
        theta = theta.subs(eps, 1)
    elif case == "perspective":
        theta = sp.limit(theta, eps, sp.oo)
    _, F2, plane = mirror(case)
    R = sp.Matrix([theta * S.x, theta * S.y, theta * S.z, 1])
    image = point_on_hyperplane(F2, R, plane)
    return drop_axis(image, 2).applyfunc(lambda e: sp.factor(sp.cancel(e)))


def _register_map(case: str) -> None:
    """The catadioptric map of one case of Theorem 1 (table CASES): the image and the pair q(c, F1, F2, p)."""
    quantity(
        f"theorem1.{case}.image",
        WHERE[case],
        f"the image (x, y, w) on the image plane that the {case} mirror forms of the scene point (x, y, z)",
        Relation.PROPORTIONAL,
        D3[case],
    )(lambda: mirror_image(case))
    if case == "perspective":  # antipodal points have one image: the pair is one point twice
        return
    quantity(
        f"theorem1.{case}.images",
        WHERE[case],
        f"the image pair q(c, F1, F2, p)(x, y, z) of the {case} case: both points where the line F1 X meets "
        "the mirror quadric, projected from F2 (an enumeration)",
        Relation.SAME_PAIR,
        D3[case],
    )(lambda: catadioptric_images_3d(*mirror(case)))


for _case in CASES:
    _register_map(_case)


claim(
    "theorem1.fig5.limits",
    where="Sec. 3, Fig. 5",
    statement="the second projection centre is the north pole (l = 1) for the parabola and the centre "
    "(l -> 0) as eps -> oo",
    relation=Relation.EQUAL,
    on=domain("none"),
    derived=lambda: sp.Matrix([lemma2_l().subs(eps, 1), sp.limit(lemma2_l(), eps, sp.oo)]),
    candidate=lambda: sp.Matrix([1, 0]),
)

_d = sp.Symbol("d", positive=True)


def _bisector_camera() -> tuple[sp.Expr, sp.Expr]:
    """Mirror plane z = -d used as image plane (mu = -d): (m of s_{0,m}, half the distance F1F2)."""
    sub = {lam: _d * (eps**2 - 1) / eps, mu: -_d}
    m_ = sp.limit(sp.factor(-lemma2_m().subs(sub)), eps, sp.oo)
    F2 = second_focus_3d().subs(sub).applyfunc(lambda e: sp.limit(sp.cancel(e), eps, sp.oo))
    return m_, sp.factor(sp.sqrt(F2[2] ** 2) / 2)


claim(
    "theorem1.perspective.bisector_focal_length",
    where="Sec. 3 (degenerate line conic)",
    statement="with the image plane on the mirror line, the perspective focal length is half the distance "
    "F1F2",
    relation=Relation.EQUAL,
    on=domain("distance d", Factor((_d,), lambda rng: {_d: rational_between(rng, 0, 5)}, "d > 0")),
    derived=lambda: _bisector_camera()[0],
    candidate=lambda: _bisector_camera()[1],
)


def _orthogonality_residual() -> sp.Expr:
    """For l = 1 and orthonormal n, m: |c_n - c_m|^2 - r_n^2 - r_m^2 of the two line-image circles."""
    from .sec3p2_line_images import conic

    def circle(nrm: tuple[sp.Expr, sp.Expr, sp.Expr]) -> tuple[sp.Matrix, sp.Expr]:
        C = conic().subs({S.l: 1, S.nx: nrm[0], S.ny: nrm[1], S.nz: nrm[2]}, simultaneous=True)
        c = sp.Matrix([-C[0, 2] / C[0, 0], -C[1, 2] / C[0, 0]])
        return c, c.dot(c) - C[2, 2] / C[0, 0]

    c1, r1 = circle((S.nx, S.ny, S.nz))
    c2, r2 = circle((S.mx, S.my, S.mz))
    return sp.factor((c1 - c2).dot(c1 - c2) - r1 - r2)


claim(
    "theorem1.corollary1.orthogonal_horizons",
    where="Sec. 3, Theorem 1, Corollary 1",
    statement="parabolic: the images of two perpendicular great circles are orthogonal circles "
    "(|c1 - c2|^2 = r1^2 + r2^2)",
    relation=Relation.EQUAL,
    on=domain("orthonormal n, m; parabolic m", ORTHONORMAL, SPHERE_L1),
    derived=_orthogonality_residual,
    candidate=lambda: 0,
)
