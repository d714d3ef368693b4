"""Edits of a printed formula written in the paper's own LaTeX: the text of the correction, not sympy's.

The errata sheet states a correction as the printed formula with the smallest change to its text
(``l\\sqrt{1 - n_z^2} + cln_z = 0`` becomes ``-l\\sqrt{1 - n_z^2} + cln_z = 0``; ``(-1)^{i}`` becomes
``(-1)^{i+1}``), so the reader sees the paper's symbols and form. This module only works on text:

* :func:`candidates` lists single textual edits of a formula (the sign of a term, a label, an
  exponent, one symbol for another), each with the sub-formula it changes, old and new;
* :func:`pieces` gives the smallest balanced sub-formulas in which two versions of a formula differ
  (used to show the edit of a reconstruction);
* :func:`transfer` applies an edit found on the formula that was checked (a right-hand side, or a
  spelling with symbols renamed) to the printed item.

Whether an edit makes the formula hold is decided by the engine (:mod:`proofs.errata.catalog`).

>>> [c.new_piece for c in candidates(r"(0, 0, 4p\\epsilon, \\epsilon^2 - 1)") if c.kind == "sign"][:2]
['-4p\\\\epsilon', '-\\\\epsilon^2']
>>> pieces(r"\\sqrt{1-l^{2}-n_{z}}", r"\\sqrt{1-l^{2}}-n_{z}")
[('\\\\sqrt{1-l^{2}-n_{z}}', '\\\\sqrt{1-l^{2}}-n_{z}')]
"""

from __future__ import annotations

import re
from collections.abc import Iterator
from dataclasses import dataclass
from difflib import SequenceMatcher

_TOKEN = re.compile(r"\\[A-Za-z]+|\\.|\s+|.", re.S)
OPEN = {"{": "}", "(": ")", "[": "]"}
CLOSE = {v: k for k, v in OPEN.items()}
_SEPARATORS = {",", ";", "&", "\\\\", "=", ":"}
_TAKES_ARGS = {
    "\\sqrt",
    "\\frac",
    "\\mathbf",
    "\\hat",
    "\\widehat",
    "\\tilde",
    "\\widetilde",
    "\\overline",
    "\\left",
    "\\right",
    "\\begin",
    "\\end",
    "\\mathbb",
    "\\text",
    "\\operatorname",
}
_FAMILIES = [["n_x", "n_y", "n_z"], ["x", "y", "z", "w"], ["l", "m"], ["\\alpha", "\\beta"]]


def tokens(tex: str) -> list[str]:
    return _TOKEN.findall(tex)


def balanced(tex: str) -> bool:
    """Braces balance and every ``\\begin`` has its ``\\end`` (what a LaTeX renderer needs)."""
    depth = 0
    for t in tokens(tex):
        if t == "{":
            depth += 1
        elif t == "}":
            depth -= 1
            if depth < 0:
                return False
    return (
        depth == 0
        and tex.count("\\begin") == tex.count("\\end")
        and tex.count("\\left") == tex.count("\\right")
    )


@dataclass(frozen=True)
class Candidate:
    """One textual edit: ``text`` is the whole edited formula; ``old_piece``/``new_piece`` the changed
    sub-formula; ``start`` its position in the original (-1 when every occurrence is changed)."""

    kind: str
    desc: str
    text: str
    old_piece: str
    new_piece: str
    start: int
    count: int = 1


@dataclass(frozen=True)
class _Term:
    start: int  # character offsets
    end: int
    sign: str  # "", "+", "-"
    sign_at: int
    unary: bool
    depth: int


def _terms(tex: str) -> list[_Term]:
    """The additive terms of every group of ``tex`` (a group: the whole, braces, parentheses, a matrix
    cell), with the sign in front of each; sub- and superscripts are not searched."""
    toks = tokens(tex)
    pos = [0]
    for t in toks:
        pos.append(pos[-1] + len(t))
    out: list[_Term] = []
    # stack of open groups: (closing token, skip) ; skip = a sub/superscript or environment name
    stack: list[tuple[str, bool]] = [("", False)]
    cur_start: list[int | None] = [None]
    cur_sign: list[tuple[str, int, bool]] = [("", -1, True)]
    seen_term: list[bool] = [False]

    def flush(k: int) -> None:
        s = cur_start[-1]
        if s is not None and not stack[-1][1]:
            end = pos[k]
            while end > s and tex[end - 1].isspace():
                end -= 1
            sign, at, unary = cur_sign[-1]
            if tex[s:end].strip():
                out.append(_Term(s, end, sign, at, unary, len(stack) - 1))
        cur_start[-1] = None
        cur_sign[-1] = ("", -1, not seen_term[-1])

    prev = ""
    for k, t in enumerate(toks):
        if t.isspace():
            continue
        if t in OPEN or (t == "\\left" and False):
            if cur_start[-1] is None:
                cur_start[-1] = pos[k]
            skip = stack[-1][1] or prev in ("^", "_") or prev in ("\\begin", "\\end")
            stack.append((OPEN[t], skip))
            cur_start.append(None)
            cur_sign.append(("", -1, True))
            seen_term.append(False)
        elif t in CLOSE and len(stack) > 1 and stack[-1][0] == t:
            flush(k)
            stack.pop()
            cur_start.pop()
            cur_sign.pop()
            seen_term.pop()
        elif t in ("+", "-") and cur_start[-1] is None and cur_sign[-1][0] == "":
            cur_sign[-1] = (t, pos[k], not seen_term[-1])
        elif t in ("+", "-"):
            flush(k)
            seen_term[-1] = True
            cur_sign[-1] = (t, pos[k], False)
        elif t in _SEPARATORS:
            flush(k)
            seen_term[-1] = False
            cur_sign[-1] = ("", -1, True)
        elif t == "\\right":
            flush(k)
        else:
            if cur_start[-1] is None:
                cur_start[-1] = pos[k]
            seen_term[-1] = True
        prev = t
    flush(len(toks))
    return out


def _replace(tex: str, start: int, end: int, new: str) -> str:
    return tex[:start] + new + tex[end:]


def _occurrences(tex: str, piece: str) -> list[int]:
    return [m.start() for m in re.finditer(re.escape(piece), tex)]


def candidates(tex: str, pair: bool = False) -> Iterator[Candidate]:
    """Single textual edits of ``tex``, the likeliest first: the pair label, the sign of one term
    (outer terms first), the same sign edit wherever the same term recurs, an exponent, a symbol."""
    seen: set[str] = set()

    def fresh(c: Candidate) -> bool:
        if c.text in seen or c.text == tex:
            return False
        seen.add(c.text)
        return True

    if pair:
        label = re.compile(r"\(-1\)\^\{?i\}?")
        if label.search(tex):
            c = Candidate(
                "label",
                "(-1)^i -> (-1)^{i+1}",
                label.sub("(-1)^{i+1}", tex),
                "(-1)^{i}",
                "(-1)^{i+1}",
                -1,
                len(label.findall(tex)),
            )
            if fresh(c):
                yield c
    sign_edits: list[Candidate] = []
    late: list[Candidate] = []
    whole = len(tex.rstrip())
    for term in sorted(_terms(tex), key=lambda t: (t.start == 0 and t.end >= whole, t.depth, t.start)):
        body = tex[term.start : term.end]
        if body.strip() in ("0",):
            continue
        if term.sign == "":
            new = _replace(tex, term.start, term.start, "-")
            c = Candidate("sign", f"sign of {body}", new, body, "-" + body, term.start)
        elif term.sign == "-" and term.unary:
            gap = tex[term.sign_at + 1 : term.start]
            new = _replace(tex, term.sign_at, term.start, "")
            c = Candidate("sign", f"sign of {body}", new, "-" + gap + body, body, term.sign_at)
        else:
            flip = "+" if term.sign == "-" else "-"
            gap = tex[term.sign_at + 1 : term.start]
            new = _replace(tex, term.sign_at, term.sign_at + 1, flip)
            c = Candidate(
                "sign", f"sign of {body}", new, term.sign + gap + body, flip + gap + body, term.sign_at
            )
        sign_edits.append(c)
        if body.strip().isdigit():
            late.append(c)  # the sign of a constant (w = 1 of a point): after the other sign edits
            continue
        if fresh(c):
            yield c
    for c in sign_edits:  # the same edit wherever the same signed term recurs (a repeated typo)
        where = _occurrences(tex, c.old_piece)
        if len(where) > 1:
            every = tex.replace(c.old_piece, c.new_piece)
            e = Candidate(
                "sign",
                f"{c.desc} (all {len(where)} occurrences)",
                every,
                c.old_piece,
                c.new_piece,
                -1,
                len(where),
            )
            if fresh(e):
                yield e
    for c in late:
        if fresh(c):
            yield c
    for m in re.finditer(
        r"((?:\\[A-Za-z]+|[A-Za-z])(?:_\{[A-Za-z0-9]\}|_[A-Za-z0-9])?)\^(?:\{(-?\d)\}|(\d))", tex
    ):
        base, k = m.group(1), int(m.group(2) or m.group(3))
        for k2 in sorted({k + 1, k - 1} - {0, k}):
            braced = m.group(2) is not None
            new_piece = (f"{base}^{{{k2}}}" if braced else f"{base}^{k2}") if k2 != 1 else base
            c = Candidate(
                "exponent",
                f"exponent of {base}: {k} -> {k2}",
                _replace(tex, m.start(), m.end(), new_piece),
                m.group(0),
                new_piece,
                m.start(),
            )
            if fresh(c):
                yield c
    sym = re.compile(r"(?<![A-Za-z\\])(n_\{?[xyz]\}?|[xyzwlm]|\\alpha|\\beta)(?![A-Za-z{])(\^\{?\d\}?)?")
    for m in sym.finditer(tex):
        if tex[max(0, m.start() - 1)] in "_^":
            continue
        name = re.sub(r"[{}]", "", m.group(1))
        fam = next((f for f in _FAMILIES if name in f), None)
        if fam is None:
            continue
        for other in fam:
            if other == name:
                continue
            spelled = (
                other if "_" not in m.group(1) or "{" not in m.group(1) else f"{other[0]}_{{{other[2]}}}"
            )
            new_piece = spelled + (m.group(2) or "")
            c = Candidate(
                "symbol",
                f"{m.group(0)} -> {new_piece}",
                _replace(tex, m.start(), m.end(), new_piece),
                m.group(0),
                new_piece,
                m.start(),
            )
            if fresh(c):
                yield c


# -- showing an edit --------------------------------------------------------------------------------

_SIGNS = ("+", "-", "\\pm", "\\mp")


def _match_left(t: list[str], k: int) -> int:
    """Index of the opening token matching the closing one at ``k`` (``k`` itself if none)."""
    close = t[k]
    opener = CLOSE.get(close)
    depth = 0
    for q in range(k, -1, -1):
        if t[q] == close:
            depth += 1
        elif t[q] == opener:
            depth -= 1
            if depth == 0:
                return q
    return k


class _Region:
    """A differing region ``a[i1:i2]`` / ``b[j1:j2]``; it grows only over tokens equal in both."""

    def __init__(
        self,
        a: list[str],
        b: list[str],
        i1: int,
        i2: int,
        j1: int,
        j2: int,
        lo: tuple[int, int],
        hi: tuple[int, int],
    ) -> None:
        self.a, self.b = a, b
        self.i1, self.i2, self.j1, self.j2 = i1, i2, j1, j2
        self.lo, self.hi = lo, hi  # how far it may grow (the neighbouring regions)

    def left(self) -> bool:
        if self.i1 <= self.lo[0] or self.j1 <= self.lo[1]:
            return False
        self.i1, self.j1 = self.i1 - 1, self.j1 - 1
        return True

    def right(self) -> bool:
        if self.i2 >= self.hi[0] or self.j2 >= self.hi[1]:
            return False
        self.i2, self.j2 = self.i2 + 1, self.j2 + 1
        return True

    def core(self, side: str) -> list[str]:
        t = self.a[self.i1 : self.i2] if side == "a" else self.b[self.j1 : self.j2]
        return [x for x in t if not x.isspace()]

    def before(self) -> str:
        return next((self.a[k] for k in range(self.i1 - 1, -1, -1) if not self.a[k].isspace()), "")

    def after(self) -> str:
        return next((self.a[k] for k in range(self.i2, len(self.a)) if not self.a[k].isspace()), "")

    def grow(self) -> bool:
        """Grow until both sides are balanced sub-formulas a reader can see on their own; False when it
        would have to cross a neighbouring region."""
        for _ in range(1000):
            ca, oa = _unbalanced(self.a[self.i1 : self.i2])
            cb, ob = _unbalanced(self.b[self.j1 : self.j2])
            A, B = self.core("a"), self.core("b")
            prev, nxt = self.before(), self.after()
            if ca or cb:
                step = self.left()
            elif oa or ob:
                step = self.right()
            elif not A and not B:
                return True
            elif not A or not B:  # an insertion or a deletion
                only = A or B
                if all(x in _SIGNS for x in only):
                    step = self.right()
                elif only[0] in ("^", "_", *CLOSE) or self.after() in CLOSE or self.after() in _SEPARATORS:
                    step = self.left() or self.right()  # an exponent: show it on its base (n_y -> n_y^2)
                else:  # an inserted factor: show the atom it multiplies (w -> \lambda w)
                    step = self.right() or self.left()
            elif all(x in _SIGNS for x in A) and all(x in _SIGNS for x in B):
                step = self.right()  # a sign alone: show the term it applies to
            elif self._sign_only(A, B) and not self._term_ends():
                step = self.right()  # a sign changed: show the whole term it applies to
            elif prev in ("^", "_") or prev in _TAKES_ARGS or (prev == "}" and A[0] == "{"):
                step = self.left()
            elif A[0] in ("^", "_") or B[0] in ("^", "_"):
                step = self.left()
                if step and self.a[self.i1] in CLOSE:  # the base is a group: take all of it
                    k = _match_left(self.a, self.i1)
                    while self.i1 > k and self.left():
                        pass
            elif nxt in ("^", "_") or A[-1] in ("^", "_") or B[-1] in ("^", "_") or A[-1] in _TAKES_ARGS:
                step = self.right()
            elif re.fullmatch(r"[A-Za-z0-9]", nxt or "-") and re.fullmatch(r"[A-Za-z0-9_]", A[-1][-1]):
                step = self.right()  # inside a name: finish it
            elif A[0] in _SEPARATORS or A[0] in CLOSE or B[0] in _SEPARATORS or B[0] in CLOSE:
                step = self.left()
            elif self._in_script():
                step = self.left() or self.right()
            else:
                return True
            if not step:
                return False
        return False

    @staticmethod
    def _sign_only(A: list[str], B: list[str]) -> bool:
        if A[:1] and A[0] in _SIGNS and A[1:] == B:
            return True
        if B[:1] and B[0] in _SIGNS and B[1:] == A:
            return True
        return bool(A and B and A[0] in _SIGNS and B[0] in _SIGNS and A[1:] == B[1:])

    def _term_ends(self) -> bool:
        """The region ends where its term does (a sign or a separator follows at its own depth)."""
        depth = 0
        for t in self.a[self.i1 : self.i2]:
            if t in OPEN:
                depth += 1
            elif t in CLOSE:
                depth -= 1
        nxt = self.after()
        if depth > 0:
            return False
        return nxt == "" or nxt in _SIGNS or nxt in _SEPARATORS or nxt in CLOSE or nxt == "\\right"

    def _in_script(self) -> bool:
        """The region lies inside a sub- or superscript group (``^{i+1}``): show the whole power."""
        depth = 0
        for k in range(self.i1 - 1, -1, -1):
            t = self.a[k]
            if t == "}":
                depth += 1
            elif t == "{":
                if depth == 0:
                    return k > 0 and self.a[k - 1] in ("^", "_")
                depth -= 1
        return False

    def texts(self) -> tuple[str, str]:
        return "".join(self.a[self.i1 : self.i2]).strip(), "".join(self.b[self.j1 : self.j2]).strip()


def _unbalanced(toks: list[str]) -> tuple[int, int]:
    """(unmatched closing, unmatched opening) braces of a token list."""
    opened = closed = 0
    for t in toks:
        if t == "{":
            opened += 1
        elif t == "}":
            if opened:
                opened -= 1
            else:
                closed += 1
    return closed, opened


def pieces(old: str, new: str) -> list[tuple[str, str]]:
    """The differing sub-formulas of two versions of a formula, each balanced, in reading order (a change
    made in several places gives one pair per place)."""
    a, b = tokens(old), tokens(new)
    if a == b:
        return []
    ops = [op for op in SequenceMatcher(a=a, b=b, autojunk=False).get_opcodes() if op[0] != "equal"]
    regions = []
    for k, (_tag, i1, i2, j1, j2) in enumerate(ops):
        lo = (ops[k - 1][2], ops[k - 1][4]) if k else (0, 0)
        hi = (ops[k + 1][1], ops[k + 1][3]) if k + 1 < len(ops) else (len(a), len(b))
        regions.append(_Region(a, b, i1, i2, j1, j2, lo, hi))
    if all(r.grow() for r in regions):
        out = [r.texts() for r in regions]
        # the grown regions must not overlap (then they rebuild the new version from the old one)
        apart = all(x.i2 <= y.i1 and x.j2 <= y.j1 for x, y in zip(regions, regions[1:], strict=False))
        if apart and all(o for o, _ in out):
            return out
    # one region from the common prefix to the common suffix
    p = 0
    while p < min(len(a), len(b)) and a[p] == b[p]:
        p += 1
    s = 0
    while s < min(len(a), len(b)) - p and a[-1 - s] == b[-1 - s]:
        s += 1
    r = _Region(a, b, p, len(a) - s, p, len(b) - s, (0, 0), (len(a), len(b)))
    r.grow()
    return [r.texts()]


def _squash(t: str) -> str:
    return re.sub(r"\s+", "", t)


# -- carrying an edit to the printed item --------------------------------------------------------------


def _loose(piece: str) -> re.Pattern[str]:
    """A pattern matching ``piece`` with any whitespace between its characters."""
    chars = [re.escape(ch) for ch in piece if not ch.isspace()]
    return re.compile(r"\s*".join(chars))


def transfer(
    printed: str, checked: str, cand: Candidate, renamed: dict[str, str] | None = None
) -> str | None:
    """``printed`` with the edit ``cand`` (found on ``checked``) applied, or None if it cannot be placed.

    ``renamed`` maps a spelling used in ``checked`` to the printed one (``k_{c}`` -> ``c``). The changed
    sub-formula is looked up in the printed text whitespace-insensitively: the occurrence with the same
    rank as in ``checked`` (every occurrence when the edit changed all of them)."""

    def spell(t: str) -> str:
        for a, b in (renamed or {}).items():
            t = t.replace(a, b)
        return t

    old, new = spell(cand.old_piece), spell(cand.new_piece)
    pat = _loose(old)
    hits = list(pat.finditer(printed))
    in_checked = _occurrences(checked, cand.old_piece)
    if not hits or len(hits) != len(in_checked):
        return None
    if cand.start < 0:
        out, last = [], 0
        for h in hits:
            out += [printed[last : h.start()], _splice(h.group(0), old, new)]
            last = h.end()
        return "".join(out) + printed[last:]
    rank = in_checked.index(cand.start) if cand.start in in_checked else -1
    if rank < 0:
        return None
    h = hits[rank]
    return printed[: h.start()] + _splice(h.group(0), old, new) + printed[h.end() :]


def _splice(hit: str, old: str, new: str) -> str:
    """``hit`` (``old`` as printed, with the printed spacing) changed as ``old`` -> ``new`` changes."""
    p = 0
    while p < min(len(old), len(new)) and old[p] == new[p]:
        p += 1
    s = 0
    while s < min(len(old), len(new)) - p and old[-1 - s] == new[-1 - s]:
        s += 1

    def at(n_chars: int) -> int:  # position in hit after n non-space characters
        if n_chars == 0:
            return 0
        seen = 0
        for k, ch in enumerate(hit):
            if not ch.isspace():
                seen += 1
                if seen == n_chars:
                    return k + 1
        return len(hit)

    x = at(len(_squash(old[:p])))
    y = at(len(_squash(old[: len(old) - s])))
    return hit[:x] + new[p : len(new) - s] + hit[y:]
