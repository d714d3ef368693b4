"""The paper as printed: ``paper_catalog.toml`` entries become claims comparing the printed formula,
parsed from its LaTeX, with a derived quantity.

Verdicts of catalog entries refine the engine's:

* ``holds`` / ``holds-with-convention`` (the quantity carries a convention the paper announces);
* ``typo``: the printed formula fails; the corrected formula is the derived quantity, in LaTeX;
* ``garbled``: conversion damage (the entry says so); the reconstruction is checked, its verdict given;
* ``wrong-claim``: a sentence (``kind = "claim"``) whose formula fails, with the counterexample;
* ``unproven``: not decided (including printed LaTeX that cannot be read and has no reconstruction).

Entries that state no result get ``definition`` (notation, the setting) or ``cited`` (a result quoted
from other work); they are counted separately. A sentence can also be decided by registered claims
(``claims = [...]``): it holds when they all hold.
"""

from __future__ import annotations

import re
import time
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import sympy as sp

from ..kernel.engine import HOLDS_GENERICALLY, IMAGINARY_NOTE, Relation, Undefined, Verdict, decide, refuted
from ..kernel.registry import QUANTITIES, Quantity
from ..kernel.symbols import LATEX
from .checker import CheckError, as_candidate, parsed_candidate
from .latex import parse
from .mutations import mutants

CATALOG = Path(__file__).with_name("paper_catalog.toml")
BUDGET = 15.0  # seconds for one exact decision of a printed formula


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
    claims: list[str]
    cited: bool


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
                claims=list(e.get("claims", [])),
                cited=bool(e.get("cited", False)),
            )
        )
    by_id = {e.id: e for e in out}
    for e in out:  # a sentence compared through a formula printed in another entry
        src = e.raw.get("compare_from")
        if src:
            e.compare = by_id[src].compare
    return out


def _latex_of(v: Any) -> str:
    if isinstance(v, tuple):
        return r"\left\{" + ", ".join(_latex_of(c) for c in v) + r"\right\}"
    if isinstance(v, sp.MatrixBase) and 1 in v.shape:
        return r"\left(" + ", ".join(tex(sp.factor(c)) for c in v) + r"\right)"
    return tex(sp.factor(v) if not isinstance(v, sp.MatrixBase) else v.applyfunc(sp.factor))


def attribution(entry: Entry, verdict: str) -> str | None:
    """Whose error a finding is: the PDF conversion's (garbled), or the authors', or 'cannot tell'."""
    if verdict == "garbled":
        return "conversion"
    if verdict in ("typo", "wrong-claim"):
        note = (entry.raw.get("note") or "").lower()
        return "author or conversion: cannot tell" if "cannot tell" in note else "authors"
    return None


def judge(entry: Entry) -> dict[str, Any]:
    """Verdict of one catalog entry, with the fields of the errata report."""
    out = _judge(entry)
    who = attribution(entry, out["verdict"])
    if who:
        out["attribution"] = who
    return out


def _judge(entry: Entry) -> dict[str, Any]:
    base = {
        "id": f"paper.{entry.id}",
        "where": entry.where,
        "printed": entry.printed,
        "quantity": entry.quantity,
        "statement": entry.note or entry.kind,
        "convention": None,
        "correct": None,
    }
    if entry.cited:
        return {
            **base,
            "verdict": "cited",
            "reason": "a result quoted from other work, not a claim of the paper",
            "certificate": {"kind": "none", "detail": "not checked"},
        }
    if entry.claims and entry.compare is None:
        return _judge_by_claims(entry, base)
    q = _quantity(entry.quantity)
    if q is None or entry.compare is None:
        if entry.claims:
            return _judge_by_claims(entry, base)
        if entry.kind == "definition":
            return {
                **base,
                "verdict": "definition",
                "reason": "defines notation or the setting; states no result",
                "certificate": {"kind": "none", "detail": "not a claim"},
            }
        return {
            **base,
            "verdict": "unproven",
            "reason": "no derived quantity or claim is attached to this entry yet",
            "certificate": {"kind": "none", "detail": "not compared"},
        }

    def run(tex: str) -> Verdict:
        cand, dens = parsed_candidate(q, tex)
        try:
            return decide(
                q.relation,
                q.value,
                cand,
                q.domain,
                convention=q.convention,
                budget=BUDGET,
                labelled=q.labelled,
                denominators=dens,
            )
        except Undefined as exc:
            raise CheckError(f"the formula is undefined on the domain: {exc}") from None

    primary = entry.raw.get("substituted") or entry.compare
    try:
        v = run(primary)
        parse_error = None
    except CheckError as exc:
        v, parse_error = None, str(exc)
    rec = None
    if entry.reconstruction and (entry.garbled or v is None):
        try:
            rec = run(entry.reconstruction)
        except CheckError as exc:
            parse_error = (parse_error or "") + f"; reconstruction: {exc}"
    out = {**base, "seconds": round((v.seconds if v else 0) + (rec.seconds if rec else 0), 3)}
    decided = rec if rec is not None else v
    if decided is not None:
        out["_verdict"] = decided  # for the independent re-check; not written
    if rec is not None and rec.verdict == HOLDS_GENERICALLY:
        out.update(
            verdict="garbled" if entry.garbled else "typo",
            certificate=rec.certificate.as_json(),
            convention=rec.convention,
            reason=(
                "conversion damage" if entry.garbled else f"the printed formula is malformed ({parse_error})"
            )
            + "; the reconstruction holds only generically: "
            + _exceptional(rec),
            reconstruction=entry.reconstruction,
            correct=entry.reconstruction,
        )
        return out
    if rec is not None:
        # conversion damage (garbled) or a malformed printed formula (typo): the reading is checked
        fix = None if rec.holds else smallest_correction(q, entry.reconstruction)
        correct = entry.reconstruction if rec.holds else (fix[1] if fix else _latex_of(q.value))
        why = "conversion damage" if entry.garbled else f"the printed formula is malformed ({parse_error})"
        out.update(
            verdict="garbled" if entry.garbled else "typo",
            certificate=rec.certificate.as_json(),
            convention=rec.convention,
            reason=f"{why}; the reconstruction {rec.verdict}"
            + (f"; one more edit makes it hold: {fix[0]}" if fix else ""),
            reconstruction=entry.reconstruction,
            correct=correct,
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
    note = ""
    if primary != entry.compare:
        how = entry.raw.get("substituted_note") or "printed formula with the paper's definitions substituted"
        note = f" ({how})"
    if v.holds and IMAGINARY_NOTE in v.certificate.detail:
        out["convention"] = v.convention = "|.| is the complex modulus (the printed square root is imaginary)"
    if v.holds:
        out.update(
            verdict="holds-with-convention" if v.convention else "holds",
            reason="agrees with the derivation" + note,
            correct=entry.compare,
        )
    elif v.verdict == HOLDS_GENERICALLY:
        out.update(
            verdict="holds-generically",
            reason="agrees with the derivation up to a scale factor not proven non-zero"
            + note
            + ": "
            + _exceptional(v),
            correct=entry.compare,
        )
    elif v.verdict == "fails" and v.labelling == "labels swapped":
        out.update(
            verdict="wrong-claim" if entry.kind == "claim" else "typo",
            labelling="labels swapped",
            correct=swap_labels(primary),
            reason="labels swapped: the printed pair matches the derivation only with its labels exchanged, "
            "and the paper's index is a label fixed by an earlier definition (exact counterexample as "
            f"labelled){note}; one edit makes it hold: (-1)^i -> (-1)^(i+1)",
        )
    elif v.verdict == "fails":
        kind = "wrong-claim" if entry.kind == "claim" else "typo"
        fix = None if entry.raw.get("correct_statement") else smallest_correction(q, primary)
        if entry.raw.get("correct_statement"):
            out.update(
                verdict=kind,
                correct=entry.raw["correct_statement"],
                reason=f"differs from the derivation (exact counterexample){note}",
            )
            return out
        if fix is not None:
            edit, tex_ = fix
            out.update(
                verdict=kind,
                correct=tex_,
                reason=f"differs from the derivation (exact counterexample){note}; one edit makes it hold: "
                f"{edit}",
            )
        else:
            out.update(
                verdict=kind,
                correct=_latex_of(q.value),
                reason=f"differs from the derivation (exact counterexample){note}; "
                "the correct form is the derived one",
            )
    else:
        out.update(verdict="unproven", reason=v.certificate.detail)
    return out


def _exceptional(v: Verdict) -> str:
    """The exceptional set and degenerate point of a holds-generically verdict, from its certificate."""
    detail = v.certificate.detail
    if "parts" in v.certificate.data:
        detail = "; ".join(c.detail for c in v.certificate.data["parts"])
    found = [part.strip() for part in detail.split(";") if "exceptional set" in part or "zero vector" in part]
    return "; ".join(found) or detail


def swap_labels(tex_: str) -> str:
    """The printed pair with its two labels exchanged: (-1)^i becomes (-1)^{i+1}, \\pm becomes \\mp."""
    out = re.sub(r"\(-1\)\^\{?i\}?", "(-1)^{i+1}", tex_)
    out = out.replace("\\pm", "\\PLACEHOLDER").replace("\\mp", "\\pm").replace("\\PLACEHOLDER", "\\mp")
    return out


def smallest_correction(q: Any, tex: str, limit: int = 120, seconds: float = 20.0) -> tuple[str, str] | None:
    """A single edit of the printed formula (sign, exponent, coefficient, symbols) that makes it hold.

    Each edit is first tried at two exact points (cheap); only survivors go to the full decision.
    """
    raw = parse(tex)
    t0 = time.perf_counter()
    for k, (desc, mutant) in enumerate(mutants(raw)):
        left = seconds - (time.perf_counter() - t0)
        if k >= limit or left <= 0:
            break
        try:
            cand = as_candidate(q, mutant)
        except CheckError:
            continue
        if refuted(q.relation, q.value, cand, q.domain, points=1, labelled=q.labelled):
            continue
        try:
            v = decide(
                q.relation, q.value, cand, q.domain, budget=min(5.0, left), tries=2, labelled=q.labelled
            )
        except Undefined:
            continue
        if v.holds:
            return desc, _latex_raw(mutant)
    return None


def tex(e: Any) -> str:
    """LaTeX with the paper's spelling of the symbols."""
    return sp.latex(e, symbol_names=LATEX)


def _latex_raw(v: Any) -> str:
    if isinstance(v, tuple):
        return r"\left(" + ", ".join(tex(c) for c in v) + r"\right)"
    return tex(v)


def claim_verdict(cid: str) -> Verdict:
    """The verdict of a registered claim (cached on the claim: the verification decides each claim once)."""
    from ..kernel.registry import CLAIMS

    return CLAIMS[cid].verdict()


def _judge_by_claims(entry: Entry, base: dict[str, Any]) -> dict[str, Any]:
    verdicts = {cid: claim_verdict(cid) for cid in entry.claims}
    names = ", ".join(entry.claims)
    if all(v.holds for v in verdicts.values()):
        conv = "; ".join(sorted({v.convention for v in verdicts.values() if v.convention})) or None
        kinds = sorted({v.certificate.kind for v in verdicts.values()})
        return {
            **base,
            "verdict": "holds-with-convention" if conv else "holds",
            "convention": conv,
            "reason": f"decided by the claim(s) {names}",
            "certificate": {"kind": "+".join(kinds), "detail": f"see {names}"},
        }
    if all(v.verdict in ("holds", HOLDS_GENERICALLY) for v in verdicts.values()):
        generic = [cid for cid, v in verdicts.items() if v.verdict == HOLDS_GENERICALLY]
        return {
            **base,
            "verdict": "holds-generically",
            "reason": f"decided by the claim(s) {names}; {', '.join(generic)} hold only generically: "
            + "; ".join(_exceptional(verdicts[c]) for c in generic),
            "certificate": {"kind": "ideal-reduction", "detail": f"see {names}"},
        }
    failed = [cid for cid, v in verdicts.items() if v.verdict == "fails"]
    if failed:
        v = verdicts[failed[0]]
        return {
            **base,
            "verdict": "wrong-claim",
            "reason": f"the claim {failed[0]} fails",
            "certificate": v.certificate.as_json(),
        }
    return {
        **base,
        "verdict": "unproven",
        "reason": f"the claim(s) {names} are not all decided",
        "certificate": {"kind": "none", "detail": "; ".join(v.certificate.detail for v in verdicts.values())},
    }


def _quantity(name: str | None) -> Any:
    """A registered quantity, or one entry of a matrix quantity written ``name[i,j]`` (compared exactly)."""
    if not name:
        return None
    m = re.fullmatch(r"(.+)\[(\d+),(\d+)\]", name)
    if not m:
        return QUANTITIES.get(name)
    q = QUANTITIES.get(m.group(1))
    if q is None:
        return None
    i, j = int(m.group(2)), int(m.group(3))
    return Quantity(
        name,
        q.where,
        f"entry ({i},{j}) of {q.name}",
        Relation.EQUAL,
        q.domain,
        lambda: q.value[i, j],
        q.convention,
    )
