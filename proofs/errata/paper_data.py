"""What the errata sheet needs to know about the paper's text, committed as ``paper_data.json``.

The paper (a markdown conversion of the PDF) is not part of the repository. The report reads only this
file: the math spans of the paper (every ``$$`` display and every inline ``$...$`` piece, whitespace
removed, with a few characters of context for the inline ones), the labels the paper defines (lemmas,
theorems, definitions, figures, numbered equations, sections), every cross-reference to them, every
citation, and the reference list. It is written by this module when the paper is available::

    python -m proofs.errata.paper_data [--paper PATH]      # rewrites proofs/errata/paper_data.json
    python -m proofs.errata.paper_data --check [--paper PATH]   # exit 1 if the committed file is stale

and ``source.sha256`` records which text it was made from.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import re
import sys
from functools import cache
from pathlib import Path
from typing import Any

DATA = Path(__file__).with_name("paper_data.json")
DEFAULT_PAPER = (
    Path(__file__).resolve().parents[3] / "shared" / "paper" / "catadioptric-projective-geometry.md"
)
CONTEXT = 24  # squashed characters of context kept on each side of an inline math piece

_PAGE_HEADER = re.compile(r"^#+\s*(\d+ Geyer and Daniilidis|Catadioptric Projective Geometry \d+)\s*$")
_HEADING = re.compile(r"^#+\s*(.*?)\s*$")


def squash(t: str) -> str:
    """``t`` without whitespace (the comparison the coverage counts use)."""
    return re.sub(r"\s+", "", t)


def _sentence(text: str, start: int, end: int) -> str:
    """The sentence of ``text`` around [start, end), whitespace collapsed, at most 320 characters."""
    left = max(text.rfind(". ", 0, start), text.rfind("\n\n", 0, start))
    right_candidates = [k for k in (text.find(". ", end), text.find("\n\n", end)) if k >= 0]
    right = min(right_candidates) if right_candidates else len(text)
    s = " ".join(text[left + 1 : right + 1].split())
    return s if len(s) <= 320 else s[:317] + "..."


def _sections(lines: list[str]) -> list[dict[str, Any]]:
    out = []
    for k, line in enumerate(lines, 1):
        m = _HEADING.match(line)
        if not m or _PAGE_HEADER.match(line):
            continue
        title = m.group(1).strip("* ")
        num = re.match(r"(\d+(?:\.\d+)?)\.\s+(.*)", title)
        if num:
            out.append({"id": num.group(1), "title": num.group(2), "line": k})
        elif title.startswith("Appendix"):
            out.append({"id": title, "title": title, "line": k})
        elif title == "References":
            out.append({"id": "References", "title": title, "line": k})
        elif k == 1:
            out.append({"id": "front", "title": title, "line": k})
    return out


def _section_at(sections: list[dict[str, Any]], line: int) -> str:
    sid = "front"
    for s in sections:
        if s["line"] <= line:
            sid = s["id"]
    return sid


def _labels(text: str, lines: list[str], sections: list[dict[str, Any]]) -> dict[str, dict[str, Any]]:
    """Every label the paper defines, with its statement or caption (first 240 characters)."""
    labels: dict[str, dict[str, Any]] = {}

    def add(key: str, line: int, statement: str) -> None:
        s = " ".join(statement.replace("*", "").split())
        labels.setdefault(key, {"line": line, "section": _section_at(sections, line), "statement": s[:240]})

    for k, line in enumerate(lines, 1):
        if m := re.match(r"^\*\*Lemma (\d+)\.\*\*\s*(.*)", line):
            add(f"Lemma {m.group(1)}", k, m.group(2))
        elif m := re.search(r"\*\*Lemma (\d+)\.\*\*\s*(.*)", line):  # a lemma run into a paragraph
            add(f"Lemma {m.group(1)}", k, m.group(2))
        if m := re.match(r"^\**Theorem (\d+)\**\s*\(([^)]*)\)\.\s*(.*)", line):
            add(f"Theorem {m.group(1)}", k, f"({m.group(2)}) {m.group(3)}")
        if m := re.match(r"^\*?Definition (\d+)\.\*?\s*(.*)", line):
            add(f"Definition {m.group(1)}", k, m.group(2))
        if m := re.match(r"^\*?Figure (\d+)\.\*?\s*(.*)", line):
            add(f"Fig. {m.group(1)}", k, m.group(2))
        if m := re.search(r"(?<![\w$])\((\d+)\)\s*\$*\s*$", line):
            add(f"Eq. ({m.group(1)})", k, line.strip())
    for m in re.finditer(r"\nNote\s*\n+\s*(\d+)\.\s*(.*)", text):
        add(f"Note {m.group(1)}", text.count("\n", 0, m.start()) + 2, m.group(2))
    for s in sections:
        if s["id"] not in ("front", "References"):
            key = s["id"] if s["id"].startswith("Appendix") else f"Section {s['id']}"
            add(key, s["line"], s["title"])
    return dict(sorted(labels.items(), key=lambda kv: kv[1]["line"]))


_REF_WORD = {
    "Lemma": "Lemma",
    "Lemmas": "Lemma",
    "Theorem": "Theorem",
    "Definition": "Definition",
    "Definitions": "Definition",
    "Fig.": "Fig.",
    "Figure": "Fig.",
    "Section": "Section",
    "Sections": "Section",
    "Eq.": "Eq.",
    "Eqs.": "Eq.",
}
_XREF = re.compile(
    r"(?<!\w)(Lemmas?|Theorem|Definitions?|Fig\.|Figure|Sections?|Eqs?\.)\*?\s*(?:\((\d+)\)|(\d+)\b)"
    r"((?:\s*(?:,|and)\s*\(?\d+\)?)*)|<sup>(\d+)</sup>"
)
_EQ_BARE = re.compile(r"\b(?:in|as|of)\s+\((\d)\)")
_RELATIVE = re.compile(r"\b(next|previous) section\b|\bin the next we\b|\bthe appendix\b")


def _is_definition_site(text: str, m: re.Match[str]) -> bool:
    """A label where it is defined (``**Lemma 1.**``, ``*Figure 3.*``, ``Definition 1.`` at a line's
    start, ``Theorem 1 (...)``), not a reference to it."""
    line_start = text.rfind("\n", 0, m.start()) + 1
    before = text[line_start : m.start()].strip("*# ")
    after = text[m.end() : m.end() + 3]
    if before == "" and (after.startswith((".", "*", "**")) or re.match(r"\s*\*?\*?\s*\(", after)):
        return True
    return text[max(0, m.start() - 2) : m.start()] == "**" and after.startswith(".")


def _crossrefs(
    text: str, masked: str, sections: list[dict[str, Any]], labels: dict[str, Any]
) -> list[dict[str, Any]]:
    out = []
    order = [s["id"] for s in sections if s["id"] not in ("front", "References")]

    def line_of(pos: int) -> int:
        return text.count("\n", 0, pos) + 1

    for m in _XREF.finditer(masked):
        if m.group(5):  # a footnote mark
            kind, nums = "Note", [m.group(5)]
        elif _is_definition_site(masked, m):
            continue
        else:
            kind = _REF_WORD[m.group(1)]
            nums = [m.group(2) or m.group(3), *re.findall(r"\d+", m.group(4) or "")]
        for n in nums:
            target = f"Eq. ({n})" if kind == "Eq." else f"{kind} {n}"
            line = line_of(m.start())
            out.append(
                {
                    "text": m.group(0).strip(),
                    "target": target,
                    "line": line,
                    "section": _section_at(sections, line),
                    "sentence": _sentence(text, m.start(), m.end()),
                }
            )
    for m in _EQ_BARE.finditer(masked):
        line = line_of(m.start())
        out.append(
            {
                "text": m.group(0),
                "target": f"Eq. ({m.group(1)})",
                "line": line,
                "section": _section_at(sections, line),
                "sentence": _sentence(text, m.start(), m.end()),
            }
        )
    for m in _RELATIVE.finditer(masked):
        line = line_of(m.start())
        here = _section_at(sections, line)
        word = m.group(0)
        if "appendix" in word:
            target = next((k for k in labels if k.startswith("Appendix")), "Appendix")
        else:
            top = [s for s in order if "." not in s or "." in here]  # siblings: 3.1 -> 3.2, 2 -> 3
            sib = [s for s in top if s.count(".") == here.count(".")]
            step = -1 if "previous" in word else 1
            k = sib.index(here) + step if here in sib else -1
            nxt = sib[k] if 0 <= k < len(sib) else "none"
            target = nxt if nxt.startswith("Appendix") else f"Section {nxt}"
        out.append(
            {
                "text": word,
                "target": target,
                "line": line,
                "section": here,
                "sentence": _sentence(text, m.start(), m.end()),
            }
        )
    return sorted(out, key=lambda r: (r["line"], r["text"]))


_NAME = r"[A-Z][A-Za-z'\-]+"
_AUTHORS = rf"{_NAME}(?: et al\.| and {_NAME})?"


def _surnames(authors: str) -> tuple[list[str], bool]:
    et_al = "et al" in authors
    names = [n for n in re.split(r",\s*|\s+and\s+|\s+et al\.?", authors) if n and n[0].isupper()]
    return names, et_al


def _citations(text: str, masked: str, sections: list[dict[str, Any]]) -> list[dict[str, Any]]:
    out = []

    def add(pos: int, shown: str, authors: str, year: str) -> None:
        names, et_al = _surnames(authors)
        line = text.count("\n", 0, pos) + 1
        out.append(
            {
                "text": shown,
                "authors": names,
                "et_al": et_al,
                "year": year,
                "line": line,
                "section": _section_at(sections, line),
            }
        )

    for m in re.finditer(r"\(([^()]*\b(?:19|20)\d\d\b[^()]*)\)", masked):
        for part in m.group(1).split(";"):
            pm = re.match(rf"\s*({_AUTHORS}(?:\s*\(Eds?\.\))?),\s*((?:19|20)\d\d)\b", part)
            if pm:
                add(m.start(), part.strip(), pm.group(1), pm.group(2))
    for m in re.finditer(rf"({_AUTHORS})\s+\(((?:19|20)\d\d)\)", masked):
        add(m.start(), m.group(0), m.group(1), m.group(2))
    return sorted(out, key=lambda r: (r["line"], r["text"]))


def _references(text: str) -> list[dict[str, Any]]:
    start = text.find("# References")
    if start < 0:
        return []
    items: list[str] = []
    for line in text[start:].splitlines()[1:]:
        if not line.strip() or _PAGE_HEADER.match(line):
            continue
        if line.startswith("- "):
            items.append(line[2:].strip())
        elif items:
            items[-1] += " " + line.strip()
    out = []
    for it in items:
        m = re.match(r"(.+?)\s+((?:19|20)\d\d)\.\s+(.*)", it)
        if not m:
            continue
        authors = re.findall(rf"({_NAME}),\s+(?:[A-Z][a-z]?\.)", m.group(1))
        out.append(
            {
                "authors": authors,
                "year": m.group(2),
                "text": it,
                "years_in_text": sorted(set(re.findall(r"\b((?:19|20)\d\d)\b", m.group(3)))),
            }
        )
    return out


def extract(text: str) -> dict[str, Any]:
    """The paper data (see the module docstring) from the markdown text of the paper."""
    lines = text.splitlines()
    sections = _sections(lines)
    displays = []
    for n, m in enumerate(re.finditer(r"\$\$(.*?)\$\$", text, flags=re.S)):
        line = text.count("\n", 0, m.start()) + 1
        displays.append(
            {"n": n, "line": line, "section": _section_at(sections, line), "tex": squash(m.group(1))}
        )
    no_displays = re.sub(r"\$\$(.*?)\$\$", lambda m: " " * len(m.group(0)), text, flags=re.S)
    flat = squash(text)
    inline = []
    cursor = 0  # position in ``flat``
    last = 0
    for n, m in enumerate(re.finditer(r"\$([^$]+?)\$", no_displays)):
        cursor += len(squash(text[last : m.start()]))
        last = m.start()
        piece = squash(m.group(0))
        line = text.count("\n", 0, m.start()) + 1
        inline.append(
            {
                "n": n,
                "line": line,
                "section": _section_at(sections, line),
                "tex": piece[1:-1],
                "before": flat[max(0, cursor - CONTEXT) : cursor],
                "after": flat[cursor + len(piece) : cursor + len(piece) + CONTEXT],
            }
        )
    # running text only: math (display and inline) and the reference list are masked for the scans below
    masked = re.sub(r"\$[^$]*?\$", lambda m: " " * len(m.group(0)), no_displays)
    refs_at = masked.find("# References")
    body = masked[:refs_at] if refs_at >= 0 else masked
    labels = _labels(text, lines, sections)
    return {
        "source": {
            "file": "catadioptric-projective-geometry.md",
            "sha256": hashlib.sha256(text.encode()).hexdigest(),
            "characters": len(text),
            "made_by": "python -m proofs.errata.paper_data",
        },
        "sections": sections,
        "labels": labels,
        "crossrefs": _crossrefs(text, body, sections, labels),
        "citations": _citations(text, body, sections),
        "references": _references(text),
        "displays": displays,
        "inline": inline,
    }


def dumps(data: dict[str, Any]) -> str:
    """JSON with one record a line (small diffs when the paper data changes)."""

    def one(v: Any) -> str:
        return json.dumps(v, ensure_ascii=False, separators=(",", ":"))

    parts = []
    for key, value in data.items():
        if isinstance(value, list):
            body = ",\n".join("  " + one(v) for v in value)
            parts.append(f" {one(key)}: [\n{body}\n ]")
        elif isinstance(value, dict) and key == "labels":
            body = ",\n".join(f"  {one(k)}: {one(v)}" for k, v in value.items())
            parts.append(f" {one(key)}: {{\n{body}\n }}")
        else:
            parts.append(f" {one(key)}: {one(value)}")
    return "{\n" + ",\n".join(parts) + "\n}\n"


@cache
def load() -> dict[str, Any]:
    """The committed paper data (empty lists when the file is missing)."""
    if not DATA.exists():
        return {
            "source": None,
            "sections": [],
            "labels": {},
            "crossrefs": [],
            "citations": [],
            "references": [],
            "displays": [],
            "inline": [],
        }
    return json.loads(DATA.read_text())


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(
        prog="python -m proofs.errata.paper_data", description=__doc__.split("\n")[0]
    )
    ap.add_argument("--paper", type=Path, default=DEFAULT_PAPER, help="the markdown text of the paper")
    ap.add_argument("--check", action="store_true", help="exit 1 if the committed data differs")
    args = ap.parse_args(argv)
    if not args.paper.exists():
        print(f"the paper text is not at {args.paper}", file=sys.stderr)
        return 2
    fresh = dumps(extract(args.paper.read_text()))
    if args.check:
        same = DATA.exists() and DATA.read_text() == fresh
        print(f"{DATA.name} {'matches' if same else 'differs from'} {args.paper}")
        return 0 if same else 1
    DATA.write_text(fresh)
    print(f"wrote {DATA}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
