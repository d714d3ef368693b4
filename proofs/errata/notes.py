r"""``python -m proofs check-tex FILE``: check the formulas an author marks in LaTeX or Markdown notes.

A mark is a comment on the line before a formula: ``% check: QUANTITY`` (LaTeX) or
``<!-- check: QUANTITY -->`` (Markdown; either kind is read in any file). The formula after it is

* a display: ``$$ ... $$``, ``\[ ... \]``, an ``equation`` environment, or an ``align`` environment (also
  ``align*``, ``gather``, ``eqnarray``, an ``aligned`` inside a display): each line of an align, up to
  ``\\``, is a formula of its own; a mark inside the environment, before a line, marks that line alone;
* or the one inline ``$...$`` of the next non-blank line.

Blank lines may separate a mark from its formula. A formula ``lhs = rhs`` (or ``lhs &= rhs``) is compared by
its right side; ``&``, ``\label{..}``, ``\nonumber``, ``\notag`` and trailing punctuation are dropped.

Every formula is checked like ``python -m proofs check`` (the exact decision, then the independent
re-check of the certificate); a wrong one gets the smallest edit that makes it hold, where one exists
(:func:`proofs.errata.catalog.smallest_correction`). Bad input (an unknown quantity, a mark with no
formula after it, LaTeX that does not parse) is reported with its line; the rest is still checked.
Exit code: 1 when a marked formula fails (or holds only generically, with an exact degenerate point),
else 2 when one is bad input or undecided, else 0. One wall-clock limit covers the whole run: the
checks run in one forked worker that reports each result as it is decided; when the limit is reached
the worker is killed and the formulas not yet checked are reported as such.
"""

from __future__ import annotations

import json
import multiprocessing
import re
import sys
import time
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

_MARK = re.compile(r"^\s*(?:%+\s*check:\s*(?P<tex>\S+)\s*|<!--\s*check:\s*(?P<md>\S+?)\s*-->\s*)$")
_ROWS_ENVS = (
    "align",
    "align*",
    "aligned",
    "alignat",
    "alignat*",
    "gather",
    "gather*",
    "gathered",
    "eqnarray",
    "eqnarray*",
    "split",
    "multline",
    "multline*",
    "flalign",
    "flalign*",
)
_SINGLE_ENVS = ("equation", "equation*", "displaymath", "math")
_INLINE = re.compile(r"(?<![\\$])\$(?!\$)(?P<body>(?:[^$\\]|\\.)+?)\$(?!\$)")
_DROP = re.compile(r"\\label\{[^{}]*\}|\\nonumber\b|\\notag\b|\\tag\{[^{}]*\}|&")


@dataclass
class Formula:
    """One marked formula: where it is, what it is checked against, and its text (None: bad input)."""

    line: int  # 1-based line of the formula's first character
    quantity: str
    latex: str | None
    mark: int  # 1-based line of its mark
    #: (line, column) in the file of each character of ``latex`` (for errors inside the formula)
    where: list[tuple[int, int]] = field(default_factory=list)
    error: str | None = None


@dataclass
class _Chars:
    """Text of a piece of the file with the (line, column) of each character."""

    text: str
    pos: list[tuple[int, int]]

    def blank(self, pattern: re.Pattern[str]) -> _Chars:
        """Replace the matches by spaces (positions stay aligned)."""
        return _Chars(pattern.sub(lambda m: " " * len(m.group(0)), self.text), self.pos)

    def strip(self) -> _Chars:
        lead = len(self.text) - len(self.text.lstrip())
        n = len(self.text.strip())
        return _Chars(self.text[lead : lead + n], self.pos[lead : lead + n])

    def __getitem__(self, k: slice) -> _Chars:
        return _Chars(self.text[k], self.pos[k])


def _chars(lines: list[str], first: int, start: int, last: int, end: int) -> _Chars:
    """Lines ``first..last`` (0-based, inclusive) from column ``start`` of the first to column ``end`` of the
    last (0-based, exclusive), joined by newlines."""
    text: list[str] = []
    pos: list[tuple[int, int]] = []
    for k in range(first, last + 1):
        line = lines[k]
        a = start if k == first else 0
        b = end if k == last else len(line)
        for c in range(a, b):
            text.append(line[c])
            pos.append((k + 1, c + 1))
        if k != last:
            text.append("\n")
            pos.append((k + 1, len(line) + 1))
    return _Chars("".join(text), pos)


def _top_level(text: str, target: str, opening: str = "{[(", closing: str = "}])") -> list[int]:
    """Positions of ``target`` outside environments and the ``opening``/``closing`` brackets."""
    out, depth, env, i = [], 0, 0, 0
    while i < len(text):
        if text.startswith("\\begin{", i):
            env += 1
        elif text.startswith("\\end{", i):
            env -= 1
        if text.startswith(target, i) and depth == 0 and env == 0:
            out.append(i)
            i += len(target)
            continue
        ch = text[i]
        if ch == "\\":
            i += 2
            continue
        if ch in opening:
            depth += 1
        elif ch in closing:
            depth -= 1
        i += 1
    return out


def _depth(text: str) -> int:
    depth, i = 0, 0
    while i < len(text):
        if text[i] == "\\":
            i += 2
            continue
        depth += (text[i] in "([") - (text[i] in ")]")
        i += 1
    return depth


def _formula(chars: _Chars, quantity: str, mark: int) -> Formula:
    """The checked text of one formula: ``&``, labels and trailing punctuation dropped, the right side of
    ``lhs = rhs``."""
    c = chars.blank(_DROP).strip()
    line = c.pos[0][0] if c.pos else (chars.pos[0][0] if chars.pos else mark + 1)
    while True:
        before = c.text
        if c.text[-1:] in (",", ".", ";"):
            c = c[:-1].strip()
        if c.text[-2:] in ("\\,", "\\;", "\\!") or c.text.endswith("\\quad"):
            c = c[: c.text.rindex("\\")].strip()
        if c.text == before:
            break
    defs = _top_level(c.text, ":=")
    eqs = [
        i for i in _top_level(c.text, "=") if i - 1 not in defs and not (i > 0 and c.text[i - 1] in "<>!\\")
    ]
    cuts = sorted([(i, 2) for i in defs] + [(i, 1) for i in eqs])
    if len(cuts) > 1:
        return Formula(line, quantity, None, mark, error="a chain of equations: mark one formula per line")
    if cuts:
        i, n = cuts[0]
        c = c[i + n :].strip()
    if not c.text:
        return Formula(line, quantity, None, mark, error="an empty formula")
    return Formula(c.pos[0][0], quantity, c.text.replace("\n", " "), mark, where=c.pos)


_ENV_CMD = re.compile(
    r"\\(?:begin|end)\{(?:" + "|".join(re.escape(e) for e in _ROWS_ENVS) + r")\}(?:\{[0-9]*\})?"
)
_INNER_MARK = re.compile(r"(?<!\\)%+[ \t]*check:[ \t]*(\S+)[^\n]*|<!--\s*check:\s*(\S+?)\s*-->")
_COMMENT = re.compile(r"(?<!\\)%[^\n]*|<!--.*?-->", re.S)


def _display(body: _Chars, quantity: str | None, mark: int, rows: bool) -> list[Formula]:
    r"""The formulas of a display body: one, or (``rows``: an align-like environment) one per row, rows
    split at top-level ``\\``. A mark inside the body marks the row after it."""
    marks = [(m.start(), m.group(1) or m.group(2)) for m in _INNER_MARK.finditer(body.text)]
    c = body.blank(_COMMENT).blank(_ENV_CMD)
    if not rows:
        own = [q for _, q in marks]
        q = own[-1] if own else quantity
        if q is None:
            return []
        at = body.pos[marks[-1][0]][0] if own else mark
        return [_formula(c, q, at)]
    out: list[Formula] = []
    # rows end at \\\\ outside braces and environments; a row whose ( or [ is still open goes on in the
    # next (a formula broken over two lines of the align)
    seps = _top_level(c.text, "\\\\", "{", "}")
    spans: list[tuple[int, int]] = []
    joined = list(c.text)
    for a, b in zip([0] + [i + 2 for i in seps], [*seps, len(c.text)], strict=True):
        if spans and _depth(c.text[spans[-1][0] : spans[-1][1]]) > 0:
            joined[a - 2 : a] = "  "  # the line break inside the formula
            spans[-1] = (spans[-1][0], b)
        else:
            spans.append((a, b))
    c = _Chars("".join(joined), c.pos)
    for a, b in spans:
        row = c[a:b]
        if not row.text.strip():
            continue
        first = a + len(row.text) - len(row.text.lstrip())
        own = [(p, q) for p, q in marks if a <= p < first]
        q = own[-1][1] if own else quantity
        if q is None:
            continue
        at = body.pos[own[-1][0]][0] if own else mark
        out.append(_formula(row, q, at))
    return out


def scan(text: str) -> list[Formula]:
    """Every marked formula of a notes file, in order (bad input as formulas with an ``error``)."""
    lines = text.splitlines()
    out: list[Formula] = []
    k = 0
    fence: str | None = None
    while k < len(lines):
        stripped = lines[k].strip()
        if fence is not None:  # Markdown code: no marks, no formulas
            if stripped.startswith(fence):
                fence = None
            k += 1
            continue
        if stripped.startswith(("```", "~~~")):
            fence = stripped[:3]
            k += 1
            continue
        m = _MARK.match(lines[k])
        if not m:
            got, k = _formulas_at(lines, k, None, 0)
            out.extend(got)
            continue
        quantity, mark = m.group("tex") or m.group("md"), k + 1
        k += 1
        while k < len(lines) and not lines[k].strip():
            k += 1
        if k >= len(lines) or _MARK.match(lines[k]):
            out.append(Formula(mark, quantity, None, mark, error="a mark with no formula after it"))
            continue
        got, k = _formulas_at(lines, k, quantity, mark)
        out.extend(got)
    return out


def _formulas_at(lines: list[str], k: int, quantity: str | None, mark: int) -> tuple[list[Formula], int]:
    """The formulas of the display starting on line ``k`` (or, after a mark, of the line's one inline
    formula), and the line after them."""
    line = lines[k]
    stripped = line.lstrip()
    col = len(line) - len(stripped)
    env = None
    if stripped.startswith("$$"):
        opener, closer = "$$", "$$"
    elif stripped.startswith("\\["):
        opener, closer = "\\[", "\\]"
    else:
        env_m = re.match(r"\\begin\{([A-Za-z*]+)\}(?:\{[0-9]*\})?", stripped)
        env = env_m.group(1) if env_m else None
        if env not in _ROWS_ENVS and env not in _SINGLE_ENVS:
            return _inline(lines, k, quantity, mark), k + 1
        opener, closer = env_m.group(0), f"\\end{{{env}}}"
    begin = col + len(opener)
    end = _find(lines, k, begin, closer)
    if end is None:
        if quantity is None:
            return [], k + 1
        return [
            Formula(k + 1, quantity, None, mark, error=f"the display is never closed (no {closer})")
        ], len(lines)
    j, at = end
    body = _chars(lines, k, begin, j, at)
    rows = env in _ROWS_ENVS or bool(_ENV_CMD.search(body.text))
    return _display(body, quantity, mark, rows), j + 1


def _find(lines: list[str], k: int, col: int, closer: str) -> tuple[int, int] | None:
    """(line, column) of the first ``closer`` at or after column ``col`` of line ``k``, or None."""
    for j in range(k, len(lines)):
        at = lines[j].find(closer, col if j == k else 0)
        if at >= 0:
            return j, at
    return None


def _inline(lines: list[str], k: int, quantity: str | None, mark: int) -> list[Formula]:
    if quantity is None:
        return []
    found = list(_INLINE.finditer(lines[k]))
    if len(found) != 1:
        why = "no inline $...$" if not found else f"{len(found)} inline formulas (mark a line with one)"
        return [
            Formula(
                k + 1, quantity, None, mark, error=f"a mark with no formula after it: the next line has {why}"
            )
        ]
    m = found[0]
    return [_formula(_chars(lines, k, m.start("body"), k, m.end("body")), quantity, mark)]


# -- checking ---------------------------------------------------------------------------------------

FIX_SECONDS = 20.0  # at most this long for the smallest correction of one wrong formula


def _one_line(text: str) -> str:
    text = " ".join(str(text).split())
    return text if len(text) <= 2000 else text[:2000] + " ..."


def _certificate(v: Any) -> str:
    from .checker import counterexample_words

    words = counterexample_words(v)
    if words is not None:
        return f"counterexample: {words}"
    return f"{v.certificate.kind}: {v.certificate.detail}"


def _at_file(f: Formula, column: int | None) -> str:
    """'line L, column C' of the file for a column of the formula, when known."""
    if column is None or not f.where:
        return ""
    line, col = f.where[min(max(column, 1), len(f.where)) - 1]
    if column > len(f.where):
        col += column - len(f.where)
    return f" (line {line}, column {col} of the file)"


def check_formula(f: Formula, deadline: float) -> dict[str, Any]:
    """The result of one marked formula: ``line``, ``quantity``, ``latex``, ``verdict``, ``certificate``,
    ``fix``, for a decided formula ``convention`` and ``undefined_where`` (the zeros of its denominators as
    written not proven non-zero), and ``code``: 0 holds, 1 fails, 2 bad input or undecided. Never raises."""
    from ..kernel.engine import FAILS, WitnessDisagreement
    from ..kernel.registry import QUANTITIES
    from .checker import CheckError, check, exit_code, undefined_where, unknown_quantity, verdict_word
    from .latex import LatexError

    out: dict[str, Any] = {"line": f.line, "quantity": f.quantity, "latex": f.latex, "fix": None}
    if f.error is not None:
        return {**out, "verdict": "error", "certificate": f.error, "code": 2}
    if f.quantity not in QUANTITIES:
        return {**out, "verdict": "error", "certificate": str(unknown_quantity(f.quantity)), "code": 2}
    try:
        v = check(f.quantity, f.latex or "")
        code = exit_code(v)
        if code in (0, 1):  # a verdict that decides is re-checked independently before it is reported
            from ..kernel.independent import recheck_verdict

            r = recheck_verdict(v)
            if not r.ok:
                why = f"internal error: the certificate of {f.quantity} does not re-check: {r.reason}"
                return {**out, "verdict": "error", "certificate": why, "code": 2}
        out.update(verdict=verdict_word(v), certificate=_one_line(_certificate(v)), code=code)
        out.update(convention=v.convention, undefined_where=undefined_where(v))
        if v.verdict == FAILS:
            from .catalog import smallest_correction

            left = min(FIX_SECONDS, deadline - time.monotonic() - 1)
            fix = (
                smallest_correction(QUANTITIES[f.quantity], f.latex or "", seconds=left) if left > 0 else None
            )
            out["fix"] = f"{fix[0]}: {fix[1]}" if fix else None
        return out
    except WitnessDisagreement as exc:
        why = f"internal error in {f.quantity}: {_one_line(str(exc))}"
    except (CheckError, LatexError) as exc:
        why = _one_line(str(exc)) + _at_file(f, getattr(exc, "column", None))
    except Exception as exc:  # noqa: BLE001 - any other failure is an internal error, never a verdict
        why = f"internal error: {type(exc).__name__}: {_one_line(str(exc))}"
    return {**out, "verdict": "error", "certificate": why, "code": 2}


def _worker(conn: Any, formulas: list[Formula], deadline: float) -> None:  # pragma: no cover - forked
    try:
        for k, f in enumerate(formulas):
            conn.send((k, check_formula(f, deadline)))
        conn.send(None)
    except BaseException:  # noqa: BLE001 - the parent reports the formulas without a result
        pass
    finally:
        conn.close()


def results(formulas: list[Formula], timeout: float) -> Iterator[dict[str, Any]]:
    """The result of each formula, in order, as it is decided: bad input at once, the checks from one
    forked worker under one wall-clock limit (the worker is killed when it is reached)."""
    deadline = time.monotonic() + timeout
    todo = [f for f in formulas if f.error is None]
    ctx = multiprocessing.get_context("fork")
    recv, send = ctx.Pipe(duplex=False)
    proc = ctx.Process(target=_worker, args=(send, todo, deadline), daemon=True) if todo else None
    if proc is not None:
        proc.start()
    send.close()
    done = False
    try:
        for f in formulas:
            if f.error is not None:
                yield check_formula(f, deadline)
                continue
            got = None
            if not done:
                try:
                    if recv.poll(max(0.0, deadline - time.monotonic())):
                        msg = recv.recv()
                        got = None if msg is None else msg[1]
                except (EOFError, OSError):
                    got = None
                if got is None:
                    done = True
            if got is None:
                limit = time.monotonic() >= deadline
                why = (
                    f"not checked: the time limit of {timeout:g} s was reached"
                    if limit
                    else "not checked: the check process ended without a result"
                )
                got = {
                    "line": f.line,
                    "quantity": f.quantity,
                    "latex": f.latex,
                    "verdict": "error",
                    "certificate": why,
                    "fix": None,
                    "code": 2,
                }
            yield got
    finally:
        recv.close()
        if proc is not None:
            if proc.is_alive():
                proc.kill()
            proc.join()


def exit_status(rs: list[dict[str, Any]]) -> int:
    """1 if a formula fails; else 2 if one is bad input or undecided; else 0."""
    codes = {r["code"] for r in rs}
    return 1 if 1 in codes else 2 if 2 in codes else 0


def report_line(path: str, r: dict[str, Any]) -> str:
    lines = [f"{path}:{r['line']}: {r['quantity']}: {r['verdict']}", f"    {r['certificate']}"]
    if r.get("convention"):
        lines.append(f"    convention: {r['convention']}")
    if r.get("undefined_where"):
        lines.append(f"    undefined where: {', '.join(r['undefined_where'])} (a denominator as written)")
    if r.get("fix"):
        lines.append(f"    fix: {r['fix']}")
    return "\n".join(lines)


def summary(rs: list[dict[str, Any]]) -> str:
    counts: dict[str, int] = {}
    for r in rs:
        counts[r["verdict"]] = counts.get(r["verdict"], 0) + 1
    parts = ", ".join(f"{k} {v}" for k, v in sorted(counts.items()))
    return f"{len(rs)} marked formula{'s' if len(rs) != 1 else ''}" + (f": {parts}" if parts else "")


def check_file(path: str, timeout: float = 300.0, json_path: str | None = None) -> int:
    """``check-tex``: check every marked formula of ``path``, print one report per formula, return the exit
    code (0 all hold, 1 one fails, 2 bad input / undecided / a file that cannot be read)."""
    from ..kernel.registry import load_all

    try:
        text = Path(path).read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        print(f"error: cannot read {path}: {_one_line(str(exc))}", file=sys.stderr)
        return 2
    formulas = scan(text)
    if not formulas:
        print(
            f"error: {path} has no marked formula (mark one with '% check: QUANTITY' or "
            "'<!-- check: QUANTITY -->' on the line before it)",
            file=sys.stderr,
        )
        return 2
    load_all()
    out: list[dict[str, Any]] = []
    for r in results(formulas, timeout):
        out.append(r)
        print(report_line(path, r), flush=True)
    print(summary(out), flush=True)
    if json_path:
        keys = ("line", "quantity", "latex", "verdict", "certificate", "convention", "undefined_where", "fix")
        rows = [{k: r.get(k, [] if k == "undefined_where" else None) for k in keys} for r in out]
        Path(json_path).write_text(json.dumps(rows, indent=1) + "\n")
    return exit_status(out)
