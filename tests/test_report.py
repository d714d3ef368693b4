"""The committed report.json and REPORT.md are what a fresh verification produces, from the repository
alone; the errata sheet is a document (findings first, in the paper's order, with checked corrections)."""

from __future__ import annotations

import json
import re

from proofs.errata.report import FINDING_VERDICTS, ROOT, VERDICTS, drift

REPORT_JSON = ROOT / "report.json"
REPORT_MD = ROOT / "REPORT.md"

#: the findings of the report before it was rewritten as a document (commit b95ae06), with their verdicts
#: then; none may disappear (a verdict may only become a finer finding verdict)
EARLIER_FINDINGS = {
    "paper.appendix1.diag_foci": "typo",
    "paper.appendix1.foci": "typo",
    "paper.lemma4.foci": "typo",
    "paper.sec3.eq1": "typo",
    "paper.sec3.step1.R.line2": "typo",
    "paper.sec3.step3.times_denominator": "typo",
    "paper.sec3_2.kernel": "typo",
    "paper.sec3_2.kernel.row1": "typo",
    "paper.sec3_2.kernel.row3": "typo",
    "paper.sec3_2.vertex": "typo",
    "paper.thm1.case1.F2": "typo",
    "paper.thm1.case3.F2": "typo",
    "paper.sec3_2.eq3.foci": "garbled",
    "paper.appendix1.RCRT": "garbled",
    "paper.appendix1.T": "garbled",
    "paper.appendix1.TRCRTT": "garbled",
    "paper.appendix1.C_prime": "garbled",
    "paper.appendix1.a": "garbled",
    "paper.sec3_2.eq3.axes_names": "wrong-claim",
    "paper.sec5.skew_aspect": "wrong-claim",
}


def test_committed_reports_match_a_fresh_run(verification):
    """The same comparison as ``python -m proofs --json report.json --report REPORT.md --check``."""
    diff = drift(list(verification.values()), str(REPORT_JSON), str(REPORT_MD))
    assert not diff, "the committed reports are stale (run `make verify`):\n" + diff[:4000]


def test_report_json_has_no_timings():
    assert "seconds" not in REPORT_JSON.read_text()


def test_report_reads_nothing_outside_the_repository():
    import proofs.errata.report as report

    source = open(report.__file__).read()
    assert "shared/paper" not in source and '"shared"' not in source and "PAPER" not in source


def test_every_verdict_is_counted_in_the_header():
    text = REPORT_MD.read_text()
    committed = json.loads(REPORT_JSON.read_text())
    printed = [r for r in committed if r["id"].startswith("paper.")]
    claims = [r for r in committed if not r["id"].startswith("paper.")]
    for label, rows in (("Printed items", printed), ("Derivation claims", claims)):
        line = next(ln for ln in text.splitlines() if ln.startswith(f"**{label}:**"))
        counted = dict(re.findall(r"([a-z+-]+) (\d+)", line.split(":", 2)[2]))
        assert sum(int(v) for v in counted.values()) == len(rows), line
        for r in rows:
            assert r["verdict"] in counted, (label, r["verdict"])


def test_report_is_complete_and_not_truncated():
    text = REPORT_MD.read_text()
    committed = json.loads(REPORT_JSON.read_text())
    for r in committed:
        if r["id"].startswith("paper."):
            assert f"`{r['id'].removeprefix('paper.')}`" in text, r["id"]
        else:
            assert f"`{r['id']}`" in text, r["id"]
    assert text.rstrip().endswith("</details>")
    assert "## Derivation claims" in text


def test_findings_come_first_in_the_papers_order():
    from proofs.errata.catalog import load

    text = REPORT_MD.read_text()
    head = text.index("## Findings")
    assert all(text.index(f"## {s}") > head for s in ("Holds with a convention", "Every catalogued item"))
    order = [e.id for e in load()]
    listed = re.findall(r"^\| \d+ \| .* \| `([^`]+)` \|$", text[head : text.index("\n### 1.")], flags=re.M)
    assert listed == sorted(listed, key=order.index)
    committed = {r["id"]: r for r in json.loads(REPORT_JSON.read_text())}
    expected = [eid for eid in order if committed[f"paper.{eid}"]["verdict"] in FINDING_VERDICTS]
    assert listed == expected


def test_every_catalog_entry_has_a_verdict(verification):
    from proofs.errata.catalog import load

    for e in load():
        r = verification[f"paper.{e.id}"]
        assert r["verdict"] in VERDICTS and r["verdict"] != "error", (e.id, r["verdict"], r["certificate"])


def test_no_earlier_finding_disappears(verification):
    for eid, earlier in EARLIER_FINDINGS.items():
        r = verification[eid]
        assert r["verdict"] in FINDING_VERDICTS, (eid, earlier, r["verdict"])
        if earlier == "garbled":
            assert r["verdict"].startswith("garbled"), (eid, r["verdict"])


def test_garbled_mark_survives(verification):
    """Every entry the catalog marks as conversion damage is reported as garbled, also when claims decide
    it."""
    from proofs.errata.catalog import load

    marked = [e for e in load() if e.garbled]
    assert len(marked) >= 9
    for e in marked:
        assert verification[f"paper.{e.id}"]["verdict"].startswith("garbled"), e.id


def test_every_finding_has_a_checked_correction(verification):
    """A typo or garbled formula comes with its corrected form in the paper's own spelling, and the
    correction itself was decided (holds) by the engine, by claims or against the reference list."""
    for rid, r in verification.items():
        if (
            not rid.startswith("paper.")
            or r["verdict"] not in FINDING_VERDICTS
            or r["verdict"] == "holds-generically"
        ):
            continue
        assert r.get("correct"), rid
        if r.get("derived"):
            continue  # no edit of the printed text holds: the derived form is given instead
        assert r.get("correction") and r["correction"]["verdict"] == "holds", (rid, r.get("correction"))
        assert r.get("edits"), rid


def test_corrections_use_the_papers_symbols(verification):
    """The corrected row of the cone's kernel keeps the paper's c and its '= 0' (not the renamed k_c)."""
    r = verification["paper.sec3_2.kernel.row1"]
    assert r["correct"] == r"-l\sqrt{1 - n_z^2} + cln_z = 0"
    assert "k_" not in verification["paper.sec3_2.kernel.row3"]["correct"]
    assert verification["paper.sec3.eq1"]["edits"][0]["new"] == "(-1)^{i+1}"
    assert verification["paper.appendix1.foci"]["edits"] == [
        {"old": "-n_{z}", "new": "+n_{z}", "count": 2, "by": "authors"}
    ]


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
        "paper.appendix1.TRCRTT": "garbled+typo",
        "paper.sec3.intro.lemma1_ref": "typo",
        "paper.sec1.nayar_1999": "typo",
        "paper.sec3.intro.baker_nayar_year": "typo",
        "paper.sec1.rees_1971": "typo",
    }
    for eid, verdict in expected.items():
        r = verification[eid]
        assert r["verdict"] == verdict, (eid, r["verdict"], r.get("reason"))
        assert r.get("correct"), eid


def test_proof_by_contradiction_steps_are_not_checked_in_the_true_configuration(verification):
    from proofs.errata.catalog import load

    steps = [e for e in load() if e.raw.get("hypothesis_empty")]
    assert len(steps) == 6
    for e in steps:
        r = verification[f"paper.{e.id}"]
        assert r["verdict"] == "vacuous", (e.id, r["verdict"])
        assert "never holds" in r["reason"]


def test_coverage_stated():
    text = REPORT_MD.read_text()
    line = next(ln for ln in text.splitlines() if ln.startswith("**Coverage:**"))
    assert re.search(r"displays: \d+ of the \d+", line) and re.search(r"inline math: \d+ of \d+", line)
    assert "cross-references" in line and "citations" in line
