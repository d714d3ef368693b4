"""Check a formula, given in LaTeX, against a derived quantity.

>>> from proofs.kernel.registry import load_all
>>> load_all()
>>> print(check("theorem1.hyperbolic.l", r"\\frac{2\\epsilon}{1+\\epsilon^2}").verdict)
holds
>>> print(check("theorem1.hyperbolic.l", r"\\frac{2\\epsilon}{1-\\epsilon^2}").verdict)
fails
"""

from __future__ import annotations

from typing import Any

import sympy as sp

from ..kernel.engine import Relation, Undefined, Verdict, decide
from ..kernel.registry import QUANTITIES, Quantity
from .latex import INDEX, LatexError, expand_pair, has_index, parse_with_denominators


class CheckError(ValueError):
    """Bad input to ``check``: unknown quantity, unreadable LaTeX, unknown symbols, wrong shape."""


def _shape(v: Any) -> tuple[int, ...]:
    if isinstance(v, sp.MatrixBase):
        return v.shape
    if isinstance(v, tuple | list):
        return (len(v),)
    return ()


def _as_value(c: Any, like: Any) -> Any:
    """Bring a parsed candidate to the form of the derived value (tuple -> column Matrix)."""
    if isinstance(like, sp.MatrixBase) and isinstance(c, tuple):
        if like.shape == (len(c) + 1, 1):
            c = (*c, 1)  # a Cartesian point against a homogeneous one: w = 1
        c = sp.Matrix(c)
    if isinstance(like, sp.MatrixBase) and isinstance(c, sp.MatrixBase) and c.shape != like.shape:
        if c.T.shape == like.shape and 1 in c.shape:
            c = c.T
        else:
            raise CheckError(f"shape {c.shape} does not match the quantity's shape {like.shape}")
    if not isinstance(like, sp.MatrixBase) and _shape(c) != ():
        raise CheckError(f"expected a single expression, got {c}")
    return c


def candidate_for(q: Quantity, tex: str) -> Any:
    """Parse ``tex`` into the form of ``q``'s value; unknown symbols and wrong shapes are errors."""
    return parsed_candidate(q, tex)[0]


def parsed_candidate(q: Quantity, tex: str) -> tuple[Any, list[sp.Expr]]:
    """:func:`candidate_for`, and the denominators of the formula as written (it is undefined where one
    vanishes, even when evaluation cancelled it)."""
    try:
        c, dens = parse_with_denominators(tex)
    except LatexError as exc:
        raise CheckError(str(exc)) from None
    # a pair's denominators written with the index i: one for each member (i = 1, 2)
    dens = [
        d.xreplace({INDEX: k})
        for d in dens
        for k in ((1, 2) if INDEX in d.free_symbols else (None,))
        if k is not None
    ] + [d for d in dens if INDEX not in d.free_symbols]
    return as_candidate(q, c), dens


def as_candidate(q: Quantity, c: Any) -> Any:
    """Bring a parsed formula (pairs still written with the index i) to the form of ``q``'s value."""
    extra = _free(c) - set(q.domain.order) - {INDEX}
    if extra:
        names = ", ".join(sorted(str(s) for s in extra))
        allowed = ", ".join(str(s) for s in q.domain.order) or "no symbols"
        raise CheckError(f"symbols {names} are not known to {q.name} (it accepts: {allowed})")
    if q.relation == Relation.SAME_PAIR:
        scalar_pair = not isinstance(q.value[0], sp.MatrixBase | tuple | list)
        if scalar_pair and isinstance(c, tuple) and len(c) == 2 and not has_index(c):
            return c  # an unordered pair of numbers written as (a, b)
        if not has_index(c):
            raise CheckError(f"{q.name} is a pair: write it with (-1)^i (i = 1, 2)")
        c1, c2 = expand_pair(c)
        return _as_value(c1, q.value[0]), _as_value(c2, q.value[1])
    if has_index(c):
        raise CheckError(f"{q.name} is not a pair, but the formula uses the index i")
    return _as_value(c, q.value)


def _free(v: Any) -> set[sp.Symbol]:
    if isinstance(v, tuple | list):
        return set().union(*[_free(e) for e in v]) if v else set()
    return set(sp.sympify(v).free_symbols)


def check(name: str, tex: str, *, budget: float = 30.0) -> Verdict:
    """Verdict of the formula ``tex`` against the derived quantity ``name``."""
    if name not in QUANTITIES:
        close = [k for k in QUANTITIES if name.split(".")[0] in k][:8]
        raise CheckError(f"unknown quantity {name!r}" + (f"; did you mean one of {close}?" if close else ""))
    q = QUANTITIES[name]
    cand, dens = parsed_candidate(q, tex)
    try:
        return decide(
            q.relation,
            q.value,
            cand,
            q.domain,
            convention=q.convention,
            budget=budget,
            labelled=q.labelled,
            denominators=dens,
        )
    except Undefined as exc:
        raise CheckError(f"the formula is undefined on {q.name}'s domain: {exc}") from None
