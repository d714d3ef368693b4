"""Functions of the camera and mirror parameters: the sphere model (l, m) of a mirror or a pinhole camera
(Theorem 1), its dual (Lemma 3), the horizon (Section 3.1) and the conversions to and from OpenCV's
unified model.

Sources from :mod:`proofs` (never retyped): ``sphere_parameters(case)`` of Theorem 1, ``dual(l, m)`` of
Lemma 3, ``horizon_radius()`` of Section 3.1 and ``unified_xi()``, ``unified_gamma()`` of the unified
model. The emitted forms, each proved equal to its source:

* ``sphere_parameters``: ``l = 2 eps/(1 + eps^2)`` for ``eps <= 1`` (exact ``l = 1`` at the parabolic
  limit ``eps = 1``), ``2/(eps + 1/eps)`` for ``eps > 1`` (no overflow of ``eps^2``);
* ``dual_parameters``: ``l' = sqrt((1 - l)(1 + l))``, ``m' = (l + m) - l'``;
* ``horizon_radius``: ``|l + m|/l`` (``l = 0``, a perspective camera, is rejected: no finite horizon).
"""

from __future__ import annotations

import sympy as sp

from proofs.kernel import symbols as S
from proofs.kernel.domains import SPHERE_LM, Factor, domain
from proofs.paper import sec3_theorem1_projective_equivalence as theorem1
from proofs.paper import sec3p1_point_images as point_images
from proofs.paper import sec_x_unified_model as unified_model
from proofs.paper.sec3_theorem1_projective_equivalence import DOMAIN
from proofs.paper.sec4_lemma3_foci_duality import dual
from proofs.paper.sec_x_unified_model import gamma as U_GAMMA
from proofs.paper.sec_x_unified_model import unified_gamma, unified_xi
from proofs.paper.sec_x_unified_model import xi as U_XI

from ..spec import Branch, Check, FunctionSpec, Output, Param, Proof, cited, code_symbol
from ..verify import RefusedError
from .common import L_PARAM, LM_CHECKS, M_PARAM, l, m

EPS_PARAM = Param(S.eps, "eps", "eccentricity of the mirror, eps > 0")
P_PARAM = Param(S.p, "p", "mirror parameter (semi-latus rectum lambda = 2p), p > 0")
F_PARAM = Param(S.f, "f", "focal length, f > 0")
eps, p, f = EPS_PARAM.code, P_PARAM.code, F_PARAM.code


def sphere_parameters() -> FunctionSpec:
    """The spec of sphere_parameters."""
    cases = {c: theorem1.sphere_parameters(c) for c in ("elliptic", "parabolic", "hyperbolic")}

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


def perspective_parameters() -> FunctionSpec:
    """The spec of perspective_parameters."""
    l_src, m_src = theorem1.sphere_parameters("perspective")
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


def dual_parameters() -> FunctionSpec:
    """The spec of dual_parameters."""
    ld_src, md_src = dual(S.l, S.m)
    lp = sp.sqrt((1 - l) * (1 + l))
    dom = domain("sphere model", SPHERE_LM)
    return FunctionSpec(
        name="dual_parameters",
        summary="(l', m') of the dual sphere model: l + m = l' + m', l^2 + l'^2 = 1, l' >= 0 (Lemma 3)",
        doc=("The foci of line images under s_{l,m} are images under s_{l',m'}; the duality is an "
             "involution. m' = (l + m) - l' is rounded: where |l + m| is below half an ulp of l' it is -l', "
             "and the pair (l', m') is then not a valid model in doubles (l' + m' = 0)."),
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


def omnidir_parameters() -> FunctionSpec:
    """The spec of omnidir_parameters."""
    dom = domain("sphere model", SPHERE_LM)
    return FunctionSpec(
        name="omnidir_parameters",
        summary="(xi, gamma) of OpenCV's unified camera model (cv2.omnidir) for s_{l,m}",
        doc=(
            f"Solved ({unified_model.__name__}), not from the paper: cv2.omnidir images X_cv = (x, -y, -z) "
            "(the frame rotated by pi about x) at (gamma x_s/(z_s + xi), gamma y_s/(z_s + xi)) = "
            "(q_x, -q_y); in pixels its camera matrix K = [[gamma s_u, 0, c_u], [0, gamma s_v, c_v], "
            "[0, 0, 1]] for s_u, s_v pixels per unit of the image plane. A negative gamma (l + m < 0) is "
            "valid s_{l,m} but OpenCV's calibration assumes gamma > 0."
        ),
        claims=("unified.equivalence",),
        params=(L_PARAM, M_PARAM),
        checks=LM_CHECKS,
        outputs=(
            Output("xi", "OpenCV's xi (the projection centre (0, 0, -xi) in its frame)", (
                Branch(sp.true, (l,), (Proof(f"{cited(unified_xi)}()", (unified_xi(),), dom),)),
            )),
            Output("gamma", "OpenCV's generalised focal length (before pixel scaling)", (
                Branch(sp.true, (l + m,),
                       (Proof(f"{cited(unified_gamma)}()", (unified_gamma(),), dom),)),
            )),
        ),
    )


def sphere_from_omnidir() -> FunctionSpec:
    """The spec of sphere_from_omnidir."""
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


def horizon_radius() -> FunctionSpec:
    """The spec of horizon_radius."""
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
                       (Proof(f"{cited(point_images.horizon_radius)}()", (point_images.horizon_radius(),),
                              domain("sphere model", SPHERE_LM)),)),
            )),
        ),
    )
