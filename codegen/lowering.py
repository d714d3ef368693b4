"""From a verified spec to what the emitters print: code names, Piecewise outputs, validity conditions.

Nothing here changes the mathematics (the expressions are already in the code's symbols): the branches of an
output become one ``Piecewise``, and each validity mask becomes one sympy Boolean (the point conditions
and each branch's ``nonzero``/``positive`` conditions). The finiteness of inputs and results is added by
the emitters around these expressions.
"""

from __future__ import annotations

from dataclasses import dataclass

import sympy as sp
from sympy.logic.boolalg import ITE, Boolean

from .spec import Branch, FunctionSpec, Output
from .verify import Evidence


@dataclass(frozen=True)
class Lowered:
    """A function ready to print (every expression in code names)."""

    spec: FunctionSpec
    evidence: Evidence
    locals: tuple[tuple[sp.Symbol, sp.Expr], ...]
    targets: tuple[tuple[str, sp.Basic], ...]
    checks: tuple[tuple[sp.Basic, str], ...]
    components: dict[str, tuple[str, ...]]
    conditions: dict[str, str]
    unused_params: tuple[str, ...]

    @property
    def name(self) -> str:
        return self.spec.name


def component_names(out: Output) -> tuple[str, ...]:
    """Names of the computed components of an output (``q_0, q_1``; ``l_value`` for a scalar)."""
    if out.size is None:
        return (f"{out.name}_value",)
    return tuple(f"{out.name}_{i}" for i in range(out.size))


def _validity(br: Branch) -> sp.Basic:
    return sp.And(*[sp.Ne(e, 0) for e in br.nonzero], *[e > 0 for e in br.positive])


def _piecewise(pieces: list[tuple[sp.Basic, sp.Basic]]) -> sp.Basic:
    """``Piecewise`` of expressions; nested ``ITE`` of truth values (which ``And`` accepts)."""
    if len(pieces) == 1:
        return pieces[0][0]
    if isinstance(pieces[0][0], Boolean):
        out = pieces[-1][0]
        for e, c in reversed(pieces[:-1]):
            out = ITE(c, e, out)
        return out
    return sp.Piecewise(*pieces)


def lower(spec: FunctionSpec, evidence: Evidence) -> Lowered:
    """Assemble the Piecewise outputs and the mask conditions, drop unused intermediates."""
    targets: list[tuple[str, sp.Basic]] = []
    components: dict[str, tuple[str, ...]] = {}
    for out in spec.outputs:
        names = component_names(out)
        components[out.name] = names
        for i, name in enumerate(names):
            targets.append((name, sp.sympify(_piecewise([(b.exprs[i], b.when) for b in out.branches]))))
    conditions: dict[str, str] = {}
    for mask in spec.masks:
        parts = [sp.Ne(e, 0) for e, _ in spec.point_nonzero]
        for out in spec.outputs_of(mask):
            parts.append(_piecewise([(_validity(b), b.when) for b in out.branches]))
        conditions[mask] = f"cond_{mask}"
        targets.append((conditions[mask], sp.sympify(sp.And(*parts))))

    # keep the intermediates some target (or a kept later intermediate) uses
    needed: set[sp.Symbol] = set().union(*[sp.sympify(e).free_symbols for _, e in targets])
    kept: list[tuple[sp.Symbol, sp.Expr]] = []
    for loc in reversed(spec.locals):
        if loc.symbol in needed:
            e = sp.sympify(loc.expr)
            kept.append((loc.symbol, e))
            needed |= e.free_symbols
    unused = tuple(p.name for p in spec.params if p.code not in needed)
    return Lowered(
        spec=spec,
        evidence=evidence,
        locals=tuple(reversed(kept)),
        targets=tuple(targets),
        checks=tuple((sp.sympify(c.condition), c.message) for c in spec.checks),
        components=components,
        conditions=conditions,
        unused_params=unused,
    )


def branch_notes(lw: Lowered) -> list[str]:
    """The numerical rationale of every branch that has one (for the doc comments)."""
    outs = lw.spec.outputs
    return [f"{o.name} branch {i + 1}: {b.note}" for o in outs for i, b in enumerate(o.branches) if b.note]
