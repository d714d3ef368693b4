"""Printing devices: sympy functions whose value is a plain algebraic expression but which the printers
evaluate in a numerically chosen way. :func:`codegen.verify` proves the emitted forms with each device
replaced by its :meth:`algebraic` value, so a device can change the rounding, never the mathematics.
"""

from __future__ import annotations

import sympy as sp
from sympy.logic.boolalg import BooleanFunction


class ScaledProduct(sp.Function):
    """``a t / (d_1 d_2 ...)`` (args ``a, t, d_1, d_2, ...``), for a component ``a`` of a scaled input.

    Printed as ``(a/d_1/d_2...) t`` when every partial quotient ``a/d_1``, ``a/d_1/d_2`` is a normal
    double (or ``a = 0``), else as ``a (t/.../d_1)``:
    a component far below the largest one (``x = 2^-1100 |X|``) is subnormal after scaling and would lose
    its digits, while the result (``k x/(l r - z)``, large near the axis or the cone) can be normal. If both
    forms underflow, so does the result.
    """

    @classmethod
    def eval(cls, *args: sp.Basic) -> None:  # never evaluates: it is a way of computing, kept as written
        if len(args) < 3:
            raise ValueError("ScaledProduct(a, t, d_1, ...) needs at least one divisor")
        return None

    def _eval_is_real(self) -> bool | None:
        return True if all(a.is_real for a in self.args) else None

    def algebraic(self) -> sp.Expr:
        a, t, *ds = self.args
        return a * t / sp.Mul(*ds)

    def forms(self) -> tuple[sp.Expr, sp.Expr, sp.Expr]:
        """(the scaled component a/d_1/..., the first form, the second form), unevaluated in this order."""
        a, t, *ds = self.args
        scaled = a
        for d in ds:
            scaled = sp.UnevaluatedExpr(scaled / d)
        small = t
        for d in reversed(ds):
            small = sp.UnevaluatedExpr(small / d)
        return scaled, sp.UnevaluatedExpr(scaled * t), sp.UnevaluatedExpr(a * small)


class PowerOfTwo(sp.Function):
    """``2^(e - 1)`` for ``v = f 2^e``, ``1/2 <= |f| < 1`` (``frexp``): the power of two at or below ``|v|``,
    exactly (``v`` subnormal included). A scale whose value the proofs never use (an arbitrary positive
    :class:`~codegen.spec.Local`); printed as ``frexp``/``ldexp`` in C and numpy alike (no ``log2``, whose
    last bit differs between libm and numpy's SIMD kernels and so moves ``floor(log2(v))`` near a power of
    two). ``v = 0`` gives ``1/2`` (the caller rejects a zero input).
    """

    @classmethod
    def eval(cls, v: sp.Basic) -> None:  # never evaluates: a way of computing
        return None

    def _eval_is_positive(self) -> bool:
        return True

    def _eval_is_real(self) -> bool:
        return True


def strip_devices(e: sp.Basic) -> sp.Basic:
    """Every device replaced by its algebraic value."""
    return e.replace(lambda x: isinstance(x, ScaledProduct), lambda x: x.algebraic())


class NonZero(BooleanFunction):
    """``e != 0`` for a validity condition of a function evaluated in extended-exponent arithmetic
    (:attr:`codegen.spec.FunctionSpec.wide`): tested on the wide value of ``e``, which neither overflows nor
    underflows, so that a denominator is reported zero only where it is."""

    @classmethod
    def eval(cls, e: sp.Basic) -> None:
        return None

    def algebraic(self) -> sp.Basic:
        return sp.Ne(self.args[0], 0)


class Positive(BooleanFunction):
    """``e > 0`` on the wide value of ``e`` (see :class:`NonZero`)."""

    @classmethod
    def eval(cls, e: sp.Basic) -> None:
        return None

    def algebraic(self) -> sp.Basic:
        return sp.Gt(self.args[0], 0)
