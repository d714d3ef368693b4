"""Note 1 (footnote to the definition of a catadioptric projection, Section 3): an image line (plane) that
is not perpendicular to F1F2 changes the projection "only by a line homography (or by a plane homography
in the three dimensional extension)".

Construction (never the paper's answer; the paper gives no formula): the last step of a quadratic
projection q(c, A, B, ell) takes a point R (one of the two points on the mirror) to the meet
(B v R) ^ ell = (ell . B) R - (ell . R) B (``proofs.kernel.geometry.point_on_hyperplane``). For a second
hyperplane ell' not containing B the matrix

    H = (ell' . B) I - B ell'^T,

the projection from B onto ell', is built from B and ell' alone. The claims show, for every R:

* H takes the image of R on ell to its image on ell' (up to scale): the two projections differ by H;
* (ell . B) I - B ell^T takes it back, with H' H = (ell . B)(ell' . B) on ell: H restricted to ell is
  invertible, a perspectivity ell -> ell', hence a homography of the projective line (plane).

Both in 2D (homogeneous 3-vectors: lines) and 3D (4-vectors: planes), with B finite or at infinity (the
parabolic mirror's F2) and ell, ell' in general position (not only perpendicular to an axis). Because the
statement holds for every R, it holds for the mirror points R_1, R_2 of q(c, F1, F2, ell); the instance
with Lemma 2's mirror conic and its foci is checked as well.
"""

from __future__ import annotations

import random
from collections.abc import Callable
from functools import cache

import sympy as sp

from ..kernel import symbols as S
from ..kernel.domains import ECC_CONIC, HOMOG_W, LAMBDA, MU, PLANE, SPACE, Factor, domain, rational_between
from ..kernel.engine import Deferred, Point, Relation
from ..kernel.geometry import perspectivity, point_on_hyperplane, quadratic_projection, vec
from ..kernel.registry import claim
from .sec3_lemma2_sphere_equivalence import (
    F1,
    O3,
    X3,
    P,
    conic_2d,
    quadric_3d,
    second_focus_2d,
    second_focus_3d,
)

WHERE = "Note 1 (footnote to Sec. 3)"

# Generic homogeneous points and hyperplanes: B (the second projection centre), R (a point to project),
# ell, ell' (two image hyperplanes).
B_SYM = sp.symbols("b_1:5", real=True)
R_SYM = sp.symbols("r_1:5", real=True)
ELL_SYM = sp.symbols("h_1:5", real=True)
ELLP_SYM = sp.symbols("k_1:5", real=True)


def _rationals(
    syms: tuple[sp.Symbol, ...], at_infinity: sp.Symbol | None = None
) -> Callable[[random.Random], Point]:
    """Sampler: random rationals for ``syms``; ``at_infinity`` is set to 0 in 30 % of the points (B at
    infinity, as the parabolic mirror's F2)."""

    def sample(rng: random.Random) -> Point:
        pt = {s: rational_between(rng, -4, 4) for s in syms}
        if at_infinity is not None and rng.random() < 0.3:
            pt[at_infinity] = sp.Integer(0)
        return pt

    return sample


def _generic(n: int) -> Factor:
    """B, R, ell, ell' in homogeneous coordinates of the projective n-space: 4(n + 1) real symbols.

    Neither image hyperplane contains the projection centre B (ell.B != 0, ell'.B != 0): from a centre on
    the image hyperplane every point projects to B itself, and there is no image to transform."""
    syms = tuple(s for group in (B_SYM, R_SYM, ELL_SYM, ELLP_SYM) for s in group[: n + 1])
    B, _, ell, ellp = parts(n)
    return Factor(
        syms,
        _rationals(syms, B_SYM[n]),
        f"B, R in P^{n}, hyperplanes ell, ell' of P^{n} not through B, generic",
        nonzero=((ell.T * B)[0], (ellp.T * B)[0]),
    )


def parts(n: int) -> tuple[sp.Matrix, sp.Matrix, sp.Matrix, sp.Matrix]:
    """The generic B, R, ell, ell' of the projective n-space (column vectors)."""
    return tuple(sp.Matrix(g[: n + 1]) for g in (B_SYM, R_SYM, ELL_SYM, ELLP_SYM))  # type: ignore[return-value]


@cache
def image_change(n: int) -> tuple[sp.Matrix, sp.Matrix]:
    """(image of R on ell', H applied to the image of R on ell), for generic B, R, ell, ell' in P^n."""
    B, R, ell, ellp = parts(n)
    return point_on_hyperplane(B, R, ellp), perspectivity(B, ellp) * point_on_hyperplane(B, R, ell)


@cache
def round_trip(n: int) -> tuple[sp.Matrix, sp.Matrix]:
    """(H' H Q, (ell . B)(ell' . B) Q) for the image Q of a generic R on ell: H' inverts H on ell."""
    B, R, ell, ellp = parts(n)
    Q = point_on_hyperplane(B, R, ell)
    back = perspectivity(B, ell) * perspectivity(B, ellp) * Q
    return back.applyfunc(sp.expand), ((ell.T * B)[0] * (ellp.T * B)[0] * Q).applyfunc(sp.expand)


GENERIC = (
    (
        "perspectivity",
        Relation.PROPORTIONAL,
        image_change,
        "for every point R, its image on the {kind} ell' seen from B is H = (ell'.B) I - B ell'^T applied to "
        "its image on ell: the two projections differ by the {kind} map H",
    ),
    (
        "invertible",
        Relation.EQUAL,
        round_trip,
        "on ell, ((ell.B) I - B ell^T) H = (ell.B)(ell'.B): H is a bijection ell -> ell' wherever neither "
        "{kind} contains B (a {kind} homography)",
    ),
)
for _n, _dim, _kind in ((2, "2d", "line"), (3, "3d", "plane")):
    _D = domain(f"note 1, P^{_n}", _generic(_n))
    for _name, _relation, _build, _statement in GENERIC:
        claim(
            f"note1.{_name}.{_dim}",
            where=WHERE,
            statement=_statement.format(kind=_kind),
            relation=_relation,
            on=_D,
            derived=lambda b=_build, n=_n: b(n)[0],
            candidate=lambda b=_build, n=_n: b(n)[1],
        )


# -- the instance: Lemma 2's mirror, tilted image line / plane ---------------------------------------------


@cache
def tilted_images(n: int) -> tuple[tuple[sp.Matrix, sp.Matrix], tuple[sp.Matrix, sp.Matrix]]:
    """(q(c, F1, F2, ell')(P), H q(c, F1, F2, ell)(P)) for Lemma 2's mirror in n = 2 (the conic, ell the
    line [0, 1, -mu]) or n = 3 (the quadric, ell the plane [0, 0, 1, -mu]): ell perpendicular to the axis,
    ell' generic."""
    if n == 2:
        Q, centre, F2, point = conic_2d(), F1, second_focus_2d(), P
    else:
        Q, centre, F2, point = quadric_3d(), O3, second_focus_3d(), X3
    ell = vec(*[0] * (n - 1), 1, -S.mu)
    tilted = sp.Matrix(ELLP_SYM[: n + 1])
    _, (Q1, Q2) = quadratic_projection(Q, centre, F2, ell, point)
    _, (T1, T2) = quadratic_projection(Q, centre, F2, tilted, point)
    H = perspectivity(F2, tilted)
    return (T1, T2), (H * Q1, H * Q2)


def _misses_f2(n: int) -> tuple[sp.Expr, sp.Expr]:
    """Neither image hyperplane passes through F2 (the line/plane z = mu through F2 has no image): the
    numerators of ell . F2 and ell' . F2, non-zero by hypothesis."""
    f2 = second_focus_2d() if n == 2 else second_focus_3d()
    ell = vec(*[0] * (n - 1), 1, -S.mu)
    return (
        sp.numer(sp.together((ell.T * f2)[0])),
        sp.numer(sp.together((sp.Matrix(ELLP_SYM[: n + 1]).T * f2)[0])),
    )


for _n, _name, _points, _statement in (
    (
        2,
        "plane point, mirror, tilted line",
        (PLANE, HOMOG_W),
        "q(c, F1, F2, ell') = H q(c, F1, F2, ell) for the mirror conic of Lemma 2, ell perpendicular to F1F2 "
        "and ell' any line (both images, as a pair)",
    ),
    (
        3,
        "space point, mirror, tilted plane",
        (SPACE,),
        "the same for the mirror quadric and any plane ell' (a plane homography)",
    ),
):
    # F2 is derived (Lemma 2 solves the focus condition): on first use, not when the claim is registered
    _tilted = Factor(
        ELLP_SYM[: _n + 1],
        _rationals(ELLP_SYM[: _n + 1]),
        "ell' generic, F2 on neither ell nor ell'",
        nonzero=Deferred(lambda n=_n: _misses_f2(n)),
    )
    claim(
        f"note1.catadioptric.{_n}d",
        where=WHERE,
        statement=_statement,
        relation=Relation.SAME_PAIR,
        on=domain(_name, *_points, ECC_CONIC, LAMBDA, MU, _tilted),
        derived=lambda n=_n: tilted_images(n)[0],
        candidate=lambda n=_n: tilted_images(n)[1],
    )
