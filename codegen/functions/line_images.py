"""The images of lines (Section 3.2): the conic C_n of a great circle, its centre and semi-axes, its foci.

Sources from :mod:`proofs` (never retyped): ``conic()``, ``center()``, ``axis_along_squared()``,
``axis_across_squared()`` and ``foci()`` of Section 3.2, with Lemma 3 (the foci are the dual projection).
Every function takes a plane normal ``n`` of any nonzero finite length (normalised). The emitted forms,
each proved equal to its source:

* ``line_image_conic``: ``C_n`` at the unit normal ``n/|n|`` (a normal of any nonzero length is
  normalised), each entry a quadratic form in the power-of-two-scaled ``n`` divided by ``|n|^2``;
* ``line_image_axes``: with ``D = l^2 |n|^2 - n_x^2 - n_y^2`` (scaled ``n``), the centre
  ``-n_z (l + m) n_xy/D`` and the semi-axes ``a = l |n_z| |l + m| |n|/|D|``, ``b = |l + m| |n|/sqrt(|D|)``
  (the square roots of ``|axis_along_squared()|``, ``|axis_across_squared()|``); at ``l = 0`` without
  ``D`` (``-rho^2``, which underflows near the axis), and for ``0 < |n_z| < 2^-500 |n|`` through
  ``E = D/n_z``;
* ``line_image_foci``: the foci as ``s_{l',m'}(n)`` (Lemma 3), ``(l + m) n_xy/(l' r - n_z)`` and
  ``-(l + m) n_xy/(l' r + n_z)`` (``l' = sqrt(1 - l^2)``, ``r = |n|``), proved equal to
  ``foci()`` (componentwise, and as a pair with ``same_pair``); near the cone ``n_z = l' r``
  the denominator is ``(l' rho - l n_z)(l' rho + l n_z)/(l' r + n_z)`` (symmetrically for the other).

Each also has a batch fast form (:func:`line_image_conic_fast`, :func:`line_image_axes_fast`,
:func:`line_image_foci_fast`): the unscaled n, no ``hypot``, no branch (selects only), at most two square
roots and one division per point, proved equal to the source at n/|n| for a normal of any length (the
domains :data:`ANY_N`, :data:`ELLIPSE_ANY`, :data:`HYPERBOLA_ANY`), taken where its guard keeps every
intermediate normal (each note gives the ranges); the other points keep the careful forms above.
"""

from __future__ import annotations

import random
from typing import Any

import sympy as sp
from sympy.codegen.cfunctions import hypot

from proofs.kernel import symbols as S
from proofs.kernel.domains import SPHERE_L1, SPHERE_LM, UNIT_N, Factor, domain, rational_between
from proofs.kernel.engine import Point
from proofs.paper.sec3p2_degenerate_line_images import parabolic_line_image_over_nz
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

from ..devices import PowerOfTwo
from ..devices import ScaledProduct as SP
from ..spec import Branch, Fact, FastPath, FunctionSpec, Local, Output, PointInput, Proof, cited
from .common import L_PARAM, LM_CHECKS, M_PARAM, UE, l, m, scale_factor

N_INPUT = PointInput(
    "n", (S.nx, S.ny, S.nz), ("n_x", "n_y", "n_z"),
    "normals (n_x, n_y, n_z) of planes through the viewpoint; any nonzero length (normalised)",
)


#: |n| = sqrt(n_x^2 + n_y^2 + n_z^2) in the proofs of the fast forms (a name no paper symbol uses)
R_N = sp.Symbol("r_nxyz", nonnegative=True)
_N_SQUARED = S.nx**2 + S.ny**2 + S.nz**2


def _any_length(unit: Factor, description: str, positive: tuple[sp.Expr, ...] = ()) -> Factor:
    """``unit`` (a factor sampling a unit normal n, perhaps with l and m) with n scaled by a random positive
    rational: the normals of any length, for the fast forms, which do not scale n by a power of two (the
    careful forms prove their branches for a unit n and an arbitrary scale). |n| stays rational (a declared
    radical); ``positive``: the factor's sign hypotheses, written for n of any length."""

    def sample(rng: random.Random) -> Point:
        pt, t = unit.sample(rng), rational_between(rng, 0.05, 5)
        return {k: (t * v if k in (S.nx, S.ny, S.nz) else v) for k, v in pt.items()}

    return Factor(unit.symbols, sample, description, radicals=((R_N, _N_SQUARED),), positive=positive)


#: n != 0 of any length
ANY_N = _any_length(UNIT_N, "n != 0, any length")
#: l, m and n of any length whose line image is an ellipse (l^2 |n|^2 > n_x^2 + n_y^2) or a hyperbola
ELLIPSE_ANY = _any_length(ELLIPSE_N, "0 < l < 1, n_x^2 + n_y^2 < l^2 |n|^2",
                          (S.l, 1 - S.l, 1 + S.l, S.l**2 * _N_SQUARED - S.nx**2 - S.ny**2))
HYPERBOLA_ANY = _any_length(HYPERBOLA_N, "0 < l < 1, l^2 |n|^2 < n_x^2 + n_y^2 < |n|^2",
                            (S.l, 1 - S.l, 1 + S.l, S.nx**2 + S.ny**2 - S.l**2 * _N_SQUARED))


def _at_unit(exprs: Any) -> tuple[sp.Expr, ...]:
    """A source derived for a unit normal, at n/|n|: what the functions compute for n of any length."""
    r = sp.sqrt(_N_SQUARED)
    unit = {S.nx: S.nx / r, S.ny: S.ny / r, S.nz: S.nz / r}
    return tuple(sp.sympify(e).subs(unit, simultaneous=True) for e in exprs)


#: |l + m| in [2^-100, 2^100]: what every fast form asks of the parameters
K_PARAMS = (sp.Abs(l + m) >= sp.Integer(2) ** -100) & (sp.Abs(l + m) <= sp.Integer(2) ** 100)
#: and l = 0 or l >= 2^-100 (l and l^2 multiply components in the conic and the axes)
FAST_PARAMS = K_PARAMS & (sp.Eq(l, 0) | (l >= sp.Integer(2) ** -100))


def _normal_locals() -> tuple[tuple[Local, ...], sp.Symbol, tuple[sp.Symbol, ...]]:
    """n scaled by a power of two near max |n_i| (exact), its length r and the unit normal (a, b, c)."""
    nx_, ny_, nz_ = N_INPUT.code
    n_max, u, v, w, rho, r, a, b, c = sp.symbols("n_max u v w rho r_n a b c", real=True)
    n_scale = sp.Symbol("n_scale", positive=True)
    locals_ = (
        Local(n_max, sp.Max(sp.Abs(nx_), sp.Abs(ny_), sp.Abs(nz_)), "max |n_i|"),
        Local(n_scale, PowerOfTwo(n_max), "a power of two near max |n_i| (exact scaling)", True),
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


def line_image_conic() -> FunctionSpec:
    """The spec of line_image_conic."""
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
    # l = 1: C_n = n_z K_n vanishes at n_z = 0 (and underflows entirely for tiny k n_z): K_n there
    axial = parabolic_line_image_over_nz()
    r_n = sp.sqrt(s2)
    k_exprs = tuple(e / r_n for e in (w, 0, k * u, 0, w, k * v, k * u, k * v, -(k * k) * w))
    d_l1 = domain("n / n_scale, unit normal, parabolic sphere model", UNIT_N, SPHERE_L1,
                  scale_factor(n_scale))
    out = Output("C", "the line-image conic C_n (row-major 3x3: C[3*i + j] in C; at l = 1 and "
                 "|(l + m) n_z| < 2^-1022 s the same conic divided by n_z/|n|, which does not vanish at "
                 "n_z = 0)", (
        Branch(sp.Eq(l, 1) & (sp.Abs(k * w) < sp.Integer(2) ** -1022), k_exprs,
               (Proof(f"{cited(parabolic_line_image_over_nz)}() at n/|n|", tuple(axial), d_l1,
                      at=((S.l, 1),)),),
               note="l = 1, |(l + m) n_z| < 2^-1022 s (s = n_scale, the power of two at or below "
                    "max |n_i|): the entries of C_n = n_z K_n (at most |(l + m) n_z|/|n| or of order "
                    "n_z^2) would underflow to 0 or vanish (n_z = 0: the plane contains the axis, its image "
                    "is the line n_x u + n_y v = 0 through the centre); K_n = C_n/n_z at n/|n| instead, at "
                    "n_z = 0 the image line with the line at infinity (claims line_image.parabolic.axial.*)"),
        Branch(sp.true, exprs, (Proof(f"{cited(conic)}() at n/|n|", tuple(src), dom),),
               note="C_n at the unit normal n/|n|: n scaled by a power of two (exact), each entry a "
                    "quadratic form in n divided by |n|^2 (no square root); 1 - l^2 as (1 - l)(1 + l), "
                    "l^2 n_x^2 + l^2 n_z^2 - n_x^2 as l^2 n_z^2 - (1 - l^2) n_x^2"),
    ), size=9, shape=(3, 3))
    return _line_function(
        n_max,
        fast=line_image_conic_fast(src),
        name="line_image_conic",
        summary="the conic C_n, the image of the great circle with normal n (the line image, Section 3.2)",
        doc=(
            "Image points (u, v) of the sphere points orthogonal to n satisfy (u, v, 1) C_n (u, v, 1)^T = 0. "
            f"C_n is returned exactly as derived ({cited(conic)}(), not rescaled) for the unit "
            "normal n/|n|: a normal of any nonzero finite length is normalised (not rejected); except at "
            "l = 1 (a parabolic camera) where |(l + m) n_z| < 2^-1022 s, s the power of two at or below "
            "max |n_i|: there C_n = n_z K_n vanishes (n_z = 0) or would underflow to the zero matrix, and "
            "K_n is returned, the same conic divided by "
            f"n_z/|n| ({cited(parabolic_line_image_over_nz)}()); at n_z = 0 it is (l + m)(L M^T + M L^T), "
            "the image line L: n_x u + n_y v = 0 through the image centre with the line at infinity M. No "
            "valid output is the zero matrix. A zero or non-finite normal raises ValueError in numpy; in C "
            "its status is CAT_NO_FINITE_IMAGE (zero) or CAT_NONFINITE_INPUT (NaN, inf), its batch flag 0."
        ),
        claims=("line_image.two_routes", "line_image.points_project", "line_image.parabolic.axial.factor",
                "line_image.parabolic.axial.line", "line_image.parabolic.axial.points"),
        locals=locals_,
        outputs=(out,),
    )


def line_image_conic_fast(src: Any) -> FastPath:
    """The batch form of C_n: one division, no square root, no branch, no scaling.

    With ``g = 1/|n|^2`` every entry is its quadratic form in the unscaled n times g; the products are named
    so that each is formed from two factors in this order (every partial product normal: see the note).
    """
    nx_, ny_, nz_ = N_INPUT.code
    xx, yy, zz, rho2, s2, g, k, l2, lp2 = sp.symbols("xx yy zz rho2 s2 g k l2 lp2", real=True)
    pxy, pxz, pyz, d0, d1, w01, w02, w12, kz, w22 = sp.symbols(
        "p_xy p_xz p_yz d_0 d_1 w_01 w_02 w_12 k_z w_22", real=True)
    locals_ = (
        Local(xx, nx_ * nx_), Local(yy, ny_ * ny_), Local(zz, nz_ * nz_),
        Local(rho2, xx + yy), Local(s2, rho2 + zz, "|n|^2"),
        Local(g, 1 / s2, "the one division: C_n at n/|n| is homogeneous of degree 2 in n, divided by |n|^2"),
        Local(k, l + m), Local(l2, l * l), Local(lp2, (1 - l) * (1 + l), "1 - l^2 without cancellation"),
        Local(pxy, nx_ * ny_), Local(pxz, nx_ * nz_), Local(pyz, ny_ * nz_),
        Local(d0, l2 * zz - lp2 * xx, "l^2 n_z^2 - (1 - l^2) n_x^2"),
        Local(d1, l2 * zz - lp2 * yy),
        Local(w01, lp2 * pxy), Local(w02, k * pxz), Local(w12, k * pyz),
        Local(kz, k * nz_), Local(w22, kz * kz, "(l + m)^2 n_z^2"),
    )
    # the six distinct entries as named values: the batch loop's last pass only stores them (nine each)
    e00, e01, e02, e11, e12, e22 = entries = sp.symbols("c_00 c_01 c_02 c_11 c_12 c_22", real=True)
    values = (d0 * g, -w01 * g, w02 * g, d1 * g, w12 * g, -w22 * g)
    locals_ += tuple(Local(e, v) for e, v in zip(entries, values, strict=True))
    exprs = (e00, e01, e02, e01, e11, e12, e02, e12, e22)
    dom = domain("n of any length, sphere model", ANY_N, SPHERE_LM)
    out = Output("C", "the line-image conic C_n", (
        Branch(sp.true, exprs, (Proof(f"{cited(conic)}() at n/|n|", _at_unit(src), dom),),
               note="C_n at n/|n|: each entry a quadratic form in n times 1/|n|^2"),
    ), size=9, shape=(3, 3))
    lo, hi = sp.Integer(2) ** -400, sp.Integer(2) ** 800
    guard = (((sp.Abs(nx_) >= lo) | sp.Eq(nx_, 0)) & ((sp.Abs(ny_) >= lo) | sp.Eq(ny_, 0))
             & (sp.Abs(nz_) >= lo) & (s2 <= hi))
    note = (
        "Taken where 2^-100 <= |l + m| <= 2^100, l = 0 or l >= 2^-100, |n_z| >= 2^-400, n_x and n_y each 0 "
        "or at least 2^-400 in magnitude, and |n|^2 <= 2^800. Then every nonzero component lies in "
        "[2^-400, 2^400], every square and product n_i n_j in [2^-800, 2^800], |n|^2 in [2^-800, 3 2^800] "
        "and g = 1/|n|^2 in [2^-802, 2^800]; l^2 is 0 or in [2^-200, 1] and 1 - l^2 is 0 or in [2^-53, 1], "
        "so l^2 n_z^2, (1 - l^2) n_i n_j, (l + m) n_i n_z and ((l + m) n_z)^2 are 0 or in [2^-1000, 2^1000]: "
        "every intermediate is normal, and only an entry whose exact value is below 2^-1022 (the last "
        "product, by g) underflows; no entry overflows (|C_ij| <= (1 + |l + m|)^2). No valid conic is the "
        "zero matrix: if |n_z| is the largest component, |C_22| = (l + m)^2 n_z^2/|n|^2 >= (l + m)^2/3; else "
        "for the largest n_i (i = x or y), |C_i2| = |l + m| |n_i n_z|/|n|^2 >= |l + m| |n_z|/(3 |n_i|) >= "
        "2^-902. At l = 1 the careful form returns K_n only where |(l + m) n_z| < 2^-1022 s (s <= 2^400): "
        "never under this guard, so both forms return C_n. Elsewhere (n_z = 0, tiny or huge components) "
        "the careful form (scaled) is used."
    )
    return FastPath(locals=locals_, outputs=(out,), guard=guard, param_guard=FAST_PARAMS, note=note)


def line_image_axes() -> FunctionSpec:
    """The spec of line_image_axes."""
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
    what = f"sqrt(|{cited(axis_along_squared)}()|), sqrt(|{cited(axis_across_squared)}()|)"
    src_c = f"{cited(center)}()"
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
        fast=line_image_axes_fast((cen[0], cen[1]), (a_src, b_src)),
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


def line_image_axes_fast(centre_src: tuple[sp.Expr, ...], axes_src: tuple[sp.Expr, ...]) -> FastPath:
    """The batch form of the centre and semi-axes: two square roots and one division, no branch, no scaling.

    With ``D = l^2 |n|^2 - n_x^2 - n_y^2`` (unscaled n) and ``G = (l + m)/D``: the centre is ``c n_xy`` with
    ``c = -n_z G``, ``a = l |c| |n|`` and ``b = sqrt(|n|^2 |D|) |G|`` (``= |l + m| |n|/sqrt(|D|)``). At
    l = 0 the same forms give a = 0 (the careful form's perspective branch) without testing l.
    """
    nx_, ny_, nz_ = N_INPUT.code
    rho2, zz, r2, r, k, l2, lp2, D, G, c = sp.symbols("rho2 zz r2 r k l2 lp2 D G c", real=True)
    lc, a_, aD, rD, sq, b_ = sp.symbols("l_c a_n abs_D r2_D sqrt_r2_D b_n", real=True)
    locals_ = (
        Local(rho2, nx_**2 + ny_**2, "n_x^2 + n_y^2"), Local(zz, nz_**2), Local(r2, rho2 + zz, "|n|^2"),
        Local(r, sp.sqrt(r2), "|n|"),
        Local(k, l + m), Local(l2, l * l), Local(lp2, (1 - l) * (1 + l), "1 - l^2 without cancellation"),
        Local(D, l2 * zz - lp2 * rho2, "l^2 |n|^2 - n_x^2 - n_y^2: > 0 ellipse, < 0 hyperbola"),
        Local(G, k / D, "the one division"),
        Local(c, -nz_ * G, "the centre is c n_xy"),
        # named, so that the products are formed in this order (each factor and result normal)
        Local(lc, l * sp.Abs(c)), Local(a_, lc * r, "a = l |n_z| |l + m| |n|/|D|"),
        Local(aD, sp.Abs(D)), Local(rD, r2 * aD), Local(sq, sp.sqrt(rD)),
        Local(b_, sq * sp.Abs(G), "b = |l + m| |n|/sqrt(|D|)"),
    )
    d_all = domain("n of any length, sphere model", ANY_N, SPHERE_LM)
    d_ell = domain("n of any length, elliptic line image", ELLIPSE_ANY)
    d_hyp = domain("n of any length, hyperbolic line image", HYPERBOLA_ANY)
    what = f"sqrt(|{cited(axis_along_squared)}()|), sqrt(|{cited(axis_across_squared)}()|) at n/|n|"
    centre_out = Output("centre", "the centre of C_n", (
        Branch(sp.true, (nx_ * c, ny_ * c),
               (Proof(f"{cited(center)}() at n/|n|", _at_unit(centre_src), d_all),),
               nonzero=(D,), note="-n_z (l + m) n_xy/D"),
    ), size=2)
    axes_out = Output("semi_axes", "(a, b)", (
        Branch(sp.true, (a_, b_),
               (Proof(what, _at_unit(axes_src), d_ell), Proof(what, _at_unit(axes_src), d_hyp)),
               nonzero=(D,), note="a = l |c| |n|, b = sqrt(|n|^2 |D|) |(l + m)/D|"),
    ), size=2)
    lo, hi = sp.Integer(2) ** -400, sp.Integer(2) ** 400
    guard = (r2 >= lo) & (r2 <= hi) & (sp.Abs(D) >= lo) & ((sp.Abs(nz_) >= lo) | sp.Eq(nz_, 0))
    note = (
        "Taken where 2^-100 <= |l + m| <= 2^100, l = 0 or l >= 2^-100, 2^-400 <= |n|^2 <= 2^400, |D| >= "
        "2^-400 and n_z = 0 or |n_z| >= 2^-400 (then n != 0 and D != 0: not a parabola). These bounds keep "
        "every intermediate normal: |n| in [2^-200, 2^200], |D| <= |n|^2 <= 2^400 (|D| <= max(l^2, 1 - l^2) "
        "|n|^2), |G| in [2^-500, 2^500], c = -n_z G 0 or in [2^-900, 2^700], l |c| 0 or in [2^-1000, 2^700], "
        "|n|^2 |D| in [2^-800, 2^800] and its square root in [2^-400, 2^400], b in [2^-900, 2^900]; only "
        "the last products (the centre c n_xy and a = l |c| |n|) can underflow, where their exact values are "
        "below 2^-1022, and nothing overflows. Squares that underflow (n_i^2 < 2^-1022) perturb |n|^2 or D "
        "by at most 2^-622 of their value. At l = 0, a = 0 exactly (a line: the careful form's perspective "
        "branch), at n_z = 0 (l < 1) the centre and a are 0 (a double line). Elsewhere the careful form "
        "(scaled, hypot) is used."
    )
    return FastPath(locals=locals_, outputs=(centre_out, axes_out), guard=guard, param_guard=FAST_PARAMS,
                    note=note)


def line_image_foci() -> FunctionSpec:
    """The spec of line_image_foci."""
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
    proofs = (Proof(f"the foci of {cited(foci)}() at n/|n|", (*src1, *src2), dom),)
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
        Fact(f"the foci pair of {cited(foci)}() = ((l + m) n_xy, l' -/+ n_z), l' = sqrt(1 - l^2)",
             "same_pair", foci(), simple, D_N),
    )
    return _line_function(
        n_max,
        fast=line_image_foci_fast((*src1, *src2)),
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


def line_image_foci_fast(src: tuple[sp.Expr, ...]) -> FastPath:
    """The batch form of the foci: s_{l',m'} in the form of the projection's (one square root for |n|,
    one division, no branch), l' = sqrt(1 - l^2) computed once per call.

    With ``P = l' |n| + |n_z|`` and ``N = (1 - l^2)(n_x^2 + n_y^2) - l^2 n_z^2 = (l' |n| - |n_z|)(l' |n| +
    |n_z|)``, the denominators ``l' |n| -/+ n_z`` are ``P`` and ``N/P`` (which one depends on the sign of
    n_z), so with ``G = (l + m)/(P N)``: ``(l + m)/P = N G`` and ``(l + m) P/N = P^2 G``. ``N`` cancels
    only near the cone ``l' |n| = |n_z|``, where the focus itself is ill-conditioned (a parabola's focus
    at infinity).
    """
    nx_, ny_, nz_ = N_INPUT.code
    rho2, zz, r2, r, a, lp2, lp, l2, P, N, k, G = sp.symbols("rho2 zz r2 r a lp2 l_dual l2 P N k G",
                                                           real=True)
    good, bad = sp.symbols("g_P g_N", real=True)
    locals_ = (
        Local(rho2, nx_**2 + ny_**2, "n_x^2 + n_y^2"), Local(zz, nz_**2), Local(r2, rho2 + zz, "|n|^2"),
        Local(r, sp.sqrt(r2), "|n|"), Local(a, sp.Abs(nz_), "|n_z|"),
        Local(lp2, (1 - l) * (1 + l), "l'^2 = 1 - l^2 without cancellation (parameters only)"),
        Local(lp, sp.sqrt(lp2), "l'"), Local(l2, l * l),
        Local(P, lp * r + a, "l' |n| + |n_z|: no cancellation"),
        Local(N, lp2 * rho2 - l2 * zz, "(l' |n| - |n_z|)(l' |n| + |n_z|) without |n|"),
        Local(k, l + m, "l + m = l' + m'"),
        Local(G, k / (P * N), "the one division"),
        # named, so that the products are formed in this order: each factor and result is normal
        Local(good, N * G, "(l + m)/P"),
        Local(bad, P**2 * G, "(l + m) P/N"),
    )
    dom = domain("n of any length, sphere model", ANY_N, SPHERE_LM)
    what = f"the foci of {cited(foci)}() at n/|n|"
    out = Output("F", "the two foci", (
        Branch(nz_ > 0, (nx_ * bad, ny_ * bad, -nx_ * good, -ny_ * good),
               (Proof(what, _at_unit(src), dom, at=((a, nz_),)),),
               note="n_z > 0: l' |n| - n_z = N/P, l' |n| + n_z = P"),
        Branch(sp.true, (nx_ * good, ny_ * good, -nx_ * bad, -ny_ * bad),
               (Proof(what, _at_unit(src), dom, at=((a, -nz_),)),),
               note="n_z <= 0: l' |n| - n_z = P, l' |n| + n_z = N/P"),
    ), size=4, shape=(2, 2))
    lo, hi = sp.Integer(2) ** -400, sp.Integer(2) ** 400
    guard = (rho2 >= lo) & (r2 <= hi) & (sp.Abs(N) >= lo)
    note = (
        "Taken where 2^-100 <= |l + m| <= 2^100 and 2^-400 <= n_x^2 + n_y^2, |n|^2 <= 2^400, |N| >= 2^-400 "
        "(then n != 0 and neither denominator P nor N/P vanishes: no focus at infinity). l' = sqrt(1 - l^2) "
        "is 0 (l = 1) or at least 2^-27 (1 - l^2 >= 2^-53 for l < 1 a double), so P >= 2^-227 (and at "
        "l' = 0, P = |n_z| with n_z^2 = |N| >= 2^-400). These bounds keep every intermediate normal: |n| in "
        "[2^-200, 2^200], P in [2^-227, 2^201], |N| in [2^-400, 2^400] (|N| <= max(1 - l^2, l^2) |n|^2), "
        "P N in [2^-627, 2^601], |G| in [2^-701, 2^727]; N G = (l + m)/P and P^2 G = (l + m) P/N lie in "
        "[2^-728, 2^701], so nothing overflows and only a focus coordinate below 2^-1022 (genuinely "
        "subnormal) underflows; squares that underflow (n_i^2 < 2^-1022) perturb n_x^2 + n_y^2 or N by at "
        "most 2^-622 of their value. Elsewhere the careful form (scaled, hypot) is used."
    )
    return FastPath(locals=locals_, outputs=(out,), guard=guard, param_guard=K_PARAMS, note=note)
