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
from sympy.logic.boolalg import Boolean
from sympy.printing.c import C99CodePrinter
from sympy.printing.numpy import NumPyPrinter
from sympy.printing.precedence import precedence
from sympy.printing.pycode import PythonCodePrinter

from .devices import PowerOfTwo, ScaledProduct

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
    """One assignment of a generated block: ``name = code``; ``boolean`` for a truth value; ``uses``: the
    names ``code`` reads."""

    name: str
    code: str
    boolean: bool
    uses: frozenset[str] = frozenset()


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
