"""Function specifications: what a generated function computes, and why it is right.

A :class:`FunctionSpec` names the claims of :mod:`proofs` it rests on, its scalar parameters with their
admissible values, an optional per-point input, ordered intermediate values (:class:`Local`) and its
outputs. Each output is a list of :class:`Branch` es: the expressions actually emitted (numerically
rewritten forms), the condition that selects them, their validity conditions (denominators that must be
nonzero, quantities that must be positive), and the :class:`Proof` obligations that tie them to the
certified symbolic source. The generator (:mod:`codegen.verify`) discharges every obligation before it
prints anything.
"""

from __future__ import annotations

import inspect
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import sympy as sp

from proofs.kernel.engine import Domain
from proofs.kernel.registry import Quantity


def cited(fn: Callable[..., Any]) -> str:
    """How the generated documentation names a source function of :mod:`proofs`: ``module.qualname``,
    taken from the function itself, so that a citation follows the function when it moves.

    A derived quantity is registered by ``proofs.kernel.registry.quantity``, which returns a wrapper
    (``lambda: q.value``) without the builder's name: it is cited by the builder of the registered
    :class:`~proofs.kernel.registry.Quantity` it reads. Anything else without a module-level name is an
    error, not a guess.
    """
    target = fn
    if "<" in fn.__qualname__:
        held = [v for v in inspect.getclosurevars(fn).nonlocals.values() if isinstance(v, Quantity)]
        if len(held) == 1:
            target = held[0].build
    if "<" in target.__qualname__:
        raise ValueError(f"{fn!r} has no module-level name to cite")
    return f"{target.__module__}.{target.__qualname__}"


def code_symbol(name: str) -> sp.Symbol:
    """The symbol an emitted expression uses for an input: real, and no other assumption.

    Emitted expressions are written in these symbols, not in the :mod:`proofs` symbols (which carry
    assumptions such as ``l >= 0`` that sympy would use to rewrite, e.g., ``sqrt((1 - l)(1 + l))`` into
    ``sqrt(1 - l) sqrt(1 + l)``, or a check ``l >= 0`` into ``True``). The proofs map them back.
    """
    return sp.Symbol(name, real=True)


@dataclass(frozen=True)
class Param:
    """A scalar parameter (camera or mirror), validated once per call.

    ``symbol`` is the :mod:`proofs` symbol (in the sources), ``code`` the symbol of the emitted expressions.
    """

    symbol: sp.Symbol
    name: str
    doc: str

    @property
    def code(self) -> sp.Symbol:
        return code_symbol(self.name)


@dataclass(frozen=True)
class Check:
    """A condition on the parameters (a sympy Boolean in their ``code`` symbols); false means invalid."""

    condition: sp.Basic
    message: str


@dataclass(frozen=True)
class PointInput:
    """The per-point input: a vector of ``len(symbols)`` components (last axis in numpy).

    ``symbols`` are the :mod:`proofs` symbols of the components, ``names`` their identifiers in the code.
    """

    name: str
    symbols: tuple[sp.Symbol, ...]
    names: tuple[str, ...]
    doc: str

    @property
    def code(self) -> tuple[sp.Symbol, ...]:
        return tuple(code_symbol(n) for n in self.names)


@dataclass(frozen=True)
class Local:
    """An intermediate value ``symbol = expr``, computed in order before the outputs.

    With ``arbitrary_positive`` the proofs treat ``symbol`` as a free positive number instead of its
    definition: the outputs are proved equal to their sources for *every* positive value (a scale factor
    of a function that is homogeneous of degree 0), so the runtime choice (a power of two) needs no proof.
    The symbol must then be declared ``positive=True``.
    """

    symbol: sp.Symbol
    expr: sp.Expr
    doc: str = ""
    arbitrary_positive: bool = False


@dataclass(frozen=True)
class Proof:
    """Obligation: the branch's expressions equal ``source`` on ``domain``, after substituting ``at``.

    Decided with ``proofs.kernel.engine.decide("equal", source, emitted, domain)``; ``at`` pins symbols
    (e.g. ``l = 1`` for a branch used only at ``l = 1``) in both sides first. A pinned *local* whose
    value is ``Abs(t)`` may be pinned to ``t`` (or ``-t``) in a branch whose condition says ``t > 0``
    (or, after such a branch, in the next one, where ``t <= 0``); the pin replaces the local's value.
    """

    what: str
    source: tuple[sp.Expr, ...]
    domain: Domain
    at: tuple[tuple[sp.Symbol, sp.Expr], ...] = ()


@dataclass(frozen=True)
class Branch:
    """One piece of an output: used where ``when`` holds and no earlier branch applies.

    Everything is written in the ``code`` symbols of the inputs and in the locals.

    ``nonzero`` / ``positive``: validity conditions of this piece (its denominators); the value is
    reported valid only where they hold and it is finite. ``note``: why this form (numerics).
    """

    when: sp.Basic
    exprs: tuple[sp.Expr, ...]
    proofs: tuple[Proof, ...]
    nonzero: tuple[sp.Expr, ...] = ()
    positive: tuple[sp.Expr, ...] = ()
    note: str = ""


@dataclass(frozen=True)
class Output:
    """An output: a scalar (``size`` None) or a vector of ``size`` components per point.

    Outputs sharing a ``mask`` share one validity flag; the first output's mask is the primary one (the
    status of the scalar C function, the ``valid`` array in numpy).
    """

    name: str
    doc: str
    branches: tuple[Branch, ...]
    size: int | None = None
    mask: str = "valid"
    #: the trailing shape of the ``size`` components (row-major) in numpy, e.g. ``(3, 3)``; None: ``(size,)``
    shape: tuple[int, ...] | None = None

    @property
    def width(self) -> int:
        return 1 if self.size is None else self.size


@dataclass(frozen=True)
class Fact:
    """An identity proved before emission in addition to the claims (e.g. a round trip)."""

    what: str
    relation: str
    lhs: Any
    rhs: Any
    domain: Domain


@dataclass(frozen=True)
class FastPath:
    """A branch-free form of the per-point computation, for the batch entry points (vectorisable).

    ``locals`` are computed from the point's components and the parameters (no scaling, no ``hypot``);
    ``outputs`` mirror the function's outputs (same names, sizes and masks) and their branches become
    selects (both sides computed, no control flow), each proved equal to its source like any branch.
    A point takes the fast form only where ``param_guard`` (parameters only) and ``guard`` hold and every
    branch's ``nonzero``/``positive`` condition holds; then every mask is 1. Any other point is computed by
    the careful form (the function's own branches). ``guard`` must keep every intermediate and every
    output finite and normal (no finiteness test is spent in the loop) and imply the function's
    ``point_nonzero`` conditions; ``note`` gives that argument, and the tests probe the guard's edges.
    """

    locals: tuple[Local, ...]
    outputs: tuple[Output, ...]
    guard: sp.Basic
    param_guard: sp.Basic = sp.true
    note: str = ""
    #: selects as arithmetic, ``a w + b (1 - w)`` with ``w`` 1.0 or 0.0 (exact where both arms are finite,
    #: which ``guard`` must then imply): gcc keeps a select whose arms are computed for it alone as a branch
    #: (an arm that may trap is not computed speculatively), and the loop would not vectorise
    blend: bool = False


@dataclass(frozen=True)
class Reduction:
    """A function of a whole set of points through sums (a least-squares fit), not a map per point.

    The point components named in ``centred`` are replaced by their deviations from their means
    (``means``: the mean symbols, ``deviations``: the deviation symbols, same order); ``sums`` pairs each
    sum symbol with its per-point term, written in the deviations and the other point components (their
    ``code`` symbols); ``count`` is the number of points as a number, at least ``min_count``. The locals
    and outputs are expressions in the parameters, means, sums and count. ``failure`` says what a failed
    validity condition means for the data (the error message).
    """

    centred: tuple[str, ...]
    means: tuple[sp.Symbol, ...]
    deviations: tuple[sp.Symbol, ...]
    sums: tuple[tuple[sp.Symbol, sp.Expr], ...]
    count: sp.Symbol
    min_count: int
    failure: str
    #: conditions every point must meet (in the point components' ``code`` symbols), with what they say;
    #: a point that fails one is invalid input (``CAT_INVALID_PARAMETERS``, ``ValueError``)
    point_checks: tuple[tuple[sp.Basic, str], ...] = ()
    #: why the validity conditions are what they are (tolerances), printed in the documentation
    note: str = ""


@dataclass(frozen=True)
class FunctionSpec:
    """A generated function (``name`` in numpy, ``cat_<name>`` in C).

    ``strict_point``: an input point that is non-finite or fails ``point_nonzero`` is an error in numpy
    (``ValueError``) rather than a masked point; C reports it by status / flag as for any function.
    """

    name: str
    summary: str
    doc: str
    claims: tuple[str, ...]
    params: tuple[Param, ...]
    checks: tuple[Check, ...]
    outputs: tuple[Output, ...]
    point: PointInput | None = None
    locals: tuple[Local, ...] = ()
    point_nonzero: tuple[tuple[sp.Expr, str], ...] = ()
    facts: tuple[Fact, ...] = ()
    #: numpy raises ValueError (instead of masking) if any point is non-finite or fails ``point_nonzero``;
    #: the C functions report such a point by its status / flag as usual
    strict_point: bool = False
    #: a vectorisable form for the batch functions where it is accurate (see :class:`FastPath`)
    fast: FastPath | None = None
    #: the masks numpy returns by default (None: all); the others with ``return_masks=True``
    returned_masks: tuple[str, ...] | None = None
    #: a function of the whole point set through sums (see :class:`Reduction`)
    reduction: Reduction | None = None
    #: evaluate the outputs (and test the validity conditions) in extended-exponent arithmetic, a double
    #: mantissa and an int exponent per value: no intermediate overflows or underflows, each operation
    #: rounds as a double operation with an unbounded exponent would, and each output is rounded once to a
    #: double at the end; the branch conditions stay in doubles (every branch is proved on the whole domain)
    wide: bool = False

    def to_proofs(self) -> dict[sp.Symbol, sp.Symbol]:
        """code symbol -> :mod:`proofs` symbol, for every parameter and point component."""
        out = {p.code: p.symbol for p in self.params}
        if self.point is not None:
            out.update(dict(zip(self.point.code, self.point.symbols, strict=True)))
        return out

    @property
    def masks(self) -> tuple[str, ...]:
        """Validity masks in order of first use (the first is the primary one)."""
        return tuple(dict.fromkeys(o.mask for o in self.outputs))

    def outputs_of(self, mask: str) -> tuple[Output, ...]:
        return tuple(o for o in self.outputs if o.mask == mask)
