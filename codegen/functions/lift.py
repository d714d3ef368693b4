"""The lift of image points to the sphere (Section 3.1): the inverse of s_{l,m} on its image.

Sources from :mod:`proofs` (never retyped): ``lift_pair(l, m)`` of Section 3.1 (the two sphere points with
a given image), and ``spherical_projection_pair(l, m)`` of Lemma 2 for the round trip. The emitted form,
proved equal to its source:

* ``lift``: the sphere point below the projection centre ``(0, 0, l)`` on the line through the image point
  ``(q, -m)``; the root is chosen by the sign of ``l + m`` (of ``k = l + m`` itself: its scaled copy
  ``k/q_scale`` underflows to 0 for ``|q|`` far above ``|k|``) so that no sum cancels, and its height is
  written as ``(l^2 rho^2 - k^2)/(l rho^2 + |k| sqrt(D))``, which cancels only where the height itself is
  ill-conditioned (near the height 0); at ``l = 0`` it is the unit vector ``+-(q, -k)/|(q, k)|``.

``lift`` also has a batch fast form (:func:`lift_fast`): no scaling, one square root and one division per
point, no branch.
"""

from __future__ import annotations

import sympy as sp
from sympy.codegen.cfunctions import hypot

from proofs.kernel import symbols as S
from proofs.kernel.domains import PLANE, SPHERE_L1, SPHERE_LM, domain
from proofs.paper.sec3_lemma2_sphere_equivalence import spherical_projection_pair
from proofs.paper.sec3p1_point_images import lift_pair

from ..devices import PowerOfTwo
from ..spec import Branch, Fact, FastPath, FunctionSpec, Local, Output, PointInput, Proof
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
        fast=lift_fast(plus, minus),
    )


def lift_fast(plus: sp.Matrix, minus: sp.Matrix) -> FastPath:
    """The batch form of the lift: one square root, one division, no branch (a select on the sign of k).

    With ``K = |k|``, ``rho^2 = x^2 + y^2``, ``den = rho^2 + K^2`` and ``D = K^2 + (1 - l^2) rho^2``, both
    roots are ``(+-x T, +-y T, S_z)`` (sign of k) with ``T = (l K + sqrt(D))/den`` and ``S_z = (l^2 rho^2 -
    K^2)/M``, ``M = l rho^2 + K sqrt(D)`` (the careful form's height: it cancels only where the height is
    ill-conditioned); every sum but ``l^2 rho^2 - K^2`` adds terms of one sign. The two quotients share one
    division ``R = 1/(den M)``: ``T = (A M) R`` and ``S_z = N_z (den R)``, where the rounding of ``M`` cancels
    in ``T`` (the same rounded M above and below). No scaling: the guard keeps every intermediate normal.
    """
    x, y = Q_INPUT.code
    k, K, KK, c_l, rho2, den, D, sD, A, M, Nz, R, AM, T, Tn, g_z, Sz = sp.symbols(
        "k K KK c_l rho2 den D sqrt_D A M N_z R AM T T_neg g_z S_z", real=True)
    dom = domain("sphere model", PLANE, SPHERE_LM)
    locals_ = (
        Local(k, l + m),
        Local(K, sp.Abs(k), "|l + m| (parameters only)"),
        Local(KK, K**2),
        Local(c_l, (1 - l) * (1 + l), "1 - l^2 (parameters only)"),
        Local(rho2, x**2 + y**2, "|q|^2"),
        Local(den, rho2 + KK, "rho^2 + k^2"),
        Local(D, KK + c_l * rho2, "the discriminant k^2 + (1 - l^2) rho^2"),
        Local(sD, sp.sqrt(D), "the one square root"),
        Local(A, l * K + sD, "l K + sqrt(D): no cancellation"),
        Local(M, l * rho2 + K * sD, "l rho^2 + K sqrt(D): no cancellation"),
        Local(Nz, l**2 * rho2 - KK, "l^2 rho^2 - k^2 (the height's numerator)"),
        Local(R, 1 / (den * M), "the one division"),
        # named, so that the products are formed in this order: M's rounding cancels in T, and 1/M = den R
        # is formed before it multiplies N_z (N_z den R could underflow, 1/M cannot)
        Local(AM, A * M),
        Local(T, AM * R, "(l K + sqrt(D))/den"),
        # the root's sign as a select of T or -T (no product by +-1: the multipliers are the busiest units)
        Local(Tn, -T, "-T"),
        Local(g_z, den * R, "1/M"),
        Local(Sz, Nz * g_z, "the height S_z"),
    )
    # K = |k|: pinned to k where k > 0, to -k in the next branch (k <= 0)
    out = Output("S", "the lifted point on the unit sphere", (
        Branch(k > 0, (x * T, y * T, Sz),
               (Proof("the '+' root of lift_pair", tuple(plus), dom, at=((K, k),)),),
               note="l + m > 0: the '+' root, t = T"),
        Branch(sp.true, (x * Tn, y * Tn, Sz),
               (Proof("the '-' root of lift_pair", tuple(minus), dom, at=((K, -k),)),),
               note="l + m < 0: the '-' root, t = -T"),
    ), size=3)
    guard = rho2 <= sp.Integer(2) ** 400
    param_guard = ((sp.Abs(l + m) >= sp.Integer(2) ** -100) & (sp.Abs(l + m) <= sp.Integer(2) ** 100)
                   & (sp.Eq(l, 0) | (l >= sp.Integer(2) ** -100)))
    note = (
        "Taken where 2^-100 <= |l + m| <= 2^100, l = 0 or l >= 2^-100, and |q|^2 <= 2^400 (false for a NaN "
        "or an infinite q, or where x^2 + y^2 overflows). No lower bound on |q| is needed: every sum that "
        "rho^2 enters has a term of at least K^2 >= 2^-200 (den, D, M >= K sqrt(D) >= K^2, and N_z's K^2), "
        "so an underflowing x^2, l rho^2 or l^2 rho^2 perturbs it by at most 2^-874 of its value. These "
        "bounds keep every intermediate normal: den and M in [2^-200, 2^401], den M in [2^-400, 2^802], R "
        "in [2^-802, 2^400], A M in [2^-300, 2^602], T = (l K + sqrt(D))/den in [2^-501, 2^101], 1/M = den "
        "R in [2^-401, 2^200]; N_z is 0 or at least 2^-253 in magnitude (a difference of doubles above "
        "2^-201), so S_z is 0 or normal, and only x T below 2^-1022 (a genuinely subnormal coordinate) "
        "underflows. q = 0 needs nothing special: T = (1 + l)/K, S_z = -1."
    )
    return FastPath(locals=locals_, outputs=(out,), guard=guard, param_guard=param_guard, note=note)
