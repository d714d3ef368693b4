"""Registered claims and quantities.

A *quantity* is a derived object with a name (``theorem1.hyperbolic.l``), the domain it lives on, and
the relation by which a candidate formula is compared with it (``equal`` for scalars,
``proportional`` for homogeneous points and conics, ``same_pair`` for point pairs).

A *claim* is a registered statement of the paper: where it is, what it says, the derived object, the
object it is compared with (a second derivation, or the paper's printed formula), and the relation.
Running a claim produces a :class:`~proofs.kernel.engine.Verdict`.
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import sympy as sp

from .engine import Domain, Relation, Verdict, decide


@dataclass(frozen=True)
class Quantity:
    name: str
    where: str
    description: str
    relation: str
    domain: Domain
    build: Callable[[], Any]
    convention: str | None = None
    #: for a pair: the paper's index is a label fixed by an earlier definition (theta_i, then R_i, Q_i, ...),
    #: so a candidate must match as labelled; otherwise the index only enumerates the two members
    labelled: bool = False

    @functools.cached_property
    def value(self) -> Any:
        from . import cache

        if cache.SHARED is not None:  # a worker of the verification: derived once per run, not per worker
            v = cache.load(self.name, cache.SHARED)
            if v is None:
                v = self.build()
                cache.share(self.name, v)
            return v
        if not cache.ENABLED:
            return self.build()
        v = cache.load(self.name)
        if v is None:
            v = self.build()
            cache.store(self.name, v)
        return v

    def symbols(self) -> list[sp.Symbol]:
        syms: set[sp.Symbol] = set()
        stack = [self.value]
        while stack:
            v = stack.pop()
            if isinstance(v, list | tuple):
                stack.extend(v)
            else:
                syms |= sp.sympify(v).free_symbols
        return sorted(syms, key=lambda s: s.name)


@dataclass
class Claim:
    id: str
    where: str
    statement: str
    relation: str
    domain: Domain
    derived: Callable[[], Any]
    candidate: Callable[[], Any]
    convention: str | None = None
    quantity: str | None = None
    printed: str | None = None
    budget: float = 30.0
    tags: tuple[str, ...] = field(default_factory=tuple)
    #: a pair claim whose two sides carry the same labels (see :attr:`Quantity.labelled`)
    labelled: bool = False
    _verdict: Verdict | None = field(default=None, init=False, repr=False, compare=False)

    def verdict(self) -> Verdict:
        """The claim's verdict, decided once per process (the catalog, the report and the code generator
        all read this one)."""
        if self._verdict is None:
            self._verdict = self.run()
        return self._verdict

    def run(self) -> Verdict:
        """Decide the claim afresh (uncached)."""
        return decide(
            self.relation,
            self.derived(),
            self.candidate(),
            self.domain,
            convention=self.convention,
            budget=self.budget,
            labelled=self.labelled,
        )


QUANTITIES: dict[str, Quantity] = {}
CLAIMS: dict[str, Claim] = {}


def quantity(
    name: str,
    where: str,
    description: str,
    relation: str,
    domain: Domain,
    convention: str | None = None,
    *,
    labelled: bool = False,
) -> Callable[[Callable[[], Any]], Callable[[], Any]]:
    """Register a derived quantity (decorator over a zero-argument builder, result cached)."""
    if labelled and relation != Relation.SAME_PAIR:
        raise ValueError(f"quantity {name}: only a pair can be labelled")

    def deco(fn: Callable[[], Any]) -> Callable[[], Any]:
        if name in QUANTITIES:
            raise ValueError(f"quantity {name} registered twice")
        q = Quantity(name, where, description, relation, domain, fn, convention, labelled)
        QUANTITIES[name] = q
        return functools.wraps(fn)(lambda: q.value)  # keeps the builder's name (cited by codegen)

    return deco


def claim(
    id: str,
    *,
    where: str,
    statement: str,
    relation: Relation,
    on: Domain,
    derived: Callable[[], Any] | None = None,
    candidate: Callable[[], Any] | None = None,
    **kw: Any,
) -> Any:
    """Register a claim: ``derived`` and ``candidate`` (zero-argument builders) stand in ``relation`` on
    the domain ``on``.

    Used as a call with both builders, or as a decorator over one function that returns both sides, so
    that the claim reads as the equation it checks:

    >>> from proofs.kernel.domains import PLANE_POINT
    >>> from proofs.kernel.symbols import x, y
    >>> @claim("example.binomial", where="nowhere", statement="(x + y)^2 expands", relation=Relation.EQUAL,
    ...        on=PLANE_POINT)
    ... def _binomial():
    ...     return (x + y) ** 2, x**2 + 2 * x * y + y**2
    >>> print(CLAIMS.pop("example.binomial").verdict().verdict)
    holds
    """
    if id in CLAIMS:
        raise ValueError(f"claim {id} registered twice")
    if (derived is None) != (candidate is None):
        raise ValueError(f"claim {id}: give both sides, or decorate a function that returns both")

    def register(lhs: Callable[[], Any], rhs: Callable[[], Any]) -> Claim:
        c = Claim(id, where, statement, relation, on, lhs, rhs, **kw)
        CLAIMS[id] = c
        return c

    if derived is not None and candidate is not None:
        return register(derived, candidate)

    def deco(both: Callable[[], tuple[Any, Any]]) -> Callable[[], tuple[Any, Any]]:
        sides = functools.cache(both)
        register(lambda: sides()[0], lambda: sides()[1])
        return both

    return deco


def q(name: str) -> Any:
    """The value of a registered quantity."""
    return QUANTITIES[name].value


def load_all() -> None:
    """Import every derivation module so that its claims and quantities are registered."""
    from .. import paper  # noqa: F401  (paper/__init__.py imports every section)
