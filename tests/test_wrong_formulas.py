"""The engine rejects deliberately wrong formulas, with a valid counterexample."""

from __future__ import annotations

import sympy as sp

from proofs.errata.checker import check
from proofs.kernel import symbols as S
from proofs.kernel.engine import decide, recheck
from proofs.kernel.geometry import perspectivity, point_on_hyperplane
from proofs.kernel.registry import CLAIMS, QUANTITIES
from proofs.paper.sec3_lemma2_sphere_equivalence import D_2D, catadioptric_images_2d
from proofs.paper.sec3_note1_oblique_image_plane import parts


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


def test_wrong_perspectivity_fails():
    """Note 1: the map must be built from the new image hyperplane ell'; built from ell (the projection
    back onto ell itself), or transposed, it is not the change of image plane."""
    cl = CLAIMS["note1.perspectivity.2d"]
    B, R, ell, ellp = parts(2)
    on_new = point_on_hyperplane(B, R, ellp)
    on_old = point_on_hyperplane(B, R, ell)
    assert decide("proportional", on_new, perspectivity(B, ellp) * on_old, cl.domain).verdict == "holds"
    for wrong in (perspectivity(B, ell), perspectivity(B, ellp).T):
        bad = decide("proportional", on_new, wrong * on_old, cl.domain)
        assert bad.verdict == "fails"
        assert recheck(bad.certificate, cl.domain)
