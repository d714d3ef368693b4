"""Section 4: Lemma 3 (foci of line images are dual projections of the normal), Lemma 4, Theorem 2
and its corollaries.

The dual parameters are *solved for* from l + m = l' + m', l^2 + l'^2 = 1 (l' >= 0). Lemma 3 compares
the foci of C_n, found from the focus condition in :mod:`proofs.line_images`, with s_{l',m'}(n) built
by the construction of :mod:`proofs.lemma2_sphere_equivalence`. Lemma 4 is checked through its proof's
steps: for every normal m orthogonal to n (a line through the point P = s_{l,m}(n)), the foci of C_m
lie on the line image of n in the dual plane, whose foci are P again.
"""

from __future__ import annotations

import random

import sympy as sp

from . import symbols as S
from .domains import ECC_CONIC, SPHERE_L1, SPHERE_LM, Factor, _q, domain
from .engine import Point
from .lemma2_sphere_equivalence import lemma2_l, spherical_projection_pair
from .line_images import D_N, conic, conic_direct_lm, foci
from .registry import claim, quantity

l, m, ld, md, eps = S.l, S.m, S.ld, S.md, S.eps
nx, ny, nz, mx, my, mz = S.nx, S.ny, S.nz, S.mx, S.my, S.mz
D_LM = domain("sphere model", SPHERE_LM)


@quantity(
    "lemma3.dual_parameters",
    "Sec. 4, Lemma 3",
    "(l', m') solving l + m = l' + m', l^2 + l'^2 = 1, l' >= 0",
    "equal",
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


quantity("lemma3.l_dual", "Sec. 4, Lemma 3", "l' of the dual plane", "equal", D_LM)(lambda: dual(l, m)[0])
quantity("lemma3.m_dual", "Sec. 4, Lemma 3", "m' of the dual plane", "equal", D_LM)(lambda: dual(l, m)[1])


def _image_of(pair: tuple[sp.Matrix, sp.Matrix], X: sp.Matrix) -> tuple[sp.Matrix, sp.Matrix]:
    rep = {S.x: X[0], S.y: X[1], S.z: X[2]}
    return tuple(P.subs(rep, simultaneous=True) for P in pair)  # type: ignore[return-value]


claim(
    "lemma3.foci_are_dual_projection",
    "Sec. 4, Lemma 3",
    "the foci pair of C_n is s_{l',m'}(n) (as an unordered pair, up to scale)",
    "same_pair",
    D_N,
    foci,
    lambda: _image_of(spherical_projection_pair(*dual(l, m)), sp.Matrix([nx, ny, nz])),
)

claim(
    "theorem2.involution",
    "Sec. 4, Theorem 2",
    "the duality is an involution: (l'', m'') = (l, m)",
    "equal",
    D_LM,
    lambda: sp.Matrix(dual(*dual(l, m))),
    lambda: sp.Matrix([l, m]),
)


# -- Lemma 4 ---------------------------------------------------------------------------------------


def _orthonormal_pair(rng: random.Random) -> Point:
    # a rational rotation from a rational quaternion (Cayley): n = R e3, m = R e1
    a, b, c, d = (_q(rng, -2, 2) for _ in range(4))
    nrm = a * a + b * b + c * c + d * d
    if nrm == 0:
        a = sp.Integer(1)
        nrm = a * a + b * b + c * c + d * d
    R = (
        sp.Matrix(
            [
                [a * a + b * b - c * c - d * d, 2 * (b * c - a * d), 2 * (b * d + a * c)],
                [2 * (b * c + a * d), a * a - b * b + c * c - d * d, 2 * (c * d - a * b)],
                [2 * (b * d - a * c), 2 * (c * d + a * b), a * a - b * b - c * c + d * d],
            ]
        )
        / nrm
    )
    return {nx: R[0, 2], ny: R[1, 2], nz: R[2, 2], mx: R[0, 0], my: R[1, 0], mz: R[2, 0]}


ORTHO = Factor(
    (nz, mz, nx, ny, mx, my),
    _orthonormal_pair,
    "|n| = |m| = 1, n . m = 0",
    relations=(nx**2 + ny**2 + nz**2 - 1, mx**2 + my**2 + mz**2 - 1, nx * mx + ny * my + nz * mz),
)
D_ORTHO = domain("orthonormal n, m; sphere model", ORTHO, SPHERE_LM)


def _foci_of_m() -> tuple[sp.Matrix, sp.Matrix]:
    return tuple(F.subs({nx: mx, ny: my, nz: mz}, simultaneous=True) for F in foci())  # type: ignore


claim(
    "lemma4.foci_on_dual_line_image",
    "Sec. 4, Lemma 4 (proof)",
    "for every line through P = s_{l,m}(n) (normal m orthogonal to n) the foci of its image lie on "
    "the line image of n in the dual plane pi_{l',m'}",
    "equal",
    D_ORTHO,
    lambda: [sp.factor((F.T * conic_direct_lm(*dual(l, m)) * F)[0]) for F in _foci_of_m()],
    lambda: [0, 0],
    budget=60.0,
)

claim(
    "lemma4.locus_foci_are_P",
    "Sec. 4, Lemma 4",
    "the foci of that locus conic (the line image of n in pi_{l',m'}) are the points of P = s_{l,m}(n)",
    "same_pair",
    D_N,
    lambda: tuple(F.subs({l: dual(l, m)[0], m: dual(l, m)[1]}, simultaneous=True) for F in foci()),
    lambda: _image_of(spherical_projection_pair(l, m), sp.Matrix([nx, ny, nz])),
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
    lambda: (lambda P: (P, P))(_image_of(spherical_projection_pair(0, 1 + m), sp.Matrix([nx, ny, nz]))[0]),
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
    return sp.Matrix(sorted((sp.nsimplify(sp.radsimp(s_)) for s_ in sols), key=lambda v: float(v)))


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
