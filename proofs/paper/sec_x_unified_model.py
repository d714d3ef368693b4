"""The sphere model s_{l,m} as the unified camera model of OpenCV's ``cv2.omnidir`` (Mei's model).

OpenCV's model: X -> X_s = X/|X|, then the pinhole projection from (0, 0, -xi) of the sphere point:
u = gamma x_s / (z_s + xi), v = gamma y_s / (z_s + xi) (before the intrinsic matrix and distortion).
OpenCV's camera looks along +z while the mirror axis of the paper's frame points away from the
image plane, so the frames differ by the rotation by pi about the x axis: X_cv = (x, -y, -z).

The parameters (xi, gamma) are *solved for*: the image of X_cv under OpenCV's model must equal
(q_x, -q_y) for q = s_{l,m}(X), identically in X (on the sphere: the coefficients of the polynomial
identity in x, y, z, r with r^2 = x^2 + y^2 + z^2).
"""

from __future__ import annotations

import math

import sympy as sp

from ..kernel import symbols as S
from ..kernel.domains import SPACE, SPHERE_LM, domain, r_xyz
from ..kernel.engine import Relation
from ..kernel.registry import claim, quantity
from .sec3_lemma2_sphere_equivalence import spherical_projection_pair
from .sec3_theorem1_projective_equivalence import CASES, DOMAIN, WHERE, sphere_parameters

x, y, z, l, m = S.x, S.y, S.z, S.l, S.m
xi, gamma = sp.symbols("xi gamma", real=True)
D_LM = domain("sphere model", SPHERE_LM)
D_SPACE = domain("space point, sphere model", SPACE, SPHERE_LM)


def omnidir_image(X: sp.Matrix, xi_: sp.Expr, gamma_: sp.Expr) -> sp.Matrix:
    """OpenCV's unified model without intrinsics and distortion, for a point X in OpenCV's frame."""
    r = sp.sqrt(X.dot(X))
    xs, ys, zs = X[0] / r, X[1] / r, X[2] / r
    return sp.Matrix([gamma_ * xs / (zs + xi_), gamma_ * ys / (zs + xi_)])


def _sphere_image() -> sp.Matrix:
    P1, _ = spherical_projection_pair(l, m)
    return sp.Matrix([P1[0] / P1[2], P1[1] / P1[2]])


X_CV = sp.Matrix([x, -y, -z])  # rotation by pi about the x axis


def solve_parameters() -> dict[sp.Symbol, sp.Expr]:
    """(xi, gamma) making OpenCV's image of X_cv equal (q_x, -q_y), identically in the scene point."""
    q = _sphere_image()
    target = sp.Matrix([q[0], -q[1]])
    ours = omnidir_image(X_CV, xi, gamma)
    rr = sp.sqrt(x**2 + y**2 + z**2)
    eqs = []
    for k in range(2):
        num = sp.numer(sp.together((ours[k] - target[k]).subs(rr, r_xyz)))
        num = sp.expand(num)
        num = sp.expand(sp.rem(sp.Poly(num, r_xyz), sp.Poly(r_xyz**2 - x**2 - y**2 - z**2, r_xyz)).as_expr())
        eqs += sp.Poly(num, x, y, z, r_xyz).coeffs()
    sols = sp.solve(eqs, [xi, gamma], dict=True)
    if len(sols) != 1:
        raise AssertionError(f"expected one (xi, gamma), got {sols}")
    return sols[0]


@quantity("unified.xi", "cv2.omnidir (not in the paper)", "OpenCV's xi for s_{l,m}", Relation.EQUAL, D_LM)
def unified_xi() -> sp.Expr:
    return sp.factor(solve_parameters()[xi])


@quantity(
    "unified.gamma",
    "cv2.omnidir (not in the paper)",
    "OpenCV's focal scale gamma for s_{l,m}",
    Relation.EQUAL,
    D_LM,
)
def unified_gamma() -> sp.Expr:
    return sp.factor(solve_parameters()[gamma])


claim(
    "unified.equivalence",
    where="cv2.omnidir (not in the paper)",
    statement="OpenCV's unified model with (xi, gamma) as solved, on the frame rotated by pi about x, is "
    "s_{l,m} "
    "with the image v axis reversed",
    relation=Relation.EQUAL,
    on=D_SPACE,
    derived=lambda: omnidir_image(X_CV, unified_xi(), unified_gamma()),
    candidate=lambda: (lambda q: sp.Matrix([q[0], -q[1]]))(_sphere_image()),
)


def _register_mirror_terms(case: str) -> None:
    """OpenCV's xi and gamma of one mirror of Theorem 1 (table CASES), in the mirror's own parameters."""

    def at_case(e: sp.Expr) -> sp.Expr:
        ll, mm = sphere_parameters(case)
        return sp.factor(e.subs({l: ll, m: mm}, simultaneous=True))

    quantity(
        f"unified.{case}.xi",
        f"cv2.omnidir (not in the paper); {WHERE[case]}",
        f"OpenCV's xi for the {case} mirror, in the mirror's terms",
        Relation.EQUAL,
        DOMAIN[case],
    )(lambda: at_case(unified_xi()))
    quantity(
        f"unified.{case}.gamma",
        f"cv2.omnidir (not in the paper); {WHERE[case]}",
        f"OpenCV's focal scale gamma for the {case} mirror (unit camera scale), in the mirror's terms",
        Relation.EQUAL,
        DOMAIN[case],
    )(lambda: at_case(unified_gamma()))


for _case in CASES:
    _register_mirror_terms(_case)


def to_omnidir(l_: float, m_: float) -> tuple[float, float]:
    """(xi, gamma) of OpenCV's unified model for s_{l,m} (frames: X_cv = (x, -y, -z), v_cv = -q_y).

    >>> to_omnidir(0.8, 0.9)
    (0.8, 1.7000000000000002)
    """
    if not (math.isfinite(l_) and math.isfinite(m_)) or not 0 <= l_ <= 1 or l_ + m_ == 0:
        raise ValueError(f"need finite 0 <= l <= 1 and l + m != 0, got l = {l_!r}, m = {m_!r}")
    f = sp.lambdify((l, m), (unified_xi(), unified_gamma()))
    a, b = f(l_, m_)
    return float(a), float(b)


def from_omnidir(xi_: float, gamma_: float) -> tuple[float, float]:
    """(l, m) of the sphere model for OpenCV's (xi, gamma): the inverse of :func:`to_omnidir`."""
    if not (math.isfinite(xi_) and math.isfinite(gamma_)) or not 0 <= xi_ <= 1 or gamma_ == 0:
        raise ValueError(f"need finite 0 <= xi <= 1 and gamma != 0, got xi = {xi_!r}, gamma = {gamma_!r}")
    sol = sp.solve([sp.Eq(unified_xi(), xi), sp.Eq(unified_gamma(), gamma)], [l, m], dict=True)[0]
    f = sp.lambdify((xi, gamma), (sol[l], sol[m]))
    a, b = f(xi_, gamma_)
    return float(a), float(b)
