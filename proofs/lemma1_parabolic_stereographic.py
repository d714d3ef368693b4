"""Section 2: Definitions 1 and 2 of the parabolic projection, Lemma 1, and conformality.

Definition 1: Q is the orthographic projection to the line l (through the focus F, perpendicular to
the axis) of the point R where the ray F P meets the parabola with focus F and directrix d.
Definition 2: Q' is the projection from the north pole N, to l, of the point R' where the ray F P
meets the circle about F of radius twice the focal length.

Both are built here from those words (parabola from focus and directrix, circle from centre and radius,
N as the point of the circle opposite its contact with the directrix) in 2D and in 3D (paraboloid and
sphere). The intersection points are computed by the generic line-conic intersection; the point on the
*ray* (theta > 0) is the '+' root in both constructions.

Conformality (Theorem 1, Corollary 1): the Jacobian J of X -> s_{1,m}(X) satisfies
J^T J = sigma^2 (I - X X^T / |X|^2): it is a similarity on the tangent plane of the sphere.
"""

from __future__ import annotations

import sympy as sp

from . import symbols as S
from .domains import PLANE, SPACE, SPHERE_LM, Factor, _q, domain
from .geometry import line_quadric_roots, point_on_hyperplane, vec
from .lemma2_sphere_equivalence import quadratic_form
from .registry import claim, quantity

x, y, z, w = S.x, S.y, S.z, S.w
a = sp.Symbol("a", positive=True)  # focal length of the parabola (focus to vertex)

FOCAL_A = Factor((a,), lambda rng: {a: _q(rng, 0, 4)}, "a > 0")
D2 = domain("plane point, parabola", PLANE, FOCAL_A)
D3 = domain("space point, paraboloid", SPACE, FOCAL_A)


def _ray_point(Q: sp.Matrix, F: sp.Matrix, direction: sp.Matrix) -> sp.Matrix:
    t_plus, _ = line_quadric_roots(Q, F, direction)
    return F + t_plus * direction


def _definitions(dim: int) -> tuple[sp.Matrix, sp.Matrix]:
    coords = [x, y, z][:dim]
    hom = [*coords, w]
    axis = coords[-1]
    # Parabola: distance to F (origin) = distance to the directrix axis = -2a.
    parabola = quadratic_form(sum(c**2 for c in coords) - (axis + 2 * a * w) ** 2, hom)
    circle = quadratic_form(sum(c**2 for c in coords) - (2 * a * w) ** 2, hom)
    F = vec(*([0] * dim), 1)
    direction = vec(*coords, 0)
    R = _ray_point(parabola, F, direction)
    Rc = _ray_point(circle, F, direction)
    # Contact of circle and directrix: (0, .., -2a); N is the opposite point.
    N = vec(*([0] * (dim - 1)), 2 * a, 1)
    image_plane = vec(*([0] * (dim - 1)), 1, 0)  # the line/plane through F perpendicular to the axis
    Q_def1 = sp.Matrix([R[i] / R[dim] for i in range(dim - 1)])  # orthographic: drop the axis coordinate
    Qp = point_on_hyperplane(N, Rc, image_plane)
    Q_def2 = sp.Matrix([Qp[i] / Qp[dim] for i in range(dim - 1)])
    return Q_def1.applyfunc(sp.factor), Q_def2.applyfunc(sp.factor)


@quantity(
    "lemma1.def1", "Sec. 2, Definition 1", "parabolic projection Q of the point (x, y) (2D)", "equal", D2
)
def definition1_2d() -> sp.Matrix:
    return _definitions(2)[0]


@quantity("lemma1.def2", "Sec. 2, Definition 2", "projection Q' via the circle from N (2D)", "equal", D2)
def definition2_2d() -> sp.Matrix:
    return _definitions(2)[1]


claim(
    "lemma1.2d",
    "Sec. 2, Lemma 1",
    "Definitions 1 and 2 give the same point: Q = Q'",
    "equal",
    D2,
    definition1_2d,
    definition2_2d,
)
claim(
    "lemma1.3d",
    "Sec. 2, Discussion after Lemma 1",
    "in 3D, parabolic projection = central projection to the sphere, then stereographic projection from N",
    "equal",
    D3,
    lambda: _definitions(3)[0],
    lambda: _definitions(3)[1],
)


# -- Conformality --------------------------------------------------------------------------------

D_CONF = domain("space point, parabolic sphere model", SPACE, SPHERE_LM)


def projection_jacobian_gram(ll: sp.Expr) -> tuple[sp.Matrix, sp.Matrix]:
    """(J^T J, I - X X^T/|X|^2) for X -> (l+m) X_xy / (l |X| - z), built from s_{l,m}."""
    from .lemma2_sphere_equivalence import spherical_projection_pair

    P1, _ = spherical_projection_pair(ll, S.m)
    img = sp.Matrix([P1[0] / P1[2], P1[1] / P1[2]])
    X = sp.Matrix([x, y, z])
    J = img.jacobian(X)
    r2 = x**2 + y**2 + z**2
    return (J.T * J), sp.eye(3) - X * X.T / r2


claim(
    "theorem1.corollary1.conformal",
    "Sec. 3, Theorem 1, Corollary 1",
    "parabolic projection is conformal: J^T J is a multiple of the tangent-plane projector",
    "proportional",
    D_CONF,
    lambda: projection_jacobian_gram(1)[0],
    lambda: projection_jacobian_gram(1)[1],
)
