"""An optical ray-trace witness for central catadioptric projection, independent of the paper's algebra.

Light is traced by the law of reflection off ideal mirror surfaces; nothing here uses the sphere model
or any projection formula of Geyer & Daniilidis.  The only inputs are the mirror surfaces, the camera
centres and the law of reflection, so the sphere model can be compared against these numbers.

Frame (fixed): the effective viewpoint ``F1`` is the origin, the mirror axis is the ``z`` axis.

* :class:`ConicMirror` ``(eps, lam, mu)``: the surface ``|X| = eps*z + lam`` (focus-directrix form,
  ``lam`` the semi-latus rectum).  ``eps < 1`` ellipsoid, ``eps == 1`` paraboloid, ``eps > 1`` the one
  sheet of a hyperboloid of two sheets on which ``eps*z + lam > 0`` (the sheet around ``F1``; the other
  sheet, where the camera sits, never reflects).  For ``eps != 1`` the camera is a pinhole at the second
  focus ``F2 = (0, 0, 2*eps*lam/(1 - eps**2))`` with image plane ``z = -mu``; for ``eps == 1`` it is
  orthographic along the axis (``F2`` is the axis' point at infinity) and the image of a mirror point
  ``R`` is ``(R_x, R_y)`` whatever ``mu``.
* :class:`PlanarMirror` ``(f)``: the plane ``z = -2f``, a pinhole at ``F2 = (0, 0, -4f)`` (the mirror
  image of ``F1``) and image plane ``z = -3f``.

:func:`trace` follows the line of light through the scene point ``X`` and ``F1``: it meets the mirror
at ``R = t*X/|X|`` with ``t > 0`` (found by intersecting the ray with the quadric ``|X|^2 = (eps z +
lam)^2`` through the quadratic formula and keeping the root on the reflecting sheet), reflects the
direction of propagation about the surface normal (the gradient of the implicit function) and
intersects the reflected line with the image plane.  The focal property of the conic -- the reflected
line passes through ``F2`` -- is *not* assumed; its failure is measured (``focal_residual``).

Conventions and limits:

* A point without an image raises :class:`NoImageError` (deliberately *not* a ``ValueError``, so that
  "this point is invisible" cannot be confused with "the input is malformed").  Malformed input raises
  ``ValueError`` (or ``TypeError`` for a non-number).
* The mirror is an ideal two-sided reflector without occlusion.  The image is that of the reflected
  *line*; :attr:`TraceResult.reaches_camera` says whether the light, oriented as it propagates, actually
  moves toward the camera (a real image) or away from it (a virtual one).  Light from ``X`` travels
  toward ``F1`` when ``X`` lies beyond the mirror point (``|X| > t``) and away from ``F1`` when ``X``
  lies between ``F1`` and the mirror (``|X| < t``).
* All arithmetic is mpmath at :data:`DPS` = 50 significant digits.  Inputs (``int``, ``float``, ``str``,
  ``mpf``, ``fractions.Fraction``) are converted at that precision; a ``float`` stands for its exact
  binary value.
"""

from __future__ import annotations

import numbers
import random
from collections.abc import Sequence
from dataclasses import dataclass

import mpmath
from mpmath import mpf

__all__ = [
    "DPS",
    "ConicMirror",
    "Mirror",
    "NoImageError",
    "PlanarMirror",
    "TraceResult",
    "random_scene_points",
    "trace",
]

#: Working precision (significant decimal digits) of every computation in this module.
DPS = 50
#: A reflected ray whose direction has ``|z|`` component at most ``10**-PARALLEL_EXP`` is treated as
#: parallel to the image plane (its image is at infinity within working precision).
PARALLEL_EXP = 45

Vec3 = tuple[mpf, mpf, mpf]


class NoImageError(Exception):
    """The scene point has no image under this mirror and camera (a physical fact, not bad input).

    ``reason`` is a short machine-readable tag: ``"misses-mirror"`` (the line of light through ``F1``
    meets the reflecting surface only at ``t <= 0``) or ``"image-at-infinity"`` (the reflected line is
    parallel to the image plane).
    """

    def __init__(self, reason: str, message: str) -> None:
        super().__init__(message)
        self.reason = reason

    def __reduce__(self) -> tuple[type[NoImageError], tuple[str, str]]:
        return (type(self), (self.reason, str(self)))


# --------------------------------------------------------------------------------------------------
# Input conversion and small vector helpers (all at the caller's current precision: call under DPS).


def _real(name: str, value: object) -> mpf:
    """Convert ``value`` to a finite mpf at the current precision, or raise."""
    if isinstance(value, bool):
        raise TypeError(f"{name} must be a real number, got the bool {value!r}")
    if isinstance(value, mpf):
        out = +value  # round to the working precision
    elif isinstance(value, int | float | str):
        try:
            out = mpf(value)
        except ValueError as exc:
            raise ValueError(f"{name} must be a real number, got {value!r}") from exc
    elif isinstance(value, numbers.Rational):
        out = mpf(int(value.numerator)) / mpf(int(value.denominator))
    elif isinstance(value, numbers.Real):
        out = mpf(float(value))
    else:
        raise TypeError(f"{name} must be a real number, got {type(value).__name__} {value!r}")
    if mpmath.isnan(out) or mpmath.isinf(out):
        raise ValueError(f"{name} must be finite, got {value!r}")
    return out


def _point(X: object) -> Vec3:
    if isinstance(X, str | bytes):
        raise ValueError(f"scene point must be a sequence of 3 real numbers, got {X!r}")
    try:
        items = list(X)  # type: ignore[call-overload]
    except TypeError as exc:
        raise ValueError(f"scene point must be a sequence of 3 real numbers, got {X!r}") from exc
    if len(items) != 3:
        raise ValueError(f"scene point must have exactly 3 coordinates, got {len(items)}: {X!r}")
    P = (_real("X[0]", items[0]), _real("X[1]", items[1]), _real("X[2]", items[2]))
    if P[0] == 0 and P[1] == 0 and P[2] == 0:
        raise ValueError("scene point X = (0, 0, 0) is the effective viewpoint F1 and has no image")
    return P


def _dot(a: Vec3, b: Vec3) -> mpf:
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def _cross(a: Vec3, b: Vec3) -> Vec3:
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def _norm(a: Vec3) -> mpf:
    return mpmath.sqrt(_dot(a, a))


def _scale(k: mpf, a: Vec3) -> Vec3:
    return (k * a[0], k * a[1], k * a[2])


def _sub(a: Vec3, b: Vec3) -> Vec3:
    return (a[0] - b[0], a[1] - b[1], a[2] - b[2])


def _unit(a: Vec3) -> Vec3:
    return _scale(1 / _norm(a), a)


def _angle(a: Vec3, b: Vec3) -> mpf:
    """Angle in [0, pi] between two non-zero vectors (atan2 form: accurate near 0 and pi)."""
    return mpmath.atan2(_norm(_cross(a, b)), _dot(a, b))


def _line_distance(P: Vec3, Q: Vec3, v: Vec3) -> mpf:
    """Distance from the point ``P`` to the line ``Q + u v``."""
    return _norm(_cross(_sub(P, Q), v)) / _norm(v)


# --------------------------------------------------------------------------------------------------
# Mirrors


@dataclass(frozen=True)
class ConicMirror:
    """A conic mirror ``|X| = eps*z + lam`` with its camera (pinhole at ``F2``, image plane ``z = -mu``).

    ``eps > 0`` is the eccentricity, ``lam > 0`` the semi-latus rectum, ``mu`` the offset of the image
    plane ``z = -mu`` (ignored by the orthographic camera of the paraboloid ``eps == 1``).  Values are
    converted to mpf at 50 digits.  ``ValueError`` for ``eps <= 0``, ``lam <= 0``, a non-finite value, or
    an image plane through the pinhole (``-mu == z`` of ``F2``).

    >>> m = ConicMirror(2, 3)
    >>> m.kind, [mpmath.nstr(c, 10) for c in m.second_focus]
    ('hyperboloid', ['0.0', '0.0', '-4.0'])
    >>> ConicMirror(1, 2).second_focus is None
    True
    """

    eps: mpf
    lam: mpf
    mu: mpf = mpf(0)

    def __post_init__(self) -> None:
        with mpmath.workdps(DPS):
            eps = _real("eps", self.eps)
            lam = _real("lam", self.lam)
            mu = _real("mu", self.mu)
            if eps <= 0:
                raise ValueError(f"eccentricity eps must be > 0, got {self.eps!r}")
            if lam <= 0:
                raise ValueError(f"semi-latus rectum lam must be > 0, got {self.lam!r}")
            if eps != 1 and -mu == 2 * eps * lam / (1 - eps**2):
                raise ValueError(
                    f"image plane z = -mu = {mpmath.nstr(-mu, 15)} passes through the pinhole F2: "
                    "degenerate camera"
                )
        object.__setattr__(self, "eps", eps)
        object.__setattr__(self, "lam", lam)
        object.__setattr__(self, "mu", mu)

    @property
    def kind(self) -> str:
        """``"ellipsoid"``, ``"paraboloid"`` or ``"hyperboloid"``."""
        if self.eps < 1:
            return "ellipsoid"
        return "paraboloid" if self.eps == 1 else "hyperboloid"

    @property
    def second_focus(self) -> Vec3 | None:
        """``F2 = (0, 0, 2 eps lam / (1 - eps^2))``; ``None`` for the paraboloid (F2 at infinity)."""
        if self.eps == 1:
            return None
        with mpmath.workdps(DPS):
            return (mpf(0), mpf(0), 2 * self.eps * self.lam / (1 - self.eps**2))

    @property
    def scale(self) -> mpf:
        """A length typical of the mirror (``lam``), used to scale tolerances and sample points."""
        return self.lam

    def surface_residual(self, P: Sequence[object]) -> mpf:
        """Signed ``|P| - eps*P_z - lam``: zero exactly on the reflecting surface."""
        with mpmath.workdps(DPS):
            Q = _point(P)
            return _norm(Q) - self.eps * Q[2] - self.lam


@dataclass(frozen=True)
class PlanarMirror:
    """A plane mirror ``z = -2f`` viewed by a pinhole at ``F2 = (0, 0, -4f)``, image plane ``z = -3f``.

    ``f > 0`` is the focal length of the perspective camera; ``ValueError`` otherwise.

    >>> [mpmath.nstr(c, 10) for c in PlanarMirror(1).second_focus]
    ['0.0', '0.0', '-4.0']
    """

    f: mpf

    def __post_init__(self) -> None:
        with mpmath.workdps(DPS):
            f = _real("f", self.f)
            if f <= 0:
                raise ValueError(f"focal length f must be > 0, got {self.f!r}")
        object.__setattr__(self, "f", f)

    kind = "plane"

    @property
    def second_focus(self) -> Vec3:
        """The pinhole ``F2 = (0, 0, -4f)``, the reflection of ``F1`` in the mirror plane."""
        with mpmath.workdps(DPS):
            return (mpf(0), mpf(0), -4 * self.f)

    @property
    def scale(self) -> mpf:
        """A length typical of the mirror (``f``)."""
        return self.f

    def surface_residual(self, P: Sequence[object]) -> mpf:
        """Signed ``P_z + 2f``: zero exactly on the mirror plane."""
        with mpmath.workdps(DPS):
            return _point(P)[2] + 2 * self.f


#: Either kind of mirror (a runtime union, usable with ``isinstance``).
Mirror = ConicMirror | PlanarMirror


@dataclass(frozen=True)
class TraceResult:
    """One traced light path ``X -> R -> camera``.

    * ``image``: the image point (coordinates in the image plane, or ``(R_x, R_y)`` for the paraboloid).
    * ``mirror_point``: ``R = t X/|X|``; ``ray_parameter`` is ``t = |R| > 0``.
    * ``incoming_direction``: unit direction ``d`` of the light arriving at ``R`` (``-X/|X|`` if ``X`` lies
      beyond the mirror, ``+X/|X|`` if it lies between ``F1`` and the mirror).
    * ``normal``: unit surface normal ``N`` at ``R`` (the gradient of the implicit function), oriented to
      face the incoming light (``N . d <= 0``).
    * ``reflected_direction``: ``d' = d - 2 (d . N) N`` (unit).
    * ``focal_residual``: distance from ``F2`` to the reflected line ``R + u d'``; for the paraboloid the
      angle (radians) between that line and the axis.
    * ``incidence_angle``, ``reflection_angle``: angles of ``-d`` and of ``d'`` with ``N``.
    * ``reaches_camera``: the reflected light moves toward ``F2`` (toward ``z = -inf`` for the
      orthographic camera of the paraboloid), i.e. the image is real, not virtual.
    """

    image: tuple[mpf, mpf]
    mirror_point: Vec3
    ray_parameter: mpf
    incoming_direction: Vec3
    normal: Vec3
    reflected_direction: Vec3
    focal_residual: mpf
    incidence_angle: mpf
    reflection_angle: mpf
    reaches_camera: bool


# --------------------------------------------------------------------------------------------------
# Tracing


def _conic_hit(eps: mpf, lam: mpf, X: Vec3) -> mpf:
    """Smallest ``tau > 0`` with ``tau*X`` on the reflecting sheet of ``|P| = eps P_z + lam``.

    The quadric ``x^2 + y^2 + z^2 = (eps z + lam)^2`` restricted to the ray ``tau*X`` is
    ``A tau^2 + B tau + C = 0`` with ``A = X_x^2 + X_y^2 + (1 - eps^2) X_z^2`` (written so that the
    paraboloid, ``eps == 1``, suffers no cancellation near the axis), ``B = -2 eps lam X_z`` and
    ``C = -lam^2``.  The roots come from the cancellation-free quadratic formula; a root is kept if
    ``tau > 0`` and ``eps tau X_z + lam > 0`` (the sheet where the focus-directrix equation holds, not the
    other sheet of the hyperboloid).
    """
    x, y, z = X
    A = x * x + y * y + (1 - eps * eps) * z * z
    B = -2 * eps * lam * z
    C = -(lam * lam)
    disc = B * B - 4 * A * C
    if disc < 0:  # cannot happen for a line through a focus (disc = 4 lam^2 |X|^2), kept as a guard
        raise NoImageError("misses-mirror", "the line through F1 does not meet the mirror (complex roots)")
    sq = mpmath.sqrt(disc)
    q = -(B + sq) / 2 if B >= 0 else -(B - sq) / 2  # |q| >= sq/2 > 0
    roots = [C / q] + ([q / A] if A != 0 else [])
    hits = sorted(tau for tau in roots if tau > 0 and eps * tau * z + lam > 0)
    if not hits:
        raise NoImageError(
            "misses-mirror",
            "the ray from F1 toward X meets the mirror sheet |X| = eps z + lam only at t <= 0 "
            f"(direction cosine with the axis {mpmath.nstr(z / _norm(X), 10)}, eps = {mpmath.nstr(eps, 10)})",
        )
    return hits[0]


def _reflect(X: Vec3, r: mpf, tau: mpf, grad: Vec3) -> tuple[Vec3, Vec3, Vec3]:
    """Incoming direction, oriented unit normal and reflected direction at the mirror point ``tau*X``.

    ``d = (R - X)/|R - X|``, evaluated without cancellation as ``sign(tau - 1) X/|X|`` (``R`` and ``X``
    are collinear with ``F1``); a scene point on the mirror (``tau == 1``) is lit from outside (``-X/|X|``).
    """
    s = _scale(1 / r, X)
    d = s if tau > 1 else _scale(mpf(-1), s)
    N = _unit(grad)
    if _dot(N, d) > 0:
        N = _scale(mpf(-1), N)
    k = 2 * _dot(d, N)
    d_ref = _unit((d[0] - k * N[0], d[1] - k * N[1], d[2] - k * N[2]))
    return d, N, d_ref


def _plane_hit(R: Vec3, v: Vec3, z0: mpf) -> tuple[mpf, mpf]:
    """Intersection ``(x, y)`` of the line ``R + u v`` with the plane ``z = z0``."""
    if abs(v[2]) <= mpf(10) ** (-PARALLEL_EXP):
        raise NoImageError(
            "image-at-infinity", "the reflected ray is parallel to the image plane: the image is at infinity"
        )
    u = (z0 - R[2]) / v[2]
    return (R[0] + u * v[0], R[1] + u * v[1])


def trace(mirror: Mirror, X: Sequence[object]) -> TraceResult:
    """Trace the light from the scene point ``X`` by the law of reflection to the image plane.

    Physical statement: the light through ``X`` aimed at (or coming from) the viewpoint ``F1`` hits the
    mirror at ``R = t X/|X|``, ``t > 0``; reflected with equal angles of incidence and reflection about the
    surface normal, it travels along a line that, for a conic, passes through the second focus ``F2``
    (measured, not assumed: ``focal_residual``) -- parallel to the axis for the paraboloid -- and meets the
    image plane at the returned ``image``.

    Raises ``ValueError`` for ``X`` = 0, a wrong length or non-finite coordinates, ``TypeError`` for a
    non-number, and :class:`NoImageError` when ``X`` has no image (the ray from ``F1`` through ``X``
    misses the reflecting surface, e.g. ``X_z >= 0`` for the plane or a direction outside the
    hyperboloid's asymptotic cone; or the reflected line is parallel to the image plane).

    >>> r = trace(ConicMirror(2, 3), (10, 0, 0))   # hyperboloid, F2 = (0, 0, -4)
    >>> [mpmath.nstr(v, 10) for v in r.image], [mpmath.nstr(v, 10) for v in r.mirror_point]
    (['3.0', '0.0'], ['3.0', '0.0', '0.0'])
    >>> r.focal_residual < mpf(10) ** -45, r.reaches_camera
    (True, True)
    >>> inner = trace(ConicMirror(2, 3), (1, 0, 0))   # X between F1 and the mirror: virtual image
    >>> inner.image == r.image, inner.reaches_camera
    (True, False)
    >>> [mpmath.nstr(v, 10) for v in trace(ConicMirror(1, 2), (1, 0, 0)).image]   # paraboloid
    ['2.0', '0.0']
    >>> [mpmath.nstr(v, 10) for v in trace(PlanarMirror(1), (1, 0, -1)).image]
    ['1.0', '0.0']
    >>> trace(PlanarMirror(1), (0, 0, 1))  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    proofs.witnesses.optics.NoImageError: X_z = 1.0 >= 0: the ray from F1 toward X misses the mirror ...
    """
    if not isinstance(mirror, ConicMirror | PlanarMirror):
        raise TypeError(f"mirror must be a ConicMirror or a PlanarMirror, got {type(mirror).__name__}")
    with mpmath.workdps(DPS):
        P = _point(X)
        if isinstance(mirror, PlanarMirror):
            return _trace_plane(mirror, P)
        return _trace_conic(mirror, P)


def _result(
    R: Vec3, t: mpf, d: Vec3, N: Vec3, d_ref: Vec3, image: tuple[mpf, mpf], residual: mpf, reaches: bool
) -> TraceResult:
    return TraceResult(
        image=image,
        mirror_point=R,
        ray_parameter=t,
        incoming_direction=d,
        normal=N,
        reflected_direction=d_ref,
        focal_residual=residual,
        incidence_angle=_angle(_scale(mpf(-1), d), N),
        reflection_angle=_angle(d_ref, N),
        reaches_camera=bool(reaches),
    )


def _trace_conic(mirror: ConicMirror, X: Vec3) -> TraceResult:
    eps, lam = mirror.eps, mirror.lam
    r = _norm(X)
    tau = _conic_hit(eps, lam, X)
    R = _scale(tau, X)
    # half the gradient of x^2 + y^2 + z^2 - (eps z + lam)^2, z-component expanded (exact for eps == 1)
    grad = (R[0], R[1], (1 - eps * eps) * R[2] - eps * lam)
    d, N, d_ref = _reflect(X, r, tau, grad)
    F2 = mirror.second_focus
    if F2 is None:  # paraboloid, orthographic camera looking up the axis from z = -inf
        residual = mpmath.atan2(mpmath.hypot(d_ref[0], d_ref[1]), abs(d_ref[2]))
        image = (R[0], R[1])
        reaches = d_ref[2] < 0
    else:
        residual = _line_distance(F2, R, d_ref)
        image = _plane_hit(R, d_ref, -mirror.mu)
        reaches = _dot(_sub(F2, R), d_ref) > 0
    return _result(R, tau * r, d, N, d_ref, image, residual, reaches)


def _trace_plane(mirror: PlanarMirror, X: Vec3) -> TraceResult:
    f = mirror.f
    if X[2] >= 0:
        raise NoImageError(
            "misses-mirror",
            f"X_z = {mpmath.nstr(X[2], 10)} >= 0: the ray from F1 toward X misses the mirror plane z = -2f",
        )
    r = _norm(X)
    tau = -2 * f / X[2]  # tau X_z + 2f = 0
    R = _scale(tau, X)
    d, N, d_ref = _reflect(X, r, tau, (mpf(0), mpf(0), mpf(1)))
    F2 = mirror.second_focus
    image = _plane_hit(R, d_ref, -3 * f)
    reaches = _dot(_sub(F2, R), d_ref) > 0
    return _result(R, tau * r, d, N, d_ref, image, _line_distance(F2, R, d_ref), reaches)


# --------------------------------------------------------------------------------------------------
# Sampling


def random_scene_points(
    rng: random.Random,
    n: int,
    mirror: Mirror,
    *,
    margin: float = 0.05,
    max_image: float = 1e3,
) -> list[Vec3]:
    """``n`` random scene points that have a well-conditioned image under ``mirror``.

    Directions are uniform on the sphere, distances log-uniform in ``[0.1, 10] * scale`` (so points lie
    both between ``F1`` and the mirror and beyond it).  A direction is kept only if the ray from ``F1``
    meets the reflecting surface at ``t <= scale / margin`` (for the conics ``1 - eps*s_z >= margin``,
    from ``t (1 - eps s_z) = lam`` on the ray; for the plane ``s_z <= -margin``), and the traced image
    exists with ``|image| <= max_image * scale``.  ``rng`` is a :class:`random.Random`.

    >>> pts = random_scene_points(random.Random(0), 3, ConicMirror(3, 1))
    >>> len(pts), all(trace(ConicMirror(3, 1), p).focal_residual < mpf(10) ** -45 for p in pts)
    (3, True)
    """
    if isinstance(n, bool) or not isinstance(n, int) or n < 0:
        raise ValueError(f"n must be a non-negative int, got {n!r}")
    if not 0 < margin < 1:
        raise ValueError(f"margin must lie in (0, 1), got {margin!r}")
    if not max_image > 0:
        raise ValueError(f"max_image must be > 0, got {max_image!r}")
    out: list[Vec3] = []
    attempts = 0
    with mpmath.workdps(DPS):
        scale = mirror.scale
        while len(out) < n:
            attempts += 1
            if attempts > 1000 * (n + 1):
                raise RuntimeError(f"could not sample {n} visible points for {mirror!r}")
            g = (mpf(rng.gauss(0, 1)), mpf(rng.gauss(0, 1)), mpf(rng.gauss(0, 1)))
            if _norm(g) < mpf("1e-3"):
                continue
            s = _unit(g)
            if isinstance(mirror, PlanarMirror):
                if s[2] > -margin:
                    continue
            elif 1 - mirror.eps * s[2] < margin:
                continue
            X = _scale(scale * mpf(10) ** mpf(rng.uniform(-1, 1)), s)
            try:
                img = trace(mirror, X).image
            except NoImageError:
                continue
            if mpmath.hypot(img[0], img[1]) > max_image * scale:
                continue
            out.append(X)
    return out
