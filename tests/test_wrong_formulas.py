"""The engine rejects deliberately wrong formulas, with a valid counterexample."""

from __future__ import annotations

import sympy as sp

from proofs import symbols as S
from proofs.checker import check
from proofs.engine import decide, recheck
from proofs.lemma2_sphere_equivalence import D_2D, catadioptric_images_2d
from proofs.registry import QUANTITIES


def test_wrong_l_fails():
    v = check("theorem1.hyperbolic.l", r"\frac{2\epsilon}{1-\epsilon^2}")
    assert v.verdict == "fails"
    assert recheck(v.certificate, QUANTITIES["theorem1.hyperbolic.l"].domain)


def test_right_l_holds():
    assert check("theorem1.hyperbolic.l", r"\frac{2\epsilon}{1+\epsilon^2}").verdict == "holds"


def test_flipped_sign_in_eq1_fails():
    x, y, eps, lam, mu = S.x, S.y, S.eps, S.lam, S.mu
    s = sp.sqrt(x**2 + y**2)

    def eq1(sign):
        return tuple(
            sp.Matrix([x * (2 * eps * lam - mu * (1 - eps**2)), -(1 + eps**2) * y - 2 * k * sign * eps * s])
            for k in (-1, 1)
        )

    good = decide("same_pair", catadioptric_images_2d(), eq1(1), D_2D)
    assert good.verdict == "holds"
    bad = decide(
        "same_pair",
        catadioptric_images_2d(),
        tuple(sp.Matrix([M[0], M[1].subs(y, -y)]) for M in eq1(1)),
        D_2D,
    )
    assert bad.verdict == "fails"
    assert recheck(bad.certificate, D_2D)
