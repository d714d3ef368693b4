"""Every math span of REPORT.md renders with KaTeX in strict mode; no LaTeX sits outside math or code.

KaTeX is pinned in ``tests/katex/package.json`` (with its lock file) and installed there by ``npm ci``
the first time the test runs; the spans are rendered by ``tests/katex/render.mjs`` under node. The test
is skipped only when node is not installed.
"""

from __future__ import annotations

import json
import re
import shutil
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
KATEX_DIR = Path(__file__).with_name("katex")
REPORT_MD = ROOT / "REPORT.md"


def math_spans(text: str) -> list[dict[str, object]]:
    """The math of a GitHub markdown text: ``math`` code blocks and ``$$..$$`` (display), ``$..$``
    (inline); other code blocks, code spans and escaped dollars are not math."""
    spans: list[dict[str, object]] = []
    fence: str | None = None
    block: list[str] = []
    start = 0
    for n, line in enumerate(text.splitlines(), 1):
        if fence is not None:
            if line.startswith("```"):
                if fence == "math":
                    spans.append({"tex": "\n".join(block), "display": True, "where": f"REPORT.md:{start}"})
                fence, block = None, []
            else:
                block.append(line)
            continue
        if line.startswith("```"):
            fence, start = line[3:].strip(), n
            continue
        for tex, display in _inline_math(line):
            spans.append({"tex": tex, "display": display, "where": f"REPORT.md:{n}"})
    assert fence is None, "REPORT.md ends inside a code block"
    return spans


def _outside_code(line: str) -> str:
    """The line with code spans and escaped characters blanked out."""
    line = re.sub(r"(`+)(.+?)\1", lambda m: " " * len(m.group(0)), line)
    return re.sub(r"\\[\\$*_]", "  ", line)  # markdown escapes: \\ \$ \* \_


def _inline_math(line: str) -> list[tuple[str, bool]]:
    bare = _outside_code(line)
    out = []
    for m in re.finditer(r"\$\$(.+?)\$\$|\$(?=\S)(.+?)(?<=\S)\$", bare):
        a, b = m.span(1) if m.group(1) is not None else m.span(2)
        out.append((line[a:b], m.group(1) is not None))
    return out


def _text_outside_math(text: str) -> list[tuple[int, str]]:
    rows = []
    fence = None
    for n, line in enumerate(text.splitlines(), 1):
        if line.startswith("```"):
            fence = None if fence is not None else line[3:].strip()
            continue
        if fence is not None:
            continue
        bare = _outside_code(line)
        bare = re.sub(r"\$\$(.+?)\$\$|\$(?=\S)(.+?)(?<=\S)\$", lambda m: " " * len(m.group(0)), bare)
        rows.append((n, bare))
    return rows


def test_math_extraction_rules():
    text = "a $x^2$ and `$not$` and \\$5 and $$y$$\n```math\n\\frac{1}{2}\n```\n```text\n$no$\n```\n"
    spans = math_spans(text)
    assert [(s["tex"], s["display"]) for s in spans] == [("x^2", False), ("y", True), ("\\frac{1}{2}", True)]


def test_no_latex_outside_math_and_no_prose_inside_math():
    text = REPORT_MD.read_text()
    stray = [
        (n, m.group(0)) for n, bare in _text_outside_math(text) for m in re.finditer(r"\\[A-Za-z]+", bare)
    ]
    assert not stray, f"LaTeX outside math or code: {stray[:10]}"
    for s in math_spans(text):
        words = re.sub(r"\\[A-Za-z]+", " ", str(s["tex"]))
        assert not re.search(r"[A-Za-z]{2,}\s+[A-Za-z]{2,}\s+[A-Za-z]{2,}\s+[A-Za-z]{2,}", words), (
            f"prose inside math at {s['where']}: {s['tex']}"
        )


def test_no_math_in_table_cells():
    for n, line in enumerate(REPORT_MD.read_text().splitlines(), 1):
        if line.startswith("|"):
            assert "\\begin" not in line and "$" not in _outside_code(line), f"REPORT.md:{n}: math in a table"


def _katex_ready() -> Path:
    node = shutil.which("node")
    if node is None:
        pytest.skip("node is not installed: KaTeX cannot be run")
    if not (KATEX_DIR / "node_modules" / "katex").exists():
        npm = shutil.which("npm")
        assert npm, "node is installed but npm is not: cannot install KaTeX (tests/katex/package.json)"
        done = subprocess.run(
            [npm, "ci", "--no-audit", "--no-fund", "--loglevel=error"],
            cwd=KATEX_DIR,
            capture_output=True,
            text=True,
            timeout=300,
        )
        assert done.returncode == 0, f"npm ci failed in tests/katex: {done.stderr[-2000:]}"
    return Path(node)


def render_errors(spans: list[dict[str, object]]) -> list[dict[str, str]]:
    node = _katex_ready()
    done = subprocess.run(
        [str(node), "render.mjs"],
        cwd=KATEX_DIR,
        input=json.dumps(spans),
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert done.returncode == 0, done.stderr[-2000:]
    return json.loads(done.stdout)


def test_katex_flags_bad_math():
    bad = render_errors(
        [{"tex": "\\frac{1}{", "display": False, "where": "x"}, {"tex": "x", "display": True, "where": "y"}]
    )
    assert [e["where"] for e in bad] == ["x"]


def test_every_math_span_of_the_report_renders_with_katex_strict():
    spans = math_spans(REPORT_MD.read_text())
    assert len(spans) > 50  # the findings print their formulas as display math
    errors = render_errors(spans)
    assert not errors, "\n".join(f"{e['where']}: {e['error']}\n    {e['tex'][:200]}" for e in errors[:15])
