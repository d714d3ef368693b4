"""Section 5 ("Practical Implications: Calibration"): what line images determine, certified.

Camera model (all claims). The line image of the plane through the viewpoint with normal n is the conic
``C_n`` of :func:`proofs.paper.sec3p2_line_images.conic_direct_lm`, in centred coordinates with unit focal
scaling. A
camera with image centre ``c = (c_x, c_y)``, focal scale, aspect ratio ``alpha`` and skew ``tau`` observes
``K^-T C_n K^-1`` with ``K = [[g, tau g, c_x], [0, alpha g, c_y], [0, 0, 1]]`` (``alpha = 1``, ``tau = 0``
unless stated). Only the product of the focal scale and ``l + m`` is identifiable (the image of ``X`` is
``c + g (l + m) (x, y) / (l |X| - z)``), so ``m`` is fixed:

* parabolic: ``C_n`` of ``s_{1,1}`` (horizon radius 2) and ``g = f``, so that the fronto-parallel horizon
  has radius ``2 f``: ``f`` is the paper's (combined) focal length -- for the mirror of Theorem 1 with
  focal length ``p`` seen by an orthographic camera of pixel scale ``k``, ``f = p k``
  (``calibration.parabolic.two_f``);
* hyperbolic / elliptic: ``C_n`` of ``s_{l,1-l}`` and the scale ``g`` (``= f_K (l + m)``), unknowns
  ``(c_x, c_y, g, l)``; ``l = 2 eps / (1 + eps^2)`` is identifiable, ``eps`` only up to ``eps <-> 1/eps``
  (Theorem 1, Corollary 3: a hyperbolic and an elliptic mirror give the same images);
* perspective: ``C_n`` of ``s_{0,1}``, unknowns ``(c_x, c_y, f)``.

Counting claims (``calibration.count.*``, ``calibration.identifiable.*``, ``calibration.degenerate.*``).
The unknowns are the intrinsics, two parameters per normal (``n = (a, b, 1)``: ``C_n`` is homogeneous of
degree 2 in ``n``, so every normal with ``n_z != 0`` is covered) and one scale per conic; the data are the
6 coefficients per conic. The Jacobian of data against unknowns is evaluated *exactly* (sympy rationals)
at a seeded random rational configuration and its rank taken over QQ. Two deficits are reported: the
total ``#unknowns - rank`` (the paper's "unknowns minus constraints"), and the intrinsic deficit, the
dimension of the projection of the kernel onto the intrinsics (how many intrinsic directions the data
leave free; 0 = locally identifiable). Logic of the proof: the rank at one point is at most the generic
rank, so a point with deficit ``d`` proves generic deficit ``<= d``; the structural lower bounds are
separate exact claims (the 3-parameter symmetry of the perspective case, the parabolic line images being
circles, the dimension count), so where the point value meets the bound the generic value is proven.

The counting claims compare exact integers: their ``holds`` certificate is the trivial reduction of
``derived - candidate = 0``; the content is in the exact computation of ``derived`` (the configurations
are reproducible: :func:`random_normals`, :data:`TRUE_INTRINSICS`). The other claims are identities in
symbols, decided by the engine's ideal reduction.
"""

from __future__ import annotations

import functools
import random
from collections.abc import Sequence

import sympy as sp
from sympy.polys.matrices import DomainMatrix

from ..kernel import symbols as S
from ..kernel.domains import FOCAL, MIRROR_P, UNIT_N, Factor, domain, rational_between, rational_unit
from ..kernel.engine import Relation
from ..kernel.registry import claim, quantity
from .sec3_theorem1_projective_equivalence import sphere_parameters
from .sec3p2_line_images import conic_direct_lm

Q = sp.Rational
cx, cy, f, m, p = S.cx, S.cy, S.f, S.m, S.p
nx, ny, nz = S.nx, S.ny, S.nz
l = S.l
g = sp.Symbol("g", positive=True)  # focal scale of the hyperbolic camera, g = f_K (l + m)
k = sp.Symbol("k", positive=True)  # pixel scale of an orthographic camera
alpha = sp.Symbol("alpha", positive=True)  # aspect ratio
tau = sp.Symbol("tau", real=True)  # skew (dimensionless: K[0, 1] = tau * f)
dx, dy = sp.symbols("d_x d_y", real=True)  # centre of an image circle
a_, b_, s_ = sp.symbols("a b s", real=True)  # normal (a, b, 1), per-conic scale
cxp, cyp, fp = sp.symbols("c_x' c_y' f'", real=True)  # a second set of perspective intrinsics

CASES = ("perspective", "parabolic", "hyperbolic")
NS = (1, 2, 3, 4)  # numbers of lines in the counting claims
NS_AFFINE = (1, 2, 3)  # ... with aspect ratio and skew
SEED = 5

# --------------------------------------------------------------------------------------------------
# Domains
# --------------------------------------------------------------------------------------------------

CENTRE = Factor(
    (cx, cy),
    lambda rng: {cx: rational_between(rng, -5, 5), cy: rational_between(rng, -5, 5)},
    "c_x, c_y real",
)
CENTRE2 = Factor(
    (cxp, cyp, fp),
    lambda rng: {
        cxp: rational_between(rng, -5, 5),
        cyp: rational_between(rng, -5, 5),
        fp: rational_between(rng, 0, 5),
    },
    "c_x', c_y' real, f' > 0",
)
CIRCLE_D = Factor(
    (dx, dy),
    lambda rng: {dx: rational_between(rng, -5, 5), dy: rational_between(rng, -5, 5)},
    "d_x, d_y real",
)
ASPECT_SKEW = Factor(
    (alpha, tau),
    lambda rng: {alpha: rational_between(rng, 0.2, 3), tau: rational_between(rng, -1, 1)},
    "alpha > 0, tau real",
)
HYP_L = Factor(
    (l, g), lambda rng: {l: rational_between(rng, 0, 1), g: rational_between(rng, 0, 5)}, "0 < l < 1, g > 0"
)
PIXEL_K = Factor((k,), lambda rng: {k: rational_between(rng, 0, 9)}, "k > 0")


def _meridian(rng: random.Random) -> dict[sp.Symbol, sp.Rational]:
    pt = rational_unit(rng, nx, ny, nz)
    rho = sp.sqrt(pt[nx] ** 2 + pt[ny] ** 2)  # rational by construction of rational_unit
    return {nx: rho, nz: pt[nz]}


MERIDIAN_N = Factor(
    (nz, nx),
    _meridian,
    "n = (n_x, 0, n_z), n_x^2 + n_z^2 = 1, n_x > 0 (the frame rotated so that n_y = 0)",
    relations=(nx**2 + nz**2 - 1,),
)
D_CONST = domain("exact rational configuration (no free symbols)")
D_PAR = domain("unit normal, image centre, focal length", UNIT_N, CENTRE, FOCAL)
D_PAR_AFF = domain(
    "unit normal, image centre, focal length, aspect, skew", UNIT_N, CENTRE, FOCAL, ASPECT_SKEW
)
D_PER_SYM = domain("unit normal, two perspective cameras", UNIT_N, CENTRE, FOCAL, CENTRE2)
D_CONVERSE = domain("circle centre, image centre, focal length", CIRCLE_D, CENTRE, FOCAL)
D_TWO_F = domain("parabolic mirror, pixel scale", MIRROR_P, PIXEL_K)
D_HYP_MER = domain("normal in the x-z plane, l, g", MERIDIAN_N, HYP_L)
D_AFF = domain("aspect, skew", ASPECT_SKEW)

# --------------------------------------------------------------------------------------------------
# Observed conics
# --------------------------------------------------------------------------------------------------


def camera_matrix(
    fx: sp.Expr, cxx: sp.Expr = cx, cyy: sp.Expr = cy, aspect: sp.Expr = 1, skew: sp.Expr = 0
) -> sp.Matrix:
    """``K = [[f, skew f, c_x], [0, aspect f, c_y], [0, 0, 1]]`` (maps centred unit-scale to pixels)."""
    return sp.Matrix([[fx, skew * fx, cxx], [0, aspect * fx, cyy], [0, 0, 1]])


def observe(C: sp.Matrix, K: sp.Matrix) -> sp.Matrix:
    """``K^-T C K^-1`` up to the positive scale ``det(K)^2``: ``adj(K)^T C adj(K)`` (polynomial)."""
    A = K.adjugate()
    return (A.T * C * A).applyfunc(sp.expand)


def sphere_conic(case: str) -> sp.Matrix:
    """``C_n`` of the case's sphere model (m fixed as in the module docstring)."""
    if case == "perspective":
        return conic_direct_lm(0, 1)
    if case == "parabolic":
        return conic_direct_lm(1, 1)
    if case == "hyperbolic":
        return conic_direct_lm(l, 1 - l)
    raise ValueError(f"unknown case {case!r}")


def circle_matrix(ddx: sp.Expr, ddy: sp.Expr, r2: sp.Expr) -> sp.Matrix:
    """The circle ``|q - d|^2 = r^2`` as a symmetric 3x3 matrix."""
    return sp.Matrix([[1, 0, -ddx], [0, 1, -ddy], [-ddx, -ddy, ddx**2 + ddy**2 - r2]])


def parabolic_observed(
    n: Sequence[sp.Expr] = (nx, ny, nz), aspect: sp.Expr = 1, skew: sp.Expr = 0
) -> sp.Matrix:
    """Observed parabolic line image of the normal ``n`` (image centre c, focal length f)."""
    C = conic_direct_lm(1, 1).subs({nx: n[0], ny: n[1], nz: n[2]}, simultaneous=True)
    return observe(C, camera_matrix(f, aspect=aspect, skew=skew))


def coefficients(C: sp.Matrix) -> sp.Matrix:
    """The 6 distinct entries ``(C_00, C_01, C_02, C_11, C_12, C_22)`` of a symmetric 3x3 matrix."""
    return sp.Matrix([C[0, 0], C[0, 1], C[0, 2], C[1, 1], C[1, 2], C[2, 2]])


def circle_of_conic(C: sp.Matrix) -> tuple[sp.Expr, sp.Expr, sp.Expr]:
    """Centre ``d = -Q^-1 b`` and squared radius ``(b^T Q^-1 b - C_22) / Q_00`` of a circle matrix."""
    Qm, bv = C[:2, :2], C[:2, 2]
    d = -(Qm.inv() * bv)
    r2 = ((bv.T * Qm.inv() * bv)[0] - C[2, 2]) / Qm[0, 0]
    return sp.cancel(d[0]), sp.cancel(d[1]), sp.cancel(r2)


# --------------------------------------------------------------------------------------------------
# 1. Counting: exact rank of the Jacobian
# --------------------------------------------------------------------------------------------------

#: Intrinsic unknowns of each model (``+affine``: with aspect ratio and skew).
INTRINSICS: dict[str, tuple[sp.Symbol, ...]] = {
    "perspective": (cx, cy, f),
    "parabolic": (cx, cy, f),
    "hyperbolic": (cx, cy, g, l),
    "perspective+affine": (cx, cy, f, alpha, tau),
    "parabolic+affine": (cx, cy, f, alpha, tau),
    "hyperbolic+affine": (cx, cy, g, l, alpha, tau),
}
#: The exact intrinsic values of the counting configurations.
TRUE_INTRINSICS: dict[sp.Symbol, sp.Rational] = {
    cx: Q(3, 7),
    cy: Q(-2, 5),
    f: Q(11, 3),
    g: Q(11, 3),
    l: Q(4, 5),
    alpha: Q(9, 8),
    tau: Q(1, 10),
}


@functools.cache
def _line_jacobian(model: str) -> tuple[list[list[sp.Poly]], tuple[sp.Symbol, ...]]:
    """Jacobian of the 6 coefficients of ``s * observed conic`` against (intrinsics, a, b, s), as
    polynomials (sympy ``Poly`` arithmetic: exact, and much faster than expression trees)."""
    case, _, extra = model.partition("+")
    scale = g if case == "hyperbolic" else f
    K = camera_matrix(scale, aspect=alpha, skew=tau) if extra else camera_matrix(scale)
    C = sphere_conic(case).subs({nx: a_, ny: b_, nz: 1}, simultaneous=True)
    unknowns = (*INTRINSICS[model], a_, b_, s_)
    A = K.adjugate()
    Cp = [[sp.Poly(C[i, j], *unknowns) for j in range(3)] for i in range(3)]
    Ap = [[sp.Poly(A[i, j], *unknowns) for j in range(3)] for i in range(3)]
    zero = sp.Poly(0, *unknowns)

    def entry(i: int, j: int) -> sp.Poly:  # (adj(K)^T C adj(K))_ij
        return sum((Ap[p_][i] * Cp[p_][q_] * Ap[q_][j] for p_ in range(3) for q_ in range(3)), zero)

    sP = sp.Poly(s_, *unknowns)
    coeffs = [sP * entry(i, j) for i, j in ((0, 0), (0, 1), (0, 2), (1, 1), (1, 2), (2, 2))]
    return [[e.diff(v) for v in unknowns] for e in coeffs], unknowns


def full_jacobian(model: str, normals: Sequence[tuple[sp.Rational, sp.Rational]]) -> sp.Matrix:
    """Exact Jacobian for the lines with normals ``(a_i, b_i, 1)`` at :data:`TRUE_INTRINSICS`, scales 1.

    Columns: the intrinsics of ``model``, then ``(a_i, b_i, s_i)`` for each line; rows: the 6 conic
    coefficients of each line.
    """
    J1, unknowns = _line_jacobian(model)
    ni = len(INTRINSICS[model])
    N = len(normals)
    rows: list[list[sp.Expr]] = []
    for i, (ai, bi) in enumerate(normals):
        point = [TRUE_INTRINSICS[v] for v in unknowns[:ni]] + [sp.Rational(ai), sp.Rational(bi), sp.S.One]
        for r in range(6):
            vals = [J1[r][j](*point) for j in range(ni + 3)]
            row = vals[:ni] + [sp.S.Zero] * (3 * N)
            row[ni + 3 * i : ni + 3 * i + 3] = vals[ni:]
            rows.append(row)
    return sp.Matrix(rows)


def rank_deficits(model: str, normals: Sequence[tuple[sp.Rational, sp.Rational]]) -> tuple[int, int]:
    """(total, intrinsic) rank deficit of :func:`full_jacobian`, exactly over QQ.

    total = #unknowns - rank; intrinsic = rank of the intrinsic block of a kernel basis.
    """
    return _rank_deficits(model, tuple((sp.Rational(a), sp.Rational(b)) for a, b in normals))


@functools.cache
def _rank_deficits(model: str, normals: tuple[tuple[sp.Rational, sp.Rational], ...]) -> tuple[int, int]:
    J = full_jacobian(model, normals)
    dm = DomainMatrix.from_Matrix(J).convert_to(sp.QQ)
    total = J.shape[1] - dm.rank()
    if total == 0:
        return 0, 0
    ker = dm.nullspace().to_Matrix()  # rows span the kernel
    ni = len(INTRINSICS[model])
    intrinsic = DomainMatrix.from_Matrix(ker[:, :ni]).convert_to(sp.QQ).rank()
    return total, intrinsic


def random_normals(N: int, seed: int = SEED, great_circle: tuple[int, int, int] | None = None) -> list:
    """``N`` random rational normals ``(a, b)`` (i.e. ``n = (a, b, 1)``).

    With ``great_circle = (u, v, w)`` all normals satisfy ``u a + v b + w = 0``: they lie on the great
    circle orthogonal to ``(u, v, w)`` (the lines in space are parallel to ``(u, v, w)``, or concurrent).
    """
    rng = random.Random(seed * 1000 + N)
    out = []
    while len(out) < N:
        a = Q(rng.randint(-30, 30), rng.randint(1, 11))
        if great_circle is None:
            b = Q(rng.randint(-30, 30), rng.randint(1, 11))
        else:
            u, v, w = great_circle
            b = -(u * a + w) / Q(v)
        if (a, b) not in out:
            out.append((a, b))
    return out


def deficits_by_n(model: str, which: int, ns: Sequence[int] = NS) -> list[sp.Integer]:
    """Deficit ``which`` (0 total, 1 intrinsic) for each number of lines in ``ns``."""
    return [sp.Integer(rank_deficits(model, random_normals(N))[which]) for N in ns]


#: Degrees of freedom of one observed line image (the paper's "constraints per line").
CONIC_DOF = {"perspective": 2, "parabolic": 3, "hyperbolic": 5}


def paper_count(case: str, N: int) -> int:
    """The paper's count: ``max(0, unknowns - constraints)`` with ``#intrinsics + 2N`` unknowns and
    ``CONIC_DOF * N`` constraints (perspective: always 3 short; parabolic: ``3 - N``; hyperbolic:
    ``4 - 3N``)."""
    return max(0, len(INTRINSICS[case]) + 2 * N - CONIC_DOF[case] * N)


PAPER_WORDS = {
    "perspective": "for every line added we gain two more constraints and two more unknowns; "
    "we are always short by three equations",
    "parabolic": "for every line that we obtain we reduce the number of unknowns by one. If there are "
    "three lines, we have 9 constraints and 9 unknowns",
    "hyperbolic": "when we have two lines we have 8 unknowns and 10 constraints",
}


def _register_count(case: str) -> None:
    """The counting claims of one camera (table CASES)."""
    claim(
        f"calibration.count.{case}",
        where="Sec. 5 (counting argument)",
        statement=f"{case}: the exact rank deficit of the Jacobian of the observed line-image conics "
        f"(unknowns: "
        f"{', '.join(map(str, INTRINSICS[case]))}, 2 per normal, 1 scale per conic) for N = 1..4 "
        f"random rational lines equals the paper's count max(0, unknowns - constraints) "
        f"({PAPER_WORDS[case]})",
        relation=Relation.EQUAL,
        on=D_CONST,
        derived=lambda: deficits_by_n(case, 0),
        candidate=lambda: [sp.Integer(paper_count(case, N)) for N in NS],
        budget=60,
    )
    claim(
        f"calibration.identifiable.{case}",
        where="Sec. 5 (counting argument); Sec. 6",
        statement=f"{case}: number of intrinsic directions left free by N = 1..4 lines (the kernel of "
        f"the Jacobian "
        f"projected on the intrinsics) = the paper's count: perspective never calibrates, parabolic "
        f"from 3 lines, hyperbolic from 2",
        relation=Relation.EQUAL,
        on=D_CONST,
        derived=lambda: deficits_by_n(case, 1),
        candidate=lambda: [sp.Integer(min(len(INTRINSICS[case]), paper_count(case, N))) for N in NS],
        budget=60,
    )


for _case in CASES:
    _register_count(_case)


def structural_count(model: str, N: int) -> int:
    """Deficit implied by the structure of the observations (the lower bound the point rank meets).

    With aspect ratio and skew, all line images share their quadratic part up to scale (certified by
    ``calibration.affine.same_quadratic_part``); in the parabolic case that leaves 2 shared + 3 per line
    observables, so the deficit is ``5 + 2N - (2 + 3N) = 3 - N``: still three lines, although the naive
    count (5 constraints per ellipse) would say two.
    """
    case, _, extra = model.partition("+")
    ni = len(INTRINSICS[model])
    if not extra:
        return paper_count(case, N)
    if case == "perspective":
        return ni
    if case == "parabolic":
        return max(0, ni + 2 * N - (2 + 3 * N))
    return max(0, ni + 2 * N - 5 * N)


def _register_affine(case: str) -> None:
    """The counting claim with aspect ratio and skew of one camera (table CASES)."""
    model = f"{case}+affine"
    claim(
        f"calibration.count.{case}_affine",
        where="Sec. 5 (aspect ratio and skew)",
        statement=f"{case} with aspect ratio and skew (unknowns "
        f"{', '.join(map(str, INTRINSICS[model]))}): exact "
        f"rank deficits for N = 1..3 lines equal the structural count"
        + (
            " 3 - N (not the naive 5 + 2N - 5N: the ellipses share their shape)"
            if case == "parabolic"
            else ""
        ),
        relation=Relation.EQUAL,
        on=D_CONST,
        derived=lambda: deficits_by_n(model, 0, NS_AFFINE),
        candidate=lambda: [sp.Integer(structural_count(model, N)) for N in NS_AFFINE],
        budget=60,
    )


for _case in CASES:
    _register_affine(_case)

#: A direction (u, v, w): normals orthogonal to it (lines parallel to it, or through one point of it).
PENCIL = (2, 3, -5)
PENCIL2 = (1, -4, 2)

DEGENERATE = {
    "perspective_parallel": ("perspective", [3, 4], 3),
    "parabolic_parallel": ("parabolic", [3, 4, 5], 1),
    "hyperbolic_parallel": ("hyperbolic", [3, 4], 0),
}


def _register_degenerate(name: str, case: str, ns: list[int], expected: int) -> None:
    """One degenerate configuration (table DEGENERATE)."""
    claim(
        f"calibration.degenerate.{name}",
        where="Sec. 5 (degenerate configurations)",
        statement=f"{case}: all normals on one great circle (lines parallel, or through one point) for "
        f"N = "
        f"{', '.join(map(str, ns))}: exact rank deficit {expected} for every N"
        + (" (a parallel pencil never calibrates a parabolic camera)" if case == "parabolic" else ""),
        relation=Relation.EQUAL,
        on=D_CONST,
        derived=lambda: [
            sp.Integer(rank_deficits(case, random_normals(N, great_circle=PENCIL))[0]) for N in ns
        ],
        candidate=lambda: [sp.Integer(expected)] * len(ns),
        budget=60,
    )


for _name, (_case, _ns, _expected) in DEGENERATE.items():
    _register_degenerate(_name, _case, _ns, _expected)


def two_pencils(n1: int, n2: int) -> list:
    """``n1`` normals orthogonal to :data:`PENCIL` and ``n2`` orthogonal to :data:`PENCIL2` (a grid)."""
    return random_normals(n1, great_circle=PENCIL) + random_normals(n2, seed=SEED + 1, great_circle=PENCIL2)


claim(
    "calibration.degenerate.parabolic_two_pencils",
    where="Sec. 5 (two sets of parallel lines; Fig. 10)",
    statement="parabolic: two parallel pencils (2 + 1, 2 + 2 and 3 + 3 lines, as on a planar grid) "
    "calibrate: exact "
    "rank deficit 0",
    relation=Relation.EQUAL,
    on=D_CONST,
    derived=lambda: [
        sp.Integer(rank_deficits("parabolic", two_pencils(*nn))[0]) for nn in ((2, 1), (2, 2), (3, 3))
    ],
    candidate=lambda: [sp.Integer(0)] * 3,
)

# Structural lower bounds -----------------------------------------------------------------------------


def _perspective_shifted() -> sp.Matrix:
    """Observed perspective line image under K' of the normal n' = D K'^T K^-T D n (D = diag(1,1,-1))."""
    K, Kp = camera_matrix(f), camera_matrix(fp, cxp, cyp)
    D = sp.diag(1, 1, -1)
    n_new = (D * Kp.T * K.inv().T * D * sp.Matrix([nx, ny, nz])).applyfunc(sp.cancel)
    C = conic_direct_lm(0, 1).subs({nx: n_new[0], ny: n_new[1], nz: n_new[2]}, simultaneous=True)
    return observe(C, Kp)


claim(
    "calibration.count.perspective_symmetry",
    where="Sec. 5 (perspective: always short by three)",
    statement="for any two perspective cameras K, K' (centre, focal length) and any normal n, the normal "
    "n' = D K'^T K^-T D n (D = diag(1, 1, -1)) has the same observed line under K' as n under K: a "
    "3-parameter family of exact symmetries, so the rank deficit is >= 3 for every configuration",
    relation=Relation.PROPORTIONAL,
    on=D_PER_SYM,
    derived=lambda: coefficients(_perspective_shifted()),
    candidate=lambda: coefficients(observe(conic_direct_lm(0, 1), camera_matrix(f))),
)

# --------------------------------------------------------------------------------------------------
# 2. Fig. 9: the sphere through (c_x, c_y, 2f)
# --------------------------------------------------------------------------------------------------


def circle_centre_formula() -> tuple[sp.Expr, sp.Expr, sp.Expr]:
    """``d = c - 2f (n_x, n_y)/n_z`` and ``r^2 = 4 f^2 / n_z^2``."""
    return cx - 2 * f * nx / nz, cy - 2 * f * ny / nz, 4 * f**2 / nz**2


claim(
    "calibration.parabolic.circle",
    where="Sec. 5 (the projection of any line is a circle); Sec. 3.2",
    statement="the observed parabolic line image of the normal n is the circle with centre d = c - 2f "
    "(n_x, n_y)/n_z "
    "and radius^2 = 4 f^2 / n_z^2 (so the circle centre is c plus 2f times the central projection of -n: "
    "the paper's rectification remark)",
    relation=Relation.PROPORTIONAL,
    on=D_PAR,
    derived=lambda: coefficients(parabolic_observed()),
    candidate=lambda: coefficients(circle_matrix(*circle_centre_formula())),
)


@quantity(
    "calibration.horizon_radius",
    "Sec. 5 (fronto-parallel horizon)",
    "radius of the fronto-parallel horizon (image of the equator, n = e_z) of the parabolic mirror of "
    "Theorem 1 with focal length f (l = 1, m = 2f - 1), unit orthographic scale",
    Relation.EQUAL,
    domain("parabolic focal length", FOCAL),
)
def horizon_radius() -> sp.Expr:
    ll, mm = sphere_parameters("parabolic")
    C = conic_direct_lm(ll, mm.subs(p, f)).subs({nx: 0, ny: 0, nz: 1})
    _, _, r2 = circle_of_conic(C)
    return sp.sqrt(sp.factor(r2))


claim(
    "calibration.parabolic.horizon_2f",
    where="Sec. 5 (points a distance 2f from the image center); Sec. 2 (circle of radius twice the focal "
    "length)",
    statement="the fronto-parallel horizon of the parabolic mirror with focal length f has radius 2f",
    relation=Relation.EQUAL,
    on=domain("parabolic focal length", FOCAL),
    derived=horizon_radius,
    candidate=lambda: 2 * f,
)


def _two_f_pixels() -> sp.Expr:
    ll, mm = sphere_parameters("parabolic")
    C = observe(conic_direct_lm(ll, mm), camera_matrix(k)).subs({nx: 0, ny: 0, nz: 1})
    dd = circle_of_conic(C)
    return sp.sqrt(sp.factor(dd[2]))


claim(
    "calibration.parabolic.two_f",
    where="Sec. 5 (which constant is 2f)",
    statement="for the parabolic mirror of Theorem 1 (focal length p: l = 1, m = 2p - 1) and an "
    "orthographic camera "
    "of pixel scale k, the horizon radius in pixels, k (l + m) / l, is 2 p k: the paper's f is p k",
    relation=Relation.EQUAL,
    on=D_TWO_F,
    derived=_two_f_pixels,
    candidate=lambda: 2 * p * k,
)

claim(
    "calibration.parabolic.horizon_antipodal",
    where="Sec. 5 (the image circle intersects the fronto-parallel horizon ... distance 2f)",
    statement="every observed parabolic line image passes through c +- 2f (n_y, -n_x)/sqrt(n_x^2 + n_y^2): "
    "two "
    "antipodal points of the horizon (centre c, radius 2f)",
    relation=Relation.EQUAL,
    on=D_PAR,
    derived=lambda: [
        sp.factor(
            (
                sp.Matrix(
                    [
                        cx + e * 2 * f * ny / sp.sqrt(nx**2 + ny**2),
                        cy - e * 2 * f * nx / sp.sqrt(nx**2 + ny**2),
                        1,
                    ]
                ).T
                * parabolic_observed()
                * sp.Matrix(
                    [
                        cx + e * 2 * f * ny / sp.sqrt(nx**2 + ny**2),
                        cy - e * 2 * f * nx / sp.sqrt(nx**2 + ny**2),
                        1,
                    ]
                )
            )[0]
        )
        for e in (1, -1)
    ],
    candidate=lambda: [0, 0],
)


def _sphere_residual() -> sp.Expr:
    ddx, ddy, r2 = circle_of_conic(parabolic_observed())
    return sp.cancel((cx - ddx) ** 2 + (cy - ddy) ** 2 + (2 * f) ** 2 - r2)


claim(
    "calibration.parabolic.sphere_fig9",
    where="Sec. 5, Fig. 9",
    statement="the sphere whose equator is a parabolic line image (centre d, radius r, read off the "
    "observed conic) "
    "contains (c_x, c_y, 2f): |c - d|^2 + (2f)^2 - r^2 = 0 (equivalently, the power of c with respect to "
    "every line image is -4f^2)",
    relation=Relation.EQUAL,
    on=D_PAR,
    derived=_sphere_residual,
    candidate=lambda: 0,
)


@quantity(
    "calibration.sphere_point",
    "Sec. 5, Fig. 9",
    "the point above the image centre on the sphere whose equator is a parabolic line image: "
    "(c_x, c_y, sqrt(r^2 - |c - d|^2))",
    Relation.EQUAL,
    D_PAR,
)
def sphere_point() -> sp.Matrix:
    ddx, ddy, r2 = circle_of_conic(parabolic_observed())
    h2 = sp.factor(sp.cancel(r2 - (cx - ddx) ** 2 - (cy - ddy) ** 2).subs(nz**2, 1 - nx**2 - ny**2))
    return sp.Matrix([cx, cy, sp.sqrt(h2)])


claim(
    "calibration.parabolic.sphere_point",
    where="Sec. 5, Fig. 9",
    statement="the point of the sphere above the image centre is (c_x, c_y, 2f)",
    relation=Relation.EQUAL,
    on=D_PAR,
    derived=sphere_point,
    candidate=lambda: sp.Matrix([cx, cy, 2 * f]),
)


def _converse() -> sp.Matrix:
    n = ((cx - dx) / (2 * f), (cy - dy) / (2 * f), 1)
    return parabolic_observed(n)


claim(
    "calibration.parabolic.converse",
    where="Sec. 5 (Fig. 9, converse)",
    statement="conversely, for any circle (d, r) and any (c, f) on its sphere (r^2 = |c - d|^2 + 4f^2), "
    "the circle is "
    "the line image of n = ((c - d)/(2f), 1) under (c, f): the calibrations consistent with exact circles "
    "are exactly the common points of their spheres",
    relation=Relation.PROPORTIONAL,
    on=D_CONVERSE,
    derived=lambda: coefficients(_converse()),
    candidate=lambda: coefficients(circle_matrix(dx, dy, (cx - dx) ** 2 + (cy - dy) ** 2 + 4 * f**2)),
)

# --------------------------------------------------------------------------------------------------
# 3. Eq. (4): a linear least-squares problem in (c_x, c_y, u), u = |c|^2 + 4 f^2
# --------------------------------------------------------------------------------------------------

NC = 3
DXS, DYS, RS = S.dxs, S.dys, S.rs  # d_x^i, d_y^i, r_i (LaTeX d_{x1}, d_{y1}, r_1)
PXS = sp.symbols(f"p_x1:{NC + 1}", real=True)
PYS = sp.symbols(f"p_y1:{NC + 1}", real=True)
u_ = sp.Symbol("u", real=True)

CIRCLES3 = Factor(
    (*DXS, *DYS, *RS),
    lambda rng: {
        **{s: rational_between(rng, -5, 5) for s in (*DXS, *DYS)},
        **{s: rational_between(rng, 0.1, 6) for s in RS},
    },
    "d_i real, r_i > 0",
)
D_CIRCLES = domain(
    "three circles, image centre, focal length",
    CIRCLES3,
    CENTRE,
    FOCAL,
    Factor((u_,), lambda rng: {u_: rational_between(rng, 0, 9)}, "u real"),
)
D_LINES3 = domain(
    "three normals (p_i, 1), image centre, focal length",
    Factor(
        (*PXS, *PYS),
        lambda rng: {s: rational_between(rng, -3, 3) for s in (*PXS, *PYS)},
        "p_i real (normal (p_i, 1))",
    ),
    CENTRE,
    FOCAL,
)


def eq4_objective(ddx: Sequence[sp.Expr], ddy: Sequence[sp.Expr], rr2: Sequence[sp.Expr]) -> sp.Expr:
    """Eq. (4) as printed: ``sum_i ((d_x^i - c_x)^2 + (d_y^i - c_y)^2 + 4 f^2 - r_i^2)^2``."""
    return sum(((ddx[i] - cx) ** 2 + (ddy[i] - cy) ** 2 + 4 * f**2 - rr2[i]) ** 2 for i in range(len(ddx)))


def eq4_system(
    ddx: Sequence[sp.Expr], ddy: Sequence[sp.Expr], rr2: Sequence[sp.Expr]
) -> tuple[sp.Matrix, sp.Matrix]:
    """``A`` (rows ``(-2 d_x^i, -2 d_y^i, 1)``) and ``b`` (``r_i^2 - |d_i|^2``) of ``A (c_x, c_y, u) = b``."""
    A = sp.Matrix([[-2 * ddx[i], -2 * ddy[i], 1] for i in range(len(ddx))])
    b = sp.Matrix([rr2[i] - ddx[i] ** 2 - ddy[i] ** 2 for i in range(len(ddx))])
    return A, b


def _eq4_as_lsq() -> tuple[sp.Expr, sp.Expr]:
    A, b = eq4_system(DXS, DYS, [r**2 for r in RS])
    x = sp.Matrix([cx, cy, cx**2 + cy**2 + 4 * f**2])
    res = A * x - b
    return eq4_objective(DXS, DYS, [r**2 for r in RS]), (res.T * res)[0]


claim(
    "calibration.eq4.linear",
    where="Sec. 5, Eq. (4)",
    statement="Eq. (4) (3 circles) equals |A x - b|^2 with rows A_i = (-2 d_x^i, -2 d_y^i, 1), b_i = r_i^2 "
    "- |d_i|^2 "
    "and x = (c_x, c_y, u), u = c_x^2 + c_y^2 + 4 f^2: a linear least-squares problem in (c_x, c_y, u)",
    relation=Relation.EQUAL,
    on=D_CIRCLES,
    derived=lambda: sp.expand(_eq4_as_lsq()[0]),
    candidate=lambda: sp.expand(_eq4_as_lsq()[1]),
)


def _eq4_gradients() -> tuple[list[sp.Expr], list[sp.Expr]]:
    """Gradient of Eq. (4) in (c_x, c_y, f), and the chain rule through 2 A^T (A x - b) at u(c, f)."""
    rr2 = [r**2 for r in RS]
    E = eq4_objective(DXS, DYS, rr2)
    A, b = eq4_system(DXS, DYS, rr2)
    G = (A * sp.Matrix([cx, cy, u_]) - b).applyfunc(lambda e: e)
    normal = 2 * A.T * G  # gradient of |A x - b|^2 in (c_x, c_y, u): the normal equations are normal = 0
    u_of = cx**2 + cy**2 + 4 * f**2
    M = sp.Matrix(
        [[1, 0, 2 * cx], [0, 1, 2 * cy], [0, 0, 8 * f]]
    )  # d(c_x, c_y, u)/d(c_x, c_y, f), transposed
    chain = (M * normal).subs(u_, u_of)
    grad = [sp.diff(E, v) for v in (cx, cy, f)]
    return [sp.expand(e) for e in grad], [sp.expand(e) for e in chain]


claim(
    "calibration.eq4.normal_equations",
    where="Sec. 5, Eq. (4)",
    statement="grad_(c_x, c_y, f) Eq. (4) = M (2 A^T (A x - b)) at u = |c|^2 + 4 f^2, M = "
    "[[1,0,2c_x],[0,1,2c_y],"
    "[0,0,8f]] invertible for f != 0: the minimisers of Eq. (4) with f > 0 are the solutions of the "
    "normal equations A^T A x = A^T b with u > |c|^2, and f = sqrt(u - |c|^2)/2",
    relation=Relation.EQUAL,
    on=D_CIRCLES,
    derived=lambda: _eq4_gradients()[0],
    candidate=lambda: _eq4_gradients()[1],
)


def exact_circles(ps: Sequence[tuple[sp.Expr, sp.Expr]]) -> tuple[list, list, list]:
    """Exact circle data of the lines with normals (p_x, p_y, 1) (claim calibration.parabolic.circle)."""
    ddx = [cx - 2 * f * px for px, _ in ps]
    ddy = [cy - 2 * f * py for _, py in ps]
    rr2 = [4 * f**2 * (1 + px**2 + py**2) for px, py in ps]
    return ddx, ddy, rr2


def eq4_normal_solution(ddx: Sequence[sp.Expr], ddy: Sequence[sp.Expr], rr2: Sequence[sp.Expr]) -> sp.Matrix:
    """``x = (c_x, c_y, u)`` solving the normal equations ``A^T A x = A^T b``."""
    A, b = eq4_system(ddx, ddy, rr2)
    # fraction-free solve of the normal equations over the polynomial ring of the data
    AtA, Atb = DomainMatrix.from_Matrix(A.T * A), DomainMatrix.from_Matrix(A.T * b)
    dom = AtA.domain.unify(Atb.domain)
    num, den = AtA.convert_to(dom).solve_den(Atb.convert_to(dom), method="charpoly")
    return num.to_Matrix().applyfunc(lambda e: sp.cancel(e / dom.to_sympy(den)))


def eq4_closed_form(ddx: Sequence[sp.Expr], ddy: Sequence[sp.Expr], rr2: Sequence[sp.Expr]) -> sp.Matrix:
    """``(c_x, c_y, f)`` from the normal equations ``A^T A x = A^T b``, ``f = sqrt(u - |c|^2)/2``."""
    x = eq4_normal_solution(ddx, ddy, rr2)
    return sp.Matrix([x[0], x[1], sp.sqrt(sp.factor(sp.cancel(x[2] - x[0] ** 2 - x[1] ** 2))) / 2])


claim(
    "calibration.eq4.recovers",
    where="Sec. 5, Eq. (4) (three spheres give (c_x, c_y, f))",
    statement="from the exact circles of 3 lines in general position (normals (p_i, 1)), the solution of "
    "the normal "
    "equations of Eq. (4) is exactly (c_x, c_y, f)",
    relation=Relation.EQUAL,
    on=D_LINES3,
    derived=lambda: eq4_closed_form(*exact_circles(list(zip(PXS, PYS, strict=True)))),
    candidate=lambda: sp.Matrix([cx, cy, f]),
)


# Eq. (4) for any number of circles: the normal equations in centred moments.
# One circle, centred on the mean of the centres: (e_x, e_y) = d - mean(d), radius r.
EX, EY, RC = sp.symbols("e_x e_y r", real=True)
MEAN = sp.symbols("mean_x mean_y", real=True)
N_CIRCLES = sp.Symbol("n_circles", positive=True)
#: the sums over the circles (symbol, per-circle term); b = r^2 - |e|^2 is the right-hand side of a row
EQ4_SUMS = (
    (sp.Symbol("S_xx", real=True), EX**2),
    (sp.Symbol("S_xy", real=True), EX * EY),
    (sp.Symbol("S_yy", real=True), EY**2),
    (sp.Symbol("T_x", real=True), EX * (RC**2 - EX**2 - EY**2)),
    (sp.Symbol("T_y", real=True), EY * (RC**2 - EX**2 - EY**2)),
    (sp.Symbol("B_sum", real=True), RC**2 - EX**2 - EY**2),
)


def _as_moments(entry: sp.Expr) -> sp.Expr:
    """sum_i entry(e_i, r_i) in the moments: ``entry`` written in the span of the per-circle terms, 1
    (summing to n) and e_x, e_y (summing to 0 after centring); an entry outside the span is an error."""
    basis = [t for _, t in EQ4_SUMS] + [sp.S.One, EX, EY]
    sums = [sym for sym, _ in EQ4_SUMS] + [N_CIRCLES, sp.S.Zero, sp.S.Zero]
    coeffs = sp.symbols(f"k_0:{len(basis)}")
    gens = (EX, EY, RC)
    eqs = sp.Poly(sp.expand(entry - sum(c * t for c, t in zip(coeffs, basis, strict=True))), *gens).coeffs()
    sol = sp.solve(eqs, coeffs, dict=True)
    if len(sol) != 1:
        raise AssertionError(f"{entry} is not a combination of the Eq. (4) moments")
    return sp.expand(sum(sol[0].get(c, 0) * m for c, m in zip(coeffs, sums, strict=True)))


@functools.cache
def eq4_moment_solution() -> tuple[sp.Expr, sp.Expr, sp.Expr]:
    """``(c_x, c_y, u)`` minimising Eq. (4) over any number of circles, in the centred moments.

    Rows ``a_i = (-2 e_x, -2 e_y, 1)``, right-hand sides ``b_i = r_i^2 - |e_i|^2`` of Eq. (4) in centred
    coordinates (a translation of the data translates ``c`` and leaves ``f``: claim
    ``calibration.eq4.translation``); ``A^T A = sum a_i a_i^T`` and ``A^T b = sum a_i b_i`` are mapped to
    the moments; the 3x3 normal equations are solved. The centre is ``mean + (c_x, c_y)``,
    ``f = sqrt(u - c_x^2 - c_y^2)/2``.
    """
    A, b = eq4_system([EX], [EY], [RC**2])
    a = A.row(0).T
    AtA = (a * a.T).applyfunc(_as_moments)
    Atb = (a * b[0]).applyfunc(_as_moments)
    X = sp.symbols("X_0:3")
    sol = sp.solve(list(AtA * sp.Matrix(X) - Atb), X, dict=True)
    if len(sol) != 1:
        raise AssertionError(f"normal equations of Eq. (4): expected one solution, got {sol}")
    return tuple(sp.factor(sol[0][x]) for x in X)


def moments_of(ddx: Sequence[sp.Expr], ddy: Sequence[sp.Expr], rr2: Sequence[sp.Expr]) -> dict:
    """The centred moments (and means, count) of explicit circle data."""
    n = len(ddx)
    mx, my = sum(ddx) / n, sum(ddy) / n
    out: dict[sp.Symbol, sp.Expr] = {N_CIRCLES: sp.Integer(n), MEAN[0]: mx, MEAN[1]: my}
    for sym, term in EQ4_SUMS:
        out[sym] = sum(term.subs({EX: ddx[i] - mx, EY: ddy[i] - my, RC**2: rr2[i]}) for i in range(n))
    return out


D_THREE_CIRCLES = domain("three circles (centres not collinear)", CIRCLES3)


@quantity(
    "calibration.eq4.solution",
    "Sec. 5, Eq. (4)",
    "the minimiser (c_x, c_y, f) of Eq. (4) for three circles (d_x^i, d_y^i, r_i), written d_{x1}, d_{y1}, "
    "r_1, ...: the normal equations solved, f = sqrt(u - |c|^2)/2",
    Relation.EQUAL,
    D_THREE_CIRCLES,
)
def eq4_solution() -> sp.Matrix:
    return eq4_closed_form(DXS, DYS, [r**2 for r in RS])


@quantity(
    "calibration.eq4.linear_solution",
    "Sec. 5, Eq. (4)",
    "the solution (c_x, c_y, u) of Eq. (4)'s linear least-squares problem for three circles, u = |c|^2 + "
    "4 f^2 (d_{x1}, d_{y1}, r_1, ...)",
    Relation.EQUAL,
    D_THREE_CIRCLES,
)
def eq4_linear_solution() -> sp.Matrix:
    return eq4_normal_solution(DXS, DYS, [r**2 for r in RS]).applyfunc(sp.factor)


def _moment_form_on_exact_circles() -> tuple[sp.Matrix, sp.Matrix]:
    cxm, cym, u = eq4_moment_solution()
    sub = moments_of(*exact_circles(list(zip(PXS, PYS, strict=True))))
    got = sp.Matrix([(MEAN[0] + cxm).subs(sub), (MEAN[1] + cym).subs(sub), u.subs(sub)])
    # u = |c'|^2 + 4 f^2 with c' = c - mean: with the first two rows, f^2 = (u - |c'|^2)/4
    want = sp.Matrix([cx, cy, (cx - sub[MEAN[0]]) ** 2 + (cy - sub[MEAN[1]]) ** 2 + 4 * f**2])
    return got, want


claim(
    "calibration.eq4.moments",
    where="Sec. 5, Eq. (4) (any number of circles)",
    statement="the normal equations of Eq. (4) in the centred moments S_xx, S_xy, S_yy, T_x, T_y, B of n "
    "circles, "
    "solved for (c'_x, c'_y, u): on the exact circles of 3 lines, mean + c' is the image centre and "
    "u = |c'|^2 + 4 f^2 (so f = sqrt(u - |c'|^2)/2)",
    relation=Relation.EQUAL,
    on=D_LINES3,
    derived=lambda: _moment_form_on_exact_circles()[0],
    candidate=lambda: _moment_form_on_exact_circles()[1],
)


def _translated_objective() -> tuple[sp.Expr, sp.Expr]:
    tx, ty = MEAN
    rr2 = [r**2 for r in RS]
    moved = eq4_objective([d - tx for d in DXS], [d - ty for d in DYS], rr2).subs(
        {cx: cx - tx, cy: cy - ty}, simultaneous=True
    )
    return sp.expand(moved), sp.expand(eq4_objective(DXS, DYS, rr2))


claim(
    "calibration.eq4.translation",
    where="Sec. 5, Eq. (4)",
    statement="Eq. (4) is invariant under translating the circle centres and the image centre together (so "
    "it may "
    "be solved in coordinates centred on the mean of the circle centres)",
    relation=Relation.EQUAL,
    on=domain(
        "three circles, image centre, a translation",
        CIRCLES3,
        CENTRE,
        FOCAL,
        Factor(
            MEAN,
            lambda rng: {MEAN[0]: rational_between(rng, -5, 5), MEAN[1]: rational_between(rng, -5, 5)},
            "t real",
        ),
    ),
    derived=lambda: _translated_objective()[0],
    candidate=lambda: _translated_objective()[1],
)


def _three_sphere_points() -> tuple[sp.Matrix, sp.Matrix]:
    X, Y = sp.symbols("X Y", real=True)
    ddx, ddy, rr2 = exact_circles(list(zip(PXS, PYS, strict=True)))
    sph = [(X - ddx[i]) ** 2 + (Y - ddy[i]) ** 2 - rr2[i] for i in range(3)]  # + Z^2 = 0
    sol = sp.solve([sp.expand(sph[0] - sph[1]), sp.expand(sph[0] - sph[2])], [X, Y], dict=True)
    if len(sol) != 1:
        raise AssertionError(f"radical axes: expected one point, got {sol}")
    Xs, Ys = sp.cancel(sol[0][X]), sp.cancel(sol[0][Y])
    Z = sp.sqrt(sp.factor(sp.cancel(-sph[0].subs({X: Xs, Y: Ys}))))
    return sp.Matrix([Xs, Ys, Z, 1]), sp.Matrix([Xs, Ys, -Z, 1])


claim(
    "calibration.parabolic.three_spheres",
    where="Sec. 5 (the intersection of three spheres produces the points (c_x, c_y, +-2f)); Fig. 9 right",
    statement="the three spheres of 3 lines in general position meet exactly in the two points (c_x, c_y, "
    "+-2f) "
    "(homogeneous (X, Y, Z, 1))",
    relation=Relation.SAME_PAIR,
    on=D_LINES3,
    derived=_three_sphere_points,
    candidate=lambda: (sp.Matrix([cx, cy, 2 * f, 1]), sp.Matrix([cx, cy, -2 * f, 1])),
)

N1 = sp.symbols("n_1x n_1y n_1z", real=True)
N2 = sp.symbols("n_2x n_2y n_2z", real=True)
N3 = sp.symbols("n_3x n_3y n_3z", real=True)


def _unit_factor(sx: sp.Symbol, sy: sp.Symbol, sz: sp.Symbol) -> Factor:
    return Factor(
        (sz, sx, sy),
        lambda rng: rational_unit(rng, sx, sy, sz),
        f"|{sx}, {sy}, {sz}| = 1",
        relations=(sx**2 + sy**2 + sz**2 - 1,),
    )


D_THREE_UNIT = domain(
    "three unit normals, image centre, focal length", *(_unit_factor(*n) for n in (N1, N2, N3)), CENTRE, FOCAL
)


def _eq4_det() -> sp.Expr:
    ps = [(n[0] / n[2], n[1] / n[2]) for n in (N1, N2, N3)]
    A, _ = eq4_system(*exact_circles(ps))
    return sp.factor(A.det())


claim(
    "calibration.eq4.det",
    where="Sec. 5, Eq. (4) (when the three spheres meet in one point)",
    statement="det A = 16 f^2 det[n_1; n_2; n_3] / (n_1z n_2z n_3z): Eq. (4) determines (c_x, c_y, f) iff "
    "the circle "
    "centres are not collinear iff the normals are not on one great circle (the lines are neither parallel "
    "nor concurrent)",
    relation=Relation.EQUAL,
    on=D_THREE_UNIT,
    derived=_eq4_det,
    candidate=lambda: 16 * f**2 * sp.Matrix([N1, N2, N3]).det() / (N1[2] * N2[2] * N3[2]),
)


def _two_circles_det() -> sp.Expr:
    A, _ = eq4_system(DXS[:2], DYS[:2], [r**2 for r in RS[:2]])
    return sp.expand((A.T * A).det())


claim(
    "calibration.eq4.two_circles_singular",
    where="Sec. 5 (two spheres give only the circle within which the point lies)",
    statement="with two circles the normal matrix A^T A of Eq. (4) is singular: det(A^T A) = 0",
    relation=Relation.EQUAL,
    on=D_CIRCLES,
    derived=_two_circles_det,
    candidate=lambda: 0,
)


def _two_circles_rank() -> list[sp.Integer]:
    vals = {cx: TRUE_INTRINSICS[cx], cy: TRUE_INTRINSICS[cy], f: TRUE_INTRINSICS[f]}
    ps = random_normals(2)
    A, b = eq4_system(*[[e.xreplace(vals) for e in col] for col in exact_circles(ps)])
    aug = A.row_join(b)
    return [sp.Integer(A.rank()), sp.Integer((A.T * A).rank()), sp.Integer(aug.rank())]


claim(
    "calibration.eq4.two_circles_rank",
    where="Sec. 5 (fewer than three spheres)",
    statement="for two exact circles (random rational lines) rank A = rank A^T A = rank [A | b] = 2: the "
    "consistent "
    "(c_x, c_y, u) form a line, i.e. (with calibration.parabolic.converse) a one-parameter family of exact "
    "calibrations (an arc of the circle where the two spheres meet)",
    relation=Relation.EQUAL,
    on=D_CONST,
    derived=_two_circles_rank,
    candidate=lambda: [sp.Integer(2)] * 3,
)

# --------------------------------------------------------------------------------------------------
# 4. Aspect ratio and skew (parabolic)
# --------------------------------------------------------------------------------------------------

L_AFF = sp.Matrix([[1, tau], [0, alpha]])  # linear part of K / f


claim(
    "calibration.affine.same_quadratic_part",
    where="Sec. 5 (line images are ellipses with the same aspect ratio)",
    statement="with aspect ratio alpha and skew tau, the quadratic part of every observed parabolic line "
    "image is "
    "proportional to L^-T L^-1, L = [[1, tau], [0, alpha]]: the same ellipse shape for all lines",
    relation=Relation.PROPORTIONAL,
    on=D_PAR_AFF,
    derived=lambda: parabolic_observed(aspect=alpha, skew=tau)[:2, :2],
    candidate=lambda: (L_AFF.inv().T * L_AFF.inv()).applyfunc(sp.cancel),
)


def _aspect_from_one_line() -> list[sp.Expr]:
    Qm = parabolic_observed(aspect=alpha, skew=tau)[:2, :2]
    return [sp.cancel(Qm[0, 0] ** 2 / Qm.det()), sp.cancel(-Qm[0, 1] / Qm[0, 0])]


claim(
    "calibration.affine.from_one_line",
    where="Sec. 5 (aspect ratio and skew)",
    statement="any single exact line image gives the aspect ratio and skew: alpha^2 = Q_00^2 / det Q and "
    "tau / alpha = -Q_01 / Q_00 (Q the quadratic part of the observed conic)",
    relation=Relation.EQUAL,
    on=D_PAR_AFF,
    derived=_aspect_from_one_line,
    candidate=lambda: [alpha**2, tau / alpha],
)


def _restorers() -> tuple[sp.Matrix, sp.Matrix]:
    """Upper-triangular B = [[1, sigma], [0, beta]] with B^-T Q B^-1 proportional to I."""
    sigma, beta = sp.symbols("sigma beta", real=True)
    B = sp.Matrix([[1, sigma], [0, beta]])
    Qm = L_AFF.inv().T * L_AFF.inv()
    Bi = B.inv()
    W = (Bi.T * Qm * Bi).applyfunc(sp.cancel)
    eqs = [sp.numer(sp.together(W[0, 1])), sp.numer(sp.together(W[0, 0] - W[1, 1]))]
    sols = sp.solve(eqs, [sigma, beta], dict=True)
    sols = [s for s in sols if s[beta] != 0]
    if len(sols) != 2:
        raise AssertionError(f"expected two restorers (beta = +-1/alpha), got {sols}")
    return tuple(sp.Matrix([s[sigma], s[beta], 1]) for s in sols)  # type: ignore[return-value]


D_ASPECT = domain(
    "aspect ratio, skew",
    Factor(
        (S.alpha, S.tau),
        lambda rng: {S.alpha: rational_between(rng, 0.2, 3), S.tau: rational_between(rng, -1, 1)},
        "alpha > 0, tau real",
        positive=(S.alpha,),
    ),
)


@quantity(
    "calibration.affine.restorer",
    "Sec. 5 (a single linear transformation, modulo scale, restores circles)",
    "the linear map q -> B q of aspect-skew form B = [[1, sigma], [0, beta]], beta > 0, that makes every "
    "parabolic line image a circle again, for aspect ratio alpha and skew tau (2x2, up to scale)",
    Relation.PROPORTIONAL,
    D_ASPECT,
)
def restorer() -> sp.Matrix:
    (sol,) = [v for v in _restorers() if v[1].subs({alpha: 2, tau: 0}) > 0]
    B = sp.Matrix([[1, sol[0]], [0, sol[1]]])
    return B.xreplace({alpha: S.alpha, tau: S.tau})


claim(
    "calibration.affine.restorer_upper_triangular",
    where="Sec. 5 (a single linear transformation, modulo scale, restores circles)",
    statement="the linear maps q -> B q of aspect-skew form, B = [[1, sigma], [0, beta]] (modulo scale), "
    "that make "
    "every line image a circle are exactly sigma = -tau/alpha, beta = +-1/alpha: B = L^-1 (beta > 0) or "
    "its reflection; unique with a positive diagonal",
    relation=Relation.SAME_PAIR,
    on=D_AFF,
    derived=_restorers,
    candidate=lambda: (sp.Matrix([-tau / alpha, 1 / alpha, 1]), sp.Matrix([-tau / alpha, -1 / alpha, 1])),
)

ROT = sp.Matrix([[Q(3, 5), -Q(4, 5)], [Q(4, 5), Q(3, 5)]])


def _restores(B: sp.Matrix) -> sp.Matrix:
    """``B^-T Q B^-1`` for the common quadratic part ``Q = L^-T L^-1``: a multiple of I iff B restores."""
    Bi = B.inv()
    return (Bi.T * (L_AFF.inv().T * L_AFF.inv()) * Bi).applyfunc(sp.cancel)


claim(
    "calibration.affine.rotated_restorer",
    where="Sec. 5 (aspect ratio and skew)",
    statement="B = R L^-1 with a rotation R (cos 3/5, sin 4/5) also maps every line image to a circle: "
    "B^-T Q B^-1 = I",
    relation=Relation.EQUAL,
    on=D_AFF,
    derived=lambda: _restores(ROT * L_AFF.inv()),
    candidate=lambda: sp.eye(2),
)

claim(
    "calibration.affine.unique_modulo_scale_literal",
    where="Sec. 5 ('There is a single linear transformation, modulo scale, which transforms this distorted "
    "image to one in which line images are again circles')",
    statement="literal reading: every circle-restoring linear map is a multiple of L^-1. Expected to FAIL: "
    "R L^-1 "
    "(calibration.affine.rotated_restorer) restores too; the map is unique modulo similarity, or unique "
    "among aspect-skew (upper-triangular) maps (calibration.affine.restorer_upper_triangular)",
    relation=Relation.PROPORTIONAL,
    on=D_AFF,
    derived=lambda: ROT * L_AFF.inv(),
    candidate=lambda: L_AFF.inv(),
)

# --------------------------------------------------------------------------------------------------
# 5. Hyperbolic / elliptic: closed forms behind the initialisation of proofs.witnesses.calibrate
# --------------------------------------------------------------------------------------------------


def hyperbolic_axis_frame() -> tuple[sp.Expr, sp.Expr, sp.Expr]:
    """For ``n = (n_x, 0, n_z)``, the observed conic (centre 0, scale g) in its axis frame: the centre
    offset ``delta`` along the x axis and the signed squared semi-axes ``A2`` (along the centre line) and
    ``B2`` (across)."""
    C = observe(conic_direct_lm(l, 1 - l).subs(ny, 0), camera_matrix(g, 0, 0))
    if sp.expand(C[0, 1]) != 0 or sp.expand(C[1, 2]) != 0:
        raise AssertionError("conic not symmetric about the x axis")
    delta = sp.cancel(-C[0, 2] / C[0, 0])
    gamma = sp.cancel(C[2, 2] - C[0, 2] ** 2 / C[0, 0])
    return delta, sp.cancel(-gamma / C[0, 0]), sp.cancel(-gamma / C[1, 1])


def _chord() -> sp.Expr:
    delta, A2, B2 = hyperbolic_axis_frame()
    return sp.cancel(B2 * (1 - delta**2 / A2))


claim(
    "calibration.hyperbolic.horizon_chord",
    where="Sec. 3.2 (line images meet the horizon antipodally), used for calibration",
    statement="in the axis frame of a line image (centre offset delta from c, signed squared semi-axes A2 "
    "along the "
    "centre line, B2 across), the horizon radius satisfies R^2 = B2 (1 - delta^2 / A2) = (g / l)^2",
    relation=Relation.EQUAL,
    on=D_HYP_MER,
    derived=_chord,
    candidate=lambda: g**2 / l**2,
)


def _l_from_one_conic() -> list[sp.Expr]:
    delta, A2, B2 = hyperbolic_axis_frame()
    R2 = g**2 / l**2
    l2 = sp.cancel((B2**2 - R2 * A2) / (B2 * (B2 - R2)))
    return [l2, sp.cancel(l2 - g**2 / B2)]


claim(
    "calibration.hyperbolic.l_from_one_conic",
    where="Sec. 5 (hyperbolic calibration; not in the paper)",
    statement="given c and the horizon radius R, one line image gives l^2 = (B2^2 - R^2 A2) / (B2 (B2 - "
    "R^2)) and "
    "n_x^2 + n_y^2 = l^2 - g^2 / B2 (g = l R)",
    relation=Relation.EQUAL,
    on=D_HYP_MER,
    derived=_l_from_one_conic,
    candidate=lambda: [l**2, nx**2],
)


__all__: list[str] = [
    "CASES",
    "INTRINSICS",
    "TRUE_INTRINSICS",
    "camera_matrix",
    "circle_of_conic",
    "coefficients",
    "eq4_closed_form",
    "eq4_objective",
    "eq4_system",
    "exact_circles",
    "full_jacobian",
    "observe",
    "paper_count",
    "parabolic_observed",
    "random_normals",
    "rank_deficits",
    "sphere_conic",
    "structural_count",
]
