"""Run the verification: every registered claim, then every entry of the paper catalog.

Outputs: the table on stdout (id, paper location, verdict, seconds, with the total time), the JSON of
all verdicts (``report.json``) and the errata sheet (``REPORT.md``). Both files are committed and
deterministic: they hold no timings (those go to stdout only), and nothing outside the repository is read
(the paper's text enters through the committed ``proofs/errata/paper_data.json``).
"""

from __future__ import annotations

import json
import re
import time
import traceback
from collections import Counter
from pathlib import Path
from typing import Any

from ..kernel.registry import CLAIMS, Claim

ROOT = Path(__file__).resolve().parents[2]
VOLATILE = ("seconds",)  # fields that differ between runs: printed on stdout, never written


def run_claim(c: Claim) -> dict[str, Any]:
    """One claim's verdict as a JSON-able dict (``_verdict`` keeps the Verdict object, not written)."""
    t0 = time.perf_counter()
    try:
        v = c.verdict()
    except Exception as exc:  # a derivation that crashes is reported, not hidden
        return {
            "id": c.id,
            "where": c.where,
            "statement": c.statement,
            "verdict": "error",
            "certificate": {"kind": "none", "detail": f"{type(exc).__name__}: {exc}"},
            "convention": c.convention,
            "seconds": round(time.perf_counter() - t0, 3),
            "traceback": traceback.format_exc(limit=3),
        }
    return {
        "id": c.id,
        "where": c.where,
        "statement": c.statement,
        "relation": c.relation,
        "verdict": v.verdict,
        "certificate": v.certificate.as_json(),
        "convention": v.convention,
        "labelling": v.labelling,
        "witness": v.witness,
        "seconds": round(v.seconds, 3),
        "_verdict": v,
    }


def _echo_header() -> None:
    print(f"{'claim':<46} {'paper':<40} {'verdict':<12} {'s':>6}")


def _echo(r: dict[str, Any]) -> None:
    print(f"{r['id']:<46} {str(r.get('where'))[:40]:<40} {r['verdict']:<12} {r['seconds']:>6.2f}", flush=True)


def run_claims(claims: list[Claim], echo: bool = False) -> list[dict[str, Any]]:
    out = []
    if echo:
        _echo_header()
    for c in claims:
        r = run_claim(c)
        out.append(r)
        if echo:
            _echo(r)
    return out


def run_entry(entry: Any) -> dict[str, Any]:
    """One catalog entry's verdict (an entry whose judging crashes is reported, not hidden)."""
    from .catalog import judge

    t0 = time.perf_counter()
    try:
        r = judge(entry)
    except Exception as exc:  # reported, not hidden
        r = {
            "id": f"paper.{entry.id}",
            "where": entry.where,
            "printed": entry.printed,
            "verdict": "error",
            "certificate": {"kind": "none", "detail": f"{type(exc).__name__}: {exc}"},
        }
    r["seconds"] = round(time.perf_counter() - t0, 3)  # for the table on stdout; never written
    return r


def run_catalog(prefix: str = "", echo: bool = False) -> list[dict[str, Any]]:
    """Judge every entry of the paper catalog (the printed formulas) against the derivations."""
    from .catalog import load

    out = []
    for entry in load():
        if not f"paper.{entry.id}".startswith(prefix):
            continue
        r = run_entry(entry)
        out.append(r)
        if echo:
            _echo(r)
    return out


#: the items that ``make verify`` measured slowest (its "slowest:" line), each deriving what no other item
#: derives first: the workers take them before the others, so that none is left deciding one of them at
#: the end while the others idle (paper.appendix1.foci_normal_form came last but four, for 5-7 s). A hint
#: for the order of the work only: the results do not depend on it (tests/test_pool.py).
SLOW_FIRST = (
    "paper.appendix1.foci_normal_form",
    "note1.catadioptric.3d",
    "theorem1.corollary1.conformal",
    "note1.catadioptric.2d",
    "paper.appendix1.TRCRTT",  # after foci_normal_form, which derives (and shares) its chain of matrices
)


class _Items:
    """The claims, then the catalog entries, as :func:`proofs.errata.pool.run_parallel` sees them."""

    def __init__(self, claims: list[Claim], entries: list[Any]):
        self.claims, self.entries = claims, entries

    def __len__(self) -> int:
        return len(self.claims) + len(self.entries)

    def item_id(self, i: int) -> str:
        k = len(self.claims)
        return self.claims[i].id if i < k else f"paper.{self.entries[i - k].id}"

    def slow_first(self) -> list[int]:
        """The items of :data:`SLOW_FIRST` in this run, in that order (handed out first)."""
        where = {self.item_id(i): i for i in range(len(self))}
        return [where[x] for x in SLOW_FIRST if x in where]

    def run(self, i: int) -> dict[str, Any]:
        k = len(self.claims)
        return run_claim(self.claims[i]) if i < k else run_entry(self.entries[i - k])

    def needs(self, i: int) -> list[str]:
        if i < len(self.claims):
            return []
        from .catalog import claims_read

        return claims_read(self.entries[i - len(self.claims)])

    def claim_of(self, i: int) -> str | None:
        return self.claims[i].id if i < len(self.claims) else None

    def install(self, verdicts: dict[str, Any]) -> None:
        from .catalog import SETTLED

        SETTLED.update(verdicts)

    def failed(self, i: int, why: str) -> dict[str, Any]:
        if i < len(self.claims):
            c = self.claims[i]
            return {
                "id": c.id,
                "where": c.where,
                "statement": c.statement,
                "verdict": "error",
                "certificate": {"kind": "none", "detail": f"worker: {why.splitlines()[0]}"},
                "convention": c.convention,
                "seconds": 0.0,
                "traceback": why,
            }
        e = self.entries[i - len(self.claims)]
        return {
            "id": f"paper.{e.id}",
            "where": e.where,
            "printed": e.printed,
            "verdict": "error",
            "certificate": {"kind": "none", "detail": f"worker: {why.splitlines()[0]}"},
            "seconds": 0.0,
        }


def run_all(prefix: str = "", echo: bool = False, jobs: int = 1) -> list[dict[str, Any]]:
    """Every claim, then every catalog entry, whose id starts with ``prefix``.

    ``jobs > 1``: decided in that many worker processes (:mod:`proofs.errata.pool`), the same results in
    the same order; each result then carries the outcome of the independent re-check of its certificate
    (``_recheck``) instead of the verdict object (``_verdict``, which only a single process keeps).
    """
    claims = [c for c in CLAIMS.values() if c.id.startswith(prefix)]
    if jobs <= 1:
        return run_claims(claims, echo=echo) + run_catalog(prefix, echo=echo)
    from .catalog import load
    from .pool import run_parallel

    entries = [e for e in load() if f"paper.{e.id}".startswith(prefix)]
    if echo:
        _echo_header()
    return run_parallel(_Items(claims, entries), jobs, on_result=_echo if echo else None)


def independent_recheck(results: list[dict[str, Any]]) -> tuple[int, int, list[str]]:
    """Re-check every certificate of a run with :mod:`proofs.kernel.independent` (no engine code).

    A certificate is a result dict with a ``_verdict`` whose verdict is holds, holds-generically or fails
    (dicts without ``_verdict`` are skipped), or one re-checked in the worker that decided it
    (``_recheck``: ok, reason, seconds). Returns (re-checked, certificates, failures); each failure is
    ``"id: the check that failed"``. A Verdict shared by several dicts is re-checked once (cached).
    """
    from ..kernel.independent import FAILS, HOLDS_LIKE, recheck_verdict

    done, total, failing = 0, 0, []
    for r in results:
        if "_recheck" in r:  # re-checked in the worker that decided it (run_all with jobs > 1)
            ok, reason, _ = r["_recheck"]
        else:
            v = r.get("_verdict")
            if v is None or getattr(v, "verdict", None) not in (*HOLDS_LIKE, FAILS):
                continue
            out = recheck_verdict(v)
            ok, reason = out.ok, out.reason
        total += 1
        if ok:
            done += 1
        else:
            failing.append(f"{r.get('id')}: {reason}")
    return done, total, failing


def public(results: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """The results as written: no private fields (``_verdict``) and no timings."""
    return [{k: v for k, v in r.items() if not k.startswith("_") and k not in VOLATILE} for r in results]


def stable(results: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """The results without the fields that change from run to run (timings); the same as :func:`public`."""
    return public(results)


def json_text(results: list[dict[str, Any]]) -> str:
    """``report.json`` as written."""
    return json.dumps(public(results), indent=1, default=str) + "\n"


def outputs(results: list[dict[str, Any]], json_path: str | None, report_path: str | None) -> dict[str, str]:
    """The committed files a run produces: path -> text."""
    out = {}
    if json_path:
        out[json_path] = json_text(results)
    if report_path:
        out[report_path] = errata_markdown(results)
    return out


def drift(results: list[dict[str, Any]], json_path: str | None, report_path: str | None) -> str:
    """A unified diff of the committed files against what this run writes ("" when they agree). The test
    suite (``tests/test_report.py``) and ``python -m proofs ... --check`` both use it."""
    import difflib

    chunks = []
    for path, fresh in outputs(results, json_path, report_path).items():
        p = Path(path)
        old = p.read_text() if p.exists() else ""
        if old != fresh:
            chunks.append(
                "".join(
                    difflib.unified_diff(
                        old.splitlines(keepends=True),
                        fresh.splitlines(keepends=True),
                        fromfile=f"{path} (committed)",
                        tofile=f"{path} (this run)",
                    )
                )
            )
    return "".join(chunks)


def write_outputs(
    results: list[dict[str, Any]], total: float, json_path: str | None, report_path: str | None
) -> None:
    for path, text in outputs(results, json_path, report_path).items():
        Path(path).write_text(text)


# -- the errata sheet ---------------------------------------------------------------------------------

#: every verdict a printed item can get, in the order the header counts them
VERDICTS = [
    "typo",
    "garbled",
    "garbled+typo",
    "garbled+wrong-claim",
    "wrong-claim",
    "holds-generically",
    "holds-with-convention",
    "holds",
    "vacuous",
    "unproven",
    "error",
    "definition",
    "cited",
]
FINDING_VERDICTS = (
    "typo",
    "garbled",
    "garbled+typo",
    "garbled+wrong-claim",
    "wrong-claim",
    "holds-generically",
)
FORMULA_KINDS = ("formula", "matrix", "point", "pair")
WHO = {
    "authors": "the authors",
    "conversion": "the PDF conversion",
    "cannot tell": "cannot tell (the authors or the conversion)",
}


def _covering_pieces(entries: list[Any]) -> list[str]:
    from .paper_data import squash

    out = []
    for e in entries:
        out.append(squash(e.printed))
        out.extend(squash(x) for x in e.raw.get("printed_cont", []) or [])
    return [p for p in out if p]


def display_coverage(entries: list[Any], data: dict[str, Any] | None = None) -> tuple[int, int]:
    """(display blocks of the paper covered by a catalog entry, display blocks), from the paper data."""
    from .paper_data import load as paper_data

    data = data or paper_data()
    pieces = _covering_pieces(entries)
    covered = sum(
        1 for d in data["displays"] if d["tex"] and any(p in d["tex"] or d["tex"] in p for p in pieces)
    )
    return covered, len(data["displays"])


def inline_covered(span: dict[str, Any], pieces: list[str]) -> bool:
    """An inline math piece of the paper is covered when an entry prints it: as the whole formula (a display
    the conversion continued inline), or inside a catalogued sentence at the same place (its context in the
    paper agrees with the sentence around it)."""
    t = span["tex"]
    tok = "$" + t + "$"
    for p in pieces:
        if p == t or ("$" not in p and t in p and len(t) >= 0.5 * len(p)):
            return True
        for m in re.finditer(re.escape(tok), p):
            left, right = p[: m.start()], p[m.end() :]
            n_l, n_r = min(len(left), len(span["before"])), min(len(right), len(span["after"]))
            if (n_l == 0 or left[-n_l:] == span["before"][-n_l:]) and (
                n_r == 0 or right[:n_r] == span["after"][:n_r]
            ):
                return True
    return False


def inline_coverage(entries: list[Any], data: dict[str, Any] | None = None) -> dict[str, tuple[int, int]]:
    """Per section of the paper: (inline math pieces covered by the catalog, inline math pieces)."""
    from .paper_data import load as paper_data

    data = data or paper_data()
    pieces = _covering_pieces(entries)
    out: dict[str, list[int]] = {}
    for span in data["inline"]:
        c = out.setdefault(span["section"], [0, 0])
        c[0] += inline_covered(span, pieces)
        c[1] += 1
    return {k: (v[0], v[1]) for k, v in out.items()}


def references_status(data: dict[str, Any] | None = None) -> dict[str, Any]:
    """Every cross-reference resolved against the labels, every citation against the reference list."""
    from .catalog import reference_year_conflict, resolve_citation
    from .paper_data import load as paper_data

    data = data or paper_data()
    labels = data["labels"]
    xrefs = [{**x, "resolved": x["target"] in labels} for x in data["crossrefs"]]
    cites = []
    cited: set[int] = set()
    for c in data["citations"]:
        res = resolve_citation(c["authors"], c["et_al"], c["year"], data["references"])
        ok = len(res["exact"]) == 1 and not reference_year_conflict(res["exact"][0])
        for r in res["exact"]:
            cited.add(data["references"].index(r))
        cites.append({**c, "resolved": ok, "match": [_ref_key(r) for r in res["exact"]]})
    uncited = [r for k, r in enumerate(data["references"]) if k not in cited]
    conflicts = [r for r in data["references"] if reference_year_conflict(r)]
    return {"crossrefs": xrefs, "citations": cites, "uncited": uncited, "year_conflicts": conflicts}


def _squash_words(t: str) -> str:
    return re.sub(r"\W+", "", t)


def _ref_key(r: dict[str, Any]) -> str:
    a = r["authors"]
    who = a[0] if len(a) == 1 else (" and ".join(a) if len(a) == 2 else f"{a[0]} et al.")
    return f"{who} {r['year']}"


def _cell(s: Any) -> str:
    """Plain text for a table cell: one line, no math, ``|`` escaped."""
    t = str(s if s is not None else "").replace("\n", " ").replace("|", "\\|")
    return t.replace("*", "\\*").replace("_", "\\_").replace("<", "&lt;")


def _text(s: Any) -> str:
    """Running text of the catalog or the engine for the sheet: quoted LaTeX and code-like fragments
    (``'\\sqrt{..}'``, ``n_z**2``) become code spans and a stray ``$`` is escaped, so nothing is read as
    math or emphasis by accident."""
    t = " ".join(str(s or "").split())
    quoted = re.compile(r"(?<![\w}])'([^'\n]*?[\\^_*$][^'\n]*?)'(?!\w)")
    out, last = [], 0
    for m in quoted.finditer(t):
        out.append(_plain(t[last : m.start()]))
        out.append("`" + m.group(1).replace("`", "'") + "`")
        last = m.end()
    out.append(_plain(t[last:]))
    return "".join(out)


def _plain(t: str) -> str:
    """Text outside code spans: a word with a LaTeX command becomes code, ``$``, ``*`` and ``_`` are
    escaped, so the rest is read as text."""
    out = []
    for word in re.split(r"(\s+)", t):
        if "\\" in word:
            core = word.rstrip(".,;:")
            out.append("`" + core.replace("`", "'") + "`" + word[len(core) :])
        else:
            out.append(word.replace("$", "\\$").replace("*", "\\*").replace("_", "\\_"))
    return "".join(out)


def _code(s: Any) -> str:
    t = " ".join(str(s or "").split()).replace("`", "'")
    return f"`{t}`"


def _renderable(tex_: str) -> bool:
    from .edits import balanced

    return bool(tex_.strip()) and balanced(tex_) and "$" not in tex_


def _display(tex_: str) -> list[str]:
    """A formula as display math (a ``math`` block), or as code when it is not valid LaTeX."""
    t = tex_.strip()
    if not _renderable(t):
        return ["```text", t, "```"]
    return ["```math", t, "```"]


def _inline(tex_: str) -> str:
    t = " ".join(tex_.split())
    if not _renderable(t) or "\\\\" in t or "\\begin" in t:
        return _code(t)
    return f"${t}$"


def _prose(text: str) -> str:
    """A sentence as printed (its inline math kept as the paper's ``$...$``)."""
    return " ".join(text.split())


def _edit_line(r: dict[str, Any]) -> str | None:
    parts = []
    for e in r.get("edits") or []:
        where = f" ({e['in']})" if e.get("in") else ""
        times = f" ({e['count']} places)" if e.get("count", 1) > 1 else ""
        by = " (the conversion's damage)" if e.get("by") == "conversion" else ""
        if e.get("rewrite"):
            parts.append("the formula is put back together as below" + by)
        elif e.get("prose"):
            parts.append(f"“{_prose(e['old'])}” → “{_prose(e['new'])}”{where}{times}")
        else:
            parts.append(f"{_inline(e['old'])} → {_inline(e['new'])}{times}{by}")
    return "; ".join(parts) if parts else None


def _who(r: dict[str, Any]) -> str:
    a = r.get("attribution") or ""
    if a.startswith("conversion; the remaining edit: "):
        rest = a.split(": ", 1)[1]
        return f"the PDF conversion (the damage); the remaining edit: {WHO.get(rest, rest)}"
    return WHO.get(a, a or "-")


def _finding(n: int, r: dict[str, Any], entry: Any) -> list[str]:
    rid = r["id"].removeprefix("paper.")
    lines = [f"### {n}. {r.get('where')}: {r['verdict']}", ""]
    lines += [f"Whose error: {_who(r)}. Entry `{rid}`.", ""]
    formula = entry.kind in FORMULA_KINDS
    from .catalog import item_text

    printed = item_text(entry) if formula else entry.printed
    cont = entry.raw.get("printed_cont") or []
    if formula and entry.garbled and cont:
        lines += [f"Printed, in {1 + len(cont)} pieces the conversion tore apart:", ""]
        for piece in [entry.printed, *cont]:
            lines += [*_display(piece), ""]
    else:
        lines += ["Printed:", ""]
        lines += _display(printed) if formula else ["> " + _prose(printed)]
        lines.append("")
    edit = _edit_line(r)
    if edit:
        lines += [f"Edit: {edit}.", ""]
    correct = r.get("correct")
    if correct and correct != printed:
        label = (
            "The derivation gives (no single edit of the printed text makes it hold):"
            if r.get("derived")
            else "Corrected:"
        )
        lines.append(label)
        lines.append("")
        as_math = formula or r.get("derived")
        lines += _display(correct) if as_math else ["> " + _prose(correct)]
        lines.append("")
    if r.get("finding"):
        lines += [f"Why: {r['finding']}", ""]
    if r.get("damage") and r["verdict"].startswith("garbled"):
        lines += [f"What the conversion did: {_text(r['damage'])}", ""]
    if r.get("exceptional"):
        lines += [f"Holds except on: {_text(r['exceptional'])}.", ""]
    lines += [f"Check: {_text(r.get('reason'))}.", ""]
    cert = r.get("certificate") or {}
    pv = r.get("printed_verdict")
    if cert.get("kind") == "counterexample":
        lines += [f"Counterexample (the printed formula): {_code(cert.get('detail'))}", ""]
    elif cert.get("kind") in ("reference-list", "reading"):  # the paper's own words, its math kept
        lines += [f"Evidence ({cert['kind']}): {_prose(cert.get('detail') or '')}", ""]
    if pv and pv.get("verdict") == "unreadable":
        lines += [f"Reading the printed formula: {_code(pv.get('detail'))}", ""]
    corr = r.get("correction")
    if corr:
        lines += [f"The correction: {corr['verdict']} ({_text(corr['certificate'])}).", ""]
    return lines


def _count_line(label: str, counts: Counter[str], total: int) -> str:
    known = [k for k in VERDICTS if counts.get(k)]
    other = sorted(k for k in counts if k not in VERDICTS)
    parts = [f"{k} {counts[k]}" for k in known + other]
    return f"**{label}:** {total}: " + ", ".join(parts) + "."


def _section_of(where: str) -> str:
    w = where or ""
    m = re.match(r"(Sec\. \d+(?:\.\d+)?|Appendix \d+|Note \d+|References)", w)
    return m.group(1) if m else w.split(",")[0]


def errata_markdown(results: list[dict[str, Any]]) -> str:
    """The errata sheet: findings in the paper's order, conventions, exceptional sets, proof steps under an
    empty hypothesis, cross-references and citations, then every item and claim (collapsed)."""
    from .catalog import load
    from .paper_data import load as paper_data

    data = paper_data()
    entries = load()
    by_id = {f"paper.{e.id}": e for e in entries}
    pub = public(results)
    rows = [r for r in pub if r["id"].startswith("paper.")]
    order = {f"paper.{e.id}": k for k, e in enumerate(entries)}
    rows.sort(key=lambda r: order.get(r["id"], 10**6))
    claims = [r for r in pub if not r["id"].startswith("paper.")]
    counts = Counter(r["verdict"] for r in rows)
    ccounts = Counter(r["verdict"] for r in claims)
    findings = [r for r in rows if r["verdict"] in FINDING_VERDICTS]
    dc = display_coverage(entries, data)
    ic = inline_coverage(entries, data)
    ic_total = (sum(v[0] for v in ic.values()), sum(v[1] for v in ic.values()))
    refs = references_status(data)
    bad_x = [x for x in refs["crossrefs"] if not x["resolved"]]
    bad_c = [c for c in refs["citations"] if not c["resolved"]]
    src = data.get("source") or {}
    failing_claims = [r["id"] for r in claims if r["verdict"] != "holds"]
    lines = [
        "# Errata: Geyer & Daniilidis, *Catadioptric Projective Geometry* (IJCV 2001)",
        "",
        "Generated by `make verify` (`python -m proofs --json report.json --report REPORT.md`) from the "
        "repository alone: the catalog of the paper as printed (`proofs/errata/paper_catalog.toml`), the "
        "paper data (`proofs/errata/paper_data.json`, math spans, labels, citations and references of the "
        f"paper text with SHA-256 `{str(src.get('sha256', 'none'))[:16]}…`) and the derivations. "
        "Do not edit. "
        "How to read a verdict: see the README.",
        "",
        _count_line("Printed items", counts, len(rows)),
        _count_line("Derivation claims", ccounts, len(claims))
        + (f" Not holding: {', '.join(f'`{c}`' for c in failing_claims)}." if failing_claims else ""),
        "",
        f"**Coverage:** displays: {dc[0]} of the {dc[1]} `$$` blocks of the paper are in the catalog; inline "
        f"math: {ic_total[0]} of {ic_total[1]} pieces are in catalogued sentences or formulas; "
        f"cross-references: {len(refs['crossrefs']) - len(bad_x)} of {len(refs['crossrefs'])} "
        "name an existing "
        f"label; citations: {len(refs['citations']) - len(bad_c)} of {len(refs['citations'])} resolve to one "
        f"consistent entry of the {len(data['references'])} references.",
        "",
        f"## Findings, in the paper's order ({len(findings)})",
        "",
        "A finding is an item whose verdict is typo, garbled, garbled+typo, wrong-claim or "
        "holds-generically. "
        "Each gives the printed item, the smallest edit that makes it hold (checked by the engine like the "
        "printed formula), the corrected item and whose error it is.",
        "",
        "| # | where | verdict | whose error | entry |",
        "|---|---|---|---|---|",
    ]
    for n, r in enumerate(findings, 1):
        lines.append(
            f"| {n} | {_cell(r.get('where'))} | {r['verdict']} | {_cell(_who(r))} "
            f"| `{r['id'].removeprefix('paper.')}` |"
        )
    lines.append("")
    for n, r in enumerate(findings, 1):
        lines += _finding(n, r, by_id[r["id"]])
    lines += _conventions_section(rows)
    lines += _generic_section(rows, claims)
    lines += _vacuous_section(rows)
    lines += _undecided_section(rows)
    lines += _references_section(refs, rows, data)
    lines += _coverage_section(ic)
    lines += _items_section(rows, by_id)
    lines += _claims_section(claims)
    return "\n".join(lines).rstrip() + "\n"


def _conventions_section(rows: list[dict[str, Any]]) -> list[str]:
    conv = [r for r in rows if r["verdict"] == "holds-with-convention"]
    groups: dict[str, list[dict[str, Any]]] = {}
    for r in conv:
        groups.setdefault(r.get("convention") or "", []).append(r)
    lines = [f"## Holds with a convention ({len(conv)})", ""]
    lines += ["These items hold once a convention the paper announces (or implies) is applied.", ""]
    for c, rs in groups.items():
        lines += [f"- Convention: {_text(c)}. Items ({len(rs)}):", ""]
        lines += [f"  - `{r['id'].removeprefix('paper.')}` ({r.get('where')})" for r in rs]
        lines.append("")
    return lines


def _generic_section(rows: list[dict[str, Any]], claims: list[dict[str, Any]]) -> list[str]:
    gen = [r for r in rows if r.get("exceptional")]
    cgen = [r for r in claims if r["verdict"] == "holds-generically"]
    lines = [f"## Holds only generically: the exceptional sets ({len(gen)})", ""]
    if not gen:
        lines += [
            "No printed item holds only generically: every relation proved is proved on the whole domain.",
            "",
        ]
    for r in gen:
        lines += [
            f"- `{r['id'].removeprefix('paper.')}` ({r.get('where')}): {r['verdict']}; exceptional set: "
            f"{_text(r['exceptional'])}.",
            "",
        ]
    if cgen:
        lines += [
            "Derivation claims that hold only generically: " + ", ".join(f"`{r['id']}`" for r in cgen) + ".",
            "",
        ]
    return lines


def _vacuous_section(rows: list[dict[str, Any]]) -> list[str]:
    vac = [r for r in rows if r["verdict"] == "vacuous"]
    lines = [f"## Proof steps under an empty hypothesis ({len(vac)})", ""]
    if not vac:
        return lines + ["None.", ""]
    lines += [
        "A step of a proof by contradiction is a statement about the configuration the proof assumes. "
        "When the "
        "assumption never holds, there is no configuration to check the step in; that the statement holds in "
        "the true configuration is no verdict on the step.",
        "",
    ]
    for r in vac:
        true = ", ".join(f"`{c}` {v}" for c, v in (r.get("true_configuration") or {}).items())
        lines += [
            f"- `{r['id'].removeprefix('paper.')}` ({r.get('where')}), under {r.get('hypothesis')}: "
            f"“{_prose(r.get('printed') or '')}” In the true configuration: {true or 'not checked'}.",
            "",
        ]
    return lines


def _undecided_section(rows: list[dict[str, Any]]) -> list[str]:
    und = [r for r in rows if r["verdict"] in ("unproven", "error")]
    lines = [f"## Not decided ({len(und)})", ""]
    if not und:
        return lines + ["Every catalogued item is decided.", ""]
    for r in und:
        lines += [
            f"- `{r['id'].removeprefix('paper.')}` ({r.get('where')}): {r['verdict']}: "
            f"{_text(r.get('reason'))}.",
            "",
        ]
    return lines


def _references_section(refs: dict[str, Any], rows: list[dict[str, Any]], data: dict[str, Any]) -> list[str]:
    lines = ["## Cross-references and citations", ""]
    checked = {
        r["id"]: r
        for r in rows
        if r["id"].startswith("paper.")
        and r.get("certificate", {}).get("kind") in ("reading", "reference-list")
    }
    lines += [
        f"Every cross-reference of the text ({len(refs['crossrefs'])}) is resolved against the labels the "
        "paper "
        "defines, and every citation ({}) against the reference list; a mismatch, and a cross-reference "
        "whose "
        "target states something else, is a finding above.".format(len(refs["citations"])),
        "",
        "| where | reference | target | resolves | content read by |",
        "|---|---|---|---|---|",
    ]
    readers = [r for r in rows if (r.get("certificate") or {}).get("kind") == "reading"]
    for x in refs["crossrefs"]:
        key = _squash_words(x.get("sentence") or "")
        by = [r for r in readers if _squash_words(r.get("printed") or "") in key and x["target"] in str(r)]
        read = ", ".join(f"`{r['id'].removeprefix('paper.')}` ({r['verdict']})" for r in by) or "-"
        lines.append(
            f"| Sec. {x['section']} | {_cell(x['text'])} | {_cell(x['target'])} "
            f"| {'yes' if x['resolved'] else 'NO'} | {read} |"
        )
    lines += ["", "| where | citation | reference-list entry | resolves |", "|---|---|---|---|"]
    for c in refs["citations"]:
        lines.append(
            f"| Sec. {c['section']} | {_cell(c['text'])} | {_cell(', '.join(c['match']) or 'none')} "
            f"| {'yes' if c['resolved'] else 'NO'} |"
        )
    lines.append("")
    if refs["year_conflicts"]:
        lines += [
            "Reference-list entries whose year differs from the dates in their own text: "
            + "; ".join(
                f"{_ref_key(r)} (dated {', '.join(r['years_in_text'])})" for r in refs["year_conflicts"]
            )
            + ".",
            "",
        ]
    if refs["uncited"]:
        lines += [
            "Entries of the reference list no citation resolves to: "
            + "; ".join(_ref_key(r) for r in refs["uncited"])
            + ".",
            "",
        ]
    if checked:
        lines += [
            "Catalogued: "
            + ", ".join(f"`{k.removeprefix('paper.')}` ({v['verdict']})" for k, v in checked.items())
            + ".",
            "",
        ]
    return lines


def _coverage_section(ic: dict[str, tuple[int, int]]) -> list[str]:
    lines = [
        "## Inline math covered, by section",
        "",
        "| section | covered | inline pieces |",
        "|---|---|---|",
    ]
    for k, (c, n) in ic.items():
        lines.append(f"| {k} | {c} | {n} |")
    lines += [
        "",
        "An inline piece is covered when a catalogued sentence contains it at its place in the paper, or "
        "a catalogued formula is that piece; the rest are mostly names ($\\ell$, $R_i$) in sentences that "
        "state no result.",
        "",
    ]
    return lines


def _items_section(rows: list[dict[str, Any]], by_id: dict[str, Any]) -> list[str]:
    lines = [
        "## Every catalogued item",
        "",
        f"<details><summary>all {len(rows)} items, in the paper's order</summary>",
        "",
    ]
    current = None
    for n, r in enumerate(rows, 1):
        sec = _section_of(r.get("where") or "")
        if sec != current:
            if current is not None:
                lines.append("")
            lines += [
                f"**{sec}**",
                "",
                "| # | entry | where | verdict | decided by |",
                "|---|---|---|---|---|",
            ]
            current = sec
        cert = (r.get("certificate") or {}).get("kind", "")
        lines.append(
            f"| {n} | `{r['id'].removeprefix('paper.')}` | {_cell(r.get('where'))} | {r['verdict']} "
            f"| {_cell(cert)} |"
        )
    lines += ["", "</details>", ""]
    return lines


def _claims_section(claims: list[dict[str, Any]]) -> list[str]:
    lines = [
        "## Derivation claims",
        "",
        f"<details><summary>all {len(claims)} claims</summary>",
        "",
        "| claim | where | statement | verdict | certificate |",
        "|---|---|---|---|---|",
    ]
    for r in claims:
        cert = r.get("certificate", {}).get("kind", "")
        lines.append(
            f"| `{r['id']}` | {_cell(r.get('where'))} | {_cell(r.get('statement'))} | {r['verdict']} "
            f"| {cert} |"
        )
    lines += ["", "</details>"]
    return lines


def claims_table(ids: list[str] | tuple[str, ...], require_holds: bool = False) -> str:
    """Run registered claims and return their verdicts as a Markdown table (used by the lectures).

    With ``require_holds`` a claim that does not hold raises ``AssertionError`` (a lecture must not show
    a broken result silently).
    """
    rows = ["| claim | paper | statement | verdict | certificate | s |", "|---|---|---|---|---|---|"]
    for cid in ids:
        c = CLAIMS[cid]
        v = c.verdict()
        if require_holds and not v.holds:
            raise AssertionError(f"{cid}: {v.verdict}: {v.certificate.detail}")
        extra = f"; labelling: {v.labelling}" if v.labelling else ""
        rows.append(
            f"| `{cid}` | {c.where} | {c.statement} | **{v.verdict}**{extra} "
            f"| {v.certificate.kind} | {v.seconds:.2f} |"
        )
    return "\n".join(rows)
