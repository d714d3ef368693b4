"""What the families of functions share: the sphere model's parameters (l, m) and their checks.

Each :class:`~codegen.spec.Param` pairs the :mod:`proofs` symbol (in the sources) with the name in the
emitted code; ``l, m`` are the ``code`` symbols in which the emitted expressions are written.
"""

from __future__ import annotations

import random

import sympy as sp

from proofs.kernel import symbols as S
from proofs.kernel.domains import Factor

from ..spec import Check, Param

UE = sp.UnevaluatedExpr

# Parameters: ``symbol`` (the proofs' symbol, in the sources) and ``code`` (in the emitted expressions).
L_PARAM = Param(S.l, "l", "height of the projection centre (0, 0, l) of the sphere model, 0 <= l <= 1")
M_PARAM = Param(S.m, "m", "the image plane is z = -m (s_{l,m} sign convention); l + m != 0")

l, m = L_PARAM.code, M_PARAM.code

LM_CHECKS = (
    Check(sp.And(l >= 0, l <= 1), "l must lie in [0, 1]"),
    Check(sp.Ne(l + m, 0), "l + m must be nonzero (every point would image to the origin)"),
)


def scale_factor(symbol: sp.Symbol) -> Factor:
    """A proof-domain factor for an arbitrary positive scale (sampled as exact positive rationals)."""

    def sample(rng: random.Random) -> dict[sp.Symbol, sp.Rational]:
        return {symbol: sp.Rational(rng.randint(1, 9), rng.randint(1, 9))}

    return Factor((symbol,), sample, f"{symbol} > 0 arbitrary")
