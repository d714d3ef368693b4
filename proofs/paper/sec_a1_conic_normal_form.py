"""Appendix 1: the normal form of the line-image conic C_n, its axes and foci, step by step.

Each intermediate object of the appendix is computed from the derived C_n (never typed in):

* R, the rotation of the image plane taking the direction (n_x, n_y) to the x axis;
* R C_n R^T (symmetric about the x axis);
* T, the translation (as a 3x3 matrix acting like R) that centres the conic;
* T R C_n R^T T^T (diagonal);
* C', that matrix normalised so that its last entry is -1 (then C' = diag(1/a^2, +-1/b^2, -1));
* the foci of C' on the x axis from the focus condition, and the foci of C_n after rotating back.

General facts used by the appendix are checked on generic conics: diag(alpha, beta, -1) has its foci at
(+-sqrt(1/alpha - 1/beta), 0); the eccentricity of an ellipse is sqrt(1 - b^2/a^2), of a hyperbola
sqrt(1 + b^2/a^2), and the foci are (+-a e, 0).
"""

from __future__ import annotations

import sympy as sp

from ..kernel import symbols as S
from ..kernel.domains import Factor, domain, rational_between
from ..kernel.engine import Relation
from ..kernel.registry import claim, quantity
from .sec3p2_line_images import D_N, conic

l, m, nx, ny, nz = S.l, S.m, S.nx, S.ny, S.nz
rho = sp.sqrt(nx**2 + ny**2)


@quantity(
    "appendix1.R", "Appendix 1", "image-plane rotation taking (n_x, n_y) to the x axis", Relation.EQUAL, D_N
)
def rotation() -> sp.Matrix:
    c, s = nx / rho, ny / rho
    return sp.Matrix([[c, s, 0], [-s, c, 0], [0, 0, 1]])


def _unit_n(e: sp.Expr) -> sp.Expr:
    return sp.factor(sp.expand(sp.factor(e)).subs(nz**2, 1 - nx**2 - ny**2))


@quantity("appendix1.RCRT", "Appendix 1", "R C_n R^T (up to the scale of C_n)", Relation.PROPORTIONAL, D_N)
def rotated_conic() -> sp.Matrix:
    R = rotation()
    return (R * conic() * R.T).applyfunc(lambda e: sp.factor(sp.radsimp(sp.expand(e))))


@quantity(
    "appendix1.T", "Appendix 1", "T = [[1,0,0],[0,1,0],[t,0,1]] that centres R C_n R^T", Relation.EQUAL, D_N
)
def centring() -> sp.Matrix:
    M = rotated_conic()
    t = sp.factor(-M[2, 0] / M[0, 0])
    return sp.Matrix([[1, 0, 0], [0, 1, 0], [t, 0, 1]])


@quantity(
    "appendix1.TRCRTT",
    "Appendix 1",
    "T R C_n R^T T^T (diagonal, up to the scale of C_n)",
    Relation.PROPORTIONAL,
    D_N,
)
def centred_conic() -> sp.Matrix:
    T = centring()
    return (T * rotated_conic() * T.T).applyfunc(lambda e: sp.factor(sp.cancel(e)))


@quantity(
    "appendix1.C_prime", "Appendix 1", "normal form C' = T R C_n R^T T^T / (-last entry)", Relation.EQUAL, D_N
)
def normal_form() -> sp.Matrix:
    M = centred_conic()
    return (M / (-M[2, 2])).applyfunc(lambda e: sp.factor(sp.cancel(e)))


claim(
    "appendix1.diagonal",
    where="Appendix 1",
    statement="T R C_n R^T T^T is diagonal",
    relation=Relation.EQUAL,
    on=D_N,
    derived=lambda: [centred_conic()[0, 1], centred_conic()[0, 2], centred_conic()[1, 2]],
    candidate=lambda: [0, 0, 0],
)


def foci_of_diagonal(alpha: sp.Expr, beta: sp.Expr) -> tuple[sp.Matrix, sp.Matrix]:
    """Foci (u, 0, 1) of diag(alpha, beta, -1) from the focus condition l^T adj(C) l = 0,
    l = F x (1, i, 0)."""
    u = sp.Symbol("u")
    # adj(C) of the generic diag(a, b, -1), then a = alpha, b = beta: the same matrix as the adjugate of
    # diag(alpha, beta, -1), without the cofactor expansion on C's large rational entries
    a_, b_ = sp.Dummy("alpha"), sp.Dummy("beta")
    A = sp.diag(a_, b_, -1).adjugate().xreplace({a_: alpha, b_: beta})
    # One fraction p/q over common factors (q free of u, so the roots are those of p): sp.solve then
    # returns the same roots as on the expanded sum of fractions, without that sum's huge denominators
    # (for C' of Appendix 1, about 1 s instead of 6-9 s; tests/test_appendix1_foci.py compares the two).
    eq = sp.cancel(A[2, 2] * u**2 - 2 * A[0, 2] * u + A[0, 0] - A[1, 1])
    roots = sp.solve(eq, u)
    return sp.Matrix([roots[0], 0, 1]), sp.Matrix([roots[1], 0, 1])


@quantity("appendix1.foci_normal_form", "Appendix 1", "foci of C' (on the x axis)", Relation.SAME_PAIR, D_N)
def normal_form_foci() -> tuple[sp.Matrix, sp.Matrix]:
    Cp = normal_form()
    return foci_of_diagonal(Cp[0, 0], Cp[1, 1])


# -- general facts on diagonal conics ------------------------------------------------------------

alpha, beta = S.alpha, S.beta
A_AX, B_AX = S.a_axis, S.b_axis
D_DIAG = domain(
    "diagonal conic",
    Factor(
        (alpha, beta),
        lambda rng: {alpha: rational_between(rng, 0.1, 3), beta: rational_between(rng, -3, 3)},
        "alpha > 0, beta != 0",
    ),
)


def _ellipse(rng):  # b = a sqrt(1 - eps^2) rational
    t = rational_between(rng, 0, 1)
    e = 2 * t / (1 + t * t)
    a_ = rational_between(rng, 0.1, 3)
    return {A_AX: a_, S.eps: e, B_AX: a_ * (1 - t * t) / (1 + t * t)}


def _hyperbola(rng):  # b = a sqrt(eps^2 - 1) rational
    t = rational_between(rng, 0, 1)
    a_ = rational_between(rng, 0.1, 3)
    return {A_AX: a_, S.eps: (1 + t * t) / (1 - t * t), B_AX: a_ * 2 * t / (1 - t * t)}


# b first in the order: the relation eliminates b^2, so a^2 - b^2 reduces to a^2 eps^2.
D_ELLIPSE = domain(
    "ellipse a > b > 0 with eccentricity epsilon",
    Factor(
        (B_AX, A_AX, S.eps),
        _ellipse,
        "a > b > 0, b^2 = a^2 (1 - epsilon^2)",
        relations=(B_AX**2 - A_AX**2 * (1 - S.eps**2),),
        positive=(A_AX - B_AX, 1 - S.eps),
    ),
)
D_HYPERBOLA = domain(
    "hyperbola a, b > 0 with eccentricity epsilon",
    Factor(
        (B_AX, A_AX, S.eps),
        _hyperbola,
        "a, b > 0, b^2 = a^2 (epsilon^2 - 1)",
        relations=(B_AX**2 - A_AX**2 * (S.eps**2 - 1),),
        positive=(S.eps - 1,),
    ),
)


@quantity("appendix1.diag_foci", "Appendix 1", "foci of diag(alpha, beta, -1)", Relation.SAME_PAIR, D_DIAG)
def diag_foci() -> tuple[sp.Matrix, sp.Matrix]:
    return foci_of_diagonal(alpha, beta)


@quantity(
    "appendix1.ellipse.foci", "Appendix 1", "foci of diag(a^-2, b^-2, -1)", Relation.SAME_PAIR, D_ELLIPSE
)
def ellipse_foci() -> tuple[sp.Matrix, sp.Matrix]:
    return foci_of_diagonal(A_AX**-2, B_AX**-2)


@quantity(
    "appendix1.hyperbola.foci", "Appendix 1", "foci of diag(a^-2, -b^-2, -1)", Relation.SAME_PAIR, D_HYPERBOLA
)
def hyperbola_foci() -> tuple[sp.Matrix, sp.Matrix]:
    return foci_of_diagonal(A_AX**-2, -(B_AX**-2))


@quantity(
    "appendix1.ellipse.eccentricity",
    "Appendix 1",
    "eccentricity |F1F2| / (2a) of diag(a^-2, b^-2, -1)",
    Relation.EQUAL,
    D_ELLIPSE,
)
def ellipse_eccentricity() -> sp.Expr:
    return _eccentricity(ellipse_foci())


@quantity(
    "appendix1.hyperbola.eccentricity",
    "Appendix 1",
    "eccentricity |F1F2| / (2a) of diag(a^-2, -b^-2, -1)",
    Relation.EQUAL,
    D_HYPERBOLA,
)
def hyperbola_eccentricity() -> sp.Expr:
    return _eccentricity(hyperbola_foci())


def _eccentricity(foci: tuple[sp.Matrix, sp.Matrix]) -> sp.Expr:
    """|F1F2| / (2a) for foci (u, 0, 1) on the x axis of a conic with semi-axis a along it."""
    F1, F2 = foci
    return sp.simplify(sp.Abs(F1[0] - F2[0]) / (2 * A_AX))
