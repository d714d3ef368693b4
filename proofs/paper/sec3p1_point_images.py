"""Section 3.1: point images in the sphere model.

* parabolic (l = 1): the north pole has the homogeneous image (0, 0, 0); a point below the equator
  (z < 0) maps inside the fronto-parallel horizon and one above it outside, shown by the identity
  (|q|^2 - R_h^2)(r - z) = 2 z (1 + m)^2 with R_h the horizon radius (the image of the equator);
* hyperbolic (0 < l < 1): points at the height of B map to the line at infinity; a point of the plane
  has two preimages on the sphere (the lift), one below and one above B.
"""

from __future__ import annotations

import sympy as sp

from ..kernel import symbols as S
from ..kernel.domains import PLANE, SPACE, SPHERE_L1, SPHERE_L_CLOSED, SPHERE_LM, domain
from ..kernel.engine import Relation
from ..kernel.registry import claim, quantity
from .sec3_lemma2_sphere_equivalence import spherical_projection_pair

x, y, z, l, m = S.x, S.y, S.z, S.l, S.m
D_L1 = domain("parabolic sphere model", SPHERE_L1)
D_L1_SPACE = domain("space point, parabolic sphere model", SPACE, SPHERE_L1)
D_LM = domain("sphere model", SPHERE_LM)
D_LIFT = domain("image point, sphere model", PLANE, SPHERE_LM)


def image_cartesian(ll: sp.Expr, mm: sp.Expr) -> sp.Matrix:
    P1, _ = spherical_projection_pair(ll, mm)
    return sp.Matrix([sp.factor(P1[0] / P1[2]), sp.factor(P1[1] / P1[2])])


@quantity(
    "point_images.north_pole",
    "Sec. 3.1",
    "homogeneous image of the north pole (0,0,1) under s_{1,m}",
    Relation.EQUAL,
    D_L1,
)
def north_pole_image() -> sp.Matrix:
    P1, _ = spherical_projection_pair(1, m)
    return P1.subs({x: 0, y: 0, z: 1}).applyfunc(sp.simplify)


@quantity(
    "horizon.radius",
    "Sec. 3.2",
    "radius of the fronto-parallel horizon (image of the equator)",
    Relation.EQUAL,
    D_LM,
)
def horizon_radius() -> sp.Expr:
    img = image_cartesian(l, m).subs({x: 1, y: 0, z: 0})
    return sp.factor(sp.sqrt(img[0] ** 2 + img[1] ** 2))


claim(
    "point_images.parabolic.inside_outside",
    where="Sec. 3.1",
    statement="parabolic: (|q|^2 - R_h^2)(r - z) = 2 z (1+m)^2, so z < 0 maps inside the horizon and z > 0 "
    "outside",
    relation=Relation.EQUAL,
    on=D_L1_SPACE,
    derived=lambda: (
        lambda q: sp.factor(
            (q[0] ** 2 + q[1] ** 2 - horizon_radius().subs(l, 1) ** 2) * (sp.sqrt(x**2 + y**2 + z**2) - z)
        )
    )(image_cartesian(1, m)),
    candidate=lambda: 2 * z * (1 + m) ** 2,
)

claim(
    "point_images.north_pole",
    where="Sec. 3.1",
    statement="parabolic: the north pole's homogeneous image is (0, 0, 0)",
    relation=Relation.EQUAL,
    on=D_L1,
    derived=north_pole_image,
    candidate=lambda: sp.Matrix([0, 0, 0]),
)


def lift_pair(ll: sp.Expr, mm: sp.Expr) -> tuple[sp.Matrix, sp.Matrix]:
    """The two points S of the unit sphere with s_{l,m}(S) = (x, y): on the line from B = (0,0,l)
    through the image point (x, y, -m), solved for |S| = 1."""
    t = sp.Symbol("t")
    B = sp.Matrix([0, 0, ll])
    d = sp.Matrix([x, y, -mm]) - B
    pts = []
    for root in sp.solve(sp.expand((B + t * d).dot(B + t * d) - 1), t):
        pts.append((B + root * d).applyfunc(sp.factor))
    return pts[0], pts[1]


@quantity(
    "sphere.lift",
    "Sec. 3.1",
    "the two sphere points over the image point (x, y) of s_{l,m}",
    Relation.SAME_PAIR,
    D_LIFT,
)
def lift() -> tuple[sp.Matrix, sp.Matrix]:
    return lift_pair(l, m)


claim(
    "point_images.lift_on_sphere",
    where="Sec. 3.1",
    statement="both lifted points lie on the unit sphere",
    relation=Relation.EQUAL,
    on=D_LIFT,
    derived=lambda: [sp.expand(Sp.dot(Sp)) for Sp in lift()],
    candidate=lambda: [1, 1],
)


claim(
    "point_images.hyperbolic.two_sheets",
    where="Sec. 3.1 (double covering, Fig. 6)",
    statement="the two lifts S1, S2 of an image point satisfy "
    "(S1_z - l)(S2_z - l) = -(1 - l^2)(l+m)^2 / ((l+m)^2 + x^2 + y^2): "
    "for l < 1 one is below B and one above",
    relation=Relation.EQUAL,
    on=D_LIFT,
    derived=lambda: sp.factor(sp.radsimp(sp.expand((lift()[0][2] - l) * (lift()[1][2] - l)))),
    candidate=lambda: -(1 - l**2) * (l + m) ** 2 / ((l + m) ** 2 + x**2 + y**2),
)

claim(
    "point_images.hyperbolic.infinity",
    where="Sec. 3.1",
    statement="points of the sphere at the height of B (z = l |X|) have W = 0: they map to the line at "
    "infinity",
    relation=Relation.EQUAL,
    on=domain("plane point, sphere model", PLANE, SPHERE_LM),
    derived=lambda: spherical_projection_pair(l, m)[0][2].subs(
        z, l * sp.sqrt(x**2 + y**2) / sp.sqrt(1 - l**2)
    ),
    candidate=lambda: 0,
)


claim(
    "point_images.lift_projects_back",
    where="Sec. 3.1",
    statement="both lifted points map back to the image point: (l+m) S_xy / (l |S| - S_z) = (x, y) with "
    "|S| = 1",
    relation=Relation.EQUAL,
    on=D_LIFT,
    derived=lambda: [sp.factor((l + m) * Sp[k] / (l - Sp[2])) for Sp in lift() for k in (0, 1)],
    candidate=lambda: [x, y, x, y],
)


# -- the radius of a point image and the pairing of Section 3.1 ------------------------------------------

D_SPACE_CLOSED = domain("space point, sphere model 0 <= l <= 1", SPACE, SPHERE_L_CLOSED)
D_PLANE_L1 = domain("image point, parabolic sphere model", PLANE, SPHERE_L1)


@quantity(
    "point_images.radius",
    "Sec. 3.1",
    "distance from the image centre of the image of (x, y, z) under s_{l,m} (the image in the direction of "
    "X), 0 <= l <= 1",
    Relation.EQUAL,
    D_SPACE_CLOSED,
)
def image_radius() -> sp.Expr:
    q = image_cartesian(l, m)
    return sp.sqrt(sp.factor(q[0] ** 2 + q[1] ** 2))


@quantity(
    "point_images.parabolic.radius",
    "Sec. 3.1",
    "distance from the image centre of the image of (x, y, z) under the stereographic s_{1,m}",
    Relation.EQUAL,
    D_L1_SPACE,
)
def parabolic_image_radius() -> sp.Expr:
    return image_radius().subs(l, 1)


def image_of_unit(ll: sp.Expr, mm: sp.Expr, S_: sp.Matrix) -> sp.Matrix:
    """s_{l,m} of a point S of the unit sphere (|S| = 1 used): homogeneous (x, y, w)."""
    P, _ = spherical_projection_pair(ll, mm)
    P = P.subs(sp.sqrt(x**2 + y**2 + z**2), 1)
    return P.subs({x: S_[0], y: S_[1], z: S_[2]}, simultaneous=True).applyfunc(sp.factor)


def _mates(ll: sp.Expr, mm: sp.Expr) -> list[sp.Matrix]:
    """For each sphere point S over the image point (x, y) (claim point_images.lift_on_sphere: |S| = 1),
    the image of -S (homogeneous (x, y, w)): the other point of the pair the image point belongs to."""
    return [image_of_unit(ll, mm, -Sp) for Sp in lift_pair(ll, mm)]


@quantity(
    "point_images.parabolic.pair",
    "Sec. 3.1",
    "parabolic (l = 1): the point paired with the image point (x, y), i.e. the image of the antipode of its "
    "lift (Cartesian; inside the horizon paired with outside)",
    Relation.EQUAL,
    D_PLANE_L1,
)
def parabolic_mate() -> sp.Matrix:
    t = sp.Symbol("t")
    north = sp.Matrix([0, 0, 1])
    d = sp.Matrix([x, y, -m]) - north  # the line from B = N through the image point (x, y, -m)
    roots = sp.solve(sp.factor(sp.expand((north + t * d).dot(north + t * d) - 1)), t)
    if len(roots) != 2 or 0 not in roots:
        raise AssertionError(f"for l = 1 one lift of every image point is the north pole, got t = {roots}")
    (t_other,) = [r for r in roots if r != 0]
    mate = image_of_unit(1, m, -(north + t_other * d))
    return sp.Matrix([sp.factor(mate[0] / mate[2]), sp.factor(mate[1] / mate[2])])


@quantity(
    "point_images.pair",
    "Sec. 3.1 (hyperbolic: Fig. 6)",
    "the points paired with the image point (x, y) under s_{l,m}, 0 < l < 1: the images of the antipodes of "
    "its two lifts (homogeneous; an enumeration)",
    Relation.SAME_PAIR,
    D_LIFT,
)
def mates() -> tuple[sp.Matrix, sp.Matrix]:
    first, second = _mates(l, m)
    return first, second
