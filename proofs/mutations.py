"""Small edits of a formula: a sign, an exponent, a coefficient, a swapped symbol.

Used twice: the mutation test shows the checker stops saying *holds* when a formula that holds is
changed, and the errata report searches single edits of a printed formula that fails for one that
holds (the smallest correction of a typo, verified by the engine like any other formula).

>>> import sympy as sp
>>> a, b = sp.symbols("a b")
>>> sorted(d for d, _ in mutants(a + 2 * b))[:3]
['coefficient 2 -> 1', 'coefficient 2 -> 3', 'sign of the term 2*b']
"""

from __future__ import annotations

from collections.abc import Iterator
from typing import Any

import sympy as sp


def _scalar_mutants(e: sp.Expr) -> Iterator[tuple[str, sp.Expr]]:
    seen: set[sp.Expr] = set()

    def emit(desc: str, new: sp.Expr) -> Iterator[tuple[str, sp.Expr]]:
        if new != e and new not in seen:
            seen.add(new)
            yield desc, new

    for node in sp.preorder_traversal(e):
        if isinstance(node, sp.Add):
            for t in node.args:
                yield from emit(f"sign of the term {t}", e.xreplace({node: node - 2 * t}))
        if isinstance(node, sp.Pow) and node.exp.is_Integer:
            k = int(node.exp)
            for k2 in {k + 1, k - 1, -k} - {0, k}:
                yield from emit(f"exponent {k} -> {k2} in {node}", e.xreplace({node: node.base**k2}))
        if isinstance(node, sp.Pow) and node.exp == sp.Rational(1, 2):
            yield from emit(f"square root dropped over {node.base}", e.xreplace({node: node.base}))
    for num in sorted({a for a in e.atoms(sp.Rational) if a not in (0, 1, -1)}, key=str):
        for new in (num + 1, num - 1, -num):
            if new != 0:
                yield from emit(f"coefficient {num} -> {new}", e.xreplace({num: new}))
    syms = sorted(e.free_symbols, key=lambda s: s.name)
    for i, s1 in enumerate(syms):
        for s2 in syms[i + 1 :]:
            yield from emit(f"symbols {s1} and {s2} swapped", e.xreplace({s1: s2, s2: s1}))


def mutants(v: Any) -> Iterator[tuple[str, Any]]:
    """Single-edit variants of a scalar, a tuple or a Matrix (one component edited at a time)."""
    if isinstance(v, tuple):
        for i, c in enumerate(v):
            for d, new in mutants(c):
                yield f"component {i}: {d}", (*v[:i], new, *v[i + 1 :])
        return
    if isinstance(v, sp.MatrixBase):
        for idx in range(len(v)):
            for d, new in _scalar_mutants(sp.sympify(v[idx])):
                M = v.copy()
                M[idx] = new
                yield f"entry {idx}: {d}", M
        return
    yield from _scalar_mutants(sp.sympify(v))
