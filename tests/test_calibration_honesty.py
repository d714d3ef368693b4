"""No confident wrong answer (calibration): degenerate data are refused by name, straight line images are
recognised and used, and the reported standard deviations are honest.

The Monte Carlo runs seeded configurations -- good, near-degenerate and degenerate -- with Gaussian pixel
noise and pools ``err / std`` of every intrinsic over the accepted trials: its RMS must be near 1 and no
trial may be confidently wrong (``|err| / std > 6``); every trial on degenerate data must raise a
:class:`DegenerateDataError`. Run with ``-s`` to see the numbers.
"""

from __future__ import annotations

import zlib

import numpy as np
import pytest

from proofs.witnesses import calibration as cal
from proofs.witnesses.calibration.fits import fit_circle_or_line
from proofs.witnesses.calibration.inputs import (
    ConcurrentLinesError,
    DegenerateDataError,
    NotVisibleError,
    TooFewLinesError,
)

TRUTH = {"cx": 517.3, "cy": 503.9, "f": 200.0}
K_PAR = cal.camera_matrix(TRUTH["cx"], TRUTH["cy"], 2 * TRUTH["f"])
#: four lines in general position (the brief's "four good lines")
GOOD4 = [
    ((-0.8, -0.5, -0.7), (0.7, -0.4, -0.9)),
    ((-0.6, 0.6, -0.5), (0.8, 0.3, -0.8)),
    ((-0.5, -0.7, -0.6), (-0.3, 0.8, -0.9)),
    ((0.5, -0.8, -0.4), (0.4, 0.7, -0.7)),
]


def segment(A, B, n=30, l=1.0, K=K_PAR):
    s = np.linspace(0, 1, n)[:, None]
    A, B = np.asarray(A, dtype=float), np.asarray(B, dtype=float)
    return cal.project(A + s * (B - A), l, K)


def vertical_edge(x=0.4, y=0.3, z0=-1.2, z1=-0.2, n=30, l=1.0, K=K_PAR):
    """A line parallel to the axis: its plane contains the axis, its image is straight (through c)."""
    return segment((x, y, z0), (x, y, z1), n, l, K)


def random_line(rng, n=30, l=1.0, K=K_PAR):
    while True:
        A, B = rng.uniform(-1, 1, 3), rng.uniform(-1, 1, 3)
        A[2], B[2] = -rng.uniform(0.2, 1.2), -rng.uniform(0.2, 1.2)
        if np.linalg.norm(A - B) > 0.5:
            return segment(A, B, n, l, K)


def random_vertical(rng, n=30, l=1.0, K=K_PAR):
    x, y = rng.uniform(-1, 1, 2)
    return vertical_edge(x, y, -rng.uniform(0.6, 1.4), -rng.uniform(0.02, 0.4), n, l, K)


def concurrent(rng, k=6, spread=0.0, n=30, l=1.0, K=K_PAR, point=(0.2, -0.1, -0.8)):
    """``k`` lines through one point (each moved by ``spread``: near-concurrent)."""
    out = []
    for i in range(k):
        a = np.pi * i / k + 0.1
        D = np.array([np.cos(a), np.sin(a), 0.3 * np.sin(2 * a)])
        D /= np.linalg.norm(D)
        P = np.asarray(point) + spread * rng.standard_normal(3)
        out.append(segment(P - 0.6 * D, P + 0.6 * D, n, l, K))
    return out


def parallel(rng, k=5, spread=0.0, n=30, l=1.0, K=K_PAR):
    """``k`` parallel lines (directions moved by ``spread``)."""
    D = np.array([1.0, 0.3, 0.2]) / np.linalg.norm([1.0, 0.3, 0.2])
    out = []
    for i in range(k):
        Dk = D + spread * rng.standard_normal(3)
        P = np.array([0.0, 0.25 * i - 0.6, -0.6 - 0.1 * i])
        out.append(segment(P - 0.7 * Dk, P + 0.7 * Dk, n, l, K))
    return out


def noisy(rng, lines, sigma):
    return [P + sigma * rng.standard_normal(P.shape) for P in lines]


def z_parabolic(r):
    return [
        (r.cx - TRUTH["cx"]) / r.std["cx"],
        (r.cy - TRUTH["cy"]) / r.std["cy"],
        (r.f - TRUTH["f"]) / r.std["f"],
    ]


# --------------------------------------------------------------------------------------------------
# Straight line images
# --------------------------------------------------------------------------------------------------


def test_straight_line_images_are_recognised_against_the_noise():
    rng = np.random.default_rng(1)
    edge = vertical_edge()
    found = [fit_circle_or_line(edge + 0.5 * rng.standard_normal(edge.shape)).straight for _ in range(300)]
    assert sum(found) >= 296  # significance 1e-3: about 0.3 of 300 straight edges are called curved
    grid = cal.render_grid(K_PAR, points_per_line=30)
    for P in grid.lines:  # the grid's lines, even the flattest, are curved well beyond 0.5 px of noise
        assert not fit_circle_or_line(P + 0.5 * rng.standard_normal(P.shape)).straight
    exact_line = np.column_stack([np.arange(5.0), 2 * np.arange(5.0)])
    assert fit_circle_or_line(exact_line).straight and not fit_circle_or_line(grid.lines[0]).straight
    # the fit passes through kappa = 0 smoothly: a straight line image has no runaway centre
    a = fit_circle_or_line(edge + 0.5 * rng.standard_normal(edge.shape))
    assert abs(a.kappa) < 1e-3 and np.all(np.isfinite(a.cov))


def test_a_straight_line_image_is_a_line_through_the_centre():
    # two straight line images fix the centre in the closed form; the joint fit then frees their n_z
    rng = np.random.default_rng(2)
    lines = [segment(*GOOD4[0]), segment(*GOOD4[1]), vertical_edge(0.4, 0.3), vertical_edge(-0.5, 0.2)]
    r = cal.calibrate_parabolic(noisy(rng, lines, 0.3))
    assert r.straight == (2, 3)
    assert np.hypot(r.closed_form[0] - TRUTH["cx"], r.closed_form[1] - TRUTH["cy"]) < 3
    assert max(abs(z) for z in z_parabolic(r)) < 5
    assert np.all(np.abs(r.normals[2:, 2]) < 0.03)  # their planes contain the axis (within the noise)


def test_a_vertical_edge_does_not_wreck_four_good_lines():
    rng = np.random.default_rng(3)
    base = [segment(*ab) for ab in GOOD4] + [vertical_edge()]
    worst = 0.0
    for _ in range(40):
        r = cal.calibrate_parabolic(noisy(rng, base, 0.5))
        worst = max(worst, *map(abs, z_parabolic(r)))
        assert np.hypot(r.cx - TRUTH["cx"], r.cy - TRUTH["cy"]) < 10 and abs(r.f / TRUTH["f"] - 1) < 0.03
    assert worst < 5


# --------------------------------------------------------------------------------------------------
# Degenerate data
# --------------------------------------------------------------------------------------------------


def test_six_concurrent_lines_are_refused():
    rng = np.random.default_rng(4)
    for _ in range(20):
        with pytest.raises(ConcurrentLinesError, match="concurrent lines: .*circle centres are collinear"):
            cal.calibrate_parabolic(noisy(rng, concurrent(rng, 6), 0.5))


def test_exact_degenerate_data_are_refused_by_name():
    rng = np.random.default_rng(5)
    with pytest.raises(ConcurrentLinesError):
        cal.calibrate_parabolic(parallel(rng, 5))
    with pytest.raises(ConcurrentLinesError):
        cal.calibrate_parabolic(concurrent(rng, 6))
    one = segment(*GOOD4[0])
    with pytest.raises(TooFewLinesError, match="distinct line"):  # one line, three times
        cal.calibrate_parabolic(noisy(rng, [one, one, one], 0.3))
    with pytest.raises(TooFewLinesError, match="straight"):  # straight line images never fix f
        cal.calibrate_parabolic(
            noisy(rng, [vertical_edge(x, y) for x, y in ((0.4, 0.3), (-0.5, 0.2), (0.1, -0.7))], 0.3)
        )
    assert issubclass(ConcurrentLinesError, DegenerateDataError) and issubclass(
        DegenerateDataError, ValueError
    )


def test_line_images_of_two_cameras_are_not_one_camera():
    rng = np.random.default_rng(6)
    other = cal.camera_matrix(TRUTH["cx"] + 60, TRUTH["cy"], 2 * TRUTH["f"])
    lines = [segment(*ab) for ab in GOOD4[:3]] + [segment(*ab, K=other) for ab in GOOD4]
    with pytest.raises(ValueError, match="not those of one parabolic camera"):
        cal.calibrate_parabolic(noisy(rng, lines, 0.3))


# --------------------------------------------------------------------------------------------------
# Monte Carlo: honest standard deviations
# --------------------------------------------------------------------------------------------------

PARABOLIC_CONFIGS = {
    # name: (scene generator, noise sigma (px), trials)
    "Fig. 10 grid, 6 lines": (
        lambda rng: [cal.render_grid(K_PAR, points_per_line=20).lines[i] for i in (0, 4, 8, 9, 13, 17)],
        0.5,
        20,
    ),
    "3 random lines": (lambda rng: [random_line(rng, 20) for _ in range(3)], 0.5, 30),
    "4 random lines": (lambda rng: [random_line(rng, int(rng.integers(10, 40))) for _ in range(4)], 1.0, 30),
    "4 random lines + vertical edge": (
        lambda rng: [random_line(rng, 25) for _ in range(4)] + [random_vertical(rng, 25)],
        0.5,
        30,
    ),
    "2 random lines + 2 vertical edges": (
        lambda rng: [random_line(rng, 25) for _ in range(2)] + [random_vertical(rng, 25) for _ in range(2)],
        0.5,
        30,
    ),
    "6 near-concurrent lines (0.1)": (lambda rng: concurrent(rng, 6, 0.1), 0.5, 20),
    "6 near-concurrent lines (0.03)": (lambda rng: concurrent(rng, 6, 0.03), 0.5, 30),
    "6 near-concurrent lines (0.01)": (lambda rng: concurrent(rng, 6, 0.01), 0.2, 20),
    "5 near-parallel lines (0.05)": (lambda rng: parallel(rng, 5, 0.05), 0.5, 20),
}
PARABOLIC_DEGENERATE = {
    "6 concurrent lines": (lambda rng: concurrent(rng, 6), 0.5, 20),
    "5 parallel lines": (lambda rng: parallel(rng, 5), 0.5, 15),
    "20 concurrent lines, 100 points each": (lambda rng: concurrent(rng, 20, n=100), 0.5, 5),
}


def K_central(l, horizon=300.0):
    """The central camera of the tests: horizon radius ``g / l`` = 300 px."""
    return cal.camera_matrix(TRUTH["cx"], TRUTH["cy"], l * horizon)


def central_grid(l, idx, n=15):
    return [cal.render_grid(K_central(l), l=l, points_per_line=n).lines[i] for i in idx]


CENTRAL_CONFIGS = {
    # name: (l, scene generator, noise sigma (px), trials)
    "grid, 6 lines, l = 0.9": (0.9, lambda rng: central_grid(0.9, (0, 4, 8, 9, 13, 17)), 0.3, 14),
    "grid, 9 lines, l = 0.7": (0.7, lambda rng: central_grid(0.7, (0, 2, 4, 6, 8, 9, 12, 15, 17)), 0.3, 10),
    "grid, 6 lines, l = 0.97": (0.97, lambda rng: central_grid(0.97, (0, 4, 8, 9, 13, 17)), 0.3, 12),
    "grid, 5 lines + vertical edge, l = 0.8": (
        0.8,
        lambda rng: central_grid(0.8, (0, 8, 9, 13, 17)) + [random_vertical(rng, 15, 0.8, K_central(0.8))],
        0.3,
        12,
    ),
    "8 random lines, l = 0.8": (
        0.8,
        lambda rng: [random_line(rng, 30, 0.8, K_central(0.8)) for _ in range(8)],
        0.2,
        12,
    ),
    "5 random lines, l = 0.8": (
        0.8,
        lambda rng: [random_line(rng, 25, 0.8, K_central(0.8)) for _ in range(5)],
        0.3,
        12,
    ),
}
CENTRAL_DEGENERATE = {
    "one line twice": (
        0.8,
        lambda rng: (lambda P: [P, P])(random_line(rng, 30, 0.8, K_central(0.8))),
        0.3,
        8,
    ),
    "3 vertical edges": (
        0.8,
        lambda rng: [random_vertical(rng, 20, 0.8, K_central(0.8)) for _ in range(3)],
        0.3,
        4,
    ),
}


def z_central(l):
    g = l * 300.0

    def z(r):
        return [
            (r.cx - TRUTH["cx"]) / r.std["cx"],
            (r.cy - TRUTH["cy"]) / r.std["cy"],
            (r.g - g) / r.std["g"],
            (r.l - l) / r.std["l"],
        ]

    return z


def monte_carlo(calibrate, configs, degenerate, z_of):
    z, refused, rows, accepted = [], 0, [], {}
    for name, entry in configs.items():
        *l, make, sigma, trials = entry
        zf = z_of(*l) if l else z_of
        rng = np.random.default_rng(zlib.crc32(name.encode()))
        zs, ref = [], 0
        for _ in range(trials):
            try:
                zs.append(zf(calibrate(noisy(rng, make(rng), sigma))))
            except ValueError:
                ref += 1
        z += zs
        refused += ref
        zz = np.abs(np.array(zs)) if zs else np.full((1, 1), np.nan)
        accepted[name] = len(zs) / trials
        rows.append(
            f"  {name:40s} accepted {len(zs):3d}/{trials:3d}, RMS err/std {np.sqrt((zz**2).mean()):.2f}, "
            f"worst {zz.max():.2f}"
        )
    deg_ok, deg_total, deg_named = 0, 0, 0
    for name, entry in degenerate.items():
        *_, make, sigma, trials = entry
        rng = np.random.default_rng(zlib.crc32(name.encode()))
        ok = named = 0
        for _ in range(trials):
            try:
                calibrate(noisy(rng, make(rng), sigma))
            except DegenerateDataError:
                ok, named = ok + 1, named + 1
            except ValueError:
                ok += 1
        deg_ok, deg_total, deg_named = deg_ok + ok, deg_total + trials, deg_named + named
        rows.append(f"  {name:40s} degenerate: refused {ok}/{trials} ({named} by name)")
    Z = np.abs(np.array(z))
    return Z, refused, (deg_ok, deg_named), deg_total, rows, accepted


def report(kind, Z, refused, trials, deg, deg_total, rows):
    rms, worst = float(np.sqrt((Z**2).mean())), float(Z.max())
    deg_ok, deg_named = deg
    print(
        f"\n{kind} Monte Carlo: RMS of err/std {rms:.2f}, worst |err|/std {worst:.2f}; {Z.size} estimates "
        f"from {len(Z)} accepted trials ({refused} of {trials} refused as undetermined); degenerate data "
        f"refused in {deg_ok}/{deg_total} trials ({deg_named} naming the degeneracy)"
    )
    print("\n".join(rows))
    return rms, worst


def test_monte_carlo_parabolic_standard_deviations_are_honest():
    Z, refused, deg, deg_total, rows, accepted = monte_carlo(
        cal.calibrate_parabolic, PARABOLIC_CONFIGS, PARABOLIC_DEGENERATE, z_parabolic
    )
    trials = sum(t for _, _, t in PARABOLIC_CONFIGS.values())
    rms, worst = report("parabolic", Z, refused, trials, deg, deg_total, rows)
    assert 0.7 <= rms <= 1.5 and worst < 6
    assert deg == (deg_total, deg_total)
    assert accepted["Fig. 10 grid, 6 lines"] == 1 and accepted["4 random lines + vertical edge"] >= 0.9
    assert refused <= 0.35 * trials  # honest by refusing everything would not do


# --------------------------------------------------------------------------------------------------
# Central (hyperbolic / elliptic) calibration
# --------------------------------------------------------------------------------------------------


def test_central_straight_line_image_is_used_and_degenerate_data_refused():
    rng = np.random.default_rng(7)
    lines = central_grid(0.8, (0, 8, 9, 13, 17), n=20) + [vertical_edge(0.4, 0.3, l=0.8, K=K_central(0.8))]
    r = cal.calibrate_central(noisy(rng, lines, 0.3))
    assert r.straight == (5,) and max(abs(z) for z in z_central(0.8)(r)) < 5
    assert abs(r.normals[5, 2]) < 0.03  # the vertical edge's plane contains the axis
    P = random_line(rng, 30, 0.8, K_central(0.8))
    with pytest.raises(DegenerateDataError):
        cal.calibrate_central(noisy(rng, [P, P, P], 0.3))
    with pytest.raises(TooFewLinesError, match="straight"):
        cal.calibrate_central(noisy(rng, [vertical_edge(0.4, 0.3, l=0.8, K=K_central(0.8))] * 3, 0.3))


def test_scene_points_the_mirror_cannot_see():
    K = K_central(0.8)
    with pytest.raises(NotVisibleError, match="cannot see"):  # behind the projection centre (s_z >= l)
        cal.project([[0.1, 0.0, 1.0]], 0.8, K)
    # a hyperbolic mirror with l = 0.8 (eps = 2) sees s_z < 1/2 only; the elliptic one (eps = 1/2) sees more
    high = segment((-0.3, 0.5, 0.45), (0.3, 0.5, 0.45), 30, 0.8, K)  # s_z from 0.61 to 0.67
    lines = central_grid(0.8, (0, 8, 9, 17), n=20) + [high]
    r = cal.calibrate_central(lines)
    assert abs(r.l - 0.8) < 1e-8 and not r.hyperbolic_sees_all and r.max_sz > 0.5
    assert abs(r.eps_elliptic - 0.5) < 1e-8
    with pytest.raises(NotVisibleError, match="cannot see"):
        r.eps_hyperbolic  # noqa: B018
    low = cal.calibrate_central(central_grid(0.8, (0, 8, 9, 17), n=20))
    assert low.hyperbolic_sees_all and abs(low.eps_hyperbolic - 2) < 1e-8


def test_monte_carlo_central_standard_deviations_are_honest():
    Z, refused, deg, deg_total, rows, accepted = monte_carlo(
        cal.calibrate_central, CENTRAL_CONFIGS, CENTRAL_DEGENERATE, z_central
    )
    trials = sum(e[-1] for e in CENTRAL_CONFIGS.values())
    rms, worst = report("central", Z, refused, trials, deg, deg_total, rows)
    assert 0.7 <= rms <= 1.5 and worst < 6
    assert deg[0] == deg_total
    assert accepted["grid, 6 lines, l = 0.9"] == 1 and accepted["8 random lines, l = 0.8"] >= 0.5
