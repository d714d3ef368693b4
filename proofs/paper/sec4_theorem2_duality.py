"""Theorem 2 (Duality, Section 4) and its corollaries.

The duality maps a line image of pi_{l,m} to its foci pair, a point of the dual plane pi_{l',m'}; it
is an involution, and it preserves incidence (join and meet are computed through the sphere, as the
paper defines them for catadioptric planes).
"""

from __future__ import annotations

import sympy as sp

from ..kernel import symbols as S
from ..kernel.domains import ECC_CONIC, PLANE, SPHERE_L1, SPHERE_LM, UNIT_M, UNIT_N, Factor, domain
from ..kernel.engine import Relation
from ..kernel.registry import claim, quantity
from .sec3_lemma2_sphere_equivalence import lemma2_l, spherical_projection_pair
from .sec3p1_point_images import lift_pair
from .sec3p2_line_images import D_N, _on_conic, conic, conic_direct_lm, foci
from .sec4_lemma3_foci_duality import D_LM, dual, image_of

l, m, eps = S.l, S.m, S.eps
nx, ny, nz = S.nx, S.ny, S.nz

claim(
    "theorem2.involution",
    where="Sec. 4, Theorem 2",
    statement="the duality is an involution: (l'', m'') = (l, m)",
    relation=Relation.EQUAL,
    on=D_LM,
    derived=lambda: sp.Matrix(dual(*dual(l, m))),
    candidate=lambda: sp.Matrix([l, m]),
)


# -- Corollaries of Theorem 2 -------------------------------------------------------------------

D_N1 = domain(
    "unit normal, parabolic sphere model",
    Factor((nz, nx, ny), D_N.sample, "|n| = 1", relations=(nx**2 + ny**2 + nz**2 - 1,)),
    SPHERE_L1,
)

claim(
    "theorem2.corollary1.circle",
    where="Sec. 4, Theorem 2, Corollary 1",
    statement="parabolic (l = 1): the line image is a circle (C00 = C11, C01 = 0)",
    relation=Relation.EQUAL,
    on=D_N1,
    derived=lambda: [conic().subs(l, 1)[0, 0] - conic().subs(l, 1)[1, 1], conic().subs(l, 1)[0, 1]],
    candidate=lambda: [0, 0],
)

claim(
    "theorem2.corollary1.centre_is_perspective",
    where="Sec. 4, Theorem 2, Corollary 1",
    statement="parabolic: both foci equal the perspective image s_{0, 1+m}(n) of the normal (focal length "
    "1 + m)",
    relation=Relation.SAME_PAIR,
    on=D_N1,
    derived=lambda: tuple(F.subs(l, 1) for F in foci()),
    candidate=lambda: (lambda P: (P, P))(
        image_of(spherical_projection_pair(0, 1 + m), sp.Matrix([nx, ny, nz]))[0]
    ),
)

D_ECC = domain("eccentricity", ECC_CONIC)
for _name, _dual_eps in (("minus", (1 - eps) / (1 + eps)), ("plus", (1 + eps) / (1 - eps))):
    claim(
        f"theorem2.corollary2.{_name}",
        where="Sec. 4, Theorem 2, Corollary 2",
        statement=f"eps is dual to |{_dual_eps}|: l(eps_dual)^2 = l'(eps)^2 = 1 - l(eps)^2 (both l >= 0)",
        relation=Relation.EQUAL,
        on=D_ECC,
        derived=(lambda e: lambda: sp.factor(lemma2_l().subs(eps, e) ** 2))(_dual_eps),
        candidate=lambda: sp.factor(dual(lemma2_l(), 0)[0] ** 2),
    )


@quantity(
    "duality.self_dual",
    "Sec. 4, Theorem 2, Corollary 3",
    "the eccentricities with l = l' (an unordered pair)",
    Relation.SAME_PAIR,
    domain("none"),
)
def self_dual_eccentricities() -> tuple[sp.Expr, sp.Expr]:
    sols = sorted(
        (sp.radsimp(s_) for s_ in sp.solve(sp.Eq(lemma2_l(), dual(lemma2_l(), 0)[0]), eps)), key=float
    )
    if len(sols) != 2:
        raise AssertionError(f"expected two self-dual eccentricities, got {sols}")
    return sols[0], sols[1]


claim(
    "theorem2.corollary3.self_dual",
    where="Sec. 4, Theorem 2, Corollary 3",
    statement="l = l' exactly for eps = sqrt(2) - 1 and sqrt(2) + 1, where l = 1/sqrt(2)",
    relation=Relation.EQUAL,
    on=domain("none"),
    derived=lambda: sp.Matrix(
        [*self_dual_eccentricities(), *[lemma2_l().subs(eps, e) for e in self_dual_eccentricities()]]
    ),
    candidate=lambda: sp.Matrix([sp.sqrt(2) - 1, sp.sqrt(2) + 1, 1 / sp.sqrt(2), 1 / sp.sqrt(2)]),
)


# -- join, meet and incidence through the sphere -----------------------------------------------------

D_TWO = domain("two unit vectors, sphere model", UNIT_N, UNIT_M, SPHERE_LM)
N1 = sp.Matrix([nx, ny, nz])
N2 = sp.Matrix([S.mx, S.my, S.mz])


def line_image_of(normal: sp.Matrix, ll: sp.Expr, mm: sp.Expr) -> sp.Matrix:
    """C_n for a (not necessarily unit) normal: the direct construction is homogeneous in n."""
    return conic_direct_lm(ll, mm).subs({nx: normal[0], ny: normal[1], nz: normal[2]}, simultaneous=True)


claim(
    "theorem2.join",
    where="Sec. 4 (join on a catadioptric plane)",
    statement="P1 v P2 = s(s^-1(P1) v s^-1(P2)): both points of s_{l,m}(S1) and of s_{l,m}(S2) lie on "
    "C_{S1 x S2}",
    relation=Relation.EQUAL,
    on=D_TWO,
    derived=lambda: [
        _on_conic(line_image_of(N1.cross(N2), l, m), P)
        for Sv in (N1, N2)
        for P in image_of(spherical_projection_pair(l, m), Sv)
    ],
    candidate=lambda: [0, 0, 0, 0],
)

claim(
    "theorem2.meet",
    where="Sec. 4 (meet on a catadioptric plane)",
    statement="l1 ^ l2 = s(s^-1(l1) ^ s^-1(l2)): both points of s_{l,m}(n1 x n2) lie on C_{n1} and on C_{n2}",
    relation=Relation.EQUAL,
    on=D_TWO,
    derived=lambda: [
        _on_conic(line_image_of(Nv, l, m), P)
        for Nv in (N1, N2)
        for P in image_of(spherical_projection_pair(l, m), N1.cross(N2))
    ],
    candidate=lambda: [0, 0, 0, 0],
)

claim(
    "theorem2.incidence",
    where="Sec. 4, Theorem 2 (incidence)",
    statement="the dual of the join is the meet of the duals: by Lemma 3 the foci of P1 v P2 = C_{S1 x S2} "
    "are "
    "s_{l',m'}(S1 x S2); this pair lies on both dual lines C_{S1}(l',m'), C_{S2}(l',m') (foci P1, P2)",
    relation=Relation.EQUAL,
    on=D_TWO,
    derived=lambda: [
        _on_conic(line_image_of(Nv, *dual(l, m)), P)
        for Nv in (N1, N2)
        for P in image_of(spherical_projection_pair(*dual(l, m)), N1.cross(N2))
    ],
    candidate=lambda: [0, 0, 0, 0],
)


def common_real_points(ll: sp.Expr, mm: sp.Expr, n1: sp.Matrix, n2: sp.Matrix) -> int:
    """Number of distinct real finite points on both line images (exact: real roots of the resultant)."""
    u, v = sp.symbols("u v")
    X = sp.Matrix([u, v, 1])
    c1 = sp.expand((X.T * line_image_of(n1, ll, mm) * X)[0])
    c2 = sp.expand((X.T * line_image_of(n2, ll, mm) * X)[0])
    res = sp.Poly(sp.resultant(c1, c2, v), u)
    return len(sp.Poly(sp.sqf_part(res.as_expr()), u).real_roots())


# A configuration found by search where the spurious intersections are real.
_N1_EX = sp.Matrix([sp.Rational(327120, 1582789), sp.Rational(-116928, 121753), sp.Rational(265, 1417)])
_N2_EX = sp.Matrix([sp.Rational(840, 2329), sp.Rational(1575, 2329), sp.Rational(88, 137)])

for _label, _l, _count in (("hyperbolic", sp.Rational(4, 5), 4), ("parabolic", sp.Integer(1), 2)):
    claim(
        f"theorem2.meet_by_intersection.{_label}",
        where="Sec. 4 (is the meet the plain intersection of the two conics?)",
        statement=f"for l = {_l}, m = 1 and two rational normals the line images have {_count} common real "
        f"points "
        + (
            "(the 2 of the meet and 2 spurious: the plain intersection is not the meet)"
            if _count == 4
            else "(exactly the meet: for circles the other two are the circular points)"
        ),
        relation=Relation.EQUAL,
        on=domain("none"),
        derived=(lambda ll: lambda: sp.Integer(common_real_points(ll, 1, _N1_EX, _N2_EX)))(_l),
        candidate=(lambda c: lambda: sp.Integer(c))(_count),
    )


claim(
    "theorem2.corollary1.dual_of_perspective",
    where="Sec. 4, Theorem 2, Corollary 1",
    statement="perspective (l = 0) is dual to parabolic: (l', m') = (1, m - 1)",
    relation=Relation.EQUAL,
    on=D_LM,
    derived=lambda: sp.Matrix(dual(0, m)),
    candidate=lambda: sp.Matrix([1, m - 1]),
)


def _inverse_points_residual() -> list[sp.Expr]:
    """For l = 1: q1 = s(S), q2 = s(-S) and the circle C_S (centre c, radius r): (q1-c).(q2-c) = r^2 and
    (q1-c) x (q2-c) = 0, i.e. q1, q2 are inverse points in the circle (its 'perpendicular bisector')."""
    C = conic().subs(l, 1)
    c = sp.Matrix([-C[0, 2] / C[0, 0], -C[1, 2] / C[0, 0]])
    r2 = c.dot(c) - C[2, 2] / C[0, 0]
    q = [
        sp.Matrix([P[0] / P[2], P[1] / P[2]])
        for P in image_of(spherical_projection_pair(1, m), sp.Matrix([nx, ny, nz]))
    ]
    u, v = q[0] - c, q[1] - c
    return [sp.factor(u.dot(v) - r2), sp.factor(u[0] * v[1] - u[1] * v[0])]


claim(
    "theorem2.corollary1.inverse_points",
    where="Sec. 4, Theorem 2, Corollary 1",
    statement="parabolic: the images of an antipodal pair are inverse points in the circle that is the "
    "image of the dual "
    "great circle (the 'perpendicular bisector' of the pair in the inversive sense)",
    relation=Relation.EQUAL,
    on=D_N1,
    derived=_inverse_points_residual,
    candidate=lambda: [0, 0],
)


@quantity(
    "duality.self_dual_l",
    "Sec. 4, Theorem 2, Corollary 3",
    "l of a self-dual projection: l = l'",
    Relation.EQUAL,
    domain("none"),
)
def self_dual_l() -> sp.Expr:
    sols = [v for v in sp.solve(sp.Eq(l, dual(l, 0)[0]), l) if v.is_positive]
    if len(sols) != 1:
        raise AssertionError(f"expected one positive self-dual l, got {sols}")
    return sols[0]


claim(
    "theorem2.corollary3.fixed_point",
    where="Sec. 4, Theorem 2, Corollary 3",
    statement="for l = 1/sqrt(2) the dual plane is the plane itself: (l', m') = (l, m), so the foci of "
    "a line image are the "
    "projections of its dual points",
    relation=Relation.EQUAL,
    on=D_LM,
    derived=lambda: sp.Matrix(dual(self_dual_l(), m)),
    candidate=lambda: sp.Matrix([self_dual_l(), m]),
)


@quantity(
    "duality.eccentricities",
    "Sec. 4, Theorem 2, Corollary 2",
    "the eccentricities eps_d > 0 with l(eps_d) = l'(eps) (an unordered pair)",
    Relation.SAME_PAIR,
    D_ECC,
)
def dual_eccentricities() -> tuple[sp.Expr, sp.Expr]:
    e = sp.Symbol("e", positive=True)
    target = dual(lemma2_l(), 0)[0]
    # l(e)^2 = l'^2 with both sides >= 0; solve the polynomial equation
    num = sp.numer(sp.together(lemma2_l().subs(eps, e) ** 2 - target**2))
    sols = {sp.factor(r) for r in sp.solve(num, e)}
    # the roots come in pairs +-r; the positive solution of each pair is |r|
    pos = sorted({sp.Abs(r) for r in sols if r.subs(eps, sp.Rational(1, 3)) > 0}, key=sp.default_sort_key)
    return pos[0], pos[1]


def _sphere_meet_of_duals() -> sp.Matrix:
    """The point pair where the dual great circles of P1 and P2 meet: the null space of [P1; P2]."""
    M = sp.Matrix.vstack(N1.T, N2.T)
    ns = M.nullspace()
    if len(ns) != 1:
        raise AssertionError("two distinct points have a one-dimensional common dual")
    return ns[0].applyfunc(sp.factor)


claim(
    "theorem2.sphere_duality",
    where="Sec. 4 (duality on the sphere)",
    statement="P1 v P2 is the dual of (dual P1 ^ dual P2): the great circle through P1, P2 has the normal "
    "found by "
    "intersecting the two dual great circles",
    relation=Relation.PROPORTIONAL,
    on=D_TWO,
    derived=_sphere_meet_of_duals,
    candidate=lambda: N1.cross(N2),
)


# -- Theorem 2's maps, join and meet as quantities -----------------------------------------------------------

quantity(
    "duality.foci_map",
    "Sec. 4, Theorem 2",
    "f_{l,m}: the line image of n in pi_{l,m} -> its foci pair, a point of the dual plane pi_{l',m'} "
    "(homogeneous (u, v, 1); = s_{l',m'}(n) by Lemma 3)",
    Relation.SAME_PAIR,
    D_N,
)(foci)

D_DUAL_POINT = domain("image point of the dual plane, sphere model", PLANE, SPHERE_LM)


@quantity(
    "duality.foci_map_inverse",
    "Sec. 4, Theorem 2 ('their inverse mappings exist')",
    "f_{l,m}^-1 of the image point (x, y) of the dual plane pi_{l',m'}: the line images C_S of pi_{l,m} "
    "(3x3, up to scale) of the two sphere points S over (x, y) (two sheets; an enumeration)",
    Relation.SAME_PAIR,
    D_DUAL_POINT,
)
def foci_map_inverse() -> tuple[sp.Matrix, sp.Matrix]:
    first, second = (
        line_image_of(Sv, l, m).applyfunc(lambda e: sp.factor(sp.radsimp(sp.expand(e))))
        for Sv in lift_pair(*dual(l, m))
    )
    return first, second


@quantity(
    "duality.join",
    "Sec. 4 (P1 v P2 on a catadioptric plane)",
    "the line image through the image points of the sphere points n and m = (m_x, m_y, m_z): "
    "s(s^-1(P1) v s^-1(P2)) = C_{n x m} (3x3, up to scale)",
    Relation.PROPORTIONAL,
    D_TWO,
)
def join() -> sp.Matrix:
    return line_image_of(N1.cross(N2), l, m).applyfunc(sp.factor)


@quantity(
    "duality.meet",
    "Sec. 4 (l1 ^ l2 on a catadioptric plane)",
    "the point pair where the line images of the normals n and m = (m_x, m_y, m_z) meet: s(n x m) "
    "(homogeneous; an enumeration)",
    Relation.SAME_PAIR,
    D_TWO,
)
def meet() -> tuple[sp.Matrix, sp.Matrix]:
    first, second = image_of(spherical_projection_pair(l, m), N1.cross(N2))
    return first.applyfunc(sp.factor), second.applyfunc(sp.factor)
