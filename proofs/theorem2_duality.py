"""Theorem 2 (Duality, Section 4) and its corollaries.

The duality maps a line image of pi_{l,m} to its foci pair, a point of the dual plane pi_{l',m'}; it
is an involution, and it preserves incidence (join and meet are computed through the sphere, as the
paper defines them for catadioptric planes).
"""

from __future__ import annotations

import sympy as sp

from . import symbols as S
from .domains import ECC_CONIC, SPHERE_L1, Factor, domain
from .lemma2_sphere_equivalence import lemma2_l, spherical_projection_pair
from .lemma3_foci_duality import D_LM, dual, image_of
from .line_images import D_N, conic, foci
from .registry import claim, quantity

l, m, eps = S.l, S.m, S.eps
nx, ny, nz = S.nx, S.ny, S.nz

claim(
    "theorem2.involution",
    "Sec. 4, Theorem 2",
    "the duality is an involution: (l'', m'') = (l, m)",
    "equal",
    D_LM,
    lambda: sp.Matrix(dual(*dual(l, m))),
    lambda: sp.Matrix([l, m]),
)


# -- Corollaries of Theorem 2 -------------------------------------------------------------------

D_N1 = domain(
    "unit normal, parabolic sphere model",
    Factor((nz, nx, ny), D_N.sample, "|n| = 1", relations=(nx**2 + ny**2 + nz**2 - 1,)),
    SPHERE_L1,
)

claim(
    "theorem2.corollary1.circle",
    "Sec. 4, Theorem 2, Corollary 1",
    "parabolic (l = 1): the line image is a circle (C00 = C11, C01 = 0)",
    "equal",
    D_N1,
    lambda: [conic().subs(l, 1)[0, 0] - conic().subs(l, 1)[1, 1], conic().subs(l, 1)[0, 1]],
    lambda: [0, 0],
)

claim(
    "theorem2.corollary1.centre_is_perspective",
    "Sec. 4, Theorem 2, Corollary 1",
    "parabolic: both foci equal the perspective image s_{0, 1+m}(n) of the normal (focal length 1 + m)",
    "same_pair",
    D_N1,
    lambda: tuple(F.subs(l, 1) for F in foci()),
    lambda: (lambda P: (P, P))(image_of(spherical_projection_pair(0, 1 + m), sp.Matrix([nx, ny, nz]))[0]),
)

D_ECC = domain("eccentricity", ECC_CONIC)
for _name, _dual_eps in (("minus", (1 - eps) / (1 + eps)), ("plus", (1 + eps) / (1 - eps))):
    claim(
        f"theorem2.corollary2.{_name}",
        "Sec. 4, Theorem 2, Corollary 2",
        f"eps is dual to |{_dual_eps}|: l(eps_dual)^2 = l'(eps)^2 = 1 - l(eps)^2 (both l >= 0)",
        "equal",
        D_ECC,
        (lambda e: lambda: sp.factor(lemma2_l().subs(eps, e) ** 2))(_dual_eps),
        lambda: sp.factor(dual(lemma2_l(), 0)[0] ** 2),
    )


@quantity(
    "duality.self_dual",
    "Sec. 4, Theorem 2, Corollary 3",
    "eccentricities with l = l' (positive, sorted)",
    "equal",
    domain("none"),
)
def self_dual_eccentricities() -> sp.Matrix:
    sols = sp.solve(sp.Eq(lemma2_l(), dual(lemma2_l(), 0)[0]), eps)
    return sp.Matrix(sorted((sp.radsimp(s_) for s_ in sols), key=lambda v: float(v)))


claim(
    "theorem2.corollary3.self_dual",
    "Sec. 4, Theorem 2, Corollary 3",
    "l = l' exactly for eps = sqrt(2) - 1 and sqrt(2) + 1, where l = 1/sqrt(2)",
    "equal",
    domain("none"),
    lambda: sp.Matrix(
        [*self_dual_eccentricities(), *[lemma2_l().subs(eps, e) for e in self_dual_eccentricities()]]
    ),
    lambda: sp.Matrix([sp.sqrt(2) - 1, sp.sqrt(2) + 1, 1 / sp.sqrt(2), 1 / sp.sqrt(2)]),
)
