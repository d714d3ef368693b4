"""Synthetic demonstration (Fig. 10): a planar grid, calibration, rectification."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .camera import camera_matrix, lift, project
from .central import calibrate_central
from .inputs import Array
from .parabolic import calibrate_parabolic


@dataclass(frozen=True)
class GridScene:
    """A planar grid seen by a camera: the image points of each grid line and the ground truth."""

    lines: list[Array]  # pixel points of each grid line (noise-free)
    grid_coords: list[Array]  # (s, t) plane coordinates of the same points
    family: Array  # 0 or 1 per line (direction U or V)
    normal: Array  # unit normal of the grid plane
    axes: tuple[Array, Array]  # in-plane unit directions U, V
    origin: Array  # a point of the plane (grid coordinate (0, 0))
    K: Array
    l: float


def _rotation(axis: Sequence[float], angle: float) -> Array:
    a = np.asarray(axis, dtype=float)
    a = a / np.linalg.norm(a)
    Kx = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
    return np.eye(3) + math.sin(angle) * Kx + (1 - math.cos(angle)) * Kx @ Kx


def render_grid(
    K: Array,
    l: float = 1.0,
    n_lines: int = 9,
    points_per_line: int = 40,
    half_size: float = 1.0,
    tilt_deg: float = 35.0,
    origin: Sequence[float] = (0.25, -0.15, -0.9),
) -> GridScene:
    """Image points of a planar ``n_lines x n_lines`` grid below the mirror (all points have ``z < 0``).

    The grid plane passes through ``origin`` and is tilted by ``tilt_deg`` about the axis (1, 1, 0) from
    the horizontal; grid lines run along the plane directions ``U`` and ``V`` over ``[-half_size,
    half_size]``.
    """
    R = _rotation((1.0, 1.0, 0.0), math.radians(tilt_deg))
    U, V, N = R[:, 0], R[:, 1], R[:, 2]
    O = np.asarray(origin, dtype=float)
    ts = np.linspace(-half_size, half_size, n_lines)
    ss = np.linspace(-half_size, half_size, points_per_line)
    lines, coords, fam = [], [], []
    for family, (A, B) in enumerate(((U, V), (V, U))):
        for t in ts:
            X = O + np.outer(ss, A) + t * B
            if np.any(X[:, 2] >= 0):
                raise ValueError("render_grid: the grid reaches z >= 0 (outside the horizon)")
            lines.append(project(X, l, K))
            st = (
                np.column_stack([ss, np.full_like(ss, t)])
                if family == 0
                else np.column_stack([np.full_like(ss, t), ss])
            )
            coords.append(st)
            fam.append(family)
    if N @ O < 0:
        N = -N
    return GridScene(lines, coords, np.array(fam), N, (U, V), O, K, l)


def optics_witness(scene: GridScene, lam: float = 2.0, n_points: int = 5) -> float:
    """Largest pixel distance between the sphere-model image and the ray-traced image
    (proofs.witnesses.optics,
    paraboloid ``|X| = z + lam`` seen orthographically with pixel scale ``g / lam``) of a few grid points.
    """
    from ..optics import ConicMirror, trace

    if scene.l != 1.0:
        raise ValueError("optics_witness: the parabolic scene only (l = 1)")
    mirror = ConicMirror(eps=1, lam=lam)
    K = scene.K
    worst = 0.0
    rng = np.random.default_rng(0)
    for _ in range(n_points):
        i = int(rng.integers(len(scene.lines)))
        j = int(rng.integers(len(scene.lines[i])))
        s, t = scene.grid_coords[i][j]
        X = scene.origin + s * scene.axes[0] + t * scene.axes[1]
        im = trace(mirror, [float(v) for v in X]).image
        xn = np.array([float(im[0]), float(im[1])]) / lam
        q = K[:2, :2] @ xn + K[:2, 2]
        worst = max(worst, float(np.linalg.norm(q - scene.lines[i][j])))
    return worst


def rectify_points(q: ArrayLike, l: float, K: Array, normal: Array, u_axis: Array) -> Array:
    """Fronto-parallel coordinates of image points: lift to the sphere, meet the plane ``normal . X = 1``,
    coordinates along ``u_axis`` (projected into the plane) and ``normal x u``."""
    X = lift(q, l, K)
    n = np.asarray(normal, dtype=float)
    n = n / np.linalg.norm(n)
    P = X / (X @ n)[:, None]
    u = np.asarray(u_axis, dtype=float)
    u = u - (u @ n) * n
    u = u / np.linalg.norm(u)
    v = np.cross(n, u)
    return np.column_stack([P @ u, P @ v])


def plane_from_pencils(normals: Array, family: Array) -> tuple[Array, Array]:
    """Grid plane normal ``D_1 x D_2`` and the direction ``D_1``: ``D_k`` is the common direction of the
    lines of family ``k`` (orthogonal to all their normals: smallest singular vector)."""
    dirs = []
    for k in (0, 1):
        _, _, Vt = np.linalg.svd(normals[family == k])
        dirs.append(Vt[-1])
    N = np.cross(dirs[0], dirs[1])
    return N / np.linalg.norm(N), dirs[0]


def _angle_deg(a: Array, b: Array, unoriented: bool = False) -> float:
    """Angle between two vectors in degrees (``atan2(|a x b|, a . b)``: accurate near 0 and 180);
    ``unoriented``: between the lines they span (in [0, 90])."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    if len(a) == 2:
        a, b = np.append(a, 0.0), np.append(b, 0.0)
    ang = math.degrees(math.atan2(float(np.linalg.norm(np.cross(a, b))), float(a @ b)))
    return min(ang, 180 - ang) if unoriented else ang


def _similarity_rms(A: Array, B: Array) -> float:
    """RMS of ``|s R A + t - B|`` minimised over similarities (rotations and reflections) (Umeyama)."""
    a, b = A - A.mean(axis=0), B - B.mean(axis=0)
    U, S, Vt = np.linalg.svd(b.T @ a)
    R = U @ Vt
    s = S.sum() / (a**2).sum()
    return float(np.sqrt(((s * a @ R.T - b) ** 2).sum(axis=1).mean()))


def render_image(
    scene: GridScene, shape: tuple[int, int] = (1024, 1024), samples: int = 400
) -> NDArray[np.uint8]:
    """A grey image of the grid lines (dense sphere-model samples splatted with a Gaussian, sigma 0.7 px)."""
    img = np.zeros(shape)
    ss = np.linspace(-1, 1, samples)
    U, V = scene.axes
    half = max(float(np.abs(c).max()) for c in scene.grid_coords)
    for coords in scene.grid_coords:
        fixed_s = np.ptp(coords[:, 0]) == 0
        t = coords[0, 0] if fixed_s else coords[0, 1]
        pts = (
            scene.origin + np.outer(half * ss, V) + t * U
            if fixed_s
            else scene.origin + np.outer(half * ss, U) + t * V
        )
        q = project(pts, scene.l, scene.K)
        for dx in (-1, 0, 1):
            for dy in (-1, 0, 1):
                ix = np.round(q[:, 0]).astype(int) + dx
                iy = np.round(q[:, 1]).astype(int) + dy
                w = np.exp(-((ix - q[:, 0]) ** 2 + (iy - q[:, 1]) ** 2) / (2 * 0.7**2))
                ok = (ix >= 0) & (iy >= 0) & (ix < shape[1]) & (iy < shape[0])
                np.add.at(img, (iy[ok], ix[ok]), w[ok])
    return (255 * np.clip(img, 0, 1)).astype(np.uint8)


def rectify_image(
    image: NDArray[np.generic],
    l: float,
    K: Array,
    normal: Array,
    u_axis: Array,
    extent: float,
    size: int = 512,
    centre: tuple[float, float] = (0.0, 0.0),
) -> NDArray[np.uint8]:
    """The fronto-parallel view: for each output pixel the plane point (``normal . X = 1``, coordinates
    ``centre + [-extent, extent]^2`` in the frame of :func:`rectify_points`), projected into ``image``,
    bilinear interpolation; black outside the image."""
    n = np.asarray(normal, dtype=float)
    n = n / np.linalg.norm(n)
    u = np.asarray(u_axis, dtype=float)
    u = u - (u @ n) * n
    u = u / np.linalg.norm(u)
    v = np.cross(n, u)
    a = np.linspace(-extent, extent, size)
    A, B = np.meshgrid(centre[0] + a, centre[1] + a)
    X = n[None, :] + A.reshape(-1, 1) * u + B.reshape(-1, 1) * v
    q = project(X, l, K)
    img = np.asarray(image, dtype=float)
    x, y = q[:, 0], q[:, 1]
    x0, y0 = np.floor(x).astype(int), np.floor(y).astype(int)
    ok = (x0 >= 0) & (y0 >= 0) & (x0 < img.shape[1] - 1) & (y0 < img.shape[0] - 1)
    out = np.zeros(len(q))
    fx, fy = x[ok] - x0[ok], y[ok] - y0[ok]
    i0, j0 = y0[ok], x0[ok]
    out[ok] = (
        img[i0, j0] * (1 - fx) * (1 - fy)
        + img[i0, j0 + 1] * fx * (1 - fy)
        + img[i0 + 1, j0] * (1 - fx) * fy
        + img[i0 + 1, j0 + 1] * fx * fy
    )
    return np.clip(out.reshape(size, size), 0, 255).astype(np.uint8)


#: Ground truth of the demonstration: 1024 x 1024 image, centre off the middle, f = 200 px (horizon 400).
DEMO_TRUTH = {"cx": 517.3, "cy": 503.9, "f": 200.0}


def demo(noise: float, trials: int = 10, seed: int = 2001, aspect_skew: bool = False) -> dict[str, float]:
    """Calibrate and rectify the synthetic grid ``trials`` times with Gaussian pixel noise ``noise``.

    Returns the mean over trials of: ``|dc|`` (px), ``|df|/f`` (%), the angle error of the grid-plane
    normal (deg), the RMS of the rectified grid points after the best similarity, as % of the grid
    spacing, and the error of the angle between the two rectified families (deg, 0 = perpendicular).
    """
    K = camera_matrix(DEMO_TRUTH["cx"], DEMO_TRUTH["cy"], 2 * DEMO_TRUTH["f"])
    scene = render_grid(K)
    spacing = 2.0 / (9 - 1)
    rng = np.random.default_rng(seed)
    acc: dict[str, list[float]] = {
        k: [] for k in ("dc", "df", "normal", "rect", "angle", "rms", "std_c", "std_f")
    }
    for _ in range(trials):
        noisy = [P + noise * rng.standard_normal(P.shape) for P in scene.lines]
        cal = calibrate_parabolic(noisy, aspect_skew=aspect_skew)
        acc["dc"].append(math.hypot(cal.cx - DEMO_TRUTH["cx"], cal.cy - DEMO_TRUTH["cy"]))
        acc["df"].append(100 * abs(cal.f - DEMO_TRUTH["f"]) / DEMO_TRUTH["f"])
        N, D1 = plane_from_pencils(cal.normals, scene.family)
        acc["normal"].append(_angle_deg(N, scene.normal, unoriented=True))
        rect = [rectify_points(P, 1.0, cal.K, N, D1) for P in scene.lines]  # calibration error only
        pts, truth = np.vstack(rect), np.vstack(scene.grid_coords)
        acc["rect"].append(100 * _similarity_rms(pts, truth) / spacing)
        dirs = []
        for k in (0, 1):
            fam = [R - R.mean(axis=0) for R, fk in zip(rect, scene.family, strict=True) if fk == k]
            _, _, Vt = np.linalg.svd(np.vstack(fam))
            dirs.append(Vt[0])
        acc["angle"].append(abs(90 - _angle_deg(dirs[0], dirs[1], unoriented=True)))
        acc["rms"].append(cal.rms)
        acc["std_c"].append(math.hypot(cal.std.get("cx", 0.0), cal.std.get("cy", 0.0)))
        acc["std_f"].append(100 * cal.std.get("f", 0.0) / DEMO_TRUTH["f"])
    return {k: float(np.mean(v)) for k, v in acc.items()}


def demo_images(
    noise: float = 0.5, seed: int = 0, size: int = 512
) -> tuple[NDArray[np.uint8], NDArray[np.uint8]]:
    """(synthetic catadioptric image of the grid, its rectification with a calibration from noisy points)."""
    K = camera_matrix(DEMO_TRUTH["cx"], DEMO_TRUTH["cy"], 2 * DEMO_TRUTH["f"])
    scene = render_grid(K)
    rng = np.random.default_rng(seed)
    cal = calibrate_parabolic([P + noise * rng.standard_normal(P.shape) for P in scene.lines])
    N, D1 = plane_from_pencils(cal.normals, scene.family)
    rect = np.vstack([rectify_points(P, 1.0, cal.K, N, D1) for P in scene.lines])
    mid = 0.5 * (rect.min(axis=0) + rect.max(axis=0))
    extent = 0.55 * float(np.ptp(rect, axis=0).max())
    img = render_image(scene)
    return img, rectify_image(img, 1.0, cal.K, N, D1, extent, size, (float(mid[0]), float(mid[1])))


def demo_central(noise: float, l: float = 0.9, trials: int = 5, seed: int = 7) -> dict[str, float]:
    """:func:`calibrate_central` on the synthetic grid (horizon radius 300 px): mean ``|dc|`` (px),
    ``|dg|/g`` (%), ``|dl|``, and the mean predicted standard deviations of ``c`` and ``l``."""
    g = 300.0 * l
    K = camera_matrix(DEMO_TRUTH["cx"], DEMO_TRUTH["cy"], g)
    scene = render_grid(K, l=l)
    rng = np.random.default_rng(seed)
    acc: dict[str, list[float]] = {k: [] for k in ("dc", "dg", "dl", "std_c", "std_l")}
    for _ in range(trials):
        cal = calibrate_central([P + noise * rng.standard_normal(P.shape) for P in scene.lines])
        acc["dc"].append(math.hypot(cal.cx - DEMO_TRUTH["cx"], cal.cy - DEMO_TRUTH["cy"]))
        acc["dg"].append(100 * abs(cal.g - g) / g)
        acc["dl"].append(abs(cal.l - l))
        acc["std_c"].append(math.hypot(cal.std.get("cx", 0.0), cal.std.get("cy", 0.0)))
        acc["std_l"].append(cal.std.get("l", 0.0))
    return {k: float(np.mean(v)) for k, v in acc.items()}


def demo_table(noises: Sequence[float] = (0.0, 0.1, 0.5, 1.0), trials: int = 10, seed: int = 2001) -> str:
    """Markdown table of :func:`demo` for the noise levels (prints it and returns it)."""
    K = camera_matrix(DEMO_TRUTH["cx"], DEMO_TRUTH["cy"], 2 * DEMO_TRUTH["f"])
    scene = render_grid(K)
    witness = optics_witness(scene)
    n_pts = sum(len(P) for P in scene.lines)
    head = (
        f"Synthetic Fig. 10: parabolic camera, c = ({DEMO_TRUTH['cx']}, {DEMO_TRUTH['cy']}) px, "
        f"f = {DEMO_TRUTH['f']} px (horizon radius {2 * DEMO_TRUTH['f']} px); a 9 x 9 planar grid tilted "
        f"35 deg, {len(scene.lines)} lines, {n_pts} points; Gaussian noise per coordinate; mean of "
        f"{trials} trials. Sphere model vs ray tracer (proofs.witnesses.optics, 50 digits): "
        f"max {witness:.1e} px.\n\n"
    )
    rows = [
        "| noise (px) | \\|Δc\\| (px) | \\|Δf\\|/f (%) | predicted σ_c (px) | predicted σ_f (%) "
        "| plane normal (deg) | rectification (% of spacing) | right angle error (deg) "
        "| residual RMS (px) |",
        "|---:|---:|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for s in noises:
        r = demo(s, trials=trials, seed=seed)
        rows.append(
            f"| {s:g} | {r['dc']:.3g} | {r['df']:.3g} | {r['std_c']:.3g} | {r['std_f']:.3g} "
            f"| {r['normal']:.3g} | {r['rect']:.3g} | {r['angle']:.3g} | {r['rms']:.3g} |"
        )
    out = head + "\n".join(rows)
    print(out)
    return out
