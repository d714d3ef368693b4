"""Run claims and write the verdict table (stdout), JSON and the Markdown report."""

from __future__ import annotations

import json
import time
import traceback
from typing import Any

from .registry import Claim


def run_claim(c: Claim) -> dict[str, Any]:
    t0 = time.perf_counter()
    try:
        v = c.run()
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
        "quantity": c.quantity,
        "printed": c.printed,
        "seconds": round(v.seconds, 3),
    }


def run_claims(claims: list[Claim], echo: bool = False) -> list[dict[str, Any]]:
    out = []
    if echo:
        print(f"{'claim':<44} {'paper':<40} {'verdict':<10} {'s':>6}")
    for c in claims:
        r = run_claim(c)
        out.append(r)
        if echo:
            print(f"{r['id']:<44} {r['where'][:40]:<40} {r['verdict']:<10} {r['seconds']:>6.2f}", flush=True)
    return out


def write_outputs(
    results: list[dict[str, Any]], total: float, json_path: str | None, report_path: str | None
) -> None:
    if json_path:
        with open(json_path, "w") as fh:
            json.dump(results, fh, indent=1, default=str)
            fh.write("\n")
