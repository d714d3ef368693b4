"""The paper as printed: ``paper_catalog.toml`` entries become claims comparing the printed formula,
parsed from its LaTeX, with a derived quantity.

Verdicts of catalog entries refine the engine's:

* ``holds`` / ``holds-with-convention`` (the quantity carries a convention the paper announces);
* ``typo``: the printed formula fails; the corrected formula is the derived quantity, in LaTeX;
* ``garbled``: conversion damage (the entry says so); the reconstruction is checked, its verdict given;
* ``unproven``: not decided (including printed LaTeX that cannot be read and has no reconstruction).
"""

from __future__ import annotations

import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import sympy as sp

from .checker import CheckError, as_candidate, candidate_for
from .engine import Verdict, decide
from .latex import parse
from .mutations import mutants
from .registry import QUANTITIES

CATALOG = Path(__file__).with_name("paper_catalog.toml")


@dataclass
class Entry:
    id: str
    where: str
    printed: str
    kind: str
    compare: str | None
    quantity: str | None
    garbled: bool
    reconstruction: str | None
    note: str | None
    raw: dict[str, Any]


def load(path: Path = CATALOG) -> list[Entry]:
    if not path.exists():
        return []
    data = tomllib.loads(path.read_text())
    out = []
    for e in data.get("entry", []):
        out.append(
            Entry(
                id=e["id"],
                where=e.get("where", ""),
                printed=e.get("printed", ""),
                kind=e.get("kind", "formula"),
                compare=e.get("compare"),
                quantity=e.get("quantity"),
                garbled=bool(e.get("garbled", False)),
                reconstruction=e.get("reconstruction"),
                note=e.get("note") or e.get("garble_note"),
                raw=e,
            )
        )
    return out


def _latex_of(v: Any) -> str:
    if isinstance(v, tuple):
        return r"\left\{" + ", ".join(_latex_of(c) for c in v) + r"\right\}"
    if isinstance(v, sp.MatrixBase) and 1 in v.shape:
        return r"\left(" + ", ".join(sp.latex(sp.factor(c)) for c in v) + r"\right)"
    return sp.latex(sp.factor(v) if not isinstance(v, sp.MatrixBase) else v.applyfunc(sp.factor))


def judge(entry: Entry) -> dict[str, Any]:
    """Verdict of one catalog entry, with the fields of the errata report."""
    base = {
        "id": f"paper.{entry.id}",
        "where": entry.where,
        "printed": entry.printed,
        "quantity": entry.quantity,
        "statement": entry.note or entry.kind,
        "convention": None,
        "correct": None,
    }
    q = QUANTITIES.get(entry.quantity or "")
    if q is None or entry.compare is None:
        return {
            **base,
            "verdict": "unproven",
            "reason": "no derived quantity is attached to this entry yet",
            "certificate": {"kind": "none", "detail": "not compared"},
        }

    def run(tex: str) -> Verdict:
        cand = candidate_for(q, tex)
        return decide(q.relation, q.value, cand, q.domain, convention=q.convention)

    try:
        v = run(entry.compare)
        parse_error = None
    except CheckError as exc:
        v, parse_error = None, str(exc)
    rec = None
    if entry.garbled and entry.reconstruction:
        try:
            rec = run(entry.reconstruction)
        except CheckError as exc:
            rec = None
            parse_error = (parse_error or "") + f"; reconstruction: {exc}"
    out = {**base, "seconds": round((v.seconds if v else 0) + (rec.seconds if rec else 0), 3)}
    if entry.garbled and rec is not None:
        out.update(
            verdict="garbled",
            certificate=rec.certificate.as_json(),
            convention=rec.convention,
            reason=f"conversion damage; the reconstruction {rec.verdict}",
            reconstruction=entry.reconstruction,
            correct=entry.reconstruction if rec.holds else _latex_of(q.value),
        )
        return out
    if v is None:
        out.update(
            verdict="unproven",
            certificate={"kind": "none", "detail": parse_error},
            reason=f"printed LaTeX not readable: {parse_error}",
        )
        return out
    out["certificate"] = v.certificate.as_json()
    out["convention"] = v.convention
    if v.holds:
        out.update(
            verdict="holds-with-convention" if v.convention else "holds",
            reason="agrees with the derivation",
            correct=entry.compare,
        )
    elif v.verdict == "fails":
        kind = "wrong-claim" if entry.kind == "claim" else "typo"
        fix = smallest_correction(q, entry.compare)
        if fix is not None:
            edit, tex = fix
            out.update(
                verdict=kind,
                correct=tex,
                reason=f"differs from the derivation (exact counterexample); one edit makes it hold: {edit}",
            )
        else:
            out.update(
                verdict=kind,
                correct=_latex_of(q.value),
                reason="differs from the derivation (exact counterexample); correct form is the derived one",
            )
    else:
        out.update(verdict="unproven", reason=v.certificate.detail)
    return out


def smallest_correction(q: Any, tex: str, limit: int = 80) -> tuple[str, str] | None:
    """A single edit of the printed formula (sign, exponent, coefficient, symbols) that makes it hold."""
    raw = parse(tex)
    for k, (desc, mutant) in enumerate(mutants(raw)):
        if k >= limit:
            break
        try:
            cand = as_candidate(q, mutant)
        except CheckError:
            continue
        v = decide(q.relation, q.value, cand, q.domain, budget=5.0, tries=3)
        if v.holds:
            return desc, _latex_raw(mutant)
    return None


def _latex_raw(v: Any) -> str:
    if isinstance(v, tuple):
        return r"\left(" + ", ".join(sp.latex(c) for c in v) + r"\right)"
    return sp.latex(v)
