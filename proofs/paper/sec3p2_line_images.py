"""Section 3.2: the line-image conic C_n, its foci and axes; the fronto-parallel horizon.

C_n is derived two independent ways:

1. the paper's route: the rotation R whose third column is n, the cone Q' through the unit circle of
   the plane z' = 0 with vertex R^T B (B = (0, 0, l) the second projection centre), its coefficients
   *solved for* from the constraints the paper lists, Q = R Q' R^T, and the section by the image
   plane z = -m;
2. directly: an image point (u, v) lies on the line image iff the sphere point over it (on the line
   from B through (u, v, -m)) is orthogonal to n; eliminating the parameter of that line gives a
   quadratic form in (u, v, 1).

The foci come from the focus condition (the isotropic lines through a focus are tangent to the conic:
l^T adj(C) l = 0 for l = F x (1, +-i, 0)), solved in the frame rotated about the axis so that
n_y = 0 (rotational equivariance of C_n is itself a claim), then rotated back.
"""

from __future__ import annotations

import sympy as sp

from ..kernel import symbols as S
from ..kernel.domains import (
    PLANE,
    SPHERE_L1,
    SPHERE_L_CLOSED,
    SPHERE_L_UPTO1,
    SPHERE_LM,
    UNIT_N,
    Factor,
    domain,
    rational_between,
)
from ..kernel.engine import Relation
from ..kernel.registry import claim, quantity

x, y, l, m, nx, ny, nz = S.x, S.y, S.l, S.m, S.nx, S.ny, S.nz
rho = sp.sqrt(nx**2 + ny**2)  # = sqrt(1 - n_z^2) on the unit sphere

D_N = domain("unit normal, sphere model", UNIT_N, SPHERE_LM)


def _line_image_sample(rng, hyperbolic: bool):
    """l = 2t/(1+t^2) and a unit n with n_x^2 + n_y^2 = (2v/(1+v^2))^2: an ellipse for v < t, a hyperbola
    for t < v < 1 (2v/(1+v^2) increases on (0, 1)). Exact rationals."""
    from ..kernel.domains import random_sign, rational_between

    t = rational_between(rng, 0.05, 0.9) if hyperbolic else rational_between(rng, 0.05, 1)
    v = t + (1 - t) * rational_between(rng, 0.05, 0.95) if hyperbolic else rational_between(rng, 0, 1) * t
    rho, cz = 2 * v / (1 + v * v), (1 - v * v) / (1 + v * v)
    u = rational_between(rng, 0, 1)
    c, s_ = (1 - u * u) / (1 + u * u), 2 * u / (1 + u * u)
    return {
        l: 2 * t / (1 + t * t),
        m: rational_between(rng, -3, 4),
        nx: random_sign(rng) * rho * c,
        ny: random_sign(rng) * rho * s_,
        nz: random_sign(rng) * cz,
    }


def _conic_type_factor(hyperbolic: bool) -> Factor:
    """l, m and a unit n whose line image is an ellipse (n_x^2 + n_y^2 < l^2) or a hyperbola (> l^2)."""
    inside = nx**2 + ny**2 - l**2 if hyperbolic else l**2 - nx**2 - ny**2
    return Factor(
        (nz, nx, ny, l, m),
        lambda rng: _line_image_sample(rng, hyperbolic),
        f"|n| = 1, 0 < l < 1, {'l^2 < n_x^2 + n_y^2 < 1' if hyperbolic else 'n_x^2 + n_y^2 < l^2'}",
        relations=(nx**2 + ny**2 + nz**2 - 1,),
        positive=(l, 1 - l, 1 + l, inside),
    )


#: l, m and a unit n whose line image is an ellipse
ELLIPSE_N = _conic_type_factor(hyperbolic=False)
D_N_ELLIPSE = domain("unit normal, sphere model, elliptic line image (n_x^2 + n_y^2 < l^2)", ELLIPSE_N)
#: l, m and a unit n (n_z != 0) whose line image is a hyperbola
HYPERBOLA_N = _conic_type_factor(hyperbolic=True)
D_N_POINT = domain("image point, unit normal, sphere model", PLANE, UNIT_N, SPHERE_LM)


def _unit_cols(*cols: sp.Matrix) -> sp.Matrix:
    out = []
    for c in cols:
        norm2 = sp.factor(sp.expand(c.dot(c)).subs(nz**2, 1 - nx**2 - ny**2))
        out.append(c / sp.sqrt(norm2))
    return sp.Matrix.hstack(*out)


@quantity(
    "line_image.R",
    "Sec. 3.2",
    "rotation R = [(p x n) x n, p x n, n] (normalised columns), 4x4",
    Relation.EQUAL,
    D_N,
)
def rotation() -> sp.Matrix:
    n = sp.Matrix([nx, ny, nz])
    pz = sp.Matrix([0, 0, 1])
    R3 = _unit_cols(pz.cross(n).cross(n), pz.cross(n), n)
    return sp.diag(R3, 1).applyfunc(sp.factor)


@quantity(
    "line_image.vertex",
    "Sec. 3.2",
    "cone vertex in the rotated frame: R^T (0, 0, l)",
    Relation.PROPORTIONAL,
    D_N,
)
def cone_vertex() -> sp.Matrix:
    return (rotation().T * sp.Matrix([0, 0, l, 1])).applyfunc(sp.factor)


@quantity(
    "line_image.Q_prime",
    "Sec. 3.2",
    "cone Q' through the unit circle of z' = 0 with vertex R^T B "
    "(fixed by the constraints: compared exactly)",
    Relation.EQUAL,
    D_N,
)
def cone_rotated() -> sp.Matrix:
    a, b, c, d, e, f_, g, h, i, j = sp.symbols("a b c d e f g h i j")
    Q = sp.Matrix([[a, b, c, d], [b, e, f_, g], [c, f_, h, i], [d, g, i, j]])
    xp, yp = sp.symbols("x' y'")
    circle = sp.expand((sp.Matrix([xp, yp, 0, 1]).T * Q * sp.Matrix([xp, yp, 0, 1]))[0])
    eqs = sp.Poly(circle - (xp**2 + yp**2 - 1), xp, yp).coeffs()
    eqs += list(Q * cone_vertex())
    sol = sp.solve(eqs, [a, b, c, d, e, f_, g, h, i, j], dict=True)
    if len(sol) != 1:
        raise AssertionError(f"cone constraints: expected one solution, got {sol}")
    return Q.subs(sol[0]).applyfunc(sp.factor)


def section(Q: sp.Matrix, mm: sp.Expr) -> sp.Matrix:
    M = sp.Matrix([[1, 0, 0], [0, 1, 0], [0, 0, -mm], [0, 0, 1]])
    return (M.T * Q * M).applyfunc(sp.expand)


@quantity(
    "line_image.conic_paper_route",
    "Sec. 3.2",
    "C_n = section of R Q' R^T by z = -m",
    Relation.PROPORTIONAL,
    D_N,
)
def conic_paper_route() -> sp.Matrix:
    R = rotation()
    return section(R * cone_rotated() * R.T, m).applyfunc(sp.factor)


def conic_direct_lm(ll: sp.Expr, mm: sp.Expr) -> sp.Matrix:
    """Direct route: image points whose sphere point is orthogonal to n."""
    u, v, w = sp.symbols("u v w")
    n = sp.Matrix([nx, ny, nz])
    d = sp.Matrix([u, v, -(ll + mm) * w])  # direction from B to the image point, homogenised
    dn = d.dot(n)
    form = (ll**2 - 1) * dn**2 - 2 * ll**2 * nz * d[2] * dn + ll**2 * nz**2 * d.dot(d)
    return (sp.hessian(sp.expand(form), [u, v, w]) / 2).applyfunc(sp.factor)


@quantity(
    "line_image.conic",
    "Sec. 3.2 (and Appendix 1)",
    "line-image conic C_n (3x3, up to scale)",
    Relation.PROPORTIONAL,
    D_N,
)
def conic() -> sp.Matrix:
    return conic_direct_lm(l, m)


claim(
    "line_image.two_routes",
    where="Sec. 3.2",
    statement="the paper's route (rotation, cone, section) and the direct route give the same conic up to "
    "scale",
    relation=Relation.PROPORTIONAL,
    on=D_N,
    derived=conic_paper_route,
    candidate=conic,
)


def _on_conic(C: sp.Matrix, pt: sp.Matrix) -> sp.Expr:
    return sp.factor((pt.T * C * pt)[0])


claim(
    "line_image.points_project",
    where="Sec. 3.2",
    statement="images of sphere points orthogonal to n lie on C_n (the point n x e_z and n x (n x e_z))",
    relation=Relation.EQUAL,
    on=D_N,
    derived=lambda: [
        _on_conic(conic(), sp.Matrix([(l + m) * P[0], (l + m) * P[1], l - P[2]]))
        for P in (sp.Matrix([ny, -nx, 0]) / rho, sp.Matrix([nx * nz, ny * nz, -(nx**2 + ny**2)]) / rho)
    ],
    candidate=lambda: [0, 0],
)

claim(
    "line_image.horizon_antipodal",
    where="Sec. 3.2",
    statement="every line image meets the horizon (radius (l+m)/l) in two antipodal points +-(l+m)/l (n_y, "
    "-n_x)/rho",
    relation=Relation.EQUAL,
    on=D_N,
    derived=lambda: [
        _on_conic(conic(), sp.Matrix([k * (l + m) * ny / rho, -k * (l + m) * nx / rho, l])) for k in (1, -1)
    ],
    candidate=lambda: [0, 0],
)


# -- foci and axes, in the frame with n_y = 0 ------------------------------------------------------

rho_s = sp.Symbol("rho", positive=True)


def _symmetric_frame() -> sp.Matrix:
    """C_n for n = (rho, 0, n_z), as a function of rho and n_z."""
    return conic().subs({nx: rho_s, ny: 0}).applyfunc(sp.factor)


def _back(e: sp.Expr) -> sp.Expr:
    return e.subs(rho_s, rho)


@quantity(
    "line_image.foci",
    "Sec. 3.2, Eq. (3); Appendix 1",
    "the two foci of C_n, homogeneous (u, v, 1)",
    Relation.SAME_PAIR,
    D_N,
)
def foci() -> tuple[sp.Matrix, sp.Matrix]:
    C = _symmetric_frame()
    A = C.adjugate()
    u = sp.Symbol("u")
    # l^T adj(C) l = 0 for l = (u, 0, 1) x (1, i, 0) = (-i, 1, i u); real part (the imaginary part vanishes
    # by the symmetry C[0,1] = C[1,2] = 0).
    if sp.expand(C[0, 1]) != 0 or sp.expand(C[1, 2]) != 0:
        raise AssertionError("C_n is not symmetric about the x axis in the rotated frame")
    eq = sp.expand(A[2, 2] * u**2 - 2 * A[0, 2] * u + A[0, 0] - A[1, 1])
    roots = sp.solve(eq, u)
    if len(roots) != 2:
        raise AssertionError(f"expected two foci, got {roots}")
    out = []
    for r0 in roots:
        r0 = _back(sp.factor(r0))
        out.append(sp.Matrix([r0 * nx / rho, r0 * ny / rho, 1]))
    return out[0], out[1]


@quantity("line_image.center", "Appendix 1", "centre of C_n", Relation.PROPORTIONAL, D_N)
def center() -> sp.Matrix:
    C = _symmetric_frame()
    c0 = sp.solve(C[0, 0] * sp.Symbol("u") + C[0, 2], sp.Symbol("u"))[0]
    c0 = _back(sp.factor(c0))
    return sp.Matrix([c0 * nx / rho, c0 * ny / rho, 1])


def _semi_axes_squared() -> tuple[sp.Expr, sp.Expr]:
    C = _symmetric_frame()
    u0 = -C[0, 2] / C[0, 0]
    gamma = sp.factor(C[2, 2] - C[0, 2] ** 2 / C[0, 0])  # constant term after centring (C[1,2] = 0)
    return sp.factor(_back(-gamma / C[0, 0])), sp.factor(_back(-gamma / C[1, 1])), u0


@quantity(
    "line_image.axis_along_squared",
    "Sec. 3.2, Eq. (3); Appendix 1",
    "squared semi-axis of C_n along the line through the image centre (signed: negative for the imaginary "
    "axis of a hyperbola)",
    Relation.EQUAL,
    D_N,
)
def axis_along_squared() -> sp.Expr:
    return _semi_axes_squared()[0]


@quantity(
    "line_image.axis_across_squared",
    "Sec. 3.2, Eq. (3); Appendix 1",
    "squared semi-axis of C_n across the line through the image centre",
    Relation.EQUAL,
    D_N,
)
def axis_across_squared() -> sp.Expr:
    return _semi_axes_squared()[1]


@quantity(
    "line_image.a",
    "Sec. 3.2, Eq. (3); Appendix 1",
    "semi-axis of an elliptic C_n along the centre line",
    Relation.EQUAL,
    D_N_ELLIPSE,
)
def axis_along() -> sp.Expr:
    return sp.sqrt(sp.Abs(axis_along_squared()))


@quantity(
    "line_image.b",
    "Sec. 3.2, Eq. (3); Appendix 1",
    "semi-axis of an elliptic C_n across the centre line",
    Relation.EQUAL,
    D_N_ELLIPSE,
)
def axis_across() -> sp.Expr:
    return sp.sqrt(sp.Abs(axis_across_squared()))


@quantity(
    "line_image.type",
    "Sec. 3.2",
    "det of the quadratic part of C_n (> 0 ellipse, < 0 hyperbola, 0 parabola)",
    Relation.EQUAL,
    D_N,
)
def conic_type_det() -> sp.Expr:
    C = conic()
    return sp.factor(sp.expand(C[0, 0] * C[1, 1] - C[0, 1] ** 2).subs(nz**2, 1 - nx**2 - ny**2))


claim(
    "line_image.foci_collinear_with_centre",
    where="Sec. 3.2 (after Eq. (3))",
    statement="the foci and the image centre are collinear: det[f_1; f_2; (0,0,1)] = 0",
    relation=Relation.EQUAL,
    on=D_N,
    derived=lambda: sp.Matrix.hstack(*foci(), sp.Matrix([0, 0, 1])).det(),
    candidate=lambda: 0,
)


def _rotz(c: sp.Expr, s: sp.Expr) -> sp.Matrix:
    return sp.Matrix([[c, -s, 0], [s, c, 0], [0, 0, 1]])


claim(
    "line_image.rotational_equivariance",
    where="Sec. 3.2 (used for the foci, as in Appendix 1)",
    statement="rotating n about the axis rotates C_n: C_{Rn} = R^-T C_n R^-1 (here R of angle with cos "
    "3/5, sin 4/5)",
    relation=Relation.PROPORTIONAL,
    on=D_N,
    derived=lambda: conic().subs(
        {
            nx: sp.Rational(3, 5) * nx - sp.Rational(4, 5) * ny,
            ny: sp.Rational(4, 5) * nx + sp.Rational(3, 5) * ny,
        },
        simultaneous=True,
    ),
    candidate=lambda: (
        _rotz(sp.Rational(3, 5), sp.Rational(4, 5)).inv().T
        * conic()
        * _rotz(sp.Rational(3, 5), sp.Rational(4, 5)).inv()
    ),
)


# -- type, eccentricity, which axis is the major one ------------------------------------------------

claim(
    "line_image.type_by_l",
    where="Sec. 3.2",
    statement="det of the quadratic part of C_n = l^2 n_z^2 (l^2 - n_x^2 - n_y^2): ellipse iff l^2 > n_x^2 "
    "+ n_y^2, "
    "parabola iff equal, hyperbola iff smaller",
    relation=Relation.EQUAL,
    on=D_N,
    derived=conic_type_det,
    candidate=lambda: l**2 * nz**2 * (l**2 - nx**2 - ny**2),
)


@quantity(
    "line_image.eccentricity_squared",
    "Appendix 1",
    "eccentricity^2 of C_n = 1 - (across^2 / along^2) (signed squares, so one formula for both types)",
    Relation.EQUAL,
    D_N,
)
def eccentricity_squared() -> sp.Expr:
    return sp.factor(1 - axis_across_squared() / axis_along_squared())


claim(
    "line_image.eccentricity",
    where="Appendix 1 (derived here)",
    statement="eccentricity^2 of C_n = (1 - l^2)(n_x^2 + n_y^2) / (l^2 n_z^2)",
    relation=Relation.EQUAL,
    on=D_N,
    derived=eccentricity_squared,
    candidate=lambda: (1 - l**2) * (nx**2 + ny**2) / (l**2 * nz**2),
)

claim(
    "line_image.a_is_major",
    where="Sec. 3.2 (after Eq. (3)) against Appendix 1",
    statement="a^2 - b^2 = (l+m)^2 (1-l^2)(n_x^2+n_y^2) / (l^2 - n_x^2 - n_y^2)^2 >= 0: "
    "a (along the centre line) is the "
    "major semi-axis",
    relation=Relation.EQUAL,
    on=D_N,
    derived=lambda: sp.factor(axis_along_squared() - axis_across_squared()),
    candidate=lambda: (l + m) ** 2 * (1 - l**2) * (nx**2 + ny**2) / (l**2 - nx**2 - ny**2) ** 2,
)


# -- degenerate and limiting cases ----------------------------------------------------------------

D_N_EQ = domain(
    "normal in the equator plane (n_z = 0), sphere model",
    Factor((nx, ny), lambda rng: (lambda p_: {nx: p_[nx], ny: p_[ny]})(UNIT_N.sample(rng)), "n_x, n_y"),
    SPHERE_LM,
)

claim(
    "line_image.degenerate.nz0",
    where="Sec. 3.2 (n_z = 0: the plane contains the axis)",
    statement="for n_z = 0 the derived C_n is the double radial line (l^2 - 1)(n_x u + n_y v)^2: rank 1 "
    "for l < 1",
    relation=Relation.EQUAL,
    on=D_N_EQ,
    derived=lambda: conic().subs(nz, 0),
    candidate=lambda: (l**2 - 1) * sp.Matrix([nx, ny, 0]) * sp.Matrix([nx, ny, 0]).T,
)

claim(
    "line_image.degenerate.pole",
    where="Sec. 3.2 (n = (0, 0, 1), excluded by the paper)",
    statement="for n = (0, 0, 1) the derived C_n is the horizon circle l^2 (u^2 + v^2) = (l + m)^2",
    relation=Relation.EQUAL,
    on=domain("sphere model", SPHERE_LM),
    derived=lambda: conic().subs({nx: 0, ny: 0, nz: 1}),
    candidate=lambda: sp.diag(l**2, l**2, -((l + m) ** 2)),
)

claim(
    "line_image.limit.perspective",
    where="Sec. 3.2 (l = 0: perspective)",
    statement="for l = 0 the line image is the double line L L^T with L = (n_x, n_y, -m n_z), "
    "the perspective image of the plane",
    relation=Relation.PROPORTIONAL,
    on=domain(
        "unit normal, m", UNIT_N, Factor((m,), lambda rng: {m: rational_between(rng, 0.1, 4)}, "m > 0")
    ),
    derived=lambda: conic().subs(l, 0),
    candidate=lambda: sp.Matrix([nx, ny, -m * nz]) * sp.Matrix([nx, ny, -m * nz]).T,
)


@quantity(
    "line_image.major_axis",
    "Sec. 3.2, Eq. (3); Appendix 1",
    "major semi-axis of C_n (the one along the centre line: claim line_image.a_is_major)",
    Relation.EQUAL,
    D_N_ELLIPSE,
)
def major_axis() -> sp.Expr:
    return axis_along()


@quantity(
    "line_image.minor_axis",
    "Sec. 3.2, Eq. (3); Appendix 1",
    "minor semi-axis of C_n (across the centre line)",
    Relation.EQUAL,
    D_N_ELLIPSE,
)
def minor_axis() -> sp.Expr:
    return axis_across()


claim(
    "line_image.horizon.perspective",
    where="Sec. 3.2",
    statement="for l = 0 the fronto-parallel horizon (the line image of n = (0, 0, 1)) is the line at "
    "infinity w = 0 (double)",
    relation=Relation.PROPORTIONAL,
    on=domain("m > 0", Factor((m,), lambda rng: {m: rational_between(rng, 0.1, 4)}, "m > 0")),
    derived=lambda: conic().subs({nx: 0, ny: 0, nz: 1, l: 0}),
    candidate=lambda: sp.diag(0, 0, 1),
)


claim(
    "line_image.vertex_is_kernel",
    where="Sec. 3.2",
    statement="the kernel of the solved cone Q' is the vertex R^T B: Q' (R^T B) = 0",
    relation=Relation.EQUAL,
    on=D_N,
    derived=lambda: (cone_rotated() * cone_vertex()).applyfunc(sp.factor),
    candidate=lambda: sp.zeros(4, 1),
)


def _cone_unknowns(rng):  # the cone's unknown entries, random rationals (the rows are identities in them)
    from ..kernel.domains import rational_between

    return {
        S.kc: rational_between(rng, -3, 3),
        S.kf: rational_between(rng, -3, 3),
        S.kh: rational_between(rng, -3, 3),
        S.ki: rational_between(rng, -3, 3),
    }


D_N_CONE = domain(
    "unit normal, sphere model, cone unknowns",
    UNIT_N,
    SPHERE_LM,
    Factor((S.kc, S.kf, S.kh, S.ki), _cone_unknowns, "c, f, h, i of Q' (renamed k_c, k_f, k_h, k_i)"),
)


@quantity(
    "line_image.kernel_rows",
    "Sec. 3.2",
    "the rows of Q' (R^T B) = 0 with a = e = 1, b = d = g = 0, j = -1 and the unknowns c, f, h, i",
    Relation.EQUAL,
    D_N_CONE,
)
def kernel_rows() -> sp.Matrix:
    Q = sp.Matrix([[1, 0, S.kc, 0], [0, 1, S.kf, 0], [S.kc, S.kf, S.kh, S.ki], [0, 0, S.ki, -1]])
    return (Q * cone_vertex()).applyfunc(sp.expand)


# -- the cone in world coordinates, the dual conic, the horizon as a conic ------------------------------

#: the sphere model with its limits: 0 <= l <= 1 (l = 0 perspective, l = 1 parabolic), and 0 < l <= 1
D_N_CLOSED = domain("unit normal, sphere model 0 <= l <= 1", UNIT_N, SPHERE_L_CLOSED)
D_N_UPTO1 = domain("unit normal, sphere model 0 < l <= 1", UNIT_N, SPHERE_L_UPTO1)
D_LM_UPTO1 = domain("sphere model 0 < l <= 1", SPHERE_L_UPTO1)


@quantity(
    "line_image.cone",
    "Sec. 3.2 (Fig. 7)",
    "the cone Q = R Q' R^T through the great circle of n with vertex B = (0, 0, l), in world coordinates "
    "(4x4, up to scale; n != (0, 0, 1)), 0 < l <= 1",
    Relation.PROPORTIONAL,
    D_N_UPTO1,
)
def cone() -> sp.Matrix:
    R = rotation()
    return (R * cone_rotated() * R.T).applyfunc(_on_unit_sphere)


def _on_unit_sphere(e: sp.Expr) -> sp.Expr:
    """``e`` with n_x^2 written as 1 - n_y^2 - n_z^2 in its numerator and denominator (|n| = 1), factored."""
    num, den = sp.fraction(sp.factor(sp.radsimp(sp.expand(e))))
    unit = sp.Poly(nx**2 + ny**2 + nz**2 - 1, nx)
    num, den = (sp.rem(sp.Poly(sp.expand(t), nx), unit).as_expr() for t in (num, den))
    return sp.factor(sp.cancel(sp.expand(num) / sp.expand(den)))


@quantity(
    "line_image.dual_conic",
    "Sec. 3.2",
    "the dual conic of the line image: adj(C_n), whose null lines are the tangents of C_n (up to scale), "
    "0 < l <= 1",
    Relation.PROPORTIONAL,
    D_N_UPTO1,
)
def dual_conic() -> sp.Matrix:
    C = conic()
    return C.adjugate().applyfunc(lambda e: sp.factor(sp.expand(e).subs(nz**2, 1 - nx**2 - ny**2)))


@quantity(
    "horizon.conic",
    "Sec. 3.2",
    "the fronto-parallel horizon as a conic: the line image of the equator (n = (0, 0, 1)), 0 < l <= 1",
    Relation.PROPORTIONAL,
    D_LM_UPTO1,
)
def horizon_conic() -> sp.Matrix:
    return conic().subs({nx: 0, ny: 0, nz: 1}).applyfunc(sp.factor)


def double_line(C: sp.Matrix) -> sp.Matrix:
    """The line L of a conic that is a double line, C = k L L^T: the factor of its quadratic form."""
    u, v, w = sp.symbols("u v w")
    form = sp.factor(sp.expand((sp.Matrix([u, v, w]).T * C * sp.Matrix([u, v, w]))[0]))
    _, factors = sp.factor_list(form)
    lines = [fac for fac, k in factors if k == 2 and sp.Poly(fac, u, v, w).total_degree() == 1]
    rest = [fac for fac, k in factors if fac.has(u, v, w) and fac not in lines]
    if len(lines) != 1 or rest:
        raise AssertionError(f"not a double line: {form}")
    return sp.Matrix([sp.expand(lines[0]).coeff(s_) for s_ in (u, v, w)])


D_M_POSITIVE = Factor((m,), lambda rng: {m: rational_between(rng, 0.1, 4)}, "m > 0")


@quantity(
    "horizon.perspective",
    "Sec. 3.2 ('in the perspective case, the fronto-parallel horizon is the line at infinity')",
    "l = 0: the fronto-parallel horizon is the double line (line coordinates, up to scale)",
    Relation.PROPORTIONAL,
    domain("m > 0", D_M_POSITIVE),
)
def horizon_perspective() -> sp.Matrix:
    return double_line(conic().subs({nx: 0, ny: 0, nz: 1, l: 0}))


# -- line images on 0 <= l <= 1, and the degenerate cases -------------------------------------------------


quantity(
    "line_image.conic_any_l",
    "Sec. 3.2 (and Appendix 1)",
    "line-image conic C_n (3x3, up to scale) on 0 <= l <= 1: a circle at l = 1, the double line of the "
    "perspective image at l = 0",
    Relation.PROPORTIONAL,
    D_N_CLOSED,
)(conic)
quantity(
    "line_image.foci_any_l",
    "Sec. 3.2, Eq. (3); Appendix 1",
    "the two foci of C_n, homogeneous (u, v, 1), on 0 < l <= 1 (they coincide at l = 1: the circle's centre)",
    Relation.SAME_PAIR,
    D_N_UPTO1,
)(foci)
quantity(
    "line_image.center_any_l",
    "Appendix 1",
    "centre of C_n on 0 < l <= 1",
    Relation.PROPORTIONAL,
    D_N_UPTO1,
)(center)


@quantity(
    "line_image.eccentricity",
    "Appendix 1",
    "eccentricity of C_n (its square: line_image.eccentricity_squared), 0 < l < 1 (at l = 1 the line images "
    "are circles: 0)",
    Relation.EQUAL,
    D_N,
)
def eccentricity() -> sp.Expr:
    num, den = sp.fraction(eccentricity_squared())
    return sp.sqrt(sp.factor(num)) / sp.sqrt(den)


D_N_L1 = domain("unit normal, parabolic sphere model (l = 1)", UNIT_N, SPHERE_L1)


def parabolic_circle() -> tuple[sp.Matrix, sp.Matrix, sp.Expr]:
    """l = 1: C_n, its centre -(C_02, C_12)/C_00 and its squared radius |c|^2 - C_22/C_00 (C_n is a circle:
    C_00 = C_11, C_01 = 0, claim theorem2.corollary1.circle)."""
    C = conic_direct_lm(1, m)
    if sp.expand(C[0, 0] - C[1, 1]) != 0 or sp.expand(C[0, 1]) != 0:
        raise AssertionError("the parabolic line image is not a circle")
    c = sp.Matrix([sp.factor(-C[0, 2] / C[0, 0]), sp.factor(-C[1, 2] / C[0, 0])])
    return C, c, _on_unit_sphere(c.dot(c) - C[2, 2] / C[0, 0])


@quantity(
    "line_image.parabolic.circle",
    "Sec. 3, Theorem 1, Corollary 1; Sec. 4, Theorem 2, Corollary 1",
    "l = 1: the line image of n, a circle (3x3, up to scale; n_z != 0)",
    Relation.PROPORTIONAL,
    D_N_L1,
)
def parabolic_line_image() -> sp.Matrix:
    return parabolic_circle()[0]


@quantity(
    "line_image.parabolic.center",
    "Sec. 3, Theorem 1, Corollary 1; Sec. 4, Theorem 2, Corollary 1",
    "l = 1: the centre of the circle that is the line image of n (Cartesian)",
    Relation.EQUAL,
    D_N_L1,
)
def parabolic_center() -> sp.Matrix:
    return parabolic_circle()[1]


@quantity(
    "line_image.parabolic.radius",
    "Sec. 3, Theorem 1, Corollary 1",
    "l = 1: the radius of the circle that is the line image of n",
    Relation.EQUAL,
    D_N_L1,
)
def parabolic_radius() -> sp.Expr:
    return sp.sqrt(parabolic_circle()[2])


D_N_PERSPECTIVE = domain("unit normal, perspective (l = 0), m > 0", UNIT_N, D_M_POSITIVE)


@quantity(
    "line_image.perspective.line",
    "Sec. 3.2 (l = 0: perspective)",
    "l = 0: the perspective image of the plane with normal n, a line (line coordinates, up to scale)",
    Relation.PROPORTIONAL,
    D_N_PERSPECTIVE,
)
def perspective_line() -> sp.Matrix:
    return double_line(conic().subs(l, 0))


@quantity(
    "line_image.perspective.conic",
    "Sec. 3.2 (l = 0: perspective)",
    "l = 0: C_n, the double line L L^T of the perspective image (3x3, up to scale)",
    Relation.PROPORTIONAL,
    D_N_PERSPECTIVE,
)
def perspective_conic() -> sp.Matrix:
    return conic().subs(l, 0).applyfunc(sp.factor)


@quantity(
    "line_image.radial_line",
    "Sec. 3.2 (n_z = 0: the plane contains the axis)",
    "n_z = 0, 0 < l < 1: the line image is the line through the image centre (line coordinates, up to "
    "scale; C_n is that line doubled)",
    Relation.PROPORTIONAL,
    D_N_EQ,
)
def radial_line() -> sp.Matrix:
    return double_line(conic().subs(nz, 0))
