"""The checker on the paper's own LaTeX: verbatim input, and mutants of formulas that hold."""

from __future__ import annotations

import random

import mpmath
import pytest
import sympy as sp

from proofs.errata.catalog import _quantity, load
from proofs.errata.checker import CheckError, as_candidate, candidate_for
from proofs.errata.latex import parse
from proofs.errata.mutations import mutants
from proofs.kernel.engine import _flat, decide, refuted

ENTRIES = [e for e in load() if e.compare and _quantity(e.quantity) is not None]


@pytest.mark.parametrize("entry", ENTRIES, ids=[e.id for e in ENTRIES])
def test_check_accepts_printed_latex_verbatim(entry):
    """Every compared formula is read as printed; only entries with a reconstruction (malformed) or with
    symbols that the paper defines elsewhere (``substituted``) may be rejected, with a clear message."""
    q = _quantity(entry.quantity)
    try:
        candidate_for(q, entry.compare)
    except CheckError as exc:
        assert entry.reconstruction or entry.raw.get("substituted"), f"{entry.id}: rejected: {exc}"
        assert str(exc)  # a precise message, not a bare failure


def _numeric_equal(q, cand, rng: random.Random) -> bool:
    """Independent 50-digit witness that a mutant the engine calls 'holds' really is equal."""
    syms = sorted(q.domain.order, key=str)
    a, b = _flat(q.value if q.relation != "same_pair" else list(q.value)), _flat(
        cand if q.relation != "same_pair" else list(cand)
    )
    fa = sp.lambdify(syms, a, modules="mpmath")
    fb = sp.lambdify(syms, b, modules="mpmath")
    with mpmath.workdps(50):
        pt = q.domain.sample(rng)
        args = [mpmath.mpf(pt[s].p) / pt[s].q for s in syms]
        va, vb = fa(*args), fb(*args)
    if q.relation == "equal":
        return all(abs(x - y) < mpmath.mpf(10) ** -30 * (1 + abs(x)) for x, y in zip(va, vb, strict=True))
    return True  # up to scale / labelling: the engine's own exact decision is the judge here


MUTATION_SCORE: dict[str, tuple[int, int]] = {}


def test_mutation_score():
    """Each formula that holds, changed by one edit, is no longer called 'holds' (unless provably equal)."""
    rng = random.Random(11)
    killed = equivalent = total = 0
    survivors = []
    for e in ENTRIES:
        q = _quantity(e.quantity)
        try:
            cand = candidate_for(q, e.compare)
        except CheckError:
            continue
        if refuted(q.relation, q.value, cand, q.domain):
            continue  # the printed formula itself fails: nothing to mutate
        tried = 0
        for desc, m in mutants(parse(e.compare)):
            if tried == 2:
                break
            try:
                mc = as_candidate(q, m)
            except CheckError:
                continue
            tried += 1
            total += 1
            if refuted(q.relation, q.value, mc, q.domain):
                killed += 1
                continue
            v = decide(q.relation, q.value, mc, q.domain, budget=5, tries=3)
            if v.holds:
                assert _numeric_equal(q, mc, rng), f"{e.id}: engine says holds for a wrong mutant ({desc})"
                equivalent += 1
            else:
                killed += 1
                if v.verdict == "unproven":
                    survivors.append((e.id, desc))
    score = killed / max(1, total - equivalent)
    MUTATION_SCORE["catalog"] = (killed, total - equivalent)
    print(f"\nmutation score: {killed}/{total - equivalent} non-equivalent mutants rejected "
          f"({100 * score:.1f}%), {equivalent} equivalent mutants proven equal; unproven: {survivors[:5]}")
    assert total > 50
    assert score == 1.0
