"""Run the verification: every registered claim, then every entry of the paper catalog.

Outputs: the table on stdout (id, paper location, verdict, seconds, with the total time), the JSON of
all verdicts (``report.json``) and the errata sheet (``REPORT.md``). Both files are committed; they are
deterministic except for the timings, which ``report.json`` keeps and the comparison ignores.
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
PAPER = ROOT.parent / "shared" / "paper" / "catadioptric-projective-geometry.md"
VOLATILE = ("seconds",)  # fields that differ between runs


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


def run_catalog(prefix: str = "", echo: bool = False) -> list[dict[str, Any]]:
    """Judge every entry of the paper catalog (the printed formulas) against the derivations."""
    from .catalog import judge, load

    out = []
    for entry in load():
        if not f"paper.{entry.id}".startswith(prefix):
            continue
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
        r["seconds"] = round(time.perf_counter() - t0, 3)
        out.append(r)
        if echo:
            _echo(r)
    return out


def run_all(prefix: str = "", echo: bool = False) -> list[dict[str, Any]]:
    claims = [c for c in CLAIMS.values() if c.id.startswith(prefix)]
    return run_claims(claims, echo=echo) + run_catalog(prefix, echo=echo)


def independent_recheck(results: list[dict[str, Any]]) -> tuple[int, int, list[str]]:
    """Re-check every certificate of a run with :mod:`proofs.kernel.independent` (no engine code).

    A certificate is a result dict with a ``_verdict`` whose verdict is holds, holds-generically or fails
    (dicts without ``_verdict`` are skipped). Returns (re-checked, certificates, failures); each failure is
    ``"id: the check that failed"``. A Verdict shared by several dicts is re-checked once (cached).
    """
    from ..kernel.independent import FAILS, HOLDS_LIKE, recheck_verdict

    done, total, failing = 0, 0, []
    for r in results:
        v = r.get("_verdict")
        if v is None or getattr(v, "verdict", None) not in (*HOLDS_LIKE, FAILS):
            continue
        total += 1
        out = recheck_verdict(v)
        if out.ok:
            done += 1
        else:
            failing.append(f"{r.get('id')}: {out.reason}")
    return done, total, failing


def public(results: list[dict[str, Any]]) -> list[dict[str, Any]]:
    return [{k: v for k, v in r.items() if not k.startswith("_")} for r in results]


def stable(results: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """The results without the fields that change from run to run (timings)."""
    return [{k: v for k, v in r.items() if k not in VOLATILE} for r in public(results)]


def write_outputs(
    results: list[dict[str, Any]], total: float, json_path: str | None, report_path: str | None
) -> None:
    if json_path:
        Path(json_path).write_text(json.dumps(public(results), indent=1, default=str) + "\n")
    if report_path:
        Path(report_path).write_text(errata_markdown(results))


# -- the errata sheet ---------------------------------------------------------------------------------

_ORDER = [
    "typo",
    "garbled",
    "wrong-claim",
    "unproven",
    "error",
    "holds-with-convention",
    "holds",
    "definition",
    "cited",
]


def display_coverage(entries: list[Any]) -> tuple[int, int] | None:
    """(display blocks of the paper covered by a catalog entry, display blocks), or None without the paper."""
    if not PAPER.exists():
        return None
    text = PAPER.read_text()
    blocks = re.findall(r"\$\$(.*?)\$\$", text, flags=re.S)

    def squash(t: str) -> str:
        return re.sub(r"\s+", "", t)

    pieces = []
    for e in entries:
        pieces.append(squash(e.printed))
        for extra in e.raw.get("printed_cont", []) or []:
            pieces.append(squash(extra))
    covered = 0
    for b in blocks:
        sb = squash(b)
        if sb and any(p and (p in sb or sb in p) for p in pieces):
            covered += 1
    return covered, len(blocks)


def _cell(s: Any) -> str:
    return str(s if s is not None else "").replace("\n", " ").replace("|", r"\vert ")


def _math(s: Any) -> str:
    # GitHub's markdown eats one backslash of "\\" inside a table cell: matrix rows use \cr instead
    s = _cell(s).strip().replace("\\\\", r"\cr ")
    return f"${s}$" if s else ""


def errata_markdown(results: list[dict[str, Any]]) -> str:
    """One row per printed formula: the printed form, the verdict, the correct form, the reason."""
    from .catalog import load

    rows = [r for r in public(results) if r["id"].startswith("paper.")]
    claims = [r for r in public(results) if not r["id"].startswith("paper.")]
    counts = Counter(r["verdict"] for r in rows)
    ccounts = Counter(r["verdict"] for r in claims)
    cov = display_coverage(load())
    lines = [
        "# Errata and verdicts: Geyer & Daniilidis, *Catadioptric Projective Geometry* (IJCV 2001)",
        "",
        "Generated by `make verify` (`python -m proofs --json report.json --report REPORT.md`); do not edit.",
        "A verdict *holds* carries an exact certificate (reduction to zero modulo the side relations);"
        " *typo* and *wrong-claim* an exact rational counterexample; see the README for how to read them.",
        "",
        f"**Printed items:** {len(rows)} catalogued: "
        + ", ".join(f"{k} {counts[k]}" for k in _ORDER if counts[k])
        + ".",
        f"**Derivation claims:** {len(claims)}: "
        + ", ".join(f"{k} {ccounts[k]}" for k in _ORDER if ccounts[k])
        + ".",
        "",
    ]
    if cov:
        lines.append(
            f"**Coverage:** {cov[0]} of the {cov[1]} displayed formulas (`$$` blocks) of the paper text "
            "are in the catalog; the catalog also holds the quantitative claims of the running text."
        )
    else:
        lines.append("**Coverage:** the paper text was not available when this report was made.")
    lines += ["", "## Findings (everything that is not a plain *holds*)", ""]
    head = [
        "| id | where | printed | verdict | correct | reason | certificate |",
        "|---|---|---|---|---|---|---|",
    ]
    lines += head
    for r in sorted(
        rows, key=lambda r: (_ORDER.index(r["verdict"]) if r["verdict"] in _ORDER else 99, r["id"])
    ):
        if r["verdict"] in ("holds", "definition", "cited"):
            continue
        lines.append(_row(r))
    lines += [
        "",
        "## All printed items",
        "",
        "<details><summary>every catalogued formula and claim</summary>",
        "",
    ]
    lines += head
    lines += [_row(r) for r in rows]
    lines += [
        "",
        "</details>",
        "",
        "## Derivation claims",
        "",
        "| id | where | statement | verdict | certificate |",
        "|---|---|---|---|---|",
    ]
    for r in claims:
        cert = r.get("certificate", {}).get("kind", "")
        lines.append(
            f"| `{r['id']}` | {_cell(r.get('where'))} | {_cell(r.get('statement'))} | **{r['verdict']}** "
            f"| {cert} |"
        )
    lines.append("")
    return "\n".join(lines)


def _row(r: dict[str, Any]) -> str:
    cert = r.get("certificate", {}).get("kind", "")
    correct = r.get("correct")
    shown = (
        _math(correct)
        if correct and correct != r.get("printed") and "$" not in str(correct)
        else _cell(correct)
    )
    printed = r.get("printed") or ""
    printed_cell = _cell(printed) if "$" in printed or len(printed.split()) > 12 else _math(printed)
    conv = f" (convention: {_cell(r.get('convention'))})" if r.get("convention") else ""
    if r.get("attribution"):
        conv += f" [error of: {r['attribution']}]"
    return (
        f"| `{r['id']}` | {_cell(r.get('where'))} | {printed_cell} | **{r['verdict']}** | {shown} "
        f"| {_cell(r.get('reason'))}{conv} | {cert} |"
    )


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
