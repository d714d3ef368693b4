"""Appendix 1's focus condition: :func:`foci_of_diagonal` takes adj(C) from the generic diagonal matrix and
solves one cancelled fraction, instead of the adjugate of C itself and the expanded sum of fractions it
once solved (issue 14: 6-9 s of ``make verify`` for C'). The roots must be the very same expressions
(``srepr``), so that no verdict, certificate or generated code can change."""

from __future__ import annotations

import pytest
import sympy as sp

from proofs.kernel import symbols as S
from proofs.paper.sec_a1_conic_normal_form import A_AX, B_AX, foci_of_diagonal


def _expanded_roots(alpha: sp.Expr, beta: sp.Expr) -> tuple[sp.Matrix, sp.Matrix]:
    """The former route: sp.solve on the expanded condition l^T adj(C) l = 0, adj(C) of C itself."""
    C = sp.diag(alpha, beta, -1)
    u = sp.Symbol("u")
    A = C.adjugate()
    roots = sp.solve(sp.expand(A[2, 2] * u**2 - 2 * A[0, 2] * u + A[0, 0] - A[1, 1]), u)
    return sp.Matrix([roots[0], 0, 1]), sp.Matrix([roots[1], 0, 1])


@pytest.mark.parametrize(
    "alpha, beta",
    [
        (S.alpha, S.beta),  # appendix1.diag_foci
        (A_AX**-2, B_AX**-2),  # appendix1.ellipse.foci
        (A_AX**-2, -(B_AX**-2)),  # appendix1.hyperbola.foci
        # a normal form shaped like C' (a square over a product, and a fraction), small enough to be quick
        ((S.l**2 - S.nx**2) ** 2 / (S.l**2 * (S.l + S.m) ** 2), (S.l**2 - S.nx**2) / (S.l + S.m) ** 2),
    ],
)
def test_same_roots_as_the_expanded_equation(alpha: sp.Expr, beta: sp.Expr) -> None:
    new, old = foci_of_diagonal(alpha, beta), _expanded_roots(alpha, beta)
    assert [sp.srepr(p) for p in new] == [sp.srepr(p) for p in old]


def test_the_foci_satisfy_the_focus_condition() -> None:
    """diag(alpha, beta, -1) has its foci at (+-sqrt(1/alpha - 1/beta), 0, 1) (Appendix 1)."""
    F1, F2 = foci_of_diagonal(S.alpha, S.beta)
    assert sp.cancel(F1[0] ** 2 - (1 / S.alpha - 1 / S.beta)) == 0
    assert sp.cancel(F1[0] + F2[0]) == 0
