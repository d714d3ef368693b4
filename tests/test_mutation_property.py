"""Property-based search for holes: perturbed correct formulas never hold unless an independent route
shows them equal, and equivalent rewrites of correct formulas do hold.

The pool holds printed formulas of the paper that are right; the perturbations are the single edits of
``proofs.errata.mutations`` (a sign, an exponent, a coefficient, a swapped symbol, a dropped term or root).
The
independent route is numerical at 60 digits (mpmath, from the two sides' definitions), never the engine's
algebra: a mutant that *holds* must agree at every point tried.
"""

from __future__ import annotations

import random

import mpmath
import pytest
import sympy as sp
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

from proofs.errata.checker import as_candidate
from proofs.errata.latex import parse
from proofs.errata.mutations import mutants
from proofs.kernel.engine import FAILS, HOLDS, HOLDS_GENERICALLY, Undefined, decide
from proofs.kernel.registry import QUANTITIES

POOL = [
    ("lemma2.theta", r"\frac{\lambda}{(-1)^i \sqrt{x^2 + y^2} - \epsilon y - \lambda w}"),
    ("lemma2.R_prime", r"(x, y, (-1)^i \sqrt{x^2 + y^2})"),
    ("lemma2.eq2", r"((l-m)x, -y + l(-1)^{i} \sqrt{x^{2} + y^{2}})"),
    ("lemma2.m", r"\frac{\mu - \epsilon(\epsilon\mu + 2\lambda - 2)}{1+\epsilon^2}"),
    ("lemma2.F2", r"(0, -2\epsilon, \lambda^{-1}(\epsilon^2 - 1))"),
    ("sphere.s_lm", r"((l+m)x, (l+m)y, -z+l(-1)^i\sqrt{x^2+y^2+z^2})"),
    ("line_image.foci", r"((l+m)n_x, (l+m)n_y, -n_z + (-1)^i \sqrt{1-l^2})"),
    ("lemma3.m_dual", r"l + m - \sqrt{1 - l^2}"),
    ("line_image.a", r"\left|\frac{l(l+m)n_{z}}{l^{2}-n_{x}^{2}-n_{y}^{2}}\right|"),
    ("appendix1.ellipse.foci", r"(\pm a\epsilon, 0, 1)"),
    ("theorem1.perspective.F2", r"(0, 0, -4f, 1)"),
]


def _flat(v):
    if isinstance(v, tuple | list):
        return [e for c in v for e in _flat(c)]
    if isinstance(v, sp.MatrixBase):
        return list(v)
    return [sp.sympify(v)]


def numerically_equal(q, cand, points: int = 5) -> bool:
    """The relation at ``points`` random admissible points, at 60 digits (complex values allowed)."""
    rng = random.Random(99)
    pairs = [(q.value, cand)]
    if q.relation == "same_pair":
        pairs = [((q.value[0], q.value[1]), (cand[0], cand[1]))]
    with mpmath.workdps(60):
        done = 0
        for _ in range(4 * points):
            pt = q.domain.sample(rng)
            sub = {s: mpmath.mpf(v.p) / v.q for s, v in pt.items()}

            def val(e, sub=sub):
                e = sp.sympify(e)
                syms = sorted(e.free_symbols, key=lambda t: t.name)
                return mpmath.mpc(sp.lambdify(syms, e, modules="mpmath")(*[sub[t] for t in syms]))

            try:
                if q.relation == "same_pair":
                    (a1, a2), (b1, b2) = pairs[0]
                    A = [[val(e) for e in _flat(a1)], [val(e) for e in _flat(a2)]]
                    B = [[val(e) for e in _flat(b1)], [val(e) for e in _flat(b2)]]
                    orders = [(0, 1)] if q.labelled else [(0, 1), (1, 0)]
                    ok = any(all(_match(A[i], B[j], len(A[i]) > 1) for i, j in zip((0, 1), o, strict=True))
                             for o in orders)
                else:
                    A = [val(e) for e in _flat(q.value)]
                    B = [val(e) for e in _flat(cand)]
                    ok = _match(A, B, q.relation == "proportional")
            except (ZeroDivisionError, TypeError, ValueError, OverflowError):
                continue
            if not ok:
                return False
            done += 1
            if done == points:
                return True
    return done > 0


def _match(a, b, projective: bool) -> bool:
    scale = 1 + max(abs(v) for v in a + b)
    if projective:
        n = range(len(a))
        return all(abs(a[i] * b[j] - a[j] * b[i]) < 1e-30 * scale**2 for i in n for j in n)
    return all(abs(u - v) < 1e-30 * scale for u, v in zip(a, b, strict=True))


@settings(max_examples=30, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow])
@given(st.sampled_from(POOL), st.integers(min_value=0, max_value=10**6))
# found by this test: a label swap of an enumerated pair (holds, rightly; the oracle once compared in
# double precision), and a minimal polynomial that overflowed inside sympy (now undecided, not a crash)
@example(POOL[6], 641564)
@example(POOL[5], 113673)
def test_a_perturbed_formula_holds_only_if_it_is_equal(item, k):
    name, tex = item
    q = QUANTITIES[name]
    muts = list(mutants(parse(tex)))
    desc, mutant = muts[k % len(muts)]
    try:
        cand = as_candidate(q, mutant)
        v = decide(q.relation, q.value, cand, q.domain, labelled=q.labelled, budget=10)
    except (ValueError, Undefined):
        return  # the mutant is bad input (a shape or a pair broken by the edit): never a verdict
    if v.verdict in (HOLDS, HOLDS_GENERICALLY):
        assert numerically_equal(q, cand), f"{name}: mutant '{desc}' holds but differs numerically"
    if v.verdict == FAILS:
        assert not numerically_equal(q, cand), f"{name}: mutant '{desc}' fails but agrees numerically"


def _rewrites(q, c):
    """Equivalent forms: factored, together, expanded; scaled by -3 and sign-flipped where homogeneous."""
    def each(v, f):
        if isinstance(v, tuple):
            return tuple(each(e, f) for e in v)
        if isinstance(v, sp.MatrixBase):
            return v.applyfunc(f)
        return f(v)

    out = [("factor", each(c, sp.factor)), ("together", each(c, sp.together)), ("expand", each(c, sp.expand))]
    if q.relation == "proportional" or (q.relation == "same_pair" and len(_flat(q.value[0])) > 1):
        out += [("times -3", each(c, lambda e: -3 * e)), ("sign flipped", each(c, lambda e: -e))]
    return out


@pytest.mark.parametrize(("name", "tex"), POOL)
def test_equivalent_rewrites_hold(name, tex):
    q = QUANTITIES[name]
    cand = as_candidate(q, parse(tex))
    assert decide(q.relation, q.value, cand, q.domain, labelled=q.labelled).verdict == HOLDS
    for how, c in _rewrites(q, cand):
        v = decide(q.relation, q.value, c, q.domain, labelled=q.labelled)
        assert v.verdict == HOLDS, f"{name}: the {how} form is {v.verdict}: {v.certificate.detail}"
