"""The proof engine: exact verdicts with certificates.

A *relation* between a derived object and a candidate (a printed formula, or a second derivation) is
reduced to a finite list of scalar *residuals* that vanish exactly when the relation holds:

* ``equal``: the entry-wise differences;
* ``proportional`` (homogeneous coordinates, conics): all 2x2 minors of the two coefficient vectors,
  plus a check that neither vector vanishes identically;
* ``same_pair`` (an unordered pair of projective points): ``proportional`` for one labelling or the other.

Each residual is a rational function in the domain's symbols and in square roots of them. The engine
replaces every square root (and absolute value) by an auxiliary symbol ``a`` with the polynomial side
relation ``a^2 D - N = 0`` (for ``sqrt(N/D)``), adds the domain's own side relations (``|n| = 1``, ...),
and decides. Square factors are pulled out of radicands as ``|f|``; when every factor of a radicand has
a sign known on the domain (from sympy's assumptions or the domain's stated positivity hypotheses,
e.g. ``1 - l > 0`` for ``0 < l < 1``), each factor gets its own symbol, so that ``sqrt(f g)`` and
``sqrt(f) sqrt(g)`` are recognised as equal; ``|f|`` becomes ``+-f`` when the sign is known, else a
symbol ``b`` with ``b^2 = f^2``. Each rewrite is exact for the principal values, so a proof for all
values of the symbols satisfying the relations covers the principal branch.

``holds``
    every residual numerator reduces to zero modulo a Groebner basis of the side relations. The
    certificate is the list of cofactors: ``numerator = sum_i q_i g_i`` is re-checked by plain expansion
    (:func:`recheck`). Such a proof holds for *both* signs of every square root, which is stronger than the
    claim (the principal branch).
``fails``
    an exact admissible point (rational coordinates satisfying the side relations) at which a residual is
    a non-zero exact number. Re-checked by substituting the point into the original expressions.
``unproven``
    neither was found within the budget.

Every ``holds`` is also spot-checked at 50 significant digits at random admissible points (a second
witness, never the proof).
"""

from __future__ import annotations

import contextlib
import random
import signal
import time
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass, field, replace
from enum import StrEnum
from typing import Any

import mpmath
import sympy as sp

Point = dict[sp.Symbol, sp.Rational]

#: Said in a certificate when |.| was read as the complex modulus of an imaginary square root.
IMAGINARY_NOTE = "; a square root of a negative radicand was read as i*sqrt(-R), |.| as the complex modulus"
#: The convention of a verdict that holds only with an imaginary square root (a radicand negative on the
#: whole domain, in the proof or in the formula as written): it holds in complex arithmetic, not as a
#: real formula, which is not defined anywhere on the domain.
IMAGINARY_CONVENTION = (
    "a square root of a radicand negative on the whole domain is read as i*sqrt(-R), |.| as the complex "
    "modulus: not a real formula there"
)
#: The convention of a verdict whose formula was not found real anywhere: at none of the admissible points
#: tried are all of its written square roots real (and its denominators non-zero). It holds read in complex
#: arithmetic; a real formula would need such a point.
NOT_SHOWN_REAL_CONVENTION = (
    "read in complex arithmetic: at none of {tries} admissible points tried are all of the formula's square "
    "roots real (radicands >= 0) with its denominators non-zero"
)
#: the admissible points tried for :data:`NOT_SHOWN_REAL_CONVENTION`
REAL_POINT_TRIES = 40


class ComplexReading(StrEnum):
    """Why a verdict that holds is read in complex arithmetic (its ``convention`` says how)."""

    #: a square root of a radicand negative on the whole domain (:data:`IMAGINARY_CONVENTION`)
    IMAGINARY_ROOT = "imaginary-root"
    #: no admissible point tried where every written root is real (:data:`NOT_SHOWN_REAL_CONVENTION`)
    NOT_SHOWN_REAL = "not-shown-real"


class Relation(StrEnum):
    """How a candidate is compared with a derived object."""

    #: entry-wise equality
    EQUAL = "equal"
    #: equality up to a non-zero factor (homogeneous points, conics, projection matrices)
    PROPORTIONAL = "proportional"
    #: a pair of points (each up to scale) or of numbers, as labelled or in either order
    SAME_PAIR = "same_pair"


class Outcome(StrEnum):
    """The exit states of a decision."""

    HOLDS = "holds"
    #: the relation is proved, but the candidate's scale factor is not proven non-zero on the domain (it
    #: may degenerate to the zero vector on an exceptional set)
    HOLDS_GENERICALLY = "holds-generically"
    FAILS = "fails"
    UNPROVEN = "unproven"


HOLDS, FAILS, UNPROVEN, HOLDS_GENERICALLY = (
    Outcome.HOLDS,
    Outcome.FAILS,
    Outcome.UNPROVEN,
    Outcome.HOLDS_GENERICALLY,
)


class Undefined(ValueError):
    """A side of the relation is undefined (a denominator vanishes) at every admissible point tried."""


class WitnessDisagreement(RuntimeError):
    """The 50-digit spot check contradicts an exact certificate: a bug, never a verdict."""


class Unsupported(Exception):
    """The expression has a form the engine does not reduce (e.g. a cube root, a symbolic exponent)."""


class Budget(Exception):
    """The proof search ran out of time."""


class _Refuted(Exception):
    """A residual is exactly non-zero at an admissible point: no reduction to zero exists."""


@contextlib.contextmanager
def time_budget(seconds: float | None) -> Iterator[None]:
    """Raise :class:`Budget` if the block runs longer than ``seconds`` (main thread only)."""
    if not seconds or signal.getsignal(signal.SIGALRM) not in (
        signal.SIG_DFL,
        None,
        signal.default_int_handler,
    ):
        yield
        return

    def _raise(signum: int, frame: Any) -> None:
        raise Budget(f"over the budget of {seconds} s")

    try:
        old = signal.signal(signal.SIGALRM, _raise)
    except ValueError:  # not in the main thread
        yield
        return
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, old)


# --------------------------------------------------------------------------------------------------
# Domains
# --------------------------------------------------------------------------------------------------


class Deferred(Sequence[sp.Expr]):
    """A tuple of expressions built on first use.

    A hypothesis can need a derivation: Note 1's instance assumes that the image lines miss the mirror's
    second focus F2, which Lemma 2 derives by solving the focus condition (about a second). Registering
    the claim must not pay for that: ``make verify`` runs it once, but ``check`` on any other quantity
    imports the module too. Equality and hashing use the built tuple.
    """

    def __init__(self, build: Callable[[], Sequence[sp.Expr]]):
        self._build: Callable[[], Sequence[sp.Expr]] | None = build
        self._value: tuple[sp.Expr, ...] = ()

    def _items(self) -> tuple[sp.Expr, ...]:
        if self._build is not None:
            self._value, self._build = tuple(self._build()), None
        return self._value

    @property
    def built(self) -> bool:
        """True once the expressions exist (nothing is built by asking)."""
        return self._build is None

    def __getitem__(self, k: Any) -> Any:
        return self._items()[k]

    def __len__(self) -> int:
        return len(self._items())

    def __iter__(self) -> Iterator[sp.Expr]:
        return iter(self._items())

    def __eq__(self, other: object) -> bool:
        if isinstance(other, Deferred | tuple):
            return self._items() == tuple(other)
        return NotImplemented

    def __hash__(self) -> int:
        return hash(self._items())

    def __repr__(self) -> str:
        return repr(self._items()) if self.built else "Deferred(<not built yet>)"


@dataclass(frozen=True)
class Domain:
    """Where a claim lives: its symbols, their polynomial side relations, and admissible exact points.

    ``order`` lists the symbols from greatest to smallest in the lexicographic order used for the
    Groebner basis; a constrained symbol (``n_z`` for ``|n| = 1``) should come first so that its square
    is the leading term of the relation. ``sample(rng)`` returns an exact rational admissible point: it
    satisfies the relations and the inequalities in ``description``.
    """

    name: str
    order: tuple[sp.Symbol, ...]
    relations: tuple[sp.Expr, ...]
    sample: Callable[[random.Random], Point]
    description: str
    radicals: tuple[tuple[sp.Symbol, sp.Expr], ...] = ()
    #: expressions that are positive on the whole domain (hypotheses, e.g. 1 - l for 0 < l < 1);
    #: used only to decide |f| = f and to split square roots into factors.
    positive: tuple[sp.Expr, ...] = ()

    #: ``pinned(rng, pins)``: an admissible point with the symbols of ``pins`` set to the given values, or
    #: None when the domain cannot make one (used to reach lower-dimensional sets such as n_z = 0).
    pinned: Callable[[random.Random, Point], Point | None] | None = None
    #: expressions non-zero on the whole domain by hypothesis (e.g. "B is not on the image hyperplane":
    #: ell . B != 0); used to prove a scale factor non-zero, checked by :meth:`contains`; a
    #: :class:`Deferred` when they need a derivation (built on first use)
    nonzero: Sequence[sp.Expr] = ()
    #: radicands of the derived quantity: the comparison lives where each is >= 0 (the quantity is real
    #: there); set by :func:`real_domain`, checked by :meth:`contains`
    real_radicands: tuple[sp.Expr, ...] = ()

    def check_point(self, point: Point) -> None:
        """Raise ``ValueError`` unless ``point`` satisfies the side relations exactly."""
        for g in self.relations:
            if sp.expand(g.xreplace(point)) != 0:
                raise ValueError(f"sample point {point} violates side relation {g} = 0")

    def contains(self, point: Point) -> bool:
        """Exact membership: every symbol has a rational value that respects its sympy assumptions
        (positive, nonnegative, nonzero), every side relation vanishes, every stated positivity
        hypothesis is > 0 and every declared radicand is > 0.

        >>> from proofs.kernel.domains import PLANE_POINT
        >>> from proofs.kernel.symbols import x, y
        >>> PLANE_POINT.contains({x: 3, y: 4}), PLANE_POINT.contains({x: 0, y: 0})
        (True, False)
        """
        for s in self.order:
            v = point.get(s)
            if v is None or not sp.sympify(v).is_Rational:
                return False
            v = sp.Rational(v)
            if (s.is_positive and not v > 0) or (s.is_nonnegative and v < 0) or (s.is_nonzero and v == 0):
                return False
        if any(sp.expand(g.xreplace(point)) != 0 for g in self.relations):
            return False
        for e in (*self.positive, *(r for _, r in self.radicals)):
            v = sp.sympify(e).xreplace(point)
            if not (v.is_Rational and v > 0):
                return False
        if not all(sp.expand(sp.sympify(e).xreplace(point)) != 0 for e in self.nonzero):
            return False
        return in_real_domain(self.real_radicands, point)


def radicands(side: Any) -> list[sp.Expr]:
    """The radicands of the square roots in ``side`` (a scalar, tuple or Matrix), without repetition."""
    out: list[sp.Expr] = []
    for e in _flat(side):
        for node in sp.preorder_traversal(e):
            if isinstance(node, sp.Pow) and node.exp.is_Rational and node.exp.q == 2 and node.base not in out:
                out.append(node.base)
    return out


def in_real_domain(rads: Sequence[sp.Expr], point: Point) -> bool:
    """True if every radicand is defined and >= 0 at ``point`` (decided exactly; undecided: False)."""
    for r in rads:
        v = sp.sympify(r).xreplace(point)
        if not v.is_Rational:  # radsimp of a rational number is that number
            v = sp.radsimp(v)
        if v.has(sp.zoo, sp.nan, sp.oo, -sp.oo) or v.is_extended_real is not True:
            return False
        if v.is_Rational:
            if v < 0:
                return False
        elif v.is_extended_nonnegative is not True:
            return False
    return True


#: restricted domains, by (domain, tries, radicands); see :func:`real_domain`
_REAL_DOMAINS: dict[tuple[int, int, tuple[sp.Expr, ...]], tuple[Domain, Domain]] = {}


def real_domain(domain: Domain, derived: Any, tries: int = 20) -> Domain:
    """``domain`` restricted to where the derived quantity is real (every radicand of it >= 0).

    A candidate is compared with the quantity where the quantity exists as a real object: its counterexamples
    and witnesses are taken there, and the quantity's own roots are real (so ``|sqrt(R)|`` of them is
    ``sqrt(R)``). When no sampled point is in that part (a quantity defined through imaginary roots, read
    with a named convention), the domain is left as it is.

    Made once per (domain, radicands): every decision against a quantity gets the same restricted domain
    object (its samplers draw only from the generator they are given), so that :func:`algebraiser_for`
    recognises it.
    """
    rads = tuple(radicands(derived))
    if not rads:
        return domain
    key = (id(domain), tries, rads)
    hit = _REAL_DOMAINS.get(key)
    if hit is None or hit[0] is not domain:
        if len(_REAL_DOMAINS) >= 256:
            _REAL_DOMAINS.clear()
        hit = _REAL_DOMAINS[key] = (domain, _restrict_to_real(domain, rads, tries))  # keeps domain alive
    return hit[1]


def _restrict_to_real(domain: Domain, rads: tuple[sp.Expr, ...], tries: int) -> Domain:
    rng = random.Random(4242)
    if not any(in_real_domain(rads, domain.sample(rng)) for _ in range(tries)):
        return domain

    def sample(rng: random.Random) -> Point:
        for _ in range(200):
            pt = domain.sample(rng)
            if in_real_domain(rads, pt):
                return pt
        raise ValueError(f"{domain.name}: no sample in the real domain of the quantity")

    def pinned(rng: random.Random, pins: Point) -> Point | None:
        pt = domain.pinned(rng, pins) if domain.pinned else None
        return pt if pt is not None and in_real_domain(rads, pt) else None

    return replace(
        domain,
        sample=sample,
        pinned=pinned,
        real_radicands=rads,
        description=domain.description + "; where the quantity is real",
    )


# --------------------------------------------------------------------------------------------------
# Square roots and absolute values become auxiliary symbols with polynomial relations
# --------------------------------------------------------------------------------------------------


@dataclass
class Aux:
    symbol: sp.Symbol
    radicand: sp.Expr  # the value is sqrt(radicand), principal branch
    relation: sp.Expr  # polynomial: symbol^2 * den - num
    abs_of: sp.Expr | None = None  # for |f|: the polynomial f (sign-normalised), radicand f^2
    #: the radicand is proven >= 0 on the domain, so the value is real (and >= 0). Only then may |.| of an
    #: expression containing the symbol be rewritten: a root of a radicand of unknown sign may be imaginary.
    real: bool = False
    #: the value is proven > 0 on the domain (a radicand proven > 0, or |f| of an f proven non-zero)
    positive: bool = False


def _has_radical(e: sp.Expr) -> bool:
    return any(
        (isinstance(a, sp.Pow) and a.exp.is_Rational and a.exp.q != 1) or isinstance(a, sp.Abs)
        for a in sp.preorder_traversal(e)
    )


#: :meth:`Algebraiser._nf` by (polynomial, domain relations, generators)
_NORMAL_FORMS: dict[tuple[Any, ...], sp.Expr] = {}
#: the sign that :meth:`Algebraiser._sign` reads from the positivity hypotheses, by (factor, hypotheses)
_HYPOTHESIS_SIGNS: dict[tuple[Any, ...], int] = {}


class Algebraiser:
    """Rewrite expressions with radicals into rational functions of base and auxiliary symbols."""

    def __init__(self, domain: Domain):
        self.domain = domain
        self.imaginary = False  # set when a square root of a negative radicand was taken
        #: while the derived side is rewritten: its roots are real on the domain (see real_domain)
        self.assume_real = False
        self.aux: list[Aux] = []
        self._cache: dict[sp.Expr, sp.Expr] = {}
        for sym, radicand in domain.radicals:  # declared radicals are sums of squares, > 0 on the domain
            self._new_aux(radicand, sym, real=True, positive=True)

    # normal form of a polynomial modulo the domain's own relations
    def _nf(self, e: sp.Expr) -> sp.Expr:
        """The remainder of ``e`` modulo the domain's relations (lex, :meth:`_gens`). A function of ``e``,
        the relations and the generators alone: kept per process (:data:`_NORMAL_FORMS`), so the
        algebraisers of a pair's members and of the catalog's edits share their radicands' forms."""
        e = sp.expand(e)
        if not self.domain.relations or e == 0:
            return e
        gens = self._gens(e)
        key = (e, tuple(self.domain.relations), tuple(gens))
        hit = _NORMAL_FORMS.get(key)
        if hit is None:
            _, r = sp.reduced(e, list(self.domain.relations), *gens, order="lex")
            if len(_NORMAL_FORMS) >= 8192:
                _NORMAL_FORMS.clear()
            hit = _NORMAL_FORMS[key] = sp.expand(r)
        return hit

    def _gens(self, *es: sp.Expr) -> list[sp.Symbol]:
        syms: set[sp.Symbol] = set()
        for e in es:
            syms |= e.free_symbols
        for g in self.domain.relations:
            syms |= g.free_symbols
        aux = [a.symbol for a in reversed(self.aux) if a.symbol in syms]
        base = [s for s in self.domain.order if s in syms]
        rest = sorted(syms - set(aux) - set(base), key=lambda s: s.name)
        return aux + base + rest

    def _new_aux(
        self, radicand: sp.Expr, sym: sp.Symbol | None = None, *, real: bool = False, positive: bool = False
    ) -> sp.Symbol:
        num, den = sp.fraction(sp.together(radicand))
        real = real or (self.assume_real and bool(self.domain.real_radicands))
        if sym is None:
            # non-negative only where the radicand is proven >= 0; otherwise a symbol with no sign
            name = f"sqrt{len(self.aux) + 1}"
            sym = (
                sp.Symbol(name, positive=True)
                if positive
                else sp.Symbol(name, nonnegative=True)
                if real
                else (sp.Symbol(name))
            )
        rel = sp.expand(sym**2 * den - num)
        self.aux.append(Aux(sym, radicand, rel, real=real, positive=positive))
        return sym

    def _unreal(self, e: sp.Expr) -> list[sp.Symbol]:
        """Auxiliary root symbols in ``e`` whose radicand is not proven >= 0 (the value may be imaginary)."""
        return [a.symbol for a in self.aux if not a.real and e.has(a.symbol)]

    def nonzero(self, f: sp.Expr) -> bool:
        """True if the factor ``f`` is proven non-zero on the domain (sign known, or a positive root)."""
        if f.is_number:
            return f != 0
        if f.is_positive or f.is_negative:
            return True
        for a in self.aux:
            if f == a.symbol:
                return a.positive or (a.abs_of is not None and self.nonzero(a.abs_of))
        for g in (*self.domain.positive, *self.domain.nonzero):
            ratio = sp.cancel(f / g)
            if ratio.is_number and ratio != 0:
                return True
        syms = f.free_symbols
        if len(syms) == 1 and (s := next(iter(syms))) in self.domain.order and f.is_polynomial(s):
            # a polynomial in one symbol: no real root in the closed hull of the symbol's interval (Sturm)
            lo, hi = self._interval(s)
            return sp.Poly(f, s).count_roots(lo, hi) == 0
        return False

    def _interval(self, s: sp.Symbol) -> tuple[sp.Expr | None, sp.Expr | None]:
        """Bounds of ``s`` from its assumptions and the positivity hypotheses affine in ``s`` alone."""
        lo: sp.Expr | None = sp.S.Zero if (s.is_positive or s.is_nonnegative) else None
        hi: sp.Expr | None = None
        for g in self.domain.positive:
            if g.free_symbols != {s} or not g.is_polynomial(s) or sp.degree(g, s) != 1:
                continue
            a, b = sp.Poly(g, s).all_coeffs()
            bound = -b / a
            if a > 0:
                lo = bound if lo is None else sp.Max(lo, bound)
            else:
                hi = bound if hi is None else sp.Min(hi, bound)
        return lo, hi

    def _sign(self, f: sp.Expr) -> int:
        """+1 / -1 if f is known positive / negative on the domain (sympy or a stated hypothesis), else 0."""
        if f.is_positive or f.is_nonnegative:
            return 1
        if f.is_negative or f.is_nonpositive:
            return -1
        key = (f, tuple(self.domain.positive))
        hit = _HYPOTHESIS_SIGNS.get(key)
        if hit is not None:
            return hit
        out = 0
        for g in self.domain.positive:
            ratio = sp.cancel(f / g)
            if ratio.is_number and ratio != 0:
                out = 1 if ratio > 0 else -1
                break
        if len(_HYPOTHESIS_SIGNS) >= 8192:
            _HYPOTHESIS_SIGNS.clear()
        _HYPOTHESIS_SIGNS[key] = out
        return out

    def _abs_poly(self, f: sp.Expr) -> sp.Expr:
        """|f| for a polynomial factor f: +-f when the sign is known, else an auxiliary symbol."""
        if f.is_number:
            return abs(f)
        sign = self._sign(f)
        if sign:
            return sign * f
        f = sp.expand(f)
        if sp.Poly(f, *sorted(f.free_symbols, key=lambda s_: s_.name)).LC() < 0:
            f = -f
        for a in self.aux:
            if a.abs_of is not None and sp.expand(a.abs_of - f) == 0:
                return a.symbol
        positive = self.nonzero(f)
        sym = sp.Symbol(
            f"abs{len(self.aux) + 1}", **({"positive": True} if positive else {"nonnegative": True})
        )
        self.aux.append(Aux(sym, f**2, sp.expand(sym**2 - f**2), abs_of=f, real=True, positive=positive))
        return sym

    def _split(self, poly: sp.Expr) -> tuple[sp.Expr, sp.Expr]:
        """poly = pulled^2 * rest, pulled = prod |f|^(k // 2) (an expression), rest square-free."""
        c, factors = sp.factor_list(self._nf(poly))
        pulled, rest = sp.S.One, sp.sympify(c)
        for fac, k in factors:
            pulled *= self._abs_poly(fac) ** (k // 2)
            rest *= fac ** (k % 2)
        return pulled, rest

    def abs_(self, e: sp.Expr) -> sp.Expr:
        """|e| as a product of |c| and |f_i|^k_i over the irreducible factors (canonical: comparable)."""
        if self._unreal(e):
            raise Unsupported(
                f"|.| of an expression with a square root of a radicand of unknown sign on the domain ({e})"
            )
        for r in self.domain.real_radicands:  # >= 0 where the comparison lives (see real_domain)
            ratio = sp.cancel(sp.together(e / r))
            if ratio.is_Rational and ratio != 0:
                return e if ratio > 0 else -e
        if e.has(sp.I):
            real = sp.cancel(e / sp.I)
            if real.has(sp.I):
                raise Unsupported(f"absolute value of a complex expression {e}")
            e = real  # |i g| = |g| for real g
        num, den = sp.fraction(sp.together(e))
        out = sp.S.One
        for poly, sign in ((num, 1), (den, -1)):
            c, factors = sp.factor_list(self._nf(poly))
            out *= abs(sp.sympify(c)) ** sign
            for fac, k in factors:
                out *= self._abs_poly(fac) ** (k * sign)
        return out

    def sqrt(self, radicand: sp.Expr) -> sp.Expr:
        """sqrt(radicand): square factors pulled out as |f|, the rest as c * aux (aux reused when the
        radicands agree up to a positive constant or a known square)."""
        if self._unreal(radicand):
            raise Unsupported(f"a square root of an expression that may be imaginary ({radicand})")
        num, den = sp.fraction(sp.together(radicand))
        if self._nf(num) == 0:
            return sp.S.Zero
        pn, num = self._split(num)
        pd, den = self._split(den)
        return pn / pd * self._sqrt_squarefree(num, den)

    def _sqrt_squarefree(self, num: sp.Expr, den: sp.Expr) -> sp.Expr:
        # When every factor has a known sign, sqrt(c prod f_i) = sqrt(|c|) prod sqrt(|f_i|): one auxiliary
        # symbol per factor, shared by every expression that contains that factor.
        cn, fn = sp.factor_list(self._nf(num))
        cd, fd = sp.factor_list(self._nf(den))
        factors = [(f_, k) for f_, k in fn] + [(f_, -k) for f_, k in fd]
        signs = [self._sign(f_) for f_, _ in factors]
        c = sp.sympify(cn) / cd
        powers = [sg ** abs(k) for sg, (_, k) in zip(signs, factors, strict=True)]
        sign = (1 if c > 0 else -1) * sp.prod(powers)
        if all(signs) and (len(factors) > 1 or any(k < 0 for _, k in factors) or sign < 0 or c != 1):
            out = sp.sqrt(abs(c))
            for f_, k in factors:
                out *= self._sqrt_one(self._sign(f_) * f_, sp.S.One, real=True) ** k
            if sign < 0:  # a negative radicand on the whole domain: an imaginary root
                self.imaginary = True
                return sp.I * out
            return out
        # the radicand is proven >= 0 only when every factor's sign is known and the product is positive
        return self._sqrt_one(num, den, real=bool(all(signs) and sign > 0))

    def _sqrt_one(self, num: sp.Expr, den: sp.Expr, *, real: bool = False) -> sp.Expr:
        for a in self.aux:
            if a.abs_of is not None:
                continue
            anum, aden = sp.fraction(sp.together(a.radicand))
            top, bot = self._nf(num * aden), self._nf(den * anum)
            if bot == 0:
                continue
            ratio = sp.cancel(top / bot)
            if ratio == 0:
                return sp.S.Zero
            root = sp.sqrt(sp.factor(ratio))
            # sympy only drops the root when it knows the sign: then the rewrite is exact.
            if not _has_radical(root) and not root.has(sp.I):
                return root * a.symbol
        nfr = sp.cancel(self._nf(num) / self._nf(den))
        root = sp.sqrt(sp.factor(nfr))
        if not _has_radical(root):
            return root
        # a factor of known sign that is a positive hypothesis (or positive by assumptions) is > 0
        positive = real and all(self.nonzero(f_) for f_, _ in sp.factor_list(nfr)[1])
        return self._new_aux(nfr, real=real, positive=positive)

    def rewrite(self, e: sp.Expr) -> sp.Expr:
        """Bottom-up replacement of radicals and absolute values by auxiliary symbols."""
        if e in self._cache:
            return self._cache[e]
        if e.is_Atom:
            out = e
        else:
            args = [self.rewrite(a) for a in e.args]
            if isinstance(e, sp.Pow) and e.exp.is_Rational and e.exp.q != 1:
                if e.exp.q != 2:
                    raise Unsupported(f"root of order {e.exp.q} in {e}")
                out = self.sqrt(args[0]) ** e.exp.p
            elif isinstance(e, sp.Pow) and not e.exp.is_Integer:
                raise Unsupported(f"non-integer power {e}")
            elif isinstance(e, sp.Abs):
                out = self.abs_(args[0])
            elif isinstance(e, sp.Piecewise | sp.Function) and not isinstance(e, sp.Abs):
                raise Unsupported(f"function {e.func} in {e}")
            else:
                out = e.func(*args)
        self._cache[e] = out
        return out

    def relations(self) -> list[sp.Expr]:
        return [a.relation for a in self.aux] + list(self.domain.relations)

    def copy(self) -> Algebraiser:
        """An algebraiser in the same state, rewriting independently from here (an :class:`Aux` is never
        changed once made, so the two share them)."""
        out = Algebraiser.__new__(Algebraiser)
        out.domain, out.imaginary, out.assume_real = self.domain, self.imaginary, self.assume_real
        out.aux, out._cache = list(self.aux), dict(self._cache)
        return out


# --------------------------------------------------------------------------------------------------
# Certificates and verdicts
# --------------------------------------------------------------------------------------------------


@dataclass
class Certificate:
    """What makes a verdict re-checkable.

    ``kind`` is ``ideal-reduction`` (``data``: numerators, Groebner basis, cofactors, aux definitions),
    ``counterexample`` (``data``: the point and the two sides' exact values there) or ``none``.
    """

    kind: str
    detail: str
    data: dict[str, Any] = field(default_factory=dict)

    def as_json(self) -> dict[str, Any]:
        return {"kind": self.kind, "detail": self.detail}


@dataclass
class Verdict:
    verdict: str
    certificate: Certificate
    relation: str
    convention: str | None = None
    labelling: str | None = None
    witness: str | None = None
    seconds: float = 0.0
    #: what was decided: (relation, derived, candidate, domain); the independent checker recomputes from it
    inputs: tuple[Any, ...] | None = field(default=None, repr=False)
    #: of a formula that holds: why it holds only read in complex arithmetic, if it does (then named in
    #: ``convention``)
    complex_reading: ComplexReading | None = None
    #: of a formula that holds: the factors of its denominators as written that are not proven non-zero on
    #: the domain (it is undefined where one vanishes, e.g. a factor that evaluation cancelled)
    undefined_where: list[sp.Expr] = field(default_factory=list)

    @property
    def holds(self) -> bool:
        return self.verdict == HOLDS

    @property
    def imaginary(self) -> bool:
        """It holds only read in complex arithmetic (:attr:`complex_reading`)."""
        return self.complex_reading is not None


def _fmt_point(point: Point) -> str:
    return ", ".join(f"{k} = {v}" for k, v in sorted(point.items(), key=lambda kv: kv[0].name))


# --------------------------------------------------------------------------------------------------
# Relations -> residuals
# --------------------------------------------------------------------------------------------------


def _flat(v: Any) -> list[sp.Expr]:
    if isinstance(v, sp.MatrixBase):
        return [sp.sympify(e) for e in v]
    if isinstance(v, list | tuple):
        out: list[sp.Expr] = []
        for e in v:
            out += _flat(e)
        return out
    return [sp.sympify(v)]


def residuals(relation: str, a: Any, b: Any) -> list[sp.Expr]:
    """The scalar expressions that all vanish iff ``relation`` holds between ``a`` and ``b``."""
    u, v = _flat(a), _flat(b)
    if len(u) != len(v):
        raise ValueError(f"shapes differ: {len(u)} entries against {len(v)}")
    if relation == Relation.EQUAL:
        return [ui - vi for ui, vi in zip(u, v, strict=True)]
    if relation == Relation.PROPORTIONAL:
        return [u[i] * v[j] - u[j] * v[i] for i in range(len(u)) for j in range(i + 1, len(u))]
    raise ValueError(f"unknown relation {relation!r}")


# --------------------------------------------------------------------------------------------------
# Deciding
# --------------------------------------------------------------------------------------------------


#: algebraisers that have seen a derived side, by (domain, derived entries); see :func:`algebraiser_for`
_SEEN_DERIVED: dict[tuple[int, tuple[sp.Expr, ...]], tuple[Domain, Algebraiser]] = {}


def algebraiser_for(domain: Domain, derived: Any = None) -> Algebraiser:
    """An :class:`Algebraiser` that has seen the derived side first: on a domain restricted by
    :func:`real_domain` the quantity's own roots are real there.

    Rewriting the derived side is the same work for every decision against it (a pair's four member
    reductions and two scale factors, each edit the catalog tries on a printed formula): it is done once
    per (domain, derived) and each caller gets a copy of the result, in the state a fresh rewrite leaves.
    """
    if derived is None or not domain.real_radicands:
        return Algebraiser(domain)
    key = (id(domain), tuple(_flat(derived)))
    hit = _SEEN_DERIVED.get(key)
    if hit is None or hit[0] is not domain:
        alg = Algebraiser(domain)
        alg.assume_real = True
        try:
            for e in key[1]:
                alg.rewrite(e)
        finally:
            alg.assume_real = False
        if len(_SEEN_DERIVED) >= 64:
            _SEEN_DERIVED.clear()
        hit = _SEEN_DERIVED[key] = (domain, alg)  # the domain is kept alive: its id is not reused
    return hit[1].copy()


def _ideal_reduction(domain: Domain, exprs: Sequence[sp.Expr], derived: Any = None) -> Certificate | None:
    """Certificate that every expression vanishes modulo the side relations, or None."""
    alg = algebraiser_for(domain, derived)
    rewritten = [alg.rewrite(e) for e in exprs]
    if any(r.has(sp.I) for r in rewritten):
        raise Unsupported("a residual is complex (square root of a negative radicand outside |.|)")
    nums: list[sp.Expr] = []
    dens: list[sp.Expr] = []
    for r in rewritten:
        num, den = sp.fraction(sp.together(r))
        nums.append(sp.expand(num))
        dens.append(den)
    rels = alg.relations()
    gens = alg._gens(*nums, *rels)
    polys = [sp.Poly(g, *gens) for g in rels]
    leading = [p.monoms(order="lex")[0] for p in polys if not p.is_zero]
    coprime = all(
        not any(a and b for a, b in zip(m1, m2, strict=True))
        for i, m1 in enumerate(leading)
        for m2 in leading[i + 1 :]
    )
    basis = rels if coprime else list(sp.groebner(rels, *gens, order="lex").exprs) if rels else []
    cofactors: list[list[sp.Expr]] = []
    for n in nums:
        if n == 0:
            cofactors.append([sp.S.Zero] * len(basis))
            continue
        if not basis:
            return None
        q, r = sp.reduced(n, basis, *gens, order="lex")
        if sp.expand(r) != 0:
            return None
        cofactors.append(list(q))
    # A residual whose denominator vanishes on the whole domain would make the proof empty.
    for den in dens:
        if basis and sp.expand(sp.reduced(sp.expand(den), basis, *gens, order="lex")[1]) == 0:
            return None
    names = ", ".join(f"{a.symbol} = sqrt({a.radicand})" for a in alg.aux)
    side = "; ".join(f"{g} = 0" for g in rels) or "none"
    detail = (
        f"{len(nums)} residual numerator(s) reduce to 0 modulo the side relations [{side}]"
        + (f" with {names}" if names else "")
        + ("" if coprime else " (Groebner basis computed)")
        + (IMAGINARY_NOTE if alg.imaginary else "")
    )
    return Certificate(
        "ideal-reduction",
        detail,
        {
            "imaginary": alg.imaginary,
            "residuals": list(exprs),
            "rewritten": rewritten,
            "numerators": nums,
            "relations": rels,
            "basis": basis,
            "cofactors": cofactors,
            "aux": [(a.symbol, a.radicand) for a in alg.aux],
            "domain_relations": list(domain.relations),
            "groebner": not coprime,
        },
    )


def exact_zero(value: sp.Expr) -> bool | None:
    """Decide exactly whether an algebraic number is zero (None: not decided)."""
    if value.has(sp.zoo, sp.nan, sp.oo, -sp.oo) or value.atoms(sp.Float):  # no float ever decides
        return None
    if value.is_Rational:
        return value == 0
    if not value.is_number or value.free_symbols:
        return None
    try:
        with time_budget(5):
            X = sp.Dummy("X")
            return sp.minimal_polynomial(value, X) == X
    except (Budget, NotImplementedError, sp.PolynomialError, ValueError, ArithmeticError):
        return None


def evaluate(e: sp.Expr, point: Point) -> sp.Expr:
    """Exact value of ``e`` at a rational point (square roots stay exact algebraic numbers)."""
    v = sp.sympify(e).xreplace(point)
    return v if v.is_Rational else sp.radsimp(v)  # radsimp of a rational number is that number


def _counterexample(
    domain: Domain,
    a: Any,
    b: Any,
    res_fn: Callable[[Point], list[sp.Expr]],
    rng: random.Random,
    tries: int,
    relation: str,
) -> Certificate | None:
    for _ in range(tries):
        point = domain.sample(rng)
        try:
            vals = res_fn(point)
        except (ZeroDivisionError, ValueError, TypeError):
            continue
        decided = [exact_zero(v) for v in vals]
        if any(d is None for d in decided):
            continue
        if not all(decided):
            k = decided.index(False)
            av, bv = [evaluate(e, point) for e in _flat(a)], [evaluate(e, point) for e in _flat(b)]
            if any(v.has(sp.zoo, sp.nan) for v in av + bv):
                continue
            return Certificate(
                "counterexample",
                f"at the admissible point {_fmt_point(point)}: derived {_short(av)}, candidate {_short(bv)} "
                f"(residual {k} = {vals[k]})",
                {"point": point, "derived": av, "candidate": bv, "relation": relation, "a": a, "b": b},
            )
    return None


def _short(vals: list[sp.Expr]) -> str:
    s = [str(v) for v in vals]
    return s[0] if len(s) == 1 else "(" + ", ".join(s) + ")"


def spot_check(domain: Domain, exprs: Sequence[sp.Expr], rng: random.Random, n: int = 3) -> str:
    """Second witness: the residuals at ``n`` random admissible points, at 50 significant digits.

    Each residual is evaluated at 50 and at 90 digits. For a residual that is zero, both are rounding
    noise of very different sizes; a residual that is the same non-zero number at both precisions
    contradicts the exact certificate it was asked to witness: :class:`WitnessDisagreement` (a bug to
    report, never a verdict). The test is scale-free: entries of size 10^50 do not make noise a finding.
    """
    worst = mpmath.mpf(0)
    done = 0
    syms = sorted(set().union(*[e.free_symbols for e in exprs]) if exprs else set(), key=lambda s: s.name)
    # docstring_limit=0: no docstring, whose str() of each residual cost a third of the lambdify
    fns = [sp.lambdify(syms, e, modules="mpmath", docstring_limit=0) for e in exprs]
    for _ in range(4 * n):
        if done == n:
            break
        point = domain.sample(rng)
        if any(s not in point for s in syms):
            raise ValueError(f"sample point lacks {[s for s in syms if s not in point]}")
        vals = []
        try:
            for dps in (50, 90):
                with mpmath.workdps(dps):
                    args = [mpmath.mpf(point[s].p) / point[s].q for s in syms]
                    vals.append([fn(*args) for fn in fns])
        except (ZeroDivisionError, TypeError, ValueError):
            continue
        lo, hi = vals
        if any(mpmath.isnan(v) or mpmath.isinf(v) for v in lo + hi):
            continue
        for r50, r90 in zip(lo, hi, strict=True):
            if r90 != 0 and abs(r90 - r50) <= abs(r90) / 1000:
                raise WitnessDisagreement(
                    f"the spot check gives the residual {mpmath.nstr(r90, 5)} at 50 and at 90 digits "
                    "against an exact proof"
                )
        worst = max([worst, *(abs(v) for v in lo)])
        done += 1
    if done == 0:
        return "spot check: no admissible point with finite values"
    return f"spot check at {done} random points, 50 digits: max |residual| = {mpmath.nstr(worst, 3)}"


def pair_orderings(relation: str, a: Any, b: Any, labelled: bool) -> list[tuple[str, Any, Any]]:
    """The orderings in which two pairs may be matched, as ``(label, (a1, a2), (b1, b2))``: as labelled
    only, for a labelled pair (the one place that knows the labellings)."""
    (p1, p2), (q1, q2) = a, b
    out = [("as labelled", (p1, p2), (q1, q2))]
    if not labelled:
        out.append(("labels swapped", (p1, p2), (q2, q1)))
    return out


def _member(p: Any) -> str:
    """Pairs of homogeneous points are compared up to scale; pairs of numbers by equality."""
    return Relation.PROPORTIONAL if len(_flat(p)) > 1 else Relation.EQUAL


def refuted(
    relation: str,
    derived: Any,
    candidate: Any,
    domain: Domain,
    *,
    seed: int = 5,
    points: int = 2,
    labelled: bool = False,
) -> bool:
    """Cheap exact test: True if the relation fails at one of a few exact admissible points."""
    rng = random.Random(seed)
    for _ in range(points):
        point = domain.sample(rng)
        try:
            a, b = _at(derived, point), _at(candidate, point)
            if relation == Relation.SAME_PAIR:
                member = _member(a[0])
                ok = False
                for _label, (p1, p2), (r1, r2) in pair_orderings(relation, a, b, labelled):
                    res = residuals(member, p1, r1) + residuals(member, p2, r2)
                    if all(exact_zero(evaluate(e, {})) is not False for e in res):
                        ok = True
                if not ok:
                    return True
            elif any(exact_zero(evaluate(e, {})) is False for e in residuals(relation, a, b)):
                return True
        except (ZeroDivisionError, ValueError, TypeError):
            continue
    return False


def decide(
    relation: str,
    derived: Any,
    candidate: Any,
    domain: Domain,
    *,
    convention: str | None = None,
    budget: float | None = 30.0,
    seed: int = 2001,
    tries: int = 12,
    labelled: bool = False,
    denominators: Sequence[sp.Expr] = (),
    radicands: Sequence[sp.Expr] = (),
) -> Verdict:
    """Decide ``relation`` between ``derived`` and ``candidate`` on ``domain``.

    ``relation`` is ``equal``, ``proportional`` or ``same_pair``; for ``same_pair`` both arguments are
    pairs ``(P1, P2)`` of homogeneous points, compared up to scale, as labelled (``labelled=True``: the
    paper's index is a label fixed by an earlier definition) or in either order (an enumeration).
    Raises :class:`Undefined` when the candidate (or the derived side) is undefined at every admissible
    point tried: such a formula is bad input, never a verdict. ``denominators`` are the candidate's
    denominators as written (before evaluation cancelled any): it is undefined where one vanishes.
    ``radicands``: those of the candidate's square roots as written. A verdict that holds only with a
    square root of a radicand negative on the whole domain (taken by the proof, or written and cancelled
    by evaluation, as in ``sqrt(1 - e**2)**2``), or whose written roots are real at none of the admissible
    points tried, gets its :class:`ComplexReading` and the matching convention.

    >>> from proofs.kernel.domains import PLANE_POINT
    >>> from proofs.kernel.symbols import x, y
    >>> print(decide("equal", (x + y) ** 2, x**2 + 2 * x * y + y**2, PLANE_POINT).verdict)
    holds
    >>> print(decide("equal", (x + y) ** 2, x**2 + y**2, PLANE_POINT).verdict)
    fails
    >>> print(decide("proportional", [x, y], [x * y, y**2], PLANE_POINT).verdict)  # zero vector at y = 0
    holds-generically
    """
    t0 = time.perf_counter()
    rng = random.Random(seed)
    domain = real_domain(domain, derived)
    if relation == Relation.SAME_PAIR:
        for side, name in ((derived, "derived"), (candidate, "candidate")):
            for k in (0, 1):
                _defined_point(domain, side[k], rng, name, () if name == "derived" else denominators)
        verdict = _decide_pair(
            derived, candidate, domain, budget=budget, rng=rng, tries=tries, labelled=labelled
        )
    else:
        _defined_point(domain, derived, rng, "derived")
        _defined_point(domain, candidate, rng, "candidate", denominators)
        verdict = _decide_plain(relation, derived, candidate, domain, budget=budget, rng=rng, tries=tries)
    verdict.convention = convention
    if verdict.verdict in (HOLDS, HOLDS_GENERICALLY):
        if _took_imaginary_root(verdict.certificate) or _imaginary_as_written(domain, radicands):
            verdict.complex_reading, how = ComplexReading.IMAGINARY_ROOT, IMAGINARY_CONVENTION
            if IMAGINARY_NOTE not in verdict.certificate.detail:
                verdict.certificate.detail += IMAGINARY_NOTE
        elif not _real_somewhere(domain, radicands, denominators, random.Random(seed + 1)):
            verdict.complex_reading = ComplexReading.NOT_SHOWN_REAL
            how = NOT_SHOWN_REAL_CONVENTION.format(tries=REAL_POINT_TRIES)
        if verdict.complex_reading is not None:
            verdict.convention = "; ".join(c for c in (convention, how) if c)
        verdict.undefined_where = _not_proven_nonzero(domain, denominators)
    verdict.seconds = time.perf_counter() - t0
    verdict.inputs = (relation, derived, candidate, domain)
    return verdict


def _took_imaginary_root(cert: Certificate) -> bool:
    """True if the proof (or a part of a pair's proof) took a square root of a negative radicand."""
    parts = cert.data.get("parts", ())
    return bool(cert.data.get("imaginary")) or any(_took_imaginary_root(c) for c in parts)


def _imaginary_as_written(domain: Domain, radicands: Sequence[sp.Expr]) -> bool:
    """True if one of the written radicands is proven negative on the whole domain (its root imaginary).

    Decided as the proofs decide it (:meth:`Algebraiser.sqrt`: every factor's sign known, their product
    negative); a radicand of unknown sign is not imaginary everywhere, and one the algebraiser cannot
    rewrite is left to the proof.
    """
    alg = Algebraiser(domain)  # its flag, once set, stays set: one for all the radicands
    for r in radicands:
        try:
            # unevaluated: sympy would turn sqrt(-e) of a positive e into I*sqrt(e) before the sign is read
            alg.rewrite(sp.Pow(r, sp.S.Half, evaluate=False))
        except (Unsupported, sp.PolynomialError, ValueError, TypeError):
            continue
        if alg.imaginary:
            return True
    return False


def _real_somewhere(
    domain: Domain, radicands: Sequence[sp.Expr], denominators: Sequence[sp.Expr], rng: random.Random
) -> bool:
    """True if at one of :data:`REAL_POINT_TRIES` admissible points every written radicand is >= 0 and no
    written denominator vanishes (decided exactly): there the formula is a real number."""
    if not radicands:
        return True
    for _ in range(REAL_POINT_TRIES):
        point = domain.sample(rng)
        if not in_real_domain(radicands, point):
            continue
        try:
            if all(exact_zero(evaluate(d, point)) is False for d in denominators):
                return True
        except (ZeroDivisionError, ValueError, TypeError):
            continue
    return False


def _not_proven_nonzero(domain: Domain, denominators: Sequence[sp.Expr]) -> list[sp.Expr]:
    """The factors of the denominators that :meth:`Algebraiser.nonzero` does not prove non-zero."""
    alg = Algebraiser(domain)
    out: list[sp.Expr] = []
    for d in denominators:
        num = sp.fraction(sp.together(sp.sympify(d)))[0]  # its own denominators are written ones too
        try:
            factors = [f for f, _ in sp.factor_list(num)[1]]
        except sp.PolynomialError:  # PolificationFailed included
            factors = [num]
        out += [f for f in factors if f not in out and not alg.nonzero(f)]
    return out


def _finite(values: Sequence[sp.Expr]) -> bool:
    return not any(v.has(sp.zoo, sp.nan, sp.oo, -sp.oo) for v in values)


def _defined_point(
    domain: Domain,
    side: Any,
    rng: random.Random,
    name: str,
    denominators: Sequence[sp.Expr] = (),
    tries: int = 12,
) -> Point:
    """An exact admissible point where every entry of ``side`` is defined (no denominator vanishes, those
    given as written included)."""
    entries = _flat(side)
    for _ in range(tries):
        point = domain.sample(rng)
        try:
            vals = [evaluate(e, point) for e in entries]
            dens = [evaluate(d, point) for d in denominators]
        except (ZeroDivisionError, ValueError, TypeError):
            continue
        if _finite(vals) and _finite(dens) and all(exact_zero(d) is False for d in dens):
            return point
    raise Undefined(
        f"the {name} side is undefined (a denominator vanishes) at each of {tries} admissible points tried"
    )


def _nondegenerate(domain: Domain, vec: Any, rng: random.Random) -> bool:
    """True if the homogeneous vector is non-zero at some exact admissible point."""
    for _ in range(6):
        point = domain.sample(rng)
        vals = [exact_zero(evaluate(e, point)) for e in _flat(vec)]
        if any(v is False for v in vals):
            return True
    return False


def _is_zero_vector(vec: Any, point: Point) -> bool | None:
    """True if every entry is exactly 0 at ``point``, False if one is exactly non-zero, None if undecided."""
    try:
        vals = [evaluate(e, point) for e in _flat(vec)]
    except (ZeroDivisionError, ValueError, TypeError):
        return None
    if not _finite(vals):
        return None
    zs = [exact_zero(v) for v in vals]
    if any(z is False for z in zs):
        return False
    return True if all(zs) else None


def scale_factor(domain: Domain, a: Any, b: Any, rng: random.Random) -> tuple[bool, str, Point | None]:
    """Is the candidate ``b`` = k ``a`` with k proven non-zero on the domain?

    Returns ``(proven, detail, point)``: when not proven, ``detail`` names the exceptional set (the factors
    of k not proven non-zero) and ``point`` is an exact admissible point on it where the candidate is the
    zero vector while the derived one is not (None if none was found).
    """
    alg = algebraiser_for(domain, a)

    def common_factors(vec: Any) -> set[sp.Expr]:
        """Irreducible factors shared by the numerators of every non-zero entry: the vector vanishes on
        their zero sets (the zero vector is not a projective point)."""
        g = None
        for e in _flat(vec):
            # no normal form here: reducing n_z^2 to 1 - n_x^2 - n_y^2 would hide a factor n_z
            n, _ = sp.fraction(sp.together(alg.rewrite(e)))
            n = sp.expand(n)
            if n != 0:
                g = n if g is None else sp.gcd(g, n)
        if g is None:
            return set()
        return {sp.expand(f_) for f_, _ in sp.factor_list(g)[1]}

    try:
        mine, theirs = common_factors(b), common_factors(a)
    except Unsupported as exc:
        return False, f"the scale factor could not be put in polynomial form ({exc})", None
    # a factor the derived vector shares vanishes there too: that is the quantity's own degeneracy
    unknown = sorted(
        (f_ for f_ in mine if not alg.nonzero(f_) and f_ not in theirs and sp.expand(-f_) not in theirs),
        key=sp.default_sort_key,
    )
    back = {
        a_.symbol: (sp.Abs(a_.abs_of) if a_.abs_of is not None else sp.sqrt(a_.radicand)) for a_ in alg.aux
    }
    if not unknown:
        return True, "", None
    where = " or ".join(f"{sp.sstr(f_.xreplace(back))} = 0" for f_ in unknown)
    detail = f"the scale factor is not proven non-zero on the domain: exceptional set {where}"

    def degenerate(point: Point | None) -> bool:
        return (
            point is not None
            and domain.contains(point)
            and _is_zero_vector(b, point) is True
            and _is_zero_vector(a, point) is False
        )

    for _ in range(12):
        point = domain.sample(rng)
        if degenerate(point):
            return False, detail, point
    base = set(domain.order)
    for f_ in unknown:
        if f_.free_symbols - base:
            continue
        for s in sorted(f_.free_symbols, key=lambda t: t.name):
            if sp.degree(f_, s) != 1:
                continue
            for _ in range(6):
                start = domain.sample(rng)
                others = {t: start[t] for t in f_.free_symbols if t != s}
                val = sp.solve(f_.xreplace(others), s)
                if len(val) != 1 or not val[0].is_Rational:
                    continue
                if domain.pinned is None:
                    break
                point = domain.pinned(rng, {**others, s: val[0]})
                if degenerate(point):
                    return False, detail, point
    return False, detail, None


def _rational_values(sides: Sequence[Any], point: Point) -> list[Any] | None:
    """The entries of each side at ``point``, if all are rational numbers (else None)."""
    out = []
    try:
        for side in sides:
            vals = [sp.sympify(e).xreplace(point) for e in _flat(side)]
            if not all(v.is_Rational for v in vals):
                return None
            out.append(vals)
    except Exception:  # noqa: BLE001 - not decided here: the reduction decides, as without this test
        return None
    return out


def _members_refuted(relation: str, a: Any, b: Any, domain: Domain) -> dict[tuple[str, int], bool]:
    """For each labelling and member of a pair: True if a residual of the member is a non-zero rational
    number at one exact admissible point (drawn from a generator of its own: the decision's draws are not
    touched). Then no ideal reduction can prove that member: every side relation vanishes at an
    admissible point (with the principal roots), so a reduced numerator would too. Only rational values
    are read (the samplers make the usual roots rational): deciding an algebraic number would cost more
    than the reduction it saves."""
    (p1, p2), (q1, q2) = a, b
    try:
        point = domain.sample(random.Random(7919))
    except Exception:  # noqa: BLE001
        return {}
    vals = _rational_values([p1, p2, q1, q2], point)
    if vals is None:
        return {}
    P1, P2, Q1, Q2 = vals
    member = _member(p1)
    out = {}
    for label, _, (r1, r2) in pair_orderings(relation, (P1, P2), (Q1, Q2), labelled=False):
        for k, (x, y) in enumerate(((P1, r1), (P2, r2))):
            out[(label, k)] = any(sp.sympify(e) != 0 for e in residuals(member, x, y))
    return out


def _decide_plain(
    relation: str,
    a: Any,
    b: Any,
    domain: Domain,
    *,
    budget: float | None,
    rng: random.Random,
    tries: int,
    refuted: bool = False,
) -> Verdict:
    """``refuted`` (a pair's member known not to reduce, :func:`_members_refuted`): the ideal reduction,
    which cannot succeed, is skipped; the verdict and the draws from ``rng`` are those of its failure."""
    res = residuals(relation, a, b)
    if relation == Relation.PROPORTIONAL:
        for side, name in ((a, "derived"), (b, "candidate")):
            if not _nondegenerate(domain, side, rng):
                return Verdict(
                    UNPROVEN,
                    Certificate("none", f"the {name} vector vanishes at every sampled point"),
                    relation,
                )
    cert: Certificate | None = None
    note = ""
    try:
        if refuted and not tries:
            raise _Refuted
        with time_budget(budget):
            cert = _ideal_reduction(domain, res, a)
    except _Refuted:
        pass
    except Budget as exc:
        note = f"ideal reduction stopped: {exc}"
    except Unsupported as exc:
        note = f"ideal reduction not applicable: {exc}"
    if cert is not None:
        witness = spot_check(domain, res, rng)
        if relation == Relation.PROPORTIONAL:
            proven, detail, point = scale_factor(domain, a, b, rng)
            if not proven:
                cert.detail += f"; {detail}"
                if point is not None:
                    cert.data["degenerate_point"] = point
                    cert.detail += (
                        f"; at the admissible point {_fmt_point(point)} the candidate is the zero vector"
                    )
                else:
                    cert.detail += "; no admissible point on it was found"
                return Verdict(HOLDS_GENERICALLY, cert, relation, witness=witness)
        return Verdict(HOLDS, cert, relation, witness=witness)

    def res_at(point: Point) -> list[sp.Expr]:
        return [evaluate(e, point) for e in residuals(relation, _at(a, point), _at(b, point))]

    ce = _counterexample(domain, a, b, res_at, rng, tries, relation)
    if ce is not None:
        return Verdict(FAILS, ce, relation)
    detail = "no reduction to zero and no exact counterexample found" + (f"; {note}" if note else "")
    return Verdict(UNPROVEN, Certificate("none", detail), relation)


def _at(v: Any, point: Point) -> Any:
    if isinstance(v, list | tuple):
        return type(v)(_at(e, point) for e in v)
    if isinstance(v, sp.MatrixBase):
        return v.xreplace(point)
    return sp.sympify(v).xreplace(point)


def _decide_pair(
    a: Any,
    b: Any,
    domain: Domain,
    *,
    budget: float | None,
    rng: random.Random,
    tries: int,
    labelled: bool = False,
) -> Verdict:
    (p1, p2), (q1, q2) = a, b
    member = _member(p1)
    swapped_only = False
    refuted = _members_refuted(Relation.SAME_PAIR, a, b, domain)
    for label, _, (r1, r2) in pair_orderings(Relation.SAME_PAIR, a, b, labelled=False):
        k1, k2 = refuted.get((label, 0), False), refuted.get((label, 1), False)
        v1 = _decide_plain(member, p1, r1, domain, budget=budget, rng=rng, tries=0, refuted=k1)
        v2 = _decide_plain(member, p2, r2, domain, budget=budget, rng=rng, tries=0, refuted=k2)
        if v1.verdict in (HOLDS, HOLDS_GENERICALLY) and v2.verdict in (HOLDS, HOLDS_GENERICALLY):
            if labelled and label == "labels swapped":
                swapped_only = True
                break
            generic = HOLDS_GENERICALLY in (v1.verdict, v2.verdict)
            cert = Certificate(
                "ideal-reduction",
                f"pair equal {label}: first point: {v1.certificate.detail}; "
                f"second point: {v2.certificate.detail}",
                {"parts": [v1.certificate, v2.certificate], "labelling": label},
            )
            return Verdict(
                HOLDS_GENERICALLY if generic else HOLDS,
                cert,
                Relation.SAME_PAIR,
                labelling=label,
                witness=v1.witness,
            )

    def pair_res(point: Point) -> list[sp.Expr]:
        # non-zero iff no admissible labelling matches at this point
        P = tuple(_at(v, point) for v in (p1, p2))
        Qs = tuple(_at(v, point) for v in (q1, q2))
        for _label, (P1, P2), (R1, R2) in pair_orderings(Relation.SAME_PAIR, P, Qs, labelled):
            res = [evaluate(e, point) for e in residuals(member, P1, R1) + residuals(member, P2, R2)]
            zs = [exact_zero(e) for e in res]
            if any(z is None for z in zs):
                raise ValueError("undecided")
            if all(zs):
                return [sp.S.Zero]
        return [sp.S.One]

    ce = _counterexample(domain, [p1, p2], [q1, q2], pair_res, rng, tries, Relation.SAME_PAIR)
    if ce is not None:
        ce.data["labelled"] = labelled
        if swapped_only:
            ce.detail = (
                "labels swapped: the pair matches only with its labels exchanged (the paper's index is a "
                "label); as labelled it differs " + ce.detail
            )
            return Verdict(FAILS, ce, Relation.SAME_PAIR, labelling="labels swapped")
        ce.detail = (
            "the pair as labelled does not match " if labelled else "neither labelling matches "
        ) + ce.detail
        return Verdict(FAILS, ce, Relation.SAME_PAIR)
    return Verdict(
        UNPROVEN, Certificate("none", "no labelling reduces to zero; no counterexample"), Relation.SAME_PAIR
    )


# --------------------------------------------------------------------------------------------------
# Independent re-check of certificates
# --------------------------------------------------------------------------------------------------


def recheck(cert: Certificate, domain: Domain | None = None) -> bool:
    """Re-verify a certificate by elementary means (expansion and exact substitution only).

    * ideal-reduction: each aux relation vanishes when the aux symbol is replaced by its square root;
      the rewritten residual equals the original when aux symbols are replaced back (checked exactly at
      random rational points); and ``numerator == sum(q_i * g_i)`` expands to zero.
    * counterexample: the point satisfies the domain's relations, and the two sides differ there.
    """
    if cert.kind == "ideal-reduction" and "parts" in cert.data:
        return all(recheck(c, domain) for c in cert.data["parts"])
    if cert.kind == "ideal-reduction":
        d = cert.data
        for sym, radicand in d["aux"]:
            rel = next(g for g in d["relations"] if g.has(sym))
            if sp.expand(sp.together(rel.xreplace({sym: sp.sqrt(radicand)}))) != 0:
                return False
        if d["groebner"]:
            G = sp.groebner(
                d["relations"],
                *sorted(set().union(*[g.free_symbols for g in d["relations"]]), key=str),
                order="lex",
            )
            if not all(G.contains(g) for g in d["basis"]):
                return False
        elif [sp.expand(g) for g in d["basis"]] != [sp.expand(g) for g in d["relations"]]:
            return False
        for num, qs in zip(d["numerators"], d["cofactors"], strict=True):
            if sp.expand(num - sum(q * g for q, g in zip(qs, d["basis"], strict=False))) != 0:
                return False
        for orig, rew, num in zip(d["residuals"], d["rewritten"], d["numerators"], strict=True):
            n2, _ = sp.fraction(sp.together(rew))
            if sp.expand(n2 - num) != 0:
                return False
            back = rew.xreplace({s: sp.sqrt(r) for s, r in d["aux"]})
            if domain is not None:
                rng = random.Random(7)
                for _ in range(2):
                    pt = domain.sample(rng)
                    diff = evaluate(back - orig, pt)
                    z = exact_zero(diff)
                    if z is False:
                        return False
        return True
    if cert.kind == "counterexample":
        d = cert.data
        point = d["point"]
        if domain is not None:
            for g in domain.relations:
                if sp.expand(g.xreplace(point)) != 0:
                    return False
        a, b = _at(d["a"], point), _at(d["b"], point)
        if d["relation"] == Relation.SAME_PAIR:
            member = _member(a[0])
            for _label, (p1, p2), (r1, r2) in pair_orderings(
                Relation.SAME_PAIR, a, b, bool(d.get("labelled"))
            ):
                res = residuals(member, p1, r1) + residuals(member, p2, r2)
                if all(exact_zero(evaluate(e, {})) is not False for e in res):
                    return False
            return True
        res = residuals(d["relation"], a, b)
        return any(exact_zero(evaluate(e, {})) is False for e in res)
    return False
