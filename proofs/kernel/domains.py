"""Admissible domains: which values the paper's symbols may take, with exact rational samplers.

Samplers return rational points that satisfy the side relations *exactly* (Pythagorean triples,
rational points on the unit sphere), and they are chosen so that the usual square roots
(``sqrt(x^2+y^2)``, ``sqrt(n_x^2+n_y^2)``, ``sqrt(1-l^2)``) are rational too: a counterexample is then
a statement about rational numbers that anyone can re-check by hand.
"""

from __future__ import annotations

import random
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import sympy as sp

from . import symbols as S
from .engine import Deferred, Domain, Point

R = sp.Rational


def rational_between(rng: random.Random, lo: float, hi: float, den: int = 37) -> sp.Rational:
    """A random rational strictly inside (lo, hi)."""
    while True:
        d = rng.randint(2, den)
        n = rng.randint(int(lo * d) - 1, int(hi * d) + 1)
        v = R(n, d)
        if lo < v < hi:
            return v


def random_sign(rng: random.Random) -> int:
    """-1 or +1 with equal probability."""
    return rng.choice((-1, 1))


@dataclass(frozen=True)
class Factor:
    """A group of symbols sampled together."""

    symbols: tuple[sp.Symbol, ...]
    sample: Callable[[random.Random], Point]
    description: str
    relations: tuple[sp.Expr, ...] = ()
    radicals: tuple[tuple[sp.Symbol, sp.Expr], ...] = ()
    positive: tuple[sp.Expr, ...] = ()
    #: a sample with some symbols pinned (None: cannot); default: free symbols are simply overridden
    pinned: Callable[[random.Random, Point], Point | None] | None = None
    #: expressions that are non-zero by hypothesis (samples avoid their zero sets); a :class:`Deferred`
    #: when they need a derivation, so that registering a claim derives nothing
    nonzero: Sequence[sp.Expr] = ()

    def sample_pinned(self, rng: random.Random, pins: Point) -> Point | None:
        mine = {k: v for k, v in pins.items() if k in self.symbols}
        if not mine:
            return self.sample(rng)
        if self.pinned is not None:
            return self.pinned(rng, mine)
        if self.relations:
            return None
        return {**self.sample(rng), **mine}


def _plane(rng: random.Random) -> Point:
    a, b = rng.randint(1, 9), rng.randint(0, 9)
    k = rational_between(rng, 0.05, 3)
    return {S.x: random_sign(rng) * k * (a * a - b * b), S.y: random_sign(rng) * k * 2 * a * b}


def _space(rng: random.Random) -> Point:
    a, b = rational_between(rng, -3, 3), rational_between(rng, -3, 3)
    k = rational_between(rng, 0.05, 3)
    return {S.x: k * 2 * a, S.y: k * 2 * b, S.z: k * (a * a + b * b - 1)}


def rational_unit(rng: random.Random, sx: sp.Symbol, sy: sp.Symbol, sz: sp.Symbol) -> Point:
    """A random rational unit vector (sx, sy, sz): n = (rho cos phi, rho sin phi, cos theta) with rational
    cosines and sines of both angles (rational points of the circle, t -> ((1 - t^2), 2 t)/(1 + t^2))."""
    u, v = rational_between(rng, 0, 1), rational_between(rng, 0, 1)
    rho, cz = 2 * v / (1 + v * v), (1 - v * v) / (1 + v * v)
    c, s = (1 - u * u) / (1 + u * u), 2 * u / (1 + u * u)
    return {sx: random_sign(rng) * rho * c, sy: random_sign(rng) * rho * s, sz: random_sign(rng) * cz}


def _unit_pinned(
    sx: sp.Symbol, sy: sp.Symbol, sz: sp.Symbol
) -> Callable[[random.Random, Point], Point | None]:
    """A rational unit vector with some coordinates pinned, where the rest can be rational."""

    def pinned(rng: random.Random, pins: Point) -> Point | None:
        syms = (sx, sy, sz)
        fixed = [s for s in syms if s in pins]
        free = [s for s in syms if s not in pins]
        left = 1 - sum(sp.Rational(pins[s]) ** 2 for s in fixed)
        if left < 0:
            return None
        if not free:
            return dict(pins) if left == 0 else None
        r = sp.sqrt(left)
        if not r.is_Rational:
            return None
        if len(free) == 1:
            return {**pins, free[0]: random_sign(rng) * r}
        u = rational_between(rng, 0, 1)
        c, s_ = (1 - u * u) / (1 + u * u), 2 * u / (1 + u * u)
        return {**pins, free[0]: random_sign(rng) * r * c, free[1]: random_sign(rng) * r * s_}

    return pinned


s_xy = sp.Symbol("s_xy", nonnegative=True)  # sqrt(x^2 + y^2); a name no paper symbol uses
r_xyz = sp.Symbol("r_xyz", nonnegative=True)  # sqrt(x^2 + y^2 + z^2)

PLANE = Factor((S.x, S.y), _plane, "(x, y) != 0", radicals=((s_xy, S.x**2 + S.y**2),))
SPACE = Factor((S.x, S.y, S.z), _space, "(x, y, z) != 0", radicals=((r_xyz, S.x**2 + S.y**2 + S.z**2),))
HOMOG_W = Factor((S.w,), lambda rng: {S.w: rational_between(rng, -3, 3)}, "w real")
UNIT_N = Factor(
    (S.nz, S.nx, S.ny),
    lambda rng: rational_unit(rng, S.nx, S.ny, S.nz),
    "n_x^2 + n_y^2 + n_z^2 = 1",
    relations=(S.nx**2 + S.ny**2 + S.nz**2 - 1,),
    pinned=_unit_pinned(S.nx, S.ny, S.nz),
)
UNIT_M = Factor(
    (S.mz, S.mx, S.my),
    lambda rng: rational_unit(rng, S.mx, S.my, S.mz),
    "m_x^2 + m_y^2 + m_z^2 = 1",
    relations=(S.mx**2 + S.my**2 + S.mz**2 - 1,),
    pinned=_unit_pinned(S.mx, S.my, S.mz),
)
ECC_ELLIPTIC = Factor(
    (S.eps,), lambda rng: {S.eps: rational_between(rng, 0, 1)}, "0 < epsilon < 1", positive=(1 - S.eps,)
)
ECC_HYPERBOLIC = Factor(
    (S.eps,), lambda rng: {S.eps: rational_between(rng, 1, 6)}, "epsilon > 1", positive=(S.eps - 1,)
)
ECC_CONIC = Factor(
    (S.eps,),
    lambda rng: {S.eps: rng.choice((rational_between(rng, 0, 1), rational_between(rng, 1, 6)))},
    "epsilon > 0, epsilon != 1",
)
LAMBDA = Factor((S.lam,), lambda rng: {S.lam: rational_between(rng, 0, 5)}, "lambda > 0")
MU = Factor((S.mu,), lambda rng: {S.mu: rational_between(rng, -4, 4)}, "mu real")
MIRROR_P = Factor((S.p,), lambda rng: {S.p: rational_between(rng, 0, 4)}, "p > 0")
FOCAL = Factor((S.f,), lambda rng: {S.f: rational_between(rng, 0, 5)}, "f > 0")


def _lm(rng: random.Random) -> Point:
    t = rational_between(rng, 0, 1)
    return {S.l: 2 * t / (1 + t * t), S.m: rational_between(rng, -3, 4)}


SPHERE_LM = Factor((S.l, S.m), _lm, "0 < l < 1, m real", positive=(S.l, 1 - S.l, 1 + S.l))
SPHERE_L1 = Factor((S.m,), lambda rng: {S.m: rational_between(rng, -3, 4)}, "m real")


def _lm_closed(rng: random.Random, ends: tuple[int, ...]) -> Point:
    """(l, m) with l one of the end points ``ends`` (each with probability 1/4) or inside (0, 1), with
    sqrt(1 - l^2) rational."""
    pick = rng.random()
    for k, end in enumerate(ends):
        if pick < (k + 1) / 4:
            return {S.l: sp.Integer(end), S.m: rational_between(rng, -3, 4)}
    return _lm(rng)


#: the sphere model with its limits: l = 0 (perspective) and l = 1 (parabolic) included; samples hit both
SPHERE_L_CLOSED = Factor(
    (S.l, S.m), lambda rng: _lm_closed(rng, (0, 1)), "0 <= l <= 1, m real", positive=(1 + S.l,)
)
#: the sphere model with the parabolic limit l = 1 included (0 < l <= 1)
SPHERE_L_UPTO1 = Factor(
    (S.l, S.m), lambda rng: _lm_closed(rng, (1,)), "0 < l <= 1, m real", positive=(S.l, 1 + S.l)
)


def _orthonormal_pair(rng: random.Random) -> Point:
    # a rational rotation from a rational quaternion (Cayley): n = R e3, m = R e1
    a, b, c, d = (rational_between(rng, -2, 2) for _ in range(4))
    nrm = a * a + b * b + c * c + d * d
    if nrm == 0:
        a = sp.Integer(1)
        nrm = a * a + b * b + c * c + d * d
    R = (
        sp.Matrix(
            [
                [a * a + b * b - c * c - d * d, 2 * (b * c - a * d), 2 * (b * d + a * c)],
                [2 * (b * c + a * d), a * a - b * b + c * c - d * d, 2 * (c * d - a * b)],
                [2 * (b * d - a * c), 2 * (c * d + a * b), a * a - b * b - c * c + d * d],
            ]
        )
        / nrm
    )
    return {S.nx: R[0, 2], S.ny: R[1, 2], S.nz: R[2, 2], S.mx: R[0, 0], S.my: R[1, 0], S.mz: R[2, 0]}


ORTHONORMAL = Factor(
    (S.nz, S.mz, S.nx, S.ny, S.mx, S.my),
    _orthonormal_pair,
    "|n| = |m| = 1, n . m = 0",
    relations=(
        S.nx**2 + S.ny**2 + S.nz**2 - 1,
        S.mx**2 + S.my**2 + S.mz**2 - 1,
        S.nx * S.mx + S.ny * S.my + S.nz * S.mz,
    ),
)


def domain(name: str, *factors: Factor, fixed: Point | None = None) -> Domain:
    """Combine factors into a :class:`Domain` (``fixed`` pins symbols to exact values)."""
    order: list[sp.Symbol] = []
    rels: list[sp.Expr] = []
    rads: list[tuple[sp.Symbol, sp.Expr]] = []
    pos: list[sp.Expr] = []
    desc: list[str] = []
    for fa in factors:
        order += list(fa.symbols)
        rels += list(fa.relations)
        rads += list(fa.radicals)
        pos += list(fa.positive)
        desc.append(fa.description)
    parts = [fa.nonzero for fa in factors]
    nz: Sequence[sp.Expr] = (
        Deferred(lambda: [e for part in parts for e in part])
        if any(isinstance(part, Deferred) for part in parts)
        else tuple(e for part in parts for e in part)
    )
    fixed = dict(fixed or {})
    for k, v in fixed.items():
        desc.append(f"{k} = {v}")

    def avoids(pt: Point) -> bool:
        return all(sp.expand(e.xreplace(pt)) != 0 for e in nz)

    def sample(rng: random.Random) -> Point:
        for _ in range(100):  # the zero sets of the non-zero hypotheses have measure zero
            pt: Point = {}
            for fa in factors:
                pt.update(fa.sample(rng))
            pt.update(fixed)
            if avoids(pt):
                return pt
        raise ValueError(f"domain {name}: no sample avoids the non-zero hypotheses {tuple(nz)}")

    def pinned(rng: random.Random, pins: Point) -> Point | None:
        if any(k in fixed and fixed[k] != v for k, v in pins.items()):
            return None
        pt: Point = {}
        for fa in factors:
            part = fa.sample_pinned(rng, pins)
            if part is None:
                return None
            pt.update(part)
        pt.update(fixed)
        return pt

    return Domain(
        name, tuple(order), tuple(rels), sample, "; ".join(desc), tuple(rads), tuple(pos), pinned, nz
    )


PLANE_POINT = domain("plane point", PLANE)
