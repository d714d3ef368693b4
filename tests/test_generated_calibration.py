"""The generated closed form of Eq. (4) (parabolic calibration from circles), C and numpy.

Checked against exact synthetic circles (the line images of a known camera), against a 50-digit solution
of the same least-squares problem, and against the independent numeric implementation in
proofs/witnesses/calibration (QR least squares on scaled data); degenerate and invalid data are rejected, and
every reported fit is checked against the exact least-squares solution.
"""

from __future__ import annotations

import dataclasses
import math

import mpmath as mp
import numpy as np
import pytest
import sympy as sp

from codegen import cbuild
from codegen.functions import spec
from codegen.gen import catadioptric_np as cnp
from codegen.verify import RefusedError, verify
from proofs.witnesses import calibration as calibrate

SPEC = spec("parabolic_calibration")


@pytest.fixture(scope="module")
def clib(tmp_path_factory):
    return cbuild.load(cbuild.compile_library(tmp_path_factory.mktemp("calib_c")))


def line_circles(rng: np.random.Generator, n: int, cx: float, cy: float, f: float, min_nz: float = 0.3):
    """Exact circles (d_x, d_y, r) of n random lines: d = c - 2 f n_xy/n_z, r = 2 f/|n_z| (Sec. 5)."""
    out = []
    while len(out) < n:
        v = rng.normal(size=3)
        v /= np.linalg.norm(v)
        if abs(v[2]) >= min_nz:
            out.append([cx - 2 * f * v[0] / v[2], cy - 2 * f * v[1] / v[2], 2 * f / abs(v[2])])
    return np.array(out)


def reference(circles: np.ndarray) -> tuple[mp.mpf, mp.mpf, mp.mpf]:
    """The Eq. (4) least-squares solution at 50 digits (normal equations of the raw rows, no centring)."""
    with mp.workdps(50):
        A = mp.matrix([[-2 * mp.mpf(dx), -2 * mp.mpf(dy), 1] for dx, dy, _ in circles])
        b = mp.matrix([mp.mpf(r) ** 2 - mp.mpf(dx) ** 2 - mp.mpf(dy) ** 2 for dx, dy, r in circles])
        x = mp.lu_solve(A.T * A, A.T * b)
        return x[0], x[1], mp.sqrt(x[2] - x[0] ** 2 - x[1] ** 2) / 2


def test_recovers_the_camera_from_exact_circles(clib):
    ffi, lib = clib
    rng = np.random.default_rng(4)
    for cx, cy, f in ((320.0, 240.0, 150.0), (-3.0, 1e3, 0.5), (0.0, 0.0, 1e4)):
        for n in (3, 4, 10, 200):
            C = line_circles(rng, n, cx, cy, f)
            centre, ff = cnp.parabolic_calibration(C)
            status, out = cbuild.call_reduction(ffi, lib, SPEC, C)
            assert status == lib.CAT_OK
            scale = abs(cx) + abs(cy) + f
            for got_c, got_f in ((centre, ff), (out["centre"], out["f"][0])):
                assert np.abs(np.asarray(got_c) - [cx, cy]).max() <= 1e-10 * scale
                assert abs(got_f - f) <= 1e-9 * f


def test_agrees_with_50_digit_least_squares_and_calibrate_py(clib):
    ffi, lib = clib
    rng = np.random.default_rng(5)
    worst = 0.0
    for trial in range(30):
        C = line_circles(rng, 3 + trial % 8, 300.0, 200.0, 120.0)
        C[:, :2] += rng.normal(scale=2.0, size=(len(C), 2))  # noisy: a genuine least-squares problem
        C[:, 2] *= 1 + rng.normal(scale=1e-3, size=len(C))
        ref = reference(C)
        centre, ff = cnp.parabolic_calibration(C)
        _, out = cbuild.call_reduction(ffi, lib, SPEC, C)
        other = calibrate.eq4_closed_form([calibrate.Circle(*row) for row in C])
        for got in ((*centre, ff), (*out["centre"], *out["f"]), other):
            err = max(float(abs(mp.mpf(g) - r) / abs(r)) for g, r in zip(got, ref, strict=True))
            worst = max(worst, err)
    print(f"\nparabolic_calibration: worst relative error vs 50 digits {worst:.2e}")
    assert worst <= 1e-10


def test_degenerate_and_invalid_data(clib):
    ffi, lib = clib
    collinear = np.array([[0.0, 0.0, 5.0], [1.0, 1.0, 5.0], [2.0, 2.0, 5.0], [-4.0, -4.0, 6.0]])
    not_a_camera = np.array([[0.0, 0.0, 1.0], [10.0, 0.0, 1.0], [0.0, 10.0, 1.0]])  # u < |c'|^2
    for bad, status in ((collinear, lib.CAT_DEGENERATE), (not_a_camera, lib.CAT_DEGENERATE),
                        (collinear[:2], lib.CAT_INVALID_PARAMETERS),
                        (np.array([[0, 0, 1], [1, 0, 1], [0, math.nan, 1.0]]), lib.CAT_NONFINITE_INPUT)):
        got, out = cbuild.call_reduction(ffi, lib, SPEC, bad)
        assert got == status and all(map(math.isnan, out["centre"] + out["f"]))
        with pytest.raises(ValueError, match="parabolic_calibration: "):
            cnp.parabolic_calibration(bad)
    with pytest.raises(ValueError, match=r"circles must have shape \(\.\.\., 3\)"):
        cnp.parabolic_calibration(np.ones((4, 2)))
    with pytest.raises(ValueError, match=r"circles must have shape \(n, 3\) with n >= 3"):
        cnp.parabolic_calibration(np.ones((2, 4, 3)))
    assert lib.CAT_DEGENERATE == 4


def exact_fit(circles: np.ndarray) -> tuple[mp.mpf, mp.mpf, mp.mpf, mp.mpf] | None:
    """The exact least-squares solution of Eq. (4) for these doubles, from the defining problem (raw rows
    (-2 d_x, -2 d_y, 1), right-hand sides r^2 - |d|^2, normal equations in exact rational arithmetic via
    mpmath at a precision that resolves any conditioning: agreement of 200 and 400 digits):
    (c_x, c_y, h2 = u - |c|^2 = 4 f^2, the scale of the circles sqrt(mean(r^2 + |d - mean|^2))) or None
    when A^T A is singular."""
    out = None
    for dps in (200, 400):
        with mp.workdps(dps):
            rows = [[mp.mpf(float(v)) for v in row] for row in circles]
            A = mp.matrix([[-2 * dx, -2 * dy, 1] for dx, dy, _ in rows])
            b = mp.matrix([r * r - dx * dx - dy * dy for dx, dy, r in rows])
            M = A.T * A
            if mp.det(M) == 0:
                return None
            x = mp.lu_solve(M, A.T * b)
            n = len(rows)
            mx, my = (mp.fsum(row[j] for row in rows) / n for j in (0, 1))
            scale = mp.sqrt(mp.fsum(r * r + (dx - mx) ** 2 + (dy - my) ** 2 for dx, dy, r in rows) / n)
            cur = (x[0], x[1], x[2] - x[0] ** 2 - x[1] ** 2, scale)
        if out is not None:
            tol = mp.mpf(10) ** -150
            assert all(abs(a - c) <= tol * (abs(c) + cur[3] ** 2) for a, c in zip(out, cur, strict=True))
        out = cur
    return out


def _fits(ffi, lib, circles: np.ndarray) -> list[tuple[list[float], float] | None]:
    """numpy's and C's result (None where they report degenerate data); they agree bit for bit."""
    status, out = cbuild.call_reduction(ffi, lib, SPEC, circles)
    try:
        centre, f = cnp.parabolic_calibration(circles)
    except ValueError as exc:
        assert "parabolic_calibration: the circle centres are collinear" in str(exc)
        assert status == lib.CAT_DEGENERATE, circles
        return [None, None]
    assert status == lib.CAT_OK and out["centre"] == centre.tolist() and out["f"] == [f], circles
    return [(centre.tolist(), f), (out["centre"], out["f"][0])]


def test_nearly_collinear_centres_are_degenerate(clib):
    """The issue's set: centres collinear up to the rounding of the inputs, det(A^T A)/|A^T A|^3 = 1.7e-40,
    the exact least-squares solution has no real f (h2 = -2.5e35), and the closed form used to return a
    finite (c, f) and CAT_OK (det != 0). And 2000 random collinear sets (274 came back OK): all degenerate
    now, C and numpy."""
    ffi, lib = clib
    issue = np.array([[10.3, 107.21, 300], [250.7, 275.49, 420], [590.1, 513.0699999999999, 500],
                      [777.7, 644.39, 610]])
    exact = exact_fit(issue)
    assert exact is None or exact[2] < 0
    assert _fits(ffi, lib, issue) == [None, None]
    rng = np.random.default_rng(2000)
    for trial in range(2000):
        n = 3 + trial % 10
        p = rng.normal(size=2) * 10 ** rng.uniform(0, 3)
        v = rng.normal(size=2)
        t = rng.normal(size=n) * 10 ** rng.uniform(0, 3)
        C = np.column_stack([p + t[:, None] * (v / np.linalg.norm(v)), rng.uniform(1, 1000, n)])
        assert _fits(ffi, lib, C) == [None, None], C


def _camera_circles(rng: np.random.Generator, normals: np.ndarray, cx: float, cy: float, f: float):
    v = normals / np.linalg.norm(normals, axis=1, keepdims=True)
    v = v[np.abs(v[:, 2]) > 0.2] * np.sign(v[np.abs(v[:, 2]) > 0.2][:, 2:3])
    return np.column_stack([cx - 2 * f * v[:, 0] / v[:, 2], cy - 2 * f * v[:, 1] / v[:, 2], 2 * f / v[:, 2]])


def test_a_reported_fit_is_the_least_squares_solution(clib):
    """Every fit that is reported is within 2^-20 of the exact least-squares solution of the given circles
    (exact_fit: the centre relative to |c - mean| plus the scale of the circles, f relative to f), and
    wherever that solution does not exist or has no real f the data are reported degenerate. Data from
    well-posed to degenerate: line images of cameras with noise, lines nearly parallel in space (centres
    nearly collinear), normals clustered near the axis (centres clustered), random circles (mostly no
    camera), far from the origin."""
    ffi, lib = clib
    rng = np.random.default_rng(20)
    sets = []
    for spread in (1e-1, 1e-2, 1e-3, 1e-4, 1e-6):  # lines nearly parallel to a: normals nearly orthogonal
        for trial in range(25):
            a = rng.normal(size=3)
            N = np.cross(a / np.linalg.norm(a), rng.normal(size=(3 + trial % 20, 3)))
            N += spread * rng.normal(size=N.shape)
            sets.append(_camera_circles(rng, N, *(rng.normal(size=2) * 300), 10 ** rng.uniform(0, 3)))
    for flat in (0.1, 1e-3, 1e-5):  # normals near the axis: circles of almost one centre and radius
        for trial in range(25):
            N = rng.normal(size=(3 + trial % 20, 3)) * [flat, flat, 1]
            sets.append(_camera_circles(rng, N, *(rng.normal(size=2) * 1e6), 100.0))
    for trial in range(60):
        C = line_circles(rng, 3 + trial % 30, *(rng.normal(size=2) * 500), 10 ** rng.uniform(0, 3))
        C[:, :2] += rng.normal(scale=2.0, size=(len(C), 2))
        C[:, 2] *= 1 + rng.normal(scale=1e-3, size=len(C))
        sets.append(C)
    for trial in range(60):
        n = 3 + trial % 12
        sets.append(np.column_stack([rng.normal(size=(n, 2)) * 300, rng.uniform(1, 600, n)]))
    reported = degenerate = 0
    worst = 0.0
    for C in sets:
        if len(C) < 3:
            continue
        exact = exact_fit(C)
        for got in _fits(ffi, lib, C):
            if got is None:
                degenerate += 1
                continue
            reported += 1
            assert exact is not None and exact[2] > 0, C  # never a fit where the data determine none
            cx, cy, h2, scale = exact
            with mp.workdps(50):
                mean = [mp.fsum(mp.mpf(float(v)) for v in C[:, j]) / len(C) for j in (0, 1)]
                offset = mp.sqrt((cx - mean[0]) ** 2 + (cy - mean[1]) ** 2)
                err_c = mp.sqrt((got[0][0] - cx) ** 2 + (got[0][1] - cy) ** 2) / (offset + scale)
                err_f = abs(got[1] - mp.sqrt(h2) / 2) / (mp.sqrt(h2) / 2)
            worst = max(worst, float(err_c), float(err_f))
    print(f"\nparabolic_calibration: {reported} fits reported, {degenerate} degenerate; worst error of a "
          f"reported fit {worst:.2e} (promised <= 2^-20 = {2.0**-20:.2e})")
    assert worst <= 2.0**-20 and reported > 200 and degenerate > 100


def test_invalid_circles(clib):
    """A radius <= 0 is invalid input (a negative one was accepted); so is a scale outside [2^-150, 2^150]
    (the normal equations reach the fifth power of the data), with a message that says so."""
    ffi, lib = clib
    good = line_circles(np.random.default_rng(1), 5, 320.0, 240.0, 150.0)
    positive, scaled = "every radius r must be > 0", r"must lie in \[2\^-150, 2\^150\]"
    for k, value, match in ((2, -good[0, 2], positive), (2, 0.0, positive), (2, 2.0**-151, scaled),
                            (0, 2.0**151, scaled)):
        bad = good.copy()
        bad[1, k] = value
        with pytest.raises(ValueError, match=match):
            cnp.parabolic_calibration(bad)
        status, out = cbuild.call_reduction(ffi, lib, SPEC, bad)
        assert status == lib.CAT_INVALID_PARAMETERS and all(map(math.isnan, out["centre"] + out["f"]))
    for s in (2.0**-140, 2.0**130):  # homogeneous: the scaled data give the scaled fit
        centre, f = cnp.parabolic_calibration(good * s)
        assert np.allclose(centre, [320.0 * s, 240.0 * s], rtol=1e-12)
        assert math.isclose(f, 150.0 * s, rel_tol=1e-12)


def test_generator_refuses_a_wrong_closed_form():
    locs = list(SPEC.locals)
    i = next(k for k, loc in enumerate(locs) if loc.symbol.name == "cc_x")
    locs[i] = dataclasses.replace(locs[i], expr=-locs[i].expr)  # the sign of c_x - mean_x flipped
    with pytest.raises(RefusedError, match="centre, branch 1 .* not proved .*fails"):
        verify(dataclasses.replace(SPEC, locals=tuple(locs)))
    u = next(loc for loc in SPEC.locals if loc.symbol.name == "u")
    half = dataclasses.replace(u, expr=u.expr * sp.Rational(1, 2))
    wrong_u = [half if loc is u else loc for loc in SPEC.locals]
    with pytest.raises(RefusedError, match="f, branch 1 .* not proved"):
        verify(dataclasses.replace(SPEC, locals=tuple(wrong_u)))
