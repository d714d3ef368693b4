"""Note 1 (footnote to the definition of a catadioptric projection, Section 3): an image line (plane) that
is not perpendicular to F1F2 changes the projection "only by a line homography (or by a plane homography
in the three dimensional extension)".

Construction (never the paper's answer; the paper gives no formula): the last step of a quadratic
projection q(c, A, B, ell) takes a point R (one of the two points on the mirror) to the meet
(B v R) ^ ell = (ell . B) R - (ell . R) B (``proofs.geometry.point_on_hyperplane``). For a second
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

import sympy as sp

from . import symbols as S
from .domains import ECC_CONIC, HOMOG_W, LAMBDA, MU, PLANE, SPACE, Factor, _q, domain
from .engine import Point
from .geometry import point_on_hyperplane, quadratic_projection, vec
from .lemma2_sphere_equivalence import F1, O3, X3, P, conic_2d, quadric_3d, second_focus_2d, second_focus_3d
from .registry import claim

WHERE = "Note 1 (footnote to Sec. 3)"

# Generic homogeneous points and hyperplanes: B (the second projection centre), R (a point to project),
# ell, ell' (two image hyperplanes).
B_SYM = sp.symbols("b_1:5", real=True)
R_SYM = sp.symbols("r_1:5", real=True)
ELL_SYM = sp.symbols("h_1:5", real=True)
ELLP_SYM = sp.symbols("k_1:5", real=True)


def _generic(n: int) -> Factor:
    """B, R, ell, ell' in homogeneous coordinates of the projective n-space: 4(n + 1) real symbols."""
    syms = tuple(s for group in (B_SYM, R_SYM, ELL_SYM, ELLP_SYM) for s in group[: n + 1])

    def sample(rng: random.Random) -> Point:
        pt = {s: _q(rng, -4, 4) for s in syms}
        if rng.random() < 0.3:  # B at infinity, as the parabolic mirror's F2
            pt[B_SYM[n]] = sp.Integer(0)
        return pt

    return Factor(syms, sample, f"B, R in P^{n}, hyperplanes ell, ell' of P^{n}, all generic")


def perspectivity(B: sp.Matrix, ell_to: sp.Matrix) -> sp.Matrix:
    """H = (ell' . B) I - B ell'^T: the central projection from B onto the hyperplane ell' (a matrix).

    Restricted to any hyperplane ell not containing B it is a homography ell -> ell' (Note 1).

    >>> from proofs.geometry import vec
    >>> B, ell = vec(0, 2, 1), vec(0, 1, 0)  # centre (0, 2), image line y = 0
    >>> (perspectivity(B, ell) * vec(1, 1, 1)).T  # the point (1, 1) seen from (0, 2) lands at (2, 0)
    Matrix([[2, 0, 1]])
    """
    return (ell_to.T * B)[0] * sp.eye(B.rows) - B * ell_to.T


def _parts(n: int) -> tuple[sp.Matrix, sp.Matrix, sp.Matrix, sp.Matrix]:
    return tuple(sp.Matrix(g[: n + 1]) for g in (B_SYM, R_SYM, ELL_SYM, ELLP_SYM))  # type: ignore[return-value]


def image_change(n: int) -> tuple[sp.Matrix, sp.Matrix]:
    """(image of R on ell', H applied to the image of R on ell), for generic B, R, ell, ell' in P^n."""
    B, R, ell, ellp = _parts(n)
    return point_on_hyperplane(B, R, ellp), perspectivity(B, ellp) * point_on_hyperplane(B, R, ell)


def round_trip(n: int) -> tuple[sp.Matrix, sp.Matrix]:
    """(H' H Q, (ell . B)(ell' . B) Q) for the image Q of a generic R on ell: H' inverts H on ell."""
    B, R, ell, ellp = _parts(n)
    Q = point_on_hyperplane(B, R, ell)
    back = perspectivity(B, ell) * perspectivity(B, ellp) * Q
    return back.applyfunc(sp.expand), ((ell.T * B)[0] * (ellp.T * B)[0] * Q).applyfunc(sp.expand)


for _n, _dim, _kind in ((2, "2d", "line"), (3, "3d", "plane")):
    _D = domain(f"note 1, P^{_n}", _generic(_n))
    claim(
        f"note1.perspectivity.{_dim}",
        WHERE,
        f"for every point R, its image on the {_kind} ell' seen from B is H = (ell'.B) I - B ell'^T applied "
        f"to its image on ell: the two projections differ by the {_kind} map H",
        "proportional",
        _D,
        lambda n=_n: image_change(n)[0],
        lambda n=_n: image_change(n)[1],
    )
    claim(
        f"note1.invertible.{_dim}",
        WHERE,
        f"on ell, ((ell.B) I - B ell^T) H = (ell.B)(ell'.B): H is a bijection ell -> ell' wherever neither "
        f"{_kind} contains B (a {_kind} homography)",
        "equal",
        _D,
        lambda n=_n: round_trip(n)[0],
        lambda n=_n: round_trip(n)[1],
    )


# -- the instance: Lemma 2's mirror, tilted image line / plane ---------------------------------------------

K2 = sp.Matrix(ELLP_SYM[:3])
K3 = sp.Matrix(ELLP_SYM[:4])


def _tilted(n: int) -> Factor:
    syms = ELLP_SYM[: n + 1]
    return Factor(syms, lambda rng: {s: _q(rng, -4, 4) for s in syms}, "ell' generic")


def tilted_images_2d() -> tuple[tuple[sp.Matrix, sp.Matrix], tuple[sp.Matrix, sp.Matrix]]:
    """(q(c, F1, F2, ell')(P), H q(c, F1, F2, ell)(P)) for Lemma 2's conic, ell = [0, 1, -mu]."""
    Q, F2 = conic_2d(), second_focus_2d()
    _, (Q1, Q2) = quadratic_projection(Q, F1, F2, vec(0, 1, -S.mu), P)
    _, (T1, T2) = quadratic_projection(Q, F1, F2, K2, P)
    H = perspectivity(F2, K2)
    return (T1, T2), (H * Q1, H * Q2)


def tilted_images_3d() -> tuple[tuple[sp.Matrix, sp.Matrix], tuple[sp.Matrix, sp.Matrix]]:
    """The same in 3D: the mirror quadric, ell = the plane [0, 0, 1, -mu] perpendicular to the axis."""
    Q, F2 = quadric_3d(), second_focus_3d()
    _, (Q1, Q2) = quadratic_projection(Q, O3, F2, vec(0, 0, 1, -S.mu), X3)
    _, (T1, T2) = quadratic_projection(Q, O3, F2, K3, X3)
    H = perspectivity(F2, K3)
    return (T1, T2), (H * Q1, H * Q2)


claim(
    "note1.catadioptric.2d",
    WHERE,
    "q(c, F1, F2, ell') = H q(c, F1, F2, ell) for the mirror conic of Lemma 2, ell perpendicular to F1F2 "
    "and ell' any line (both images, as a pair)",
    "same_pair",
    domain("plane point, mirror, tilted line", PLANE, HOMOG_W, ECC_CONIC, LAMBDA, MU, _tilted(2)),
    lambda: tilted_images_2d()[0],
    lambda: tilted_images_2d()[1],
)
claim(
    "note1.catadioptric.3d",
    WHERE,
    "the same for the mirror quadric and any plane ell' (a plane homography)",
    "same_pair",
    domain("space point, mirror, tilted plane", SPACE, ECC_CONIC, LAMBDA, MU, _tilted(3)),
    lambda: tilted_images_3d()[0],
    lambda: tilted_images_3d()[1],
)
