"""Tests of the optical ray-trace witness ``proofs.witnesses.optics``.

Every check here recomputes its quantity from the traced geometry (mirror point, directions) with its
own mpmath code rather than trusting the fields of ``TraceResult``.  The sphere model appears only as an
independent *numeric* function (``sphere_image``); the project's symbolic derivation is compared elsewhere.
"""

from __future__ import annotations

import doctest
import math
import random
from fractions import Fraction

import mpmath
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from mpmath import mpf

from proofs.witnesses import optics
from proofs.witnesses.optics import ConicMirror, NoImageError, PlanarMirror, random_scene_points, trace

DPS = 50
TOL = mpf(10) ** -40
KINDS = ("ellipsoid", "paraboloid", "hyperboloid", "plane")


# ------------------------------------------------------------------------------------------------
# Independent helpers


def dot(a, b):
    return sum((p * q for p, q in zip(a, b, strict=True)), mpf(0))


def cross(a, b):
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def norm(a):
    return mpmath.sqrt(dot(a, a))


def angle(a, b):
    return mpmath.atan2(norm(cross(a, b)), dot(a, b))


def det3(a, b, c):
    return dot(a, cross(b, c))


def dist_point_line(P, Q, v):
    return norm(cross(tuple(p - q for p, q in zip(P, Q, strict=True)), v)) / norm(v)


def rel_err(u, v):
    """Relative distance of two image points (absolute below unit size)."""
    return mpmath.hypot(u[0] - v[0], u[1] - v[1]) / max(mpf(1), mpmath.hypot(v[0], v[1]))


def sphere_image(l, m, X):
    """The sphere model s_{l,m}: ((l+m) x / (l r - z), (l+m) y / (l r - z)), r = |X|; None at infinity."""
    x, y, z = (mpf(c) for c in X)
    den = l * mpmath.sqrt(x * x + y * y + z * z) - z
    if den == 0:
        return None
    return ((l + m) * x / den, (l + m) * y / den)


def focus(mirror):
    """F2 from the mirror parameters, written out here (not read from the module)."""
    if isinstance(mirror, PlanarMirror):
        return (mpf(0), mpf(0), -4 * mirror.f)
    if mirror.eps == 1:
        return None
    return (mpf(0), mpf(0), 2 * mirror.eps * mirror.lam / (1 - mirror.eps**2))


def make_mirror(kind, rng, *, away_from_one=False):
    def length():
        if away_from_one:  # |lam - 1| >= 0.3 so that "m with the other sign" is really different
            return rng.choice([rng.uniform(0.2, 0.7), rng.uniform(1.3, 5.0)])
        return rng.uniform(0.2, 5.0)

    if kind == "ellipsoid":
        return ConicMirror(rng.uniform(0.05, 0.95), length())
    if kind == "paraboloid":
        return ConicMirror(1, length())
    if kind == "hyperboloid":
        return ConicMirror(rng.uniform(1.05, 5.0), length())
    return PlanarMirror(rng.uniform(0.2, 5.0))


def true_sphere_parameters(mirror):
    """(l, m) of the sphere model claimed equivalent for mu = 0 (the brief's statement)."""
    if isinstance(mirror, PlanarMirror):
        return mpf(0), mirror.f
    if mirror.eps == 1:
        return mpf(1), mirror.lam - 1
    l = 2 * mirror.eps / (1 + mirror.eps**2)
    return l, l * mirror.lam - l


@pytest.fixture(autouse=True)
def _precision():
    with mpmath.workdps(DPS):
        yield


@pytest.fixture(scope="module")
def cases():
    """kind -> list of (mirror, X, TraceResult); 4 random mirrors x 8 random visible points per kind."""
    out = {}
    with mpmath.workdps(DPS):
        for seed, kind in enumerate(KINDS):
            rng = random.Random(1000 + seed)
            rows = []
            for _ in range(4):
                mirror = make_mirror(kind, rng, away_from_one=True)
                for X in random_scene_points(rng, 8, mirror):
                    rows.append((mirror, X, trace(mirror, X)))
            out[kind] = rows
    return out


# ------------------------------------------------------------------------------------------------
# The focal property, the surface and the law of reflection


def test_doctests():
    result = doctest.testmod(optics)
    assert result.attempted > 0 and result.failed == 0


@pytest.mark.parametrize("kind", KINDS)
def test_focal_property(kind, cases):
    for mirror, _X, res in cases[kind]:
        R, v = res.mirror_point, res.reflected_direction
        F2 = focus(mirror)
        if F2 is None:  # paraboloid: the reflected ray is parallel to the axis
            measured = mpmath.atan2(mpmath.hypot(v[0], v[1]), abs(v[2]))
        else:
            measured = dist_point_line(F2, R, v)
        assert measured < TOL, (mirror, measured)
        assert res.focal_residual < TOL


@pytest.mark.parametrize("kind", KINDS)
def test_focal_residual_is_sensitive(kind, cases):
    """The measurement can fail: a point 1e-3*scale off F2 along the axis is visibly off the rays."""
    checked = 0
    for mirror, _X, res in cases[kind]:
        R, v = res.mirror_point, res.reflected_direction
        sin_axis = mpmath.hypot(v[0], v[1])  # |sin| of the angle between the reflected line and the axis
        if kind == "paraboloid":
            # the incoming light is far from axial, so axial reflected light is a non-trivial outcome
            d = res.incoming_direction
            if mpmath.hypot(d[0], d[1]) > mpf("1e-3"):
                checked += 1
            continue
        if sin_axis < mpf("1e-3"):
            continue
        F2 = focus(mirror)
        shifted = (F2[0], F2[1], F2[2] + mpf("1e-3") * mirror.scale)
        assert dist_point_line(shifted, R, v) > mpf("1e-7") * mirror.scale
        checked += 1
    assert checked >= len(cases[kind]) // 2


@pytest.mark.parametrize("kind", ["ellipsoid", "hyperboloid"])
def test_theorem1_printed_second_focus_is_not_on_the_reflected_rays(kind, cases):
    """Theorem 1 prints F2 = (0, 0, 4p eps, eps^2 - 1), i.e. z = 2 eps lam/(eps^2 - 1): the opposite
    sign of Lemma 2's F2 (and of this frame's).  The rays do not pass through that point."""
    far = 0
    for mirror, _X, res in cases[kind]:
        printed = (mpf(0), mpf(0), 2 * mirror.eps * mirror.lam / (mirror.eps**2 - 1))
        if dist_point_line(printed, res.mirror_point, res.reflected_direction) > mpf("1e-3"):
            far += 1
    assert far >= 0.9 * len(cases[kind])


@pytest.mark.parametrize("kind", KINDS)
def test_mirror_point_on_surface_and_on_the_ray(kind, cases):
    for mirror, X, res in cases[kind]:
        R = res.mirror_point
        if isinstance(mirror, PlanarMirror):
            on_surface = R[2] + 2 * mirror.f
        else:
            on_surface = norm(R) - mirror.eps * R[2] - mirror.lam
        assert abs(on_surface) < TOL
        assert abs(mirror.surface_residual(R)) < TOL
        # R = t X/|X| with t > 0: collinear with X, same side of F1, t = |R|
        assert norm(cross(R, X)) < TOL * norm(R) * norm(X)
        assert dot(R, X) > 0
        assert abs(res.ray_parameter - norm(R)) < TOL


@pytest.mark.parametrize("kind", KINDS)
def test_law_of_reflection(kind, cases):
    for mirror, X, res in cases[kind]:
        d, N, v = res.incoming_direction, res.normal, res.reflected_direction
        R = res.mirror_point
        # unit vectors; d along the line F1-X
        for u in (d, N, v):
            assert abs(norm(u) - 1) < TOL
        assert norm(cross(d, X)) < TOL * norm(X)
        # the normal is the gradient of the focus-directrix function |P| - eps P_z - lam
        if isinstance(mirror, PlanarMirror):
            grad = (mpf(0), mpf(0), mpf(1))
        else:
            grad = tuple(c / norm(R) for c in R)
            grad = (grad[0], grad[1], grad[2] - mirror.eps)
        assert norm(cross(N, grad)) < TOL * norm(grad)
        # incidence angle == reflection angle, coplanarity, tangential part kept, normal part flipped
        minus_d = tuple(-c for c in d)
        assert abs(angle(minus_d, N) - angle(v, N)) < TOL
        assert abs(res.incidence_angle - res.reflection_angle) < TOL
        assert abs(res.incidence_angle - angle(minus_d, N)) < TOL
        assert abs(det3(d, N, v)) < TOL
        assert abs(dot(v, N) + dot(d, N)) < TOL
        tan_d = [a - dot(d, N) * n for a, n in zip(d, N, strict=True)]
        tan_v = [a - dot(v, N) * n for a, n in zip(v, N, strict=True)]
        assert max(abs(a - b) for a, b in zip(tan_d, tan_v, strict=True)) < TOL
        # the light is actually turned (no mirror is hit at exactly grazing or normal incidence here)
        assert norm(tuple(a - b for a, b in zip(v, d, strict=True))) > mpf("1e-10")


# ------------------------------------------------------------------------------------------------
# Invariances


@pytest.mark.parametrize("kind", KINDS)
def test_image_independent_of_distance_along_the_ray(kind, cases):
    for mirror, X, res in cases[kind]:
        for k in (mpf(3), mpf(1) / 3, mpf(100)):
            other = trace(mirror, tuple(k * c for c in X))
            assert rel_err(other.image, res.image) < TOL
            assert norm(cross(other.reflected_direction, res.reflected_direction)) < TOL


@pytest.mark.parametrize("kind", KINDS)
def test_rotational_equivariance_about_the_axis(kind, cases):
    rng = random.Random(7)
    for mirror, X, res in cases[kind][::2]:
        phi = mpf(rng.uniform(-math.pi, math.pi))
        c, s = mpmath.cos(phi), mpmath.sin(phi)
        Xr = (c * X[0] - s * X[1], s * X[0] + c * X[1], X[2])
        rotated = (c * res.image[0] - s * res.image[1], s * res.image[0] + c * res.image[1])
        assert rel_err(trace(mirror, Xr).image, rotated) < TOL


# ------------------------------------------------------------------------------------------------
# The sphere model as an independent numeric check (mu = 0)


@pytest.mark.parametrize("kind", KINDS)
def test_sphere_model_agrees_with_the_ray_trace(kind, cases):
    for mirror, X, res in cases[kind]:
        l, m = true_sphere_parameters(mirror)
        predicted = sphere_image(l, m, X)
        assert predicted is not None
        assert rel_err(res.image, predicted) < TOL, (mirror, X)


def wrong_parameters(mirror):
    """Plausible but wrong (l, m) choices."""
    l, m = true_sphere_parameters(mirror)
    if isinstance(mirror, PlanarMirror):
        return {"m sign": (l, -m), "parabolic l": (mpf(1), mirror.f - 1)}
    if mirror.eps == 1:
        return {"m sign": (l, -m), "perspective l": (mpf(0), mirror.lam)}
    lw = 2 * mirror.eps / (1 - mirror.eps**2)
    return {"m sign": (l, -m), "l = 2eps/(1-eps^2)": (lw, lw * mirror.lam - lw)}


@pytest.mark.parametrize("kind", KINDS)
def test_wrong_sphere_parameters_disagree(kind, cases):
    for mirror, X, res in cases[kind]:
        r = norm(X)
        if abs(X[2]) < mpf("1e-3") * r or mpmath.hypot(*res.image) < mpf("1e-6"):
            continue  # the equator (wrong l) and the image centre are legitimately shared
        for label, (l, m) in wrong_parameters(mirror).items():
            predicted = sphere_image(l, m, X)
            assert predicted is None or rel_err(res.image, predicted) > mpf("1e-8"), (label, mirror, X)


def test_reciprocal_eccentricities_give_the_same_image():
    """Corollary 3: eps and 1/eps share l, so with the same lam the ellipsoid and hyperboloid agree."""
    rng = random.Random(11)
    for _ in range(4):
        e = mpf(rng.uniform(0.1, 0.9))
        lam = mpf(rng.uniform(0.2, 5.0))
        ellipsoid, hyperboloid = ConicMirror(e, lam), ConicMirror(1 / e, lam)
        for X in random_scene_points(rng, 5, hyperboloid):
            assert rel_err(trace(ellipsoid, X).image, trace(hyperboloid, X).image) < TOL
        # and a genuinely different eccentricity does not
        other = ConicMirror(1 / e + mpf("0.01"), lam)
        X = random_scene_points(rng, 1, hyperboloid)[0]
        if abs(X[2]) > mpf("1e-3") * norm(X):
            assert rel_err(trace(other, X).image, trace(hyperboloid, X).image) > mpf("1e-8")


# ------------------------------------------------------------------------------------------------
# The image plane offset mu


def test_image_plane_offset_mu():
    """Image plane z = -mu: the intercept theorem from the pinhole F2, and the paper's Lemma 2 m formula
    (whose image line [0, 1, -mu] is y = +mu) with its mu replaced by -mu."""
    rng = random.Random(5)
    for kind in ("ellipsoid", "hyperboloid"):
        for _ in range(3):
            base = make_mirror(kind, rng)
            eps, lam = base.eps, base.lam
            z2 = focus(base)[2]
            # keep the image plane well away from the pinhole and mu well away from 0
            mu = -z2 * mpf(rng.choice([rng.uniform(-1.0, -0.1), rng.uniform(0.1, 0.5)]))
            shifted = ConicMirror(eps, lam, mu)
            l = 2 * eps / (1 + eps**2)

            def m_sphere(mu_paper, eps=eps, lam=lam):
                # Lemma 2: m = (mu - eps(eps mu + 2 lam - 2))/(1 + eps^2); s_{l,m} uses the opposite sign
                return -(mu_paper - eps * (eps * mu_paper + 2 * lam - 2)) / (1 + eps**2)

            for X in random_scene_points(rng, 4, base):
                img0, img = trace(base, X).image, trace(shifted, X).image
                k = (z2 + mu) / z2
                assert rel_err(img, (k * img0[0], k * img0[1])) < TOL
                assert rel_err(img, sphere_image(l, m_sphere(-mu), X)) < TOL
                if mpmath.hypot(*img) > mpf("1e-6"):
                    assert rel_err(img, sphere_image(l, m_sphere(mu), X)) > mpf("1e-8")


def test_paraboloid_ignores_mu():
    X = (mpf("0.3"), mpf("-1.2"), mpf("0.7"))
    assert trace(ConicMirror(1, 2, 5), X).image == trace(ConicMirror(1, 2), X).image


# ------------------------------------------------------------------------------------------------
# Points without an image, and real versus virtual images


def test_points_without_image():
    hyp = ConicMirror(2, 1)
    with pytest.raises(NoImageError) as info:  # outside the asymptotic cone: cos > 1/eps
        trace(hyp, (mpf("0.8"), 0, mpf("0.6")))
    assert info.value.reason == "misses-mirror"
    assert not isinstance(info.value, ValueError)
    for X in [(1, 0, 0), (1, 2, 3), (0, 0, 1)]:
        with pytest.raises(NoImageError):
            trace(PlanarMirror(1), X)
    with pytest.raises(NoImageError):  # the paraboloid's own axis, upward
        trace(ConicMirror(1, 1), (0, 0, 5))
    # ellipsoid, direction with cos = 2 eps/(1 + eps^2): the reflected ray is parallel to z = 0
    eps = mpf("0.5")
    c = 2 * eps / (1 + eps**2)
    with pytest.raises(NoImageError) as info:
        trace(ConicMirror(eps, 1), (mpmath.sqrt(1 - c * c), 0, c))
    assert info.value.reason == "image-at-infinity"
    # slightly off that direction the image exists and is far away
    c2 = c + mpf("1e-20")
    far = trace(ConicMirror(eps, 1), (mpmath.sqrt(1 - c2 * c2), 0, c2))
    assert mpmath.hypot(*far.image) > mpf("1e15")


def test_hyperboloid_picks_the_sheet_around_F1():
    """Straight down, the line meets both sheets at t > 0; the mirror is the vertex at z = -lam/(1+eps)."""
    res = trace(ConicMirror(2, 3), (0, 0, -10))
    assert abs(res.mirror_point[2] + 1) < TOL
    assert res.image == (0, 0)


def test_real_and_virtual_images():
    cases = [
        (ConicMirror(2, 1), (mpf(5), 0, mpf(-1)), True),  # hyperboloid, lit from outside
        (ConicMirror(2, 1), (mpf("0.1"), 0, mpf("-0.01")), False),  # inside the sheet: virtual
        (ConicMirror(mpf("0.5"), 1), (mpf("0.1"), 0, mpf("-0.1")), True),  # inside the ellipsoid
        (ConicMirror(mpf("0.5"), 1), (mpf(10), 0, mpf(-3)), False),  # outside the ellipsoid: virtual
        (ConicMirror(1, 1), (mpf(4), 0, mpf(-4)), True),  # paraboloid, outside: ray goes down the axis
        (ConicMirror(1, 1), (mpf("0.1"), 0, mpf("-0.1")), False),
        (PlanarMirror(1), (mpf(1), 0, mpf(-5)), True),  # in front of the mirror
        (PlanarMirror(1), (mpf(1), 0, mpf(-1)), False),  # behind it
    ]
    for mirror, X, real in cases:
        res = trace(mirror, X)
        assert res.reaches_camera is real, (mirror, X)
        # real or virtual, the image of the line of light is the same
        assert rel_err(res.image, trace(mirror, tuple(20 * c for c in X)).image) < TOL


# ------------------------------------------------------------------------------------------------
# Input validation


@pytest.mark.parametrize(
    ("factory", "message"),
    [
        (lambda: ConicMirror(0, 1), "eps must be > 0"),
        (lambda: ConicMirror(-0.5, 1), "eps must be > 0"),
        (lambda: ConicMirror(1, 0), "lam must be > 0"),
        (lambda: ConicMirror(2, -1), "lam must be > 0"),
        (lambda: ConicMirror(float("nan"), 1), "eps must be finite"),
        (lambda: ConicMirror(1, float("inf")), "lam must be finite"),
        (lambda: ConicMirror(0.5, 1, mpf("nan")), "mu must be finite"),
        (lambda: ConicMirror("abc", 1), "eps must be a real number"),
        (lambda: ConicMirror(2, 3, 4), "passes through the pinhole"),
        (lambda: PlanarMirror(0), "f must be > 0"),
        (lambda: PlanarMirror(-2), "f must be > 0"),
        (lambda: PlanarMirror(float("-inf")), "f must be finite"),
        (lambda: trace(ConicMirror(2, 1), (0, 0, 0)), "effective viewpoint"),
        (lambda: trace(PlanarMirror(1), (0.0, -0.0, 0)), "effective viewpoint"),
        (lambda: trace(ConicMirror(2, 1), (1, 2)), "exactly 3"),
        (lambda: trace(ConicMirror(2, 1), (1, float("nan"), 2)), "finite"),
        (lambda: trace(ConicMirror(2, 1), (mpf("inf"), 0, 0)), "finite"),
        (lambda: trace(ConicMirror(2, 1), "xyz"), "sequence"),
        (lambda: random_scene_points(random.Random(0), -1, PlanarMirror(1)), "non-negative"),
    ],
)
def test_bad_input_raises_value_error(factory, message):
    with pytest.raises(ValueError, match=message):
        factory()


def test_non_numbers_raise_type_error():
    with pytest.raises(TypeError):
        ConicMirror(True, 1)
    with pytest.raises(TypeError):
        trace(ConicMirror(2, 1), (1, None, 2))
    with pytest.raises(TypeError):
        trace("mirror", (1, 0, 0))


def test_exact_inputs_are_converted_at_50_digits():
    m = ConicMirror(Fraction(1, 3), "2.5", "0.1")
    assert m.eps == mpf(1) / 3 and m.lam == mpf("2.5") and m.mu == mpf("0.1")
    with mpmath.workdps(15):  # a low caller precision does not leak into the trace
        res = trace(ConicMirror(3, 2), (1, 2, -3))
    assert res.focal_residual < TOL


def test_random_scene_points_are_visible_and_varied():
    rng = random.Random(3)
    for kind in KINDS:
        mirror = make_mirror(kind, rng)
        pts = random_scene_points(rng, 12, mirror)
        assert len(pts) == 12
        inside = sum(trace(mirror, X).ray_parameter > norm(X) for X in pts)
        assert 0 < inside < 12  # both sides of the mirror are sampled
    assert random_scene_points(rng, 0, PlanarMirror(1)) == []


# ------------------------------------------------------------------------------------------------
# Fuzzing: any visible point satisfies the focal property; an invisible one raises NoImageError only


coordinate = st.floats(min_value=-10, max_value=10, allow_nan=False)


@settings(max_examples=60, deadline=None, derandomize=True)  # the same examples in every CI run
@given(
    X=st.tuples(coordinate, coordinate, coordinate),
    eps=st.sampled_from(["0.2", "0.7", "1", "1.5", "4", "plane"]),
    lam=st.floats(min_value=0.1, max_value=10),
)
def test_fuzz_focal_property(X, eps, lam):
    if X == (0, 0, 0):
        return
    with mpmath.workdps(DPS):
        mirror = PlanarMirror(lam) if eps == "plane" else ConicMirror(eps, lam)
        try:
            res = trace(mirror, X)
        except NoImageError:
            return
        R, v = res.mirror_point, res.reflected_direction
        size = 1 + norm(R)
        assert abs(mirror.surface_residual(R)) < TOL * size
        F2 = focus(mirror)
        if F2 is None:
            assert mpmath.hypot(v[0], v[1]) < TOL
        else:
            assert dist_point_line(F2, R, v) < TOL * (size + abs(F2[2]))
        assert abs(res.incidence_angle - res.reflection_angle) < TOL
