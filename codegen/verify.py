"""Discharge a spec's obligations before anything is emitted; refuse otherwise.

For a :class:`~codegen.spec.FunctionSpec` the generator requires

1. every claim it names to run to ``holds`` (``proofs.kernel.registry.CLAIMS[id].run()``);
2. every branch of every output to be proved equal to its certified symbolic source with
   ``proofs.kernel.engine.decide("equal", source, emitted, domain)`` (``holds``), where ``emitted`` is the
   branch's expression with the intermediate values substituted (:func:`proof_form`);
3. every extra :class:`~codegen.spec.Fact` to hold;
4. the spec to be well formed (symbols, sizes, a final catch-all branch, at least one proof per branch
   that covers it: a proof with pinned symbols, e.g. at ``l = 1``, covers only a branch whose condition
   fixes them, ``Eq(l, 1) & ...``).

Any failure raises :class:`RefusedError` naming the function, the obligation and the engine's certificate
(an exact counterexample when the formula is wrong).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import sympy as sp
from sympy.codegen.cfunctions import hypot

from proofs.kernel.engine import Verdict, decide
from proofs.kernel.registry import CLAIMS, load_all

from .devices import strip_devices
from .printing import power_of_two
from .spec import Branch, FunctionSpec, Local, Output, Proof, cited, code_symbol


class RefusedError(Exception):
    """The generator refuses to emit a function: an obligation does not hold (or the spec is malformed)."""


#: the decision procedure every proof obligation goes through (named in the generated doc comments)
DECIDED_BY = cited(decide)


@dataclass
class Evidence:
    """What was established for one function (quoted in the generated doc comments): the claims (id,
    where), the proofs and the procedure that decided them."""

    claims: list[tuple[str, str]] = field(default_factory=list)
    proofs: list[str] = field(default_factory=list)
    decided_by: str = DECIDED_BY


_CLAIM_VERDICTS: dict[str, Verdict] = {}


def run_claim(cid: str) -> Verdict:
    """Run a registered claim (once per process: the verdict of an unchanged derivation is cached)."""
    load_all()
    if cid not in CLAIMS:
        raise RefusedError(f"unknown claim {cid!r}")
    if cid not in _CLAIM_VERDICTS:
        _CLAIM_VERDICTS[cid] = CLAIMS[cid].run()
    return _CLAIM_VERDICTS[cid]


def _strip(e: sp.Expr) -> sp.Expr:
    """Printing devices -> plain algebra: hypot(a, b) = sqrt(a^2 + b^2), UnevaluatedExpr(e) = e,
    :class:`~codegen.devices.ScaledProduct` = its algebraic value."""
    e = strip_devices(e)
    e = e.replace(lambda a: isinstance(a, sp.UnevaluatedExpr), lambda a: a.args[0])
    return e.replace(lambda a: isinstance(a, hypot), lambda a: sp.sqrt(a.args[0] ** 2 + a.args[1] ** 2))


def proof_form(
    spec: FunctionSpec,
    expr: sp.Expr,
    locals_: Sequence[Local] | None = None,
    pins: dict[sp.Symbol, sp.Expr] | None = None,
) -> sp.Expr:
    """``expr`` in the :mod:`proofs` symbols: intermediate values substituted, arbitrary scales kept.

    ``locals_``: the intermediate values (default: the spec's own); ``pins``: locals replaced by the given
    value instead of their definition (e.g. ``|z| -> z`` in a branch used where ``z > 0``).
    """
    pins = pins or {}
    out = _strip(sp.sympify(expr))
    for loc in reversed(spec.locals if locals_ is None else tuple(locals_)):
        if loc.symbol in pins:
            out = out.xreplace({loc.symbol: pins[loc.symbol]})
        elif not loc.arbitrary_positive:
            out = out.xreplace({loc.symbol: _strip(loc.expr)})
    return _strip(out).xreplace(spec.to_proofs())


def _readable(e: sp.Basic) -> str:
    """``sstr`` with large powers of two as ``2.0**e`` (not a 150-digit fraction)."""
    e = sp.sympify(e)
    reps = {r: sp.Symbol(lit) for r in e.atoms(sp.Rational) if (lit := power_of_two(r, "py"))}
    return sp.sstr(e.xreplace(reps))


def _branch_label(out: Output, i: int, br: Branch) -> str:
    cond = "otherwise" if br.when == sp.true else f"where {_readable(br.when)}"
    return f"{out.name}, branch {i + 1} ({cond})"


def _facts(out: Output, i: int) -> set[sp.Basic]:
    """What is known where branch ``i`` is used: its conjuncts, and the negation of each earlier branch
    whose condition is a single relation."""
    br = out.branches[i]
    facts = set(sp.And.make_args(br.when))
    for prev in out.branches[:i]:
        if isinstance(prev.when, sp.core.relational.Relational):
            facts.add(sp.Not(prev.when))
    return facts


def _pin_justified(loc: Local, value: sp.Expr, facts: set[sp.Basic]) -> bool:
    """``loc = |t|`` may be pinned to ``t`` where ``t > 0`` (or ``>= 0``) and to ``-t`` where ``t <= 0``."""
    if not isinstance(loc.expr, sp.Abs):
        return False
    t = loc.expr.args[0]
    if value == t:
        return sp.Gt(t, 0) in facts or sp.Ge(t, 0) in facts
    if value == -t:
        return sp.Lt(t, 0) in facts or sp.Le(t, 0) in facts
    return False


def _split_pins(pr: Proof, locals_: Sequence[Local]) -> tuple[dict[sp.Symbol, sp.Expr], dict]:
    """``pr.at`` as (pins of intermediate values, substitutions of proof symbols)."""
    local_syms = {loc.symbol for loc in locals_}
    pins = {k: v for k, v in pr.at if k in local_syms}
    return pins, {k: v for k, v in pr.at if k not in local_syms}


def _covers(spec: FunctionSpec, out: Output, i: int, pr: Proof, locals_: Sequence[Local]) -> bool:
    """Whether ``pr`` proves branch ``i`` of ``out`` wherever it is used: every pinned parameter is fixed by
    the branch's condition (``Eq``), every pinned intermediate value is justified by a sign it states."""
    facts = _facts(out, i)
    fixed = {c for c in facts if isinstance(c, sp.Eq)}
    back = {v: k for k, v in spec.to_proofs().items()}
    by_symbol = {loc.symbol: loc for loc in locals_}
    for sym, val in pr.at:
        if sym in by_symbol:
            if not _pin_justified(by_symbol[sym], val, facts):
                return False
        elif sp.Eq(back.get(sym, sym), val) not in fixed:
            return False
    return True


def check_structure(spec: FunctionSpec) -> None:
    """Raise :class:`RefusedError` unless the spec is well formed."""
    where = f"{spec.name}:"
    params = {p.code for p in spec.params}
    point = set(spec.point.code) if spec.point else set()
    known = params | point
    names = [p.name for p in spec.params] + (list(spec.point.names) if spec.point else [])
    if spec.reduction is not None:
        red = spec.reduction
        if spec.point is None or spec.fast is not None or spec.point_nonzero:
            raise RefusedError(f"{where} a reduction needs a point input, no fast form, no point condition")
        sizes = {len(red.means), len(red.centred), len(red.deviations)}
        if not set(red.centred) <= set(spec.point.names) or len(sizes) != 1:
            raise RefusedError(f"{where} the centred components must be point components, one mean each")
        per_point = (point - {code_symbol(n) for n in red.centred}) | set(red.deviations)
        for sym, term in red.sums:
            if not term.free_symbols <= per_point:
                raise RefusedError(f"{where} the term of {sym} uses {term.free_symbols - per_point}")
        for cond, _ in red.point_checks:
            if not sp.sympify(cond).free_symbols <= point:
                raise RefusedError(f"{where} a point check must use the point components only: {cond}")
        known = params | set(red.means) | {sym for sym, _ in red.sums} | {red.count}
        names += [s_.name for s_ in (*red.means, *red.deviations, red.count)]
        names += [s_.name for s_, _ in red.sums]
    known = _check_locals(spec.locals, known, f"{where} local")
    names += [loc.symbol.name for loc in spec.locals]
    names += [o.name for o in spec.outputs] + list(spec.masks)
    if len(set(names)) != len(names):
        raise RefusedError(f"{where} names are not unique: {names}")
    for chk in spec.checks:
        if not chk.condition.free_symbols <= params:
            raise RefusedError(f"{where} check {chk.message!r} uses non-parameter symbols")
    if spec.point is None and (spec.point_nonzero or any(o.size for o in spec.outputs)):
        raise RefusedError(f"{where} a function without a point input has scalar outputs only")
    for expr, _ in spec.point_nonzero:
        if not expr.free_symbols <= known:
            raise RefusedError(f"{where} point condition {expr} uses undefined symbols")
    if not spec.claims:
        raise RefusedError(f"{where} names no claim")
    _check_outputs(spec, spec.outputs, spec.locals, known, where)
    if spec.fast is not None:
        fast = spec.fast
        if spec.point is None:
            raise RefusedError(f"{where} a fast path needs a point input")
        if any(loc.arbitrary_positive for loc in fast.locals):
            raise RefusedError(f"{where} the fast path has no arbitrary scale")
        fknown = _check_locals(fast.locals, params | point, f"{where} fast local")
        shape = [(o.name, o.width, o.mask) for o in spec.outputs]
        if [(o.name, o.width, o.mask) for o in fast.outputs] != shape:
            raise RefusedError(f"{where} the fast path's outputs must mirror {shape}")
        if not fast.param_guard.free_symbols <= params:
            raise RefusedError(f"{where} the fast path's parameter guard uses non-parameter symbols")
        if not fast.guard.free_symbols <= fknown:
            raise RefusedError(f"{where} the fast path's guard uses undefined symbols")
        _check_outputs(spec, fast.outputs, fast.locals, fknown, f"{where} fast path:")


def _check_locals(locals_: Sequence[Local], known: set[sp.Symbol], label: str) -> set[sp.Symbol]:
    """The symbols known after ``locals_`` (each may use the earlier ones), or RefusedError."""
    known = set(known)
    for loc in locals_:
        free = loc.expr.free_symbols
        if not free <= known:
            raise RefusedError(f"{label} {loc.symbol} uses undefined symbols {free - known}")
        if loc.arbitrary_positive and not loc.symbol.is_positive:
            raise RefusedError(f"{label} {loc.symbol}: an arbitrary scale must be declared positive")
        known.add(loc.symbol)
    return known


def _check_outputs(
    spec: FunctionSpec, outputs: Sequence[Output], locals_: Sequence[Local], known: set[sp.Symbol], where: str
) -> None:
    for out in outputs:
        if not out.branches or out.branches[-1].when != sp.true:
            raise RefusedError(f"{where} output {out.name}: the last branch must be the catch-all (True)")
        for i, br in enumerate(out.branches):
            label = _branch_label(out, i, br)
            if i < len(out.branches) - 1 and br.when == sp.true:
                raise RefusedError(f"{where} {label}: only the last branch may be unconditional")
            if len(br.exprs) != out.width:
                raise RefusedError(f"{where} {label}: {len(br.exprs)} expressions for {out.width} components")
            if not br.proofs:
                raise RefusedError(f"{where} {label}: no proof obligation (every branch must be proved)")
            for pr in br.proofs:
                if len(pr.source) != out.width:
                    raise RefusedError(f"{where} {label}: source of {pr.what!r} has the wrong size")
            if not any(_covers(spec, out, i, pr, locals_) for pr in br.proofs):
                raise RefusedError(f"{where} {label}: its proofs pin symbols its condition does not fix; "
                                   "a proof at l = 1 covers only a branch used where l == 1")
            for e in (*br.exprs, *br.nonzero, *br.positive, br.when):
                free = sp.sympify(e).free_symbols
                if not free <= known:
                    raise RefusedError(f"{where} {label} uses undefined symbols {free - known}")


def verify(spec: FunctionSpec) -> Evidence:
    """Run the claims, prove every branch and fact; return the evidence or raise :class:`RefusedError`."""
    check_structure(spec)
    ev = Evidence()
    for cid in spec.claims:
        v = run_claim(cid)
        if v.verdict != "holds":
            raise RefusedError(
                f"{spec.name}: claim {cid} is {v.verdict}, not holds ({v.certificate.detail}); "
                "refusing to emit"
            )
        ev.claims.append((cid, CLAIMS[cid].where))
    ev.proofs += _prove_outputs(spec, spec.outputs, spec.locals, "")
    if spec.fast is not None:
        ev.proofs += _prove_outputs(spec, spec.fast.outputs, spec.fast.locals, "batch fast form: ")
    for fact in spec.facts:
        v = decide(fact.relation, fact.lhs, fact.rhs, fact.domain)
        if v.verdict != "holds":
            raise RefusedError(
                f"{spec.name}: fact {fact.what!r} is {v.verdict} ({v.certificate.detail}); refusing to emit"
            )
        ev.proofs.append(f"{fact.what} ({fact.relation}) on [{fact.domain.description}]: holds")
    return ev


def _prove_outputs(
    spec: FunctionSpec, outputs: Sequence[Output], locals_: Sequence[Local], prefix: str
) -> list[str]:
    """Prove every branch of ``outputs`` equal to its sources; the evidence lines, or RefusedError."""
    lines = []
    for out in outputs:
        for i, br in enumerate(out.branches):
            label = prefix + _branch_label(out, i, br)
            for pr in br.proofs:
                pins, at = _split_pins(pr, locals_)
                emitted = [proof_form(spec, e, locals_, pins) for e in br.exprs]
                lhs = [sp.sympify(e).subs(at) for e in pr.source]
                rhs = [e.subs(at) for e in emitted]
                try:
                    v = decide("equal", lhs, rhs, pr.domain)
                except Exception as exc:  # the engine could not even evaluate: not a proof
                    msg = f"{spec.name}: {label} vs {pr.what}: {type(exc).__name__}: {exc}"
                    raise RefusedError(msg) from exc
                if v.verdict != "holds":
                    raise RefusedError(
                        f"{spec.name}: {label} is not proved equal to {pr.what} on {pr.domain.description}: "
                        f"{v.verdict} ({v.certificate.detail}); refusing to emit"
                    )
                pinned = "".join(f", at {k} = {val}" for k, val in pr.at)
                lines.append(f"{label} = {pr.what}{pinned} on [{pr.domain.description}]: holds")
    return lines
