"""OpenCV's conventions, in pixels: ``cv2.omnidir``'s unified (Mei) model, and the unified camera model (UCM)
of Basalt and Kalibr, on the certified sphere model.

:func:`project_points` returns what ``cv2.omnidir.projectPoints`` returns (the same camera matrix ``K`` with
skew, the same ``xi``, the same distortion ``D = (k1, k2, p1, p2)``, the same ``rvec``/``tvec``), plus a
validity flag per point, which OpenCV does not give. :func:`unproject_pixels` is its inverse: unit rays in
OpenCV's frame, the distortion inverted by Newton's method with a convergence flag.

Neither re-implements OpenCV's projection formula. Both call the generated, certified functions of this
package (:func:`catadioptric.spherical_projection`, :func:`catadioptric.lift`) with
``(l, m) = sphere_from_omnidir(xi, 1)`` (generated from the claim ``unified.equivalence``: OpenCV's unified
model on the frame rotated by pi about x is ``s_{l,m}`` with the image v axis reversed). With ``gamma = 1``
the image plane of ``s_{l,m}`` is OpenCV's normalised (undistorted) image plane; what remains here is
OpenCV's own convention around it: the rigid motion, the frame flip ``(x, y, z) -> (x, -y, -z)``, the
distortion polynomial and the camera matrix.

>>> import numpy as np
>>> K = np.array([[400.0, 0.0, 320.0], [0.0, 400.0, 240.0], [0.0, 0.0, 1.0]])
>>> uv, valid = project_points([[0.1, -0.2, 1.0], [0.0, 0.0, -1.0]], K, xi=0.8)
>>> uv[0].round(6).tolist(), valid.tolist()
([341.980968, 196.038064], [True, False])
>>> rays, ok = unproject_pixels(uv[:1], K, xi=0.8)
>>> (rays[0] * np.linalg.norm([0.1, -0.2, 1.0])).round(12).tolist(), ok.tolist()
([0.1, -0.2, 1.0], [True])

The point (0, 0, -1) lies behind the projection centre (0, 0, -xi) of OpenCV's frame: OpenCV still returns a
pixel for it (the image of another direction); here it is NaN and not valid.
"""

from __future__ import annotations

import math

import numpy
from numpy.typing import ArrayLike, NDArray

from ._gen.catadioptric_np import lift, sphere_from_omnidir, spherical_projection

__all__ = [
    "project_points",
    "unproject_pixels",
    "rodrigues",
    "ucm_from_omnidir",
    "omnidir_from_ucm",
]

#: this project's frame from OpenCV's (and back): the rotation by pi about the x axis (unified.equivalence)
_FLIP = numpy.array([1.0, -1.0, -1.0])
#: Newton iterations for the inverse distortion (quadratic convergence: 5-8 suffice where it converges)
MAX_ITER = 50
#: relative residual |distort(p) - p_d| / max(|p_d|, |p|) accepted as converged
TOLERANCE = 1e-13


# -- validation ----------------------------------------------------------------------------------------------


def _scalar(function: str, name: str, value: object) -> float:
    if numpy.ndim(value) != 0:
        raise ValueError(f"{function}: {name} must be a real scalar, got shape {numpy.shape(value)}")
    if isinstance(value, (str, bytes)) or numpy.iscomplexobj(value):
        raise ValueError(f"{function}: {name} must be a real number, got {value!r}")
    try:
        v = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{function}: {name} must be a real number, got {value!r}") from exc
    if not math.isfinite(v):
        raise ValueError(f"{function}: {name} must be finite, got {v!r}")
    return v


def _array(function: str, name: str, value: ArrayLike) -> NDArray[numpy.float64]:
    a = numpy.asarray(value)
    if a.dtype.kind not in "biuf":
        raise ValueError(f"{function}: {name} must be real numbers, got dtype {a.dtype}")
    return numpy.asarray(a, dtype=numpy.float64)


def _xi(function: str, xi: object) -> float:
    v = _scalar(function, "xi", xi)
    if not 0 <= v <= 1:
        raise ValueError(
            f"{function}: xi must lie in [0, 1] (the sphere model s_(l,m) has l = xi; xi > 1, a fisheye "
            f"beyond the paper's mirrors, is not covered), got xi={v!r}"
        )
    return v


def _camera_matrix(function: str, K: ArrayLike) -> tuple[float, float, float, float, float]:
    """(fx, s, cx, fy, cy) of OpenCV's K = [[fx, s, cx], [0, fy, cy], [0, 0, 1]], or ValueError."""
    k = _array(function, "K", K)
    if k.shape != (3, 3):
        raise ValueError(
            f"{function}: K must be the 3x3 camera matrix [[fx, s, cx], [0, fy, cy], [0, 0, 1]], "
            f"got shape {k.shape}"
        )
    if not numpy.isfinite(k).all():
        raise ValueError(f"{function}: K must be finite, got {k.tolist()}")
    if not (k[1, 0] == 0 and k[2, 0] == 0 and k[2, 1] == 0 and k[2, 2] == 1):
        raise ValueError(
            f"{function}: K must have the form [[fx, s, cx], [0, fy, cy], [0, 0, 1]] (a transposed K?), "
            f"got {k.tolist()}"
        )
    if not (k[0, 0] > 0 and k[1, 1] > 0):
        raise ValueError(
            f"{function}: K's focal lengths fx = K[0, 0] and fy = K[1, 1] must be positive, "
            f"got fx={k[0, 0]!r}, fy={k[1, 1]!r}"
        )
    return float(k[0, 0]), float(k[0, 1]), float(k[0, 2]), float(k[1, 1]), float(k[1, 2])


def _distortion(function: str, D: ArrayLike | None) -> tuple[float, float, float, float]:
    if D is None:
        return 0.0, 0.0, 0.0, 0.0
    d = _array(function, "D", D)
    if d.size != 4 or d.ndim > 2:
        raise ValueError(
            f"{function}: D must hold the 4 coefficients (k1, k2, p1, p2) of cv2.omnidir, got shape {d.shape}"
        )
    if not numpy.isfinite(d).all():
        raise ValueError(f"{function}: D must be finite, got {d.ravel().tolist()}")
    k1, k2, p1, p2 = (float(v) for v in d.ravel())
    return k1, k2, p1, p2


def _vector3(function: str, name: str, value: ArrayLike | None) -> NDArray[numpy.float64] | None:
    if value is None:
        return None
    v = _array(function, name, value)
    if v.size != 3 or v.ndim > 2:
        raise ValueError(
            f"{function}: {name} must have 3 elements (OpenCV's 3x1 or 1x3), got shape {v.shape}"
        )
    if not numpy.isfinite(v).all():
        raise ValueError(f"{function}: {name} must be finite, got {v.ravel().tolist()}")
    return v.ravel()


def _rows(function: str, name: str, value: ArrayLike, n: int) -> NDArray[numpy.float64]:
    """Points of shape (N, n), or OpenCV's (N, 1, n), as (N, n); or ValueError."""
    a = _array(function, name, value)
    if a.ndim == 3 and a.shape[1] == 1:
        a = a[:, 0, :]
    if a.ndim != 2 or a.shape[1] != n:
        raise ValueError(
            f"{function}: {name} must have shape (N, {n}) (or OpenCV's (N, 1, {n})), got {a.shape}"
        )
    return a


# -- OpenCV's conventions around the sphere model ------------------------------------------------------------


def rodrigues(rvec: ArrayLike) -> NDArray[numpy.float64]:
    """The rotation matrix of a rotation vector, as ``cv2.Rodrigues`` (angle |rvec| about rvec/|rvec|).

    R = I + (sin t / t) [r]_x + ((1 - cos t) / t^2) [r]_x^2 with t = |r|, both coefficients evaluated
    without cancellation (1 - cos t = 2 sin^2(t/2)), so R is accurate for tiny angles too.

    >>> rodrigues([0.0, 0.0, math.pi / 2]).round(15).tolist()
    [[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]]
    """
    r = _vector3("rodrigues", "rvec", rvec)
    assert r is not None
    t = math.hypot(*r)
    a = 1.0 if t == 0 else math.sin(t) / t
    h = 1.0 if t == 0 else math.sin(t / 2) / (t / 2)
    b = 0.5 * h * h
    cross = numpy.array([[0.0, -r[2], r[1]], [r[2], 0.0, -r[0]], [-r[1], r[0], 0.0]])
    return numpy.eye(3) + a * cross + b * (cross @ cross)


def _distort(
    x: NDArray[numpy.float64], y: NDArray[numpy.float64], D: tuple[float, float, float, float]
) -> tuple[NDArray[numpy.float64], NDArray[numpy.float64]]:
    """cv2.omnidir's distortion of normalised image coordinates: radial (k1, k2), tangential (p1, p2)."""
    k1, k2, p1, p2 = D
    r2 = x * x + y * y
    radial = 1 + r2 * (k1 + k2 * r2)
    xy = x * y
    xd = x * radial + 2 * p1 * xy + p2 * (r2 + 2 * x * x)
    yd = y * radial + p1 * (r2 + 2 * y * y) + 2 * p2 * xy
    return xd, yd


def _distortion_jacobian(
    x: NDArray[numpy.float64], y: NDArray[numpy.float64], D: tuple[float, float, float, float]
) -> tuple[NDArray[numpy.float64], ...]:
    """d(x_d, y_d)/d(x, y) of :func:`_distort`: (a, b, c, d) for [[a, b], [c, d]]."""
    k1, k2, p1, p2 = D
    r2 = x * x + y * y
    radial = 1 + r2 * (k1 + k2 * r2)
    dradial = 2 * k1 + 4 * k2 * r2  # d radial / d x = dradial x, / d y = dradial y
    a = radial + dradial * x * x + 2 * p1 * y + 6 * p2 * x
    b = dradial * x * y + 2 * p1 * x + 2 * p2 * y
    d = radial + dradial * y * y + 6 * p1 * y + 2 * p2 * x
    return a, b, b, d


def _unfolded(x: NDArray[numpy.float64], y: NDArray[numpy.float64], D: tuple[float, float, float, float]):
    """The distortion is orientation preserving (positive Jacobian determinant) at 16 points of the segment
    from the image centre to (x, y): the point lies on the sheet of the distortion that contains the centre,
    not beyond a fold (where a strong distortion stops being invertible: two directions, one pixel)."""
    ok = numpy.ones(x.shape, dtype=bool)
    with numpy.errstate(all="ignore"):
        for t in numpy.linspace(1.0 / 16, 1.0, 16):
            a, b, c, d = _distortion_jacobian(t * x, t * y, D)
            ok &= a * d - b * c > 0
    return ok


def _undistort(
    xd: NDArray[numpy.float64],
    yd: NDArray[numpy.float64],
    D: tuple[float, float, float, float],
    max_iter: int,
    tolerance: float,
) -> tuple[NDArray[numpy.float64], NDArray[numpy.float64], NDArray[numpy.bool_]]:
    """Solve distort(x, y) = (xd, yd) by Newton's method from (xd, yd); (x, y, converged).

    Converged: the relative residual is below ``tolerance`` and the solution is unfolded (:func:`_unfolded`).
    """
    k1, k2, _, _ = D
    with numpy.errstate(all="ignore"):
        # start from (xd, yd), or nearer where the highest radial term dominates: r(1 + k1 r^2 + k2 r^4) = rd
        # has its root below (rd/k2)^(1/5) (k2 > 0) or (rd/k1)^(1/3) (k2 = 0 < k1), where Newton from rd
        # would only shrink r by a constant factor per step
        rd = numpy.hypot(xd, yd)
        r0 = rd
        if k2 > 0:
            r0 = numpy.minimum(r0, (rd / k2) ** 0.2)
        elif k2 == 0 and k1 > 0:
            r0 = numpy.minimum(r0, numpy.cbrt(rd / k1))
        shrink = numpy.where(rd > 0, r0 / rd, 1.0)
        x, y = xd * shrink, yd * shrink
        todo = numpy.flatnonzero(numpy.isfinite(x) & numpy.isfinite(y))
        for _ in range(max_iter):
            if not todo.size:
                break
            xa, ya = x[todo], y[todo]
            fx, fy = _distort(xa, ya, D)
            rx, ry = fx - xd[todo], fy - yd[todo]
            a, b, c, d = _distortion_jacobian(xa, ya, D)
            det = a * d - b * c
            sx = (d * rx - b * ry) / det
            sy = (a * ry - c * rx) / det
            step_ok = numpy.isfinite(sx) & numpy.isfinite(sy)
            x[todo] = numpy.where(step_ok, xa - sx, xa)
            y[todo] = numpy.where(step_ok, ya - sy, ya)
            # stop where the step is at rounding level (quadratic convergence) or cannot be taken
            going = step_ok & (numpy.hypot(sx, sy) > 2.0**-50 * numpy.hypot(x[todo], y[todo]))
            todo = todo[going]
        fx, fy = _distort(x, y, D)
        scale = numpy.maximum(numpy.hypot(xd, yd), numpy.hypot(x, y))
        residual = numpy.hypot(fx - xd, fy - yd)
        converged = numpy.isfinite(residual) & (residual <= tolerance * scale)
    return x, y, converged & _unfolded(x, y, D)


def _visible(Xc: NDArray[numpy.float64], xi: float) -> NDArray[numpy.bool_]:
    """z_s + xi > 0 for X_s = X/|X| in OpenCV's frame (the side of the projection centre (0, 0, -xi) that
    the camera sees; Kalibr's and Basalt's rule for xi <= 1), decided without cancellation."""
    with numpy.errstate(all="ignore"):
        scale = numpy.abs(Xc).max(axis=1)
        x, y, z = (Xc / numpy.where(scale > 0, scale, 1.0)[:, None]).T
        # z + xi r > 0  <=>  z > 0, or z <= 0 and xi^2 (x^2 + y^2) > (1 - xi^2) z^2
        return (scale > 0) & ((z > 0) | (xi * xi * (x * x + y * y) > (1 - xi) * (1 + xi) * (z * z)))


def project_points(
    X: ArrayLike,
    K: ArrayLike,
    xi: float,
    D: ArrayLike | None = None,
    rvec: ArrayLike | None = None,
    tvec: ArrayLike | None = None,
) -> tuple[NDArray[numpy.float64], NDArray[numpy.bool_]]:
    """Pixels of scene points as ``cv2.omnidir.projectPoints(X, rvec, tvec, K, xi, D)``, and their validity.

    Args:
        X: scene points in OpenCV's (world) frame, shape (N, 3) or OpenCV's (N, 1, 3).
        K: OpenCV's camera matrix [[fx, s, cx], [0, fy, cy], [0, 0, 1]] (s: skew), fx, fy > 0.
        xi: the mirror parameter, 0 <= xi <= 1 (the projection centre is (0, 0, -xi) in OpenCV's frame).
        D: cv2.omnidir's distortion (k1, k2, p1, p2) (4 elements, any layout); None for none.
        rvec, tvec: the camera pose as in OpenCV: X_camera = R(rvec) X + tvec (R by :func:`rodrigues`);
            None for zero.

    Returns:
        uv: pixels, shape (N, 2): equal to OpenCV's (to rounding) where valid, NaN exactly where not.
        valid: shape (N,): X finite, X_camera != 0, on the seen side z_s + xi > 0 of the projection centre
            (OpenCV returns a pixel beyond it too: the image of another direction), a finite image, and (with
            distortion) not beyond a fold of the distortion, where other directions have the same pixel
            (the distortion's Jacobian is positive on the segment from the image centre to the point).

    Raises:
        ValueError: a parameter of the wrong shape, not finite, or out of range (xi outside [0, 1], a K
            not of OpenCV's form), or X not of shape (N, 3).
    """
    fn = "project_points"
    P = _rows(fn, "X", X, 3)
    fx, s, cx, fy, cy = _camera_matrix(fn, K)
    xi = _xi(fn, xi)
    dist = _distortion(fn, D)
    r = _vector3(fn, "rvec", rvec)
    t = _vector3(fn, "tvec", tvec)
    with numpy.errstate(all="ignore"):
        if r is not None:
            P = P @ rodrigues(r).T
        if t is not None:
            P = P + t
    l, m = sphere_from_omnidir(xi, 1.0)  # certified: unified.equivalence, gamma = 1
    q, _, valid = spherical_projection(l, m, P * _FLIP)
    valid &= _visible(P, xi)
    xu, yu = q[:, 0], -q[:, 1]  # OpenCV's v axis is reversed
    with numpy.errstate(all="ignore"):
        xd, yd = _distort(xu, yu, dist)
        uv = numpy.column_stack([fx * xd + s * yd + cx, fy * yd + cy])
    valid &= numpy.isfinite(uv).all(axis=1)
    if any(dist):
        valid &= _unfolded(xu, yu, dist)
    uv[~valid] = numpy.nan
    return uv, valid


def unproject_pixels(
    uv: ArrayLike,
    K: ArrayLike,
    xi: float,
    D: ArrayLike | None = None,
    *,
    max_iter: int = MAX_ITER,
    tolerance: float = TOLERANCE,
) -> tuple[NDArray[numpy.float64], NDArray[numpy.bool_]]:
    """Unit rays in OpenCV's (camera) frame of pixels: the inverse of :func:`project_points` without pose.

    The pixel goes through K^-1, then the distortion is inverted by Newton's method (at most ``max_iter``
    steps), then the point of the normalised image plane is lifted to the sphere by the certified
    :func:`catadioptric.lift` (the sphere point on the seen side, z_s + xi > 0).

    Returns:
        rays: unit vectors, shape (N, 3); NaN exactly where not valid.
        valid: shape (N,): the pixel is finite, the distortion inversion converged (relative residual below
            ``tolerance``, on the sheet of the distortion that contains the image centre: not beyond a fold
            of a strong distortion), and the lift is finite. Without distortion: the pixel is finite.

    Raises:
        ValueError: as :func:`project_points`, or uv not of shape (N, 2), or max_iter, tolerance out of range.
    """
    fn = "unproject_pixels"
    p = _rows(fn, "uv", uv, 2)
    fx, s, cx, fy, cy = _camera_matrix(fn, K)
    xi = _xi(fn, xi)
    dist = _distortion(fn, D)
    if isinstance(max_iter, bool) or not isinstance(max_iter, int) or max_iter < 1:
        raise ValueError(f"{fn}: max_iter must be a positive integer, got {max_iter!r}")
    tolerance = _scalar(fn, "tolerance", tolerance)
    if not tolerance > 0:
        raise ValueError(f"{fn}: tolerance must be positive, got {tolerance!r}")
    with numpy.errstate(all="ignore"):
        yd = (p[:, 1] - cy) / fy
        xd = (p[:, 0] - cx - s * yd) / fx
    if any(dist):
        xu, yu, converged = _undistort(xd, yd, dist, max_iter, tolerance)
    else:
        xu, yu, converged = xd, yd, numpy.ones(len(xd), dtype=bool)
    l, m = sphere_from_omnidir(xi, 1.0)  # certified: unified.equivalence, gamma = 1
    S, valid = lift(l, m, numpy.column_stack([xu, -yu]))
    valid &= converged
    rays = S * _FLIP
    rays[~valid] = numpy.nan
    return rays, valid


# -- the unified camera model (UCM) of Basalt and Kalibr -----------------------------------------------------


def ucm_from_omnidir(xi: float, K: ArrayLike) -> tuple[float, float, float, float, float]:
    """(alpha, fx, fy, cx, cy) of the UCM that projects as cv2.omnidir with (xi, K) and no distortion.

    The UCM (Basalt's ``UnifiedCamera``, Kalibr's ``eucm`` at beta = 1) projects with d = |X|:
    u = fx x / (alpha d + (1 - alpha) z) + cx, v = fy y / (alpha d + (1 - alpha) z) + cy. Mei's denominator
    z + xi d is (1 + xi) (alpha d + (1 - alpha) z) for alpha = xi / (1 + xi), so fx_ucm = fx / (1 + xi),
    fy_ucm = fy / (1 + xi), and the image centre is unchanged. The UCM has no skew. Any xi >= 0 converts
    (alpha < 1); :func:`project_points` takes xi <= 1 (alpha <= 1/2).

    >>> ucm_from_omnidir(1.0, [[400.0, 0.0, 320.0], [0.0, 380.0, 240.0], [0.0, 0.0, 1.0]])
    (0.5, 200.0, 190.0, 320.0, 240.0)
    """
    fn = "ucm_from_omnidir"
    v = _scalar(fn, "xi", xi)
    if not v >= 0:
        raise ValueError(f"{fn}: xi must be >= 0, got xi={v!r}")
    fx, s, cx, fy, cy = _camera_matrix(fn, K)
    if s != 0:
        raise ValueError(f"{fn}: the UCM has no skew; K[0, 1] must be 0, got {s!r}")
    return v / (1 + v), fx / (1 + v), fy / (1 + v), cx, cy


def omnidir_from_ucm(
    alpha: float, fx: float, fy: float, cx: float, cy: float
) -> tuple[float, NDArray[numpy.float64]]:
    """(xi, K) of cv2.omnidir for the UCM (alpha, fx, fy, cx, cy): the inverse of :func:`ucm_from_omnidir`.

    xi = alpha / (1 - alpha), fx_mei = fx / (1 - alpha) = (1 + xi) fx, fy_mei likewise; 0 <= alpha < 1.

    >>> xi, K = omnidir_from_ucm(0.5, 200.0, 190.0, 320.0, 240.0)
    >>> xi, K.tolist()
    (1.0, [[400.0, 0.0, 320.0], [0.0, 380.0, 240.0], [0.0, 0.0, 1.0]])
    """
    fn = "omnidir_from_ucm"
    a = _scalar(fn, "alpha", alpha)
    if not 0 <= a < 1:
        raise ValueError(f"{fn}: alpha must lie in [0, 1) (alpha = 1 is xi = infinity), got alpha={a!r}")
    f_u, f_v = _scalar(fn, "fx", fx), _scalar(fn, "fy", fy)
    c_u, c_v = _scalar(fn, "cx", cx), _scalar(fn, "cy", cy)
    if not (f_u > 0 and f_v > 0):
        raise ValueError(f"{fn}: the focal lengths must be positive, got fx={f_u!r}, fy={f_v!r}")
    K = numpy.array([[f_u / (1 - a), 0.0, c_u], [0.0, f_v / (1 - a), c_v], [0.0, 0.0, 1.0]])
    return a / (1 - a), K
