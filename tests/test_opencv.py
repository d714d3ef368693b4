"""catadioptric.opencv: OpenCV's conventions in pixels, on the certified sphere model.

project_points against cv2.omnidir.projectPoints (random and near-boundary points, with and without
distortion, pose and skew), the validity flags against Kalibr's and Basalt's rule, unproject_pixels as its
inverse (rays and pixels round-trip; the flag where the distortion cannot be inverted), the UCM of Basalt and
Kalibr against Mei's model, and bad input.
"""

from __future__ import annotations

import doctest
import subprocess
import sys

import mpmath as mp
import numpy as np
import pytest
from catadioptric import opencv
from catadioptric.opencv import (
    omnidir_from_ucm,
    project_points,
    rodrigues,
    ucm_from_omnidir,
    unproject_pixels,
)

cv2 = pytest.importorskip("cv2", reason="opencv-contrib-python-headless is a test dependency")

K_SKEW = np.array([[412.5, 1.75, 331.0], [0.0, 398.0, 247.5], [0.0, 0.0, 1.0]])
K_PLAIN = np.array([[300.0, 0.0, 320.0], [0.0, 300.0, 240.0], [0.0, 0.0, 1.0]])
D_MILD = np.array([-0.12, 0.03, 1.5e-3, -8e-4])
XIS = (0.0, 0.3, 0.8, 1.0)
RTOL = 1e-10


def cv2_project(X, K, xi, D=None, rvec=None, tvec=None):
    rvec = np.zeros(3) if rvec is None else np.asarray(rvec, float)
    tvec = np.zeros(3) if tvec is None else np.asarray(tvec, float)
    D = np.zeros((1, 4)) if D is None else np.asarray(D, float).reshape(1, 4)
    img, _ = cv2.omnidir.projectPoints(
        np.ascontiguousarray(X, float).reshape(-1, 1, 3), rvec.reshape(3, 1), tvec.reshape(3, 1), K, xi, D
    )
    return img.reshape(-1, 2)


def near_boundary(xi: float, margins, rng, n_per=40) -> np.ndarray:
    """Camera-frame points with z_s + xi = margin (just on the seen side of the projection centre)."""
    out = []
    for e in margins:
        zs = -xi + e
        rho = np.sqrt((1 - zs) * (1 + zs))
        phi = rng.uniform(0, 2 * np.pi, n_per)
        d = rng.uniform(0.5, 20.0, n_per)
        out.append(d[:, None] * np.column_stack([rho * np.cos(phi), rho * np.sin(phi), np.full(n_per, zs)]))
    return np.vstack(out)


def seen(X: np.ndarray, xi: float) -> np.ndarray:
    """Kalibr's OmniProjection and Basalt's UCM rule for xi <= 1: z > -xi |X|."""
    return X[:, 2] > -xi * np.linalg.norm(X, axis=1)


def assert_close(ours, ref, rtol=RTOL):
    err = np.abs(ours - ref).max(axis=1) / np.maximum(1.0, np.abs(ref).max(axis=1))
    assert err.max() <= rtol, f"worst relative difference {err.max():.3g} at {ref[np.argmax(err)]}"
    return err.max()


@pytest.mark.parametrize("xi", XIS)
@pytest.mark.parametrize("distorted", [False, True], ids=["no-distortion", "distortion"])
def test_project_points_matches_cv2_omnidir(xi, distorted):
    rng = np.random.default_rng(int(1000 * xi) + distorted)
    D = D_MILD if distorted else None
    X = rng.normal(size=(2000, 3)) * rng.uniform(0.1, 50.0, size=(2000, 1))
    for K, rvec, tvec in (
        (K_PLAIN, None, None),
        (K_SKEW, None, None),
        (K_SKEW, np.array([0.3, -1.1, 2.0]), np.array([0.2, -0.5, 1.5])),
        (K_SKEW, np.array([1e-9, 0.0, -2e-9]), np.array([0.0, 0.0, 1e-3])),
    ):
        uv, valid = project_points(X, K, xi, D, rvec, tvec)
        ref = cv2_project(X, K, xi, D, rvec, tvec)
        R = cv2.Rodrigues(np.zeros(3) if rvec is None else rvec)[0]
        Xc = X @ R.T + (0 if tvec is None else tvec)
        assert np.array_equal(valid, seen(Xc, xi)), "valid is exactly Kalibr's and Basalt's rule"
        assert valid.sum() > 800
        assert np.isnan(uv[~valid]).all() and np.isfinite(uv[valid]).all()
        worst = assert_close(uv[valid], ref[valid])
        print(f"xi={xi} D={distorted} skew={K[0, 1]} pose={rvec is not None}: worst rel. diff {worst:.2e}")


@pytest.mark.parametrize("xi", XIS)
@pytest.mark.parametrize("distorted", [False, True], ids=["no-distortion", "distortion"])
def test_project_points_near_the_boundary(xi, distorted):
    """Points just on the seen side of the horizon z_s = -xi, where the pixels grow without bound.

    To margins z_s + xi of 1e-4, cv2 and this library agree to 1e-10. Closer, the pixel is ill-conditioned
    for 0 < xi < 1 (its condition number kappa grows as xi / margin: no evaluation in doubles does better
    than about kappa ulp); a 50-digit evaluation of the model checks the generated code's bound 4 + 2 kappa
    ulp there. At xi = 1 the pixel stays well conditioned: this library is exact to a few ulp, while cv2's
    z_s + xi cancels (its error grows as 1e-16 / margin)."""
    rng = np.random.default_rng(7 + int(10 * xi))
    D = D_MILD if distorted else None
    X = near_boundary(xi, [1e-1, 1e-2, 1e-3, 1e-4], rng)
    uv, valid = project_points(X, K_SKEW, xi, D)
    assert valid.all()
    worst = assert_close(uv, cv2_project(X, K_SKEW, xi, D))
    print(f"xi={xi} D={distorted}: near the boundary, worst relative difference vs cv2 {worst:.2e}")

    X = near_boundary(xi, [1e-5, 1e-7, 1e-10, 1e-12], rng, n_per=8)
    uv, valid = project_points(X, K_SKEW, xi, D)
    assert valid.all()
    cv = cv2_project(X, K_SKEW, xi, D)
    ours_ulp, cv_ulp, kappas = [], [], []
    for p, got, theirs in zip(X, uv, cv, strict=True):
        ref, kappa = reference_pixel(p, K_SKEW, xi, D)
        for g, t, r, k in zip(got, theirs, ref, kappa, strict=True):
            ulp = float(abs(mp.mpf(float(g)) - r) / np.spacing(abs(float(r))))
            assert ulp <= 4 + 2 * k, f"{ulp:.3g} ulp at kappa {k:.3g}"
            ours_ulp.append(ulp)
            kappas.append(k)
            cv_ulp.append(float(abs(mp.mpf(float(t)) - r) / np.spacing(abs(float(r)))))
    print(
        f"margins to 1e-12: worst {max(ours_ulp):.3g} ulp here, {max(cv_ulp):.3g} ulp in cv2 "
        f"(kappa <= {max(kappas):.3g})"
    )
    if xi == 1.0:  # well conditioned to the end: a few ulp here, where cv2 loses up to 1e-16 / margin
        assert max(kappas) < 20 and max(cv_ulp) > 1e10


def reference_pixel(X, K, xi, D):
    """cv2.omnidir's model at 50 digits on the exact double inputs (the test's oracle, not the library):
    the pixel and its componentwise condition number over the point, sum_i |x_i d pixel / d x_i| / |pixel|."""
    k1, k2, p1, p2 = (0.0, 0.0, 0.0, 0.0) if D is None else D

    def pixel(x, y, z):
        r = mp.sqrt(x * x + y * y + z * z)
        den = z + xi * r
        xu, yu = x / den, y / den
        r2 = xu * xu + yu * yu
        rad = 1 + k1 * r2 + k2 * r2 * r2
        xd = xu * rad + 2 * p1 * xu * yu + p2 * (r2 + 2 * xu * xu)
        yd = yu * rad + p1 * (r2 + 2 * yu * yu) + 2 * p2 * xu * yu
        return [K[0, 0] * xd + K[0, 1] * yd + K[0, 2], K[1, 1] * yd + K[1, 2]]

    with mp.workdps(60):
        P = [mp.mpf(float(v)) for v in X]
        value = pixel(*P)
        kappa = [mp.mpf(0), mp.mpf(0)]
        for i in range(3):
            for c in range(2):

                def along(t, i=i, c=c):
                    return pixel(*[t if j == i else P[j] for j in range(3)])[c]

                kappa[c] += abs(P[i] * mp.diff(along, P[i])) if P[i] != 0 else 0
        return value, [float(k / abs(v)) for k, v in zip(kappa, value, strict=True)]


def test_validity_at_the_boundary_and_degenerate_points():
    xi = 0.6
    on = np.array([[0.8, 0.0, -0.6]])  # z_s = -xi exactly: no image
    inside = np.array([[0.8, 0.0, -0.6 + 1e-9]])
    X = np.vstack([on, inside, [[0.0, 0.0, 0.0]], [[np.nan, 0.0, 1.0]], [[0.0, 0.0, -1.0]], [[1e-300, 0, 1]]])
    uv, valid = project_points(X, K_PLAIN, xi)
    assert valid.tolist() == [False, True, False, False, False, True]
    assert np.isnan(uv[~valid]).all() and np.isfinite(uv[valid]).all()
    # the parabolic case: every direction but the mirror axis' far end
    uv, valid = project_points([[0.0, 0.0, -1.0], [1e-8, 0.0, -1.0], [1e300, 1e300, -1e300]], K_PLAIN, 1.0)
    assert valid.tolist() == [False, True, True]
    # perspective (xi = 0): the half-space z > 0 (and a finite pixel: [1, 0, 1e-300] overflows)
    uv, valid = project_points([[1.0, 0.0, 0.0], [1.0, 0.0, 1e-100], [1.0, 0.0, -1e-100]], K_PLAIN, 0.0)
    assert valid.tolist() == [False, True, False]


def test_rodrigues_matches_cv2():
    rng = np.random.default_rng(11)
    for r in [*rng.normal(size=(50, 3)), [0, 0, 0], [1e-12, -3e-12, 2e-12], [np.pi, 0, 0], [0, 3.0, 4.0]]:
        ref = cv2.Rodrigues(np.asarray(r, float))[0]
        assert np.abs(rodrigues(r) - ref).max() < 1e-15


@pytest.mark.parametrize("xi", XIS)
@pytest.mark.parametrize("distorted", [False, True], ids=["no-distortion", "distortion"])
def test_unproject_pixels_round_trips(xi, distorted):
    rng = np.random.default_rng(100 + int(10 * xi) + distorted)
    D = D_MILD if distorted else None
    X = rng.normal(size=(3000, 3))
    X = X[seen(X, xi) & (X[:, 2] + xi * np.linalg.norm(X, axis=1) > 0.05 * np.linalg.norm(X, axis=1))]
    uv, valid = project_points(X, K_SKEW, xi, D)
    assert valid.all()
    rays, ok = unproject_pixels(uv, K_SKEW, xi, D)
    assert ok.all()
    assert np.allclose(np.linalg.norm(rays, axis=1), 1.0, rtol=0, atol=1e-15)
    directions = X / np.linalg.norm(X, axis=1, keepdims=True)
    assert np.abs(rays - directions).max() < 1e-10
    # every pixel of a 640 x 480 image (subsampled) goes out and back
    u, v = np.meshgrid(np.arange(0.0, 640.0, 7.0), np.arange(0.0, 480.0, 7.0))
    pixels = np.column_stack([u.ravel(), v.ravel()])
    rays, ok = unproject_pixels(pixels, K_SKEW, xi, D)
    assert ok.all()
    back, valid = project_points(rays, K_SKEW, xi, D)
    assert valid.all()
    assert np.abs(back - pixels).max() < 1e-8
    assert_close(back, cv2_project(rays, K_SKEW, xi, D))


def test_unproject_flags_what_the_distortion_cannot_invert():
    # k1 < 0: r (1 + k1 r^2) peaks at r = 1/sqrt(-3 k1) (value 2/3 of that): pixels beyond are no image
    k1 = -0.25
    D = (k1, 0.0, 0.0, 0.0)
    peak = (2 / 3) / np.sqrt(-3 * k1)
    f, c = K_PLAIN[0, 0], K_PLAIN[0, 2]
    pixels = np.array(
        [[c + f * 0.5 * peak, 240.0], [c + f * 0.999 * peak, 240.0], [c + f * 1.01 * peak, 240.0]]
    )
    rays, ok = unproject_pixels(pixels, K_PLAIN, 0.8, D)
    assert ok.tolist() == [True, True, False]
    assert np.isnan(rays[2]).all()
    # k2 > 0 as well: the map rises again, so Newton could settle on a second, folded-over sheet
    D = (-0.5, 0.1, 0.0, 0.0)  # r - 0.5 r^3 + 0.1 r^5 rises on [0, 1], falls on [1, sqrt 2], rises after
    g = lambda r: r - 0.5 * r**3 + 0.1 * r**5  # noqa: E731
    r_far = 1.5  # on the outer rising sheet; its image g(1.5) = 0.577 is also the image of a point r < 1
    xd = g(r_far)
    rays, ok = unproject_pixels([[c + f * xd, 240.0]], K_PLAIN, 0.8, D)
    assert ok[0]
    xu = rays[0, 0] / (rays[0, 2] + 0.8)  # back to the undistorted plane: the inner solution
    assert xu < 1 and abs(g(xu) - xd) < 1e-13
    rays, ok = unproject_pixels([[np.nan, 1.0], [np.inf, 0.0]], K_PLAIN, 0.8, D)
    assert not ok.any() and np.isnan(rays).all()


def basalt_ucm(X, alpha, fx, fy, cx, cy):
    """The UCM as Basalt's UnifiedCamera::project writes it (and Kalibr's eucm at beta = 1): pixel, valid."""
    x, y, z = X.T
    d = np.sqrt(x * x + y * y + z * z)
    norm = alpha * d + (1 - alpha) * z
    w = (1 - alpha) / alpha if alpha > 0.5 else alpha / (1 - alpha)
    return np.column_stack([fx * x / norm + cx, fy * y / norm + cy]), z > -w * d


@pytest.mark.parametrize("xi", XIS)
def test_ucm_and_mei_project_identically(xi):
    K = np.array([[350.0, 0.0, 330.0], [0.0, 345.0, 250.0], [0.0, 0.0, 1.0]])
    alpha, fx, fy, cx, cy = ucm_from_omnidir(xi, K)
    assert alpha == pytest.approx(xi / (1 + xi)) and fx == pytest.approx(350.0 / (1 + xi))
    xi_back, K_back = omnidir_from_ucm(alpha, fx, fy, cx, cy)
    assert xi_back == pytest.approx(xi, abs=1e-15) and np.allclose(K_back, K, rtol=1e-15)
    rng = np.random.default_rng(5)
    X = np.vstack([rng.normal(size=(2000, 3)), near_boundary(xi, [1e-2, 1e-4], rng)])
    ucm_uv, ucm_valid = basalt_ucm(X, alpha, fx, fy, cx, cy)
    uv, valid = project_points(X, K, xi)
    assert np.array_equal(valid, ucm_valid), "Basalt's validity rule is this library's"
    assert_close(uv[valid], ucm_uv[valid])
    assert_close(uv[valid], cv2_project(X, K, xi)[valid])
    print(f"xi={xi}: alpha={alpha:.6g}, fx_ucm={fx:.6g}: UCM, Mei (cv2) and the sphere model agree")


def test_ucm_beyond_the_sphere_model():
    """alpha > 1/2 is xi > 1 (a fisheye): it converts; the sphere model (l = xi <= 1) does not cover it."""
    xi, K = omnidir_from_ucm(0.6, 200.0, 200.0, 320.0, 240.0)
    assert xi == pytest.approx(1.5)
    with pytest.raises(ValueError, match=r"project_points: xi must lie in \[0, 1\].*got xi=1\.(5|4999)"):
        project_points([[0.0, 0.0, 1.0]], K, xi)


@pytest.mark.parametrize(
    ("call", "message"),
    [
        (
            lambda: project_points([[0, 0, 1]], K_PLAIN.T, 0.5),
            r"project_points: K must have the form .*transposed",
        ),
        (
            lambda: project_points([[0, 0, 1]], K_PLAIN[:2], 0.5),
            r"K must be the 3x3 camera matrix .*\(2, 3\)",
        ),
        (
            lambda: project_points([[0, 0, 1]], np.diag([-1.0, 1, 1]), 0.5),
            r"fx = K\[0, 0\] .* must be positive",
        ),
        (lambda: project_points([[0, 0, 1]], np.diag([np.nan, 1, 1]), 0.5), r"K must be finite"),
        (lambda: project_points([[0, 0, 1]], K_PLAIN, 1.2), r"xi must lie in \[0, 1\]"),
        (lambda: project_points([[0, 0, 1]], K_PLAIN, -0.1), r"xi must lie in \[0, 1\]"),
        (lambda: project_points([[0, 0, 1]], K_PLAIN, float("nan")), r"xi must be finite"),
        (lambda: project_points([[0, 0, 1]], K_PLAIN, [0.5]), r"xi must be a real scalar"),
        (lambda: project_points([[0, 0, 1]], K_PLAIN, "0.5"), r"xi must be a real number"),
        (lambda: project_points([[0, 0, 1]], K_PLAIN, 0.5, D=[0.1] * 5), r"D must hold the 4 coefficients"),
        (lambda: project_points([[0, 0, 1]], K_PLAIN, 0.5, D=[0, 0, np.inf, 0]), r"D must be finite"),
        (lambda: project_points([[0, 0, 1]], K_PLAIN, 0.5, rvec=[0, 1]), r"rvec must have 3 elements"),
        (lambda: project_points([[0, 0, 1]], K_PLAIN, 0.5, tvec=[0, np.nan, 1]), r"tvec must be finite"),
        (lambda: project_points([[0, 1]], K_PLAIN, 0.5), r"X must have shape \(N, 3\).*got \(1, 2\)"),
        (lambda: project_points([0, 0, 1], K_PLAIN, 0.5), r"X must have shape \(N, 3\)"),
        (lambda: project_points([["a", "b", "c"]], K_PLAIN, 0.5), r"X must be real numbers"),
        (
            lambda: unproject_pixels([[1, 2, 3]], K_PLAIN, 0.5),
            r"unproject_pixels: uv must have shape \(N, 2\)",
        ),
        (
            lambda: unproject_pixels([[1, 2]], K_PLAIN, 0.5, max_iter=0),
            r"max_iter must be a positive integer",
        ),
        (lambda: unproject_pixels([[1, 2]], K_PLAIN, 0.5, tolerance=0.0), r"tolerance must be positive"),
        (lambda: ucm_from_omnidir(0.5, K_SKEW), r"ucm_from_omnidir: the UCM has no skew"),
        (lambda: ucm_from_omnidir(-1.0, K_PLAIN), r"ucm_from_omnidir: xi must be >= 0"),
        (lambda: omnidir_from_ucm(1.0, 1, 1, 0, 0), r"omnidir_from_ucm: alpha must lie in \[0, 1\)"),
        (lambda: omnidir_from_ucm(0.5, 0, 1, 0, 0), r"omnidir_from_ucm: the focal lengths must be positive"),
        (lambda: rodrigues([0, 0, np.nan]), r"rodrigues: rvec must be finite"),
    ],
)
def test_bad_input_is_a_precise_value_error(call, message):
    with pytest.raises(ValueError, match=message):
        call()


def test_opencv_layouts_are_accepted():
    X = np.array([[0.1, 0.2, 1.0], [0.3, -0.1, 0.5]])
    a, _ = project_points(X, K_SKEW, 0.7, D_MILD, [0.1, 0.2, 0.3], [0.0, 0.1, 0.2])
    b, _ = project_points(
        X.reshape(-1, 1, 3),
        K_SKEW,
        0.7,
        D_MILD.reshape(1, 4),
        np.array([[0.1], [0.2], [0.3]]),
        np.array([[0.0, 0.1, 0.2]]),
    )
    assert np.array_equal(a, b)
    rays, _ = unproject_pixels(a.reshape(-1, 1, 2), K_SKEW, 0.7, D_MILD)
    assert rays.shape == (2, 3)


def test_doctests():
    result = doctest.testmod(opencv)
    assert result.attempted >= 5 and result.failed == 0


def test_the_module_needs_numpy_only():
    code = "import sys, catadioptric.opencv; print('cv2' in sys.modules, 'sympy' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True, cwd="/")
    assert out.stdout.strip() == "False False"
