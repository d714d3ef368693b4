"""Lemma 3 (Section 4): the foci of a line image are the dual projection of the plane's normal.

The dual parameters are *solved for* from l + m = l' + m', l^2 + l'^2 = 1 (l' >= 0). The foci of C_n,
found from the focus condition in :mod:`proofs.paper.sec3p2_line_images`, are compared with s_{l',m'}(n)
built by the
construction of :mod:`proofs.paper.sec3_lemma2_sphere_equivalence`.
"""

from __future__ import annotations

import sympy as sp

from ..kernel import symbols as S
from ..kernel.domains import SPHERE_LM, UNIT_N, Factor, domain
from ..kernel.engine import Relation
from ..kernel.registry import claim, quantity
from .sec3_lemma2_sphere_equivalence import spherical_projection_pair
from .sec3p2_line_images import D_N, foci

l, m, ld, md = S.l, S.m, S.ld, S.md
nx, ny, nz = S.nx, S.ny, S.nz
D_LM = domain("sphere model", SPHERE_LM)


@quantity(
    "lemma3.dual_parameters",
    "Sec. 4, Lemma 3",
    "(l', m') solving l + m = l' + m', l^2 + l'^2 = 1, l' >= 0",
    Relation.EQUAL,
    D_LM,
)
def dual_parameters_lm() -> sp.Matrix:
    sols = sp.solve([l + m - ld - md, l**2 + ld**2 - 1], [ld, md], dict=True)
    keep = [s_ for s_ in sols if s_[ld].subs(l, sp.Rational(1, 2)) >= 0]
    if len(keep) != 1:
        raise AssertionError(f"expected one solution with l' >= 0, got {sols}")
    # sympy splits the root as sqrt(1 - l) sqrt(1 + l); recombine (both factors are real for 0 <= l <= 1)
    l_dual = sp.sqrt(sp.expand(keep[0][ld] ** 2))
    return sp.Matrix([l_dual, sp.expand(l + m - l_dual)])


def dual(ll: sp.Expr, mm: sp.Expr) -> tuple[sp.Expr, sp.Expr]:
    d = dual_parameters_lm()
    return d[0].subs({l: ll, m: mm}, simultaneous=True), d[1].subs({l: ll, m: mm}, simultaneous=True)


quantity("lemma3.l_dual", "Sec. 4, Lemma 3", "l' of the dual plane", Relation.EQUAL, D_LM)(
    lambda: dual(l, m)[0]
)
quantity("lemma3.m_dual", "Sec. 4, Lemma 3", "m' of the dual plane", Relation.EQUAL, D_LM)(
    lambda: dual(l, m)[1]
)


def image_of(pair: tuple[sp.Matrix, sp.Matrix], X: sp.Matrix) -> tuple[sp.Matrix, sp.Matrix]:
    rep = {S.x: X[0], S.y: X[1], S.z: X[2]}
    return tuple(P.subs(rep, simultaneous=True) for P in pair)  # type: ignore[return-value]


claim(
    "lemma3.foci_are_dual_projection",
    where="Sec. 4, Lemma 3",
    statement="the foci pair of C_n is s_{l',m'}(n) (as an unordered pair, up to scale)",
    relation=Relation.SAME_PAIR,
    on=D_N,
    derived=foci,
    candidate=lambda: image_of(spherical_projection_pair(*dual(l, m)), sp.Matrix([nx, ny, nz])),
)


def _dual_lm(rng):  # (l', m') with sqrt(1 - l'^2) rational
    from ..kernel.domains import rational_between

    t = rational_between(rng, 0, 1)
    return {ld: 2 * t / (1 + t * t), md: rational_between(rng, -3, 4)}


D_N_DUAL = domain(
    "unit normal, dual parameters",
    UNIT_N,
    Factor((ld, md), _dual_lm, "0 < l' < 1, m' real"),
)


@quantity(
    "lemma3.foci_dual_form",
    "Sec. 4, Lemma 3 proof",
    "foci of C_n written with the dual parameters (l = sqrt(1 - l'^2), m = l' + m' - l)",
    Relation.SAME_PAIR,
    D_N_DUAL,
)
def foci_in_dual_parameters() -> tuple[sp.Matrix, sp.Matrix]:
    lam_ = sp.sqrt(1 - ld**2)
    rep = {l: lam_, m: ld + md - lam_}
    return tuple(F.subs(rep, simultaneous=True) for F in foci())  # type: ignore[return-value]
