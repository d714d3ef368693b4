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
from functools import lru_cache
from pathlib import Path
from typing import Any

import sympy as sp

from ..kernel.engine import (
    FAILS,
    HOLDS_GENERICALLY,
    ComplexReading,
    Relation,
    Undefined,
    Verdict,
    decide,
    refuted,
)
from ..kernel.registry import QUANTITIES, Quantity
from ..kernel.symbols import LATEX
from .checker import CheckError, as_candidate, check_quantity
from .edits import Candidate, candidates, pieces, transfer
from .latex import INDEX, LatexError, parse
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


FINDINGS = ("typo", "garbled", "garbled+typo", "wrong-claim", "holds-generically")


def attribution(entry: Entry, verdict: str) -> str | None:
    """Whose error a finding is: ``conversion`` (garbled), ``authors``, or ``cannot tell``."""
    note = (entry.raw.get("note") or "").lower()
    author = "cannot tell" if "cannot tell" in note else "authors"
    if verdict == "garbled":
        return "conversion"
    if verdict == "garbled+typo":
        return f"conversion; the remaining edit: {author}"
    if verdict in ("typo", "wrong-claim"):
        return author
    return None


def judge(entry: Entry) -> dict[str, Any]:
    """Verdict of one catalog entry, with the fields of the errata report."""
    out = _judge(entry)
    who = attribution(entry, out["verdict"])
    if who:
        out["attribution"] = who
    if entry.raw.get("finding") and out["verdict"] not in ("holds", "holds-with-convention", "definition"):
        out["finding"] = entry.raw["finding"]
    if entry.garbled:
        out["garbled"] = True
        out.setdefault("damage", entry.raw.get("garble_note"))
    return out


def item_text(entry: Entry) -> str:
    """The printed item: ``printed`` and its continuation pieces, in reading order."""
    return " ".join([entry.printed, *(entry.raw.get("printed_cont") or [])])


def _loose_replace(text: str, old: str, new: str) -> str | None:
    """``text`` with ``old`` (matched whitespace-insensitively, once) replaced by ``new``."""
    chars = [re.escape(ch) for ch in old if not ch.isspace()]
    hits = list(re.finditer(r"\s*".join(chars), text)) if chars else []
    if len(hits) != 1:
        return None
    h = hits[0]
    return text[: h.start()] + new + text[h.end() :]


def _with_reconstruction(entry: Entry) -> str:
    """The printed item with its compared part replaced by the reconstruction (a torn matrix: its
    continuation pieces dropped, the reconstruction is the whole)."""
    printed = entry.printed if entry.raw.get("printed_cont") else item_text(entry)
    return _loose_replace(printed, entry.compare or "", entry.reconstruction or "") or (
        entry.reconstruction or ""
    )


def _changed_fraction(old: str, new: str) -> float:
    """The share of ``old`` (characters, whitespace ignored) outside its common prefix and suffix with
    ``new``."""
    a, b = re.sub(r"\s+", "", old), re.sub(r"\s+", "", new)
    p = 0
    while p < min(len(a), len(b)) and a[p] == b[p]:
        p += 1
    s = 0
    while s < min(len(a), len(b)) - p and a[-1 - s] == b[-1 - s]:
        s += 1
    return max(len(a) - p - s, len(b) - p - s) / max(1, len(a))


def _edit_dicts(old: str, new: str, by: str, torn: bool = False) -> list[dict[str, Any]]:
    """The edits that turn ``old`` into ``new`` (balanced sub-formulas), or one rewrite when they are most
    of the formula (a torn matrix put back together)."""
    found = [] if torn else pieces(old, new)
    shown = sum(len(o) for o, _ in found)
    if not found or (_changed_fraction(old, new) > 0.5 and shown > 0.6 * len(old)):
        return [{"old": None, "new": None, "count": 1, "by": by, "rewrite": True}]
    merged: list[dict[str, Any]] = []
    for o, n in found:
        if merged and merged[-1]["old"] == o and merged[-1]["new"] == n:
            merged[-1]["count"] += 1
        else:
            merged.append({"old": o, "new": n, "count": 1, "by": by})
    return merged


def _prose_edits(old: str, new: str, by: str) -> list[dict[str, Any]]:
    """The changed words of a sentence (common leading and trailing words left out; an insertion or a
    deletion is shown with the word after it)."""
    a, b = old.split(), new.split()
    p = 0
    while p < min(len(a), len(b)) and a[p] == b[p]:
        p += 1
    q = 0
    while q < min(len(a), len(b)) - p and a[-1 - q] == b[-1 - q]:
        q += 1
    if (len(a) - q <= p or len(b) - q <= p) and q > 0:
        q -= 1
    return [
        {
            "old": " ".join(a[p : len(a) - q]),
            "new": " ".join(b[p : len(b) - q]),
            "count": 1,
            "by": by,
            "prose": True,
        }
    ]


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
    if entry.raw.get("hypothesis_empty"):
        return _judge_vacuous(entry, base)
    if entry.kind in ("citation", "xref"):
        return _judge_reference(entry, base)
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
    return _judge_formula(entry, base, q)


def _runner(q: Any) -> Any:
    def run(tex_: str) -> Verdict:
        return check_quantity(q, tex_, budget=BUDGET)

    return run


def _judge_formula(entry: Entry, base: dict[str, Any], q: Any) -> dict[str, Any]:
    run = _runner(q)
    primary = entry.raw.get("substituted") or entry.compare or ""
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
    item = item_text(entry)
    pair = q.relation == Relation.SAME_PAIR
    if rec is not None:
        return _judge_reconstruction(entry, out, q, run, v, rec, parse_error, item, pair)
    if v is None:
        out.update(
            verdict="unproven",
            certificate={"kind": "none", "detail": parse_error},
            reason="the printed LaTeX cannot be read as a formula, and the entry has no reconstruction",
        )
        return out
    out["certificate"] = v.certificate.as_json()
    out["convention"] = v.convention
    note = ""
    if primary != entry.compare:
        how = entry.raw.get("substituted_note") or "printed formula with the paper's definitions substituted"
        note = f" ({how})"
    if v.holds and v.complex_reading is ComplexReading.IMAGINARY_ROOT:
        # the report's own words (an entry's convention is one short phrase); a formula only not shown
        # real keeps the kernel's (NOT_SHOWN_REAL_CONVENTION)
        out["convention"] = v.convention = "|.| is the complex modulus (the printed square root is imaginary)"
    if v.holds:
        out.update(
            verdict="holds-with-convention" if v.convention else "holds",
            reason="agrees with the derivation" + note,
            correct=entry.compare,
        )
        return out
    if v.verdict == HOLDS_GENERICALLY:
        out.update(
            verdict="holds-generically",
            reason="agrees with the derivation up to a scale factor not proven non-zero" + note,
            exceptional=_exceptional(v),
            correct=entry.compare,
        )
        return out
    if v.verdict != FAILS:
        out.update(verdict="unproven", reason=v.certificate.detail)
        return out
    kind = "wrong-claim" if entry.kind == "claim" else "typo"
    out["verdict"] = kind
    if entry.kind == "claim" and entry.raw.get("correction") is not None:
        out["reason"] = "the sentence's formula differs from the derivation (exact counterexample)" + note
        return _claim_correction(entry, out)
    if v.labelling == "labels swapped":
        try:
            sv = run(swap_labels(primary))
            checked = {"verdict": str(sv.verdict), "certificate": sv.certificate.kind}
        except CheckError as exc:
            checked = {"verdict": "unreadable", "certificate": str(exc)}
        out.update(
            labelling="labels swapped",
            correct=swap_labels(item),
            edits=[{"old": "(-1)^{i}", "new": "(-1)^{i+1}", "count": 1, "by": "authors"}],
            correction=checked,
            reason="the printed pair matches the derivation only with its two labels exchanged; the index is "
            "a label fixed by an earlier definition (exact counterexample as labelled)" + note,
        )
        return out
    if entry.raw.get("correction") is not None:
        return _manual_correction(entry, out, q, run, item, note)
    fix = textual_correction(q, primary, run, pair=pair)
    if fix is not None:
        cand, cv = fix
        renamed = dict(entry.raw.get("renamed") or [])
        placed = transfer(item, primary, cand, renamed)
        edit = _placed_edit(item, placed, cand, renamed)
        out.update(
            correct=placed if placed is not None else cand.text,
            correct_as_checked=None if placed is not None else cand.text,
            edits=[edit],
            correction={"verdict": str(cv.verdict), "certificate": cv.certificate.kind},
            reason="the printed formula differs from the derivation (exact counterexample)"
            + note
            + "; the edited formula holds (exact certificate)",
        )
        return out
    out.update(
        correct=_latex_of(q.value),
        derived=True,
        reason="the printed formula differs from the derivation (exact counterexample)"
        + note
        + "; no single edit of its text makes it hold: the derived form is given",
    )
    return out


def _placed_edit(
    item: str, placed: str | None, cand: Candidate, renamed: dict[str, str] | None
) -> dict[str, Any]:
    """The edit as the reader sees it in the printed item (old and new sub-formula, how many places)."""
    count = cand.count
    if placed is not None:
        found = pieces(item, placed)
        if found and all(p == found[0] for p in found):
            return {"old": found[0][0], "new": found[0][1], "count": len(found), "by": "authors"}
    old, new = cand.old_piece, cand.new_piece
    for a, b in (renamed or {}).items():
        old, new = old.replace(a, b), new.replace(a, b)
    return {"old": old, "new": new, "count": count, "by": "authors"}


def _judge_reconstruction(
    entry: Entry,
    out: dict[str, Any],
    q: Any,
    run: Any,
    v: Verdict | None,
    rec: Verdict,
    parse_error: str | None,
    item: str,
    pair: bool,
) -> dict[str, Any]:
    """A garbled item (conversion damage) or a malformed one, judged through its reconstruction."""
    by = "conversion" if entry.garbled else "authors"
    rec_item = _with_reconstruction(entry)
    torn = bool(entry.garbled and entry.raw.get("printed_cont"))
    edits = _edit_dicts(entry.compare or "", entry.reconstruction or "", by, torn=torn)
    out.update(
        certificate=rec.certificate.as_json(),
        convention=rec.convention,
        reconstruction=entry.reconstruction,
        edits=edits,
    )
    if v is not None and v.holds:
        printed_reading = "the printed formula itself also holds"
    elif v is not None:
        printed_reading = f"the printed formula, read as printed, {v.verdict}"
    else:
        printed_reading = "the printed formula cannot be read as written"
    out["printed_verdict"] = {"verdict": v.verdict if v else "unreadable", "detail": parse_error or ""}
    damage = "conversion damage" if entry.garbled else "a malformed formula"
    if rec.holds or rec.verdict == HOLDS_GENERICALLY:
        out.update(
            verdict="garbled" if entry.garbled else "typo",
            correct=rec_item,
            correction={"verdict": str(rec.verdict), "certificate": rec.certificate.kind},
            reason=f"{damage} ({printed_reading}); the reconstruction {rec.verdict}",
        )
        if rec.verdict == HOLDS_GENERICALLY:
            out["exceptional"] = _exceptional(rec)
        return out
    fix = textual_correction(q, entry.reconstruction or "", run, pair=pair) if rec.verdict == FAILS else None
    if fix is not None:
        cand, cv = fix
        placed = transfer(rec_item, entry.reconstruction or "", cand)
        edit = _placed_edit(rec_item, placed, cand, None)
        out.update(
            verdict="garbled+typo" if entry.garbled else "typo",
            correct=placed if placed is not None else cand.text,
            edits=[*edits, edit],
            correction={"verdict": str(cv.verdict), "certificate": cv.certificate.kind},
            reason=f"{damage} ({printed_reading}); the reconstruction fails (exact counterexample); one more "
            "edit makes it hold (exact certificate)",
        )
        return out
    out.update(
        verdict=("garbled+typo" if entry.garbled else "typo") if rec.verdict == FAILS else "unproven",
        correct=_latex_of(q.value) if rec.verdict == FAILS else None,
        derived=rec.verdict == FAILS,
        reason=f"{damage} ({printed_reading}); the reconstruction {rec.verdict}",
    )
    return out


def _manual_correction(
    entry: Entry, out: dict[str, Any], q: Any, run: Any, item: str, note: str
) -> dict[str, Any]:
    """The catalog's correction of a failing formula (several edits, or a spelling the search does not
    try), checked like the printed formula: the correction must hold."""
    correct = entry.raw["correction"]
    checked = entry.raw.get("correction_compare") or _cut_like_compare(entry, item, correct)
    try:
        cv = run(checked)
        verdict, cert = str(cv.verdict), cv.certificate.kind
    except CheckError as exc:
        verdict, cert = "unreadable", str(exc)
    out.update(
        correct=correct,
        edits=_edit_dicts(item, correct, "authors"),
        correction={"verdict": verdict, "certificate": cert},
        reason="the printed formula differs from the derivation (exact counterexample)"
        + note
        + (
            f"; the corrected formula {verdict} (exact certificate)"
            if verdict == "holds"
            else f"; the catalog's correction {verdict}: not verified"
        ),
    )
    return out


def _cut_like_compare(entry: Entry, item: str, correct: str) -> str:
    """The part of ``correct`` that corresponds to the compared part of ``item`` (same prefix and suffix)."""
    comp = entry.compare or ""
    k = item.find(comp)
    if k < 0:
        return correct
    prefix, suffix = item[:k], item[k + len(comp) :]
    if correct.startswith(prefix) and correct.endswith(suffix):
        return correct[len(prefix) : len(correct) - len(suffix)]
    return correct


def textual_correction(
    q: Any, checked: str, run: Any, pair: bool = False, full: int = 4
) -> tuple[Candidate, Verdict] | None:
    """The first single textual edit of ``checked`` (:func:`proofs.errata.edits.candidates`) that makes it
    hold, decided exactly like the printed formula.

    Parsing a whole formula is slow, so each edit is first tried on the parsed formula (the changed
    sub-formula parsed alone and replaced in the tree) at one exact point; only an edit that survives
    is parsed in full and decided (at most ``full`` of them)."""
    try:
        raw = parse(checked)
    except LatexError:
        return None
    tried = 0
    for cand in candidates(checked, pair=pair):
        proxy = _proxy(raw, checked, cand)
        if proxy is None:
            continue
        try:
            pc = as_candidate(q, proxy)
        except CheckError:
            continue
        try:
            if refuted(q.relation, q.value, pc, q.domain, points=1, labelled=q.labelled):
                continue
        except Exception:  # noqa: BLE001 - a proxy the evaluator cannot handle is just skipped
            continue
        tried += 1
        try:
            v = run(cand.text)
        except CheckError:
            v = None
        if v is not None and v.holds:
            return cand, v
        if tried >= full:
            break
    return None


@lru_cache(maxsize=512)
def _parse_piece(tex_: str) -> Any:
    return parse(tex_)


def _proxy(raw: Any, checked: str, cand: Candidate) -> Any:
    """The parsed formula with the candidate's edit made in the tree (None when it cannot be placed)."""
    if cand.kind == "label":
        return _map(raw, lambda e: e.xreplace({INDEX: INDEX + 1}))
    try:
        if cand.kind == "sign":
            body, s_old = _unsign(cand.old_piece)
            t = _parse_piece(body)
            if isinstance(t, tuple | sp.MatrixBase):
                return None
            old, new = (-t if s_old else t), (t if s_old else -t)
        else:
            old, new = _parse_piece(cand.old_piece), _parse_piece(cand.new_piece)
    except LatexError:
        return None
    if isinstance(old, tuple | sp.MatrixBase) or isinstance(new, tuple | sp.MatrixBase):
        return None
    comp = None if cand.start < 0 else _component_at(checked, cand.start, raw)

    def change(e: Any) -> Any:
        e = sp.sympify(e)
        return e.xreplace({old: new})

    changed = _map(raw, change, only=comp)
    return None if _same(changed, raw) else changed


def _unsign(piece: str) -> tuple[str, bool]:
    """The term of a signed piece and whether its sign is a minus."""
    p = piece.strip()
    if p[:1] in "+-":
        return p[1:].strip(), p[0] == "-"
    return p, False


def _same(a: Any, b: Any) -> bool:
    if isinstance(a, tuple) and isinstance(b, tuple):
        return all(_same(x, y) for x, y in zip(a, b, strict=True))
    if isinstance(a, sp.MatrixBase) and isinstance(b, sp.MatrixBase):
        return a == b
    return bool(sp.sympify(a) == sp.sympify(b))


def _map(raw: Any, f: Any, only: int | None = None) -> Any:
    if isinstance(raw, tuple):
        return tuple(f(c) if only is None or k == only else c for k, c in enumerate(raw))
    if isinstance(raw, sp.MatrixBase):
        M = sp.Matrix(raw)
        for k in range(len(M)):
            if only is None or k == only:
                M[k] = f(M[k])
        return M
    return f(raw)


def _component_at(tex_: str, pos: int, raw: Any) -> int | None:
    """Which component of a tuple (or entry of a matrix, row-major) the text position ``pos`` is in."""
    if not isinstance(raw, tuple | sp.MatrixBase):
        return None
    depth, comp, row, col, cols = 0, 0, 0, 0, None
    toks = re.finditer(
        r"\\begin\{[a-z]*matrix\}|\\end\{[a-z]*matrix\}|\\\\|\\left\(|\\right\)|\\[A-Za-z]+|.", tex_
    )
    for m in toks:
        if m.start() >= pos:
            break
        t = m.group(0)
        if t.startswith("\\begin") or t in ("(", "{", "[", "\\left("):
            depth += 1
        elif t.startswith("\\end") or t in (")", "}", "]", "\\right)"):
            depth -= 1
        elif t == "," and depth == 1 and isinstance(raw, tuple):
            comp += 1
        elif t == "&" and depth == 1:
            col += 1
        elif t == "\\\\" and depth == 1:
            cols = cols or col + 1
            row, col = row + 1, 0
    if isinstance(raw, tuple):
        return comp
    ncols = raw.shape[1]
    return row * ncols + col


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


#: verdicts of claims decided in another process of the same run (proofs.errata.pool), as a catalog entry
#: reads them (:func:`proofs.errata.pool.settled`)
SETTLED: dict[str, Verdict] = {}


def claim_verdict(cid: str) -> Verdict:
    """The verdict of a registered claim (cached on the claim: the verification decides each claim once)."""
    from ..kernel.registry import CLAIMS

    if cid in SETTLED:
        return SETTLED[cid]
    return CLAIMS[cid].verdict()


def claims_read(entry: Entry) -> list[str]:
    """The claims whose verdicts judging ``entry`` reads (:func:`claim_verdict`)."""
    out = [*entry.claims, *entry.raw.get("correction_claims", []), *entry.raw.get("hypothesis_empty", [])]
    return list(dict.fromkeys(out))


def _judge_by_claims(entry: Entry, base: dict[str, Any]) -> dict[str, Any]:
    verdicts = {cid: claim_verdict(cid) for cid in entry.claims}
    names = ", ".join(entry.claims)
    garbled = entry.garbled
    extra: dict[str, Any] = {}
    if garbled and entry.reconstruction:
        extra = {
            "reconstruction": entry.reconstruction,
            "correct": _with_reconstruction(entry),
            "edits": _edit_dicts(
                entry.compare or entry.printed,
                entry.reconstruction,
                "conversion",
                torn=bool(entry.raw.get("printed_cont")),
            ),
        }
    if all(v.holds for v in verdicts.values()):
        conv = "; ".join(sorted({v.convention for v in verdicts.values() if v.convention})) or None
        kinds = sorted({v.certificate.kind for v in verdicts.values()})
        if garbled:
            verdict = "garbled"
            reason = f"conversion damage; the reconstruction is decided by the claim(s) {names}, which hold"
            extra["correction"] = {"verdict": "holds", "certificate": f"claims {names}"}
        else:
            verdict = "holds-with-convention" if conv else "holds"
            reason = f"decided by the claim(s) {names}"
        return {
            **base,
            **extra,
            "verdict": verdict,
            "convention": conv,
            "reason": reason,
            "certificate": {"kind": "+".join(kinds), "detail": f"see {names}"},
        }
    if all(v.verdict in ("holds", HOLDS_GENERICALLY) for v in verdicts.values()):
        generic = [cid for cid, v in verdicts.items() if v.verdict == HOLDS_GENERICALLY]
        return {
            **base,
            **extra,
            "verdict": "garbled" if garbled else "holds-generically",
            "reason": f"decided by the claim(s) {names}; {', '.join(generic)} hold only generically",
            "exceptional": "; ".join(_exceptional(verdicts[c]) for c in generic),
            "certificate": {"kind": "ideal-reduction", "detail": f"see {names}"},
        }
    failed = [cid for cid, v in verdicts.items() if v.verdict == "fails"]
    if failed:
        v = verdicts[failed[0]]
        out = {
            **base,
            **extra,
            "verdict": "garbled+wrong-claim" if garbled else "wrong-claim",
            "reason": f"the claim {failed[0]} fails (exact counterexample)",
            "certificate": v.certificate.as_json(),
        }
        return _claim_correction(entry, out)
    return {
        **base,
        **extra,
        "verdict": "unproven",
        "reason": f"the claim(s) {names} are not all decided",
        "certificate": {"kind": "none", "detail": "; ".join(v.certificate.detail for v in verdicts.values())},
    }


def _claim_correction(entry: Entry, out: dict[str, Any]) -> dict[str, Any]:
    """A wrong claim's correction in the paper's words, verified by the claims it names."""
    correct = entry.raw.get("correction")
    if correct is None:
        return out
    by = list(entry.raw.get("correction_claims", []))
    verdicts = {cid: claim_verdict(cid).verdict for cid in by}
    ok = bool(by) and all(v == "holds" for v in verdicts.values())
    out.update(
        correct=correct,
        edits=_prose_edits(entry.printed, correct, "authors"),
        correction={
            "verdict": "holds" if ok else "unproven",
            "certificate": "claims " + ", ".join(f"{c} ({v})" for c, v in verdicts.items()) if by else "none",
        },
    )
    out["reason"] += (
        f"; the corrected sentence is decided by {', '.join(by)}, which hold"
        if ok
        else "; the corrected sentence is not verified"
    )
    return out


def _judge_vacuous(entry: Entry, base: dict[str, Any]) -> dict[str, Any]:
    """A step of a proof that assumes a hypothesis, e.g. the contrary of the lemma in a proof by
    contradiction. The step can only be checked in the configuration the hypothesis describes; when the
    hypothesis is empty (the claims ``hypothesis_empty`` prove it never holds), there is nothing to check
    the step in, and checking it in the true configuration instead says nothing about the step."""
    empty = list(entry.raw["hypothesis_empty"])
    hv = {cid: claim_verdict(cid) for cid in empty}
    hyp = entry.raw.get("hypothesis", "the proof's hypothesis")
    of = entry.raw.get("hypothesis_of", "the proof")
    if not all(v.holds for v in hv.values()):
        return {
            **base,
            "verdict": "unproven",
            "hypothesis": hyp,
            "reason": f"a step of {of}, under the hypothesis {hyp}; the claims that should show the "
            f"hypothesis empty ({', '.join(empty)}) do not all hold, and the step is not checked under it",
            "certificate": {"kind": "none", "detail": "not checked under the hypothesis"},
        }
    true_config = {cid: claim_verdict(cid).verdict for cid in entry.claims}
    also = (
        "; in the true configuration, where the hypothesis fails, the statement "
        + ", ".join(f"{c}: {v}" for c, v in true_config.items())
        + " (not a verdict on the step)"
        if true_config
        else ""
    )
    return {
        **base,
        "verdict": "vacuous",
        "hypothesis": hyp,
        "true_configuration": true_config,
        "reason": f"a step of {of}, which assumes {hyp}; that hypothesis never holds "
        f"({', '.join(empty)}: holds), so there is no configuration to check the step in{also}",
        "certificate": {
            "kind": "+".join(sorted({v.certificate.kind for v in hv.values()})),
            "detail": f"the hypothesis is empty: see {', '.join(empty)}",
        },
    }


# -- cross-references and citations, against the committed paper data -------------------------------


def resolve_citation(
    authors: list[str], et_al: bool, year: str, refs: list[dict[str, Any]]
) -> dict[str, Any]:
    """The reference-list entries a citation (surnames, 'et al.', year) can mean, and whether one fits."""

    def same_authors(r: dict[str, Any]) -> bool:
        ra = r["authors"]
        if et_al:
            return bool(ra) and ra[0] == authors[0] and len(ra) >= 3
        return ra == authors

    exact = [r for r in refs if same_authors(r) and r["year"] == year]
    same = [r for r in refs if same_authors(r)]
    near = [r for r in refs if r["year"] == year and authors and authors[-1] in r["authors"]]
    return {
        "exact": exact,
        "other_years": [r for r in same if r["year"] != year],
        "same_year_coauthored": [r for r in near if r not in exact],
    }


def reference_year_conflict(ref: dict[str, Any]) -> bool:
    """The entry's year differs from every date in its own text (a conference date, a patent date)."""
    years = ref.get("years_in_text") or []
    return bool(years) and ref["year"] not in years


def _cite_name(r: dict[str, Any]) -> str:
    a = r["authors"]
    who = a[0] if len(a) == 1 else (" and ".join(a) if len(a) == 2 else f"{a[0]} et al.")
    return f"{who} ({r['year']})"


def _judge_reference(entry: Entry, base: dict[str, Any]) -> dict[str, Any]:
    from .paper_data import load as paper_data

    data = paper_data()
    if entry.kind == "xref":
        ref, means = entry.raw["ref"], entry.raw.get("means", entry.raw["ref"])
        labels = data["labels"]
        target = labels.get(ref)
        meant = labels.get(means)
        detail = (
            f"{ref}: "
            + (target["statement"] if target else "no such label in the paper")
            + (f" | {means}: {meant['statement']}" if means != ref and meant else "")
        )
        if target is None or meant is None:
            verdict, reason = "typo", f"the paper has no {ref if target is None else means}"
        elif means == ref:
            verdict, reason = "holds", f"{ref} exists and says what the sentence refers to"
        else:
            verdict = "typo"
            reason = (
                f"{ref} exists but states something else; the sentence refers to {means} "
                "(a reading of both statements, recorded in the certificate)"
            )
        if entry.claims:
            detail += " | claims: " + ", ".join(f"{c}: {claim_verdict(c).verdict}" for c in entry.claims)
        by = list(entry.raw.get("correction_claims", []))
        correction = None
        if (
            means != ref and meant is not None
        ):  # the corrected reference: its target exists and its claims hold
            ok = all(claim_verdict(c).holds for c in by)
            correction = {
                "verdict": "holds" if ok and by else "unproven",
                "certificate": f"{means} exists; "
                + (
                    ", ".join(f"{c} holds" for c in by)
                    if ok and by
                    else "its statement is not decided by a claim"
                ),
            }
        return {
            **base,
            "verdict": verdict,
            "reason": reason,
            "correct": entry.raw.get("correction"),
            "correction": correction,
            "edits": [{"old": ref, "new": means, "count": 1, "by": "authors", "prose": True}]
            if means != ref
            else [],
            "certificate": {"kind": "reading", "detail": detail},
        }
    cite = entry.raw["cite"]
    found = next((c for c in data["citations"] if c["text"] == cite), None)
    if found is None:
        return {
            **base,
            "verdict": "unproven",
            "reason": f"the citation {cite!r} is not in the paper data",
            "certificate": {"kind": "none", "detail": "not found"},
        }
    res = resolve_citation(found["authors"], found["et_al"], found["year"], data["references"])
    conflicts = [r for r in res["exact"] if reference_year_conflict(r)]
    fixed_ok = None
    if entry.raw.get("correction_year") or entry.raw.get("reference_fix"):
        # the correction: the citation as corrected, against the reference list as corrected
        fa = list(entry.raw.get("correction_authors") or found["authors"])
        fy = entry.raw.get("correction_year") or found["year"]
        fix_from, fix_to = (entry.raw.get("reference_fix") or [None, None])[:2]
        refs = [
            {**r, "year": fix_to} if fix_from and r["year"] == fix_from and r["authors"][:1] == fa[:1] else r
            for r in data["references"]
        ]
        fres = resolve_citation(fa, bool(entry.raw.get("correction_et_al")), fy, refs)
        fixed_ok = len(fres["exact"]) == 1 and not reference_year_conflict(fres["exact"][0])
    lines = []
    if res["exact"]:
        lines.append("matches: " + "; ".join(r["text"][:120] for r in res["exact"]))
    for r in res["other_years"] + res["same_year_coauthored"]:
        lines.append("candidate: " + r["text"][:120])
    for r in conflicts:
        lines.append(f"its own text dates it {', '.join(r['years_in_text'])}, not {r['year']}")
    if res["exact"] and not conflicts:
        verdict, reason = "holds", "the reference list has this entry"
    elif conflicts:
        verdict = "typo"
        reason = (
            f"the reference list has {_cite_name(conflicts[0])}, but the entry's own text dates it "
            f"{', '.join(conflicts[0]['years_in_text'])}"
        )
    else:
        verdict = "typo"
        reason = "no entry of the reference list has these authors and this year" + (
            "; candidates: "
            + ", ".join(_cite_name(r) for r in res["other_years"] + res["same_year_coauthored"])
            if res["other_years"] or res["same_year_coauthored"]
            else ""
        )
    if fixed_ok is not None:
        reason += "; the corrected citation " + (
            "resolves to exactly one consistent entry" if fixed_ok else "does not resolve either"
        )
    return {
        **base,
        "verdict": verdict,
        "reason": reason,
        "correct": entry.raw.get("correction"),
        "edits": _citation_edits(entry) if verdict != "holds" else [],
        "correction": {"verdict": "holds" if fixed_ok else "unproven", "certificate": "reference list"}
        if fixed_ok is not None
        else None,
        "certificate": {"kind": "reference-list", "detail": "; ".join(lines) or "no candidate"},
    }


def _citation_edits(entry: Entry) -> list[dict[str, Any]]:
    """The edits of a citation finding: the citation in the sentence, and the year of the list's entry."""
    out = []
    if entry.raw.get("correction_year") or entry.raw.get("correction_authors"):
        out += _prose_edits(entry.printed, entry.raw.get("correction") or entry.printed, "authors")
    if entry.raw.get("reference_fix"):
        old, new = entry.raw["reference_fix"][:2]
        out.append(
            {"old": old, "new": new, "count": 1, "by": "authors", "prose": True, "in": "reference list"}
        )
    return out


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
