"""The functions of the generated library, specified from the certified derivations of :mod:`proofs`.

Each source expression is taken from :mod:`proofs` (never retyped): ``sphere_parameters(case)`` of
Theorem 1, ``spherical_projection_pair(l, m)`` of Lemma 2 (3D), ``lift_pair(l, m)`` and
``horizon_radius()`` of Section 3.1, ``line_images.conic()`` and ``line_images.foci()`` of Section 3.2 and
``dual(l, m)`` of Lemma 3.
The *emitted* expressions are numerically rewritten forms, each proved equal to its source by
:mod:`codegen.verify` before anything is printed:

* ``sphere_parameters``: ``l = 2 eps/(1 + eps^2)`` for ``eps <= 1`` (exact ``l = 1`` at the parabolic
  limit ``eps = 1``), ``2/(eps + 1/eps)`` for ``eps > 1`` (no overflow of ``eps^2``);
* ``spherical_projection``: ``X`` is scaled by a power of two near ``max |X_i|`` (exact; the projection is
  homogeneous of degree 0), and the denominator ``l r - z``, which cancels where ``z`` is close to ``l r``
  (near the axis when ``l = 1``), is replaced there (``l r/4 < z < 4 l r``) by the conjugate form
  ``(l^2 rho^2 - (1 - l^2) z^2)/(l r + z)``; at ``l = 1`` and ``z > 0`` by ``rho^2/(r + z)``, evaluated as
  ``(x/rho)(r + z)/rho`` with ``rho = hypot(x, y)`` so that nothing underflows. The antipodal image
  (``l r + z``) is treated symmetrically;
* ``projection_jacobian``: the derivatives of the image ``spherical_projection_pair(l, m)[0]`` with respect
  to ``X`` and ``(l, m)`` (sympy ``diff`` of the source), with the same scaling (``J_X`` carries
  ``1/X_scale``: degree -1) and the same three forms of ``E = 1/(l r - z)``; ``r - l z`` as
  ``(rho^2 + (1 - l^2) z^2)/(r + l z)`` where ``l r - z`` is rewritten, ``dq_x/dx`` as
  ``k E^2 (l y^2 - z (r - l z))/r`` (not ``k E (1 - l x^2 E/r)``, which cancels near the horizon), and
  ``z + m r`` as ``(m + 1) r - rho^2/(r + z)`` for ``z > r/2``, ``(m - 1) r + rho^2/(r - z)`` for
  ``z < -r/2``;
* ``lift``: the sphere point below the projection centre ``(0, 0, l)`` on the line through the image point
  ``(q, -m)``; the root is chosen by the sign of ``l + m`` so that no sum cancels, and its height is
  written as ``(l^2 rho^2 - k^2)/(l rho^2 + |k| sqrt(D))`` (``k = l + m``), which cancels only where the
  height itself is ill-conditioned (near the height 0);
* ``line_image_conic``: ``C_n`` at the unit normal ``n/|n|`` (a normal of any nonzero length is
  normalised), each entry a quadratic form in the power-of-two-scaled ``n`` divided by ``|n|^2``;
* ``line_image_foci``: the foci as ``s_{l',m'}(n)`` (Lemma 3), ``(l + m) n_xy/(l' r - n_z)`` and
  ``-(l + m) n_xy/(l' r + n_z)`` (``l' = sqrt(1 - l^2)``, ``r = |n|``), proved equal to
  ``line_images.foci()`` (componentwise, and as a pair with ``same_pair``); near the cone ``n_z = l' r``
  the denominator is ``(l' rho - l n_z)(l' rho + l n_z)/(l' r + n_z)`` (symmetrically for the other);
* ``dual_parameters``: ``l' = sqrt((1 - l)(1 + l))``, ``m' = (l + m) - l'``;
* ``horizon_radius``: ``|l + m|/l`` (``l = 0``, a perspective camera, is rejected: no finite horizon).
"""

from __future__ import annotations

import functools
import random
from typing import Any

import sympy as sp
from sympy.codegen.cfunctions import exp2, hypot, log2

from proofs.kernel import symbols as S
from proofs.kernel.domains import PLANE, SPACE, SPHERE_L1, SPHERE_LM, UNIT_N, Factor, domain
from proofs.paper.sec3_lemma2_sphere_equivalence import spherical_projection_pair
from proofs.paper.sec3_theorem1_projective_equivalence import DOMAIN, sphere_parameters
from proofs.paper.sec3p1_point_images import horizon_radius, lift_pair
from proofs.paper.sec3p2_line_images import (
    D_N,
    ELLIPSE_N,
    HYPERBOLA_N,
    axis_across_squared,
    axis_along_squared,
    center,
    conic,
    foci,
)
from proofs.paper.sec4_lemma3_foci_duality import dual
from proofs.paper.sec5_calibration import EQ4_SUMS, N_CIRCLES, eq4_moment_solution, moments_of
from proofs.paper.sec5_calibration import EX as EQ4_EX
from proofs.paper.sec5_calibration import EY as EQ4_EY
from proofs.paper.sec5_calibration import MEAN as EQ4_MEAN
from proofs.paper.sec_x_unified_model import gamma as U_GAMMA
from proofs.paper.sec_x_unified_model import unified_gamma, unified_xi
from proofs.paper.sec_x_unified_model import xi as U_XI

from .devices import ScaledProduct as SP
from .spec import (
    Branch,
    Check,
    Fact,
    FastPath,
    FunctionSpec,
    Local,
    Output,
    Param,
    PointInput,
    Proof,
    Reduction,
    code_symbol,
)
from .verify import RefusedError

UE = sp.UnevaluatedExpr

# Parameters and point components: ``symbol`` (the proofs' symbol, in the sources) and ``code`` (in the
# emitted expressions).
L_PARAM = Param(S.l, "l", "height of the projection centre (0, 0, l) of the sphere model, 0 <= l <= 1")
M_PARAM = Param(S.m, "m", "the image plane is z = -m (s_{l,m} sign convention); l + m != 0")
EPS_PARAM = Param(S.eps, "eps", "eccentricity of the mirror, eps > 0")
P_PARAM = Param(S.p, "p", "mirror parameter (semi-latus rectum lambda = 2p), p > 0")
F_PARAM = Param(S.f, "f", "focal length, f > 0")
X_INPUT = PointInput("X", (S.x, S.y, S.z), ("x", "y", "z"), "scene points (x, y, z)")
Q_INPUT = PointInput("q", (S.x, S.y), ("q_x", "q_y"), "image points (q_x, q_y)")

l, m, eps, p, f = L_PARAM.code, M_PARAM.code, EPS_PARAM.code, P_PARAM.code, F_PARAM.code
#: The claims that certify s_{l,m} as the projection of every central catadioptric camera.
PROJECTION_CLAIMS = (
    "lemma2.3d.equivalence",
    "theorem1.elliptic.equivalence",
    "theorem1.parabolic.equivalence",
    "theorem1.hyperbolic.equivalence",
    "theorem1.perspective.equivalence",
)

LM_CHECKS = (
    Check(sp.And(l >= 0, l <= 1), "l must lie in [0, 1]"),
    Check(sp.Ne(l + m, 0), "l + m must be nonzero (every point would image to the origin)"),
)


def scale_factor(symbol: sp.Symbol) -> Factor:
    """A proof-domain factor for an arbitrary positive scale (sampled as exact positive rationals)."""

    def sample(rng: random.Random) -> dict[sp.Symbol, sp.Rational]:
        return {symbol: sp.Rational(rng.randint(1, 9), rng.randint(1, 9))}

    return Factor((symbol,), sample, f"{symbol} > 0 arbitrary")


def _sphere_parameters() -> FunctionSpec:
    cases = {c: sphere_parameters(c) for c in ("elliptic", "parabolic", "hyperbolic")}

    def proofs(i: int, near: bool) -> tuple[Proof, ...]:
        name = "lm"[i]
        if near:
            return (
                Proof(f"theorem1.elliptic.{name}", (cases["elliptic"][i],), DOMAIN["elliptic"]),
                Proof(f"theorem1.parabolic.{name}", (cases["parabolic"][i],), DOMAIN["parabolic"],
                      at=((S.eps, 1),)),
            )
        return (Proof(f"theorem1.hyperbolic.{name}", (cases["hyperbolic"][i],), DOMAIN["hyperbolic"]),)

    near_l = 2 * eps / (1 + eps**2)
    far_l = 2 / (eps + 1 / eps)
    near = sp.Le(eps, 1)
    note_near = "eps <= 1 (elliptic; parabolic at eps = 1, where l = 1 exactly): eps^2 cannot overflow"
    note_far = "eps > 1 (hyperbolic): numerator and denominator divided by eps^2, so eps^2 never overflows"
    return FunctionSpec(
        name="sphere_parameters",
        summary="(l, m) of the sphere model s_{l,m} of a conic mirror (Theorem 1)",
        doc=(
            "Mirror |X| = eps z + 2p with focus at the origin, image plane z = 0 (mu = 0). "
            "0 < eps < 1 elliptic, eps = 1 parabolic (the limit: the formula is continuous there and gives "
            "l = 1, m = 2p - 1), eps > 1 hyperbolic. m follows the s_{l,m} sign convention."
        ),
        claims=(
            "theorem1.elliptic.equivalence",
            "theorem1.parabolic.equivalence",
            "theorem1.hyperbolic.equivalence",
        ),
        params=(EPS_PARAM, P_PARAM),
        checks=(Check(eps > 0, "eps (the eccentricity) must be > 0"), Check(p > 0, "p must be > 0")),
        outputs=(
            Output("l", "height of the projection centre", (
                Branch(near, (near_l,), proofs(0, True), note=note_near),
                Branch(sp.true, (far_l,), proofs(0, False), note=note_far),
            )),
            Output("m", "image plane z = -m", (
                Branch(near, (near_l * (2 * p - 1),), proofs(1, True), note=note_near),
                Branch(sp.true, (far_l * (2 * p - 1),), proofs(1, False), note=note_far),
            )),
        ),
    )


def _perspective_parameters() -> FunctionSpec:
    l_src, m_src = sphere_parameters("perspective")
    dom = DOMAIN["perspective"]
    return FunctionSpec(
        name="perspective_parameters",
        summary="(l, m) of the sphere model of a perspective camera (Theorem 1, planar mirror)",
        doc="The limit eps -> oo of Theorem 1: a pinhole camera of focal length f at the origin.",
        claims=("theorem1.perspective.equivalence",),
        params=(F_PARAM,),
        checks=(Check(f > 0, "f (the focal length) must be > 0"),),
        outputs=(
            Output("l", "height of the projection centre (0)", (
                Branch(sp.true, (sp.S.Zero,), (Proof("theorem1.perspective.l", (l_src,), dom),)),
            )),
            Output("m", "image plane z = -m", (
                Branch(sp.true, (f,), (Proof("theorem1.perspective.m", (m_src,), dom),)),
            )),
        ),
    )


def _spherical_projection() -> FunctionSpec:
    Q1, Q2 = spherical_projection_pair(S.l, S.m)
    image = (Q1[0] / Q1[2], Q1[1] / Q1[2])
    antipodal = (Q2[0] / Q2[2], Q2[1] / Q2[2])

    x, y, z = X_INPUT.code
    X_max, u, v, w, rho, r, k, N = sp.symbols("X_max u v w rho r_X k N", real=True)
    X_scale = sp.Symbol("X_scale", positive=True)
    scaled = scale_factor(X_scale)
    d_gen = domain("X / X_scale, sphere model", SPACE, SPHERE_LM, scaled)
    d_l1 = domain("X / X_scale, parabolic sphere model", SPACE, SPHERE_L1, scaled)
    locals_ = (
        Local(X_max, sp.Max(sp.Abs(x), sp.Abs(y), sp.Abs(z)), "max |X_i|"),
        Local(X_scale, exp2(sp.floor(log2(X_max))), "a power of two near max |X_i| (exact scaling)", True),
        Local(u, x / X_scale, "X / X_scale: max |component| in [1, 2)"),
        Local(v, y / X_scale),
        Local(w, z / X_scale),
        Local(rho, hypot(u, v), "distance to the axis"),
        Local(r, hypot(rho, w), "|X| (scaled)"),
        Local(k, l + m),
        Local(N, l**2 * rho**2 + (l - 1) * (l + 1) * w**2, "l^2 r^2 - z^2 = (l r - z)(l r + z) without r"),
    )
    axis = sp.Eq(l, 1)
    # l r -/+ z cancels only where |z| is within a factor 4 of l r; elsewhere the direct form loses < 1 bit
    # and, unlike the conjugate form, cannot underflow (l = 0, or tiny l r and z).
    near_q = (4 * w > l * r) & (w < 4 * l * r)
    near_a = (-4 * w > l * r) & (-w < 4 * l * r)

    def proofs(src: tuple[sp.Expr, ...], what: str, parabolic: bool) -> tuple[Proof, ...]:
        if parabolic:
            return (Proof(what, src, d_l1, at=((S.l, 1),)),)
        return (Proof(what, src, d_gen),)

    src_q, src_a = "the image (X/W, Y/W) of s_{l,m}", "the antipodal image of s_{l,m}"
    q_out = Output("q", "the image the mirror forms", (
        Branch(axis & (w > 0),
               (SP(x, k * (r + w) / rho, X_scale, rho), SP(y, k * (r + w) / rho, X_scale, rho)),
               proofs(image, src_q, True), nonzero=(rho,),
               note="l = 1, z > 0: r - z = rho^2/(r + z), rho by hypot (no cancellation near the axis)"),
        Branch(near_q, (SP(x, k * (l * r + w) / N, X_scale), SP(y, k * (l * r + w) / N, X_scale)),
               proofs(image, src_q, False),
               nonzero=(N,), note="l r/4 < z < 4 l r: l r - z = (l^2 r^2 - z^2)/(l r + z), no cancellation"),
        Branch(sp.true, (SP(x, k / (l * r - w), X_scale), SP(y, k / (l * r - w), X_scale)),
               proofs(image, src_q, False),
               nonzero=(l * r - w,), note="elsewhere (|z| <= l r/4 or >= 4 l r) l r - z loses < 1 bit"),
    ), size=2)
    a_out = Output("q_antipodal", "the antipodal image (r -> -r)", (
        Branch(axis & (w < 0),
               (SP(x, -k * (r - w) / rho, X_scale, rho), SP(y, -k * (r - w) / rho, X_scale, rho)),
               proofs(antipodal, src_a, True), nonzero=(rho,), note="l = 1, z < 0: r + z = rho^2/(r - z)"),
        Branch(near_a, (SP(x, -k * (l * r - w) / N, X_scale), SP(y, -k * (l * r - w) / N, X_scale)),
               proofs(antipodal, src_a, False),
               nonzero=(N,), note="l r/4 < -z < 4 l r: l r + z = (l^2 r^2 - z^2)/(l r - z)"),
        Branch(sp.true, (SP(x, -k / (l * r + w), X_scale), SP(y, -k / (l * r + w), X_scale)),
               proofs(antipodal, src_a, False),
               nonzero=(l * r + w,), note="elsewhere l r + z loses less than 1 bit"),
    ), size=2, mask="valid_antipodal")
    return FunctionSpec(
        fast=_spherical_projection_fast(image, antipodal),
        returned_masks=("valid",),
        name="spherical_projection",
        summary="s_{l,m}(X): the image q and the antipodal image of scene points X (Lemma 2, Theorem 1)",
        doc=(
            "Central projection of X = (x, y, z) to the unit sphere, then from (0, 0, l) to the plane "
            "z = -m: q = (l + m) (x, y)/(l r - z) with r = |X|; the antipodal image has r -> -r. A point "
            "has no finite image where l r - z = 0 (antipodal: l r + z = 0), where X = 0, or where the "
            "result overflows."
        ),
        claims=PROJECTION_CLAIMS,
        params=(L_PARAM, M_PARAM),
        checks=LM_CHECKS,
        point=X_INPUT,
        locals=locals_,
        point_nonzero=((X_max, "X != 0"),),
        outputs=(q_out, a_out),
    )


def _spherical_projection_fast(image: tuple[sp.Expr, ...], antipodal: tuple[sp.Expr, ...]) -> FastPath:
    """The batch form of s_{l,m}: one square root, one division, no branch (selects only).

    With ``P = l r + |z|`` and ``N = l^2 rho^2 - (1 - l^2) z^2 = (l r - |z|)(l r + |z|)``, the two
    denominators ``l r -/+ z`` are ``P`` and ``N/P`` (which one depends on the sign of z), so with the single
    quotient ``G = k/(P N)``: ``k/P = N G`` and ``k P/N = P^2 G``. ``N`` cancels only near the cone
    ``l r = |z|`` where the image itself is ill-conditioned (and in ``N G`` the rounding of N cancels).
    """
    x, y, z = X_INPUT.code
    rho2, zz, r2, r, a, P, N, k, G = sp.symbols("rho2 zz r2 r a P N k G", real=True)
    good, bad, c_l = sp.symbols("g_P g_N c_l", real=True)
    dom = domain("sphere model", SPACE, SPHERE_LM)
    locals_ = (
        Local(rho2, x**2 + y**2, "x^2 + y^2"),
        Local(zz, z**2),
        Local(r2, rho2 + zz, "|X|^2"),
        Local(r, sp.sqrt(r2), "|X|"),
        Local(a, sp.Abs(z), "|z|"),
        Local(P, l * r + a, "l r + |z|: no cancellation"),
        Local(c_l, (l - 1) * (l + 1), "l^2 - 1 (parameters only: once per call)"),
        Local(N, l**2 * rho2 + c_l * zz, "(l r - |z|)(l r + |z|) without r"),
        Local(k, l + m),
        Local(G, k / (P * N), "the one division"),
        # named, so that the products are formed in this order: each factor and result is normal
        Local(good, N * G, "k/P"),
        Local(bad, P**2 * G, "k P/N"),
    )
    pos = z > 0
    src_q, src_a = "the image (X/W, Y/W) of s_{l,m}", "the antipodal image of s_{l,m}"
    q_out = Output("q", "the image the mirror forms", (
        Branch(pos, (x * bad, y * bad), (Proof(src_q, image, dom, at=((a, z),)),),
               note="z > 0: l r - z = N/P"),
        Branch(sp.true, (x * good, y * good), (Proof(src_q, image, dom, at=((a, -z),)),),
               note="z <= 0: l r - z = P"),
    ), size=2)
    a_out = Output("q_antipodal", "the antipodal image (r -> -r)", (
        Branch(pos, (-x * good, -y * good), (Proof(src_a, antipodal, dom, at=((a, z),)),),
               note="z > 0: l r + z = P"),
        Branch(sp.true, (-x * bad, -y * bad), (Proof(src_a, antipodal, dom, at=((a, -z),)),),
               note="z <= 0: l r + z = N/P"),
    ), size=2, mask="valid_antipodal")
    lo, hi = sp.Integer(2) ** -400, sp.Integer(2) ** 400
    # (P >= 2^-300 follows: l r >= 2^-300 for l >= 2^-100, and for l = 0, P = |z| with z^2 = |N| >= 2^-400)
    guard = (rho2 >= lo) & (r2 <= hi) & (sp.Abs(N) >= lo)
    param_guard = ((sp.Abs(l + m) >= sp.Integer(2) ** -100) & (sp.Abs(l + m) <= sp.Integer(2) ** 100)
                   & (sp.Eq(l, 0) | (l >= sp.Integer(2) ** -100)))
    note = (
        "Taken where 2^-100 <= |l + m| <= 2^100, l = 0 or l >= 2^-100, and 2^-400 <= rho^2, |X|^2 <= "
        "2^400, |N| >= 2^-400 (then X != 0 and neither denominator P nor N/P vanishes; P >= 2^-300 "
        "follows: l r >= 2^-300 if l >= 2^-100, and P = |z| >= 2^-200 if l = 0, where |N| = z^2). These "
        "bounds keep every intermediate normal: r in [2^-200, 2^200], P in [2^-300, 2^201], |N| in "
        "[2^-400, 2^401], P N in [2^-700, 2^602], |G| in [2^-702, 2^800]; N G = k/P and P^2 G = k P/N lie"
        " in [2^-801, 2^701], so nothing overflows and only a result below 2^-1022 (a genuinely subnormal"
        " image coordinate) underflows; squares that underflow (x^2 < 2^-1022) perturb rho^2 or N by at "
        "most 2^-622 of their value. Elsewhere the careful form (scaled, hypot) is used."
    )
    return FastPath(locals=locals_, outputs=(q_out, a_out), guard=guard, param_guard=param_guard, note=note)


def _projection_jacobian() -> FunctionSpec:
    Q1, _ = spherical_projection_pair(S.l, S.m)
    image = (Q1[0] / Q1[2], Q1[1] / Q1[2])
    point, params = (S.x, S.y, S.z), (S.l, S.m)
    src_X = tuple(sp.diff(q, s) for q in image for s in point)
    src_lm = tuple(sp.diff(q, s) for q in image for s in params)

    x, y, z = X_INPUT.code
    X_max, u, v, w, rho, r, k, lp2, N = sp.symbols("X_max u v w rho r_X k lp2 N", real=True)
    X_scale = sp.Symbol("X_scale", positive=True)
    scaled = scale_factor(X_scale)
    d_gen = domain("X / X_scale, sphere model", SPACE, SPHERE_LM, scaled)
    d_l1 = domain("X / X_scale, parabolic sphere model", SPACE, SPHERE_L1, scaled)
    locals_ = (
        Local(X_max, sp.Max(sp.Abs(x), sp.Abs(y), sp.Abs(z)), "max |X_i|"),
        Local(X_scale, exp2(sp.floor(log2(X_max))), "a power of two near max |X_i| (exact scaling: J_X is "
              "homogeneous of degree -1 in X, J_lm of degree 0)", True),
        Local(u, x / X_scale, "X / X_scale: max |component| in [1, 2)"),
        Local(v, y / X_scale),
        Local(w, z / X_scale),
        Local(rho, hypot(u, v), "distance to the axis"),
        Local(r, hypot(rho, w), "|X| (scaled)"),
        Local(k, l + m),
        Local(lp2, (1 - l) * (1 + l), "1 - l^2 without cancellation"),
        Local(N, l**2 * rho**2 - lp2 * w**2, "l^2 r^2 - z^2 = (l r - z)(l r + z) without r"),
    )
    axis = sp.Eq(l, 1)
    near_q = (4 * w > l * r) & (w < 4 * l * r)

    def entries(E: sp.Expr, s: sp.Expr) -> tuple[sp.Expr, ...]:
        """J_X from E = 1/(l r - z) and s = r - l z (of the scaled X).

        dq_x/dx = k E (1 - l x^2 E/r) would cancel (near the horizon at l ~ 1) where the derivative does
        not vanish; with r (l r - z) - l x^2 = l y^2 - z (r - l z) it is k E^2 (l y^2 - z s)/r, which
        cancels only near its own zero (z s ~ l y^2). Likewise d q/dz = k (x, y) E^2 s/r.
        """
        c = k * E * E / r / X_scale
        # x/X_scale, y/X_scale through ScaledProduct: a component far below the largest keeps its digits
        uv = SP(x, SP(y, -c * l, X_scale), X_scale)
        jx = (c * (l * v**2 - w * s), uv, SP(x, c * s, X_scale),
              uv, c * (l * u**2 - w * s), SP(y, c * s, X_scale))
        return jx

    def jlm(E: sp.Expr, zmr: sp.Expr) -> tuple[sp.Expr, ...]:
        """J_lm from E and zmr = z + m r: dq/dl = u E - k u r E^2 = -u (z + m r) E^2, dq/dm = u E."""
        return tuple(e for xi in (x, y) for e in (SP(xi, -E * zmr * E, X_scale), SP(xi, E, X_scale)))

    # l r - z and r - l z both cancel near the axis when l is close to 1 (z > 0):
    # r - l z = (rho^2 + (1 - l^2) z^2)/(r + l z) (at l = 1: rho^2/(r + z))
    s_pos = (rho**2 + lp2 * w**2) / (r + l * w)
    jx_axis = entries(UE(UE((r + w) / rho) / rho), UE(rho / (r + w)) * rho)
    jx_near = entries((l * r + w) / N, s_pos)
    jx_far = entries(1 / (l * r - w), r - l * w)

    def proofs(src: tuple[sp.Expr, ...], what: str, parabolic: bool) -> tuple[Proof, ...]:
        if parabolic:
            return (Proof(what, src, d_l1, at=((S.l, 1),)),)
        return (Proof(what, src, d_gen),)

    what_X = "d/dX of the image (X/W, Y/W) of s_{l,m}"
    what_lm = "d/d(l, m) of the image (X/W, Y/W) of s_{l,m}"
    n_axis = ("l = 1, z > 0: r - z = rho^2/(r + z), rho by hypot; dq_x/dx = k E^2 (l y^2 - z (r - l z))/r "
              "(E = 1/(l r - z)) for all branches: it cancels only near its zero")
    n_near = ("l r/4 < z < 4 l r: l r - z = (l^2 r^2 - z^2)/(l r + z), r - l z = "
              "(rho^2 + (1 - l^2) z^2)/(r + l z): no cancellation")
    n_far = "elsewhere (|z| <= l r/4 or >= 4 l r) l r - z and r - l z lose < 1 bit"
    jx_out = Output("J_X", "dq/dX (row-major 2x3: J_X[3*i + j] = d q_i/d X_j in C)", (
        Branch(axis & (w > 0), jx_axis, proofs(src_X, what_X, True), nonzero=(rho,), note=n_axis),
        Branch(near_q, jx_near, proofs(src_X, what_X, False), nonzero=(N,), note=n_near),
        Branch(sp.true, jx_far, proofs(src_X, what_X, False), nonzero=(l * r - w,), note=n_far),
    ), size=6, shape=(2, 3))
    # z + m r cancels near the axis when m is close to -1 (z > 0) or to 1 (z < 0), where it does not vanish
    # in relative terms: there z + m r = (m + 1) r - rho^2/(r + z), resp. (m - 1) r + rho^2/(r - z)
    E_axis, E_near, E_far = UE(UE((r + w) / rho) / rho), (l * r + w) / N, 1 / (l * r - w)
    zmr_up = (m + 1) * r - UE(rho / (r + w)) * rho
    zmr_down = (m - 1) * r + UE(rho / (r - w)) * rho
    up, down = 2 * w > r, 2 * w < -r
    pl, pf = proofs(src_lm, what_lm, True), proofs(src_lm, what_lm, False)
    n_up = "z > r/2: z + m r = (m + 1) r - rho^2/(r + z) (no cancellation at m = -1 near the axis)"
    jlm_doc = "dq/d(l, m) (row-major 2x2: J_lm[2*i + 0] = d q_i/dl, J_lm[2*i + 1] = d q_i/dm)"
    jlm_out = Output("J_lm", jlm_doc, (
        Branch(axis & (w > 0) & up, jlm(E_axis, zmr_up), pl, nonzero=(rho,), note=n_up),
        Branch(axis & (w > 0), jlm(E_axis, w + m * r), pl, nonzero=(rho,)),
        Branch(near_q & up, jlm(E_near, zmr_up), pf, nonzero=(N,)),
        Branch(near_q, jlm(E_near, w + m * r), pf, nonzero=(N,)),
        Branch(up, jlm(E_far, zmr_up), pf, nonzero=(l * r - w,)),
        Branch(down, jlm(E_far, zmr_down), pf, nonzero=(l * r - w,),
               note="z < -r/2: z + m r = (m - 1) r + rho^2/(r - z) (no cancellation at m = 1 near the axis)"),
        Branch(sp.true, jlm(E_far, w + m * r), pf, nonzero=(l * r - w,),
               note="elsewhere z + m r cancels only near its zero"),
    ), size=4, shape=(2, 2))
    return FunctionSpec(
        name="projection_jacobian",
        summary="the Jacobian of the image q of s_{l,m} with respect to the scene point X and to (l, m)",
        doc=(
            "q = (l + m) (x, y)/(l r - z), r = |X| (spherical_projection); J_X = dq/dX (2x3), "
            "J_lm = dq/d(l, m) (2x2), derived by differentiating proofs.lemma2_sphere_equivalence."
            "spherical_projection_pair(l, m)[0]. A point without a finite image (l r - z = 0, X = 0) or "
            "whose Jacobian overflows is invalid (NaN, flag 0)."
        ),
        claims=PROJECTION_CLAIMS,
        params=(L_PARAM, M_PARAM),
        checks=LM_CHECKS,
        point=X_INPUT,
        locals=locals_,
        point_nonzero=((X_max, "X != 0"),),
        outputs=(jx_out, jlm_out),
    )


def lift_roots() -> tuple[sp.Matrix, sp.Matrix]:
    """The two points of ``proofs.point_images.lift_pair(l, m)`` as ``('+' root, '-' root)``.

    On the line ``B + t (q - B)`` from ``B = (0, 0, l)`` through ``(x, y, -m)``, the '+' root has the larger
    ``t`` (``t k > 0`` when ``k = l + m > 0``); identified at a sample point, not by sympy's root order.
    """
    roots = lift_pair(S.l, S.m)
    probe = {S.l: sp.Rational(1, 2), S.m: 1, S.x: 1, S.y: 0}
    plus, minus = sorted(roots, key=lambda P: -P[0].subs(probe))
    return plus, minus


def _lift() -> FunctionSpec:
    plus, minus = lift_roots()

    x, y = Q_INPUT.code
    k, q_max, a, b, c, rho, sD = sp.symbols("k q_max a b c rho sqrt_D", real=True)
    q_scale = sp.Symbol("q_scale", positive=True)
    locals_ = (
        Local(k, l + m),
        Local(q_max, sp.Max(sp.Abs(x), sp.Abs(y), sp.Abs(k)), "max(|q_x|, |q_y|, |l + m|)"),
        Local(q_scale, exp2(sp.floor(log2(q_max))), "a power of two (S is homogeneous of degree 0 in (q, k))",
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
    out = Output("S", "the lifted point on the unit sphere", (
        Branch(c > 0, S_plus, (Proof("the '+' root of lift_pair", tuple(plus), dom),),
               positive=(den, l * rho**2 + c * sD),
               note="l + m > 0: t = (l k + sqrt(D))/(rho^2 + k^2) > 0, a sum of nonnegative terms"),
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


# -- line images (Section 3.2), their foci (Lemma 3), the dual parameters (Theorem 2), the horizon ----------

N_INPUT = PointInput(
    "n", (S.nx, S.ny, S.nz), ("n_x", "n_y", "n_z"),
    "normals (n_x, n_y, n_z) of planes through the viewpoint; any nonzero length (normalised)",
)


def _normal_locals() -> tuple[tuple[Local, ...], sp.Symbol, tuple[sp.Symbol, ...]]:
    """n scaled by a power of two near max |n_i| (exact), its length r and the unit normal (a, b, c)."""
    nx_, ny_, nz_ = N_INPUT.code
    n_max, u, v, w, rho, r, a, b, c = sp.symbols("n_max u v w rho r_n a b c", real=True)
    n_scale = sp.Symbol("n_scale", positive=True)
    locals_ = (
        Local(n_max, sp.Max(sp.Abs(nx_), sp.Abs(ny_), sp.Abs(nz_)), "max |n_i|"),
        Local(n_scale, exp2(sp.floor(log2(n_max))), "a power of two near max |n_i| (exact scaling)", True),
        Local(u, nx_ / n_scale, "n / n_scale: max |component| in [1, 2)"),
        Local(v, ny_ / n_scale),
        Local(w, nz_ / n_scale),
        Local(rho, hypot(u, v), "distance to the axis"),
        Local(r, hypot(rho, w), "|n| (scaled)"),
        Local(a, u / r, "the unit normal n/|n|"),
        Local(b, v / r),
        Local(c, w / r),
    )
    return locals_, n_max, (u, v, w, rho, r, a, b, c, n_scale)


def _line_function(n_max: sp.Symbol, **fields: Any) -> FunctionSpec:
    """A function of a plane normal n (l, m checked as for the projection): n is normalised, so a zero or
    non-finite normal is an error in numpy, and the masks not asked for are returned on request only."""
    return FunctionSpec(params=(L_PARAM, M_PARAM), checks=LM_CHECKS, point=N_INPUT,
                        point_nonzero=((n_max, "n != 0"),), strict_point=True, returned_masks=(), **fields)


def _line_image_conic() -> FunctionSpec:
    src = conic()
    locals_, n_max, (u, v, w, _, _, _, _, _, n_scale) = _normal_locals()
    k, l2, lp2, s2 = sp.symbols("k l2 lp2 s_n", real=True)
    locals_ = tuple(loc for loc in locals_ if loc.symbol.name not in ("a", "b", "c", "rho", "r_n"))
    locals_ += (
        Local(k, l + m),
        Local(l2, l * l, "l^2"),
        Local(lp2, (1 - l) * (1 + l), "1 - l^2 without cancellation"),
        Local(s2, u**2 + v**2 + w**2, "|n|^2 (scaled): C_n is homogeneous of degree 2 in n"),
    )
    exprs = tuple(e / s2 for e in (
        l2 * w**2 - lp2 * u**2, -lp2 * u * v, k * u * w,
        -lp2 * u * v, l2 * w**2 - lp2 * v**2, k * v * w,
        k * u * w, k * v * w, -(k * w) ** 2,
    ))
    dom = domain("n / n_scale, unit normal, sphere model", UNIT_N, SPHERE_LM, scale_factor(n_scale))
    out = Output("C", "the line-image conic C_n (row-major 3x3: C[3*i + j] in C)", (
        Branch(sp.true, exprs, (Proof("proofs.line_images.conic() at n/|n|", tuple(src), dom),),
               note="C_n at the unit normal n/|n|: n scaled by a power of two (exact), each entry a "
                    "quadratic form in n divided by |n|^2 (no square root); 1 - l^2 as (1 - l)(1 + l), "
                    "l^2 n_x^2 + l^2 n_z^2 - n_x^2 as l^2 n_z^2 - (1 - l^2) n_x^2"),
    ), size=9, shape=(3, 3))
    return _line_function(
        n_max,
        name="line_image_conic",
        summary="the conic C_n, the image of the great circle with normal n (the line image, Section 3.2)",
        doc=(
            "Image points (u, v) of the sphere points orthogonal to n satisfy (u, v, 1) C_n (u, v, 1)^T = 0. "
            "C_n is returned exactly as derived (proofs.line_images.conic(), not rescaled) for the unit "
            "normal n/|n|: a normal of any nonzero finite length is normalised (not rejected). A zero or "
            "non-finite normal raises ValueError in numpy; in C its status is CAT_NO_FINITE_IMAGE (zero) or "
            "CAT_NONFINITE_INPUT (NaN, inf), its batch flag 0."
        ),
        claims=("line_image.two_routes", "line_image.points_project"),
        locals=locals_,
        outputs=(out,),
    )


def _line_image_axes() -> FunctionSpec:
    cen = center()
    along, across = axis_along_squared(), axis_across_squared()
    locals_, n_max, (u, v, w, rho, r, _, _, _, n_scale) = _normal_locals()
    locals_ = tuple(loc for loc in locals_ if loc.symbol.name not in ("a", "b", "c"))
    k, l2, lp2, D, E = sp.symbols("k l2 lp2 D E", real=True)
    locals_ += (
        Local(k, l + m),
        Local(l2, l * l, "l^2"),
        Local(lp2, (1 - l) * (1 + l), "1 - l^2 without cancellation"),
        Local(D, l2 * w**2 - lp2 * rho**2, "l^2 |n|^2 - n_x^2 - n_y^2 (scaled): > 0 ellipse, < 0 hyperbola"),
        Local(E, l2 * w - lp2 * rho**2 / w, "D/n_z (scaled): for tiny n_z, where D underflows at l ~ 1"),
    )
    scale = scale_factor(n_scale)
    d_all = domain("n / n_scale, unit normal, sphere model", UNIT_N, SPHERE_LM, scale)
    d_ell = domain("n / n_scale, elliptic line image", ELLIPSE_N, scale)
    d_hyp = domain("n / n_scale, hyperbolic line image", HYPERBOLA_N, scale)
    a_src, b_src = sp.sqrt(sp.Abs(along)), sp.sqrt(sp.Abs(across))
    what = "sqrt(|proofs.line_images.axis_along_squared()|), sqrt(|axis_across_squared()|)"
    src_c = "proofs.line_images.center()"
    perspective = sp.Eq(l, 0)
    big_w = (sp.Abs(w) >= sp.Integer(2) ** -500) | sp.Eq(w, 0)
    tiny = "0 < |n_z| < 2^-500 |n|: D = n_z E, so n_z/D = 1/E and |D| = |n_z| |E| (D would underflow)"
    at0 = ((S.l, 0),)
    persp = "l = 0: D = -rho^2, never formed (it underflows for a normal near the axis)"
    nx_, ny_, _ = N_INPUT.code
    centre_out = Output("centre", "the centre of C_n", (
        Branch(perspective, (SP(nx_, w * k / rho, n_scale, rho), SP(ny_, w * k / rho, n_scale, rho)),
               (Proof(src_c, (cen[0], cen[1]), d_all, at=at0),), nonzero=(rho,), note=persp),
        Branch(big_w, (SP(nx_, -w * k / D, n_scale), SP(ny_, -w * k / D, n_scale)),
               (Proof(src_c, (cen[0], cen[1]), d_all),), nonzero=(D,), note="the direct form"),
        Branch(sp.true, (SP(nx_, -k / E, n_scale), SP(ny_, -k / E, n_scale)),
               (Proof(src_c, (cen[0], cen[1]), d_all),), nonzero=(E,), note=tiny),
    ), size=2)
    axes_doc = ("(a, b): a along the line through the image centre (the major axis of an ellipse: claim "
                "line_image.a_is_major), b across it (a hyperbola's conjugate semi-axis)")
    both = (Proof(what, (a_src, b_src), d_ell), Proof(what, (a_src, b_src), d_hyp))
    axes_out = Output("semi_axes", axes_doc, (
        Branch(perspective, (sp.S.Zero, sp.Abs(k) * UE(r / rho)),
               (Proof(what, (a_src, b_src), d_hyp, at=at0),), nonzero=(rho,), note=persp),
        Branch(big_w, (l * sp.Abs(w) * sp.Abs(k) * r / sp.Abs(D), sp.Abs(k) * r / sp.sqrt(sp.Abs(D))), both,
               nonzero=(D,), note="an ellipse (D > 0) or a hyperbola (D < 0); D = 0, a parabola: invalid"),
        Branch(sp.true, (l * sp.Abs(k) * r / sp.Abs(E),
                         sp.Abs(k) * r / (sp.sqrt(sp.Abs(w)) * sp.sqrt(sp.Abs(E)))),
               both, nonzero=(E,), note=tiny),
    ), size=2)
    return _line_function(
        n_max,
        name="line_image_axes",
        summary="centre and semi-axes of the line-image conic C_n (Section 3.2, Eq. (3), Appendix 1)",
        doc=(
            "For the unit normal n/|n| (a normal of any nonzero finite length is normalised; zero or "
            "non-finite raises in numpy): the centre of C_n on the line through the image centre, and the "
            "semi-axes a (along that line) and b (across it). A parabola (l^2 |n|^2 = n_x^2 + n_y^2, D = 0) "
            "has neither: it is reported invalid. Degenerate images give a = 0: l = 0 (a perspective camera: "
            "the image of a line is a line) and n_z = 0 with l < 1 (a double line through the image centre; "
            "at l = 1 this is a parabola, invalid)."
        ),
        claims=("line_image.two_routes", "line_image.a_is_major", "line_image.foci_collinear_with_centre"),
        locals=locals_,
        outputs=(centre_out, axes_out),
    )


def _line_image_foci() -> FunctionSpec:
    f1, f2 = foci()
    src1, src2 = (f1[0] / f1[2], f1[1] / f1[2]), (f2[0] / f2[2], f2[1] / f2[2])
    locals_, n_max, (u, v, w, rho, r, _, _, _, n_scale) = _normal_locals()
    k, lp2, lp, dm, dp = sp.symbols("k lp2 l_dual d_minus d_plus", real=True)
    locals_ = tuple(loc for loc in locals_ if loc.symbol.name not in ("a", "b", "c"))
    locals_ += (
        Local(k, l + m, "l + m = l' + m'"),
        Local(lp2, (1 - l) * (1 + l), "l'^2 = 1 - l^2 without cancellation"),
        Local(lp, sp.sqrt(lp2), "l' = sqrt(1 - l^2)"),
        Local(dm, lp * rho - l * w, "l'^2 r^2 - n_z^2 = (l' rho - l n_z)(l' rho + l n_z) (l^2 + l'^2 = 1)"),
        Local(dp, lp * rho + l * w),
    )
    dom = domain("n / n_scale, unit normal, sphere model", UNIT_N, SPHERE_LM, scale_factor(n_scale))
    near_1 = (4 * w > lp * r) & (w < 4 * lp * r)
    near_2 = (-4 * w > lp * r) & (-w < 4 * lp * r)
    nx_, ny_, _ = N_INPUT.code
    # ScaledProduct: n_x/n_scale can be subnormal while the focus coordinate is not
    first = (SP(nx_, k / (lp * r - w), n_scale), SP(ny_, k / (lp * r - w), n_scale))
    second = (SP(nx_, -k / (lp * r + w), n_scale), SP(ny_, -k / (lp * r + w), n_scale))
    first_c = (SP(nx_, k * (lp * r + w) / dp, n_scale, dm), SP(ny_, k * (lp * r + w) / dp, n_scale, dm))
    second_c = (SP(nx_, -k * (lp * r - w) / dm, n_scale, dp), SP(ny_, -k * (lp * r - w) / dm, n_scale, dp))
    proofs = (Proof("the foci of proofs.line_images.foci() at n/|n|", (*src1, *src2), dom),)
    out = Output("F", "the two foci (F[0] = (l + m) n_xy/(l' - n_z), F[1] = -(l + m) n_xy/(l' + n_z), "
                 "n unit; row-major 2x2: focus i at F[2*i + 0..1])", (
        Branch(near_1, (*first_c, *second), proofs, nonzero=(dm, dp, lp * r + w),
               note="l' r/4 < n_z < 4 l' r: l' r - n_z = (l' rho - l n_z)(l' rho + l n_z)/(l' r + n_z), "
                    "which cancels only where the focus is ill-conditioned (near infinity); "
                    "n_xy/(l' rho - l n_z) first, so that nothing underflows near the axis "
                    "(at l = 0: (n_xy/rho)(r + n_z)/rho)"),
        Branch(near_2, (*first, *second_c), proofs, nonzero=(lp * r - w, dm, dp),
               note="l' r/4 < -n_z < 4 l' r: l' r + n_z = (l' rho + l n_z)(l' rho - l n_z)/(l' r - n_z)"),
        Branch(sp.true, (*first, *second), proofs, nonzero=(lp * r - w, lp * r + w),
               note="elsewhere l' r -/+ n_z loses less than 1 bit"),
    ), size=4, shape=(2, 2))
    lp_s = sp.sqrt(1 - S.l**2)
    n_xy = (S.nx, S.ny)
    simple = (sp.Matrix([*((S.l + S.m) * c for c in n_xy), lp_s - S.nz]),
              sp.Matrix([*((S.l + S.m) * c for c in n_xy), -lp_s - S.nz]))
    facts = (
        Fact("the foci pair of proofs.line_images.foci() = ((l + m) n_xy, l' -/+ n_z), l' = sqrt(1 - l^2)",
             "same_pair", foci(), simple, D_N),
    )
    return _line_function(
        n_max,
        name="line_image_foci",
        summary="the two foci of the line image C_n (Section 3.2; Lemma 3: s_{l',m'}(n), the dual "
                "projection)",
        doc=(
            "The foci of C_n are the image and the antipodal image of n under the dual projection s_{l',m'}, "
            "l' = sqrt(1 - l^2), m' = l + m - l' (Lemma 3). n of any nonzero finite length (normalised: "
            "only its direction matters); a zero or non-finite normal raises ValueError in numpy, and in C "
            "has status CAT_NO_FINITE_IMAGE (zero) or CAT_NONFINITE_INPUT, batch flag 0. A focus at infinity "
            "(l' |n| = +-n_z: a parabolic line image) makes the point "
            "invalid (both foci NaN). At l = 0 (a double line) the foci are the limit of the formula."
        ),
        claims=("line_image.foci_collinear_with_centre", "lemma3.foci_are_dual_projection"),
        locals=locals_,
        outputs=(out,),
        facts=facts,
    )


def _dual_parameters() -> FunctionSpec:
    ld_src, md_src = dual(S.l, S.m)
    lp = sp.sqrt((1 - l) * (1 + l))
    dom = domain("sphere model", SPHERE_LM)
    return FunctionSpec(
        name="dual_parameters",
        summary="(l', m') of the dual sphere model: l + m = l' + m', l^2 + l'^2 = 1, l' >= 0 (Lemma 3)",
        doc="The foci of line images under s_{l,m} are images under s_{l',m'}; the duality is an involution.",
        claims=("lemma3.foci_are_dual_projection", "theorem2.involution"),
        params=(L_PARAM, M_PARAM),
        checks=LM_CHECKS,
        outputs=(
            Output("l_dual", "l' = sqrt(1 - l^2)", (
                Branch(sp.true, (lp,), (Proof("lemma3 l'", (ld_src,), dom),),
                       note="1 - l^2 as (1 - l)(1 + l)"),
            )),
            Output("m_dual", "m' = l + m - l'", (
                Branch(sp.true, ((l + m) - lp,), (Proof("lemma3 m'", (md_src,), dom),)),
            )),
        ),
    )


def _omnidir_parameters() -> FunctionSpec:
    dom = domain("sphere model", SPHERE_LM)
    return FunctionSpec(
        name="omnidir_parameters",
        summary="(xi, gamma) of OpenCV's unified camera model (cv2.omnidir) for s_{l,m}",
        doc=(
            "Solved (proofs.unified_model), not from the paper: cv2.omnidir images X_cv = (x, -y, -z) (the "
            "frame rotated by pi about x) at (gamma x_s/(z_s + xi), gamma y_s/(z_s + xi)) = (q_x, -q_y); "
            "in pixels its camera matrix K = [[gamma s_u, 0, c_u], [0, gamma s_v, c_v], [0, 0, 1]] for "
            "s_u, s_v pixels per unit of the image plane. A negative gamma (l + m < 0) is valid "
            "s_{l,m} but OpenCV's calibration assumes gamma > 0."
        ),
        claims=("unified.equivalence",),
        params=(L_PARAM, M_PARAM),
        checks=LM_CHECKS,
        outputs=(
            Output("xi", "OpenCV's xi (the projection centre (0, 0, -xi) in its frame)", (
                Branch(sp.true, (l,), (Proof("proofs.unified_model.unified_xi()", (unified_xi(),), dom),)),
            )),
            Output("gamma", "OpenCV's generalised focal length (before pixel scaling)", (
                Branch(sp.true, (l + m,),
                       (Proof("proofs.unified_model.unified_gamma()", (unified_gamma(),), dom),)),
            )),
        ),
    )


def _sphere_from_omnidir() -> FunctionSpec:
    xi_c, gamma_c = code_symbol("xi"), code_symbol("gamma")
    sol = sp.solve([sp.Eq(unified_xi(), U_XI), sp.Eq(unified_gamma(), U_GAMMA)], [S.l, S.m], dict=True)
    if len(sol) != 1:
        raise RefusedError(f"sphere_from_omnidir: expected one (l, m) for (xi, gamma), got {sol}")
    dom = domain("unified model", Factor((U_XI, U_GAMMA), lambda rng: {
        U_XI: sp.Rational(rng.randint(1, 99), 100), U_GAMMA: sp.Rational(rng.randint(-99, 99) or 1, 10)},
        "0 < xi < 1, gamma real"))
    return FunctionSpec(
        name="sphere_from_omnidir",
        summary="(l, m) of the sphere model for OpenCV's (xi, gamma): the inverse of omnidir_parameters",
        doc="l = xi, m = gamma - xi, from solving omnidir_parameters (frames as there).",
        claims=("unified.equivalence",),
        params=(Param(U_XI, "xi", "OpenCV's xi, 0 <= xi <= 1"),
                Param(U_GAMMA, "gamma", "OpenCV's generalised focal length (before pixel scaling), != 0")),
        checks=(Check(sp.And(xi_c >= 0, xi_c <= 1), "xi must lie in [0, 1] (the sphere model's l)"),
                Check(sp.Ne(gamma_c, 0), "gamma must be nonzero")),
        outputs=(
            Output("l", "height of the projection centre", (
                Branch(sp.true, (xi_c,), (Proof("l solved from (xi, gamma)", (sol[0][S.l],), dom),)),
            )),
            Output("m", "image plane z = -m", (
                Branch(sp.true, (gamma_c - xi_c,),
                       (Proof("m solved from (xi, gamma)", (sol[0][S.m],), dom),)),
            )),
        ),
    )


def _moments_factor() -> Factor:
    """Exact moments of 4 random rational circles (consistent by construction: S_xx S_yy >= S_xy^2 ...)."""
    syms = (*[sym for sym, _ in EQ4_SUMS], *EQ4_MEAN, N_CIRCLES)

    def sample(rng: random.Random) -> dict[sp.Symbol, sp.Rational]:
        q = lambda: sp.Rational(rng.randint(-50, 50), rng.randint(1, 9))  # noqa: E731
        return moments_of([q() for _ in range(4)], [q() for _ in range(4)],
                          [sp.Rational(rng.randint(1, 60), rng.randint(1, 9)) ** 2 for _ in range(4)])

    return Factor(syms, sample, "centred moments of n circles")


def _parabolic_calibration() -> FunctionSpec:
    cxm, cym, u_src = eq4_moment_solution()
    S_xx, S_xy, S_yy, T_x, T_y, B_sum = (sym for sym, _ in EQ4_SUMS)
    det, ccx, ccy, u, h2 = sp.symbols("det cc_x cc_y u h2", real=True)
    dom = domain("centred moments", _moments_factor())
    what = "the solved normal equations of Eq. (4) (calibration_section5.eq4_moment_solution)"
    centre_src = (EQ4_MEAN[0] + cxm, EQ4_MEAN[1] + cym)
    f_src = sp.sqrt(u_src - cxm**2 - cym**2) / 2
    return FunctionSpec(
        name="parabolic_calibration",
        summary="image centre and focal length of a parabolic camera from the circles of >= 3 line images "
                "(Section 5, Eq. (4))",
        doc=(
            "The closed form of Eq. (4): minimises sum_i (|d_i - c|^2 + 4 f^2 - r_i^2)^2 over the image "
            "centre c and the focal length f (the horizon radius is 2 f), for circles i with centres d_i and "
            "radii r_i (pixels; in practice fitted to the images of >= 3 lines of two or more directions). "
            "With u = |c|^2 + 4 f^2 it is a linear least-squares problem; solved by its normal equations in "
            "coordinates centred on the mean circle centre (a 2x2 system and u = mean(r^2 - |d - mean|^2)), "
            "then f = sqrt(u - |c'|^2)/2. Degenerate data (collinear centres: det = 0; u <= |c'|^2: no real "
            "f) is reported; nearly collinear centres give an ill-conditioned but finite answer."
        ),
        claims=("calibration.eq4.linear", "calibration.eq4.normal_equations", "calibration.eq4.moments",
                "calibration.eq4.translation", "calibration.eq4.recovers"),
        params=(),
        checks=(),
        point=PointInput("circles", tuple(code_symbol(n) for n in ("d_x", "d_y", "r")), ("d_x", "d_y", "r"),
                         "circles (centre d_x, d_y; radius r)"),
        reduction=Reduction(
            centred=("d_x", "d_y"), means=EQ4_MEAN, deviations=(EQ4_EX, EQ4_EY), sums=EQ4_SUMS,
            count=N_CIRCLES, min_count=3,
            failure="the circle centres are collinear (det = 0: the lines are parallel or concurrent in "
                    "space) or there is no real focal length (u <= |c'|^2: not the line images of one "
                    "parabolic camera, or too much noise)",
        ),
        locals=(
            Local(det, S_xx * S_yy - S_xy**2, "determinant of the centred 2x2 normal equations"),
            Local(ccx, (S_xy * T_y - S_yy * T_x) / (2 * det), "c_x - mean_x"),
            Local(ccy, (S_xy * T_x - S_xx * T_y) / (2 * det), "c_y - mean_y"),
            Local(u, B_sum / N_CIRCLES, "|c'|^2 + 4 f^2"),
            Local(h2, u - ccx**2 - ccy**2, "4 f^2"),
        ),
        outputs=(
            Output("centre", "the image centre (c_x, c_y)", (
                Branch(sp.true, (EQ4_MEAN[0] + ccx, EQ4_MEAN[1] + ccy), (Proof(what, centre_src, dom),),
                       nonzero=(det,)),
            ), size=2),
            Output("f", "the focal length f (the paper's; the horizon radius is 2 f)", (
                Branch(sp.true, (sp.sqrt(h2) / 2,), (Proof(what, (f_src,), dom),), nonzero=(det,),
                       positive=(h2,)),
            )),
        ),
    )


def _horizon_radius() -> FunctionSpec:
    return FunctionSpec(
        name="horizon_radius",
        summary="radius |l + m|/l of the horizon, the image of the equator z = 0 (Section 3.1)",
        doc="The image of the fronto-parallel great circle (n = (0, 0, 1)) is the circle of this radius.",
        claims=("line_image.degenerate.pole",),
        params=(L_PARAM, M_PARAM),
        checks=(
            *LM_CHECKS,
            Check(l > 0, "l must be > 0 (l = 0, a perspective camera, has no finite horizon)"),
        ),
        outputs=(
            Output("radius", "the horizon radius", (
                Branch(sp.true, (sp.Abs(l + m) / l,),
                       (Proof("proofs.point_images.horizon_radius()", (horizon_radius(),),
                              domain("sphere model", SPHERE_LM)),)),
            )),
        ),
    )


@functools.cache
def specs() -> tuple[FunctionSpec, ...]:
    """The specs of the generated library, in output order."""
    return (_sphere_parameters(), _perspective_parameters(), _spherical_projection(), _projection_jacobian(),
            _lift(), _line_image_conic(), _line_image_axes(), _line_image_foci(), _dual_parameters(),
            _horizon_radius(),
            _omnidir_parameters(), _sphere_from_omnidir(), _parabolic_calibration())


def spec(name: str) -> FunctionSpec:
    """The spec of the generated function ``name`` (KeyError if there is none)."""
    return {s_.name: s_ for s_ in specs()}[name]
