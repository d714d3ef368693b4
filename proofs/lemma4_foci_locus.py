"""Lemma 4 (Section 4): the foci of all line images through a point lie on a conic whose foci are
that point pair.

Checked through the steps of the proof: for every normal m orthogonal to n (a line through the image
point pair P = s_{l,m}(n)), the foci of C_m lie on the line image of n in the dual plane pi_{l',m'}
(Lemma 3 applied to m, and m on the great circle of n); the foci of that conic are P again (Lemma 3
applied in the dual plane, the duality being an involution).
"""

from __future__ import annotations

import sympy as sp

from . import symbols as S
from .domains import ORTHONORMAL, SPHERE_LM, domain
from .lemma2_sphere_equivalence import spherical_projection_pair
from .lemma3_foci_duality import dual, image_of
from .line_images import D_N, conic_direct_lm, foci
from .registry import claim

l, m = S.l, S.m
nx, ny, nz, mx, my, mz = S.nx, S.ny, S.nz, S.mx, S.my, S.mz

D_ORTHO = domain("orthonormal n, m; sphere model", ORTHONORMAL, SPHERE_LM)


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
    lambda: image_of(spherical_projection_pair(l, m), sp.Matrix([nx, ny, nz])),
)
