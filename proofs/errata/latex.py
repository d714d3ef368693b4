"""Reading formulas as printed: sympy's LaTeX parser (lark backend) plus a documented normalisation.

The lark grammar of sympy 1.14 rejects or mis-reads a few spellings the paper uses; :func:`normalise`
rewrites exactly these, and nothing else:

1. juxtaposition of factors (``l^2 n_y^2``, ``(-1)^i \\sqrt{..}``, ``\\epsilon\\sqrt{..}``, ``2f``,
   ``x(...)``): an explicit ``\\cdot`` is inserted (names in subscripts are left alone);
2. primes (``l'``, ``{\\epsilon'}``): renamed to a subscript ``l_{prime}`` the grammar accepts;
3. ``\\left`` / ``\\right``, thin spaces, ``\\hat`` and ``\\mathbf`` are dropped;
4. the pair label ``\\pm`` is read as the paper's ``(-1)^i`` (``a \\pm b`` as ``a + (-1)^i b``);
5. ``\\sin\\theta_k``, ``\\cos\\theta_k`` (Lemma 4) become two symbols with cos^2 + sin^2 = 1;
6. a bracketed list ``[a, b, c]`` (plane coordinates) is read as a tuple like ``(a, b, c)``;
7. a decimal literal is the exact rational it spells: ``0.1`` becomes ``{\\frac{1}{10}}`` (the lark
   transformer would make it a binary Float, and 0.1 + 0.2 != 0.3 in binary).

Bad input never becomes a formula: :func:`parse` raises :class:`LatexError` (a ``ValueError``) with a
one-line reason for an equation or inequality, a function such as ``\\sin`` (the paper's formulas
are algebraic), a factorial, an integral, sum, limit or derivative, ``\\infty``, the imaginary unit, a
division by zero, and for input too large to handle: more than ``MAX_LENGTH`` characters, a number
with more than ``MAX_DIGITS`` digits, an exponent above ``MAX_EXPONENT`` in absolute value. The
formula is read unevaluated (``sympy.evaluate(False)``), vetted, and only then evaluated bottom-up,
so ``10^{10^{10}}`` is refused before anything huge is built.

When the grammar is ambiguous between a function application ``a(b)`` and a product ``a*(b)``, the
parser returns every reading; :func:`parse` keeps the readings without undefined functions and
requires them to agree.

>>> parse(r"\\frac{2\\epsilon}{1+\\epsilon^2}")
2*epsilon/(epsilon**2 + 1)
>>> parse(r"\\frac{0.1+0.2}{0.3}")
1
>>> parse(r"\\frac{1}{0}")
Traceback (most recent call last):
...
proofs.errata.latex.LatexError: division by zero in the formula
"""

from __future__ import annotations

import functools
import hashlib
import re
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import sympy as sp
from sympy.core.function import AppliedUndef

from ..kernel import symbols as S

INDEX = sp.Symbol("i", integer=True)  # the pair index of (-1)^i


class LatexError(ValueError):
    """A formula that cannot be read, with the reason; ``column`` (1-based, in the text as given) where it
    went wrong, when known."""

    def __init__(self, message: str, column: int | None = None):
        super().__init__(message)
        self.column = column


class UnknownSymbol(LatexError):
    """A name the paper does not use; ``name`` is the name as read, ``hint`` what it may have meant."""

    def __init__(self, message: str, name: str, hint: str = ""):
        super().__init__(message)
        self.name = name
        self.hint = hint


MAX_LENGTH = 10_000  # characters of TeX
MAX_DIGITS = 1000  # digits of any number, typed or computed while evaluating the formula
MAX_EXPONENT = 1000  # absolute value of a rational exponent (after combining powers)


#: the grammar reads only letters in a subscript name: d_{x1} is read as d_{xone}
_ORDINAL = {1: "one", 2: "two", 3: "three"}

_NAME = {
    "epsilon": S.eps,
    "varepsilon": S.eps,
    "lambda": S.lam,
    "mu": S.mu,
    "theta": S.theta,
    "x": S.x,
    "y": S.y,
    "z": S.z,
    "w": S.w,
    "p": S.p,
    "f": S.f,
    "l": S.l,
    "m": S.m,
    "l_{prime}": S.ld,
    "epsilon_{prime}": S.epsd,
    "m_{prime}": S.md,
    "n_{x}": S.nx,
    "n_{y}": S.ny,
    "n_{z}": S.nz,
    "m_{x}": S.mx,
    "m_{y}": S.my,
    "m_{z}": S.mz,
    "c_{x}": S.cx,
    "c_{y}": S.cy,
    "i": INDEX,
    "c_{theta}": S.cth,
    "k_{c}": S.kc,
    "k_{f}": S.kf,
    "k_{h}": S.kh,
    "k_{i}": S.ki,
    "a": S.a_axis,
    "b": S.b_axis,
    "alpha": S.alpha,
    "beta": S.beta,
    "s_{theta}": S.sth,
    "tau": S.tau,
    **{f"d_{{x{_ORDINAL[k + 1]}}}": d for k, d in enumerate(S.dxs)},
    **{f"d_{{y{_ORDINAL[k + 1]}}}": d for k, d in enumerate(S.dys)},
    **{f"r_{{{k + 1}}}": r for k, r in enumerate(S.rs)},
}


@dataclass(frozen=True)
class Text:
    """Text being normalised, with the index in the user's input of each of its characters (so that an
    error is reported at the user's own column, not at that of the rewritten text)."""

    text: str
    src: tuple[int, ...]
    #: the user's input
    original: str

    @staticmethod
    def of(s: str) -> Text:
        return Text(s, tuple(range(len(s))), s)

    @property
    def end(self) -> int:
        return len(self.original)

    def __getitem__(self, k: slice) -> Text:
        return Text(self.text[k], self.src[k], self.original)

    def shown(self, pos: int) -> str:
        """The user's token at ``pos`` of this text (a command, or one character), quoted."""
        i = self._origin(pos)
        if i >= self.end:
            return "the end of the formula"
        m = re.match(r"\\[A-Za-z]+|\\.|.", self.original[i:], re.S)
        return repr(m.group(0)) if m else repr(self.original[i])

    def strip(self) -> Text:
        lead = len(self.text) - len(self.text.lstrip())
        return self[lead : lead + len(self.text.strip())]

    def column(self, pos: int) -> int:
        """1-based column in the user's input of the character at ``pos`` (past the end: the end)."""
        if 0 <= pos < len(self.src):
            return self.src[pos] + 1
        return (self.src[-1] + 2) if self.src else self.end + 1

    def _origin(self, pos: int) -> int:
        return self.src[pos] if pos < len(self.src) else self.end

    def sub(self, pattern: str | re.Pattern[str], repl: Any) -> Text:
        """``re.sub`` that keeps the origin of every character (a replacement's characters come from the
        characters it replaces, in order, the last one repeated)."""
        out: list[str] = []
        src: list[int] = []
        last = 0
        for mm in re.finditer(pattern, self.text):
            out.append(self.text[last : mm.start()])
            src.extend(self.src[last : mm.start()])
            r = repl(mm) if callable(repl) else mm.expand(repl)
            span = self.src[mm.start() : mm.end()] or (self._origin(mm.start()),)
            out.append(r)
            src.extend(span[min(i, len(span) - 1)] for i in range(len(r)))
            last = mm.end()
        out.append(self.text[last:])
        src.extend(self.src[last:])
        return Text("".join(out), tuple(src), self.original)


def normalise(tex: str) -> str:
    """The documented rewrites that let the lark grammar read the paper's spelling."""
    return normalise_text(Text.of(tex)).text


def normalise_text(t: Text) -> Text:
    """:func:`normalise`, keeping track of where each character came from."""
    t = _exact_decimals_text(t.strip())
    t = t.sub(r"\\left\s*|\\right\s*", "")
    t = t.sub(r"\\[,;!]|\\quad|~", " ")
    t = t.sub(r"\\hat\{([^{}]*)\}|\\widehat\{([^{}]*)\}", lambda mm: mm.group(1) or mm.group(2))
    t = t.sub(r"\\mathbf\{([^{}]*)\}", r"\1")
    # the pair label: +- is the paper's (-1)^i
    t = t.sub(r"\\pm\s*", _plus_minus)
    t = t.sub(r"\\mp\s*", r"-(-1)^{i} \\cdot ")
    # cos/sin of Lemma 4's angle theta_k become two symbols tied by cos^2 + sin^2 = 1
    t = t.sub(r"\\(sin|cos)\s*\\theta_\{?k\}?", lambda mm: " " + mm.group(1)[0] + r"_{\theta} ")
    # primes: {\epsilon'} -> {\epsilon_{prime}} (the braces stay: they may be an argument of \frac);
    # l' -> l_{prime}
    t = t.sub(r"\{(\\?[A-Za-z]+)'\}", r"{\1_{prime}}")
    t = t.sub(r"(\\?[A-Za-z]+)'", r"\1_{prime}")
    # the circles of Eq. (4): d_{x1}, d_{x,1} and the paper's d_x^1 (not a power: there is no d_x) are
    # d_{xone}
    t = t.sub(r"d_\{([xy]),?\s*([1-3])\}|d_\{?([xy])\}?\^\{?([1-3])\}?(?![0-9])", _circle_name)
    return _insert_products_text(t)


def _plus_minus(mm: re.Match[str]) -> str:
    """``\\pm`` as ``(-1)^i``: after an operand it is the binary ``+ (-1)^i``, else the sign ``(-1)^i``."""
    before = mm.string[: mm.start()].rstrip()
    binary = bool(before) and (
        before[-1].isalnum() or before[-1] in ")}]" or (before[-1] == "|" and before.count("|") % 2 == 0)
    )
    return r"+(-1)^{i} \cdot " if binary else r"(-1)^{i} \cdot "


def _circle_name(mm: re.Match[str]) -> str:
    axis, k = (mm.group(1), mm.group(2)) if mm.group(1) else (mm.group(3), mm.group(4))
    return "d_{" + axis + _ORDINAL[int(k)] + "}"


_DECIMAL = re.compile(r"(?<![0-9.])([0-9]+)\.([0-9]*)(?![0-9.])")


def exact_decimals(t: str) -> str:
    """Each decimal literal as the exact fraction it spells, in braces (an atom, also after ``^``).

    >>> exact_decimals("2.5x + 0.001 + x^1.5 + 3.")
    '{\\\\frac{25}{10}}x + {\\\\frac{1}{1000}} + x^{\\\\frac{15}{10}} + 3'
    """

    return _exact_decimals_text(Text.of(t)).text


def _exact_decimals_text(t: Text) -> Text:
    def frac(m: re.Match[str]) -> str:
        whole, decimals = m.group(1), m.group(2)
        if not decimals:  # "3." is the integer 3
            return whole
        numerator = (whole + decimals).lstrip("0") or "0"
        return "{\\frac{" + numerator + "}{1" + "0" * len(decimals) + "}}"

    return t.sub(_DECIMAL, frac)


ENV_COMMANDS = ("\\begin", "\\end", "\\operatorname", "\\text")
_FUNCS = {"sqrt", "frac", "sin", "cos", "tan", "log", "ln", "exp", "begin", "end", "operatorname", "text"}
_OPS = {
    "cdot",
    "times",
    "right",
    "left",
    "over",
    "le",
    "ge",
    "leq",
    "geq",
    "pm",
    "mp",
    "lor",
    "land",
    "in",
    "to",
    "quad",
    "qquad",
}


def _tokens(t: str) -> list[str]:
    out, i = [], 0
    while i < len(t):
        ch = t[i]
        if ch == "\\":
            j = i + 1
            while j < len(t) and t[j].isalpha():
                j += 1
            if j == i + 1:  # an escaped symbol such as \\ or \{
                j += 1
            out.append(t[i:j])
            i = j
        elif ch.isdigit():
            j = i
            while j < len(t) and (t[j].isdigit() or t[j] == "."):
                j += 1
            out.append(t[i:j])
            i = j
        else:
            out.append(ch)
            i += 1
    return out


def insert_products(t: str) -> str:
    """Make every juxtaposition of two factors an explicit ``\\cdot`` (the lark grammar reads only some).

    Names in subscripts (``n_{xy}``) and environment names (``\\begin{pmatrix}``) are left alone.
    """
    return "".join(piece for piece, _ in _product_pieces(t))


def _insert_products_text(t: Text) -> Text:
    text: list[str] = []
    src: list[int] = []
    for piece, pos in _product_pieces(t.text):
        text.append(piece)
        if piece == _CDOT:  # an inserted product: it stands where the next factor starts
            src.extend([t._origin(pos)] * len(piece))
        else:
            src.extend(t.src[pos : pos + len(piece)])
    return Text("".join(text), tuple(src), t.original)


_CDOT = r" \cdot "


def _product_pieces(t: str) -> list[tuple[str, int]]:
    """The tokens of ``t`` with their positions, and the inserted products (at the next token's position)."""
    out: list[tuple[str, int]] = []
    prev: str | None = None  # last significant token
    depth_name = 0  # inside _{...} or \\begin{...}: a name, not a product
    stack: list[str | bool] = []
    expect_name_group: str | bool = False
    bars = 0
    pos = 0
    for tok in _tokens(t):
        at, pos = pos, pos + len(tok)
        if tok == "{":
            stack.append(expect_name_group)
            depth_name += bool(expect_name_group)
            expect_name_group = False
            out.append((tok, at))
            prev = tok
            continue
        if tok == "}":
            was_name = stack.pop() if stack else False
            depth_name -= bool(was_name)
            out.append((tok, at))
            # a subscript completes a symbol (n_{z} may be a factor); an environment name is not a factor
            prev = "{" if was_name == "env" else tok
            continue
        if tok.isspace():
            out.append((tok, at))
            continue
        if tok == "|":
            bars += 1
            role = "(" if bars % 2 else ")"  # |..| opens and closes like parentheses
        else:
            role = tok
        if depth_name == 0 and prev is not None and _ends_atom(prev) and _starts_atom(role):
            out.append((_CDOT, at))
        expect_name_group = "sub" if tok == "_" else "env" if tok in ENV_COMMANDS else False
        out.append((tok, at))
        prev = role
    return out


def _ends_atom(tok: str) -> bool:
    if tok in (")", "}", "]") or tok[0].isalnum():
        return True
    return tok.startswith("\\") and tok[1:].isalpha() and tok[1:] not in _FUNCS | _OPS


def _starts_atom(tok: str) -> bool:
    if tok == "(" or tok[0].isalnum():
        return True
    return tok.startswith("\\") and tok[1:].isalpha() and tok[1:] not in _OPS | {"end", "right"}


def _resolve(tree: Any) -> Any:
    """Pick the reading of an ambiguous parse that has no undefined functions; each reading is vetted
    and evaluated by :func:`_build`."""
    from lark import Tree

    if not isinstance(tree, Tree):
        return _build(tree)
    readings = []
    for child in tree.children:
        if isinstance(child, Tree):
            e = _resolve(child)
        elif isinstance(child, sp.Basic) and not child.atoms(AppliedUndef):
            e = _build(child)
        else:
            continue
        if isinstance(e, sp.Basic) and not e.atoms(AppliedUndef):
            readings.append(e)
    if not readings:
        raise LatexError("ambiguous formula: every reading applies an undefined function")
    first = readings[0]
    for other in readings[1:]:
        if sp.simplify(sp.expand(other - first)) != 0:
            raise LatexError(f"ambiguous formula: readings {first} and {other} differ")
    return first


_NOT_ALGEBRAIC = (
    "integrals, sums, products, limits and derivatives are not supported: the paper's formulas are algebraic"
)
_FLOAT = "a floating-point number in the formula: write it as a decimal such as 0.25 or a fraction"
_FORBIDDEN: tuple[tuple[type, str], ...] = (
    (sp.Float, _FLOAT),
    (sp.core.relational.Relational, "an equation or inequality: give only the right-hand side"),
    (sp.logic.boolalg.BooleanFunction, "a logical formula: give only an expression"),
    (sp.logic.boolalg.BooleanAtom, "a logical formula: give only an expression"),
    (sp.Integral, _NOT_ALGEBRAIC),
    (sp.Sum, _NOT_ALGEBRAIC),
    (sp.Product, _NOT_ALGEBRAIC),
    (sp.Limit, _NOT_ALGEBRAIC),
    (sp.Derivative, _NOT_ALGEBRAIC),
    (sp.factorial, "factorials are not supported: the paper's formulas are algebraic"),
    (sp.factorial2, "factorials are not supported: the paper's formulas are algebraic"),
    (sp.binomial, "binomial coefficients are not supported: the paper's formulas are algebraic"),
)
_INFINITE = (sp.core.numbers.Infinity, sp.core.numbers.NegativeInfinity, sp.core.numbers.ComplexInfinity)
_ALLOWED = (sp.Symbol, sp.Rational, sp.Add, sp.Mul, sp.Pow, sp.Abs, sp.Tuple, sp.MatrixExpr)


_LIMIT_BITS = (10**MAX_DIGITS).bit_length()


def _digits_exceed(n: sp.Rational) -> bool:
    limit = 10**MAX_DIGITS  # a number below it has at most MAX_DIGITS digits
    return abs(int(n.p)) >= limit or int(n.q) >= limit


def _vet(e: Any) -> None:
    """Refuse a node of the unevaluated tree that is no part of an algebraic formula."""
    for cls, why in _FORBIDDEN:
        if isinstance(e, cls):
            raise LatexError(why)
    if e is sp.I:
        raise LatexError("the imaginary unit is not supported: the paper's quantities are real")
    if isinstance(e, _INFINITE) or e is sp.nan:
        raise LatexError("infinity and undefined values are not supported in a formula")
    if isinstance(e, AppliedUndef):
        raise LatexError(f"formula applies undefined functions: {e.func}")
    if isinstance(e, sp.Rational) and _digits_exceed(e):
        raise LatexError(f"a number with more than {MAX_DIGITS} digits (the limit)")
    if isinstance(e, _ALLOWED):
        return
    if isinstance(e, sp.Function) or isinstance(e, sp.FunctionClass):
        name = getattr(e.func, "__name__", type(e).__name__)
        raise LatexError(f"functions such as {name} are not supported: the paper's formulas are algebraic")
    raise LatexError(f"{type(e).__name__} is not supported in a formula")


def _check_size(x: Any) -> None:
    if isinstance(x, sp.Pow) and isinstance(x.exp, sp.Rational) and abs(x.exp) > MAX_EXPONENT:
        raise LatexError(f"exponent {x.exp} exceeds the limit of {MAX_EXPONENT} in absolute value")
    if isinstance(x, sp.Rational) and _digits_exceed(x):
        raise LatexError(f"a number with more than {MAX_DIGITS} digits (the limit)")


def _build_pow(base: Any, exp: Any) -> Any:
    if isinstance(exp, sp.Rational):
        if abs(exp) > MAX_EXPONENT:
            raise LatexError(f"exponent {exp} exceeds the limit of {MAX_EXPONENT} in absolute value")
        if isinstance(base, sp.Rational) and base != 0:
            bits = max(abs(int(base.p)).bit_length(), int(base.q).bit_length())
            # base^exp has fewer than |exp| bits binary digits but more than half as many: far above
            # the limit it is refused unbuilt; near it, it is built (cheap) and its digits counted
            if -(-abs(int(exp.p)) // int(exp.q)) * bits > 4 * _LIMIT_BITS:
                raise LatexError(f"a number with more than {MAX_DIGITS} digits (the limit)")
    return sp.Pow(base, exp)


@dataclass(frozen=True)
class Written:
    """A parsed formula, and what its text contains that sympy's evaluation may have cancelled.

    ``value``: the formula, evaluated (what :func:`parse` returns). ``denominators``: every denominator as
    written; the formula is undefined where one vanishes (``\\frac{a}{a}`` evaluates to 1). ``radicands``:
    the radicand of every square root as written; the formula takes an imaginary root where one is negative
    (``\\sqrt{1-\\epsilon^2}^2`` evaluates to ``1 - epsilon**2``, also where the root is imaginary).
    """

    value: Any
    denominators: list[Any]
    radicands: list[Any]


#: while :func:`parse_written` runs: every denominator and every even root's radicand as written
_DENOMINATORS: list[Any] | None = None
_RADICANDS: list[Any] | None = None


def parse_written(tex: str) -> Written:
    """:func:`parse`, and the denominators and square roots' radicands of the formula as written.

    >>> w = parse_written(r"\\frac{\\epsilon - 1}{\\epsilon - 1} + \\sqrt{1 - \\epsilon}^2")
    >>> w.value, w.denominators, w.radicands
    (2 - epsilon, [epsilon - 1], [1 - epsilon])
    """
    global _DENOMINATORS, _RADICANDS
    outer, _DENOMINATORS, _RADICANDS = (_DENOMINATORS, _RADICANDS), [], []
    try:
        e = parse(tex)
        return Written(
            e,
            list(dict.fromkeys(_map_symbols(d) for d in _DENOMINATORS)),
            list(dict.fromkeys(_map_symbols(r) for r in _RADICANDS)),
        )
    finally:
        _DENOMINATORS, _RADICANDS = outer


def _build(e: Any) -> Any:
    """Vet the unevaluated tree ``e`` and evaluate it bottom-up: the result is what sympy builds from
    the same formula with evaluation on, but nothing forbidden or huge is ever evaluated."""
    try:
        return _build_node(e)
    except RecursionError:
        raise LatexError("the formula is nested too deeply") from None


def _build_node(e: Any) -> Any:
    if isinstance(e, sp.MatrixBase):
        return type(e)(e.rows, e.cols, [_build_node(x) for x in e])
    if isinstance(e, tuple):
        return tuple(_build_node(x) for x in e)
    if not isinstance(e, sp.Basic):
        raise LatexError(f"{type(e).__name__} is not supported in a formula")
    _vet(e)
    if isinstance(e, sp.Symbol):
        _known(str(e))  # before evaluation: d/(d x) must not cancel into a number
    if not e.args:
        return e
    args = [_build_node(a) for a in e.args]
    if isinstance(e, sp.Pow):
        if _DENOMINATORS is not None and isinstance(args[1], sp.Rational) and args[1] < 0:
            _DENOMINATORS.append(args[0])  # before evaluation can cancel it: x/x is 1, undefined at x = 0
        if _RADICANDS is not None and isinstance(args[1], sp.Rational) and args[1].q % 2 == 0:
            _RADICANDS.append(args[0])  # likewise: sqrt(x)^2 is x, also where x < 0 and the root is imaginary
        out = _build_pow(*args)
    else:
        out = e.func(*args)
    if isinstance(out, _INFINITE) or out is sp.nan:
        raise LatexError("division by zero in the formula")
    if isinstance(out, sp.Basic):
        for x in (out, *out.args):  # evaluation combines: x^600 x^600 is x^1200, 2^{999/2} is 2^499 sqrt(2)
            _check_size(x)
    return out


def _split_top(t: str) -> list[tuple[int, int]]:
    """The spans of ``t`` between its top-level commas."""
    spans, depth, start = [], 0, 0
    for k, ch in enumerate(t):
        if ch in "({[":
            depth += 1
        elif ch in ")}]":
            depth -= 1
        if ch == "," and depth == 0:
            spans.append((start, k))
            start = k + 1
    spans.append((start, len(t)))
    return spans


def _map_symbols(e: sp.Basic) -> sp.Basic:
    rep = {}
    for s in e.free_symbols:
        rep[s] = _known(str(s))
    return e.xreplace(rep)


def _known(name: str) -> sp.Symbol:
    if name in _NAME:
        return _NAME[name]
    if name == "I":
        raise LatexError("the imaginary unit is not supported: the paper's quantities are real")
    known = ", ".join(sorted({S.LATEX[v] for v in _NAME.values() if v in S.LATEX}))
    hint = " (derivatives are not supported: the paper's formulas are algebraic)" if name == "d" else ""
    shown = name.replace("_{prime}", "'")
    raise UnknownSymbol(f"unknown symbol {shown!r}{hint} (known: {known})", shown, hint)


_LONG_NUMBER = re.compile(r"[0-9]{" + str(MAX_DIGITS + 1) + ",}")
_EXPONENT = re.compile(r"\^\s*\{?\s*[-+]?\s*([0-9]+)")


def _vet_text(t: str) -> None:
    """Limits checked on the text, before the grammar builds anything."""
    if _LONG_NUMBER.search(t):
        raise LatexError(f"a number with more than {MAX_DIGITS} digits (the limit)")
    for m in _EXPONENT.finditer(t):  # e.g. a matrix power would be computed while parsing
        if int(m.group(1)) > MAX_EXPONENT:
            raise LatexError(f"exponent {m.group(1)} exceeds the limit of {MAX_EXPONENT} in absolute value")


def parse(tex: str) -> Any:
    """Parse printed LaTeX into a sympy expression, a Matrix, or a tuple of expressions ``(a, b, c)``.

    Raises :class:`LatexError` for anything that is not one of the paper's algebraic formulas; a formula
    that does not parse is reported at the column of the input where it goes wrong, with what was expected
    there.

    >>> parse(r"\\frac{1}{\\epsilon'}")
    1/epsilon'
    >>> parse(r"1 + \\frac{2}{")
    Traceback (most recent call last):
    ...
    proofs.errata.latex.LatexError: LaTeX does not parse: '{' at column 13 is never closed
    """
    if not isinstance(tex, str):
        raise LatexError(f"expected LaTeX text, got {type(tex).__name__}")
    if len(tex) > MAX_LENGTH:
        raise LatexError(f"the formula is longer than {MAX_LENGTH} characters (the limit)")
    check_brackets(tex)
    t = normalise_text(Text.of(tex))
    _vet_text(t.text)
    return _parse_text(t)


def _import_sympy_latex() -> Any:
    """sympy's ``parse_latex``, with its lark grammar tables from the cache when ``check`` turned it on,
    and an Earley predictor that predicts each non-terminal once per set (:mod:`proofs.errata.earley`).

    Importing ``sympy.parsing.latex`` compiles the grammar into Earley tables (about 0.2 s, a fifth of a
    ``check``). The tables depend only on the grammar files, lark's options and lark's version, which name
    the pickle; the directory adds sympy's version. Only the ``Lark(...)`` call that sympy's module makes
    while it is imported is served this way, and a cold or damaged cache builds it as sympy would.
    """
    if "sympy.parsing.latex" not in sys.modules:
        from ..kernel import cache

        if cache.ENABLED:
            import lark

            build = lark.Lark

            def tables(grammar: str, **options: Any) -> Any:
                h = hashlib.sha256(f"{lark.__version__}\n{sorted(options.items())!r}\n{grammar}".encode())
                src = options.get("source_path")
                for f in sorted(Path(src).glob("*.lark")) if src else ():
                    h.update(f.name.encode() + f.read_bytes())
                key = f"lark-latex-{h.hexdigest()[:24]}"
                return cache.load_object(key, lambda: build(grammar, **options))

            lark.Lark = tables  # type: ignore[misc, assignment]
            try:
                import sympy.parsing.latex  # noqa: F401
            finally:
                lark.Lark = build  # type: ignore[misc]
    from sympy.parsing.latex import parse_latex
    from sympy.parsing.latex.lark import latex_parser

    from .earley import speed_up

    speed_up(latex_parser._lark_latex_parser.parser)  # the same parses, without repeated predictions
    return parse_latex


@functools.lru_cache(maxsize=1024)
def _read(text: str) -> Any:
    """sympy's reading of ``text``, unevaluated: a sympy tree, or a lark tree of the ambiguous readings.

    Kept per process: the Earley parse costs about 10 ms per character, and the verification reads the
    same piece many times (266 parses of 149 texts: the catalog's entries, their reconstructions and
    pieces). Neither tree is modified after it is read (sympy's are immutable; :func:`_resolve` only
    reads the lark tree). A text that does not parse raises each time.
    """
    parse_latex = _import_sympy_latex()
    with sp.evaluate(False):  # nothing is computed before the tree is vetted
        return parse_latex(text, backend="lark")


def _parse_text(t: Text) -> Any:
    t = t.strip()
    if not t.text:
        raise LatexError("LaTeX does not parse: an empty formula", t.column(0))
    bracketed = (t.text.startswith("(") and t.text.endswith(")")) or (
        t.text.startswith("[") and t.text.endswith("]")
    )
    if bracketed:
        spans = _split_top(t.text[1:-1])
        if len(spans) > 1:
            return tuple(_parse_text(t[1 + a : 1 + b]) for a, b in spans)
    try:
        e = _read(t.text)
    except Exception as exc:  # the lark parser raises several unrelated types
        raise syntax_error(exc, t) from None
    e = _resolve(e)
    if _atoms(e, AppliedUndef):
        raise LatexError(f"formula applies undefined functions: {_atoms(e, AppliedUndef)}")
    e = _map_symbols(e)
    if isinstance(e, sp.MatrixExpr):  # e.g. a printed row vector written as a transposed column
        e = e.as_explicit()
    if _atoms(e, sp.Float):  # a decimal is exact (rule 7); a binary float would decide nothing
        raise LatexError(_FLOAT)
    return e


_CLOSE = {"(": ")", "[": "]", "{": "}"}


def check_brackets(tex: str) -> None:
    """Refuse unbalanced ``( ) [ ] { }`` (escaped ``\\{`` aside), naming the column in ``tex``."""
    stack: list[tuple[str, int]] = []
    i = 0
    while i < len(tex):
        ch = tex[i]
        if ch == "\\":
            i += 1 if i + 1 < len(tex) and tex[i + 1].isalpha() else 2  # \\{, \\}, \\\\ are not brackets
            continue
        if ch in _CLOSE:
            stack.append((ch, i + 1))
        elif ch in _CLOSE.values():
            if not stack:
                raise LatexError(f"LaTeX does not parse: {ch!r} at column {i + 1} closes nothing", i + 1)
            opened, col = stack.pop()
            if _CLOSE[opened] != ch:
                raise LatexError(
                    f"LaTeX does not parse: {ch!r} at column {i + 1} does not close the {opened!r} of column "
                    f"{col} (expected {_CLOSE[opened]!r})",
                    i + 1,
                )
        i += 1
    if stack:
        opened, col = stack[-1]
        raise LatexError(f"LaTeX does not parse: {opened!r} at column {col} is never closed", col)


_OPERATORS = {"ADD", "SUB", "MUL_SYMBOL", "DIV_SYMBOL", "CARET", "CMD_CDOT", "CMD_TIMES"}
_OPERANDS = {
    "SYMBOL",
    "L_PAREN",
    "L_BRACE",
    "CMD_FRAC",
    "FUNC_SQRT",
    "__ANON_1",
    "NUMBER",
    "LATIN_SYMBOL_WITH_LATIN_SUBSCRIPT",
    "GREEK_SYMBOL_WITH_LATIN_SUBSCRIPT",
}


def _expected(names: Any) -> str:
    """What the grammar would have accepted, in words (never an empty list)."""
    names = set(names or ())
    words = []
    if names & _OPERANDS:
        words.append(r"an operand: a number, a symbol, '(' or a command such as \frac")
    if names & _OPERATORS:
        words.append("an operator such as + or ^")
    for name, close in (("R_PAREN", "')'"), ("R_BRACE", "'}'"), ("R_BRACKET", "']'")):
        if name in names:
            words.append(close)
    return " or ".join(words) if words else "a complete formula"


def syntax_error(exc: BaseException, t: Text) -> LatexError:
    """A lark error as a :class:`LatexError` at the user's column, with what was expected there."""
    from lark.exceptions import UnexpectedCharacters, UnexpectedEOF, UnexpectedToken

    end = len(t.text)
    if isinstance(exc, UnexpectedToken) and exc.token.type != "$END":
        pos = getattr(exc.token, "start_pos", None)
        pos = end if pos is None else pos
        col = t.column(pos)
        return LatexError(
            f"LaTeX does not parse: unexpected {t.shown(pos)} at column {col} (expected "
            f"{_expected(exc.expected)})",
            col,
        )
    if isinstance(exc, UnexpectedEOF | UnexpectedToken):
        col = t.column(end)
        return LatexError(
            f"LaTeX does not parse: the formula ends too early, at column {col} (expected "
            f"{_expected(exc.expected)})",
            col,
        )
    if isinstance(exc, UnexpectedCharacters):
        col = t.column(exc.pos_in_stream)
        return LatexError(
            f"LaTeX does not parse: unexpected {t.shown(exc.pos_in_stream)} at column {col} (expected "
            f"{_expected(exc.allowed)})",
            col,
        )
    why = _first_line(exc).replace("Expected one of:", "").strip(" .:")
    return LatexError(f"LaTeX does not parse: {why or type(exc).__name__}")


def _first_line(exc: BaseException) -> str:
    lines = str(exc).strip().splitlines()
    return lines[0] if lines else type(exc).__name__


def _atoms(e: Any, cls: type) -> set[Any]:
    if isinstance(e, tuple):
        return set().union(*(_atoms(x, cls) for x in e)) if e else set()
    return set(e.atoms(cls)) if hasattr(e, "atoms") else set()


def expand_pair(e: Any) -> tuple[Any, Any]:
    """A printed pair with (-1)^i: its members for i = 1 and i = 2 (the paper's R_1, R_2)."""

    def at(v: Any, k: int) -> Any:
        if isinstance(v, tuple):
            return tuple(at(c, k) for c in v)
        return v.xreplace({INDEX: k})

    return at(e, 1), at(e, 2)


def has_index(e: Any) -> bool:
    if isinstance(e, tuple):
        return any(has_index(c) for c in e)
    return INDEX in e.free_symbols
