"""An independent re-check of the engine's certificates.

This module imports nothing of the engine's decision code (no ``proofs.kernel.engine``,
``proofs.errata.checker``,
``proofs.errata.catalog``, ``proofs.kernel.registry``): it reads verdicts and domains duck-typed, recomputes
what it can
from the two sides of the relation and from the domain object, and trusts the certificate only for what
is hard to find and easy to check (the cofactors, the choice of auxiliary symbols).

``recheck(relation, derived, candidate, domain, verdict) -> Recheck`` re-checks one verdict;
``recheck_verdict(verdict)`` reads the sides from ``verdict.inputs`` (set by ``decide``).

An ideal-reduction certificate (``holds``, ``holds-generically``) passes six checks, in this order; the
first one that fails names itself in ``Recheck.reason``:

1. **residuals**: recomputed here from the two sides (entry-wise differences for ``equal``; every 2x2
   minor ``u_i v_j - u_j v_i`` for ``proportional``; member by member, with the stated labelling, for
   ``same_pair``) and required to equal the certificate's, exactly (structurally; else ``cancel`` of the
   difference when no radical occurs; else structurally after ``expand``). For ``proportional`` neither
   side may vanish at every evaluation point of check 4 (all minors of a zero vector vanish).
2. **side relations**: each auxiliary relation is rebuilt as ``a^2 den - num`` from its declared radicand
   ``num/den``; the domain's relations are taken from the domain object; the certificate's relations must
   be exactly this rebuilt set (a relation outside it, e.g. a false ``-4 epsilon^3 = 0``, is rejected).
   Auxiliary symbols must be fresh and distinct, a radicand may use only the domain's symbols and earlier
   auxiliary symbols, and its denominator must not vanish at the evaluation points.
3. **roots**: every auxiliary symbol stands for a root that occurs in the recomputed residuals or in the
   two sides they are made of (the engine names the derived side's roots first; sympy may cancel one
   from a residual): either it is one of the domain's declared radicals, or every non-constant
   irreducible factor of its radicand's numerator and denominator is, up to sign, an irreducible factor
   of the numerator or denominator of a square-root radicand or of an ``Abs`` argument occurring there,
   taken as it is or after reduction modulo the domain's relations (multiplicities and constant factors
   are not constrained).
   A nested root (a radicand with auxiliary symbols; the engine leaves such claims unproven) is rejected.
4. **rewriting**: with every auxiliary symbol replaced by the principal square root of its radicand, each
   rewritten residual equals the recomputed residual: structurally when it can, else at ``POINTS`` exact
   admissible points of the domain's sampler (rational points; each checked against the domain's
   relations and hypotheses), zero decided exactly (``expand`` to 0, or the minimal polynomial of the
   algebraic number equals ``X``, within a time bound). The rewritten residual must be finite there (its
   denominator does not vanish on the domain). The certificate's numerator must equal the numerator of
   the rewritten residual after ``together``, exactly.
5. **basis**: without Groebner basis it must be the rebuilt relations; with one, the reduced lex Groebner
   basis of the rebuilt relations is recomputed here (python-flint's Buchberger, sympy's ``groebner`` only
   if flint's size limits are hit) and the certificate's basis must equal it as a set of monic
   polynomials.
6. **cofactors**: in python-flint's exact multivariate polynomials over Q (not sympy's),
   ``numerator - sum_i q_i g_i == 0`` for every numerator; a cofactor that is not a polynomial over Q in
   the symbols is rejected.

A counterexample (``fails``) passes when its point is exact (rational), lies on the domain (the domain's
relations vanish exactly, its stated positivity hypotheses and the symbols' sign assumptions hold, and
``domain.contains(point)`` when the domain has it), and the residuals recomputed here from the two sides
evaluated exactly at the point have at least one that is decided non-zero. For ``same_pair`` neither
labelling may match there (both labellings have a residual decided non-zero); a certificate marked
``labelled`` (an ordered pair) needs only the as-labelled comparison to fail.

Check 4 is evaluation at points, not a proof of the rewriting; the points are exact and the decision is
exact, so a wrong rewriting passes only if the two sides agree at every one of those points.
"""

from __future__ import annotations

import contextlib
import random
import signal
import threading
import time
from collections.abc import Iterator
from dataclasses import dataclass
from typing import Any

import flint
import sympy as sp
from sympy.polys.polyerrors import CoercionFailed, GeneratorsNeeded, PolynomialError

#: Verdicts whose certificate is an ideal reduction / a counterexample.
HOLDS_LIKE = ("holds", "holds-generically")
FAILS = "fails"
#: Exact admissible points at which check 4 compares the rewriting with the residual (and the tries).
POINTS, TRIES = 3, 12
#: Seconds for one exact zero decision (minimal polynomial), and for a whole certificate.
ZERO_SECONDS, CERT_SECONDS = 5.0, 120.0
#: python-flint's Buchberger limits (basis length, terms of a polynomial, coefficient bits).
FLINT_LIMITS = (200, 20000, 4096)

Point = dict[sp.Symbol, sp.Rational]


@dataclass(frozen=True)
class Recheck:
    ok: bool
    reason: str


class Reject(Exception):
    """A check failed; the message starts with the check's name."""


class _Timeout(Exception):
    pass


_DEADLINES: list[float] = []  # the nested time bounds in force (monotonic clock), innermost last


def _raise_timeout(signum: int, frame: Any) -> None:
    raise _Timeout


@contextlib.contextmanager
def _time_bound(seconds: float) -> Iterator[None]:
    """Raise ``_Timeout`` after ``seconds``; bounds nest (an inner one never outlives an outer one).

    SIGALRM on the main thread only; no bound elsewhere, or when someone else's alarm handler is installed.
    """
    if threading.current_thread() is not threading.main_thread() or (
        not _DEADLINES
        and signal.getsignal(signal.SIGALRM) not in (signal.SIG_DFL, None, signal.default_int_handler)
    ):
        yield
        return
    now = time.monotonic()
    deadline = min([now + seconds, *_DEADLINES[-1:]])
    old = signal.signal(signal.SIGALRM, _raise_timeout) if not _DEADLINES else None
    _DEADLINES.append(deadline)
    signal.setitimer(signal.ITIMER_REAL, max(deadline - now, 1e-4))
    try:
        yield
    finally:
        _DEADLINES.pop()
        if _DEADLINES:  # the outer bound again (fires at once if it has passed meanwhile)
            signal.setitimer(signal.ITIMER_REAL, max(_DEADLINES[-1] - time.monotonic(), 1e-4))
        else:
            signal.setitimer(signal.ITIMER_REAL, 0)
            signal.signal(signal.SIGALRM, old)


# --------------------------------------------------------------------------------------------------
# Residuals, recomputed
# --------------------------------------------------------------------------------------------------


def flat(v: Any) -> list[sp.Expr]:
    """The entries of a value: a Matrix's entries in order, lists and tuples flattened, else itself."""
    if isinstance(v, sp.MatrixBase):
        return [sp.sympify(e) for e in v]
    if isinstance(v, list | tuple):
        return [e for item in v for e in flat(item)]
    return [sp.sympify(v)]


def residuals(relation: str, a: Any, b: Any) -> list[sp.Expr]:
    """Scalars that all vanish iff ``relation`` (``equal`` or ``proportional``) holds between a and b."""
    u, v = flat(a), flat(b)
    if len(u) != len(v):
        raise Reject(f"residuals: the sides have {len(u)} and {len(v)} entries")
    if relation == "equal":
        return [ui - vi for ui, vi in zip(u, v, strict=True)]
    if relation == "proportional":
        return [u[i] * v[j] - u[j] * v[i] for i in range(len(u)) for j in range(i + 1, len(u))]
    raise Reject(f"residuals: unknown relation {relation!r}")


def member_relation(p: Any) -> str:
    """How the members of a pair are compared: vectors up to scale, numbers by equality."""
    return "proportional" if len(flat(p)) > 1 else "equal"


def _has_radical(e: sp.Expr) -> bool:
    return any(
        isinstance(n, sp.Abs) or (isinstance(n, sp.Pow) and not sp.sympify(n.exp).is_Integer)
        for n in sp.preorder_traversal(e)
    )


def _same(x: Any, y: Any) -> bool:
    """Exact equality of two expressions (rational algebra, or structure when radicals occur)."""
    x, y = sp.sympify(x), sp.sympify(y)
    if x == y:
        return True
    if _has_radical(x) or _has_radical(y):
        return sp.expand(x) == sp.expand(y)
    return sp.cancel(x - y) == 0


# --------------------------------------------------------------------------------------------------
# Exact values at points
# --------------------------------------------------------------------------------------------------


def exact_zero(value: Any) -> bool | None:
    """Is the algebraic number ``value`` zero? ``None``: not decided (not a finite number, or out of time)."""
    value = sp.sympify(value)
    if value.has(sp.zoo, sp.nan, sp.oo, -sp.oo) or value.free_symbols or value.has(sp.Float):
        return None
    if value.is_Rational:
        return value == 0
    try:
        with _time_bound(ZERO_SECONDS):
            v = sp.expand(sp.radsimp(value))
            if v.is_Rational:
                return v == 0
            X = sp.Dummy("X")
            return sp.minimal_polynomial(v, X) == X
    except (_Timeout, NotImplementedError, sp.PolynomialError, ValueError):
        return None


def _value(e: Any, point: Point) -> sp.Expr:
    v = sp.sympify(e).xreplace(point)
    return v if v.is_Rational else sp.radsimp(v)  # a rational number is its own radsimp


def _finite(v: sp.Expr) -> bool:
    return not v.has(sp.zoo, sp.nan, sp.oo, -sp.oo) and not v.free_symbols


def on_domain(domain: Any, point: Point) -> str | None:
    """Why ``point`` is not an exact admissible point of ``domain`` (None: it is)."""
    for k, v in point.items():
        if not isinstance(k, sp.Symbol) or not isinstance(v, sp.Rational):
            return f"{k} = {v} is not an exact rational coordinate"
        if (k.is_positive and not v > 0) or (k.is_nonnegative and not v >= 0) or (k.is_nonzero and v == 0):
            return f"{k} = {v} violates the symbol's sign assumption"
    missing = [s for s in domain.order if s not in point]
    if missing:
        return f"no value for {', '.join(map(str, missing))}"
    for g in domain.relations:
        if sp.expand(sp.sympify(g).xreplace(point)) != 0:
            return f"the domain relation {g} = 0 does not hold"
    for h in getattr(domain, "positive", ()):
        val = sp.sympify(h).xreplace(point)
        if not (val.is_Rational and val > 0):
            return f"the domain hypothesis {h} > 0 does not hold"
    contains = getattr(domain, "contains", None)
    if callable(contains) and not contains(point):
        return "domain.contains(point) is False"
    return None


def _points(domain: Any, seed: int, n: int) -> list[Point]:
    """``n`` exact admissible points from the domain's sampler, each checked on the domain."""
    rng = random.Random(seed)
    out = []
    for _ in range(n):
        pt = domain.sample(rng)
        why = on_domain(domain, pt)
        if why:
            raise Reject(f"rewriting: the domain's sampler gave a point off the domain: {why}")
        out.append(pt)
    return out


# --------------------------------------------------------------------------------------------------
# Polynomials in python-flint
# --------------------------------------------------------------------------------------------------


class _Flint:
    """Conversion of sympy polynomials in fixed generators to fmpq_mpoly (lex, generators in order)."""

    def __init__(self, gens: list[sp.Symbol]):
        self.gens = list(gens)
        self.ctx = flint.fmpq_mpoly_ctx.get(tuple(f"v{i}" for i in range(len(gens))) or ("v0",), "lex")

    def poly(self, e: Any, what: str) -> flint.fmpq_mpoly:
        e = sp.sympify(e)
        if not self.gens:
            if not e.is_Rational:
                raise Reject(f"cofactors: {what} is not a rational number: {e}")
            return self.ctx.from_dict({(0,): flint.fmpq(int(e.p), int(e.q))}) if e else self.ctx.from_dict({})
        try:
            P = sp.Poly(e, *self.gens, domain=sp.QQ)
        except (PolynomialError, CoercionFailed, GeneratorsNeeded) as exc:
            raise Reject(f"cofactors: {what} is not a polynomial over Q in {self.gens}: {exc}") from None
        terms = {}
        for monom, c in P.terms():
            terms[tuple(int(k) for k in monom)] = flint.fmpq(int(c.numerator), int(c.denominator))
        return self.ctx.from_dict(terms)


def _gens(*exprs: Any, first: list[sp.Symbol] | None = None) -> list[sp.Symbol]:
    syms: set[sp.Symbol] = set()
    for e in exprs:
        syms |= sp.sympify(e).free_symbols
    head = [s for s in (first or []) if s in syms]
    return head + sorted(syms - set(head), key=lambda s: (s.name, str(s.assumptions0)))


def _monic_key(p: flint.fmpq_mpoly) -> frozenset:
    """A polynomial up to a non-zero constant factor, as a hashable key (its monic terms)."""
    if p.is_zero():
        return frozenset()
    lc = p.leading_coefficient()
    return frozenset((tuple(m), c / lc) for m, c in zip(p.monoms(), p.coeffs(), strict=True))


def groebner_basis(relations: list[sp.Expr], gens: list[sp.Symbol]) -> list[sp.Expr]:
    """Reduced lex Groebner basis (python-flint's Buchberger over Z, then autoreduction), as sympy exprs.

    Falls back to sympy's ``groebner`` when flint's size limits are hit (or flint has no Buchberger).
    """
    if not relations:
        return []
    if not hasattr(flint.fmpz_mpoly_vec, "buchberger_naive"):  # an older python-flint
        return list(sp.groebner(relations, *gens, order="lex").exprs)
    F = _Flint(gens)
    zctx = flint.fmpz_mpoly_ctx.get(F.ctx.names(), "lex")
    vec = []
    for g in relations:
        P = sp.Poly(g, *gens, domain=sp.QQ)
        den = sp.ilcm(*[c.denominator for c in P.coeffs()]) if P.coeffs() else 1
        P = P * den
        vec.append(zctx.from_dict({tuple(m): int(c) for m, c in P.terms()}))
    basis, done = flint.fmpz_mpoly_vec(vec, zctx).buchberger_naive(limits=FLINT_LIMITS)
    if not done:
        return list(sp.groebner(relations, *gens, order="lex").exprs)
    reduced = basis.autoreduction(groebner=True)
    out = []
    for k in range(len(reduced)):
        p = reduced[k]
        if p.is_zero():
            continue
        out.append(
            sp.Add(
                *[
                    sp.Integer(int(c)) * sp.Mul(*[s**e for s, e in zip(gens, m, strict=True)])
                    for m, c in zip(p.monoms(), p.coeffs(), strict=True)
                ]
            )
        )
    return out


# --------------------------------------------------------------------------------------------------
# Roots occurring in the residuals (check 3)
# --------------------------------------------------------------------------------------------------


def _canon(f: sp.Expr, gens: list[sp.Symbol]) -> sp.Expr | None:
    """f up to a constant factor (sign included): its primitive part with a positive lex leading term."""
    f = sp.expand(f)
    if f.is_number:
        return None
    P = sp.Poly(f, *_gens(f, first=gens))
    _, prim = P.primitive()
    if prim.LC() < 0:
        prim = -prim
    return prim.as_expr()


#: :meth:`_Roots._factor_keys` by (expression, domain relations, domain order)
_FACTOR_KEYS: dict[tuple[Any, ...], frozenset[sp.Expr]] = {}


class _Roots:
    """The radicands of the square roots and the arguments of the |.| occurring in some expressions."""

    def __init__(self, exprs: list[sp.Expr], domain: Any):
        self.domain = domain
        self.order = list(domain.order)
        self.bases: list[sp.Expr] = []
        for e in exprs:
            for n in sp.preorder_traversal(e):
                if isinstance(n, sp.Pow) and sp.sympify(n.exp).is_Rational and n.exp.q == 2:
                    self.bases.append(n.base)
                elif isinstance(n, sp.Abs):
                    arg = n.args[0]
                    self.bases.append(sp.cancel(arg / sp.I) if arg.has(sp.I) else arg)
        self.factors: set[sp.Expr] = set()
        for b in dict.fromkeys(self.bases):  # a radicand occurs in the residual and in the sides: once
            if _has_radical(b):
                continue
            self.factors |= self._factor_keys(b)

    def _nf(self, e: sp.Expr) -> sp.Expr:
        rels = list(self.domain.relations)
        e = sp.expand(e)
        if not rels or e == 0:
            return e
        gens = _gens(e, *rels, first=self.order)
        return sp.expand(sp.reduced(e, rels, *gens, order="lex")[1])

    def _factor_keys(self, e: sp.Expr) -> frozenset[sp.Expr]:
        """The canonical irreducible factors of ``e``'s numerator and denominator, as they are and modulo
        the domain's relations. A function of ``e``, the domain's relations and its order alone, so it is
        kept per process (:data:`_FACTOR_KEYS`): a pair's two members, and the certificates of one
        quantity, share their roots."""
        key = (e, tuple(self.domain.relations), tuple(self.order))
        hit = _FACTOR_KEYS.get(key)
        if hit is not None:
            return hit
        keys: set[sp.Expr] = set()
        num, den = sp.fraction(sp.together(e))
        for poly in (num, den, self._nf(num), self._nf(den)):
            for fac, _ in sp.factor_list(poly)[1]:
                k = _canon(fac, self.order)
                if k is not None:
                    keys.add(k)
        if len(_FACTOR_KEYS) >= 4096:
            _FACTOR_KEYS.clear()
        out = _FACTOR_KEYS[key] = frozenset(keys)
        return out

    def explains(self, radicand: sp.Expr) -> str | None:
        """None if every non-constant factor of ``radicand`` is a factor of a root's radicand (see module)."""
        num, den = sp.fraction(sp.together(radicand))
        for poly in (num, den):
            for fac, _ in sp.factor_list(sp.expand(poly))[1]:
                k = _canon(fac, self.order)
                if k is None or k in self.factors:
                    continue
                # modulo the domain's relations
                if (
                    all(
                        _canon(f2, self.order) is None or _canon(f2, self.order) in self.factors
                        for f2, _ in sp.factor_list(self._nf(fac))[1]
                    )
                    and self._nf(fac) != 0
                ):
                    continue
                return f"the factor {fac} of the radicand {radicand} occurs in no root of the residuals"
        return None


# --------------------------------------------------------------------------------------------------
# Ideal reductions
# --------------------------------------------------------------------------------------------------


def _check_reduction(relation: str, a: Any, b: Any, domain: Any, data: dict[str, Any], seed: int) -> str:
    """Checks 1-6 for one relation (``equal`` / ``proportional``) and one certificate's data."""
    try:
        res_c = list(data["residuals"])
        rewritten = list(data["rewritten"])
        numerators = list(data["numerators"])
        relations_c = list(data["relations"])
        basis = list(data["basis"])
        cofactors = [list(q) for q in data["cofactors"]]
        aux = [(s, sp.sympify(r)) for s, r in data["aux"]]
        groebner = bool(data.get("groebner", False))
    except (KeyError, TypeError, ValueError) as exc:
        raise Reject(f"certificate: malformed ideal-reduction data ({exc!r})") from None

    # 1. residuals
    res = residuals(relation, a, b)
    if len(res_c) != len(res):
        raise Reject(f"residuals: the certificate has {len(res_c)}, the sides give {len(res)}")
    for k, (mine, theirs) in enumerate(zip(res, res_c, strict=True)):
        if not _same(mine, theirs):
            raise Reject(f"residuals: residual {k} is not the one recomputed from the two sides")
    if not (len(rewritten) == len(numerators) == len(cofactors) == len(res)):
        raise Reject("certificate: residuals, rewritten forms, numerators and cofactors differ in number")

    # 2. side relations, rebuilt
    base_syms = set(domain.order)
    for e in flat(a) + flat(b):
        base_syms |= e.free_symbols
    rad_syms = {s for s, _ in getattr(domain, "radicals", ())}
    declared_radicals = {(s, sp.expand(r)) for s, r in getattr(domain, "radicals", ())}
    seen: list[sp.Symbol] = []
    rebuilt: list[sp.Expr] = []
    for sym, rad in aux:
        if not isinstance(sym, sp.Symbol) or sym in seen:
            raise Reject(f"side relations: auxiliary symbol {sym} is not a fresh symbol")
        if sym in base_syms and sym not in rad_syms:
            raise Reject(f"side relations: auxiliary symbol {sym} is a symbol of the claim")
        if sym in rad_syms and (sym, sp.expand(rad)) not in declared_radicals:
            raise Reject(f"side relations: {sym} is the domain's radical, with another radicand than {rad}")
        if not rad.free_symbols <= base_syms | set(seen) | rad_syms:
            raise Reject(f"side relations: the radicand of {sym} uses unknown symbols")
        if rad.has(sp.zoo, sp.nan, sp.oo, -sp.oo, sp.I):
            raise Reject(f"side relations: the radicand of {sym} is not a real rational function")
        num, den = sp.fraction(sp.together(rad))
        rebuilt.append(sp.expand(sym**2 * den - num))
        seen.append(sym)
    rebuilt += [sp.expand(g) for g in domain.relations]
    rebuilt_set = set(rebuilt)
    if len(relations_c) != len(rebuilt) or {sp.expand(g) for g in relations_c} != rebuilt_set:
        extra = [g for g in relations_c if sp.expand(g) not in rebuilt_set]
        raise Reject(
            "side relations: the certificate's relations are not exactly the rebuilt aux and domain relations"
            + (f" (not justified: {', '.join(map(str, extra))} = 0)" if extra else "")
        )

    # the value of each auxiliary symbol: the principal root of its radicand (inner roots written out)
    back: dict[sp.Symbol, sp.Expr] = {}
    for sym, rad in aux:
        back[sym] = sp.sqrt(rad.xreplace(back))

    # 3. roots: each aux is a root of the recomputed residuals
    roots: _Roots | None = None
    for sym, rad in aux:
        if (sym, sp.expand(rad)) in declared_radicals:
            continue
        roots = roots or _Roots([*res, *flat(a), *flat(b)], domain)
        if rad.free_symbols & set(seen):  # the engine makes none (a nested root is unproven there)
            raise Reject(f"roots: auxiliary {sym} = sqrt({rad}): a nested root is not re-checked")
        why = roots.explains(rad)
        if why:
            raise Reject(f"roots: auxiliary {sym} = sqrt({rad}): {why}")

    # 4. rewriting: rewritten residual = residual with every aux replaced by its root
    fractions = [sp.fraction(sp.together(rew)) for rew in rewritten]
    for k, ((n_mine, _), num_c) in enumerate(zip(fractions, numerators, strict=True)):
        if sp.expand(n_mine - num_c) != 0:
            raise Reject(f"rewriting: numerator {k} is not the numerator of the rewritten residual {k}")
    rad_back = {s: sp.sqrt(r) for s, r in getattr(domain, "radicals", ())}
    pending = []
    for k, (r, rew) in enumerate(zip(res, rewritten, strict=True)):
        if not (sp.sympify(rew).free_symbols <= base_syms | set(seen) | rad_syms):
            raise Reject(f"rewriting: rewritten residual {k} has symbols that are not the claim's or aux")
        if r == rew and not _has_radical(r) and not (r.free_symbols & (set(seen) | rad_syms)):
            continue  # no root: the rewriting is the identity (denominator checked at the points below)
        pending.append(k)
    points = _points(domain, seed, TRIES)
    good = 0
    sides_nonzero = [relation != "proportional"] * 2
    for pt in points:
        if good >= POINTS:
            break
        full = {s: _value(v, pt) for s, v in {**back, **rad_back}.items()}
        full.update(pt)
        vals_ok = True
        for _sym, rad in aux:  # the radicand's denominator must not vanish here
            _, den = sp.fraction(sp.together(rad))
            if exact_zero(_value(den, full)) is not False:
                vals_ok = False
        denoms = [_value(den, full) for _, den in fractions]
        if not vals_ok or any(exact_zero(d) is not False for d in denoms):
            continue
        for k in pending:
            lhs, rhs = _value(rewritten[k], full), _value(res[k], full)
            if not (_finite(lhs) and _finite(rhs)):
                vals_ok = False
                break
            z = exact_zero(sp.expand(lhs - rhs))
            if z is False:
                raise Reject(f"rewriting: rewritten residual {k} differs from residual {k} at {pt}")
            if z is None:
                vals_ok = False
                break
        if not vals_ok:
            continue
        if relation == "proportional":
            for i, side in enumerate((a, b)):
                if not sides_nonzero[i]:
                    vs = [exact_zero(_value(e, full)) for e in flat(side)]
                    sides_nonzero[i] = any(v is False for v in vs)
        good += 1
    if good < POINTS:
        raise Reject(
            f"rewriting: only {good} of {POINTS} admissible points where the residuals are defined and the"
            " comparison is decided"
        )
    if not all(sides_nonzero):
        raise Reject("residuals: a side of a proportionality vanishes at every evaluation point")

    # 5. basis
    gens = _gens(
        *numerators,
        *rebuilt,
        *basis,
        *[q for qs in cofactors for q in qs],
        first=list(reversed(seen)) + list(domain.order),
    )
    F = _Flint(gens)
    if groebner:
        mine = groebner_basis(rebuilt, gens)
        if {_monic_key(F.poly(g, "basis")) for g in basis} != {_monic_key(F.poly(g, "basis")) for g in mine}:
            raise Reject("basis: not the reduced lex Groebner basis of the rebuilt relations")
    elif len(basis) != len(rebuilt) or {sp.expand(g) for g in basis} != rebuilt_set:
        raise Reject("basis: not the rebuilt side relations")

    # 6. cofactors, in flint
    G = [F.poly(g, f"basis element {i}") for i, g in enumerate(basis)]
    for k, (num, qs) in enumerate(zip(numerators, cofactors, strict=True)):
        if len(qs) != len(G):
            raise Reject(f"cofactors: numerator {k} has {len(qs)} cofactors for {len(G)} basis elements")
        acc = F.poly(num, f"numerator {k}")
        for i, (q, g) in enumerate(zip(qs, G, strict=True)):
            acc -= F.poly(q, f"cofactor {i} of numerator {k}") * g
        if not acc.is_zero():
            raise Reject(f"cofactors: numerator {k} - sum q_i g_i is not zero in flint")

    # a holds-generically certificate may show where the candidate degenerates: re-check that point too
    degenerate = data.get("degenerate_point")
    if degenerate is not None:
        why = on_domain(domain, degenerate)
        if why:
            raise Reject(f"degenerate point: not on the domain: {why}")
        at_a = [exact_zero(_value(e, degenerate)) for e in flat(a)]
        at_b = [exact_zero(_value(e, degenerate)) for e in flat(b)]
        if not (all(z is True for z in at_b) and any(z is False for z in at_a)):
            raise Reject("degenerate point: the candidate is not zero there, or the derived vector is")
    return (
        f"{len(res)} residual(s) recomputed, {len(aux)} aux, {len(domain.relations)} domain relation(s), "
        f"{'Groebner basis recomputed, ' if groebner else ''}identities exact in flint"
        + ("; degenerate point re-checked" if degenerate is not None else "")
    )


# --------------------------------------------------------------------------------------------------
# Counterexamples
# --------------------------------------------------------------------------------------------------


def _decided_nonzero(vals: list[sp.Expr]) -> bool:
    return any(exact_zero(v) is False for v in vals)


def _check_counterexample(relation: str, a: Any, b: Any, domain: Any, data: dict[str, Any]) -> str:
    point = data.get("point")
    if not isinstance(point, dict) or not point:
        raise Reject("counterexample point: no point")
    why = on_domain(domain, point)
    if why:
        raise Reject(f"counterexample point: not on the domain: {why}")
    if data.get("relation", relation) != relation:
        raise Reject(
            f"counterexample values: the certificate's relation is {data.get('relation')}, not {relation}"
        )

    def at(v: Any) -> Any:
        if isinstance(v, list | tuple):
            return type(v)(at(e) for e in v)
        if isinstance(v, sp.MatrixBase):
            return v.xreplace(point).applyfunc(sp.radsimp)
        return _value(v, point)

    A, B = at(a), at(b)
    vals = flat(A) + flat(B)
    if not all(_finite(v) for v in vals):
        raise Reject("counterexample values: a side is not a finite exact number at the point")
    if relation == "same_pair":
        (p1, p2), (q1, q2) = A, B
        member = member_relation(p1)
        direct = residuals(member, p1, q1) + residuals(member, p2, q2)
        swapped = residuals(member, p1, q2) + residuals(member, p2, q1)
        if not _decided_nonzero([sp.expand(v) for v in direct]):
            raise Reject("counterexample values: the pair matches as labelled at the point (or undecided)")
        if not data.get("labelled") and not _decided_nonzero([sp.expand(v) for v in swapped]):
            raise Reject("counterexample values: the pair matches with the labels swapped at the point")
        return "neither labelling matches at the exact admissible point"
    if not _decided_nonzero([sp.expand(v) for v in residuals(relation, A, B)]):
        raise Reject("counterexample values: no residual is decided non-zero at the point")
    return "a residual is exactly non-zero at the exact admissible point"


# --------------------------------------------------------------------------------------------------
# Entry points
# --------------------------------------------------------------------------------------------------


def _recheck(relation: str, derived: Any, candidate: Any, domain: Any, verdict: Any, seed: int) -> str:
    state = getattr(verdict, "verdict", None)
    cert = getattr(verdict, "certificate", None)
    kind, data = getattr(cert, "kind", None), getattr(cert, "data", None)
    if not isinstance(data, dict):
        raise Reject("certificate: no data")
    if state in HOLDS_LIKE:
        if kind != "ideal-reduction":
            raise Reject(f"certificate: a {state} verdict with a {kind} certificate")
        if relation == "same_pair":
            (p1, p2), (q1, q2) = derived, candidate
            label = data.get("labelling")
            if label == "as labelled":
                pairs = ((p1, q1), (p2, q2))
            elif label == "labels swapped":
                pairs = ((p1, q2), (p2, q1))
            else:
                raise Reject(f"certificate: unknown labelling {label!r}")
            parts = data.get("parts") or []
            if len(parts) != 2:
                raise Reject("certificate: a pair needs two member certificates")
            member = member_relation(p1)
            out = []
            for i, ((x, y), part) in enumerate(zip(pairs, parts, strict=True)):
                if getattr(part, "kind", None) != "ideal-reduction" or not isinstance(part.data, dict):
                    raise Reject(f"certificate: member {i + 1} has no ideal reduction")
                try:
                    out.append(_check_reduction(member, x, y, domain, part.data, seed))
                except Reject as exc:
                    raise Reject(f"{exc} (pair member {i + 1}, {label})") from None
            return f"pair {label}: " + "; ".join(out)
        if relation not in ("equal", "proportional"):
            raise Reject(f"residuals: unknown relation {relation!r}")
        return _check_reduction(relation, derived, candidate, domain, data, seed)
    if state == FAILS:
        if kind != "counterexample":
            raise Reject(f"certificate: a fails verdict with a {kind} certificate")
        return _check_counterexample(relation, derived, candidate, domain, data)
    raise Reject(f"certificate: verdict {state!r} carries no certificate to re-check")


def recheck(
    relation: str, derived: Any, candidate: Any, domain: Any, verdict: Any, *, seed: int = 1729
) -> Recheck:
    """Re-check ``verdict`` of ``relation`` between ``derived`` and ``candidate`` on ``domain``."""
    try:
        with _time_bound(CERT_SECONDS):
            return Recheck(True, _recheck(relation, derived, candidate, domain, verdict, seed))
    except Reject as exc:
        return Recheck(False, str(exc))
    except _Timeout:
        return Recheck(False, f"time: the re-check ran over {CERT_SECONDS} s")
    except Exception as exc:  # a malformed certificate must not crash the run
        return Recheck(False, f"certificate: re-check raised {type(exc).__name__}: {exc}")


_CACHE: dict[int, tuple[Any, Recheck]] = {}


def recheck_verdict(verdict: Any) -> Recheck:
    """``recheck`` with the sides from ``verdict.inputs = (relation, derived, candidate, domain)``.

    Cached per certificate object (a verdict shared by a claim and a catalog entry is re-checked once): a
    certificate is treated as immutable once re-checked; re-check a modified copy (``copy.deepcopy``).
    """
    cert = getattr(verdict, "certificate", None)
    hit = _CACHE.get(id(cert))
    if hit is not None and hit[0] is cert:
        return hit[1]
    inputs = getattr(verdict, "inputs", None)
    if not (isinstance(inputs, tuple | list) and len(inputs) == 4):
        out = Recheck(False, "inputs: the verdict does not record its relation, sides and domain")
    else:
        out = recheck(*inputs, verdict)
    _CACHE[id(cert)] = (cert, out)
    return out
