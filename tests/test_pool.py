"""The verification in worker processes gives the results of a single process, in the same order."""

from __future__ import annotations

import json
import os
import time

from proofs.errata.catalog import SETTLED, claims_read, load
from proofs.errata.pool import run_parallel, settled
from proofs.errata.report import (
    ROOT,
    SLOW_FIRST,
    _Items,
    independent_recheck,
    public,
    run_claim,
    run_entry,
)
from proofs.kernel.registry import CLAIMS


def _subset() -> tuple[list, list]:
    """Lemma 1's claims and Section 2's entries: formulas, and sentences decided by those claims."""
    claims = [c for c in CLAIMS.values() if c.id.startswith("lemma1")]
    entries = [e for e in load() if e.id.startswith("sec2.")]
    assert any(claims_read(e) for e in entries) and any(e.quantity for e in entries)
    return claims, entries


def test_parallel_run_equals_a_single_process_run():
    claims, entries = _subset()
    for c in claims:  # undecided in the workers too, whatever an earlier test decided in this process
        c._verdict = None
    shown: list[str] = []
    parallel = run_parallel(_Items(claims, entries), jobs=2, on_result=lambda r: shown.append(r["id"]))
    for c in claims:  # decided afresh in this process: nothing is shared with the workers
        c._verdict = None
    SETTLED.clear()
    serial = [run_claim(c) for c in claims] + [run_entry(e) for e in entries]
    assert [r["id"] for r in parallel] == [r["id"] for r in serial] == shown
    assert json.dumps(public(parallel), default=str) == json.dumps(public(serial), default=str)
    assert independent_recheck(parallel) == independent_recheck(serial)
    assert all("_verdict" not in r for r in parallel)
    committed = {r["id"]: r for r in json.loads((ROOT / "report.json").read_text())}
    assert json.loads(json.dumps(public(parallel), default=str)) == [committed[r["id"]] for r in parallel]


class _Fake:
    """Items that finish in reverse order; item 2 reads claim "c0"; item 3 kills its worker."""

    def __init__(self, die: bool = False, first: tuple[int, ...] = ()):
        self.die = die
        self.first = first
        self.seen: dict[str, object] = {}
        self.ran: list[int] = []  # in the worker: the items it decided before this one

    def slow_first(self) -> list[int]:
        return list(self.first)

    def __len__(self) -> int:
        return 4

    def run(self, i: int) -> dict:
        if i == 3 and self.die:
            os._exit(3)
        time.sleep(0.05 * (4 - i))
        before = list(self.ran)
        self.ran.append(i)
        return {"id": f"item{i}", "verdict": "holds", "read": sorted(self.seen), "before": before}

    def needs(self, i: int) -> list[str]:
        return ["c0"] if i == 2 else []

    def claim_of(self, i: int) -> str | None:
        return "c0" if i == 0 else None

    def install(self, verdicts: dict) -> None:
        self.seen.update(verdicts)

    def failed(self, i: int, why: str) -> dict:
        return {"id": f"item{i}", "verdict": "error", "why": why}


def test_results_in_item_order_and_a_dead_worker_is_an_error():
    out = run_parallel(_Fake(), jobs=2)
    assert [r["id"] for r in out] == ["item0", "item1", "item2", "item3"]
    assert all(r["verdict"] == "holds" for r in out)
    out = run_parallel(_Fake(die=True), jobs=2)
    assert [r["verdict"] for r in out] == ["holds", "holds", "holds", "error"]
    assert "ended without a result" in out[3]["why"]


def test_settled_verdict_keeps_what_the_catalog_reads():
    c = CLAIMS["lemma1.2d"]
    v = c.verdict()
    s = settled(v)
    assert (s.verdict, s.convention, s.labelling, s.certificate.as_json()) == (
        v.verdict,
        v.convention,
        v.labelling,
        v.certificate.as_json(),
    )
    assert s.inputs is None and "cofactors" not in s.certificate.data


def test_slow_items_are_handed_out_first_and_still_wait_for_their_claims():
    """One worker: the items named slow come first (3), except one that reads a claim not yet decided (2
    reads c0, item 0), which waits for it; the results are still in item order."""
    out = run_parallel(_Fake(first=(2, 3)), jobs=1)
    assert [r["id"] for r in out] == ["item0", "item1", "item2", "item3"]
    order = max((r["before"] + [int(r["id"][4:])] for r in out), key=len)
    assert order == [3, 0, 2, 1]


def test_the_slow_items_named_exist():
    """A renamed item would silently drop out of the hint: every id of SLOW_FIRST is a claim or an entry."""
    ids = set(CLAIMS) | {f"paper.{e.id}" for e in load()}
    assert set(SLOW_FIRST) <= ids
    items = _Items(list(CLAIMS.values()), load())
    assert [items.item_id(i) for i in items.slow_first()] == list(SLOW_FIRST)
