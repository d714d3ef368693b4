"""sympy printers and common-subexpression elimination for the emitters.

All mathematics in the generated files is printed by sympy's ``C99CodePrinter`` and ``NumPyPrinter``
(subclassed only where their defaults do not fit: a one-line C ternary for ``Piecewise``, ``1``/``0`` for
C99 booleans without ``<stdbool.h>``, ``numpy.where`` for ``Piecewise`` so that scalar conditions
broadcast, ``numpy.square`` and ``1.0/x`` so that numpy evaluates the same IEEE operations as C).
Subexpressions are shared with ``sympy.cse``; a reciprocal that cse factors out is put back as a
division so that ``a/b`` keeps its single rounding.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass

import sympy as sp
from sympy.codegen.ast import Declaration, Integer, Pointer, none, value_const
from sympy.codegen.cfunctions import hypot
from sympy.logic.boolalg import Boolean
from sympy.printing.c import C99CodePrinter
from sympy.printing.numpy import NumPyPrinter
from sympy.printing.precedence import precedence
from sympy.printing.pycode import PythonCodePrinter

from .devices import NonZero, Positive, PowerOfTwo, ScaledProduct

#: the width of every generated line (code and comments)
WIDTH = 110


class Array(Pointer):
    """A C parameter declared as an array of ``size`` elements, ``double q[2]`` (passed as a pointer; the
    extent says how many elements the function reads or writes)."""

    __slots__ = ("size",)
    _fields = Pointer._fields + __slots__
    _construct_size = Integer


def power_of_two(expr: sp.Rational, style: str) -> str | None:
    """``2^e`` for a large power of two (|e| > 64) as a literal: ``0x1pe`` (C) or ``2.0**e`` (Python);
    None for any other number (printed as usual)."""
    v = sp.Rational(expr)
    for num, den, sign in ((v.p, v.q, -1), (v.q, v.p, 1)):
        if num == 1 and den > 1 and den & (den - 1) == 0 and den.bit_length() > 64:
            e = sign * (den.bit_length() - 1)
            return f"0x1p{e}" if style == "c" else f"2.0**{e}"
    return None


class _PowerOfTwoLiterals:
    """Large powers of two as exact literals (``0x1p-400``, ``2.0**-400``), not 120-digit fractions."""

    literal_style = "py"

    def _print_Rational(self, expr: sp.Rational) -> str:
        return power_of_two(expr, self.literal_style) or super()._print_Rational(expr)  # type: ignore[misc]

    def _print_Integer(self, expr: sp.Integer) -> str:
        return power_of_two(expr, self.literal_style) or super()._print_Integer(expr)  # type: ignore[misc]


class Indicator(sp.Function):
    """1.0 where the condition (the argument: a relation or a named truth value) holds, else 0.0: the weight
    of a select done as arithmetic (:func:`codegen.lowering._blended`). Printed as a conversion (C
    ``(double)(c)``, numpy ``numpy.asarray(c, dtype=float)``), not as a select."""

    @classmethod
    def eval(cls, cond: sp.Basic) -> None:  # never evaluates: a way of computing
        return None

    def _eval_is_real(self) -> bool:
        return True


class CPrinter(_PowerOfTwoLiterals, C99CodePrinter):
    """C99 printer: one-line ternaries, integer booleans; declarations ``double *x`` and ``double q[2]``;
    large powers of two as hexadecimal literals (``0x1p-1022``)."""

    literal_style = "c"

    def _print_Declaration(self, decl: Declaration) -> str:
        var = decl.variable
        if not isinstance(var, Pointer) or var.value != none or set(var.attrs) - {value_const}:
            return super()._print_Declaration(decl)
        const = "const " if value_const in var.attrs else ""
        name = self._print(var.symbol)
        typ = self._print(var.type)
        return f"{const}{typ} {name}[{var.size}]" if isinstance(var, Array) else f"{const}{typ} *{name}"

    def _print_ScaledProduct(self, expr: ScaledProduct) -> str:
        return f"cat_scaled_product({', '.join(_scaled_product_args(self, expr))})"

    def _print_PowerOfTwo(self, expr: PowerOfTwo) -> str:
        return f"cat_power_of_two({self._print(expr.args[0])})"

    def _print_Pow(self, expr: sp.Pow) -> str:
        """A square as a product ``(b*b)`` (glibc's ``pow(b, 2)`` is not always ``b*b``: at -O0, where gcc
        does not fold it, the two differ in the last bit), parenthesised so that ``l**2*rho**2`` is
        ``(l*l)*(rho*rho)``, the operations numpy evaluates; reciprocals and square roots as sympy prints
        them (``1.0/b``, ``sqrt(b)``). No other power is emitted (no ``pow`` call at all)."""
        if expr.exp == 2:
            b = self.parenthesize(expr.base, precedence(expr))
            return f"({b}*{b})"
        if expr.exp in (-1, sp.S.Half, -sp.S.Half):
            return super()._print_Pow(expr)
        raise ValueError(f"no C form for the power {expr} (only squares, reciprocals, square roots)")

    #: the printer of extended-exponent values (set by :func:`wide_block`), for NonZero and Positive
    wide: WidePrinter | None = None

    def _print_NonZero(self, expr: NonZero) -> str:
        assert self.wide is not None, "NonZero outside a wide block"
        return f"({self.wide.doprint(expr.args[0])}.m != 0)"

    def _print_Positive(self, expr: Positive) -> str:
        assert self.wide is not None, "Positive outside a wide block"
        return f"({self.wide.doprint(expr.args[0])}.m > 0)"

    def _print_Indicator(self, expr: Indicator) -> str:
        return f"(double)({self._print(expr.args[0])})"

    def _print_BooleanTrue(self, expr: sp.Basic) -> str:
        return "1"

    def _print_BooleanFalse(self, expr: sp.Basic) -> str:
        return "0"

    def _print_Piecewise(self, expr: sp.Piecewise) -> str:
        *init, (last, cond) = expr.args
        if cond != sp.true:
            raise ValueError("Piecewise without a final catch-all piece")
        out = self._print(last)
        for e, c in reversed(init):
            out = f"(({self._print(c)}) ? ({self._print(e)}) : ({out}))"
        return out


def _scaled_product_args(printer: C99CodePrinter | NumPyPrinter, e: ScaledProduct) -> list[str]:
    """``a, t, d_1, d_2`` for the generated helper (``d_2 = 1`` when there is one divisor: dividing by 1
    is exact, so the helper's two forms round as the device's)."""
    if len(e.args) > 4:
        raise ValueError("ScaledProduct: at most two divisors")
    args = [printer._print(a) for a in e.args]
    return args + ["1.0"] * (4 - len(args))


class FastCPrinter(CPrinter):
    """C99 printer for a vectorised loop body: ``&``, ``|`` on 0/1 truth values (no short circuit, so no
    control flow for the vectoriser to give up on)."""

    def _print_And(self, expr: sp.Basic) -> str:
        return " & ".join(f"({self._print(a)})" for a in expr.args)

    def _print_Or(self, expr: sp.Basic) -> str:
        return " | ".join(f"({self._print(a)})" for a in expr.args)



class NumpyPrinter(_PowerOfTwoLiterals, NumPyPrinter):
    """numpy printer: ``numpy.where`` for Piecewise, binary logical ufuncs, the IEEE square and reciprocal."""

    def _print_ScaledProduct(self, expr: ScaledProduct) -> str:
        return f"_scaled_product({', '.join(_scaled_product_args(self, expr))})"

    def _print_PowerOfTwo(self, expr: PowerOfTwo) -> str:
        return f"_power_of_two({self._print(expr.args[0])})"

    #: the printer of extended-exponent values (set by :func:`wide_block`), for NonZero and Positive
    wide: WidePrinter | None = None

    def _print_NonZero(self, expr: NonZero) -> str:
        assert self.wide is not None, "NonZero outside a wide block"
        return f"{self._module_format('numpy.not_equal')}({self.wide.doprint(expr.args[0])}[0], 0)"

    def _print_Positive(self, expr: Positive) -> str:
        assert self.wide is not None, "Positive outside a wide block"
        return f"{self._module_format('numpy.greater')}({self.wide.doprint(expr.args[0])}[0], 0)"

    def _print_Indicator(self, expr: Indicator) -> str:
        return f"{self._module_format('numpy.asarray')}({self._print(expr.args[0])}, dtype=float)"

    def _print_Piecewise(self, expr: sp.Piecewise) -> str:
        *init, (last, cond) = expr.args
        if cond != sp.true:
            raise ValueError("Piecewise without a final catch-all piece")
        where = self._module_format("numpy.where")
        out = self._print(last)
        for e, c in reversed(init):
            out = f"{where}({self._print(c)}, {self._print(e)}, {out})"
        return out

    def _logical(self, name: str, args: Sequence[sp.Basic]) -> str:
        func = self._module_format(f"numpy.{name}")
        out = self._print(args[-1])
        for a in reversed(args[:-1]):
            out = f"{func}({self._print(a)}, {out})"
        return out

    def _print_And(self, expr: sp.Basic) -> str:  # binary ufuncs broadcast (logical_and.reduce does not)
        return self._logical("logical_and", expr.args)

    def _print_Or(self, expr: sp.Basic) -> str:
        return self._logical("logical_or", expr.args)

    #: names holding Python floats (parameters): their squares as products, without a numpy scalar call
    scalars: frozenset[str] = frozenset()

    def with_scalars(self, names: Sequence[str]) -> NumpyPrinter:
        """A printer like this one (sharing its imports) for which ``names`` are Python floats."""
        other = NumpyPrinter()
        other.module_imports = self.module_imports
        other.scalars = frozenset(names)
        return other

    def _print_Pow(self, expr: sp.Pow, rational: bool = False) -> str:
        if expr.exp == 2 and isinstance(expr.base, sp.Symbol) and expr.base.name in self.scalars:
            return f"({expr.base.name}*{expr.base.name})"  # the same rounded product as numpy.square
        if expr.exp == 2:
            return f"{self._module_format('numpy.square')}({self._print(expr.base)})"
        if expr.exp == -1:
            return f"1.0/{self.parenthesize(expr.base, precedence(expr))}"
        return super()._print_Pow(expr, rational=rational)


class _PythonPrinter(_PowerOfTwoLiterals, PythonCodePrinter):
    """Plain Python, with large powers of two as ``2.0**e``."""


def python_condition(cond: sp.Basic) -> str:
    """A condition on scalar parameters as plain Python (``l >= 0 and l <= 1``)."""
    return _PythonPrinter().doprint(cond)


@dataclass(frozen=True)
class Line:
    """One assignment of a generated block: ``name = code``; ``boolean`` for a truth value, ``wide`` for an
    extended-exponent value (:class:`WidePrinter`); ``uses``: the names ``code`` reads."""

    name: str
    code: str
    boolean: bool
    uses: frozenset[str] = frozenset()
    wide: bool = False


#: the extended-exponent operations of the generated helpers, by language
WIDE_OPS = {
    "c": {"w": "cat_w", "mul": "cat_w_mul", "div": "cat_w_div", "add": "cat_w_add", "neg": "cat_w_neg",
          "abs": "cat_w_abs", "sqrt": "cat_w_sqrt", "hypot": "cat_w_hypot", "value": "cat_w_value"},
    "py": {"w": "_w", "mul": "_w_mul", "div": "_w_div", "add": "_w_add", "neg": "_w_neg", "abs": "_w_abs",
           "sqrt": "_w_sqrt", "hypot": "_w_hypot", "value": "_w_value", "where": "_w_where"},
}
#: the suffix of the name of a value's extended-exponent copy
WIDE_SUFFIX = "_w"


@dataclass(frozen=True)
class Call:
    """One operation of a wide expression: ``op`` of ``args`` (calls, or printed leaves)."""

    op: str
    args: tuple[Call | str, ...]


class WidePrinter:
    """Prints a value in extended-exponent arithmetic (:attr:`codegen.spec.FunctionSpec.wide`): a double
    mantissa in [1/2, 1) (or 0) and an int exponent, so that no intermediate overflows or underflows.

    Every operation of the expression becomes one call of the generated helpers (``cat_w_mul``, ...; numpy:
    ``_w_mul``, ...), in an order fixed here for both languages: the factors of a product as sympy orders
    them, then one division by the product of the denominators (``a b/(c d)``, as the double printers);
    the terms of a sum in sympy's order; ``b^2`` as ``b b``. The calls form a tree (:class:`Call`) that
    :meth:`cut` names pieces of to fit a line without changing an operation (substituting names into the
    sympy expression would reorder its factors). Branch conditions inside (a Piecewise) are printed by the
    double printer ``plain``. Names in ``wide`` have an extended copy ``name_w``; any other symbol or
    number is converted where it is used (exactly).
    """

    def __init__(self, plain: CPrinter | NumpyPrinter, style: str, wide: set[str]):
        self.plain, self.ops, self.wide, self.style = plain, WIDE_OPS[style], wide, style

    def _fold(self, op: str, items: list[Call | str]) -> Call | str:
        out = items[0]
        for it in items[1:]:
            out = Call(op, (out, it))
        return out

    def tree(self, e: sp.Basic) -> Call | str:
        """The calls computing ``e``."""
        e = sp.sympify(e)
        if isinstance(e, sp.Symbol):
            return f"{e.name}{WIDE_SUFFIX}" if e.name in self.wide else Call("w", (e.name,))
        if e.is_Number:
            if e.is_negative:
                return Call("neg", (self.tree(-e),))
            return Call("w", (self.plain.doprint(e),))
        if isinstance(e, sp.UnevaluatedExpr):
            return self.tree(e.args[0])
        if isinstance(e, ScaledProduct):  # the wide values need no reordering: its algebraic value
            return self.tree(e.algebraic())
        if isinstance(e, (PowerOfTwo, sp.Max, sp.Min)):
            return Call("w", (self.plain.doprint(e),))  # exact in doubles (a scale, a max)
        if isinstance(e, sp.Piecewise):
            *init, (last, cond) = e.args
            if cond != sp.true:
                raise ValueError("Piecewise without a final catch-all piece")
            out = self.tree(last)
            for val, c in reversed(init):
                out = Call("select", (self.plain.doprint(c), self.tree(val), out))
            return out
        if isinstance(e, sp.Add):
            return self._fold("add", [self.tree(a) for a in e.args])
        if isinstance(e, sp.Mul):
            coeff, factors = e.as_coeff_mul()
            num: list[sp.Basic] = [] if coeff in (1, -1) else [abs(coeff)]
            den: list[sp.Basic] = []
            for f in factors:
                if isinstance(f, sp.Pow) and f.exp.is_Rational and f.exp.is_negative:
                    den.append(f.base ** (-f.exp))
                else:
                    num.append(f)
            out = self._fold("mul", [self.tree(f) for f in num]) if num else Call("w", ("1.0",))
            if den:
                out = Call("div", (out, self._fold("mul", [self.tree(f) for f in den])))
            return Call("neg", (out,)) if coeff < 0 else out
        if isinstance(e, sp.Pow):
            b = self.tree(e.base)
            if e.exp == 2:
                return Call("mul", (b, b))
            if e.exp == sp.S.Half:
                return Call("sqrt", (b,))
            if e.exp in (-1, -2, -sp.S.Half):
                return Call("div", (Call("w", ("1.0",)), self.tree(e.base ** (-e.exp))))
            raise ValueError(f"no extended-exponent form for the power {e}")
        if isinstance(e, hypot):
            return Call("hypot", tuple(self.tree(a) for a in e.args))
        if isinstance(e, sp.Abs):
            return Call("abs", (self.tree(e.args[0]),))
        raise ValueError(f"no extended-exponent form for {type(e).__name__}: {e}")

    def render(self, node: Call | str) -> str:
        if isinstance(node, str):
            return node
        args = [self.render(a) for a in node.args]
        if node.op == "select" and self.style == "c":
            return f"(({args[0]}) ? ({args[1]}) : ({args[2]}))"
        return f"{self.ops['where' if node.op == 'select' else node.op]}({', '.join(args)})"

    def doprint(self, e: sp.Basic) -> str:
        return self.render(self.tree(e))

    def cut(self, node: Call | str, room: int, fresh: Iterator[sp.Symbol]) -> tuple[list[tuple[str, str]],
                                                                                    Call | str]:
        """Name the largest subtrees (``t_k_w``) until ``node`` prints in ``room`` characters: the pieces
        (name, printed call) in order, and the root. The operations are those of ``node``, whatever is cut."""
        pieces: list[tuple[str, str]] = []
        while len(self.render(node)) > room and isinstance(node, Call):
            calls = [k for k, a in enumerate(node.args) if isinstance(a, Call)]
            if not calls:
                break
            k = max(calls, key=lambda j: len(self.render(node.args[j])))
            sub, child = self.cut(node.args[k], room, fresh)
            name = f"{next(fresh).name}{WIDE_SUFFIX}"
            pieces += [*sub, (name, self.render(child))]
            node = Call(node.op, (*node.args[:k], name, *node.args[k + 1 :]))
        return pieces, node


def _inline_reciprocals(
    reps: list[tuple[sp.Symbol, sp.Expr]], reduced: list[sp.Expr]
) -> tuple[list[tuple[sp.Symbol, sp.Expr]], list[sp.Expr]]:
    """Undo cse temporaries ``t = 1/b`` (``a*t`` would round twice where ``a/b`` rounds once)."""
    keep: list[tuple[sp.Symbol, sp.Expr]] = []
    sub: dict[sp.Symbol, sp.Expr] = {}
    for sym, e in reps:
        e = e.xreplace(sub)
        if isinstance(e, sp.Pow) and e.exp.is_negative:
            sub[sym] = e
        else:
            keep.append((sym, e))
    return keep, [e.xreplace(sub) for e in reduced]


def _shorten(
    printer: CPrinter | NumpyPrinter, expr: sp.Basic, room: int, fresh: Iterator[sp.Symbol]
) -> tuple[list[tuple[sp.Symbol, sp.Basic]], sp.Basic]:
    """Name subexpressions (largest argument first) until ``expr`` prints in ``room`` characters.

    Only introduces temporaries (the operations are the same); returns the new assignments and the
    shortened expression.
    """
    extra: list[tuple[sp.Symbol, sp.Basic]] = []
    while len(printer.doprint(expr)) > room and expr.args:
        # a Piecewise is cut inside its pieces (an expression-condition pair is not a value)
        parts = [a for pair in expr.args for a in pair.args] if isinstance(expr, sp.Piecewise) else expr.args
        args = [a for a in parts if a.args and not isinstance(a, sp.logic.boolalg.BooleanAtom)]
        if not args:  # only names left: split the tail of a long Piecewise / And / Or (same operations)
            if isinstance(expr, sp.Piecewise) and len(expr.args) > 2:
                head, rest = expr.args[0], sp.Piecewise(*expr.args[1:])
            elif isinstance(expr, (sp.And, sp.Or)) and len(expr.args) > 2:
                head, rest = None, expr.func(*expr.args[1:])
            else:
                break
            sub, rest_short = _shorten(printer, rest, room, fresh)
            t = next(fresh)
            extra += [*sub, (t, rest_short)]
            expr = sp.Piecewise(head, (t, True)) if head is not None else expr.func(expr.args[0], t)
            continue
        big = max(args, key=lambda a: len(printer.doprint(a)))
        sub, big_short = _shorten(printer, big, room, fresh)
        t = next(fresh)
        extra += [*sub, (t, big_short)]
        expr = expr.xreplace({big: t})
    return extra, expr


def block(
    printer: CPrinter | NumpyPrinter,
    locals_: Sequence[tuple[sp.Symbol, sp.Expr]],
    targets: Sequence[tuple[str, sp.Basic]],
    room: Callable[[str], int] = lambda name: 10**9,
) -> list[Line]:
    """Assignments computing ``targets`` (in order) after the ordered ``locals_``, with shared subexpressions.

    ``room(name)``: the characters available for the expression assigned to ``name`` (long expressions
    are cut into named pieces).
    """
    exprs = [sp.sympify(e) for _, e in targets]
    taken = {s.name for s, _ in locals_} | {n for n, _ in targets}
    names = (sp.Symbol(f"t_{i}") for i in range(10**6) if f"t_{i}" not in taken)
    reps, reduced = sp.cse(exprs, symbols=names, optimizations=None, order="canonical")
    reps, reduced = _inline_reciprocals(reps, reduced)
    assigned: list[tuple[sp.Symbol, sp.Basic]] = list(locals_) + reps
    assigned += [(sp.Symbol(n), e) for (n, _), e in zip(targets, reduced, strict=True)]
    lines: list[Line] = []
    truth: set[sp.Symbol] = set()  # names holding truth values (a Symbol is itself a sympy Boolean)

    def emit(sym: sp.Symbol, e: sp.Basic) -> None:
        boolean = e in truth if isinstance(e, sp.Symbol) else isinstance(e, Boolean)
        if boolean:
            truth.add(sym)
        lines.append(Line(sym.name, printer.doprint(e), boolean, frozenset(f.name for f in e.free_symbols)))

    for sym, e in assigned:
        extra, short = _shorten(printer, e, room(sym.name), names)
        for t, te in extra:
            emit(t, te)
        emit(sym, short)
    return lines


def _is_truth(e: sp.Basic) -> bool:
    """A truth value (a sympy Symbol is a Boolean too: a name is not one by itself)."""
    return isinstance(e, Boolean) and not isinstance(e, sp.Symbol)


def _contexts(
    assigned: Sequence[tuple[sp.Symbol, sp.Basic]], targets: dict[str, str]
) -> dict[str, set[sp.Symbol]]:
    """Which assigned symbols are needed as wide values, as doubles (compared by a branch condition) and as
    truth values, from the targets (name -> its kind) back."""
    need: dict[str, set[sp.Symbol]] = {"wide": set(), "plain": set(), "cond": set()}

    def visit(e: sp.Basic, ctx: str) -> None:
        if isinstance(e, sp.Symbol):
            need[ctx].add(e)
        elif isinstance(e, sp.Piecewise):
            for val, cond in e.args:
                visit(val, ctx)
                visit(cond, "cond")
        elif isinstance(e, (NonZero, Positive)):
            visit(e.args[0], "wide")
        elif isinstance(e, (PowerOfTwo, sp.Max, sp.Min)):  # computed in doubles (exact), then widened
            for a in e.args:
                visit(a, "plain")
        elif isinstance(e, sp.core.relational.Relational):
            for a in e.args:
                visit(a, "plain")
        elif isinstance(e, Boolean):
            for a in e.args:
                visit(a, "cond")
        else:
            for a in e.args:
                visit(a, ctx)

    for sym, e in reversed(assigned):
        if sym.name in targets:
            visit(e, targets[sym.name])
        for ctx in ("wide", "plain", "cond"):
            if sym in need[ctx]:
                visit(e, ctx)
    return need


def wide_block(
    printer: CPrinter | NumpyPrinter,
    style: str,
    locals_: Sequence[tuple[sp.Symbol, sp.Expr]],
    targets: Sequence[tuple[str, sp.Basic]],
    room: Callable[[str], int] = lambda name: 10**9,
) -> list[Line]:
    """As :func:`block`, for a function evaluated in extended-exponent arithmetic: every value a target
    (an output component) depends on is computed as a wide value ``name_w`` (:class:`WidePrinter`), every
    value a branch condition compares in doubles, as now; a value both need is computed both ways. A
    validity condition (NonZero, Positive) tests a wide value. Each value target ``name`` is then the wide
    value rounded once to a double (``cat_w_value``), so the emitters use it as any output component.
    """
    exprs = [sp.sympify(e) for _, e in targets]
    taken = {s.name for s, _ in locals_} | {n for n, _ in targets}
    names = (sp.Symbol(f"t_{i}") for i in range(10**6) if f"t_{i}" not in taken)
    reps, reduced = sp.cse(exprs, symbols=names, optimizations=None, order="canonical")
    reps, reduced = _inline_reciprocals(reps, reduced)
    assigned: list[tuple[sp.Symbol, sp.Basic]] = list(locals_) + reps
    assigned += [(sp.Symbol(n), e) for (n, _), e in zip(targets, reduced, strict=True)]
    kinds = {n: "cond" if _is_truth(sp.sympify(e)) else "wide" for n, e in targets}
    need = _contexts(assigned, kinds)
    wide_names: set[str] = set()
    wide = WidePrinter(printer, style, wide_names)
    printer.wide = wide
    defined = {s for s, _ in assigned}
    lines: list[Line] = []

    def one(name: str, e: sp.Basic, kind: str) -> None:
        used = frozenset(f.name for f in e.free_symbols)
        lines.append(Line(name, printer.doprint(e), kind == "cond", used))

    def emit(name: str, e: sp.Basic, kind: str) -> None:
        """``name = e`` in ``kind``, cut into named pieces that fit, each piece in the kinds it is used in."""
        if kind == "wide":
            wname = f"{name}{WIDE_SUFFIX}"
            pieces, root = wide.cut(wide.tree(e), room(wname), names)
            used = frozenset(f.name for f in e.free_symbols)
            lines.extend(Line(n, code, False, used, wide=True) for n, code in pieces)
            lines.append(Line(wname, wide.render(root), False, used, wide=True))
            wide_names.add(name)
            return
        extra, short = _shorten(printer, e, room(name), names)
        if extra:
            pieces = [*extra, (sp.Symbol(name), short)]
            sub = _contexts(pieces, {name: kind})
            for t, te in extra:
                for ctx in ("plain", "wide", "cond"):
                    if t in sub[ctx]:
                        one(t.name, te, ctx)
        one(name, short, kind)

    for sym in sorted(need["wide"] - defined, key=lambda s_: s_.name):  # inputs: converted once
        lines.append(Line(f"{sym.name}{WIDE_SUFFIX}", f"{WIDE_OPS[style]['w']}({sym.name})", False,
                          frozenset({sym.name}), wide=True))
        wide_names.add(sym.name)
    for sym, e in assigned:
        if sym.name in kinds:
            if kinds[sym.name] == "cond":
                emit(sym.name, e, "cond")
            else:
                emit(sym.name, e, "wide")
                lines.append(Line(sym.name, f"{WIDE_OPS[style]['value']}({sym.name}{WIDE_SUFFIX})", False,
                                  frozenset({sym.name + WIDE_SUFFIX})))
            continue
        if sym in need["plain"]:
            emit(sym.name, e, "plain")
        if sym in need["wide"]:
            emit(sym.name, e, "wide")
        if sym in need["cond"]:
            emit(sym.name, e, "cond")
    return lines
