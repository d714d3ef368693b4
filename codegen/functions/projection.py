"""The projection s_{l,m} of scene points (Lemma 2, Theorem 1) and its Jacobian.

Source from :mod:`proofs` (never retyped): ``spherical_projection_pair(l, m)`` of Lemma 2 (3D), the image
and the antipodal image. The emitted forms, each proved equal to its source:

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
  ``z < -r/2``.

``projection_jacobian`` evaluates its entries in extended-exponent arithmetic
(:attr:`codegen.spec.FunctionSpec.wide`): ``E^2`` alone overflows near the axis at ``l = 1`` and
``k/(X_scale r)`` underflows for ``|X|`` near the largest double, where the entries are ordinary numbers.

``spherical_projection`` also has a batch fast form (:func:`spherical_projection_fast`): one square root
and one division per point, no branch; ``projection_jacobian`` one in plain doubles
(:func:`projection_jacobian_fast`): one square root, four divisions, selects on the sign of z.
"""

from __future__ import annotations

import sympy as sp
from sympy.codegen.cfunctions import hypot

from proofs.kernel import symbols as S
from proofs.kernel.domains import SPACE, SPHERE_L1, SPHERE_LM, domain
from proofs.paper.sec3_lemma2_sphere_equivalence import spherical_projection_pair

from ..devices import PowerOfTwo
from ..devices import ScaledProduct as SP
from ..spec import Branch, FastPath, FunctionSpec, Local, Output, PointInput, Proof, cited
from .common import L_PARAM, LM_CHECKS, M_PARAM, UE, l, m, scale_factor

X_INPUT = PointInput("X", (S.x, S.y, S.z), ("x", "y", "z"), "scene points (x, y, z)")
#: The claims that certify s_{l,m} as the projection of every central catadioptric camera.
PROJECTION_CLAIMS = (
    "lemma2.3d.equivalence",
    "theorem1.elliptic.equivalence",
    "theorem1.parabolic.equivalence",
    "theorem1.hyperbolic.equivalence",
    "theorem1.perspective.equivalence",
)


def spherical_projection() -> FunctionSpec:
    """The spec of spherical_projection."""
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
        Local(X_scale, PowerOfTwo(X_max), "a power of two near max |X_i| (exact scaling)", True),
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
        fast=spherical_projection_fast(image, antipodal),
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


def spherical_projection_fast(image: tuple[sp.Expr, ...], antipodal: tuple[sp.Expr, ...]) -> FastPath:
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


def projection_jacobian() -> FunctionSpec:
    """The spec of projection_jacobian."""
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
        Local(X_scale, PowerOfTwo(X_max), "a power of two near max |X_i| (exact scaling: J_X is "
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
            f"J_lm = dq/d(l, m) (2x2), derived by differentiating {cited(spherical_projection_pair)}"
            "(l, m)[0]. Every entry is evaluated in extended-exponent arithmetic (a double mantissa and an "
            "int exponent per value: no intermediate overflows or underflows; each operation rounds as in "
            "doubles) and rounded to a double once, so no entry is flushed to zero or overflows where its "
            "exact value is a normal double (a subnormal one is correctly rounded from the extended value). "
            "The point is valid exactly where every entry is finite: it is invalid (NaN, flag 0) where it "
            "has no finite image (l r - z = 0, X = 0) or an exact entry exceeds the largest double."
        ),
        claims=PROJECTION_CLAIMS,
        params=(L_PARAM, M_PARAM),
        checks=LM_CHECKS,
        point=X_INPUT,
        locals=locals_,
        point_nonzero=((X_max, "X != 0"),),
        outputs=(jx_out, jlm_out),
        wide=True,
        fast=projection_jacobian_fast(src_X, src_lm),
    )


def projection_jacobian_fast(src_X: tuple[sp.Expr, ...], src_lm: tuple[sp.Expr, ...]) -> FastPath:
    """The batch form of the Jacobian in plain doubles: one square root, four divisions, no branch.

    As in :func:`spherical_projection_fast`, with ``P = l r + |z|`` and ``N = (l r - |z|)(l r + |z|)``,
    ``E = 1/(l r - z)`` is ``P^2 G`` (z > 0) or ``N G`` (z <= 0) with the one quotient ``G = 1/(P N)``;
    ``r - l z`` is ``(rho^2 + (1 - l^2) z^2)/(r + l |z|)`` (z > 0) or ``r + l |z|`` (z <= 0), and ``z + m r``
    near the axis ``(m +- 1) r -+ rho^2/(r + |z|)`` (|z| > r/2), as in the careful form, so no sum
    cancels where the entry does not. Each output's branches differ only in these factors: the emitter
    selects the factors, then computes the entries once (:func:`codegen.lowering._factored`).
    """
    x, y, z = X_INPUT.code
    names = "rho2 zz r2 r a P c_l N k G E_p E_n EE_p EE_n U V s_p s_n ir c_p c_n w f_u f_d f_0 pos up down"
    (rho2, zz, r2, r, a, P, c_l, N, k, G, E_p, E_n, EE_p, EE_n, U, V, s_p, s_n, ir, c_p, c_n, w, f_u, f_d,
     f_0, pos, up, down) = sp.symbols(names, real=True)
    dom = domain("sphere model", SPACE, SPHERE_LM)
    locals_ = (
        Local(rho2, x**2 + y**2, "x^2 + y^2"),
        Local(zz, z**2),
        Local(r2, rho2 + zz, "|X|^2"),
        Local(r, sp.sqrt(r2), "|X|: the one square root"),
        Local(a, sp.Abs(z), "|z|"),
        Local(P, l * r + a, "l r + |z|: no cancellation"),
        Local(c_l, (l - 1) * (l + 1), "l^2 - 1 (parameters only)"),
        Local(N, l**2 * rho2 + c_l * zz, "(l r - |z|)(l r + |z|) without r"),
        Local(k, l + m),
        Local(G, 1 / (P * N), "1/(P N)"),
        Local(E_p, P**2 * G, "z > 0: 1/(l r - z) = P/N"),
        Local(E_n, N * G, "z <= 0: 1/(l r - z) = 1/P"),
        # E^2 named: a select then takes computed values only (gcc if-converts a select whose arms compute
        # nothing; an arm with a product may trap, and the loop would not vectorise)
        Local(EE_p, E_p**2),
        Local(EE_n, E_n**2),
        Local(U, r + l * a, "r + l |z|: no cancellation"),
        Local(V, rho2 - c_l * zz, "rho^2 + (1 - l^2) z^2: no cancellation"),
        Local(s_p, V / U, "z > 0: r - l z = (r^2 - l^2 z^2)/(r + l z)"),
        Local(s_n, U, "z <= 0: r - l z = r + l |z|"),
        Local(ir, 1 / r),
        Local(c_p, k * EE_p * ir, "z > 0: k E^2/r"),
        Local(c_n, k * EE_n * ir, "z <= 0: k E^2/r"),
        Local(w, rho2 / (r + a), "r - |z| = rho^2/(r + |z|)"),
        Local(f_u, (m + 1) * r - w, "z > r/2: z + m r"),
        Local(f_d, (m - 1) * r + w, "z < -r/2: z + m r"),
        Local(f_0, z + m * r, "elsewhere: z + m r"),
        # named truth values: the selects are done as arithmetic (blend), and gcc vectorises the conversion
        # of a named comparison to 0.0 or 1.0, not that of a conjunction of comparisons
        Local(pos, z > 0),
        Local(up, 2 * z > r, "z > r/2"),
        Local(down, 2 * z < -r, "z < -r/2"),
    )

    def jx(c: sp.Symbol, s: sp.Symbol) -> tuple[sp.Expr, ...]:
        """dq/dX from c = k E^2/r and s = r - l z (the careful form's entries)."""
        return (c * (l * y**2 - z * s), -c * l * x * y, c * x * s,
                -c * l * x * y, c * (l * x**2 - z * s), c * y * s)

    def jlm(E: sp.Symbol, EE: sp.Symbol, f: sp.Symbol) -> tuple[sp.Expr, ...]:
        """dq/d(l, m) from E, EE = E^2 and f = z + m r: dq/dl = -X_i f E^2, dq/dm = X_i E."""
        return (-x * f * EE, x * E, -y * f * EE, y * E)

    what_X = "d/dX of the image (X/W, Y/W) of s_{l,m}"
    what_lm = "d/d(l, m) of the image (X/W, Y/W) of s_{l,m}"
    above, below = ((a, z),), ((a, -z),)  # |z| pinned by the sign of z
    jx_out = Output("J_X", "dq/dX", (
        Branch(z > 0, jx(c_p, s_p), (Proof(what_X, src_X, dom, at=above),), note="z > 0: l r - z = N/P"),
        Branch(sp.true, jx(c_n, s_n), (Proof(what_X, src_X, dom, at=below),), note="z <= 0: l r - z = P"),
    ), size=6, shape=(2, 3))
    jlm_out = Output("J_lm", "dq/d(l, m)", (
        Branch((z > 0) & up, jlm(E_p, EE_p, f_u), (Proof(what_lm, src_lm, dom, at=above),),
               note="z > r/2: z + m r = (m + 1) r - (r - z)"),
        Branch(z > 0, jlm(E_p, EE_p, f_0), (Proof(what_lm, src_lm, dom, at=above),)),
        Branch(down, jlm(E_n, EE_n, f_d), (Proof(what_lm, src_lm, dom, at=below),),
               note="z < -r/2: z + m r = (m - 1) r + (r + z)"),
        Branch(sp.true, jlm(E_n, EE_n, f_0), (Proof(what_lm, src_lm, dom, at=below),)),
    ), size=4, shape=(2, 2))
    lo = sp.Integer(2) ** -400

    def small_or_zero(c: sp.Symbol) -> sp.Basic:
        return sp.Eq(c, 0) | (sp.Abs(c) >= lo)

    guard = ((r2 >= sp.Integer(2) ** -200) & (r2 <= sp.Integer(2) ** 200)
             & (sp.Abs(N) >= sp.Integer(2) ** -100 * r2)
             & small_or_zero(x) & small_or_zero(y) & small_or_zero(z))
    param_guard = ((sp.Abs(l + m) >= sp.Integer(2) ** -100) & (sp.Abs(l + m) <= sp.Integer(2) ** 100)
                   & (sp.Eq(l, 0) | (l >= sp.Integer(2) ** -100))
                   & (sp.Eq(m, 0) | (sp.Abs(m) >= sp.Integer(2) ** -300)))
    note = (
        "Taken where 2^-100 <= |l + m| <= 2^100, l = 0 or l >= 2^-100, m = 0 or |m| >= 2^-300, 2^-200 <= "
        "|X|^2 <= 2^200, |N| >= 2^-100 |X|^2 (the cone l r = |z| kept at a relative distance 2^-100; then P"
        " >= 2^-101 |X| > 0 as well) and each coordinate 0 or at least 2^-400 in magnitude. These keep "
        "every intermediate normal (or an exact 0): r in [2^-100, 2^100], squares and l times them at least"
        " 2^-900, E = 1/(l r - z) in [2^-101, 2^201], k E^2/r in [2^-402, 2^602], r - l z at least 2^-901 "
        "and z (r - l z) at least 2^-1002 (r - l z is small only where z > r/2), z + m r 0 or at least "
        "2^-402; every entry is below 2^803, and only an entry whose exact value is below 2^-1022 "
        "underflows. Elsewhere the careful form (scaled, extended exponent) is used."
    )
    # blend: every arm (c, s, E, E^2 and z + m r for both signs of z) is finite where the guard holds
    return FastPath(locals=locals_, outputs=(jx_out, jlm_out), guard=guard, param_guard=param_guard,
                    note=note, blend=True)
