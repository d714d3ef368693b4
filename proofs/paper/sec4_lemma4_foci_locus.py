"""Lemma 4 (Section 4): the foci of all line images through a point lie on a conic whose foci are
that point pair.

Checked through the steps of the proof: for every normal m orthogonal to n (a line through the image
point pair P = s_{l,m}(n)), the foci of C_m lie on the line image of n in the dual plane pi_{l',m'}
(Lemma 3 applied to m, and m on the great circle of n); the foci of that conic are P again (Lemma 3
applied in the dual plane, the duality being an involution).
"""

from __future__ import annotations

import sympy as sp

from ..kernel import symbols as S
from ..kernel.domains import ORTHONORMAL, SPHERE_LM, Factor, domain
from ..kernel.engine import Relation
from ..kernel.registry import claim, quantity
from .sec3_lemma2_sphere_equivalence import spherical_projection_pair
from .sec3p2_line_images import D_N, conic_direct_lm, foci
from .sec4_lemma3_foci_duality import dual, image_of

l, m = S.l, S.m
nx, ny, nz, mx, my, mz = S.nx, S.ny, S.nz, S.mx, S.my, S.mz

D_ORTHO = domain("orthonormal n, m; sphere model", ORTHONORMAL, SPHERE_LM)


def _foci_of_m() -> tuple[sp.Matrix, sp.Matrix]:
    return tuple(F.subs({nx: mx, ny: my, nz: mz}, simultaneous=True) for F in foci())  # type: ignore


claim(
    "lemma4.foci_on_dual_line_image",
    where="Sec. 4, Lemma 4 (proof)",
    statement="for every line through P = s_{l,m}(n) (normal m orthogonal to n) the foci of its image lie on "
    "the line image of n in the dual plane pi_{l',m'}",
    relation=Relation.EQUAL,
    on=D_ORTHO,
    derived=lambda: [sp.factor((F.T * conic_direct_lm(*dual(l, m)) * F)[0]) for F in _foci_of_m()],
    candidate=lambda: [0, 0],
    budget=60.0,
)

claim(
    "lemma4.locus_foci_are_P",
    where="Sec. 4, Lemma 4",
    statement="the foci of that locus conic (the line image of n in pi_{l',m'}) are the points of P = "
    "s_{l,m}(n)",
    relation=Relation.SAME_PAIR,
    on=D_N,
    derived=lambda: tuple(F.subs({l: dual(l, m)[0], m: dual(l, m)[1]}, simultaneous=True) for F in foci()),
    candidate=lambda: image_of(spherical_projection_pair(l, m), sp.Matrix([nx, ny, nz])),
)


# -- the printed steps, in the frame n_y = 0 -------------------------------------------------------


def _circle_point(rng, cs, sn):  # rational point of the unit circle
    from ..kernel.domains import random_sign, rational_between

    t = rational_between(rng, 0, 1)
    return {cs: random_sign(rng) * (1 - t * t) / (1 + t * t), sn: random_sign(rng) * 2 * t / (1 + t * t)}


D_PENCIL = domain(
    "n = (n_x, 0, n_z), angle theta_k, sphere model",
    Factor(
        (nz, nx), lambda rng: _circle_point(rng, nx, nz), "n_x^2 + n_z^2 = 1", relations=(nx**2 + nz**2 - 1,)
    ),
    Factor(
        (S.sth, S.cth),
        lambda rng: _circle_point(rng, S.cth, S.sth),
        "cos^2 + sin^2 = 1",
        relations=(S.cth**2 + S.sth**2 - 1,),
    ),
    SPHERE_LM,
)


@quantity(
    "lemma4.normals",
    "Sec. 4, Lemma 4 proof",
    "normals of the planes through n = (n_x, 0, n_z): cos(theta) e_y + sin(theta) (n x e_y)",
    Relation.PROPORTIONAL,
    D_PENCIL,
)
def pencil_normals() -> sp.Matrix:
    n = sp.Matrix([nx, 0, nz])
    ey = sp.Matrix([0, 1, 0])
    return S.cth * ey + S.sth * n.cross(ey)


@quantity(
    "lemma4.foci",
    "Sec. 4, Lemma 4 proof",
    "foci of the line images of the pencil",
    Relation.SAME_PAIR,
    D_PENCIL,
)
def pencil_foci() -> tuple[sp.Matrix, sp.Matrix]:
    k = pencil_normals()
    return tuple(F.subs({nx: k[0], ny: k[1], nz: k[2]}, simultaneous=True) for F in foci())  # type: ignore


@quantity(
    "lemma4.locus_conic_foci",
    "Sec. 4, Lemma 4 proof",
    "foci of the locus conic (the line image of n in the dual plane), n_y = 0",
    Relation.SAME_PAIR,
    D_PENCIL,
)
def locus_conic_foci() -> tuple[sp.Matrix, sp.Matrix]:
    ldual, mdual = dual(l, m)
    return tuple(F.subs({l: ldual, m: mdual}, simultaneous=True).subs(ny, 0) for F in foci())  # type: ignore
