"""The verification's items in worker processes, the results in the fixed order.

``make verify`` decides 378 items (the claims, then every catalog entry) and re-checks every certificate
with :mod:`proofs.kernel.independent`. Each item is decided on its own, so the items are spread over
``jobs`` forked worker processes, each taking the next item when it is free. What is written
(``report.json``, ``REPORT.md``) cannot depend on that:

* every result is put back at its item's place in the list, whatever the order the items finished in;
* a catalog entry decided by claims (``claims``, ``correction_claims``, ``hypothesis_empty``) is handed
  out only once those claims are decided, with their verdicts (:func:`settled`): the worker does not decide
  a claim a second time, and the entry reads the same verdict it reads in a single process;
* a worker re-checks the certificate of each item it decided, right after deciding it (the verdict, which
  holds the domain's sampling functions, does not leave the process); the outcome travels with the result
  (``_recheck``) and :func:`proofs.errata.report.independent_recheck` counts it as if done in one process.

A quantity one worker derives is left for the others in a directory of this run alone
(:data:`proofs.kernel.cache.SHARED`, removed when the run ends), as ``srepr`` text that reads back as
exactly the same expression; a worker that needs it before it is there derives it too. Nothing else is
shared: each process keeps its own helper results. The decisions draw from their own seeded
generators, so a verdict does not depend on which process decides it or what it decided before (the
test compares a parallel run with a single-process run).
"""

from __future__ import annotations

import contextlib
import multiprocessing
import multiprocessing.connection
import os
import shutil
import tempfile
import time
import traceback
from collections.abc import Callable
from pathlib import Path
from typing import Any, Protocol

from ..kernel.engine import Certificate, Verdict


def settled(v: Verdict) -> Verdict:
    """What a catalog entry reads of a claim's verdict, without what cannot leave the process.

    The catalog reads the verdict, convention, labelling and the certificate's kind and detail (and those
    of a pair's two members, for the exceptional sets); the certificate's polynomials and the decided
    sides (``inputs``, with the domain's sampling functions) stay where the claim was decided.
    """
    data: dict[str, Any] = {}
    parts = v.certificate.data.get("parts")
    if parts is not None:
        data["parts"] = [Certificate(p.kind, p.detail) for p in parts]
    cert = Certificate(v.certificate.kind, v.certificate.detail, data)
    return Verdict(v.verdict, cert, v.relation, v.convention, v.labelling, v.witness, v.seconds)


def _sendable(r: dict[str, Any], is_claim: bool) -> dict[str, Any]:
    """``r`` as sent to the parent: the outcome of the independent re-check of its certificate instead of
    the verdict object (and, for a claim, the verdict as its readers see it)."""
    from ..kernel.independent import FAILS, HOLDS_LIKE, recheck_verdict

    out = {k: x for k, x in r.items() if not k.startswith("_")}
    v = r.get("_verdict")
    if v is not None and getattr(v, "verdict", None) in (*HOLDS_LIKE, FAILS):
        t0 = time.perf_counter()
        rc = recheck_verdict(v)
        out["_recheck"] = (rc.ok, rc.reason, time.perf_counter() - t0)
    if v is not None and is_claim:
        out["_settled"] = settled(v)
    return out


def _worker(conn: Any, items: Items) -> None:
    """Decide the items the parent sends, ``(index, verdicts of claims)``, until it sends None."""
    try:
        while True:
            task = conn.recv()
            if task is None:
                break
            index, claims = task
            items.install(claims)
            try:
                r = _sendable(items.run(index), items.claim_of(index) is not None)
            except BaseException as exc:  # noqa: BLE001 - the parent reports it, the other items go on
                r = {"_failed": f"{type(exc).__name__}: {exc}; {traceback.format_exc(limit=5)}"}
            conn.send((index, r))
    except (EOFError, KeyboardInterrupt):
        pass
    finally:
        conn.close()


class Items(Protocol):
    """The items of a run, as :func:`run_parallel` sees them."""

    def __len__(self) -> int: ...

    def run(self, i: int) -> dict[str, Any]:
        """Decide item ``i`` (in a worker): its result dict, with ``_verdict`` when it has one."""
        ...

    def needs(self, i: int) -> list[str]:
        """The claims whose verdicts item ``i`` reads."""
        ...

    def claim_of(self, i: int) -> str | None:
        """The claim item ``i`` decides (None: a catalog entry)."""
        ...

    def install(self, verdicts: dict[str, Verdict]) -> None:
        """Hand the worker the verdicts of claims decided elsewhere, before an item that reads them."""
        ...

    def failed(self, i: int, why: str) -> dict[str, Any]:
        """The result of item ``i`` when its worker raised or died."""
        ...

    # optional: ``slow_first() -> list[int]``, items to hand out before the others (a scheduling hint)


def run_parallel(
    items: Items, jobs: int, on_result: Callable[[dict[str, Any]], None] | None = None
) -> list[dict[str, Any]]:
    """Every item decided by ``jobs`` forked workers; the results in item order.

    ``on_result(r)`` is called in item order as the results come in (the table on stdout). An item is
    handed out when its claims are decided; the claims come first in the list, and a claim that is not
    among the items (or that raised) is decided by the entry's worker itself.
    """
    from ..kernel import cache

    n = len(items)
    ctx = multiprocessing.get_context("fork")
    shared = Path(tempfile.mkdtemp(prefix="catadioptric-verify-"))
    before, cache.SHARED = cache.SHARED, shared  # the workers, forked below, leave derivations there
    results: list[dict[str, Any] | None] = [None] * n
    verdicts: dict[str, Verdict] = {}  # claim id -> settled verdict, as the claims finish
    pending = {c for i in range(n) if (c := items.claim_of(i)) is not None}  # claims not decided yet
    # in item order, except the items the run names as slow (Items.slow_first, optional), handed out first
    # so that no worker is left with one of them at the end while the others idle; the order changes
    # nothing but which worker decides what (the results go back to their places)
    first = [i for i in getattr(items, "slow_first", lambda: [])() if 0 <= i < n]
    waiting = list(dict.fromkeys([*first, *range(n)]))
    busy: dict[Any, int] = {}  # connection -> the item its worker decides
    idle: list[Any] = []
    procs = []
    shown = 0
    for _ in range(max(1, min(jobs, n))):
        here, there = ctx.Pipe()
        p = ctx.Process(target=_worker, args=(there, items), daemon=True)
        p.start()
        there.close()
        procs.append(p)
        idle.append(here)

    def finish(i: int, r: dict[str, Any]) -> None:
        nonlocal shown
        results[i] = r
        cid = items.claim_of(i)
        if cid is not None:
            pending.discard(cid)
            v = r.pop("_settled", None)
            if v is not None:
                verdicts[cid] = v
        while shown < n and results[shown] is not None:
            if on_result is not None:
                on_result(results[shown])  # type: ignore[arg-type]
            shown += 1

    try:
        while waiting or busy:
            while idle and waiting:
                k = next((k for k, i in enumerate(waiting) if not pending.intersection(items.needs(i))), None)
                if k is None:
                    break
                i = waiting.pop(k)
                conn = idle.pop()
                conn.send((i, {c: verdicts[c] for c in items.needs(i) if c in verdicts}))
                busy[conn] = i
            if not busy:  # every worker died, or (never: claims are always ready) nothing can start
                if not idle:
                    for i in waiting:
                        finish(i, items.failed(i, "no worker process left"))
                    waiting.clear()
                pending.clear()
                continue
            for conn in multiprocessing.connection.wait(list(busy)):
                i = busy.pop(conn)
                try:
                    j, r = conn.recv()
                except (EOFError, OSError):
                    finish(i, items.failed(i, "the worker process ended without a result"))
                    continue
                finish(j, items.failed(j, r["_failed"]) if "_failed" in r else r)
                idle.append(conn)
    finally:
        for conn in idle + list(busy):
            with contextlib.suppress(OSError):
                conn.send(None)
        for p in procs:
            p.join(timeout=5)
            if p.is_alive():
                p.kill()
                p.join()
        cache.SHARED = before
        shutil.rmtree(shared, ignore_errors=True)
    return results  # type: ignore[return-value]


def default_jobs() -> int:
    """One worker per core the process may run on."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # not on Linux
        return max(1, os.cpu_count() or 1)
