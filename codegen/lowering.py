"""From a verified spec to what the emitters print: code names, Piecewise outputs, validity conditions.

Nothing here changes the mathematics (the expressions are already in the code's symbols): the branches of an
output become one ``Piecewise``, and each validity mask becomes one sympy Boolean (the point conditions
and each branch's ``nonzero``/``positive`` conditions). The finiteness of inputs and results is added by
the emitters around these expressions. The function's documentation is gathered here once
(:func:`codegen.docs.document`), for both emitters to print.
"""

from __future__ import annotations

from dataclasses import dataclass

import sympy as sp
from sympy.logic.boolalg import ITE

from .devices import NonZero, Positive
from .docs import FunctionDoc, document
from .printing import Indicator
from .spec import Branch, FunctionSpec, Local, Output
from .verify import Evidence


@dataclass(frozen=True)
class LoweredFast:
    """The batch fast form ready to print: its intermediate values, the output components (same names as
    the careful form's) and ``ok``, the condition (besides finiteness) for a point to take it."""

    locals: tuple[tuple[sp.Symbol, sp.Expr], ...]
    targets: tuple[tuple[str, sp.Basic], ...]
    param_guard: sp.Basic
    ok: str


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
    #: the function's documentation (printed as the C comment and the numpy docstring)
    doc: FunctionDoc
    fast: LoweredFast | None = None

    @property
    def name(self) -> str:
        return self.spec.name


def component_names(out: Output) -> tuple[str, ...]:
    """Names of the computed components of an output (``q_0, q_1``; ``l_value`` for a scalar)."""
    if out.size is None:
        return (f"{out.name}_value",)
    return tuple(f"{out.name}_{i}" for i in range(out.size))


def _validity(br: Branch, wide: bool = False) -> sp.Basic:
    """The validity of a branch; ``wide``: tested on the extended-exponent values (devices NonZero,
    Positive), as the function computes them."""
    if wide:
        return sp.And(*[NonZero(e) for e in br.nonzero], *[Positive(e) for e in br.positive])
    return sp.And(*[sp.Ne(e, 0) for e in br.nonzero], *[e > 0 for e in br.positive])


def _piecewise(pieces: list[tuple[sp.Basic, sp.Basic]], truth: bool = False) -> sp.Basic:
    """``Piecewise`` of values; with ``truth``, nested ``ITE`` of truth values (which ``And`` accepts).

    Said by the caller, not guessed from the pieces: a lone Symbol is a sympy ``Boolean`` too.
    """
    if len(pieces) == 1:
        return pieces[0][0]
    if truth:
        out = pieces[-1][0]
        for e, c in reversed(pieces[:-1]):
            out = ITE(c, e, out)
        return out
    return sp.Piecewise(*pieces)


def _template(exprs: list[sp.Basic]) -> tuple[sp.Basic, dict[tuple[sp.Basic, ...], sp.Dummy]] | None:
    """The expressions as one tree with holes: where they differ only in symbols at the same places (the same
    operations on different operands), the tree of the first with a fresh symbol at each such place, and,
    per hole, the symbols each expression has there; None where they differ otherwise."""
    holes: dict[tuple[sp.Basic, ...], sp.Dummy] = {}

    def walk(es: list[sp.Basic]) -> sp.Basic | None:
        first = es[0]
        if all(e == first for e in es[1:]):
            return first
        if all(isinstance(e, sp.Symbol) for e in es):
            return holes.setdefault(tuple(es), sp.Dummy(f"hole{len(holes)}", real=True))
        if any(e.func != first.func or len(e.args) != len(first.args) or e.is_Atom for e in es):
            return None
        args = []
        for parts in zip(*[e.args for e in es], strict=True):
            a = walk(list(parts))
            if a is None:
                return None
            args.append(a)
        return first.func(*args, evaluate=False)

    tree = walk(exprs)
    return None if tree is None else (tree, holes)


def _selected_leaves(pieces: list[tuple[sp.Basic, sp.Basic]]) -> sp.Basic | None:
    """``Piecewise((g(a1, b1), c), (g(a2, b2), True))`` as ``g(Piecewise((a1, c), (a2, True)), Piecewise((b1,
    c), (b2, True)))`` where the pieces are one expression ``g`` of different symbols: the selects come
    first, on the operands, and the operations are done once (computing every piece and selecting the
    result does each of them once per piece). The value in each piece is that piece's expression, operation
    for operation; the branches are proved as written. None where the pieces are not of that form."""
    found = _template([e for e, _ in pieces])
    if found is None or not found[1]:
        return None
    tree, holes = found
    return tree.xreplace({h: _piecewise([(v, c) for v, (_, c) in zip(vals, pieces, strict=True)])
                          for vals, h in holes.items()})


def _factored(pieces: list[tuple[sp.Basic, sp.Basic]]) -> sp.Basic:
    """``Piecewise((f a, c), (f b, True))`` as ``f Piecewise((a, c), (b, True))`` for factors ``f`` common to
    every piece: the same operations on the same operands (a select, then one product), fewer of them.
    Where what is left to select is more than one symbol per piece, and the pieces are one expression of
    different symbols, the symbols are selected instead (:func:`_selected_leaves`)."""
    plain = _factored_products(pieces)
    rest = [a for a in sp.preorder_traversal(plain) if isinstance(a, sp.Piecewise)]
    if rest and any(not isinstance(e, sp.Symbol) for pw in rest for e, _ in pw.args):
        leaves = _selected_leaves(pieces)
        if leaves is not None:
            return leaves
    return plain


def _factored_products(pieces: list[tuple[sp.Basic, sp.Basic]]) -> sp.Basic:
    """The common factors of every piece taken out of the select (see :func:`_factored`)."""
    factors = [sp.Mul.make_args(e) for e, _ in pieces]
    # numbers (a sign) stay with the select: negating the selected factor once serves every component
    common = [f for f in factors[0] if not f.is_number and all(f in fs for fs in factors[1:])]
    if len(pieces) < 2 or not common:
        return _piecewise(pieces)
    rest = []
    for (_, c), fs in zip(pieces, factors, strict=True):
        left = list(fs)
        for f in common:
            left.remove(f)
        rest.append((sp.Mul(*left), c))
    coeffs = {e.as_coeff_Mul()[0] for e, _ in rest}
    if len(coeffs) == 1 and (coeff := coeffs.pop()) != 1:
        # the same number in every piece (a sign): applied once to the selected factor, which every
        # component shares (UnevaluatedExpr keeps it with the select through cse)
        rest = [(e.as_coeff_Mul()[1], c) for e, c in rest]
        return sp.Mul(*common, sp.UnevaluatedExpr(coeff * _piecewise(rest)))
    return sp.Mul(*common, _piecewise(rest))


def _weight(cond: sp.Basic) -> sp.Basic:
    """1.0 where ``cond`` holds, else 0.0: a product of :class:`codegen.printing.Indicator` s, one per
    conjunct (the logic simplified first: ``(z > 0) & ((z > 0) | up)`` is ``z > 0``). gcc vectorises a
    conversion of a comparison, or of a named truth value, not of a conjunction of comparisons."""
    cond = sp.simplify_logic(cond) if isinstance(cond, (sp.And, sp.Or)) else cond
    parts = sorted(sp.And.make_args(cond), key=sp.default_sort_key)  # not hash order: reproducible
    return sp.Mul(*[Indicator(c) for c in parts])


def _blended(e: sp.Basic) -> sp.Basic:
    """Every select of values in ``e`` as arithmetic: ``Piecewise((a, c), (b, True))`` as
    ``a w + b (1 - w)`` with ``w`` 1.0 where ``c`` holds, else 0.0 (:func:`_weight`). Exact where ``a`` and
    ``b`` are finite (one product is a zero, the other the selected value; a selected -0 may come out +0),
    as the guard of a fast form with :attr:`codegen.spec.FastPath.blend` ensures; C and numpy compute the
    same operations."""

    def blend(pw: sp.Piecewise) -> sp.Basic:
        *init, (last, _) = pw.args
        out = last
        for val, cond in reversed(init):
            w = _weight(cond)
            out = val * w + out * (1 - w)
        return out

    return e.replace(lambda a: isinstance(a, sp.Piecewise), blend)


def _outputs(
    outputs: tuple[Output, ...], factor: bool = False, blend: bool = False
) -> tuple[list[tuple[str, sp.Basic]], dict[str, tuple[str, ...]]]:
    targets: list[tuple[str, sp.Basic]] = []
    components: dict[str, tuple[str, ...]] = {}
    for out in outputs:
        names = component_names(out)
        components[out.name] = names
        for i, name in enumerate(names):
            pieces = [(b.exprs[i], b.when) for b in out.branches]
            value = sp.sympify(_factored(pieces) if factor else _piecewise(pieces))
            targets.append((name, _blended(value) if blend else value))
    return targets, components


def _needed(
    locals_: tuple[Local, ...], targets: list[tuple[str, sp.Basic]]
) -> list[tuple[sp.Symbol, sp.Expr]]:
    """The intermediates some target (or a kept later intermediate) uses, in order."""
    needed: set[sp.Symbol] = set().union(*[sp.sympify(e).free_symbols for _, e in targets])
    kept: list[tuple[sp.Symbol, sp.Expr]] = []
    for loc in reversed(locals_):
        if loc.symbol in needed:
            e = sp.sympify(loc.expr)
            kept.append((loc.symbol, e))
            needed |= e.free_symbols
    return list(reversed(kept))


def _lower_fast(spec: FunctionSpec) -> LoweredFast | None:
    fast = spec.fast
    if fast is None:
        return None
    targets, _ = _outputs(fast.outputs, factor=True, blend=fast.blend)
    # a condition that is a truth value among the locals reads it (a named comparison: see _weight)
    relation = sp.core.relational.Relational
    named = {loc.expr: loc.symbol for loc in fast.locals if isinstance(loc.expr, relation)}
    targets = [(n, e.xreplace(named)) for n, e in targets]
    parts = [fast.guard]
    parts += [_piecewise([(_validity(b), b.when) for b in o.branches], truth=True) for o in fast.outputs]
    ok = sp.sympify(sp.And(*parts))
    assert spec.point is not None
    reads = ok.free_symbols.union(*[e.free_symbols for _, e in _needed(fast.locals, [("fast_ok", ok)])])
    if not reads & set(spec.point.code):  # the emitters use the flags as the per-point mask array itself
        raise ValueError(f"{spec.name}: the fast form's flag must depend on the point (one flag per point)")
    targets.append(("fast_ok", ok))
    return LoweredFast(tuple(_needed(fast.locals, targets)), tuple(targets), sp.sympify(fast.param_guard),
                       "fast_ok")


def lower(spec: FunctionSpec, evidence: Evidence) -> Lowered:
    """Assemble the Piecewise outputs and the mask conditions, drop unused intermediates, document."""
    targets, components = _outputs(spec.outputs)
    conditions: dict[str, str] = {}
    for mask in spec.masks:
        parts = [sp.Ne(e, 0) for e, _ in spec.point_nonzero]
        for out in spec.outputs_of(mask):
            parts.append(_piecewise([(_validity(b, spec.wide), b.when) for b in out.branches], truth=True))
        conditions[mask] = f"cond_{mask}"
        targets.append((conditions[mask], sp.sympify(sp.And(*parts))))

    kept = _needed(spec.locals, targets)
    needed = set().union(*[sp.sympify(e).free_symbols for _, e in [*targets, *kept]])
    unused = tuple(p.name for p in spec.params if p.code not in needed)
    return Lowered(
        spec=spec,
        evidence=evidence,
        locals=tuple(kept),
        targets=tuple(targets),
        checks=tuple((sp.sympify(c.condition), c.message) for c in spec.checks),
        components=components,
        conditions=conditions,
        unused_params=unused,
        doc=document(spec, evidence),
        fast=_lower_fast(spec),
    )
