"""Accuracy of the generated C and numpy against the certified symbolic sources, in ULP.

The reference is the *symbolic source* of each function (the expressions of proofs/, not the emitted
rewritten forms) lambdified with ``modules="mpmath"`` and evaluated at ``mp.dps = 50`` on the exact double
inputs, plus the digits the direct formula can cancel (twice the inputs' decimal range: near the axis at
l = 1 with |x|/|z| = 1e-200, r - z loses 400 digits); it is accepted when an evaluation at twice that
precision agrees to 30 digits, so the reference is exact to far below one ulp.

The error of a component is ``|computed - reference| / ulp(reference)``. The bound asserted depends on the
componentwise condition number ``kappa = sum_i |v_i d f/d v_i| / |f|`` over the point's inputs (also from
the symbolic source): a backward-stable evaluation has error ``O(kappa)`` ulp and no better is possible.
The worst ULP per function and implementation is kept in :data:`WORST_ULP` and printed in the terminal
summary (tests/conftest.py).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

import mpmath as mp
import numpy as np
import pytest
import sympy as sp
from points import circle, cube, decades, directions, signs

from codegen import cbuild
from codegen.functions import specs
from codegen.functions.lift import lift_roots
from codegen.gen import catadioptric_np as cnp
from proofs.kernel import symbols as S
from proofs.paper.sec3_lemma2_sphere_equivalence import spherical_projection_pair
from proofs.paper.sec3_theorem1_projective_equivalence import sphere_parameters
from proofs.paper.sec3p1_point_images import horizon_radius
from proofs.paper.sec3p2_degenerate_line_images import parabolic_line_image_over_nz
from proofs.paper.sec3p2_line_images import axis_across_squared, axis_along_squared, center, conic, foci
from proofs.paper.sec4_lemma3_foci_duality import dual

SPECS = {s.name: s for s in specs()}
#: worst error in ULP, per function and implementation ("C", "numpy"), filled by the tests below
WORST_ULP: dict[str, dict[str, float]] = {}
#: worst error in ULP among the well-conditioned inputs (kappa <= KAPPA_WELL)
WORST_ULP_WELL: dict[str, dict[str, float]] = {}
#: the worst point of every function and implementation over the session, for the summary (tests/conftest.py):
#: its error (ulp), its condition number, the bound's constant and slope, the worst well-conditioned error
WORST_POINT: dict[str, dict[str, dict[str, float]]] = {}
KAPPA_WELL = 4.0
# Well conditioned: ~8 rounded ops (1/2 ulp each, hypot < 1) per path, no cancellation: 4 ulp (seen <= 3.3).
BOUND_WELL = 4.0
# Any input: the rewritten forms are componentwise backward stable, so error <= BOUND_WELL + 2 kappa ulp.
BOUND_SLOPE = 2.0


@pytest.fixture(scope="session")
def clib(tmp_path_factory):
    """The committed C, compiled once per session (shared with test_codegen), loaded with cffi."""
    return cbuild.load(cbuild.compile_library(tmp_path_factory.getbasetemp() / "catadioptric_c"))


# -- reference -----------------------------------------------------------------------------------------------


def _mp(v: float) -> mp.mpf:
    return mp.mpf(float(v))  # exact: every double is an mpf


def reference(
    fn: Callable[..., Sequence[mp.mpf]], args: Sequence[float], floor: Sequence[mp.mpf] | None = None
) -> list[mp.mpf] | None:
    """``fn(*args)`` to 50 significant digits; None where a denominator vanishes exactly.

    ``floor``: per component, a magnitude below which only absolute agreement is asked (the terms of a
    condition number that vanish exactly come out as rounding noise, 1e-30 of the value they are compared
    with, and converge only in that sense).

    The working precision is 50 digits plus twice the decimal dynamic range of the inputs (the direct formulas
    cancel terms like x^2 against x^2 next to l^2: up to that many digits), and the value is accepted when a
    second evaluation at twice the precision agrees to 30 digits.
    """
    binades = max((abs(math.frexp(a)[1]) for a in args if a != 0 and math.isfinite(a)), default=0)
    dps = 60 + int(2 * 0.302 * binades)  # 2 log10(2) digits per binade of the squares
    prev = None
    while True:
        with mp.workdps(dps):
            try:
                cur = [+v for v in fn(*[_mp(a) for a in args])]
            except ZeroDivisionError:  # cancels completely at this precision, or vanishes exactly
                cur = None
        lows = floor if floor is not None else [0] * len(cur or ())
        if prev is not None and cur is not None and all(
            abs(a - b) <= mp.mpf(10) ** -30 * max(abs(b), low) or a == b == 0
            for a, b, low in zip(cur, prev, lows, strict=True)
        ):
            return cur
        if dps >= 6400:
            if cur is None:
                return None
            raise AssertionError(f"reference does not converge at {args}")
        prev, dps = cur, 2 * dps


def ulp_error(computed: float, ref: mp.mpf) -> float:
    """|computed - ref| in units of the last place of the double nearest ref (subnormal spacing near 0)."""
    with mp.workdps(60):
        return float(abs(_mp(computed) - ref) / _mp(math.ulp(float(ref))))


class Source:
    """A symbolic source: its components and their condition numbers over the point inputs, at mpmath."""

    def __init__(self, exprs: Sequence[sp.Expr], args: Sequence[sp.Symbol], point: Sequence[sp.Symbol]):
        self.value = sp.lambdify(args, list(exprs), modules="mpmath", cse=True)
        grads = [v * sp.diff(e, v) for e in exprs for v in point]
        self.grad = sp.lambdify(args, grads, modules="mpmath", cse=True)
        self.npoint = len(point)
        self._cache: dict[tuple[float, ...], tuple[list[mp.mpf] | None, list[float]]] = {}

    def at(self, args: Sequence[float]) -> tuple[list[mp.mpf] | None, list[float]]:
        """(reference values or None, kappa per component), cached (C and numpy share them)."""
        key = tuple(float(a) for a in args)
        if key not in self._cache:
            ref = reference(self.value, key)
            kap: list[float] = []
            if ref is not None:
                # an exactly vanishing component has kappa 0: its terms need not converge
                lows = [abs(f) if f != 0 else mp.inf for f in ref for _ in range(self.npoint)]
                g = reference(self.grad, key, lows) or []
                for i, f in enumerate(ref):
                    terms = g[i * self.npoint : (i + 1) * self.npoint]
                    kap.append(0.0 if f == 0 else float(sum(abs(t) for t in terms) / abs(f)))
            self._cache[key] = (ref, kap)
        return self._cache[key]


def check(
    name: str, impl: str, results: list[tuple[float, float]], bound_well: float = BOUND_WELL,
    slope: float = BOUND_SLOPE,
) -> None:
    """Record and assert: results are (ulp error, kappa) per valid component.

    ``bound_well``, ``slope``: the bound ``bound_well + slope kappa`` (BOUND_WELL, BOUND_SLOPE unless a
    function states its own).
    """
    errs = np.array([e for e, _ in results])
    kap = np.array([k for _, k in results])
    assert len(errs), f"{name}: no valid point"
    well = kap <= KAPPA_WELL
    WORST_ULP.setdefault(name, {})[impl] = float(errs.max())
    WORST_ULP_WELL.setdefault(name, {})[impl] = float(errs[well].max()) if well.any() else 0.0
    j = int(np.argmax(errs))
    seen = WORST_POINT.setdefault(name, {}).get(impl)
    well_worst = max(WORST_ULP_WELL[name][impl], seen["well"] if seen else 0.0)
    if seen is None or errs[j] > seen["ulp"]:
        WORST_POINT[name][impl] = {"ulp": float(errs[j]), "kappa": float(kap[j]), "bound_well": bound_well,
                                   "slope": slope, "well": well_worst}  # fmt: skip
    else:
        seen["well"] = well_worst
    print(f"\n{name} [{impl}]: worst {errs.max():.2f} ulp over {len(errs)} components; well conditioned "
          f"(kappa <= {KAPPA_WELL:g}, {well.sum()} of them): worst {WORST_ULP_WELL[name][impl]:.2f} ulp; "
          f"max kappa {kap.max():.3g}")
    i = int(np.argmax(errs / (bound_well + slope * kap)))
    assert WORST_ULP_WELL[name][impl] <= bound_well
    assert errs[i] <= bound_well + slope * kap[i], f"{name} [{impl}]: {errs[i]} ulp at kappa {kap[i]}"


# -- inputs --------------------------------------------------------------------------------------------------

RNG_SEED = 20010601
LM_PROJECTION = ((0.0, 1.0), (1.0, 0.7), (1.0, -2.5), (0.5, 0.25), (0.3, 3.0), (0.9, -0.4),
                 (1 - 2.0**-30, 0.5), (2.0**-40, 2.0))
LM_LIFT = ((0.5, 1.0), (1.0, 0.3), (0.0, 2.0), (0.5, -3.0), (1.0, -3.0), (0.9, 0.1), (1 - 2.0**-30, 0.5))



def scene_points(rng: np.random.Generator, l: float) -> np.ndarray:
    """Random and adversarial scene points (all with a finite image except where noted by the caller)."""
    scale = decades(rng, -150, 150, size=(1, 1))
    pts = [directions(rng, 40) * decades(rng, -150, 150, size=(40, 1))]  # |X| from 1e-150 to 1e150
    n = 24  # near the axis, both sides: |(x, y)|/|z| from 1e-200 to 1e-1
    (c, s), d = circle(rng, n), decades(rng, -200, -1, n)
    side = np.where(np.arange(n) % 2 == 0, 1.0, -1.0)
    if l == 1.0:
        side[:] = 1.0  # the side where r - z cancels (the other side is the antipodal's, covered too)
        side[n // 2 :] = -1.0
    pts.append(np.stack([d * c, d * s, side], axis=1) * scale)
    m = 10  # near the horizon z = 0
    c, s = circle(rng, m)
    z = signs(rng, m) * decades(rng, -200, -1, m)
    pts.append(np.stack([c, s, z], 1))
    if 0 < l < 1:  # near the cone l r = z (ill-conditioned: the image goes to infinity)
        e = decades(rng, -12, -2, 10) * signs(rng, 10)
        c, s = circle(rng, 10)
        rr = math.sqrt(1 - l * l) * (1 + e)
        pts.append(np.stack([rr * c, rr * s, np.full(10, l)], 1))
    exact = [[0.0, 0.0, -3.0], [0.0, 2.0**-1074, -1.0], [1e-150, 0.0, 1e150], [1e-150, 0.0, -1e150]]
    pts.append(np.array(exact))
    return np.concatenate(pts)


def image_points(rng: np.random.Generator, l: float, m: float) -> np.ndarray:
    k = l + m
    pts = [cube(rng, (80, 2)) * decades(rng, -150, 150, size=(80, 1)) * abs(k)]
    pts.append(cube(rng, (20, 2)) * abs(k))
    if l > 0:  # near the image of the equator (S_z = 0: ill-conditioned in relative terms)
        e = decades(rng, -12, -2, 16) * signs(rng, 16)
        c, s = circle(rng, 16)
        rad = abs(k) / l * (1 + e)
        pts.append(np.stack([rad * c, rad * s], 1))
    pts.append(np.array([[0.0, 0.0], [2.0**-1074, 0.0], [0.0, 1e300]]))
    return np.concatenate(pts)


# -- the functions -------------------------------------------------------------------------------------------


def _compare(
    name: str,
    impl: str,
    src: Source,
    params: Sequence[float],
    points: np.ndarray,
    computed: np.ndarray,
    valid: np.ndarray,
    out: list[tuple[float, float]],
) -> int:
    """Append (ulp error, kappa) of every component of every valid point to ``out``; return the valid count.

    A point reported invalid must have no finite value in double precision (a vanishing denominator or an
    overflow), and a valid one a finite value.
    """
    biggest = mp.mpf(np.finfo(float).max)
    for pt, val, ok in zip(points, computed, valid, strict=True):
        ref, kap = src.at([*params, *pt])
        representable = ref is not None and all(abs(r) <= biggest for r in ref)
        assert bool(ok) == representable, f"{name} [{impl}]: valid={ok} at {pt} for {params}, value {ref}"
        if ok:
            out += [(ulp_error(c, r), k) for c, r, k in zip(val, ref, kap, strict=True)]
    return int(valid.sum())


def test_sphere_parameters_accuracy(clib):
    ffi, lib = clib
    rng = np.random.default_rng(RNG_SEED)
    eps_values = [*decades(rng, -6, 6, 120), 1.0, np.nextafter(1.0, 0), np.nextafter(1.0, 2), 1 - 1e-8,
                  1 + 1e-8, 1e-200, 1e200, 5e-324, 1e308]
    p_values = [*decades(rng, -3, 3, 40), 0.5, np.nextafter(0.5, 0), np.nextafter(0.5, 1), 1e-300,
                1e300]
    cases = {c: Source(sphere_parameters(c), (S.eps, S.p), (S.eps, S.p)) for c in ("elliptic", "hyperbolic")}
    par = Source(sphere_parameters("parabolic"), (S.eps, S.p), (S.eps, S.p))  # (1, 2p - 1), at eps = 1
    res: dict[str, list[tuple[float, float]]] = {"C": [], "numpy": []}
    for i, e in enumerate(eps_values):
        for p in (p_values[i % len(p_values)], p_values[(7 * i + 3) % len(p_values)]):
            src = par if e == 1 else cases["elliptic" if e < 1 else "hyperbolic"]
            ref, kap = src.at([e, p])
            status, c_out = cbuild.call_scalar(ffi, lib, SPECS["sphere_parameters"], (e, p))
            assert status == 0
            for impl, got in (("C", c_out["l"] + c_out["m"]), ("numpy", cnp.sphere_parameters(e, p))):
                res[impl] += [(ulp_error(g, r), k) for g, r, k in zip(got, ref, kap, strict=True)]
    assert cnp.sphere_parameters(1.0, 0.75) == (1.0, 0.5)  # the parabolic limit, exactly
    for impl in res:
        check("sphere_parameters", impl, res[impl])


def test_perspective_parameters_accuracy(clib):
    ffi, lib = clib
    res: dict[str, list[tuple[float, float]]] = {"C": [], "numpy": []}
    src = Source(sphere_parameters("perspective"), (S.f,), (S.f,))
    for f in [*decades(np.random.default_rng(RNG_SEED), -300, 300, 50), 5e-324]:
        ref, _ = src.at([f])
        status, c_out = cbuild.call_scalar(ffi, lib, SPECS["perspective_parameters"], (f,))
        assert status == 0
        for impl, got in (("C", c_out["l"] + c_out["m"]), ("numpy", cnp.perspective_parameters(f))):
            res[impl] += [(ulp_error(g, r), 0.0) for g, r in zip(got, ref, strict=True)]
    for impl in res:
        check("perspective_parameters", impl, res[impl])
        assert WORST_ULP["perspective_parameters"][impl] == 0


def test_spherical_projection_accuracy(clib):
    ffi, lib = clib
    spec = SPECS["spherical_projection"]
    Q1, Q2 = spherical_projection_pair(S.l, S.m)
    args, point = (S.l, S.m, S.x, S.y, S.z), (S.x, S.y, S.z)
    image = Source([Q1[0] / Q1[2], Q1[1] / Q1[2]], args, point)
    antipodal = Source([Q2[0] / Q2[2], Q2[1] / Q2[2]], args, point)
    rng = np.random.default_rng(RNG_SEED)
    res: dict[str, list[tuple[float, float]]] = {"C": [], "numpy": []}
    res_a: dict[str, list[tuple[float, float]]] = {"C": [], "numpy": []}
    for l, m in LM_PROJECTION:
        X = scene_points(rng, l)
        status, c_out = cbuild.call_batch(ffi, lib, spec, (l, m), X)
        assert status == 0
        q, qa, valid, valid_a = cnp.spherical_projection(l, m, X, return_masks=True)
        c_all = (c_out["q"], c_out["valid"], c_out["q_antipodal"], c_out["valid_antipodal"])
        for impl, (qq, vv, qqa, vva) in (("C", c_all), ("numpy", (q, valid, qa, valid_a))):
            _compare("spherical_projection", impl, image, (l, m), X, qq, vv, res[impl])
            _compare("spherical_projection (antipodal)", impl, antipodal, (l, m), X, qqa, vva, res_a[impl])
    for impl in res:
        check("spherical_projection", impl, res[impl])
        check("spherical_projection (antipodal)", impl, res_a[impl])


def test_spherical_projection_components_far_below_the_largest(clib):
    """A component ~2^-1100 of the largest is subnormal after the careful form's scaling although its
    image is normal (found by the property test: x = 2^33, y = 4.3e-300, z = 1 at l = 0 has
    q_y = -4.3e-300, and the scaled form lost 24 ulp): the ScaledProduct device keeps its digits. Points
    inside and outside the fast form's guard, through the scalar function (always the careful form), the
    batch and numpy."""
    ffi, lib = clib
    spec = SPECS["spherical_projection"]
    Q1, _ = spherical_projection_pair(S.l, S.m)
    image = Source([Q1[0] / Q1[2], Q1[1] / Q1[2]], (S.l, S.m, S.x, S.y, S.z), (S.x, S.y, S.z))
    pts = np.array([[8589934592.0, 4.302096007700748e-300, 1.0], [2.0**600, 1e-300, -1.0],
                    [1e-300, 2.0**33, 1.0], [3.0, 1e-320, -1e10], [2.0**-30, 1e-310, 1.0]])
    res: list[tuple[float, float]] = []
    for l, m in ((0.0, 1.0), (0.5, 1.0), (1.0, 0.5), (0.9, -3.0)):
        _, batch = cbuild.call_batch(ffi, lib, spec, (l, m), pts)
        q, _, valid = cnp.spherical_projection(l, m, pts)
        scalar = []
        for pt in pts:
            status, out = cbuild.call_scalar(ffi, lib, spec, (l, m), pt)
            scalar.append(out["q"] if status == lib.CAT_OK else [math.nan, math.nan])
        one = np.array(scalar)
        for got, ok in ((batch["q"], batch["valid"]), (q, valid), (one, np.isfinite(one).all(axis=1))):
            _compare("spherical_projection (far components)", "all", image, (l, m), pts, got, ok, res)
    errs = [e for e, k in res if k <= KAPPA_WELL]
    print(f"\nspherical_projection, components far below the largest: worst {max(errs):.2f} ulp (kappa <= 4)")
    assert all(e <= BOUND_WELL + BOUND_SLOPE * k for e, k in res)


# The Jacobian: ~20 rounded operations per entry on the longest path (hypot twice, l r - z or its conjugate
# form, E^2, r - l z, the products and quotients), no cancellation in the rewritten forms: 12 ulp where
# well conditioned (seen <= 9.6).
BOUND_WELL_JACOBIAN = 12.0
# Any input: the ill-conditioned factor (l r - z near the cone) enters squared, and its terms (rho^2, z^2)
# carry the rounding of rho as well: error <= 12 + 4 kappa ulp.
BOUND_SLOPE_JACOBIAN = 4.0


def jacobian_points(rng: np.random.Generator, l: float) -> np.ndarray:
    """Scene points for the Jacobian: like :func:`scene_points`, in the range where E^2 = 1/(l r - z)^2 of
    the scaled point is a normal double (|X| in 1e-100..1e100, distance to the axis >= 1e-60 |X|)."""
    pts = [directions(rng, 30) * decades(rng, -100, 100, size=(30, 1))]
    n = 16  # near the axis, both sides
    (c, s), d = circle(rng, n), decades(rng, -60, -1, n)
    side = np.where(np.arange(n) % 2 == 0, 1.0, -1.0)
    pts.append(np.stack([d * c, d * s, side], axis=1) * decades(rng, -50, 50))
    (c, s), z = circle(rng, 8), signs(rng, 8) * decades(rng, -100, -1, 8)
    pts.append(np.stack([c, s, z], 1))  # near the horizon z = 0
    if 0 < l < 1:  # near the cone l r = z (the image and its derivative go to infinity)
        e = decades(rng, -8, -2, 8) * signs(rng, 8)
        c, s = circle(rng, 8)
        rr = math.sqrt(1 - l * l) * (1 + e)
        pts.append(np.stack([rr * c, rr * s, np.full(8, l)], 1))
    pts.append(np.array([[0.0, 0.0, -3.0], [1.0, 2.0, 2.0], [3.0, 0.0, 0.0], [0.0, -2.0, 1e-30]]))
    return np.concatenate(pts)


def _jacobian_source() -> tuple[list[sp.Expr], list[sp.Expr]]:
    """(image, its Jacobian (dq/dX row-major, then dq/d(l, m) row-major)) from the certified source."""
    Q1, _ = spherical_projection_pair(S.l, S.m)
    image = [Q1[0] / Q1[2], Q1[1] / Q1[2]]
    jac = [sp.diff(q, v) for q in image for v in (S.x, S.y, S.z)]
    jac += [sp.diff(q, v) for q in image for v in (S.l, S.m)]
    return image, jac


LM_JACOBIAN = ((0.0, 1.0), (1.0, 0.7), (1.0, -2.5), (0.5, 0.25), (0.9, -0.4), (1 - 2.0**-30, 0.5))


def test_projection_jacobian_accuracy(clib):
    ffi, lib = clib
    spec = SPECS["projection_jacobian"]
    _, jac = _jacobian_source()
    src = Source(jac, (S.l, S.m, S.x, S.y, S.z), (S.x, S.y, S.z))
    rng = np.random.default_rng(RNG_SEED)
    res: dict[str, list[tuple[float, float]]] = {"C": [], "numpy": []}
    for l, m in LM_JACOBIAN:
        X = jacobian_points(rng, l)
        status, c_out = cbuild.call_batch(ffi, lib, spec, (l, m), X)
        assert status == 0
        JX, Jlm, valid = cnp.projection_jacobian(l, m, X)
        assert JX.shape == (len(X), 2, 3) and Jlm.shape == (len(X), 2, 2)
        assert np.array_equal(c_out["valid"], valid)
        c_all = np.concatenate([c_out["J_X"], c_out["J_lm"]], axis=1)
        np_all = np.concatenate([JX.reshape(-1, 6), Jlm.reshape(-1, 4)], axis=1)
        for impl, (vv, ok) in (("C", (c_all, c_out["valid"])), ("numpy", (np_all, valid))):
            _compare("projection_jacobian", impl, src, (l, m), X, vv, ok, res[impl])
    for impl in res:
        check("projection_jacobian", impl, res[impl], BOUND_WELL_JACOBIAN, BOUND_SLOPE_JACOBIAN)


def test_projection_jacobian_finite_differences():
    """A second witness, independent of sympy's derivative: central differences of the image at >= 80 digits.

    They agree with the differentiated source to 30 digits, and with the generated numpy to 1e-13 of the
    largest entry where the point is not within 1e-3 |X| of the cone l r = z (there the Jacobian is
    ill-conditioned; its accuracy is asserted against kappa by test_projection_jacobian_accuracy).
    """
    image, jac = _jacobian_source()
    args = (S.l, S.m, S.x, S.y, S.z)
    q = sp.lambdify(args, image, modules="mpmath")
    exact = sp.lambdify(args, jac, modules="mpmath")
    checked = 0
    rng = np.random.default_rng(RNG_SEED + 1)
    for l, m in LM_JACOBIAN:
        X = jacobian_points(rng, l)[::5]
        JX, Jlm, valid = cnp.projection_jacobian(l, m, X)
        for pt, jx, jlm, ok in zip(X, JX, Jlm, valid, strict=True):
            if not ok:
                continue
            with mp.workdps(100 + int(4 * 0.302 * max(abs(math.frexp(c)[1]) for c in pt))):
                base = [_mp(a) for a in (l, m, *pt)]
                r = mp.norm(base[2:])
                D = abs(base[0] * r - base[4])  # the scale on which q varies: h << D, error O((h/D)^2)
                fd = []
                for j in (2, 3, 4, 0, 1):  # x, y, z, then l (D varies by r dl), m (q is linear in m)
                    h = mp.mpf(10) ** -25 * (min(r, D) if j >= 2 else D / r if j == 0 else 1)
                    up, down = list(base), list(base)
                    up[j] += h
                    down[j] -= h
                    fd.append([(a - b) / (2 * h) for a, b in zip(q(*up), q(*down), strict=True)])
                # fd[j][i] = d q_i / d v_j
                expect = [fd[j][i] for i in range(2) for j in range(3)] + [fd[j][i] for i in range(2)
                                                                           for j in (3, 4)]
                scale = max(abs(e) for e in expect)
                for s_, e in zip(exact(*base), expect, strict=True):
                    assert abs(s_ - e) <= mp.mpf(10) ** -30 * scale, (l, m, pt)
                if D > mp.mpf(10) ** -3 * r:
                    checked += 1
                    for g, e in zip([*jx.ravel(), *jlm.ravel()], expect, strict=True):
                        assert abs(_mp(g) - e) <= 1e-13 * scale, (l, m, pt)
    assert checked >= 20


def test_lift_accuracy(clib):
    ffi, lib = clib
    spec = SPECS["lift"]
    plus, minus = lift_roots()
    args, point = (S.l, S.m, S.x, S.y), (S.x, S.y)
    sources = {1: Source(list(plus), args, point), -1: Source(list(minus), args, point)}
    rng = np.random.default_rng(RNG_SEED)
    res: dict[str, list[tuple[float, float]]] = {"C": [], "numpy": []}
    for l, m in LM_LIFT:
        Q = image_points(rng, l, m)
        status, c_out = cbuild.call_batch(ffi, lib, spec, (l, m), Q)
        assert status == 0
        S_np, valid = cnp.lift(l, m, Q)
        assert (S_np[:, 2] <= l + 8 * np.spacing(l)).all()  # below B, up to rounding (S_z -> l as |q| -> oo)
        np.testing.assert_allclose(np.linalg.norm(S_np, axis=1), 1.0, rtol=4e-16)
        for impl, (SS, vv) in (("C", (c_out["S"], c_out["valid"])), ("numpy", (S_np, valid))):
            _compare("lift", impl, sources[1 if l + m > 0 else -1], (l, m), Q, SS, vv, res[impl])
    for impl in res:
        check("lift", impl, res[impl])


def lift_defining(l: mp.mpf, m: mp.mpf, x: mp.mpf, y: mp.mpf) -> list[mp.mpf]:
    """The lift from its definition (Section 3.1), not from the generated code nor lift_pair: the line
    B + t (Q - B) from B = (0, 0, l) through Q = (x, y, -m) meets the unit sphere where
    |Q - B|^2 t^2 + 2 t B.(Q - B) + l^2 - 1 = 0; the lift is the root below B (S_z < l: t (Q - B)_z < 0)."""
    dx, dy, dz = x, y, -m - l
    a = dx * dx + dy * dy + dz * dz
    h = l * dz
    disc = mp.sqrt(h * h - a * (l * l - 1))
    t = next(t for t in ((-h + disc) / a, (-h - disc) / a) if t * dz < 0)
    return [t * dx, t * dy, l + t * dz]


def test_lift_branches_on_the_sign_of_l_plus_m(clib):
    """lift(2^-1022, 0, (1e20, 0)) returned the point on the wrong side of the sphere (-1, 0, l), flagged
    valid: the root was chosen by the sign of k/q_scale, which underflows to 0, instead of that of
    k = l + m. Now every point with |q| far above |l + m| (both signs, l from 0 to 1) is within 4 + 2 kappa
    ulp of the definition, C (scalar and batch) and numpy; at l = 0 none is reported invalid (the form
    (q, -k)/|(q, k)| has no denominator that vanishes when k/q_scale underflows)."""
    ffi, lib = clib
    spec = SPECS["lift"]
    S_np, valid = cnp.lift(2.0**-1022, 0.0, [1e20, 0.0])
    assert bool(valid) and S_np.tolist() == [1.0, 0.0, 2.0**-1022]
    plus, minus = lift_roots()
    args, point = (S.l, S.m, S.x, S.y), (S.x, S.y)
    sources = {1: Source(list(plus), args, point), -1: Source(list(minus), args, point)}
    rng = np.random.default_rng(RNG_SEED)
    res: list[tuple[float, float]] = []
    for l in (0.0, 2.0**-1074, 2.0**-1022, 1e-300, 1e-20, 0.3, 1.0):
        for k in (2.0**-1074, 2.0**-1022, 1e-300, 1e-200, -1e-300, -(2.0**-1060), 3.0, -2.0):
            m = k - l
            if l + m == 0:  # k below the rounding of l
                continue
            Q = np.concatenate([cube(rng, (4, 2)) * 10.0**e for e in (20, 100, 300, 307)])
            _, batch = cbuild.call_batch(ffi, lib, spec, (l, m), Q)
            S_np, valid = cnp.lift(l, m, Q)
            assert valid.all() and batch["valid"].all(), (l, m)
            for i, q in enumerate(Q):
                ref = reference(lift_defining, [l, m, *q])
                _, kap = sources[1 if l + m > 0 else -1].at([l, m, *q])
                status, one = cbuild.call_scalar(ffi, lib, spec, (l, m), q)
                assert status == lib.CAT_OK
                for got in (S_np[i], batch["S"][i], one["S"]):
                    res += [(ulp_error(g, r), kk) for g, r, kk in zip(got, ref, kap, strict=True)]
    worst = max(e for e, kk in res if kk <= KAPPA_WELL)
    print(f"\nlift, |q| >> |l + m|: worst {worst:.2f} ulp where kappa <= 4 ({len(res)} components)")
    assert all(e <= BOUND_WELL + BOUND_SLOPE * kk for e, kk in res)


def test_lift_inverts_the_projection():
    rng = np.random.default_rng(RNG_SEED)
    for l, m in LM_LIFT:
        Q = cube(rng, (200, 2)) * 5
        S_, valid = cnp.lift(l, m, Q)
        q, _, qvalid = cnp.spherical_projection(l, m, S_)
        assert valid.all() and qvalid.all()
        np.testing.assert_allclose(q, Q, rtol=1e-13, atol=1e-13 * abs(l + m))


# -- invalid inputs ------------------------------------------------------------------------------------------

BAD_LM = [(math.nan, 1.0), (0.5, math.nan), (math.inf, 1.0), (0.5, -math.inf), (-0.1, 1.0),
          (1.0 + 2**-52, 1.0), (0.5, -0.5), (0.0, 0.0), (1.0, -1.0)]


@pytest.mark.parametrize("l, m", BAD_LM)
def test_invalid_camera_parameters(clib, l, m):
    ffi, lib = clib
    for name, pt in (("spherical_projection", [1.0, 2.0, 3.0]), ("projection_jacobian", [1.0, 2.0, 3.0]),
                     ("lift", [1.0, 2.0])):
        with pytest.raises(ValueError, match=rf"{name}: (invalid parameters|parameter [lm] must be finite)"):
            getattr(cnp, name)(l, m, pt)
        assert cbuild.call_scalar(ffi, lib, SPECS[name], (l, m), pt)[0] == lib.CAT_INVALID_PARAMETERS
        status, out = cbuild.call_batch(ffi, lib, SPECS[name], (l, m), np.array([pt, pt]))
        assert status == lib.CAT_INVALID_PARAMETERS and not any(out[mk].any() for mk in SPECS[name].masks)


def test_invalid_parameter_messages():
    with pytest.raises(ValueError, match=r"l must lie in \[0, 1\] \(got l=1.5, m=0.0\)"):
        cnp.spherical_projection(1.5, 0.0, [1, 2, 3])
    with pytest.raises(ValueError, match=r"l \+ m must be nonzero .* \(got l=0.25, m=-0.25\)"):
        cnp.lift(0.25, -0.25, [1, 2])
    with pytest.raises(ValueError, match="parameter l must be finite, got nan"):
        cnp.lift(math.nan, 1.0, [1, 2])
    with pytest.raises(ValueError, match="parameter m must be a scalar"):
        cnp.spherical_projection(0.5, [1.0, 2.0], [1, 2, 3])
    with pytest.raises(ValueError, match=r"X must have shape \(\.\.\., 3\), got \(2,\)"):
        cnp.spherical_projection(0.5, 1.0, [1, 2])
    with pytest.raises(ValueError, match="X must be real numbers"):
        cnp.spherical_projection(0.5, 1.0, [1j, 2, 3])
    for eps, p in ((0.0, 1.0), (-1.0, 1.0), (math.nan, 1.0), (1.0, 0.0), (1.0, math.inf)):
        with pytest.raises(ValueError, match="sphere_parameters: "):
            cnp.sphere_parameters(eps, p)
    for f in (0.0, -2.0, math.nan, math.inf):
        with pytest.raises(ValueError, match="perspective_parameters: "):
            cnp.perspective_parameters(f)
    with pytest.raises(ValueError, match="result is not finite"):
        cnp.sphere_parameters(1.0, 1e308)  # m = 2p - 1 overflows


def test_invalid_points_are_masked_never_silent(clib):
    ffi, lib = clib
    X = np.array([[0.0, 0.0, 0.0], [np.nan, 1, 1], [1, np.inf, 1], [1, 1, -np.inf], [1.0, 2.0, 2.0]])
    for l, m in ((0.0, 1.0), (0.5, 1.0), (1.0, 1.0)):
        q, qa, valid, valid_a = cnp.spherical_projection(l, m, X, return_masks=True)
        assert valid.tolist() == valid_a.tolist() == [False, False, False, False, True]
        assert np.isnan(q[:4]).all() and np.isfinite(q[4]).all() and np.isnan(qa[:4]).all()
        status, out = cbuild.call_batch(ffi, lib, SPECS["spherical_projection"], (l, m), X)
        assert status == 0 and out["valid"].tolist() == valid.tolist()
        codes = [cbuild.call_scalar(ffi, lib, SPECS["spherical_projection"], (l, m), x)[0] for x in X]
        assert codes == [lib.CAT_NO_FINITE_IMAGE] + [lib.CAT_NONFINITE_INPUT] * 3 + [lib.CAT_OK]
    # |q| = 4e600: overflow
    q, qa, valid, valid_a = cnp.spherical_projection(1.0, 1.0, [1e-300, 0.0, 1e300], return_masks=True)
    assert not valid and valid_a and np.isnan(q).all() and np.isfinite(qa).all()
    assert cbuild.call_scalar(ffi, lib, SPECS["spherical_projection"], (1.0, 1.0), [1e-300, 0, 1e300])[0] == 2
    for l, m in ((0.0, 1.0), (0.5, 1.0), (1.0, 1.0)):  # the Jacobian: invalid exactly where the projection is
        JX, Jlm, valid = cnp.projection_jacobian(l, m, X)
        assert valid.tolist() == [False, False, False, False, True]
        assert np.isnan(JX[:4]).all() and np.isnan(Jlm[:4]).all() and np.isfinite(JX[4]).all()
        status, out = cbuild.call_batch(ffi, lib, SPECS["projection_jacobian"], (l, m), X)
        assert status == 0 and out["valid"].tolist() == valid.tolist() and np.isnan(out["J_X"][:4]).all()
        codes = [cbuild.call_scalar(ffi, lib, SPECS["projection_jacobian"], (l, m), x)[0] for x in X]
        assert codes == [lib.CAT_NO_FINITE_IMAGE] + [lib.CAT_NONFINITE_INPUT] * 3 + [lib.CAT_OK]
    for l, pt in ((1.0, [0.0, 0.0, 5.0]), (0.0, [4.0, 0.0, 0.0]), (0.6, [0.8, 0.0, 0.6])):  # l r = z
        JX, Jlm, valid = cnp.projection_jacobian(l, 1.0, pt)
        assert not valid and np.isnan(JX).all() and np.isnan(Jlm).all()
        status, out = cbuild.call_scalar(ffi, lib, SPECS["projection_jacobian"], (l, 1.0), pt)
        assert status == lib.CAT_NO_FINITE_IMAGE and all(map(math.isnan, out["J_X"] + out["J_lm"]))
    JX, _, valid = cnp.projection_jacobian(1.0, 1.0, [1e-300, 0.0, 1e300])  # |dq/dx| ~ 1e900: overflow
    assert not valid and np.isnan(JX).all()
    JX, Jlm, valid = cnp.projection_jacobian(0.5, 1.0, [[[1.0, 2.0, 3.0]] * 4] * 2)
    assert JX.shape == (2, 4, 2, 3) and Jlm.shape == (2, 4, 2, 2) and valid.shape == (2, 4) and valid.all()
    S_, valid = cnp.lift(0.5, 1.0, [[np.nan, 0], [0, np.inf], [0, 0]])
    assert valid.tolist() == [False, False, True] and np.isnan(S_[:2]).all() and S_[2].tolist() == [0, 0, -1]
    q, _, valid = cnp.spherical_projection(0.5, 1.0, np.ones((0, 3)))
    assert q.shape == (0, 2) and valid.shape == (0,)
    q, _, valid = cnp.spherical_projection(0.5, 1.0, [[[1.0, 2.0, 3.0]] * 4] * 2)
    assert q.shape == (2, 4, 2) and valid.shape == (2, 4) and valid.all()


# -- line images, their foci, the dual parameters, the horizon ----------------------------------------------

LM_LINES = ((0.5, 1.0), (1.0, 0.3), (0.0, 2.0), (0.9, -3.0), (2.0**-40, 1.0), (1 - 2.0**-30, 0.5), (0.3, 0.7))


def normals(rng: np.random.Generator, l: float) -> np.ndarray:
    """Random and adversarial plane normals (all finite and nonzero; any length)."""
    pts = [directions(rng, 30) * decades(rng, -150, 150, size=(30, 1))]
    n = 12  # near the axis, both sides
    (c, s), d = circle(rng, n), decades(rng, -200, -1, n)
    side = np.where(np.arange(n) % 2 == 0, 1.0, -1.0)
    pts.append(np.stack([d * c, d * s, side], axis=1) * decades(rng, -100, 100))
    (c, s), z = circle(rng, 8), signs(rng, 8) * decades(rng, -200, -1, 8)
    pts.append(np.stack([c, s, z], 1))  # near the equator n_z = 0
    if 0 < l < 1:  # near the cone n_z = +-l' |n| (a parabolic line image: a focus goes to infinity)
        e = decades(rng, -12, -2, 10) * signs(rng, 10)
        (c, s), lp = circle(rng, 10), math.sqrt((1 - l) * (1 + l))
        zs = signs(rng, 10) * lp * (1 + e)
        pts.append(np.stack([l * c, l * s, zs], 1))
    pts.append(np.array([[0.0, 0.0, 1.0], [0.0, 0.0, -3.0], [1.0, 0.0, 0.0], [0.0, 2.0**-1074, 1.0],
                         [1e-300, 0.0, 1e300], [3.0, -4.0, 12.0]]))
    return np.concatenate(pts)


def _at_unit_normal(exprs: Sequence[sp.Expr]) -> list[sp.Expr]:
    """The source (derived for a unit normal) at n/|n|: what the functions compute for any nonzero n."""
    r = sp.sqrt(S.nx**2 + S.ny**2 + S.nz**2)
    unit = {S.nx: S.nx / r, S.ny: S.ny / r, S.nz: S.nz / r}
    return [sp.sympify(e).subs(unit, simultaneous=True) for e in exprs]


def _line_function_accuracy(clib, name: str, exprs: Sequence[sp.Expr], which: int = 0,
                            label: str | None = None, bound_well: float = BOUND_WELL,
                            other: tuple[Callable[..., np.ndarray], Sequence[sp.Expr]] | None = None) -> None:
    """Accuracy of output ``which`` of the line function ``name`` against ``exprs`` (at n/|n|).

    ``other``: (``where(l, m, normals)`` -> a mask of the points, the expressions they are compared with
    instead), for a function that returns a different form of the same object there.
    """
    ffi, lib = clib
    spec = SPECS[name]
    label = label or name
    args, point = (S.l, S.m, S.nx, S.ny, S.nz), (S.nx, S.ny, S.nz)
    src = Source(_at_unit_normal(exprs), args, point)
    alt = None if other is None else (other[0], Source(_at_unit_normal(other[1]), args, point))
    rng = np.random.default_rng(RNG_SEED)
    res: dict[str, list[tuple[float, float]]] = {"C": [], "numpy": []}
    out = spec.outputs[which]
    for l, m in LM_LINES:
        Nrm = normals(rng, l)
        status, c_out = cbuild.call_batch(ffi, lib, spec, (l, m), Nrm)
        assert status == 0
        *vals, valid = getattr(cnp, name)(l, m, Nrm, return_masks=True)
        assert np.array_equal(c_out["valid"], valid)
        there = np.zeros(len(Nrm), dtype=bool) if alt is None else alt[0](l, m, Nrm)
        for impl, (vv, ok) in (("C", (c_out[out.name], c_out["valid"])),
                               ("numpy", (vals[which].reshape(-1, out.width), valid))):
            for sel, source in ((~there, src), (there, None if alt is None else alt[1])):
                if sel.any():
                    _compare(label, impl, source, (l, m), Nrm[sel], vv[sel], ok[sel], res[impl])
    for impl in res:
        check(label, impl, res[impl], bound_well=bound_well)


def _parabolic_axial(l: float, m: float, n: np.ndarray) -> np.ndarray:
    """Where line_image_conic returns K_n = C_n/n_z: l = 1 and |(l + m) n_z| < 2^-1022 s, s the power of
    two at or below max |n_i| (decided exactly here; the C compares the rounded product (l + m)(n_z/s),
    which differs only within an ulp of the threshold, none of these points)."""
    if l != 1:
        return np.zeros(len(n), dtype=bool)
    scale = [math.frexp(float(np.max(np.abs(c))))[1] - 1 for c in n]
    with mp.workdps(50):
        return np.array([abs(_mp(l + m) * _mp(c[2])) < mp.ldexp(1, e - 1022)
                         for c, e in zip(n, scale, strict=True)])


def test_line_image_conic_accuracy(clib):
    _line_function_accuracy(clib, "line_image_conic", list(conic()),
                            other=(_parabolic_axial, list(parabolic_line_image_over_nz())))


# Centre and semi-axes: ~11 rounded operations on the longest path (hypot twice, the squares in D, D,
# the products and the quotient, a square root for b), no cancellation except in D near a parabola (where
# the problem is ill-conditioned): 6 ulp where well conditioned (seen <= 4.1).
BOUND_WELL_AXES = 6.0


def test_line_image_axes_accuracy(clib):
    cen = center()
    _line_function_accuracy(clib, "line_image_axes", [cen[0], cen[1]], 0, "line_image_axes (centre)",
                            BOUND_WELL_AXES)
    ab = [sp.sqrt(sp.Abs(axis_along_squared())), sp.sqrt(sp.Abs(axis_across_squared()))]
    _line_function_accuracy(clib, "line_image_axes", ab, 1, "line_image_axes (semi-axes)", BOUND_WELL_AXES)


# Foci: ~16 rounded operations on the longest path (hypot twice, l' = sqrt((1 - l)(1 + l)), l' r -/+ n_z,
# k = l + m and its product, the three-operation denominators l' rho -/+ l n_z, the quotient and the scaled
# product), each within 1/2 ulp: 8 ulp to first order where well conditioned (seen <= 5.1, at kappa 3.9).
BOUND_WELL_FOCI = 8.0


def test_line_image_foci_accuracy(clib):
    f1, f2 = foci()
    cartesian = [f1[0] / f1[2], f1[1] / f1[2], f2[0] / f2[2], f2[1] / f2[2]]
    _line_function_accuracy(clib, "line_image_foci", cartesian, bound_well=BOUND_WELL_FOCI)


FAR_COMPONENTS = np.array([[8589934592.0, 4.302096007700748e-300, 1.0], [2.0**600, 1e-300, -1.0],
                           [1e-300, 2.0**33, 1.0], [3.0, 1e-320, -1e10], [2.0**-30, 1e-310, 1.0],
                           [1e-300, 1.0, 1e-300]])


def test_line_functions_components_far_below_the_largest(clib):
    """As for the projection: normals with a component ~2^-1000 of the largest, whose foci and conic
    centre are nevertheless normal numbers (e.g. n = (2^600, 1e-300, -1) at l = 1: a focus at
    (-, 1.5e-300)); before the ScaledProduct device these came out with no correct digit."""
    ffi, lib = clib
    f1, f2 = foci()
    cen = center()
    cases = (("line_image_foci", 0, [f1[0] / f1[2], f1[1] / f1[2], f2[0] / f2[2], f2[1] / f2[2]]),
             ("line_image_axes", 0, [cen[0], cen[1]]))
    res: list[tuple[float, float]] = []
    for name, which, exprs in cases:
        spec = SPECS[name]
        src = Source(_at_unit_normal(exprs), (S.l, S.m, S.nx, S.ny, S.nz), (S.nx, S.ny, S.nz))
        out = spec.outputs[which]
        for l, m in ((0.0, 1.0), (0.5, 1.0), (1.0, 0.5), (0.9, -3.0)):
            _, c_out = cbuild.call_batch(ffi, lib, spec, (l, m), FAR_COMPONENTS)
            *vals, valid = getattr(cnp, name)(l, m, FAR_COMPONENTS, return_masks=True)
            for got, ok in ((c_out[out.name], c_out["valid"]), (vals[which].reshape(-1, out.width), valid)):
                _compare(f"{name} (far components)", "all", src, (l, m), FAR_COMPONENTS, got, ok, res)
    worst = max(e for e, k in res if k <= KAPPA_WELL)
    print(f"\nline functions, components far below the largest: worst {worst:.2f} ulp (kappa <= 4)")
    assert all(e <= BOUND_WELL + BOUND_SLOPE * k for e, k in res)


def jacobian_defining(l: mp.mpf, m: mp.mpf, x: mp.mpf, y: mp.mpf, z: mp.mpf) -> list[mp.mpf]:
    """dq/dX (row-major) and dq/d(l, m) of q = (l + m)(x, y)/(l r - z), r = |X|, differentiated by hand
    here (not the generated code, not sympy's derivative of the source): with d = l r - z,
    dd/dX_j = l X_j/r - [j = z], dq_i/dX_j = k [i = j]/d - k X_i (dd/dX_j)/d^2, dq_i/dl = X_i/d -
    k X_i r/d^2, dq_i/dm = X_i/d."""
    k = l + m
    X = (x, y, z)
    r = mp.sqrt(x * x + y * y + z * z)
    d = l * r - z
    dd = [l * X[j] / r - (1 if j == 2 else 0) for j in range(3)]
    jx = [k * (1 if i == j else 0) / d - k * X[i] * dd[j] / d**2 for i in range(2) for j in range(3)]
    jlm = [e for i in range(2) for e in (X[i] / d - k * X[i] * r / d**2, X[i] / d)]
    return jx + jlm


def test_projection_jacobian_no_entry_flushes_or_overflows(clib):
    """projection_jacobian(0.6, 0.4, (7.98e307, -1.76e308, 1.13e308)) flushed J_X to 0, flagged valid (the
    scale X_scale r_X overflowed); near the axis at l = 1 with 1e-102 < rho/|X| < 1e-77 it was flagged
    invalid although finite (E^2 overflowed in the scaled form). Now the entries are computed in
    extended-exponent arithmetic and rounded once: over points across the whole double range (near the
    axis at l = 1 down to rho/|X| = 1e-170, huge and tiny |X|, near the horizon at l = 0, components far
    below the largest), the flag is 1 exactly where every exact entry is finite (its reference below
    DBL_MAX), and every entry is within 12 + 4 kappa ulp of the definition (jacobian_defining, at adaptive
    precision; subnormal entries within as many subnormal ulp), C scalar, C batch and numpy alike."""
    ffi, lib = clib
    spec = SPECS["projection_jacobian"]
    _, jac = _jacobian_source()
    kappas = Source(jac, (S.l, S.m, S.x, S.y, S.z), (S.x, S.y, S.z))
    JX, _, valid = cnp.projection_jacobian(0.6, 0.4, [7.98e307, -1.76e308, 1.13e308])
    assert bool(valid) and np.all(JX != 0)
    rng = np.random.default_rng(RNG_SEED)
    cases: list[tuple[float, float, np.ndarray]] = [(0.6, 0.4, np.array([[7.98e307, -1.76e308, 1.13e308]]))]
    for l, m in ((1.0, 0.5), (1.0, -2.5), (1 - 2.0**-30, 0.5)):  # near the axis, both sides
        e = np.arange(40.0, 171.0, 13.0)
        (c, s_), scale = circle(rng, len(e)), decades(rng, -300, 300, (len(e), 1))
        side = np.where(np.arange(len(e)) % 3 == 0, -1.0, 1.0)
        cases.append((l, m, np.stack([10.0**-e * c, 10.0**-e * s_, side], 1) * scale))
    for l, m in ((0.0, 1.0), (0.6, 0.4), (1.0, 0.5)):  # |X| near the largest and the smallest double
        d = directions(rng, 8)
        cases.append((l, m, np.concatenate([d * 1.5e308, d * 2.0**-1070])))
    e = np.arange(100.0, 321.0, 22.0)  # l = 0 near the horizon: z/|X| down to 1e-320
    c, s_ = circle(rng, len(e))
    horizon = np.stack([c, s_, signs(rng, len(e)) * 10.0**-e], 1)
    cases.append((0.0, 1.0, horizon * decades(rng, -30, 30, (len(e), 1))))
    cases.append((0.5, 1.0, FAR_COMPONENTS))
    biggest = mp.mpf(np.finfo(float).max)
    res: list[tuple[float, float]] = []
    flagged = 0
    for l, m, pts in cases:
        _, batch = cbuild.call_batch(ffi, lib, spec, (l, m), pts)
        JX, Jlm, valid = cnp.projection_jacobian(l, m, pts)
        for i, pt in enumerate(pts):
            ref = reference(jacobian_defining, [l, m, *pt])
            _, kap = kappas.at([l, m, *pt])
            finite = ref is not None and all(abs(v) <= biggest for v in ref)
            status, one = cbuild.call_scalar(ffi, lib, spec, (l, m), pt)
            got = {"numpy": [*JX[i].ravel(), *Jlm[i].ravel()], "C scalar": one["J_X"] + one["J_lm"],
                   "C batch": [*batch["J_X"][i], *batch["J_lm"][i]]}
            for impl, ok in (("numpy", valid[i]), ("C batch", batch["valid"][i]), ("C scalar", status == 0)):
                assert bool(ok) == finite, (impl, l, m, pt.tolist(), ref)
                if finite:
                    res += [(ulp_error(g, r), k) for g, r, k in zip(got[impl], ref, kap, strict=True)]
            flagged += not finite
    worst = max(e for e, k in res if k <= KAPPA_WELL)
    print(f"\nprojection_jacobian over the double range: {len(res)} entries, worst {worst:.2f} ulp where "
          f"kappa <= 4, {flagged} points invalid (an exact entry above DBL_MAX)")
    bad = [(e, k) for e, k in res if e > BOUND_WELL_JACOBIAN + BOUND_SLOPE_JACOBIAN * k]
    assert not bad, bad[:5]


def test_projection_jacobian_components_far_below_the_largest(clib):
    """The Jacobian at the same points (its entries take x/X_scale, y/X_scale through ScaledProduct too);
    (2^600, 1e-300, -1) is left out: at l = 0 its dq/dl = -2^1200 overflows (invalid, rightly)."""
    ffi, lib = clib
    spec = SPECS["projection_jacobian"]
    Q1, _ = spherical_projection_pair(S.l, S.m)
    image = (Q1[0] / Q1[2], Q1[1] / Q1[2])
    point = (S.x, S.y, S.z)
    src = Source([sp.diff(q, v) for q in image for v in point], (S.l, S.m, *point), point)
    pts = FAR_COMPONENTS[[0, 2, 3, 4]]
    res: list[tuple[float, float]] = []
    for l, m in ((0.0, 1.0), (0.5, 1.0), (1.0, 0.5)):
        _, c_out = cbuild.call_batch(ffi, lib, spec, (l, m), pts)
        JX, _, valid = cnp.projection_jacobian(l, m, pts)
        for got, ok in ((c_out["J_X"], c_out["valid"]), (JX.reshape(len(pts), 6), valid)):
            _compare("projection_jacobian (far components)", "all", src, (l, m), pts, got, ok, res)
    assert all(e <= BOUND_WELL_JACOBIAN + BOUND_SLOPE_JACOBIAN * k for e, k in res)


def _lm_values(rng: np.random.Generator) -> list[tuple[float, float]]:
    ls = [*rng.uniform(0, 1, 40), *decades(rng, -300, 0, 20), 0.0, 1.0, 0.5, 1 - 2.0**-53, 2.0**-1074]
    out = []
    for i, l in enumerate(ls):
        for m in (rng.uniform(-1, 1) * decades(rng, -5, 5), math.sqrt((1 - l) * (1 + l)) - l, 1.0 - i):
            if l + m != 0:
                out.append((float(l), float(m)))
    return out


def test_dual_parameters_accuracy(clib):
    ffi, lib = clib
    src = Source(list(dual(S.l, S.m)), (S.l, S.m), (S.l, S.m))
    res: dict[str, list[tuple[float, float]]] = {"C": [], "numpy": []}
    for l, m in _lm_values(np.random.default_rng(RNG_SEED)):
        ref, kap = src.at([l, m])
        status, c_out = cbuild.call_scalar(ffi, lib, SPECS["dual_parameters"], (l, m))
        assert status == 0
        for impl, got in (("C", c_out["l_dual"] + c_out["m_dual"]), ("numpy", cnp.dual_parameters(l, m))):
            res[impl] += [(ulp_error(g, r), k) for g, r, k in zip(got, ref, kap, strict=True)]
    for impl in res:
        check("dual_parameters", impl, res[impl])
    for l, m in ((0.6, 1.0), (0.0, 2.0), (1.0, -0.5)):  # Theorem 2: an involution (up to rounding)
        np.testing.assert_allclose(cnp.dual_parameters(*cnp.dual_parameters(l, m)), (l, m), atol=1e-15)


def test_horizon_radius_accuracy(clib):
    ffi, lib = clib
    src = Source([horizon_radius()], (S.l, S.m), (S.l, S.m))
    res: dict[str, list[tuple[float, float]]] = {"C": [], "numpy": []}
    for l, m in _lm_values(np.random.default_rng(RNG_SEED)):
        if l == 0:
            continue
        ref, kap = src.at([l, m])
        status, c_out = cbuild.call_scalar(ffi, lib, SPECS["horizon_radius"], (l, m))
        if abs(ref[0]) > np.finfo(float).max:  # |l + m|/l overflows (l subnormal)
            assert status == lib.CAT_NO_FINITE_IMAGE and math.isnan(c_out["radius"][0])
            with pytest.raises(ValueError, match="horizon_radius: the result is not finite"):
                cnp.horizon_radius(l, m)
            continue
        assert status == 0
        for impl, got in (("C", c_out["radius"]), ("numpy", [cnp.horizon_radius(l, m)])):
            res[impl] += [(ulp_error(g, r), k) for g, r, k in zip(got, ref, kap, strict=True)]
    for impl in res:
        check("horizon_radius", impl, res[impl])


def worst_ulp_table() -> list[str]:
    """The worst ULP per function and implementation measured in this session (tests/conftest.py prints it
    in the terminal summary)."""
    lines = [f"worst ULP (all inputs / kappa <= {KAPPA_WELL:g}):"]
    for name, by_impl in WORST_ULP.items():
        lines.append(f"  {name:<34} " + "  ".join(f"{impl}: {v:.2f} / {WORST_ULP_WELL[name][impl]:.2f}"
                                                  for impl, v in by_impl.items()))
    return lines
