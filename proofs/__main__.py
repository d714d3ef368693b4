"""Command line: ``python -m proofs [--json FILE] [--only PREFIX]``, ``check``, ``quantities``.

Exit codes of ``check``: 0 holds, 1 fails (with a re-checked exact counterexample), 2 unproven,
bad input or time limit reached (one line on stderr, never a traceback).
"""

from __future__ import annotations

import time

_START = time.perf_counter()  # the total time printed by the verification starts here, imports included

import argparse  # noqa: E402
import json  # noqa: E402
import multiprocessing  # noqa: E402
import os  # noqa: E402
import resource  # noqa: E402
import sys  # noqa: E402

from .errata.checker import (  # noqa: E402
    CheckError,
    check,
    counterexample_words,
    exit_code,
    undefined_where,
    verdict_word,
)
from .errata.latex import LatexError  # noqa: E402
from .kernel.engine import Verdict, WitnessDisagreement  # noqa: E402
from .kernel.registry import QUANTITIES, load_all  # noqa: E402
from .kernel.symbols import LATEX  # noqa: E402


def _verdict_line(v) -> str:  # type: ignore[no-untyped-def]
    words = counterexample_words(v)  # the two values and their difference, in words
    cert = (
        f"counterexample: {words}" if words else f"certificate ({v.certificate.kind}): {v.certificate.detail}"
    )
    lines = [f"verdict: {verdict_word(v)}", cert]
    if v.labelling:
        lines.append(f"labelling: {v.labelling}")
    if v.convention:
        lines.append(f"convention: {v.convention}")
    if v.undefined_where:
        zeros = ", ".join(undefined_where(v))
        lines.append(
            f"undefined where: {zeros} (a denominator as written, not proven non-zero on the domain)"
        )
    if v.witness:
        lines.append(v.witness)
    lines.append(f"time: {v.seconds:.2f} s")
    return "\n".join(lines)


CHECK_EPILOG = r"""example:
  python -m proofs check theorem1.hyperbolic.l -- '\frac{2\epsilon}{1+\epsilon^2}'
  (a formula starting with '-' is read as the formula, with or without '--')

exit codes:
  0  holds (its certificate re-checked by the independent checker); "holds-with-convention" when it holds
     only with a square root of a radicand negative on the whole domain, or its square roots are real at
     none of the admissible points tried (the convention line says how it was read)
  1  fails, with an exact counterexample that was re-checked; or holds only generically, with an
     exact admissible point where the formula degenerates to the zero vector
  2  unproven, bad input (unreadable or unsupported LaTeX, unknown quantity or symbol, wrong
     shape) or the time limit reached; the reason is one line on stderr
"""


CHECK_TEX_EPILOG = r"""example (notes_example.tex):
  % check: theorem1.hyperbolic.l
  \[ l = \frac{2\epsilon}{1+\epsilon^2} \]
  python -m proofs check-tex notebooks/notes_example.tex --json /tmp/verdicts.json

exit codes:
  0  every marked formula holds
  1  a marked formula fails (its counterexample and, where one exists, the smallest edit that fixes it
     are printed)
  2  otherwise: bad input (unknown quantity, a mark with no formula after it, LaTeX that does not
     parse; each reported with its line, the rest still checked), unproven, or the time limit reached
"""


def _one_line(exc: BaseException) -> str:
    text = " ".join(str(exc).split())
    return text if len(text) <= 2000 else text[:2000] + " ..."


def _exit_code(v: Verdict) -> int:
    """0 holds; 1 fails, or holds only generically with an exact degenerate point; 2 otherwise."""
    return exit_code(v)


def _check_result(quantity: str, latex: str) -> tuple[str, str, int]:
    """(stdout, stderr, exit code) of one check; never raises."""
    try:
        v = check(quantity, latex)
        code = _exit_code(v)
        if code in (0, 1):  # a verdict that decides is re-checked independently before it is reported
            from .kernel.independent import recheck_verdict

            r = recheck_verdict(v)
            if not r.ok:
                why = f"the certificate of {quantity} does not re-check: {r.reason}"
                return "", f"error: internal error: {why}", 2
        return _verdict_line(v), "", code
    except WitnessDisagreement as exc:
        return "", f"error: internal error in {quantity}: {_one_line(exc)}", 2
    except (CheckError, LatexError) as exc:
        return "", f"error: {_one_line(exc)}", 2
    except Exception as exc:  # noqa: BLE001 - any other failure is an internal error, never a verdict
        return "", f"error: internal error: {type(exc).__name__}: {_one_line(exc)}", 2


def _check_worker(conn, quantity: str, latex: str) -> None:  # type: ignore[no-untyped-def]
    try:
        result = _check_result(quantity, latex)
    except BaseException as exc:  # noqa: BLE001 - e.g. a KeyboardInterrupt: still one line
        result = ("", f"error: internal error: {type(exc).__name__}: {_one_line(exc)}", 2)
    try:
        conn.send(result)
    finally:
        conn.close()


def _check_in_worker(quantity: str, latex: str, timeout: float) -> tuple[str, str, int]:
    """Run the check in a forked process; kill it when the wall-clock limit is reached."""
    ctx = multiprocessing.get_context("fork")
    recv, send = ctx.Pipe(duplex=False)
    proc = ctx.Process(target=_check_worker, args=(send, quantity, latex), daemon=True)
    proc.start()
    send.close()  # the child holds the only writer: its exit without a result is an EOF here
    try:
        if not recv.poll(timeout):
            return "", f"error: time limit of {timeout:g} s reached", 2
        try:
            return recv.recv()
        except EOFError:
            proc.join(5)
            why = f"the check process ended without a result (exit {proc.exitcode})"
            return "", f"error: internal error: {why}", 2
    except KeyboardInterrupt:
        return "", "error: interrupted", 2
    finally:
        recv.close()
        if proc.is_alive():
            proc.kill()
        proc.join()


def cmd_check(args: argparse.Namespace) -> int:
    """One wall-clock limit covers parsing and the exact decision; every failure is exit 2, one line."""
    try:
        from .kernel import cache

        cache.ENABLED = not getattr(args, "no_cache", False)  # derived values, keyed by the sources' digest
        load_all()
        out, err, code = _check_in_worker(args.quantity, args.latex, args.timeout)
    except Exception as exc:  # noqa: BLE001
        out, err, code = "", f"error: internal error: {type(exc).__name__}: {_one_line(exc)}", 2
    if err:
        print(err, file=sys.stderr)
    if out:
        try:
            print(out)
            sys.stdout.flush()
        except BrokenPipeError:  # e.g. piped into head: end quietly, the verdict is the exit code
            _silence_stdout()
    return code


def _silence_stdout() -> None:
    devnull = os.open(os.devnull, os.O_WRONLY)
    os.dup2(devnull, sys.stdout.fileno())


def _positive_seconds(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number of seconds: {text!r}") from None
    if not 0 < value < 1e6:
        raise argparse.ArgumentTypeError(f"the time limit must be positive (and below 10^6 s): {text!r}")
    return value


def _jobs(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number of worker processes: {text!r}") from None
    if not 1 <= value <= 256:
        raise argparse.ArgumentTypeError(f"the number of worker processes must be 1 to 256: {text!r}")
    return value


_GLOBAL_WITH_VALUE = ("--json", "--report", "--only", "--jobs")
_GLOBAL_FLAGS = ("--lenient", "--check", "--help")


def _takes_value(tok: str) -> bool:
    """A global option (or its unambiguous abbreviation, which argparse accepts) followed by a value."""
    matches = [o for o in _GLOBAL_WITH_VALUE + _GLOBAL_FLAGS if o.startswith(tok)] if len(tok) > 2 else []
    return len(matches) == 1 and matches[0] in _GLOBAL_WITH_VALUE


_CHECK_WITH_VALUE = ("--timeout",)


def formula_after_dashes(argv: list[str]) -> list[str]:
    """``argv`` with the formula of ``check`` moved behind ``--``, so ``-\\frac{..}{..}`` is not an option.

    After the ``check`` subcommand the first positional is the quantity and the next token that is
    not one of check's own options is the formula, whatever its first character.

    >>> formula_after_dashes(["check", "q", "-x", "--timeout", "5"])
    ['check', '--timeout', '5', '--', 'q', '-x']
    """
    i = 0
    while i < len(argv):  # find the subcommand, skipping the global options and their values
        tok = argv[i]
        if tok == "--":
            return argv
        if tok.startswith("-"):
            i += 2 if _takes_value(tok) else 1
            continue
        break
    if i >= len(argv) or argv[i] != "check":
        return argv
    opts: list[str] = []
    pos: list[str] = []
    rest = argv[i + 1 :]
    j = 0
    while j < len(rest):
        tok = rest[j]
        if tok == "--":
            pos.extend(rest[j + 1 :])
            break
        if tok in _CHECK_WITH_VALUE:
            opts.extend(rest[j : j + 2])
            j += 2
            continue
        if tok in ("-h", "--help") or tok.startswith(tuple(o + "=" for o in _CHECK_WITH_VALUE)):
            opts.append(tok)
        elif pos or not tok.startswith("-"):
            pos.append(tok)  # the quantity, then the formula even if it starts with '-'
        else:
            opts.append(tok)  # an unknown option before the quantity: argparse reports it
        j += 1
    return [*argv[: i + 1], *opts, "--", *pos]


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
                "labelled": q.labelled,
            }
        )
    if args.json:
        print(json.dumps(rows, indent=2))
    else:
        for r in rows:
            syms = " ".join(s["latex"] for s in r["symbols"])
            print(f"{r['name']:<34} {r['relation']:<12} [{syms}]  {r['description']}  (on: {r['domain']})")
    return 0


def _cpu_seconds() -> float:
    """User and system time of this process and of its finished children (the workers)."""
    me, kids = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    return me.ru_utime + me.ru_stime + kids.ru_utime + kids.ru_stime


def cmd_run(args: argparse.Namespace) -> int:
    """The verification; its last line is the total wall time of the command and the CPU time it used."""
    from .errata.pool import default_jobs

    code = _run(args, args.jobs or default_jobs())
    print(f"total: {time.perf_counter() - _START:.1f} s (CPU {_cpu_seconds():.1f} s)")
    return code


def _run(args: argparse.Namespace, jobs: int) -> int:
    from .errata.report import drift, run_all, write_outputs

    load_all()
    t0 = time.perf_counter()
    results = run_all(args.only or "", echo=True, jobs=jobs)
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
    if args.check:  # exactly the comparison of tests/test_report.py, shown as a unified diff
        diff = drift(results, args.json, args.report)
        if diff:
            sys.stdout.write(diff)
            print("run `make verify` to regenerate the committed reports")
            return 1
        print("committed reports match a fresh run")
    else:
        write_outputs(results, total, json_path=args.json, report_path=args.report)
    from .errata.report import (
        independent_recheck,  # every certificate, by code that shares none of the engine's
    )

    t1 = time.perf_counter()
    rechecked, certified, failing = independent_recheck(results)
    took = time.perf_counter() - t1 + sum(r["_recheck"][2] for r in results if "_recheck" in r)
    where = f", in the {jobs} workers" if jobs > 1 else ""
    print(f"independent re-check: {rechecked} of {certified} certificates ({took:.1f} s{where})")
    for line in failing:
        print(f"  not re-checked: {line}")
    if rechecked < certified:
        return 1
    return 0 if args.lenient or not counts.get("error") else 1


def _main(argv: list[str] | None = None) -> int:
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
    c = sub.add_parser(
        "check",
        help="check a LaTeX formula against a derived quantity",
        description="Check a LaTeX formula against a derived quantity (list them with `quantities`).",
        epilog=CHECK_EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
        allow_abbrev=False,
    )
    c.add_argument("quantity", help="a derived quantity, e.g. theorem1.hyperbolic.l")
    c.add_argument("latex", help="the formula in LaTeX (may start with '-')")
    c.add_argument(
        "--timeout",
        type=_positive_seconds,
        default=60.0,
        metavar="S",
        help="wall-clock limit in seconds for the whole check, parsing included (default 60)",
    )
    c.add_argument(
        "--no-cache",
        action="store_true",
        help="derive the quantity afresh (derived values are cached, keyed by a digest of the sources)",
    )
    ct = sub.add_parser(
        "check-tex",
        help="check the formulas marked in LaTeX or Markdown notes",
        description="Check every formula marked with '%% check: QUANTITY' (LaTeX) or "
        "'<!-- check: QUANTITY -->' (Markdown) on the line before it (see proofs/errata/notes.py).",
        epilog=CHECK_TEX_EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    ct.add_argument("file", help="the notes (LaTeX or Markdown)")
    ct.add_argument(
        "--json", metavar="FILE", help="write a list of {line, quantity, latex, verdict, certificate, fix}"
    )
    ct.add_argument(
        "--timeout",
        type=_positive_seconds,
        default=300.0,
        metavar="S",
        help="wall-clock limit in seconds for the whole run (default 300)",
    )
    qp = sub.add_parser("quantities", help="list the derived quantities and the symbols each accepts")
    qp.add_argument("--json", action="store_true")
    vp = sub.add_parser("verify", help="the full verification (the default when no subcommand is given)")
    vp.add_argument("--json", help="write the verdicts as JSON to this file")
    vp.add_argument("--report", help="write the errata report (Markdown) to this file")
    vp.add_argument("--only", help="run only claims whose id starts with this prefix")
    vp.add_argument("--lenient", action="store_true", help="exit 0 even if a claim raised an error")
    vp.add_argument("--check", action="store_true", help="compare with the --json/--report files")
    for p in (ap, vp):
        p.add_argument(
            "--jobs",
            type=_jobs,
            default=0,
            metavar="N",
            help="worker processes for the verification (default: one per core; 1: this process alone)",
        )
    args = ap.parse_args(formula_after_dashes(sys.argv[1:] if argv is None else list(argv)))
    if args.cmd == "check":
        return cmd_check(args)
    if args.cmd == "quantities":
        return cmd_quantities(args)
    if args.cmd == "check-tex":
        from .errata.notes import check_file

        return check_file(args.file, timeout=args.timeout, json_path=args.json)
    return cmd_run(args)


def main(argv: list[str] | None = None) -> int:
    """``python -m proofs`` and the console script ``catadioptric-proofs``: output piped into ``head``
    ends quietly."""
    try:
        code = _main(argv)
        sys.stdout.flush()
    except BrokenPipeError:  # output piped into head: end quietly
        _silence_stdout()
        code = 0
    return code


def _end(code: int) -> None:
    """Exit without the interpreter's teardown, which frees sympy's objects one by one (0.1-0.3 s, as long
    as deciding a simple formula): by now every output is written and flushed, every file closed and every
    worker process joined, so there is nothing left for it to do."""
    try:
        sys.stdout.flush()
    except BrokenPipeError:
        _silence_stdout()
    sys.stderr.flush()
    os._exit(code)


if __name__ == "__main__":
    _end(main())
