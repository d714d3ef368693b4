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
from .registry import CLAIMS, QUANTITIES, load_all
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
    from .report import run_catalog, run_claims, write_outputs

    load_all()
    t0 = time.perf_counter()
    results = run_claims([c for c in CLAIMS.values() if c.id.startswith(args.only or "")], echo=True)
    results += run_catalog(args.only or "", echo=True)
    total = time.perf_counter() - t0
    write_outputs(results, total, json_path=args.json, report_path=args.report)
    bad = [r for r in results if r["verdict"] not in ("holds", "holds-with-convention")]
    print(
        f"\n{len(results)} claims in {total:.1f} s: "
        + ", ".join(
            f"{k} {sum(r['verdict'] == k for r in results)}" for k in sorted({r["verdict"] for r in results})
        )
    )
    return 0 if args.lenient or not [r for r in bad if r["verdict"] == "error"] else 1


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m proofs", description=__doc__)
    ap.add_argument("--json", help="write the verdicts as JSON to this file")
    ap.add_argument("--report", help="write the errata report (Markdown) to this file")
    ap.add_argument("--only", help="run only claims whose id starts with this prefix")
    ap.add_argument("--lenient", action="store_true", help="exit 0 even if a claim raised an error")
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
