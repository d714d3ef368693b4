"""Small edits of a formula: a sign, an exponent, a coefficient, a swapped symbol.

Used twice: the mutation test shows the checker stops saying *holds* when a formula that holds is
changed, and the errata report searches single edits of a printed formula that fails for one that
holds (the smallest correction of a typo, verified by the engine like any other formula). In a tuple
an edit is tried in one component and, when the same subexpression occurs in several components (a
repeated typo), in all of them at once.

>>> import sympy as sp
>>> a, b = sp.symbols("a b")
>>> sorted(d for d, _ in mutants(a + 2 * b))[:4]
['coefficient 2 -> 1', 'coefficient 2 -> 3', 'sign of a + 2*b', 'sign of the term 2*b']
"""

from __future__ import annotations

from collections.abc import Iterator
from typing import Any

import sympy as sp

Edit = tuple[str, dict[sp.Expr, sp.Expr]]


def edits(e: sp.Expr) -> Iterator[Edit]:
    """The single edits of ``e``, each as a description and an ``xreplace`` mapping."""
    if e != 0:
        yield f"sign of {e}", {e: -e}
    for node in sp.preorder_traversal(e):
        if isinstance(node, sp.Add):
            for t in node.args:
                yield f"sign of the term {t}", {node: node - 2 * t}
        if isinstance(node, sp.Pow) and node.exp.is_Integer:
            k = int(node.exp)
            for k2 in sorted({k + 1, k - 1, -k} - {0, k}):
                yield f"exponent {k} -> {k2} in {node}", {node: node.base**k2}
        if isinstance(node, sp.Pow) and node.base.is_Symbol:
            for other in sorted(e.free_symbols - {node.base}, key=lambda s_: s_.name):
                yield f"{node} -> {other**node.exp}", {node: other**node.exp}
        if isinstance(node, sp.Pow) and node.exp == sp.Rational(1, 2):
            yield f"square root dropped over {node.base}", {node: node.base}
    for num in sorted({a for a in e.atoms(sp.Rational) if a not in (0, 1, -1)}, key=str):
        for new in (num + 1, num - 1, -num):
            if new != 0:
                yield f"coefficient {num} -> {new}", {num: new}
    syms = sorted(e.free_symbols, key=lambda s: s.name)
    for i, s1 in enumerate(syms):
        for s2 in syms[i + 1 :]:
            yield f"symbols {s1} and {s2} swapped", {s1: s2, s2: s1}


def _scalar_mutants(e: sp.Expr) -> Iterator[tuple[str, sp.Expr]]:
    seen: set[sp.Expr] = set()
    for desc, rep in edits(e):
        new = e.xreplace(rep)
        if new != e and new not in seen:
            seen.add(new)
            yield desc, new


def mutants(v: Any) -> Iterator[tuple[str, Any]]:
    """Single-edit variants of a scalar, a tuple or a Matrix."""
    if isinstance(v, tuple):
        seen: set[tuple[Any, ...]] = set()
        for i, c in enumerate(v):
            for desc, rep in edits(sp.sympify(c)):
                everywhere = tuple(sp.sympify(x).xreplace(rep) for x in v)
                changed = [k for k in range(len(v)) if everywhere[k] != v[k]]
                if len(changed) > 1 and everywhere not in seen:
                    seen.add(everywhere)
                    yield f"in components {changed}: {desc}", everywhere
                one = (*v[:i], sp.sympify(c).xreplace(rep), *v[i + 1 :])
                if one[i] != c and one not in seen:
                    seen.add(one)
                    yield f"component {i}: {desc}", one
        return
    if isinstance(v, sp.MatrixBase):
        for idx in range(len(v)):
            for d, new in _scalar_mutants(sp.sympify(v[idx])):
                M = sp.Matrix(v)  # a mutable copy (parsed matrices are immutable)
                M[idx] = new
                yield f"entry {idx}: {d}", M
        return
    yield from _scalar_mutants(sp.sympify(v))
