"""The quantities a reader of the paper would check (issue "Check what you write").

Each new quantity is checked against a construction written here from first principles (an exact
formula the engine proves equal, or exact values at rational points), and a wrong formula for it fails
through :func:`proofs.errata.checker.check` with an exact counterexample.
"""

from __future__ import annotations

import random
from fractions import Fraction

import mpmath
import pytest
import sympy as sp

from proofs.errata.checker import check, exit_code
from proofs.errata.latex import INDEX, parse
from proofs.kernel import symbols as S
from proofs.kernel.domains import rational_unit
from proofs.kernel.registry import QUANTITIES, q
from proofs.witnesses import optics

R = sp.Rational
x, y, z, l, m, eps, p, f = S.x, S.y, S.z, S.l, S.m, S.eps, S.p, S.f
nx, ny, nz, mx, my, mz = S.nx, S.ny, S.nz, S.mx, S.my, S.mz
CASES = ("elliptic", "parabolic", "hyperbolic", "perspective")

#: every quantity added for the issue (each has a first-principles check below and a wrong formula in WRONG)
NEW = [
    "lemma2.step3.l_swapped",
    "lemma2.step3.m_swapped",
    *[f"theorem1.{c}.{k}" for c in CASES for k in ("lambda", "mu", "image")],
    *[f"theorem1.{c}.images" for c in ("elliptic", "parabolic", "hyperbolic")],
    "theorem1.perspective.F2_2d",
    "point_images.radius",
    "point_images.parabolic.radius",
    "point_images.parabolic.pair",
    "point_images.pair",
    "line_image.cone",
    "line_image.dual_conic",
    "horizon.conic",
    "horizon.perspective",
    "line_image.conic_any_l",
    "line_image.foci_any_l",
    "line_image.center_any_l",
    "line_image.eccentricity",
    "line_image.parabolic.circle",
    "line_image.parabolic.center",
    "line_image.parabolic.radius",
    "line_image.perspective.line",
    "line_image.perspective.conic",
    "line_image.radial_line",
    "duality.foci_map",
    "duality.foci_map_inverse",
    "duality.join",
    "duality.meet",
    "calibration.eq4.solution",
    "calibration.eq4.linear_solution",
    "calibration.affine.restorer",
    *[f"unified.{c}.{k}" for c in CASES for k in ("xi", "gamma")],
]


def tex(e: object) -> str:
    """LaTeX of an expression, a Matrix or a tuple, with the paper's spelling of the symbols."""
    if isinstance(e, tuple):
        return "(" + ", ".join(tex(c) for c in e) + ")"
    return sp.latex(e, symbol_names=S.LATEX)


def assert_holds(name: str, candidate: object) -> None:
    v = check(name, candidate if isinstance(candidate, str) else tex(candidate))
    assert v.verdict == "holds", (name, v.verdict, v.certificate.detail)


def at(name: str, point: dict) -> object:
    """The quantity's exact value at a rational point."""
    v = q(name)
    if isinstance(v, tuple):
        return tuple(at_value(c, point) for c in v)
    return at_value(v, point)


def at_value(v: object, point: dict) -> object:
    if isinstance(v, sp.MatrixBase):
        return v.xreplace(point).applyfunc(exact)
    return exact(sp.sympify(v).xreplace(point))


def exact(e: sp.Expr) -> sp.Expr:
    """An exact number in a canonical form (square roots combined): zero iff it is zero."""
    return sp.expand(sp.radsimp(e))


def proportional(a: sp.Matrix, b: sp.Matrix) -> bool:
    """Exactly proportional (both non-zero)."""
    u, v = list(a), list(b)
    nonzero = any(sp.simplify(e) != 0 for e in u) and any(sp.simplify(e) != 0 for e in v)
    minors = (sp.simplify(u[i] * v[j] - u[j] * v[i]) for i in range(len(u)) for j in range(i + 1, len(u)))
    return nonzero and all(mm == 0 for mm in minors)


def unit_normals(seed: int, count: int) -> list[dict]:
    """Rational unit normals with a rational sqrt(n_x^2 + n_y^2) (rational points of the sphere)."""
    rng = random.Random(seed)
    return [rational_unit(rng, nx, ny, nz) for _ in range(count)]


def cone_first_principles(n: sp.Matrix, ll: sp.Expr) -> sp.Matrix:
    """The cone with vertex V = (0, 0, l, 1) through the section of the unit sphere S by the plane
    pi = (n, 0): K = (pi.V)^2 S - (pi.V)(pi (S V)^T + (S V) pi^T) + (V^T S V) pi pi^T (its points are the
    lines from V to the conic)."""
    Sph = sp.diag(1, 1, 1, -1)
    V = sp.Matrix([0, 0, ll, 1])
    pi = sp.Matrix([n[0], n[1], n[2], 0])
    SV = Sph * V
    pv = (pi.T * V)[0]
    return pv**2 * Sph - pv * (pi * SV.T + SV * pi.T) + (V.T * SV)[0] * pi * pi.T


def section(K: sp.Matrix, mm: sp.Expr) -> sp.Matrix:
    """The conic cut from a quadric by the plane z = -m, in coordinates (u, v, w) of that plane."""
    M = sp.Matrix([[1, 0, 0], [0, 1, 0], [0, 0, -mm], [0, 0, 1]])
    return M.T * K * M


def sphere_image(ll: sp.Expr, mm: sp.Expr, X: sp.Matrix, sign: int = 1) -> sp.Matrix:
    """s_{l,m} of X from its definition: X/|X| on the sphere (sign -1: the antipode), projected from
    (0, 0, l) to the plane z = -m; homogeneous (x, y, w)."""
    r = sp.sqrt(X.dot(X))
    P = sign * X / r
    t = (-mm - ll) / (P[2] - ll)  # (0, 0, l) + t (P - (0, 0, l)) has z = -m
    return sp.Matrix([t * P[0], t * P[1], 1]).applyfunc(sp.radsimp)


def test_every_new_quantity_is_registered_and_has_a_wrong_formula():
    missing = [n for n in NEW if n not in QUANTITIES]
    assert not missing, missing
    assert set(NEW) <= {n for n, _ in WRONG}, sorted(set(NEW) - {n for n, _ in WRONG})
    for n in NEW:
        qq = QUANTITIES[n]
        assert qq.domain.description and qq.relation and qq.description, n


# -- Lemma 2, Step 3: the second solution -------------------------------------------------------------


def test_step3_second_solution_swaps_the_labels_exactly():
    """At rational points: Eq. (2) with the second (l, m) for the sphere point R' is Eq. (2) with the
    first (l, m) for -R' (the labels exchanged), and the pair is Eq. (1)'s pair, all from first principles:
    the conic |X| = eps y + lambda, its foci 0 and 2 eps lambda/(1 - eps^2), the image line y = mu."""
    lam, mu = S.lam, S.mu
    for e_, la, mu_, X, Y in ((R(1, 3), R(2), R(1, 2), R(3), R(4)), (R(5, 2), R(3, 4), R(-1), R(-5), R(12))):
        pt = {eps: e_, lam: la, mu: mu_}
        l1, m1 = q("lemma2.l").xreplace(pt), q("lemma2.m").xreplace(pt)
        l2, m2 = q("lemma2.step3.l_swapped").xreplace(pt), q("lemma2.step3.m_swapped").xreplace(pt)
        s = sp.sqrt(X**2 + Y**2)

        def sphere(ll, mm, sign, X=X, Y=Y, s=s):  # R' = sign (X, Y)/s, from B = (0, ll) to y = mm
            rx, ry = sign * X / s, sign * Y / s
            return rx * (mm - ll) / (ry - ll)

        F2y = 2 * e_ * la / (1 - e_**2)
        mirror = []
        for theta in (la / (s - e_ * Y), -la / (s + e_ * Y)):  # |R| = +-(eps R_y + lambda)
            rx, ry = theta * X, theta * Y
            mirror.append(sp.radsimp(rx * (mu_ - F2y) / (ry - F2y)))
        for sign in (1, -1):
            assert sp.radsimp(sphere(l2, m2, sign) - sphere(l1, m1, -sign)) == 0
        assert sorted(map(float, mirror)) == pytest.approx(
            sorted(float(sphere(l2, m2, k)) for k in (1, -1)), rel=1e-12
        )


def test_step3_second_solution_in_closed_form():
    assert_holds("lemma2.step3.l_swapped", r"-\frac{2\epsilon}{1+\epsilon^2}")
    # B reflected through the centre: m_2 = m_1 - 2 l_1 (m_1 of the first solution)
    assert_holds("lemma2.step3.m_swapped", tex(q("lemma2.m") - 2 * q("lemma2.l")))


# -- Theorem 1: lambda, mu, F2, the map ----------------------------------------------------------------


def test_theorem1_lambda_mu_from_the_paper():
    for c in ("elliptic", "parabolic", "hyperbolic"):
        assert_holds(f"theorem1.{c}.lambda", "2p")  # latus rectum 4p = 2 lambda
        assert_holds(f"theorem1.{c}.mu", "0")
    assert_holds("theorem1.perspective.lambda", r"2f\epsilon^{-1}(\epsilon^2 - 1)")
    assert_holds("theorem1.perspective.mu", "-3f")
    # first principles: with that lambda the second focus 2 eps lambda / (1 - eps^2) is -4f for every eps
    lam = q("theorem1.perspective.lambda")
    assert sp.simplify(2 * eps * lam / (1 - eps**2) + 4 * f) == 0


def test_perspective_limit_of_the_2d_second_focus():
    assert_holds("theorem1.perspective.F2_2d", "(0, -4f, 1)")


#: scene points below the viewpoint (every mirror of the tests forms their image)
SCENE = ((R(1), R(2), R(-3)), (R(-2), R(1), R(-1)), (R(3, 2), R(-1), R(-2)), (R(1, 3), R(1, 4), R(-5)))


def _traced(mirror: object, X: tuple) -> tuple:
    return optics.trace(mirror, [Fraction(int(c.p), int(c.q)) for c in X]).image


@pytest.mark.parametrize("case", CASES)
def test_mirror_image_is_the_traced_ray(case):
    """The image the mirror forms, against the optical witness (law of reflection, 50 digits)."""
    pts = {
        "elliptic": {eps: R(1, 2), p: R(3, 4)},
        "hyperbolic": {eps: R(2), p: R(3, 4)},
        "parabolic": {p: R(3, 4)},
        "perspective": {f: R(5, 4)},
    }[case]
    if case == "perspective":
        mirror = optics.PlanarMirror(pts[f])
    else:
        e_ = pts.get(eps, 1)
        mirror = optics.ConicMirror(e_, 2 * pts[p])
    img = q(f"theorem1.{case}.image")
    for X in SCENE:
        traced = _traced(mirror, X)
        point = {**pts, x: X[0], y: X[1], z: X[2]}
        with mpmath.workdps(50):
            v = [mpmath.mpf(sp.N(e.xreplace(point), 60)) for e in img]
            got = (v[0] / v[2], v[1] / v[2])
            assert abs(got[0] - traced[0]) + abs(got[1] - traced[1]) < mpmath.mpf(10) ** -35


@pytest.mark.parametrize("case", CASES)
def test_image_and_image_pair_equal_the_sphere_model(case):
    """A second derivation: s_{l,m} with the paper's l and m of Theorem 1 (the image: the sphere point in
    the direction of X; the pair: both)."""
    ll, mm = {
        "elliptic": (2 * eps / (1 + eps**2), 2 * eps * (2 * p - 1) / (1 + eps**2)),
        "hyperbolic": (2 * eps / (1 + eps**2), 2 * eps * (2 * p - 1) / (1 + eps**2)),
        "parabolic": (1, 2 * p - 1),
        "perspective": (0, f),
    }[case]
    r = sp.sqrt(x**2 + y**2 + z**2)
    assert_holds(f"theorem1.{case}.image", ((ll + mm) * x, (ll + mm) * y, ll * r - z))
    if case != "perspective":  # there both images are one point (no pair quantity)
        assert_holds(f"theorem1.{case}.images", ((ll + mm) * x, (ll + mm) * y, (-1) ** INDEX * ll * r - z))


# -- Section 3.1: radius and pairing of point images ---------------------------------------------------


def test_point_image_radius_at_rational_points():
    """|s_{l,m}(X)| from the definition, at Pythagorean points (|X| = 13, sqrt(x^2 + y^2) = 5)."""
    for ll, mm in ((R(3, 5), R(1, 2)), (R(0), R(2)), (R(1), R(-3)), (R(4, 5), R(-2))):
        for X in (sp.Matrix([3, 4, 12]), sp.Matrix([-3, 4, -12]), sp.Matrix([4, -3, 12])):
            img = sphere_image(ll, mm, X)
            want = sp.sqrt(img[0] ** 2 + img[1] ** 2)
            got = at("point_images.radius", {l: ll, m: mm, x: X[0], y: X[1], z: X[2]})
            assert sp.radsimp(got - want) == 0
            if ll == 1:
                got1 = at("point_images.parabolic.radius", {m: mm, x: X[0], y: X[1], z: X[2]})
                assert sp.radsimp(got1 - want) == 0


def test_parabolic_pairing_is_the_inverse_stereographic_projection():
    """The mate of q: S = (2k q, |q|^2 - k^2)/(|q|^2 + k^2) (k = 1 + m) is the sphere point over q; the
    image of -S; inside the horizon (radius k) paired with outside: |q| |q'| = k^2."""
    for mm, qx, qy in ((R(1, 2), R(1), R(2)), (R(-3), R(5, 2), R(-1, 3)), (R(2), R(7), R(1, 5))):
        k = 1 + mm
        n2 = qx**2 + qy**2
        Sv = sp.Matrix([2 * k * qx, 2 * k * qy, n2 - k**2]) / (n2 + k**2)
        assert Sv.dot(Sv) == 1
        img = sphere_image(1, mm, -Sv)
        got = at("point_images.parabolic.pair", {m: mm, x: qx, y: qy})
        assert list(got) == [img[0] / img[2], img[1] / img[2]]
        assert sp.sqrt(n2) * sp.sqrt(got.dot(got)) == k**2


def test_hyperbolic_pairing_at_rational_points():
    """For 0 < l < 1 an image point has two lifts: the images of their antipodes, from the definition."""
    for ll, mm, qx, qy in ((R(3, 5), R(1, 2), R(1), R(2)), (R(4, 5), R(-1, 3), R(-2), R(3, 7))):
        B = sp.Matrix([0, 0, ll])
        d = sp.Matrix([qx, qy, -mm]) - B
        t = sp.Symbol("t")
        lifts = [B + r * d for r in sp.solve((B + t * d).dot(B + t * d) - 1, t)]
        want = [sphere_image(ll, mm, Sv, sign=-1) for Sv in lifts]
        got = at("point_images.pair", {l: ll, m: mm, x: qx, y: qy})
        assert (proportional(got[0], want[0]) and proportional(got[1], want[1])) or (
            proportional(got[0], want[1]) and proportional(got[1], want[0])
        )


def test_hyperbolic_pairing_in_closed_form():
    D = r"\sqrt{(l+m)^2 + (1-l^2)(x^2+y^2)}"
    assert_holds(
        "point_images.pair",
        rf"(-(l+m)x(l(l+m) \mp {D}), -(l+m)y(l(l+m) \mp {D}), l(l+m)^2 + 2l(x^2+y^2) \pm (l+m){D})",
    )


# -- Section 3.2: cone, dual conic, horizon, line images on 0 <= l <= 1, degenerate cases ---------------


def test_cone_in_world_coordinates_is_the_cone_from_first_principles():
    n = sp.Matrix([nx, ny, nz])
    assert_holds("line_image.cone", cone_first_principles(n, l))


def test_conic_on_the_closed_interval_is_the_section_of_the_cone():
    n = sp.Matrix([nx, ny, nz])
    assert_holds("line_image.conic_any_l", section(cone_first_principles(n, l), m))
    for pt in unit_normals(3, 3):
        for ll in (R(0), R(1), R(3, 5)):
            got = at("line_image.conic_any_l", {**pt, l: ll, m: R(3, 2)})
            want = section(cone_first_principles(sp.Matrix([pt[nx], pt[ny], pt[nz]]), ll), R(3, 2))
            assert proportional(got, want)


def test_dual_conic_is_the_inverse_of_the_section():
    for pt in unit_normals(4, 3):
        for ll, mm in ((R(1), R(1, 2)), (R(4, 5), R(-2)), (R(5, 13), R(3))):
            C = section(cone_first_principles(sp.Matrix([pt[nx], pt[ny], pt[nz]]), ll), mm)
            got = at("line_image.dual_conic", {**pt, l: ll, m: mm})
            assert proportional(got, C.inv())


def test_horizon_conic_through_the_images_of_the_equator():
    assert_holds("horizon.conic", sp.diag(1, 1, -(((l + m) / l) ** 2)))
    for ll, mm in ((R(1), R(1, 2)), (R(3, 5), R(2))):
        C = at("horizon.conic", {l: ll, m: mm})
        for X in (sp.Matrix([3, 4, 0]), sp.Matrix([-12, 5, 0]), sp.Matrix([1, 0, 0])):
            img = sphere_image(ll, mm, X)
            assert (img.T * C * img)[0] == 0
    # l = 0: the image of an equator point is (m x, m y, l |X| - z) = (m x, m y, 0): the line w = 0
    assert_holds("horizon.perspective", "(0, 0, 1)")
    assert (q("horizon.perspective").T * sp.Matrix([2 * 3, 2 * 4, 0]))[0] == 0


def test_foci_and_centre_on_the_closed_interval():
    # Lemma 3's form holds up to l = 1, where both foci are the circle's centre
    assert_holds("line_image.foci_any_l", r"((l+m)n_x, (l+m)n_y, \pm\sqrt{1-l^2}-n_z)")
    for pt in unit_normals(5, 3):
        cx_, cy_ = -(1 + R(1, 2)) * pt[nx] / pt[nz], -(1 + R(1, 2)) * pt[ny] / pt[nz]
        F1, F2 = at("line_image.foci_any_l", {**pt, l: 1, m: R(1, 2)})
        for F in (F1, F2):
            assert [F[0] / F[2], F[1] / F[2]] == [cx_, cy_]
        for ll, mm in ((R(1), R(1, 2)), (R(3, 5), R(-1))):
            C = section(cone_first_principles(sp.Matrix([pt[nx], pt[ny], pt[nz]]), ll), mm)
            centre = -(C[:2, :2].inv() * C[:2, 2])
            got = at("line_image.center_any_l", {**pt, l: ll, m: mm})
            assert [got[0] / got[2], got[1] / got[2]] == list(centre)


def _eccentricity_of(C: sp.Matrix) -> sp.Expr:
    """Eccentricity of the conic A u^2 + B uv + C v^2 + ... from its invariants (eta: sign of det C)."""
    A_, B_, C_ = C[0, 0], 2 * C[0, 1], C[1, 1]
    root = sp.sqrt((A_ - C_) ** 2 + B_**2)
    eta = -1 if C.det() > 0 else 1
    return sp.sqrt(2 * root / (eta * (A_ + C_) + root))


def test_eccentricity_from_the_invariants_of_the_section():
    for pt in unit_normals(6, 4):
        for ll, mm in ((R(3, 5), R(1, 2)), (R(12, 13), R(2)), (R(1), R(1, 3))):
            C = section(cone_first_principles(sp.Matrix([pt[nx], pt[ny], pt[nz]]), ll), mm)
            want = _eccentricity_of(C)
            if ll == 1:  # a circle; the quantity lives on 0 < l < 1, its formula gives 0 there
                assert want == 0 and at_value(q("line_image.eccentricity").subs(l, 1), {**pt, m: mm}) == 0
                continue
            got = at("line_image.eccentricity", {**pt, l: ll, m: mm})
            assert abs(float(got) - float(want)) < 1e-12
    assert_holds("line_image.eccentricity", r"\frac{\sqrt{(1-l^2)(n_x^2+n_y^2)}}{l|n_z|}")


def test_parabolic_line_images_are_circles_about_the_perspective_image_of_n():
    # Theorem 2, Corollary 1: the centre is s_{0, 1+m}(n); Theorem 1, Corollary 1: circles
    assert_holds("line_image.parabolic.center", r"(-\frac{(1+m)n_x}{n_z}, -\frac{(1+m)n_y}{n_z})")
    assert_holds("line_image.parabolic.radius", r"\frac{|1+m|}{|n_z|}")
    assert_holds("line_image.parabolic.circle", section(cone_first_principles(sp.Matrix([nx, ny, nz]), 1), m))
    for pt in unit_normals(8, 4):
        rho = sp.sqrt(pt[nx] ** 2 + pt[ny] ** 2)
        for mm in (R(1, 2), R(-3)):
            c = at("line_image.parabolic.center", {**pt, m: mm})
            r = at("line_image.parabolic.radius", {**pt, m: mm})
            for X in (
                sp.Matrix([pt[ny], -pt[nx], 0]) / rho,
                sp.Matrix([pt[nx] * pt[nz], pt[ny] * pt[nz], -(rho**2)]),
            ):
                img = sphere_image(1, mm, X)  # a point of the great circle (n . X = 0)
                d = sp.Matrix([img[0] / img[2], img[1] / img[2]]) - c
                assert d.dot(d) == r**2


def test_perspective_and_radial_line_images():
    assert_holds("line_image.perspective.line", "(n_x, n_y, -m n_z)")
    assert_holds(
        "line_image.perspective.conic", section(cone_first_principles(sp.Matrix([nx, ny, nz]), 0), m)
    )
    assert_holds("line_image.radial_line", "(n_x, n_y, 0)")
    for pt in unit_normals(9, 3):
        n = sp.Matrix([pt[nx], pt[ny], pt[nz]])
        L = at("line_image.perspective.line", {**pt, m: R(5, 2)})
        for X in (n.cross(sp.Matrix([1, 0, 0])), n.cross(sp.Matrix([0, 2, 1]))):
            img = sp.Matrix([R(5, 2) * X[0], R(5, 2) * X[1], -X[2]])  # s_{0,m}: ((l+m)x, (l+m)y, l|X| - z)
            assert (L.T * img)[0] == 0
    # n_z = 0: the line through the image centre and the image of (n_y, -n_x, 0)
    for nx_, ny_ in ((R(3, 5), R(4, 5)), (R(-5, 13), R(12, 13))):
        L = at("line_image.radial_line", {nx: nx_, ny: ny_, l: R(1, 2), m: R(1)})
        for X in (sp.Matrix([ny_, -nx_, 0]), sp.Matrix([0, 0, 1])):
            assert (L.T * sphere_image(R(1, 2), 1, X))[0] == 0


# -- Theorem 2: the foci map, its inverse, join and meet ----------------------------------------------


def test_foci_map_is_the_dual_projection_of_the_normal():
    assert_holds("duality.foci_map", r"((l+m)n_x, (l+m)n_y, -n_z \pm \sqrt{1-l^2})")


def test_foci_map_inverse_at_rational_points():
    """Project S by s_{l',m'} (l = 3/5, l' = 4/5): one of the line images f^-1 gives for that image point
    is the line image C_S of pi_{l,m} (the section of the cone over the great circle of S); its foci are
    s_{l',m'}(S)."""
    ll, lp = R(3, 5), R(4, 5)
    for mm in (R(1, 2), R(-2)):
        mp = ll + mm - lp
        for pt in unit_normals(10, 3):
            Sv = sp.Matrix([pt[nx], pt[ny], pt[nz]])
            img = sphere_image(lp, mp, Sv)
            got = at("duality.foci_map_inverse", {x: img[0] / img[2], y: img[1] / img[2], l: ll, m: mm})
            want = section(cone_first_principles(Sv, ll), mm)
            assert proportional(got[0], want) or proportional(got[1], want)


def test_join_and_meet_at_rational_points():
    """Join: both image points of two sphere points lie on the join; meet: both points lie on both line
    images (sections of the cones from first principles)."""
    for a, b in zip(unit_normals(11, 3), unit_normals(12, 3), strict=True):
        n, mv = sp.Matrix([a[nx], a[ny], a[nz]]), sp.Matrix([b[nx], b[ny], b[nz]])
        pt = {nx: n[0], ny: n[1], nz: n[2], mx: mv[0], my: mv[1], mz: mv[2], l: R(3, 5), m: R(1, 2)}
        J = at("duality.join", pt)
        for P in (n, mv):
            for sign in (1, -1):
                img = sphere_image(R(3, 5), R(1, 2), P, sign)
                assert exact((img.T * J * img)[0]) == 0
        for M_ in at("duality.meet", pt):
            for N_ in (n, mv):
                C = section(cone_first_principles(N_, R(3, 5)), R(1, 2))
                assert exact((M_.T * C * M_)[0]) == 0
    X = sp.Matrix([nx, ny, nz]).cross(sp.Matrix([mx, my, mz]))
    r = sp.sqrt(X.dot(X))
    assert_holds("duality.meet", ((l + m) * X[0], (l + m) * X[1], -X[2] + (-1) ** INDEX * l * r))


# -- Section 5: Eq. (4) and the affine map ------------------------------------------------------------

# normals (p_x, p_y, 1) with 1 + |p|^2 a square: the exact circles have rational radii
_NORMALS = ((R(3, 4), 0), (0, R(4, 3)), (R(-12, 5), 0))


def test_eq4_solution_recovers_the_camera_from_exact_circles():
    for cx_, cy_, f_ in ((R(3, 7), R(-2, 5), R(11, 3)), (R(-5), R(1, 2), R(1, 4))):
        pt = {}
        for k, (px, py) in enumerate(_NORMALS):
            pt[S.dxs[k]] = cx_ - 2 * f_ * px
            pt[S.dys[k]] = cy_ - 2 * f_ * py
            pt[S.rs[k]] = 2 * f_ * sp.sqrt(1 + px**2 + py**2)
        assert list(at("calibration.eq4.solution", pt)) == [cx_, cy_, f_]
        assert list(at("calibration.eq4.linear_solution", pt)) == [cx_, cy_, cx_**2 + cy_**2 + 4 * f_**2]


def test_eq4_solution_minimises_eq4_for_inconsistent_circles():
    """Three circles that no camera explains exactly: the quantity is the minimiser of Eq. (4) (its
    gradient vanishes), and (c_x, c_y, u) solves the three linear equations."""
    data = {
        S.dxs[0]: R(1),
        S.dys[0]: R(2),
        S.rs[0]: R(7, 2),
        S.dxs[1]: R(-3),
        S.dys[1]: R(1, 2),
        S.rs[1]: R(5),
        S.dxs[2]: R(2),
        S.dys[2]: R(-4),
        S.rs[2]: R(6),
    }
    cx_, cy_, f_ = sp.symbols("c_x c_y f", real=True)
    E = sum(
        ((data[S.dxs[k]] - cx_) ** 2 + (data[S.dys[k]] - cy_) ** 2 + 4 * f_**2 - data[S.rs[k]] ** 2) ** 2
        for k in range(3)
    )
    sol = at("calibration.eq4.solution", data)
    assert all(
        sp.radsimp(sp.diff(E, v).subs({cx_: sol[0], cy_: sol[1], f_: sol[2]})) == 0 for v in (cx_, cy_, f_)
    )
    lin = at("calibration.eq4.linear_solution", data)
    for k in range(3):
        row = -2 * data[S.dxs[k]] * lin[0] - 2 * data[S.dys[k]] * lin[1] + lin[2]
        assert row == data[S.rs[k]] ** 2 - data[S.dxs[k]] ** 2 - data[S.dys[k]] ** 2


def test_affine_restorer_makes_observed_circles_circles():
    """The observed parabolic line image under K = [[f, tau f, c_x], [0, alpha f, c_y], [0, 0, 1]] (a circle
    seen through K), mapped by the quantity's B, is a circle again."""
    assert_holds(
        "calibration.affine.restorer",
        r"\begin{pmatrix} 1 & -\frac{\tau}{\alpha} \\ 0 & \frac{1}{\alpha} \end{pmatrix}",
    )
    for a_, t_ in ((R(9, 8), R(1, 10)), (R(1, 3), R(-2, 3))):
        B = at("calibration.affine.restorer", {S.alpha: a_, S.tau: t_})
        K = sp.Matrix([[2, 2 * t_, R(1, 3)], [0, 2 * a_, -1], [0, 0, 1]])
        circle = sp.Matrix([[1, 0, -3], [0, 1, 1], [-3, 1, R(1, 2)]])
        observed = K.inv().T * circle * K.inv()
        Bh = sp.diag(B, 1)
        restored = Bh.inv().T * observed * Bh.inv()
        assert restored[0, 1] == 0 and restored[0, 0] == restored[1, 1]


# -- the unified model: xi and gamma in mirror terms --------------------------------------------------


@pytest.mark.parametrize("case", CASES)
def test_xi_gamma_reproduce_the_mirror_image(case):
    """OpenCV's model u = gamma x_s/(z_s + xi) on X_cv = (x, -y, -z) reproduces the traced mirror image
    (v reversed), at rational points with |X| rational."""
    pts = {
        "elliptic": {eps: R(1, 2), p: R(3, 4)},
        "hyperbolic": {eps: R(3), p: R(2, 5)},
        "parabolic": {p: R(3, 4)},
        "perspective": {f: R(5, 4)},
    }[case]
    xi_, gamma_ = at(f"unified.{case}.xi", pts), at(f"unified.{case}.gamma", pts)
    mirror = (
        optics.PlanarMirror(pts[f])
        if case == "perspective"
        else optics.ConicMirror(pts.get(eps, 1), 2 * pts[p])
    )
    for X in SCENE:
        with mpmath.workdps(50):
            Xm = [mpmath.mpf(c.p) / c.q for c in X]
            r = mpmath.sqrt(sum(c**2 for c in Xm))
            xs, ys, zs = Xm[0] / r, -Xm[1] / r, -Xm[2] / r
            g_, k_ = mpmath.mpf(sp.N(gamma_, 60)), mpmath.mpf(sp.N(xi_, 60))
            u, v = g_ * xs / (zs + k_), g_ * ys / (zs + k_)
            traced = _traced(mirror, X)
            assert abs(u - traced[0]) + abs(-v - traced[1]) < mpmath.mpf(10) ** -30
    assert_holds("unified.hyperbolic.xi", r"\frac{2\epsilon}{1+\epsilon^2}")
    assert_holds("unified.hyperbolic.gamma", r"\frac{4\epsilon p}{1+\epsilon^2}")


# -- a wrong formula for every new quantity fails ------------------------------------------------------

WRONG = [
    ("lemma2.step3.l_swapped", r"\frac{2\epsilon}{1+\epsilon^2}"),
    ("lemma2.step3.m_swapped", r"\frac{2\epsilon(1-\lambda) - \mu(1-\epsilon^2)}{1+\epsilon^2}"),
    *[(f"theorem1.{c}.lambda", "4p") for c in ("elliptic", "parabolic", "hyperbolic")],
    ("theorem1.perspective.lambda", r"2f\epsilon(\epsilon^2 - 1)"),
    *[(f"theorem1.{c}.mu", "p") for c in ("elliptic", "parabolic", "hyperbolic")],
    ("theorem1.perspective.mu", "3f"),
    ("theorem1.perspective.F2_2d", "(0, 4f, 1)"),
    (
        "theorem1.elliptic.image",
        r"(4\epsilon p x, 4\epsilon p y, 2\epsilon\sqrt{x^2+y^2+z^2} + (1+\epsilon^2) z)",
    ),
    (
        "theorem1.hyperbolic.image",
        r"(4\epsilon p x, 4\epsilon p y, 2\epsilon\sqrt{x^2+y^2+z^2} + (1+\epsilon^2) z)",
    ),
    (
        "theorem1.parabolic.image",
        r"(\frac{2p x}{\sqrt{x^2+y^2+z^2} + z}, \frac{2p y}{\sqrt{x^2+y^2+z^2} + z})",
    ),
    ("theorem1.perspective.image", r"(\frac{f x}{z}, \frac{f y}{z})"),
    ("theorem1.elliptic.images", r"(4\epsilon p x, 4\epsilon p y, \pm 2\epsilon\sqrt{x^2+y^2+z^2} + z)"),
    ("theorem1.hyperbolic.images", r"(4\epsilon p x, 4\epsilon p y, \pm 2\epsilon\sqrt{x^2+y^2+z^2} + z)"),
    ("theorem1.parabolic.images", r"(2p x, 2p y, \pm\sqrt{x^2+y^2+z^2} + z)"),
    ("point_images.radius", r"\frac{(l+m)\sqrt{x^2+y^2}}{l\sqrt{x^2+y^2+z^2} - z}"),
    ("point_images.parabolic.radius", r"\frac{(1+m)\sqrt{x^2+y^2}}{\sqrt{x^2+y^2+z^2} - z}"),
    ("point_images.parabolic.pair", r"(\frac{(1+m)^2 x}{x^2+y^2}, \frac{(1+m)^2 y}{x^2+y^2})"),
    (
        "point_images.pair",
        r"(-(l+m)x(l(l+m) \mp \sqrt{(l+m)^2 + (1-l^2)(x^2+y^2)}), -(l+m)y(l(l+m) \mp \sqrt{(l+m)^2 + "
        r"(1-l^2)(x^2+y^2)}), l(l+m)^2 + l(x^2+y^2) \pm (l+m)\sqrt{(l+m)^2 + (1-l^2)(x^2+y^2)})",
    ),
    (
        "line_image.cone",
        r"\begin{pmatrix} l^2n_z^2 + (l^2-1)n_x^2 & (l^2-1)n_xn_y & -n_xn_z & l n_z n_x \\ "
        r"(l^2-1)n_xn_y & l^2n_z^2 + (l^2-1)n_y^2 & -n_yn_z & l n_z n_y \\ "
        r"-n_xn_z & -n_yn_z & -n_z^2 & l n_z^2 \\ l n_z n_x & l n_z n_y & l n_z^2 & l^2 n_z^2 \end{pmatrix}",
    ),
    ("line_image.dual_conic", r"\begin{pmatrix} 1 & 0 & 0 \\ 0 & 1 & 0 \\ 0 & 0 & -(l+m)^2 \end{pmatrix}"),
    ("horizon.conic", r"\begin{pmatrix} l^2 & 0 & 0 \\ 0 & l^2 & 0 \\ 0 & 0 & -(l-m)^2 \end{pmatrix}"),
    ("horizon.perspective", "(1, 0, 0)"),
    ("line_image.conic_any_l", r"\begin{pmatrix} 1 & 0 & 0 \\ 0 & 1 & 0 \\ 0 & 0 & -(l+m)^2 \end{pmatrix}"),
    ("line_image.foci_any_l", r"((l+m)n_x, (l+m)n_y, (-1)^i\sqrt{1-l^2-n_z})"),
    ("line_image.center_any_l", "((l+m)n_x, (l+m)n_y, n_z)"),
    ("line_image.eccentricity", r"\frac{(1-l^2)(n_x^2+n_y^2)}{l^2 n_z^2}"),
    (
        "line_image.parabolic.circle",
        r"\begin{pmatrix} 1 & 0 & 0 \\ 0 & 1 & 0 \\ 0 & 0 & -(1+m)^2 \end{pmatrix}",
    ),
    ("line_image.parabolic.center", r"(\frac{(1+m)n_x}{n_z}, \frac{(1+m)n_y}{n_z})"),
    ("line_image.parabolic.radius", r"\frac{1+m}{n_z}"),
    ("line_image.perspective.line", "(n_x, n_y, m n_z)"),
    (
        "line_image.perspective.conic",
        r"\begin{pmatrix} n_x^2 & 0 & 0 \\ 0 & n_y^2 & 0 \\ 0 & 0 & m^2 n_z^2 \end{pmatrix}",
    ),
    ("line_image.radial_line", "(n_y, -n_x, 0)"),
    ("duality.foci_map", r"((l+m)n_x, (l+m)n_y, -n_z \pm l)"),
    ("duality.foci_map_inverse", r"\begin{pmatrix} 1 & 0 & 0 \\ 0 & 1 & 0 \\ 0 & 0 & (-1)^i \end{pmatrix}"),
    ("duality.join", r"\begin{pmatrix} 1 & 0 & 0 \\ 0 & 1 & 0 \\ 0 & 0 & -(l+m)^2 \end{pmatrix}"),
    ("duality.meet", r"((l+m)(n_x+m_x), (l+m)(n_y+m_y), \pm l - n_z - m_z)"),
    (
        "calibration.eq4.solution",
        r"(\frac{d_{x1}+d_{x2}+d_{x3}}{3}, \frac{d_{y1}+d_{y2}+d_{y3}}{3}, \frac{r_1}{2})",
    ),
    (
        "calibration.eq4.linear_solution",
        r"(\frac{d_{x1}+d_{x2}+d_{x3}}{3}, \frac{d_{y1}+d_{y2}+d_{y3}}{3}, r_1^2)",
    ),
    ("calibration.affine.restorer", r"\begin{pmatrix} 1 & \tau \\ 0 & \alpha \end{pmatrix}"),
    *[(f"unified.{c}.xi", r"\frac{2\epsilon}{1-\epsilon^2}") for c in ("elliptic", "hyperbolic")],
    ("unified.parabolic.xi", "0"),
    ("unified.perspective.xi", "1"),
    *[(f"unified.{c}.gamma", r"\frac{2\epsilon p}{1+\epsilon^2}") for c in ("elliptic", "hyperbolic")],
    ("unified.parabolic.gamma", "p"),
    ("unified.perspective.gamma", "2f"),
]


@pytest.mark.parametrize(("name", "latex"), WRONG, ids=[n for n, _ in WRONG])
def test_wrong_formula_fails(name, latex):
    v = check(name, latex)
    assert v.verdict == "fails", (name, v.verdict, v.certificate.detail)
    assert v.certificate.kind == "counterexample" and exit_code(v) == 1


# -- the parser reads the paper's own spellings --------------------------------------------------------


def test_parser_reads_the_paper_spellings():
    assert parse(r"\frac{1}{\epsilon'}") == 1 / S.epsd
    assert parse(r"1+{\epsilon'}^2") == 1 + S.epsd**2
    assert parse(r"d_x^1 + d_{y2} + d_{x,3} + r_1") == S.dxs[0] + S.dys[1] + S.dxs[2] + S.rs[0]
    # Corollary 3 as printed, middle step: l(1/eps') is l(eps')
    assert_holds(
        "theorem1.corollary3.l_prime", r"\frac{2\frac{1}{\epsilon'}}{1+\left(\frac{1}{\epsilon'}\right)^2}"
    )
