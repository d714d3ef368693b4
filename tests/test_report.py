"""The committed report.json and REPORT.md are what a fresh verification produces."""

from __future__ import annotations

import json
from pathlib import Path

from proofs.errata.report import PAPER, ROOT, errata_markdown, stable

REPORT_JSON = ROOT / "report.json"
REPORT_MD = ROOT / "REPORT.md"


def test_report_json_matches_fresh_run(verification):
    committed = json.loads(REPORT_JSON.read_text())
    fresh = json.loads(json.dumps(stable(list(verification.values())), default=str))
    old = {r["id"]: r for r in stable(committed)}
    new = {r["id"]: r for r in fresh}
    assert old.keys() == new.keys(), f"items added/removed: {sorted(old.keys() ^ new.keys())[:10]}"
    differ = sorted(k for k in new if old[k] != new[k])
    assert not differ, f"report.json is stale for {differ[:10]}: run `make verify`"


def _without_coverage(text: str) -> str:
    return "\n".join(ln for ln in text.splitlines() if not ln.startswith("**Coverage:**"))


def test_report_md_matches_fresh_run(verification):
    fresh = errata_markdown(list(verification.values()))
    committed = REPORT_MD.read_text()
    if not PAPER.exists():  # the coverage line needs the paper text beside the repository (shared/paper)
        committed, fresh = _without_coverage(committed), _without_coverage(fresh)
    assert committed == fresh, "REPORT.md is stale: run make verify"


def test_report_is_complete_and_not_truncated():
    text = REPORT_MD.read_text()
    committed = json.loads(REPORT_JSON.read_text())
    printed = [r for r in committed if r["id"].startswith("paper.")]
    # every catalog entry appears in the full table, and the file ends with the claims table
    for r in printed:
        assert f"`{r['id']}`" in text
    assert text.rstrip().endswith("|")
    assert "## Derivation claims" in text


def test_every_catalog_entry_has_a_verdict(verification):
    from proofs.errata.catalog import load

    allowed = {"holds", "holds-with-convention", "typo", "garbled", "wrong-claim", "unproven", "definition",
               "cited"}
    for e in load():
        r = verification[f"paper.{e.id}"]
        assert r["verdict"] in allowed, (e.id, r["verdict"], r["certificate"])


def test_paper_findings_are_reported(verification):
    """The known errata (found by the engine, listed in the README) are in the report with a correction."""
    expected = {
        "paper.thm1.case1.F2": "typo",
        "paper.thm1.case3.F2": "typo",
        "paper.sec3_2.vertex": "typo",
        "paper.lemma4.foci": "typo",
        "paper.appendix1.foci": "typo",
        "paper.sec3_2.eq3.axes_names": "wrong-claim",
        "paper.sec3_2.eq3.foci": "garbled",
    }
    for eid, verdict in expected.items():
        r = verification[eid]
        assert r["verdict"] == verdict, (eid, r["verdict"], r.get("reason"))
        assert r.get("correct"), eid


def test_coverage_stated():
    text = Path(REPORT_MD).read_text()
    assert "**Coverage:**" in text
