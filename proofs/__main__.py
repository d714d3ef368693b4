"""Command line: ``python -m proofs [--json FILE] [--only PREFIX]``, ``check``, ``quantities``.

Exit codes of ``check``: 0 holds, 1 fails, 2 unproven or bad input.
"""

from __future__ import annotations

import argparse
import json
import sys
import time

from .checker import CheckError, check
from .latex import LatexError
from .registry import QUANTITIES, load_all
from .symbols import LATEX


def _verdict_line(v) -> str:  # type: ignore[no-untyped-def]
    lines = [f"verdict: {v.verdict}", f"certificate ({v.certificate.kind}): {v.certificate.detail}"]
    if v.labelling:
        lines.append(f"labelling: {v.labelling}")
    if v.convention:
        lines.append(f"convention: {v.convention}")
    if v.witness:
        lines.append(v.witness)
    lines.append(f"time: {v.seconds:.2f} s")
    return "\n".join(lines)


def cmd_check(args: argparse.Namespace) -> int:
    load_all()
    try:
        v = check(args.quantity, args.latex)
    except (CheckError, LatexError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    print(_verdict_line(v))
    return {"holds": 0, "fails": 1}.get(v.verdict, 2)


def cmd_quantities(args: argparse.Namespace) -> int:
    load_all()
    rows = []
    for name, q in sorted(QUANTITIES.items()):
        syms = [{"name": str(s), "latex": LATEX.get(s, str(s))} for s in q.domain.order]
        rows.append(
            {
                "name": name,
                "where": q.where,
                "description": q.description,
                "relation": q.relation,
                "domain": q.domain.description,
                "symbols": syms,
                "convention": q.convention,
            }
        )
    if args.json:
        print(json.dumps(rows, indent=2))
    else:
        for r in rows:
            syms = " ".join(s["latex"] for s in r["symbols"])
            print(f"{r['name']:<34} {r['relation']:<12} [{syms}]  {r['description']}")
    return 0


def cmd_run(args: argparse.Namespace) -> int:
    from .report import errata_markdown, public, run_all, stable, write_outputs

    load_all()
    t0 = time.perf_counter()
    results = run_all(args.only or "", echo=True)
    total = time.perf_counter() - t0
    counts: dict[str, int] = {}
    for r in results:
        counts[r["verdict"]] = counts.get(r["verdict"], 0) + 1
    print(
        f"\n{len(results)} items in {total:.1f} s: "
        + ", ".join(f"{k} {v}" for k, v in sorted(counts.items()))
    )
    slow = sorted(results, key=lambda r: -r["seconds"])[:5]
    print("slowest: " + ", ".join(f"{r['id']} {r['seconds']:.1f} s" for r in slow))
    if args.check:
        committed = json.loads(open(args.json).read()) if args.json else None
        drift = []
        if committed is not None and stable(committed) != stable(public(results)):
            old = {r["id"]: r for r in stable(committed)}
            new = {r["id"]: r for r in stable(public(results))}
            drift = sorted(k for k in old.keys() | new.keys() if old.get(k) != new.get(k))
            print(f"report.json differs from a fresh run for: {', '.join(drift[:20])}")
        if args.report and open(args.report).read() != errata_markdown(results):
            drift.append(args.report)
            print(f"{args.report} differs from a fresh run")
        if drift:
            print("run `make verify` to regenerate the committed reports")
            return 1
        print("committed reports match a fresh run")
    else:
        write_outputs(results, total, json_path=args.json, report_path=args.report)
    return 0 if args.lenient or not counts.get("error") else 1


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m proofs", description=__doc__)
    ap.add_argument("--json", help="write the verdicts as JSON to this file")
    ap.add_argument("--report", help="write the errata report (Markdown) to this file")
    ap.add_argument("--only", help="run only claims whose id starts with this prefix")
    ap.add_argument("--lenient", action="store_true", help="exit 0 even if a claim raised an error")
    ap.add_argument(
        "--check",
        action="store_true",
        help="compare with the committed --json/--report files instead "
        "of writing them (exit 1 on any difference)",
    )
    sub = ap.add_subparsers(dest="cmd")
    c = sub.add_parser("check", help="check a LaTeX formula against a derived quantity")
    c.add_argument("quantity")
    c.add_argument("latex")
    qp = sub.add_parser("quantities", help="list the derived quantities and the symbols each accepts")
    qp.add_argument("--json", action="store_true")
    args = ap.parse_args(argv)
    if args.cmd == "check":
        return cmd_check(args)
    if args.cmd == "quantities":
        return cmd_quantities(args)
    return cmd_run(args)


if __name__ == "__main__":
    sys.exit(main())
