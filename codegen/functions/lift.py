"""The lift of image points to the sphere (Section 3.1): the inverse of s_{l,m} on its image.

Sources from :mod:`proofs` (never retyped): ``lift_pair(l, m)`` of Section 3.1 (the two sphere points with
a given image), and ``spherical_projection_pair(l, m)`` of Lemma 2 for the round trip. The emitted form,
proved equal to its source:

* ``lift``: the sphere point below the projection centre ``(0, 0, l)`` on the line through the image point
  ``(q, -m)``; the root is chosen by the sign of ``l + m`` (of ``k = l + m`` itself: its scaled copy
  ``k/q_scale`` underflows to 0 for ``|q|`` far above ``|k|``) so that no sum cancels, and its height is
  written as ``(l^2 rho^2 - k^2)/(l rho^2 + |k| sqrt(D))``, which cancels only where the height itself is
  ill-conditioned (near the height 0); at ``l = 0`` it is the unit vector ``+-(q, -k)/|(q, k)|``.
"""

from __future__ import annotations

import sympy as sp
from sympy.codegen.cfunctions import hypot

from proofs.kernel import symbols as S
from proofs.kernel.domains import PLANE, SPHERE_L1, SPHERE_LM, domain
from proofs.paper.sec3_lemma2_sphere_equivalence import spherical_projection_pair
from proofs.paper.sec3p1_point_images import lift_pair

from ..devices import PowerOfTwo
from ..spec import Branch, Fact, FunctionSpec, Local, Output, PointInput, Proof
from .common import L_PARAM, LM_CHECKS, M_PARAM, UE, l, m, scale_factor

Q_INPUT = PointInput("q", (S.x, S.y), ("q_x", "q_y"), "image points (q_x, q_y)")


def lift_roots() -> tuple[sp.Matrix, sp.Matrix]:
    """The two points of ``proofs.paper.sec3p1_point_images.lift_pair(l, m)`` as ``('+' root, '-' root)``.

    On the line ``B + t (q - B)`` from ``B = (0, 0, l)`` through ``(x, y, -m)``, the '+' root has the larger
    ``t`` (``t k > 0`` when ``k = l + m > 0``); identified at a sample point, not by sympy's root order.
    """
    roots = lift_pair(S.l, S.m)
    probe = {S.l: sp.Rational(1, 2), S.m: 1, S.x: 1, S.y: 0}
    plus, minus = sorted(roots, key=lambda P: -P[0].subs(probe))
    return plus, minus


def lift() -> FunctionSpec:
    """The spec of lift."""
    plus, minus = lift_roots()

    x, y = Q_INPUT.code
    k, q_max, a, b, c, rho, sD = sp.symbols("k q_max a b c rho sqrt_D", real=True)
    q_scale = sp.Symbol("q_scale", positive=True)
    locals_ = (
        Local(k, l + m),
        Local(q_max, sp.Max(sp.Abs(x), sp.Abs(y), sp.Abs(k)), "max(|q_x|, |q_y|, |l + m|)"),
        Local(q_scale, PowerOfTwo(q_max), "a power of two (S is homogeneous of degree 0 in (q, k))",
              True),
        Local(a, x / q_scale),
        Local(b, y / q_scale),
        Local(c, k / q_scale),
        Local(rho, hypot(a, b)),
        Local(sD, hypot(c, sp.sqrt((1 - l) * (1 + l)) * rho), "sqrt(D), D = c^2 + (1 - l^2) rho^2, by hypot"),
    )
    dom = domain("q / q_scale, sphere model", PLANE, SPHERE_LM, scale_factor(q_scale))
    den = rho**2 + c**2
    S_plus = (a * (l * c + sD) / den, b * (l * c + sD) / den,
              UE((l * rho - c) / (l * rho**2 + c * sD)) * (l * rho + c))
    S_minus = (a * (l * c - sD) / den, b * (l * c - sD) / den,
               UE((l * rho + c) / (l * rho**2 - c * sD)) * (l * rho - c))
    at0 = ((S.l, 0),)
    # at l = 0 only m is free (SPHERE_L1 is the factor "m real")
    dom0 = domain("q / q_scale, perspective sphere model (l = 0)", PLANE, SPHERE_L1, scale_factor(q_scale))
    out = Output("S", "the lifted point on the unit sphere", (
        Branch(sp.Eq(l, 0) & (k > 0), (a / sD, b / sD, -c / sD),
               (Proof("the '+' root of lift_pair", tuple(plus), dom0, at=at0),), positive=(sD,),
               note="l = 0, l + m > 0: S = (q, -k)/|(q, k)| (rho^2 + k^2 = D): no denominator that vanishes "
                    "when k/q_scale underflows"),
        Branch(sp.Eq(l, 0), (-a / sD, -b / sD, c / sD),
               (Proof("the '-' root of lift_pair", tuple(minus), dom0, at=at0),), positive=(sD,),
               note="l = 0, l + m < 0: S = -(q, -k)/|(q, k)|"),
        Branch(k > 0, S_plus, (Proof("the '+' root of lift_pair", tuple(plus), dom),),
               positive=(den, l * rho**2 + c * sD),
               note="l + m > 0 (its sign, not that of the scaled c = k/q_scale, which can underflow to 0): "
                    "t = (l k + sqrt(D))/(rho^2 + k^2) > 0, a sum of nonnegative terms"),
        Branch(sp.true, S_minus, (Proof("the '-' root of lift_pair", tuple(minus), dom),),
               positive=(den, l * rho**2 - c * sD),
               note="l + m < 0: t = (l k - sqrt(D))/(rho^2 + k^2) < 0, no cancellation either"),
    ), size=3)
    P1, _ = spherical_projection_pair(S.l, S.m)
    r_src = sp.sqrt(S.x**2 + S.y**2 + S.z**2)
    if not P1.has(r_src):
        raise AssertionError("s_{l,m} is expected in terms of r = sqrt(x^2 + y^2 + z^2)")
    on_sphere = P1.applyfunc(lambda e: e.subs(r_src, 1))  # r = |S| = 1 (point_images.lift_on_sphere)
    d_img = domain("image point, sphere model", PLANE, SPHERE_LM)
    reproject = tuple(
        Fact(f"s_{{l,m}}(S) = q for the {sign} root (|S| = 1 by point_images.lift_on_sphere)", "proportional",
             on_sphere.subs({S.x: root[0], S.y: root[1], S.z: root[2]}, simultaneous=True),
             sp.Matrix([S.x, S.y, 1]), d_img)
        for sign, root in (("'+'", plus), ("'-'", minus))
    )
    return FunctionSpec(
        name="lift",
        summary="the sphere point S that s_{l,m} maps to the image point q (Section 3.1)",
        doc=(
            "Of the two points of the unit sphere on the line through B = (0, 0, l) and (q_x, q_y, -m), both "
            "with image q, the one below B (S_z < l): for a physical camera (l + m > 0) the one on the image "
            "plane's side of B, i.e. the point the mirror images. Every finite q has a lift."
        ),
        claims=("point_images.lift_on_sphere", "lemma2.3d.equivalence"),
        params=(L_PARAM, M_PARAM),
        checks=LM_CHECKS,
        point=Q_INPUT,
        locals=locals_,
        outputs=(out,),
        facts=reproject,
    )
