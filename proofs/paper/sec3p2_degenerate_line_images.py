"""Section 3.2, the degenerate line image of the parabolic camera (l = 1): a plane through the axis
(n_z = 0) images to a line through the image centre, and there the derived C_n vanishes identically.

At l = 1 every entry of C_n (``proofs.paper.sec3p2_line_images.conic``) has the factor n_z: C_n = n_z K_n
with K_n polynomial in n and m (claim ``line_image.parabolic.axial.factor``). Wherever n_z != 0, K_n is
C_n up to scale (the circle of the line image); at n_z = 0, where C_n = 0 says nothing, K_n is the line
pair (l + m)(L M^T + M L^T), L = (n_x, n_y, 0) the image line n_x u + n_y v = 0 through the centre and
M = (0, 0, 1) the line at infinity (``line_image.parabolic.axial.line``): the limit of the normalised line
images as n_z -> 0, and the image of the great circle (``line_image.parabolic.axial.points``: the images of
its points lie on K_n; the image line is the finite part of the zero set of K_n).
"""

from __future__ import annotations

import sympy as sp

from ..kernel import symbols as S
from ..kernel.domains import SPHERE_L1, UNIT_N, Factor, domain, random_sign, rational_between
from ..kernel.engine import Relation
from ..kernel.registry import claim, quantity
from .sec3p2_line_images import conic

nx, ny, nz, m = S.nx, S.ny, S.nz, S.m

#: a unit normal and m, at l = 1
D_N_PARABOLIC = domain("unit normal, parabolic sphere model (l = 1)", UNIT_N, SPHERE_L1)


def _axial_normal(rng) -> dict:
    """A rational unit normal in the plane z = 0 (n_z = 0: the plane through the viewpoint contains the
    axis): a rational point of the unit circle."""
    t = rational_between(rng, 0, 1)
    return {nx: random_sign(rng) * (1 - t * t) / (1 + t * t), ny: random_sign(rng) * 2 * t / (1 + t * t)}


#: a unit normal with n_z = 0 and m, at l = 1
D_N_AXIAL = domain(
    "unit normal with n_z = 0, parabolic sphere model (l = 1)",
    Factor((nx, ny), _axial_normal, "n_x^2 + n_y^2 = 1", relations=(nx**2 + ny**2 - 1,)),
    SPHERE_L1,
)


@quantity(
    "line_image.parabolic.axial",
    "Sec. 3.2 (l = 1; n_z = 0: the plane contains the axis)",
    "l = 1: K_n = C_n/n_z, the line image of n as a conic that does not vanish at n_z = 0 (3x3, up to "
    "scale; there the image line n_x u + n_y v = 0 with the line at infinity)",
    Relation.PROPORTIONAL,
    D_N_PARABOLIC,
)
def parabolic_line_image_over_nz() -> sp.Matrix:
    C = conic().subs(S.l, 1)
    K = C.applyfunc(lambda e: sp.factor(sp.cancel(e / nz)))
    for e in K:
        if sp.fraction(sp.together(e))[1].has(nz):
            raise AssertionError(f"C_n at l = 1 is not divisible by n_z: {e}")
    return K


claim(
    "line_image.parabolic.axial.factor",
    where="Sec. 3.2 (l = 1)",
    statement="at l = 1 the derived C_n is n_z K_n (every entry has the factor n_z): C_n vanishes "
    "identically at n_z = 0, K_n does not",
    relation=Relation.EQUAL,
    on=D_N_PARABOLIC,
    derived=lambda: conic().subs(S.l, 1),
    candidate=lambda: nz * parabolic_line_image_over_nz(),
)

claim(
    "line_image.parabolic.axial.line",
    where="Sec. 3.2 (l = 1, n_z = 0)",
    statement="at l = 1 and n_z = 0, K_n is the line pair (l + m)(L M^T + M L^T): the image line "
    "L = (n_x, n_y, 0), n_x u + n_y v = 0 through the image centre, with the line at infinity M = (0, 0, 1)",
    relation=Relation.EQUAL,
    on=D_N_AXIAL,
    derived=lambda: parabolic_line_image_over_nz().subs(nz, 0),
    candidate=lambda: (
        (1 + m)
        * (sp.Matrix([nx, ny, 0]) * sp.Matrix([[0, 0, 1]]) + sp.Matrix([0, 0, 1]) * sp.Matrix([[nx, ny, 0]]))
    ),
)


def _image_at_l1(P: sp.Matrix) -> sp.Matrix:
    """s_{1,m} of the sphere point P, homogeneous: ((1 + m) P_x, (1 + m) P_y, 1 - P_z)."""
    return sp.Matrix([(1 + m) * P[0], (1 + m) * P[1], 1 - P[2]])


claim(
    "line_image.parabolic.axial.points",
    where="Sec. 3.2 (l = 1, n_z = 0)",
    statement="at l = 1 and n_z = 0 the images of the great circle orthogonal to n lie on K_n: its point "
    "(n_y, -n_x, 0) on the equator, the south pole (0, 0, -1) and (n_y, -n_x, +-1)/sqrt(2) between them",
    relation=Relation.EQUAL,
    on=D_N_AXIAL,
    derived=lambda: [
        sp.factor((q.T * parabolic_line_image_over_nz().subs(nz, 0) * q)[0])
        for q in (
            _image_at_l1(P)
            for P in (
                sp.Matrix([ny, -nx, 0]),
                sp.Matrix([0, 0, -1]),
                sp.Matrix([ny, -nx, 1]) / sp.sqrt(2),
                sp.Matrix([ny, -nx, -1]) / sp.sqrt(2),
            )
        )
    ],
    candidate=lambda: [0, 0, 0, 0],
)
