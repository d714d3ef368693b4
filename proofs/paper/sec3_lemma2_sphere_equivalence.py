"""Lemma 2 (Section 3): every catadioptric projection is a projection through the unit circle/sphere.

Construction (never the paper's answers):

Step 1. The mirror conic c is defined by its focus F1 = origin, eccentricity epsilon and semi-latus
rectum lambda through the focus-directrix property |X| = epsilon*y + lambda. Its second focus is found
by solving the focus condition (the isotropic lines through a focus are tangent to c), its latus rectum
by intersecting c with the line through F1 perpendicular to the axis. A point P = (x, y, w) is
projected by q(c, F1, F2, l): the line F1 v P meets c in R_i = F1 + theta_i P, and R_i is projected
from F2 to the image line l = [0, 1, -mu] (Eq. (1)).

Step 2. The same with c' the unit circle about F1, the point B = (0, l, 1) and the line [0, 1, -m]
(Eq. (2)).

Step 3. The l and m for which the two pairs coincide are *solved for* from the vanishing of the
cross-ratio minors as polynomials in x, y, s = sqrt(x^2 + y^2): a linear system in l, m.

The 3D extension repeats the construction with the quadric of revolution |X| = epsilon*z + lambda and
the unit sphere, and the spherical projection s_{l,m} is built as the paper defines it, with the
image plane [0, 0, 1, m] (z = -m; "note that we have changed the sign of m").
"""

from __future__ import annotations

import sympy as sp

from ..kernel import symbols as S
from ..kernel.domains import ECC_CONIC, HOMOG_W, LAMBDA, MU, PLANE, SPACE, SPHERE_LM, Factor, domain
from ..kernel.engine import Relation
from ..kernel.geometry import drop_axis, paper_labels, quadratic_projection, vec
from ..kernel.registry import claim, quantity

x, y, z, w = S.x, S.y, S.z, S.w
eps, lam, mu, l, m = S.eps, S.lam, S.mu, S.l, S.m

D_PARAM = domain("mirror parameters", ECC_CONIC, LAMBDA, MU)
D_2D = domain("plane point, mirror", PLANE, HOMOG_W, ECC_CONIC, LAMBDA, MU)
D_2D_SPHERE = domain("plane point, sphere model", PLANE, HOMOG_W, SPHERE_LM)
D_3D = domain("space point, mirror", SPACE, ECC_CONIC, LAMBDA, MU)
D_3D_SPHERE = domain("space point, sphere model", SPACE, SPHERE_LM)

F1 = vec(0, 0, 1)
P = vec(x, y, w)
SIGN_M = "s_{l,m} uses the image plane [0,0,1,m] (z = -m): its m is minus Lemma 2's m (Section 3)"


def quadratic_form(expr: sp.Expr, coords: list[sp.Symbol]) -> sp.Matrix:
    """Symmetric matrix of a homogeneous quadratic polynomial in ``coords``."""
    return sp.hessian(sp.expand(expr), coords) / 2


# -- Step 1 -------------------------------------------------------------------------------------


@quantity(
    "lemma2.conic",
    "Sec. 3, Step 1",
    "mirror conic Q_{eps,lambda} from |X| = eps y + lambda",
    Relation.PROPORTIONAL,
    D_PARAM,
)
def conic_2d() -> sp.Matrix:
    # |X|^2 = (eps*y + lam*w)^2, homogenised with w.
    return quadratic_form(x**2 + y**2 - (eps * y + lam * w) ** 2, [x, y, w])


def foci_on_axis(Q: sp.Matrix) -> list[sp.Matrix]:
    """Points (0, v, 1) on the axis that are foci: the isotropic line through them is tangent to Q."""
    v = sp.Symbol("v")
    line = vec(0, v, 1).cross(vec(1, sp.I, 0))
    cond = sp.expand((line.T * Q.adjugate() * line)[0])
    re, im = sp.expand(sp.re(cond)), sp.expand(sp.im(cond))
    roots = sp.solve([re, im], v, dict=True) if im != 0 else sp.solve(re, v, dict=True)
    vals = list(dict.fromkeys(sp.factor(r[v]) for r in roots))  # the conditions repeat each root
    return [vec(0, val, 1) for val in vals]


@quantity(
    "lemma2.foci",
    "Sec. 3, Step 1",
    "foci F1, F2 of Q_{eps,lambda} on its axis",
    Relation.SAME_PAIR,
    D_PARAM,
    labelled=True,
)
def foci_2d() -> tuple[sp.Matrix, sp.Matrix]:
    fs = foci_on_axis(conic_2d())
    if len(fs) != 2:
        raise AssertionError(f"expected two finite foci on the axis, got {fs}")
    fs.sort(key=lambda F: F[1] != 0)  # F1 = origin first
    return fs[0], fs[1]


@quantity("lemma2.F2", "Sec. 3, Step 1", "second focus F2 of Q_{eps,lambda}", Relation.PROPORTIONAL, D_PARAM)
def second_focus_2d() -> sp.Matrix:
    return foci_2d()[1]


@quantity(
    "lemma2.latus_rectum",
    "Sec. 3, Step 1",
    "latus rectum of Q_{eps,lambda} (chord through F1 perpendicular to the axis)",
    Relation.EQUAL,
    D_PARAM,
)
def latus_rectum_2d() -> sp.Expr:
    xs = sp.solve((vec(x, 0, 1).T * conic_2d() * vec(x, 0, 1))[0], x)
    return sp.factor(abs(xs[0] - xs[1]))


def _projection_2d() -> tuple[tuple[sp.Matrix, sp.Matrix], tuple[sp.Matrix, sp.Matrix]]:
    return quadratic_projection(conic_2d(), F1, second_focus_2d(), vec(0, 1, -mu), P)


@quantity(
    "lemma2.theta",
    "Sec. 3, Step 1",
    "roots theta_i with R_i = F1 + theta_i P on the conic",
    Relation.SAME_PAIR,
    D_2D,
    labelled=True,
)
def theta_2d() -> tuple[sp.Expr, sp.Expr]:
    R1, R2 = paper_labels(_projection_2d()[0])
    return sp.factor(R1[0] / x), sp.factor(R2[0] / x)


@quantity(
    "lemma2.R", "Sec. 3, Step 1", "the points R_i of (P v F1) ^ c", Relation.SAME_PAIR, D_2D, labelled=True
)
def mirror_points_2d() -> tuple[sp.Matrix, sp.Matrix]:
    R1, R2 = paper_labels(_projection_2d()[0])
    return R1.applyfunc(sp.factor), R2.applyfunc(sp.factor)


@quantity(
    "lemma2.T",
    "Sec. 3, Step 1",
    "matrix T projecting R (row vector) from F2 to line coordinates on l",
    Relation.PROPORTIONAL,
    D_PARAM,
)
def projection_matrix_2d() -> sp.Matrix:
    return line_projection_matrix(second_focus_2d(), vec(0, 1, -mu))


def line_projection_matrix(centre: sp.Matrix, line: sp.Matrix) -> sp.Matrix:
    """The linear map R -> (X, W) of the central projection from ``centre`` to the line [0, 1, -c],
    as a matrix acting on row vectors like the paper's T and U (rows: R components; columns: X, W)."""
    from ..kernel.geometry import point_on_hyperplane

    Rs = sp.Matrix(sp.symbols("R_x R_y R_w"))
    return drop_axis(point_on_hyperplane(centre, Rs, line), 1).jacobian(Rs).T


@quantity(
    "lemma2.eq1",
    "Sec. 3, Eq. (1)",
    "the image pair Q_i of q(c, F1, F2, l) in coordinates (X, W) on l",
    Relation.SAME_PAIR,
    D_2D,
    labelled=True,
)
def catadioptric_images_2d() -> tuple[sp.Matrix, sp.Matrix]:
    Q1, Q2 = paper_labels(_projection_2d()[1])
    return drop_axis(Q1, 1), drop_axis(Q2, 1)


# -- Step 2 ------------------------------------------------------------------------------------------


UNIT_CIRCLE = sp.diag(1, 1, -1)


def sphere_images_2d(ll: sp.Expr, mm: sp.Expr) -> tuple[sp.Matrix, sp.Matrix]:
    """q(c', F1, B, l') with B = (0, l, 1), l' = [0, 1, -m]: images in coordinates (X, W), paper's labels."""
    Q1, Q2 = paper_labels(quadratic_projection(UNIT_CIRCLE, F1, vec(0, ll, 1), vec(0, 1, -mm), P)[1])
    return drop_axis(Q1, 1), drop_axis(Q2, 1)


@quantity(
    "lemma2.R_prime",
    "Sec. 3, Step 2",
    "the points R'_i of (P v F1) ^ unit circle",
    Relation.SAME_PAIR,
    D_2D_SPHERE,
    labelled=True,
)
def circle_points_2d() -> tuple[sp.Matrix, sp.Matrix]:
    R1, R2 = paper_labels(quadratic_projection(UNIT_CIRCLE, F1, vec(0, l, 1), vec(0, 1, -m), P)[0])
    return R1.applyfunc(sp.factor), R2.applyfunc(sp.factor)


@quantity(
    "lemma2.U",
    "Sec. 3, Step 2",
    "matrix U_{l,m} projecting R' from B = (0,l,1) to [0,1,-m]",
    Relation.PROPORTIONAL,
    D_2D_SPHERE,
)
def projection_matrix_sphere_2d() -> sp.Matrix:
    return line_projection_matrix(vec(0, l, 1), vec(0, 1, -m))


@quantity(
    "lemma2.eq2",
    "Sec. 3, Eq. (2)",
    "the image pair Q'_i of q(c', F1, B, l') in coordinates (X, W)",
    Relation.SAME_PAIR,
    D_2D_SPHERE,
    labelled=True,
)
def sphere_images_2d_lm() -> tuple[sp.Matrix, sp.Matrix]:
    return sphere_images_2d(l, m)


# -- Step 3 ------------------------------------------------------------------------------------------

s_ = sp.Symbol("s", positive=True)  # stands for sqrt(x^2 + y^2) while solving


def solve_step3() -> list[dict[str, object]]:
    """Solve for (l, m) making Eq. (1) and Eq. (2) equal up to scale, for each labelling of the pair.

    The minors of [Q_i; Q'_j] are polynomials in x, y, w, s once sqrt(x^2+y^2) is replaced by s and s^2
    by x^2 + y^2; all their coefficients must vanish.
    """
    Q1, Q2 = catadioptric_images_2d()
    ll, mm = sp.symbols("l_ m_")
    S1, S2 = sphere_images_2d(ll, mm)
    root = sp.sqrt(x**2 + y**2)
    out = []
    for label, pairs in (("as labelled", ((Q1, S1), (Q2, S2))), ("labels swapped", ((Q1, S2), (Q2, S1)))):
        eqs = []
        for A, B in pairs:
            minor = sp.together((A[0] * B[1] - A[1] * B[0]).subs(root, s_))
            num = sp.expand(sp.numer(minor))
            num = sp.expand(sp.rem(sp.Poly(num, s_), sp.Poly(s_**2 - x**2 - y**2, s_)).as_expr())
            eqs += sp.Poly(num, x, y, w, s_).coeffs()
        sols = sp.solve(eqs, [ll, mm], dict=True)
        for sol in sols:
            out.append({"labelling": label, "l": sp.factor(sol[ll]), "m": sp.factor(sol[mm])})
    return out


_STEP3: list[dict[str, object]] = []


def step3_solutions() -> list[dict[str, object]]:
    """All (l, m) making Eqs. (1) and (2) equal up to scale (cached: solving takes a second)."""
    if not _STEP3:
        _STEP3.extend(solve_step3())
    return _STEP3


def _paper_solution() -> dict[str, object]:
    # The paper's choice: B above the centre (l > 0 for eps > 0).
    sols = [s for s in step3_solutions() if sp.sympify(s["l"]).subs({eps: 2}) > 0]
    if len(sols) != 1:
        raise AssertionError(f"expected one solution with l > 0, got {sols}")
    return sols[0]


@quantity(
    "lemma2.l", "Sec. 3, Step 3", "height l of B = (0, l, 1) (solution with l > 0)", Relation.EQUAL, D_PARAM
)
def lemma2_l() -> sp.Expr:
    return _paper_solution()["l"]


@quantity(
    "lemma2.m",
    "Sec. 3, Step 3",
    "offset m of the line l' = [0, 1, -m] (Lemma 2's sign)",
    Relation.EQUAL,
    D_PARAM,
)
def lemma2_m() -> sp.Expr:
    return _paper_solution()["m"]


def _swapped_solution() -> dict[str, object]:
    """The other solution of Step 3: the one that matches Eq. (1) with Eq. (2)'s labels exchanged."""
    sols = [s for s in step3_solutions() if s["labelling"] == "labels swapped"]
    if len(sols) != 1:
        raise AssertionError(f"expected one solution with the labels swapped, got {sols}")
    return sols[0]


@quantity(
    "lemma2.step3.l_swapped",
    "Sec. 3, Step 3",
    "l of the second solution of Step 3 (the one that swaps the labels of Q'_1, Q'_2; B below the centre)",
    Relation.EQUAL,
    D_PARAM,
)
def step3_l_swapped() -> sp.Expr:
    return _swapped_solution()["l"]


@quantity(
    "lemma2.step3.m_swapped",
    "Sec. 3, Step 3",
    "m of the second solution of Step 3 (labels of Q'_1, Q'_2 swapped; Lemma 2's sign of m)",
    Relation.EQUAL,
    D_PARAM,
)
def step3_m_swapped() -> sp.Expr:
    return _swapped_solution()["m"]


# -- 3D extension and the spherical projection -----------------------------------------------------

X3 = vec(x, y, z, 0)  # the direction of the scene point (x, y, z) seen from the viewpoint
O3 = vec(0, 0, 0, 1)
UNIT_SPHERE = sp.diag(1, 1, 1, -1)


@quantity(
    "lemma2.3d.quadric",
    "Sec. 3, Extension to three dimensions",
    "mirror quadric |X| = eps z + lambda",
    Relation.PROPORTIONAL,
    D_PARAM,
)
def quadric_3d() -> sp.Matrix:
    return quadratic_form(x**2 + y**2 + z**2 - (eps * z + lam * w) ** 2, [x, y, z, w])


@quantity(
    "lemma2.3d.F2",
    "Sec. 3, Extension to three dimensions",
    "second focus of the mirror quadric",
    Relation.PROPORTIONAL,
    D_PARAM,
)
def second_focus_3d() -> sp.Matrix:
    # Rotational symmetry: the axial cross-section x = 0 is the 2D conic in (y, z, w).
    F = second_focus_2d()
    return vec(0, 0, F[1], F[2])


def catadioptric_images_3d(Q: sp.Matrix, F2: sp.Matrix, plane: sp.Matrix) -> tuple[sp.Matrix, sp.Matrix]:
    _, (Q1, Q2) = quadratic_projection(Q, O3, F2, plane, X3)
    return drop_axis(Q1, 2), drop_axis(Q2, 2)


def spherical_projection_pair(ll: sp.Expr, mm: sp.Expr) -> tuple[sp.Matrix, sp.Matrix]:
    """s_{l,m}(X): central projection to the unit sphere, then from (0,0,l) to the plane z = -m.

    Image points in homogeneous image coordinates (X, Y, W); the '+' root (the sphere point in the
    direction of X) first.
    """
    _, (Q1, Q2) = quadratic_projection(UNIT_SPHERE, O3, vec(0, 0, ll, 1), vec(0, 0, 1, mm), X3)
    return drop_axis(Q1, 2).applyfunc(sp.factor), drop_axis(Q2, 2).applyfunc(sp.factor)


@quantity(
    "sphere.s_lm",
    "Sec. 3, Definition of a spherical projection; Sec. 4",
    "image pair of (x, y, z) under s_{l,m}",
    Relation.SAME_PAIR,
    D_3D_SPHERE,
    labelled=True,
)
def spherical_projection() -> tuple[sp.Matrix, sp.Matrix]:
    # spherical_projection_pair gives (image, antipodal image); the paper's i = 2 is the image
    return paper_labels(spherical_projection_pair(l, m))


# -- Claims ---------------------------------------------------------------------------------------------


claim(
    "lemma2.equivalence",
    where="Sec. 3, Lemma 2 (Step 3)",
    statement="q(c, F1, F2, l) = q(c', F1, B, l') with B = (0, l, 1), l' = [0, 1, -m] for the solved l, m",
    relation=Relation.SAME_PAIR,
    on=D_2D,
    derived=catadioptric_images_2d,
    candidate=lambda: sphere_images_2d(lemma2_l(), lemma2_m()),
    labelled=True,
)

claim(
    "lemma2.step3.two_solutions",
    where="Sec. 3, Step 3",
    statement="Step 3 has exactly two solutions, one per labelling; they describe the same unordered pair",
    relation=Relation.SAME_PAIR,
    on=D_2D,
    derived=lambda: sphere_images_2d(step3_solutions()[0]["l"], step3_solutions()[0]["m"]),
    candidate=lambda: sphere_images_2d(step3_solutions()[1]["l"], step3_solutions()[1]["m"]),
)

claim(
    "lemma2.3d.equivalence",
    where="Sec. 3, Extension to three dimensions",
    statement="the 3D catadioptric projection equals s_{l,m} with the l and m of Step 3 (m sign changed)",
    relation=Relation.SAME_PAIR,
    on=D_3D,
    derived=lambda: catadioptric_images_3d(quadric_3d(), second_focus_3d(), vec(0, 0, 1, -mu)),
    candidate=lambda: spherical_projection_pair(lemma2_l(), -lemma2_m()),
    convention=SIGN_M,
    labelled=True,
)


@quantity(
    "lemma2.step3.substituted",
    "Sec. 3, Step 3",
    "Eq. (2) with the solved l, m, written as 3-vectors (X, 0, W) like the paper",
    Relation.SAME_PAIR,
    D_2D,
    labelled=True,
)
def step3_substituted() -> tuple[sp.Matrix, sp.Matrix]:
    out = []
    for Qp in sphere_images_2d(lemma2_l(), lemma2_m()):
        out.append(sp.Matrix([Qp[0], 0, Qp[1]]))
    return out[0], out[1]


def _reflection_residual() -> sp.Matrix:
    """Law of reflection at the mirror point R: the reflected incoming ray F1 -> R passes through F2.

    d' = d - 2 (d.N) N / (N.N) with d = R - F1 and N the gradient of the conic at R; returns the
    2x2 determinant [d', F2 - R] (zero iff the reflected ray goes through F2).
    """
    (R1, _), _ = _projection_2d()
    R = sp.Matrix([R1[0] / R1[2], R1[1] / R1[2]])
    Q = conic_2d()
    grad = (Q * sp.Matrix([R[0], R[1], 1]))[:2, 0]
    d = R
    dref = d - 2 * d.dot(grad) / grad.dot(grad) * grad
    F2 = second_focus_2d()
    toF2 = sp.Matrix([F2[0] / F2[2], F2[1] / F2[2]]) - R
    return sp.Matrix([sp.factor(dref[0] * toF2[1] - dref[1] * toF2[0])])


claim(
    "lemma2.focal_reflection",
    where="Sec. 3, Fig. 4",
    statement="a ray from F1 reflected by the conic (law of reflection at R) passes through F2",
    relation=Relation.EQUAL,
    on=domain("plane direction, mirror", PLANE, ECC_CONIC, LAMBDA),
    derived=lambda: _reflection_residual().subs(w, 0),
    candidate=lambda: sp.Matrix([0]),
)


# -- the generic algebra of Step 1 (checked with a generic symmetric matrix) --------------------------

_Qg = sp.Matrix(3, 3, lambda i, j: sp.Symbol(f"q{min(i, j)}{max(i, j)}"))
_Fg = sp.Matrix(sp.symbols("f_1:4"))
_Pg = sp.Matrix(sp.symbols("p_1:4"))
_th = sp.Symbol("theta_i")

claim(
    "lemma2.step1.expansion",
    where="Sec. 3, Step 1",
    statement="(F1 + theta P) Q (F1 + theta P)^T = F1 Q F1^T + 2 theta F1 Q P^T + theta^2 P Q P^T for "
    "symmetric Q",
    relation=Relation.EQUAL,
    on=domain("generic", Factor((), lambda rng: {}, "any symmetric Q, any F1, P, theta")),
    derived=lambda: sp.expand(((_Fg + _th * _Pg).T * _Qg * (_Fg + _th * _Pg))[0]),
    candidate=lambda: sp.expand(
        (_Fg.T * _Qg * _Fg)[0] + 2 * _th * (_Fg.T * _Qg * _Pg)[0] + _th**2 * (_Pg.T * _Qg * _Pg)[0]
    ),
)


def _quadratic_formula_residuals() -> list[sp.Expr]:
    a_, b_, c_ = (_Pg.T * _Qg * _Pg)[0], (_Fg.T * _Qg * _Pg)[0], (_Fg.T * _Qg * _Fg)[0]
    out = []
    for sgn in (1, -1):
        t = (-2 * b_ + sgn * sp.sqrt(4 * b_**2 - 4 * a_ * c_)) / (2 * a_)
        out.append(sp.expand(sp.numer(sp.together(a_ * t**2 + 2 * b_ * t + c_))))
    return out


_GENERIC = (*sorted(_Qg.free_symbols, key=str), *_Fg, *_Pg)


def _generic_point(rng):  # random rationals for the generic symmetric matrix and the two points
    from ..kernel.domains import rational_between

    return {s_: rational_between(rng, -3, 3) for s_ in _GENERIC}


claim(
    "lemma2.step1.quadratic_formula",
    where="Sec. 3, Step 1",
    statement="theta_i = (-2 F1QP^T + (-1)^i sqrt(4 (F1QP^T)^2 - 4 (PQP^T)(F1QF1^T))) / (2 PQP^T) solve "
    "the quadratic",
    relation=Relation.EQUAL,
    on=domain("generic symmetric Q, points F1, P", Factor(_GENERIC, _generic_point, "generic")),
    derived=_quadratic_formula_residuals,
    candidate=lambda: [0, 0],
)
