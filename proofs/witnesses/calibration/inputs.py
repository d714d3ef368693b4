"""Input checks shared by the fits and the calibrations: point arrays, line images, collinearity."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

Array = NDArray[np.float64]

#: Relative tolerance below which a configuration counts as degenerate (collinear points or centres).
DEGENERATE_TOL = 1e-9


class DegenerateDataError(ValueError):
    """The data do not determine the unknowns (a family of solutions fits them within the noise).

    ``kind`` names the degeneracy; ``worst_std`` is, where known, the first-order standard deviation of
    the worst-determined combination of the intrinsics (relative to the focal scale, see
    :func:`.lm.identifiability`), ``direction`` that combination (unit vector over ``names``).
    """

    kind = "degenerate data"

    def __init__(
        self,
        message: str,
        *,
        worst_std: float | None = None,
        direction: Sequence[float] | None = None,
        names: Sequence[str] = (),
    ) -> None:
        super().__init__(message)
        self.worst_std = worst_std
        self.direction = None if direction is None else tuple(float(v) for v in direction)
        self.names = tuple(names)


class TooFewLinesError(DegenerateDataError):
    """Fewer independent line images than unknowns they must determine."""

    kind = "too few independent lines"


class ConcurrentLinesError(DegenerateDataError):
    """The lines are concurrent (or parallel) in space: their normals lie on one great circle."""

    kind = "concurrent lines"


class CollinearCentresError(ConcurrentLinesError):
    """The centres of the line images are collinear (parabolic: the circle centres; central: the conic
    centres lie on one line through the image centre) -- the image-side face of concurrent lines."""

    kind = "collinear centres"


class NotVisibleError(ValueError):
    """Scene points (or image points read as scene points) that the mirror cannot see."""


def _as_points(points: ArrayLike, what: str, min_points: int) -> Array:
    try:
        P = np.asarray(points, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{what}: not an array of numbers ({exc})") from None
    if P.ndim != 2 or P.shape[1] != 2:
        raise ValueError(f"{what}: expected an array of shape (k, 2) of image points, got shape {P.shape}")
    if not np.all(np.isfinite(P)):
        bad = int(np.count_nonzero(~np.isfinite(P).all(axis=1)))
        raise ValueError(f"{what}: {bad} point(s) with NaN or infinite coordinates")
    if len(P) < min_points:
        raise ValueError(f"{what}: {len(P)} point(s), at least {min_points} needed")
    return P


def _as_lines(lines: Sequence[ArrayLike], min_lines: int, min_points: int, what: str) -> list[Array]:
    if isinstance(lines, np.ndarray) and lines.ndim == 2:
        raise ValueError(f"{what}: expected a sequence of point arrays (one per line image), got one array")
    try:
        lines = list(lines)
    except TypeError:
        raise ValueError(f"{what}: expected a sequence of point arrays, one per line image") from None
    if len(lines) < min_lines:
        raise ValueError(f"{what}: {len(lines)} line image(s) given, at least {min_lines} needed")
    return [_as_points(P, f"line image {i}", min_points) for i, P in enumerate(lines)]


def _spread(P: Array) -> tuple[Array, float, float]:
    """Centroid, RMS distance to it, and the ratio of the smaller to the larger principal spread."""
    mean = P.mean(axis=0)
    D = P - mean
    sv = np.linalg.svd(D, compute_uv=False)
    rms = float(np.sqrt((D**2).sum(axis=1).mean()))
    ratio = float(sv[-1] / sv[0]) if sv[0] > 0 else 0.0
    return mean, rms, ratio


def _check_not_collinear(P: Array, what: str) -> tuple[Array, float]:
    mean, rms, ratio = _spread(P)
    if rms == 0:
        raise ValueError(f"{what}: all points coincide")
    if ratio < 1e-7:
        raise ValueError(
            f"{what}: the points are collinear (spread ratio {ratio:.1e}): a straight line image (a line "
            "through the image centre) or too short an arc; no circle through them"
        )
    return mean, rms
