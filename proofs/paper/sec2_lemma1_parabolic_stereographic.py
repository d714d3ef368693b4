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

import functools

import sympy as sp

from ..kernel import symbols as S
from ..kernel.domains import PLANE, SPACE, SPHERE_LM, Factor, domain, rational_between
from ..kernel.engine import Relation
from ..kernel.geometry import line_quadric_roots, point_on_hyperplane, vec
from ..kernel.registry import claim, quantity
from .sec3_lemma2_sphere_equivalence import quadratic_form

x, y, z, w = S.x, S.y, S.z, S.w
a = S.a_axis  # focal length of the parabola (focus to vertex)

FOCAL_A = Factor((a,), lambda rng: {a: rational_between(rng, 0, 4)}, "a > 0")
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
    "lemma1.def1",
    "Sec. 2, Definition 1",
    "parabolic projection Q of the point (x, y) (2D)",
    Relation.EQUAL,
    D2,
)
def definition1_2d() -> sp.Matrix:
    return _definitions(2)[0]


@quantity(
    "lemma1.def2", "Sec. 2, Definition 2", "projection Q' via the circle from N (2D)", Relation.EQUAL, D2
)
def definition2_2d() -> sp.Matrix:
    return _definitions(2)[1]


claim(
    "lemma1.2d",
    where="Sec. 2, Lemma 1",
    statement="Definitions 1 and 2 give the same point: Q = Q'",
    relation=Relation.EQUAL,
    on=D2,
    derived=definition1_2d,
    candidate=definition2_2d,
)
claim(
    "lemma1.3d",
    where="Sec. 2, Discussion after Lemma 1",
    statement="in 3D, parabolic projection = central projection to the sphere, then stereographic "
    "projection from N",
    relation=Relation.EQUAL,
    on=D3,
    derived=lambda: _definitions(3)[0],
    candidate=lambda: _definitions(3)[1],
)


# -- Conformality --------------------------------------------------------------------------------

D_CONF = domain("space point, parabolic sphere model", SPACE, SPHERE_LM)


def projection_jacobian_gram(ll: sp.Expr) -> tuple[sp.Matrix, sp.Matrix]:
    """(J^T J, I - X X^T/|X|^2) for X -> (l+m) X_xy / (l |X| - z), built from s_{l,m}."""
    from .sec3_lemma2_sphere_equivalence import spherical_projection_pair

    P1, _ = spherical_projection_pair(ll, S.m)
    img = sp.Matrix([P1[0] / P1[2], P1[1] / P1[2]])
    X = sp.Matrix([x, y, z])
    J = img.jacobian(X)
    r2 = x**2 + y**2 + z**2
    return (J.T * J), sp.eye(3) - X * X.T / r2


claim(
    "theorem1.corollary1.conformal",
    where="Sec. 3, Theorem 1, Corollary 1",
    statement="parabolic projection is conformal: J^T J is a multiple of the tangent-plane projector",
    relation=Relation.PROPORTIONAL,
    on=D_CONF,
    derived=lambda: projection_jacobian_gram(1)[0],
    candidate=lambda: projection_jacobian_gram(1)[1],
)


# -- the steps of the geometric proof of Lemma 1 (2D, Fig. 3) -------------------------------------


def proof_points() -> dict[str, sp.Matrix]:
    """The named points of the proof, Cartesian, built from their definitions."""
    from ..kernel.geometry import vec as _vec

    hom = [x, y, w]
    parabola = quadratic_form(x**2 + y**2 - (y + 2 * a * w) ** 2, hom)
    circle = quadratic_form(x**2 + y**2 - (2 * a * w) ** 2, hom)
    F = _vec(0, 0, 1)
    d = _vec(x, y, 0)
    Rh, Rph = _ray_point(parabola, F, d), _ray_point(circle, F, d)
    R = sp.Matrix([Rh[0] / Rh[2], Rh[1] / Rh[2]])
    Rp = sp.Matrix([Rph[0] / Rph[2], Rph[1] / Rph[2]])
    N = sp.Matrix([0, 2 * a])
    Y = sp.Matrix([0, -2 * a])  # circle meets the directrix y = -2a
    Q = sp.Matrix([R[0], 0])  # orthographic projection of R to l (y = 0)
    Qp = sp.Matrix([Rp[0] * (2 * a) / (2 * a - Rp[1]), 0])  # from N through R' to y = 0
    X = sp.Matrix([R[0], -2 * a])  # RQ meets the directrix
    # C = RQ ^ NQ': on the vertical line x = R_x, on the line through N and R'
    t = sp.Symbol("t")
    Cpt = N + t * (Rp - N)
    tc = sp.solve(sp.Eq(Cpt[0], R[0]), t)[0]
    C = Cpt.subs(t, tc)
    pts = {"F": sp.Matrix([0, 0]), "R": R, "R'": Rp, "N": N, "Y": Y, "Q": Q, "Q'": Qp, "X": X, "C": C}
    return {k: v.applyfunc(sp.factor) for k, v in pts.items()}


def _d2(P: sp.Matrix, Q: sp.Matrix) -> sp.Expr:
    return sp.factor((P - Q).dot(P - Q))


@functools.cache
def _proof_points() -> dict[str, sp.Matrix]:
    return proof_points()  # built once: the proof's steps read its points 36 times


def _pp(name: str) -> sp.Matrix:
    return _proof_points()[name].copy()  # a copy: no step can change the point another step reads


_PROOF_STEPS = [
    (
        "FRX_isosceles",
        "triangle FRX is isosceles: |FR| = |RX| (definition of the parabola)",
        lambda: _d2(_pp("F"), _pp("R")),
        lambda: _d2(_pp("R"), _pp("X")),
    ),
    (
        "RFN_isosceles",
        "triangle R'FN is isosceles: |FR'| = |FN|",
        lambda: _d2(_pp("F"), _pp("R'")),
        lambda: _d2(_pp("F"), _pp("N")),
    ),
    (
        "RRC_isosceles",
        "triangle R'RC is isosceles (similar to R'FN): |RR'| = |RC|",
        lambda: _d2(_pp("R"), _pp("R'")),
        lambda: _d2(_pp("R"), _pp("C")),
    ),
    (
        "parallel",
        "R'C is parallel to FX: det[C - R', X - F] = 0",
        lambda: sp.Matrix.hstack(_pp("C") - _pp("R'"), _pp("X") - _pp("F")).det(),
        lambda: 0,
    ),
    ("CX_RF", "|CX| = |R'F|", lambda: _d2(_pp("C"), _pp("X")), lambda: _d2(_pp("R'"), _pp("F"))),
    (
        "all_equal",
        "|CX|, |FY|, |R'F| and |Q'X| all equal 2a (squared: 4a^2)",
        lambda: [
            _d2(_pp("C"), _pp("X")),
            _d2(_pp("F"), _pp("Y")),
            _d2(_pp("R'"), _pp("F")),
            _d2(_pp("Q'"), _pp("X")),
        ],
        lambda: [4 * a**2] * 4,
    ),
    ("CX_QX", "|CX| = |QX|", lambda: _d2(_pp("C"), _pp("X")), lambda: _d2(_pp("Q"), _pp("X"))),
    (
        "C_is_Q",
        "hence C = Q (= Q')",
        lambda: sp.Matrix.vstack(_pp("C"), _pp("Q'")),
        lambda: sp.Matrix.vstack(_pp("Q"), _pp("Q")),
    ),
]

for _sid, _text, _lhs, _rhs in _PROOF_STEPS:
    claim(
        f"lemma1.proof.{_sid}",
        where="Sec. 2, proof of Lemma 1",
        statement=_text,
        relation=Relation.EQUAL,
        on=D2,
        derived=_lhs,
        candidate=_rhs,
    )


def _circle_parabola_meet() -> sp.Matrix:
    sols = sp.solve([x**2 + y**2 - 4 * a**2, x**2 + y**2 - (y + 2 * a) ** 2], [x, y], dict=True)
    pts = sorted(
        (sol for sol in sols if sol[x].is_real is not False), key=lambda s_: sp.default_sort_key(s_[x])
    )
    return sp.Matrix([[sol[x], sol[y]] for sol in pts])


claim(
    "lemma1.circle_parabola",
    where="Sec. 2, Definition 2",
    statement="the circle (centre F, radius 2a) and the parabola meet exactly twice, on l, at (-2a, 0) and "
    "(2a, 0)",
    relation=Relation.EQUAL,
    on=domain("focal length", FOCAL_A),
    derived=_circle_parabola_meet,
    candidate=lambda: sp.Matrix([[-2 * a, 0], [2 * a, 0]]),
)

claim(
    "lemma1.directrix_tangent",
    where="Sec. 2, Definition 2",
    statement="the directrix y = -2a touches the circle: x^2 + (-2a)^2 - (2a)^2 has the double root x = 0",
    relation=Relation.EQUAL,
    on=domain("focal length", FOCAL_A),
    derived=lambda: sp.Matrix(sp.Poly(x**2 + (-2 * a) ** 2 - (2 * a) ** 2, x).all_roots()),
    candidate=lambda: sp.Matrix([0, 0]),
)
