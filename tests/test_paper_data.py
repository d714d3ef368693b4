"""The committed paper data (proofs/errata/paper_data.json) and what the report derives from it."""

from __future__ import annotations

import pytest

from proofs.errata import paper_data
from proofs.errata.catalog import load
from proofs.errata.report import display_coverage, inline_coverage, references_status


def test_committed_data_is_the_papers_when_the_paper_is_available():
    if not paper_data.DEFAULT_PAPER.exists():
        pytest.skip(f"the paper text is not at {paper_data.DEFAULT_PAPER} (only the committed data is used)")
    fresh = paper_data.dumps(paper_data.extract(paper_data.DEFAULT_PAPER.read_text()))
    assert paper_data.DATA.read_text() == fresh, "run `python -m proofs.errata.paper_data`"


def test_data_shape():
    data = paper_data.load()
    assert len(data["displays"]) == 90 and len(data["inline"]) > 200
    assert {"Lemma 1", "Lemma 4", "Theorem 2", "Eq. (4)", "Fig. 10", "Appendix 1", "Note 1"} <= set(
        data["labels"]
    )
    assert len(data["references"]) == 42


def test_every_display_is_catalogued():
    covered, total = display_coverage(load())
    assert (covered, total) == (90, 90)


def test_inline_coverage_is_counted_per_section():
    cov = inline_coverage(load())
    assert sum(n for _, n in cov.values()) == len(paper_data.load()["inline"])
    assert all(0 <= c <= n for c, n in cov.values())
    assert sum(c for c, _ in cov.values()) >= 130


def test_every_mismatch_of_a_reference_is_a_catalogued_finding():
    """An unresolved cross-reference or citation, or a reference whose year contradicts its own dates,
    has a catalog entry (kind citation or xref) that reports it."""
    status = references_status()
    entries = load()
    cites = {e.raw.get("cite") for e in entries if e.kind == "citation"}
    assert not [x for x in status["crossrefs"] if not x["resolved"]]
    for c in status["citations"]:
        if not c["resolved"]:
            assert c["text"] in cites, c["text"]
    fixed = {(e.raw.get("reference_fix") or [None])[0] for e in entries if e.kind == "citation"}
    for r in status["year_conflicts"]:
        assert r["year"] in fixed, r["text"]
