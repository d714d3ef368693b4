"""The generated closed form of Eq. (4) (parabolic calibration from circles), C and numpy.

Checked against exact synthetic circles (the line images of a known camera), against a 50-digit solution
of the same least-squares problem, and against the independent numeric implementation in
proofs/calibrate.py (QR least squares on scaled data); degenerate and invalid data are rejected.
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
