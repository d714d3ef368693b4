"""C and numpy compute the same bits, whatever the C build: every generated function (points, scalar and
batch; parameters; the calibration fit), every output and flag, compared bit for bit with the numpy module
for the C compiled at -O0, -O2, -O3, with -march=native and in gcc's default language mode (gnu17, where
gcc contracts a*b + c into a fused multiply-add unless told not to: the source's pragma alone must stop
it, so that build leaves out -ffp-contract=off).

The points are those where the last bit is most fragile: near the axis, the horizon and the cone l r = z
(ill-conditioned: one different rounding moves the result by many ulp), components far below the largest,
and a spread over the exponent range.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from points import circle, cube, decades, directions, signs

from codegen import cbuild
from codegen.functions import specs
from codegen.gen import catadioptric_np as cnp

SPECS = {s.name: s for s in specs()}
COMMON = ("-Wall", "-Wextra", "-Werror", "-pedantic", "-fno-math-errno", "-shared", "-fPIC")
#: build name -> flags (instead of cbuild.FLAGS)
BUILDS = {
    "documented (-std=c99 -O3 -ffp-contract=off)": cbuild.FLAGS,
    "-std=c99 -O0": ("-std=c99", "-O0", *COMMON),
    "-std=c99 -O2": ("-std=c99", "-O2", *COMMON),
    "-std=c99 -O3 -march=native": ("-std=c99", "-O3", "-march=native", *COMMON),
    "gnu17 -O3 -march=native (no -ffp-contract=off)": ("-O3", "-march=native", *COMMON),
    "gnu17 -O0 -march=native (no -ffp-contract=off)": ("-O0", "-march=native", *COMMON),
    "gnu17 -O2 (no -ffp-contract=off)": ("-O2", *COMMON),
}
LM = ((0.0, 1.5), (0.37, -2.0), (0.6, 0.4), (0.8, 0.9), (1 - 2.0**-30, 0.5), (1.0, 0.4), (1.0, -1.7))


@pytest.fixture(scope="module", params=list(BUILDS))
def build(request, tmp_path_factory):
    name = request.param
    out = tmp_path_factory.mktemp("bits")
    try:
        lib = cbuild.compile_library(out, flags=BUILDS[name])
    except RuntimeError as exc:  # e.g. a compiler that does not know the host (-march=native)
        pytest.skip(f"{name}: {exc}")
    return name, cbuild.load(lib)


def _points3(rng: np.random.Generator, l: float) -> np.ndarray:
    """Scene points (or plane normals): a spread, near the axis (both sides), the horizon and the cone."""
    pts = [directions(rng, 300) * decades(rng, -300, 300, (300, 1)), cube(rng, (300, 3))]
    n = 200
    (c, s), d = circle(rng, n), decades(rng, -300, -1, n)
    pts.append(np.stack([d * c, d * s, signs(rng, n)], 1) * decades(rng, -100, 100, (n, 1)))
    (c, s), z = circle(rng, n), signs(rng, n) * decades(rng, -300, -1, n)
    pts.append(np.stack([c, s, z], 1))
    for lc in {l, math.sqrt((1 - l) * (1 + l))}:  # the cone l r = +-z, and that of the dual l'
        if 0 < lc < 1:
            e = decades(rng, -16, -1, n) * signs(rng, n)
            (c, s) = circle(rng, n)
            rr = math.sqrt((1 - lc) * (1 + lc)) * (1 + e)
            pts.append(np.stack([rr * c, rr * s, signs(rng, n) * lc], 1))
    far = [[8589934592.0, 4.302096007700748e-300, 1.0], [2.0**600, 1e-300, -1.0], [1e-300, 2.0**33, 1.0],
           [3.0, 1e-320, -1e10], [2.0**-30, 1e-310, 1.0], [7.98e307, -1.76e308, 1.13e308],
           [0.0, 0.0, 1.0], [0.0, 0.0, -2.0], [1.0, 0.0, 0.0], [0.0, 5e-324, 1.0], [0.0, 0.0, 0.0]]
    pts.append(np.array(far))
    return np.concatenate(pts)


def _points2(rng: np.random.Generator, l: float, m: float) -> np.ndarray:
    """Image points: a spread, and near the image of the equator (radius |l + m|/l)."""
    k = l + m
    pts = [cube(rng, (600, 2)) * decades(rng, -300, 300, (600, 1)), cube(rng, (300, 2)) * abs(k)]
    if l > 0:
        e = decades(rng, -16, -1, 200) * signs(rng, 200)
        (c, s) = circle(rng, 200)
        pts.append(np.stack([c, s], 1) * (abs(k) / l * (1 + e))[:, None])
    pts.append(np.array([[1e20, 0.0], [0.0, 0.0], [5e-324, 0.0], [0.0, 1e300], [1e308, -1e308]]))
    return np.concatenate(pts)


def _same(a: np.ndarray, b: np.ndarray) -> bool:
    """Bit for bit (NaN where NaN; the sign of zero counts)."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    if a.shape != b.shape:
        return False
    return bool(np.all((a.view(np.uint64) == b.view(np.uint64)) | (np.isnan(a) & np.isnan(b))))


POINT_FUNCTIONS = [n for n, s in SPECS.items() if s.point is not None and s.reduction is None]


@pytest.mark.parametrize("name", POINT_FUNCTIONS)
def test_functions_of_points_bit_for_bit(build, name):
    label, (ffi, lib) = build
    spec = SPECS[name]
    rng = np.random.default_rng(2001)
    d = len(spec.point.symbols)
    full = {"return_masks": True} if spec.returned_masks is not None else {}
    for l, m in LM:
        P = _points3(rng, l) if d == 3 else _points2(rng, l, m)
        if spec.strict_point:  # numpy raises on a zero normal: compare the others
            P = P[np.any(P != 0, axis=1)]
        names = [o.name for o in spec.outputs] + list(spec.masks)
        want = dict(zip(names, getattr(cnp, name)(l, m, P, **full), strict=True))
        status, got = cbuild.call_batch(ffi, lib, spec, (l, m), P)
        assert status == lib.CAT_OK
        for o in spec.outputs:
            assert _same(got[o.name], want[o.name].reshape(len(P), o.width)), (label, name, l, m, o.name)
        for mk in spec.masks:
            assert np.array_equal(got[mk], want[mk]), (label, name, l, m, mk)
        for i in range(0, len(P), 7):  # the scalar function: the same bits as the batch
            st, one = cbuild.call_scalar(ffi, lib, spec, (l, m), P[i])
            assert (st == lib.CAT_OK) == bool(want[spec.masks[0]][i]), (label, name, l, m, P[i])
            for o in spec.outputs:
                assert _same(one[o.name], want[o.name].reshape(len(P), o.width)[i]), (label, name, P[i])
            for mk in spec.masks[1:]:
                assert one[mk] == bool(want[mk][i]), (label, name, P[i], mk)


def _parameter_sets(rng: np.random.Generator, n: int) -> list[tuple[float, ...]]:
    vals = [*decades(rng, -300, 300, n), *cube(rng, n), 1.0, 0.5, 0.0, 1 - 2.0**-53, 5e-324]
    return [(float(a), float(b)) for a, b in zip(vals, rng.permutation(vals), strict=True)]


@pytest.mark.parametrize("name", [n for n, s in SPECS.items() if s.point is None])
def test_functions_of_parameters_bit_for_bit(build, name):
    label, (ffi, lib) = build
    spec = SPECS[name]
    rng = np.random.default_rng(2002)
    compared = 0
    for params in _parameter_sets(rng, 200):
        params = params[: len(spec.params)]
        status, got = cbuild.call_scalar(ffi, lib, spec, params)
        try:
            want = getattr(cnp, name)(*params)
        except ValueError:
            assert status != lib.CAT_OK, (label, name, params)
            continue
        assert status == lib.CAT_OK, (label, name, params)
        want = want if isinstance(want, tuple) else (want,)
        assert _same([v for o in spec.outputs for v in got[o.name]], list(want)), (label, name, params)
        compared += 1
    assert compared > 50


def test_calibration_bit_for_bit(build):
    label, (ffi, lib) = build
    spec = SPECS["parabolic_calibration"]
    rng = np.random.default_rng(2003)
    ok = 0
    for trial in range(200):
        n = 3 + trial % 40
        d = rng.normal(size=(n, 2)) * decades(rng, -3, 6)
        r = np.hypot(*(d - rng.normal(size=2) * 10).T) * (1 + rng.random(n))  # some fit, some do not
        C = np.column_stack([d, r])
        status, got = cbuild.call_reduction(ffi, lib, spec, C)
        try:
            centre, f = cnp.parabolic_calibration(C)
        except ValueError:
            assert status != lib.CAT_OK, (label, C)
            continue
        assert status == lib.CAT_OK, (label, C)
        assert _same(got["centre"] + got["f"], [*centre, f]), (label, C)
        ok += 1
    assert ok > 20
