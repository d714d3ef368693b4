"""Section 5: the certified calibration claims, and the numeric calibration algorithms.

Noise bounds. Under Gaussian pixel noise of standard deviation sigma the Sampson distances are, to first
order, the perpendicular components of the noise (standard deviation sigma), so the Gauss-Newton
covariance ``s^2 (J^T J)^-1`` reported with each calibration is the first-order (Cramer-Rao) covariance
of the estimate. The tests require every intrinsic error to be below 5 predicted standard deviations
(a first-order Gaussian tail probability below 1e-6 per parameter), and, as an absolute sanity check
for the Fig. 10 grid at sigma = 0.5 px, |dc| < 2.5 px and |df|/f < 0.6 % (the Monte Carlo means are
about 0.65 px and 0.12 %, see ``demo_table``).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import sympy as sp

from proofs.kernel.engine import decide, recheck
from proofs.kernel.registry import CLAIMS
from proofs.paper import sec5_calibration as sec5
from proofs.witnesses import calibration as cal

TRUTH = {"cx": 517.3, "cy": 503.9, "f": 200.0}

# --------------------------------------------------------------------------------------------------
# Certified claims
# --------------------------------------------------------------------------------------------------

EXPECTED_FAILS = {"calibration.affine.unique_modulo_scale_literal"}
CAL_IDS = sorted(c for c in CLAIMS if c.startswith("calibration."))


def test_claims_registered():
    for cid in (
        "calibration.count.perspective",
        "calibration.count.parabolic",
        "calibration.count.hyperbolic",
        "calibration.parabolic.sphere_fig9",
        "calibration.eq4.recovers",
        "calibration.eq4.two_circles_rank",
        "calibration.affine.same_quadratic_part",
    ):
        assert cid in CLAIMS


@pytest.mark.parametrize("cid", CAL_IDS)
def test_claim_verdict(cid):
    c = CLAIMS[cid]
    v = c.run()
    expected = "fails" if cid in EXPECTED_FAILS else "holds"
    assert v.verdict == expected, f"{cid}: {v.verdict}: {v.certificate.detail}"
    assert recheck(v.certificate, c.domain)


def test_counting_values():
    # the numbers behind the claims, stated plainly
    assert sec5.deficits_by_n("perspective", 0) == [3, 3, 3, 3]
    assert sec5.deficits_by_n("parabolic", 0) == [2, 1, 0, 0]
    assert sec5.deficits_by_n("hyperbolic", 0) == [1, 0, 0, 0]
    assert sec5.deficits_by_n("parabolic+affine", 0, (1, 2, 3)) == [2, 1, 0]
    pencil = sec5.random_normals(4, great_circle=sec5.PENCIL)
    assert sec5.rank_deficits("parabolic", pencil) == (1, 1)


@pytest.mark.parametrize("model", ["parabolic+affine", "hyperbolic"])
def test_jacobian_against_plain_differentiation(model):
    # independent of the Poly arithmetic in full_jacobian: differentiate the expression tree
    case, _, extra = model.partition("+")
    scale = sec5.g if case == "hyperbolic" else sec5.f
    K = sec5.camera_matrix(scale, aspect=sec5.alpha, skew=sec5.tau) if extra else sec5.camera_matrix(scale)
    C = sec5.sphere_conic(case).subs({sec5.nx: sec5.a_, sec5.ny: sec5.b_, sec5.nz: 1}, simultaneous=True)
    O = (K.inv().T * C * K.inv()) * sp.Matrix(K).det() ** 2
    unknowns = (*sec5.INTRINSICS[model], sec5.a_, sec5.b_, sec5.s_)
    ((a, b),) = sec5.random_normals(1)
    point = {**sec5.TRUE_INTRINSICS, sec5.a_: a, sec5.b_: b, sec5.s_: 1}
    rows = [
        [sp.diff(sec5.s_ * O[i, j], v).xreplace(point) for v in unknowns]
        for i, j in ((0, 0), (0, 1), (0, 2), (1, 1), (1, 2), (2, 2))
    ]
    assert (sp.Matrix(rows) - sec5.full_jacobian(model, [(a, b)])).applyfunc(sp.cancel).is_zero_matrix


@pytest.mark.parametrize(
    ("model", "wrong"),
    [
        ("perspective", [0, 0, 0, 0]),  # "perspective calibrates"
        ("parabolic", [2, 0, 0, 0]),  # "two lines suffice for the parabolic camera"
        ("hyperbolic", [1, 1, 0, 0]),  # "the hyperbolic camera needs three lines"
        ("parabolic+affine", [2, 0, 0, 0]),  # naive count (5 constraints per ellipse) says 2 lines
    ],
)
def test_wrong_count_fails(model, wrong):
    v = decide("equal", sec5.deficits_by_n(model, 0), [sp.Integer(w) for w in wrong], sec5.D_CONST)
    assert v.verdict == "fails"
    assert recheck(v.certificate, sec5.D_CONST)


def test_wrong_sphere_height_fails():
    # (c_x, c_y, f) instead of (c_x, c_y, 2f)
    v = decide("equal", sec5.sphere_point(), sp.Matrix([sec5.cx, sec5.cy, sec5.f]), sec5.D_PAR)
    assert v.verdict == "fails"
    assert recheck(v.certificate, sec5.D_PAR)


# --------------------------------------------------------------------------------------------------
# The numeric model agrees with the certified one
# --------------------------------------------------------------------------------------------------


def _normalise(C):
    C = np.asarray(C, dtype=float)
    C = C / np.linalg.norm(C)
    return C * np.sign(C.flat[np.argmax(np.abs(C))])


@pytest.mark.parametrize("l", [sp.Rational(1), sp.Rational(4, 5), sp.Rational(1, 3)])
def test_numeric_conic_matches_symbolic(l):
    n = (sp.Rational(2, 7), sp.Rational(-3, 7), sp.Rational(6, 7))
    vals = {sec5.cx: sp.Rational(51, 2), sec5.cy: -7, sec5.g: sp.Rational(40, 3)}
    vals.update({sec5.alpha: sp.Rational(11, 10), sec5.tau: sp.Rational(1, 20)})
    C = sec5.conic_direct_lm(l, 1 - l).subs({sec5.nx: n[0], sec5.ny: n[1], sec5.nz: n[2]})
    K = sec5.camera_matrix(sec5.g, aspect=sec5.alpha, skew=sec5.tau).xreplace(vals)
    sym = np.array(sec5.observe(C, K).evalf(), dtype=float)
    Kn = cal.camera_matrix(25.5, -7.0, 40 / 3, 1.1, 0.05)
    num = cal.line_image_conics(np.array([[2, -3, 6]]) / 7, float(l), Kn)[0]
    assert np.allclose(_normalise(sym), _normalise(num), atol=1e-12)


@pytest.mark.parametrize("l", [1.0, 0.9, 0.4])
def test_project_lift_and_points_on_conics(l):
    rng = np.random.default_rng(3)
    K = cal.camera_matrix(300.0, 250.0, 150.0, 1.02, 0.01)
    X = rng.standard_normal((50, 3))
    X[:, 2] = -np.abs(X[:, 2]) - 0.2
    U = X / np.linalg.norm(X, axis=1)[:, None]
    q = cal.project(X, l, K)
    assert np.allclose(cal.lift(q, l, K), U, atol=1e-12)
    n = np.cross(U[0], U[1])
    n /= np.linalg.norm(n)
    pts = cal.project(np.outer(np.linspace(-1, 1, 9), U[1] - U[0]) + U[0], l, K)
    C = cal.line_image_conics(n, l, K)
    assert np.max(np.abs(cal.sampson_distances(np.repeat(C, len(pts), axis=0), pts))) < 1e-9


def test_eq4_numeric_matches_exact_closed_form():
    vals = {sec5.cx: sp.Rational(3, 2), sec5.cy: sp.Rational(-5, 4), sec5.f: sp.Rational(7, 3)}
    ps = [(sp.Rational(1, 2), sp.Rational(1, 3)), (sp.Rational(-2), sp.Rational(1, 5)), (sp.Rational(1), 2)]
    ddx, ddy, rr2 = ([sp.nsimplify(e).xreplace(vals) for e in col] for col in sec5.exact_circles(ps))
    assert sec5.eq4_closed_form(ddx, ddy, rr2) == sp.Matrix([vals[sec5.cx], vals[sec5.cy], vals[sec5.f]])
    circles = [
        cal.Circle(float(a), float(b), math.sqrt(float(r))) for a, b, r in zip(ddx, ddy, rr2, strict=True)
    ]
    assert np.allclose(cal.eq4_closed_form(circles), (1.5, -1.25, 7 / 3), rtol=1e-12)


@pytest.mark.parametrize("fit", [cal.fit_circle_kasa, cal.fit_circle_pratt, cal.fit_circle])
def test_circle_fits_exact(fit):
    t = np.linspace(0.3, 1.4, 12)
    P = np.column_stack([12.5 + 80 * np.cos(t), -3 + 80 * np.sin(t)])
    c = fit(P)
    assert np.allclose([c.cx, c.cy, c.r], [12.5, -3, 80], rtol=1e-10, atol=1e-9)


def test_conic_fit_exact():
    t = np.linspace(0, 2, 15)
    P = np.column_stack([3 + 5 * np.cos(t) - np.sin(t), 1 + 2 * np.sin(t)])
    C = cal.fit_conic(P)
    h = np.column_stack([P, np.ones(len(P))])
    assert np.max(np.abs(np.einsum("ki,ij,kj->k", h, C, h))) < 1e-12


# --------------------------------------------------------------------------------------------------
# Calibration: exact data
# --------------------------------------------------------------------------------------------------


def _scene(l=1.0, g=400.0, aspect=1.0, skew=0.0):
    K = cal.camera_matrix(TRUTH["cx"], TRUTH["cy"], g, aspect, skew)
    return cal.render_grid(K, l=l)


def _true_normals(scene):
    out = []
    for st in scene.grid_coords:
        X = [scene.origin + s * scene.axes[0] + t * scene.axes[1] for s, t in (st[0], st[-1])]
        n = np.cross(X[0], X[1])
        out.append(n / np.linalg.norm(n))
    return np.array(out)


def test_parabolic_exact():
    scene = _scene()
    r = cal.calibrate_parabolic(scene.lines)
    for got, want in ((r.cx, TRUTH["cx"]), (r.cy, TRUTH["cy"]), (r.f, TRUTH["f"])):
        assert abs(got - want) <= 1e-9 * abs(want)
    assert np.allclose(r.closed_form, (TRUTH["cx"], TRUTH["cy"], TRUTH["f"]), rtol=1e-9)
    assert np.allclose(np.abs(np.sum(r.normals * _true_normals(scene), axis=1)), 1, atol=1e-12)
    assert r.rms < 1e-8


def test_parabolic_exact_aspect_skew():
    scene = _scene(aspect=1.04, skew=0.012)
    r = cal.calibrate_parabolic(scene.lines, aspect_skew=True)
    assert abs(r.cx - TRUTH["cx"]) < 1e-9 * TRUTH["cx"] and abs(r.cy - TRUTH["cy"]) < 1e-9 * TRUTH["cy"]
    assert abs(r.f - TRUTH["f"]) < 1e-9 * TRUTH["f"]
    assert abs(r.aspect - 1.04) < 1e-9 and abs(r.skew - 0.012) < 1e-9


def test_central_exact():
    l, g = 0.8, 240.0
    r = cal.calibrate_central(_scene(l=l, g=g).lines)
    assert abs(r.cx - TRUTH["cx"]) < 1e-9 * TRUTH["cx"] and abs(r.cy - TRUTH["cy"]) < 1e-9 * TRUTH["cy"]
    assert abs(r.g - g) < 1e-9 * g and abs(r.l - l) < 1e-9
    assert abs(2 * r.eps_hyperbolic / (1 + r.eps_hyperbolic**2) - l) < 1e-9
    assert abs(r.eps_hyperbolic * r.eps_elliptic - 1) < 1e-12


def test_central_exact_from_two_lines():
    # Sec. 5: "with only two lines ... we can still perform a calibration" (hyperbolic), constructively
    l, g = 0.8, 240.0
    scene = _scene(l=l, g=g)
    r = cal.calibrate_central([scene.lines[0], scene.lines[9]])
    assert abs(r.cx - TRUTH["cx"]) < 1e-8 * TRUTH["cx"] and abs(r.g - g) < 1e-8 * g and abs(r.l - l) < 1e-9


def test_demo_noise_free_and_optical_witness():
    assert cal.optics_witness(_scene()) < 1e-9
    d = cal.demo(0.0, trials=1)
    assert d["dc"] < 1e-8 and d["df"] < 1e-8 and d["normal"] < 1e-6 and d["rect"] < 1e-6


# --------------------------------------------------------------------------------------------------
# Calibration: noisy data
# --------------------------------------------------------------------------------------------------


@pytest.mark.parametrize("seed", [1, 2])
def test_parabolic_noise_within_predicted_bounds(seed):
    scene = _scene()
    rng = np.random.default_rng(seed)
    r = cal.calibrate_parabolic([P + 0.5 * rng.standard_normal(P.shape) for P in scene.lines])
    assert abs(r.cx - TRUTH["cx"]) < 5 * r.std["cx"]
    assert abs(r.cy - TRUTH["cy"]) < 5 * r.std["cy"]
    assert abs(r.f - TRUTH["f"]) < 5 * r.std["f"]
    assert math.hypot(r.cx - TRUTH["cx"], r.cy - TRUTH["cy"]) < 2.5
    assert abs(r.f - TRUTH["f"]) / TRUTH["f"] < 0.006
    assert 0.4 < r.rms < 0.6  # the residual RMS estimates sigma


def test_central_noise_within_predicted_bounds():
    l, g = 0.9, 270.0
    scene = _scene(l=l, g=g)
    rng = np.random.default_rng(11)
    r = cal.calibrate_central([P + 0.3 * rng.standard_normal(P.shape) for P in scene.lines])
    assert abs(r.cx - TRUTH["cx"]) < 5 * r.std["cx"] and abs(r.cy - TRUTH["cy"]) < 5 * r.std["cy"]
    if not r.l_at_bound:
        assert abs(r.l - l) < 5 * r.std["l"] and abs(r.g - g) < 5 * r.std["g"]


def test_rectify_image_shape():
    scene = _scene()
    img = cal.render_image(scene, shape=(200, 200), samples=50)
    out = cal.rectify_image(img, 1.0, scene.K, scene.normal, scene.axes[0], extent=1.0, size=32)
    assert out.shape == (32, 32) and out.dtype == np.uint8


# --------------------------------------------------------------------------------------------------
# Bad input
# --------------------------------------------------------------------------------------------------


def _arc(cx, cy, r, n=10, t0=0.0, t1=1.5):
    t = np.linspace(t0, t1, n)
    return np.column_stack([cx + r * np.cos(t), cy + r * np.sin(t)])


def _parallel_lines(k=4):
    # lines in space all parallel to D: their normals lie on one great circle
    D = np.array([1.0, 0.3, 0.0])
    K = cal.camera_matrix(TRUTH["cx"], TRUTH["cy"], 400.0)
    s = np.linspace(-1, 1, 20)
    return [cal.project(np.outer(s, D) + np.array([0.0, 0.2 * i - 0.3, -1.0]), 1.0, K) for i in range(k)]


@pytest.mark.parametrize(
    ("lines", "message"),
    [
        ([_arc(0, 0, 5), _arc(3, 1, 7)], "at least 3 needed"),
        ([_arc(0, 0, 5), _arc(3, 1, 7), np.array([[0.0, 1.0], [np.nan, 2.0], [3.0, 4.0]])], "NaN"),
        ([_arc(0, 0, 5), _arc(3, 1, 7), _arc(1, 1, 4)[:2]], "at least 3 needed"),
        ([_arc(0, 0, 5), _arc(3, 1, 7), np.zeros((4, 3))], "shape"),
        (_parallel_lines(), "circle centres are collinear"),
        ([_arc(0, 0, 1), _arc(100, 0, 1), _arc(0, 100, 1)], "no real focal length"),
    ],
)
def test_parabolic_bad_input(lines, message):
    with pytest.raises(ValueError, match=message):
        cal.calibrate_parabolic(lines)


def test_straight_line_image_is_a_constraint_not_an_error():
    # collinear points are a straight line image (a line through the image centre), not bad input: with
    # two circles they fix (c, f) exactly (3 conditions, 3 unknowns)
    lines = [_arc(0, 0, 5), _arc(3, 1, 7), np.column_stack([np.arange(5.0), 2 * np.arange(5.0)])]
    r = cal.calibrate_parabolic(lines)
    assert r.straight == (2,) and abs(r.cy - 2 * r.cx) < 1e-9 and r.rms < 1e-9
    for c in r.circles[:2]:  # the circles are images under the returned camera: |d - c|^2 + 4 f^2 = r^2
        assert abs((c.cx - r.cx) ** 2 + (c.cy - r.cy) ** 2 + 4 * r.f**2 - c.r**2) < 1e-8
    rc = cal.calibrate_central(
        [_arc(0, 0, 5), _arc(1, 2, 6), np.column_stack([np.arange(6.0), np.arange(6.0)])]
    )
    assert rc.straight == (2,) and abs(rc.cy - rc.cx) < 1e-9 and rc.rms < 1e-9


def test_bad_input_misc():
    with pytest.raises(ValueError, match="at least 3 circles"):
        cal.eq4_closed_form([cal.Circle(0, 0, 1), cal.Circle(1, 0, 1)])
    with pytest.raises(ValueError, match="sequence of point arrays"):
        cal.calibrate_parabolic(_arc(0, 0, 5))
    with pytest.raises(ValueError, match="unknown circle fit method"):
        cal.fit_circle(_arc(0, 0, 5), method="hough")
    with pytest.raises(ValueError, match="at least 2 needed"):
        cal.calibrate_central([_arc(0, 0, 5)])
    with pytest.raises(ValueError, match="centre_guess"):
        cal.calibrate_central([_arc(0, 0, 5), _arc(1, 2, 6)], centre_guess=(np.nan, 0))
    with pytest.raises(ValueError, match="line image 2: .*all points coincide"):
        cal.calibrate_central([_arc(0, 0, 5), _arc(1, 2, 6), np.zeros((6, 2))])


def test_parabolic_without_refinement_is_the_closed_form():
    rng = np.random.default_rng(8)
    noisy = [P + 0.5 * rng.standard_normal(P.shape) for P in _scene().lines]
    r = cal.calibrate_parabolic(noisy, refine=False)
    assert np.allclose((r.cx, r.cy, r.f), r.closed_form, rtol=1e-12) and r.goodness is None
    assert abs(r.cx - TRUTH["cx"]) < 5 * r.std["cx"] and abs(r.f - TRUTH["f"]) < 5 * r.std["f"]
