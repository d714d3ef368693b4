"""Reading formulas as printed: sympy's LaTeX parser (lark backend) plus a documented normalisation.

The lark grammar of sympy 1.14 rejects or mis-reads a few spellings the paper uses; :func:`normalise`
rewrites exactly these, and nothing else:

1. juxtaposition of factors (``l^2 n_y^2``, ``(-1)^i \\sqrt{..}``, ``\\epsilon\\sqrt{..}``, ``2f``,
   ``x(...)``): an explicit ``\\cdot`` is inserted (names in subscripts are left alone);
2. primes (``l'``, ``{\\epsilon'}``): renamed to a subscript ``l_{prime}`` the grammar accepts;
3. ``\\left`` / ``\\right``, thin spaces, ``\\hat`` and ``\\mathbf`` are dropped;
4. the pair label ``\\pm`` is read as the paper's ``(-1)^i``;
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

import re
from typing import Any

import sympy as sp
from sympy.core.function import AppliedUndef

from ..kernel import symbols as S

INDEX = sp.Symbol("i", integer=True)  # the pair index of (-1)^i


class LatexError(ValueError):
    """A formula that cannot be read, with the reason."""


MAX_LENGTH = 10_000  # characters of TeX
MAX_DIGITS = 1000  # digits of any number, typed or computed while evaluating the formula
MAX_EXPONENT = 1000  # absolute value of a rational exponent (after combining powers)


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
}


def normalise(tex: str) -> str:
    """The documented rewrites that let the lark grammar read the paper's spelling."""
    t = exact_decimals(tex.strip())
    t = re.sub(r"\\left\s*|\\right\s*", "", t)
    t = re.sub(r"\\[,;!]|\\quad|~", " ", t)
    t = re.sub(r"\\hat\{([^{}]*)\}|\\widehat\{([^{}]*)\}", lambda mm: mm.group(1) or mm.group(2), t)
    t = re.sub(r"\\mathbf\{([^{}]*)\}", r"\1", t)
    # the pair label: +- is the paper's (-1)^i
    t = re.sub(r"\\pm\s*", r"(-1)^{i} \\cdot ", t)
    t = re.sub(r"\\mp\s*", r"-(-1)^{i} \\cdot ", t)
    # cos/sin of Lemma 4's angle theta_k become two symbols tied by cos^2 + sin^2 = 1
    t = re.sub(r"\\(sin|cos)\s*\\theta_\{?k\}?", lambda mm: " " + mm.group(1)[0] + r"_{\theta} ", t)
    # primes: {\epsilon'} -> \epsilon_{prime}; l' -> l_{prime}
    t = re.sub(r"\{(\\?[A-Za-z]+)'\}", r"\1_{prime}", t)
    t = re.sub(r"(\\?[A-Za-z]+)'", r"\1_{prime}", t)
    return insert_products(t)


_DECIMAL = re.compile(r"(?<![0-9.])([0-9]+)\.([0-9]*)(?![0-9.])")


def exact_decimals(t: str) -> str:
    """Each decimal literal as the exact fraction it spells, in braces (an atom, also after ``^``).

    >>> exact_decimals("2.5x + 0.001 + x^1.5 + 3.")
    '{\\\\frac{25}{10}}x + {\\\\frac{1}{1000}} + x^{\\\\frac{15}{10}} + 3'
    """

    def frac(m: re.Match[str]) -> str:
        whole, decimals = m.group(1), m.group(2)
        if not decimals:  # "3." is the integer 3
            return whole
        numerator = (whole + decimals).lstrip("0") or "0"
        return "{\\frac{" + numerator + "}{1" + "0" * len(decimals) + "}}"

    return _DECIMAL.sub(frac, t)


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
    toks = _tokens(t)
    out: list[str] = []
    prev: str | None = None  # last significant token
    depth_name = 0  # inside _{...} or \\begin{...}: a name, not a product
    stack: list[str | bool] = []
    expect_name_group: str | bool = False
    bars = 0
    for tok in toks:
        if tok == "{":
            stack.append(expect_name_group)
            depth_name += bool(expect_name_group)
            expect_name_group = False
            out.append(tok)
            prev = tok
            continue
        if tok == "}":
            was_name = stack.pop() if stack else False
            depth_name -= bool(was_name)
            out.append(tok)
            # a subscript completes a symbol (n_{z} may be a factor); an environment name is not a factor
            prev = "{" if was_name == "env" else tok
            continue
        if tok.isspace():
            out.append(tok)
            continue
        if tok == "|":
            bars += 1
            role = "(" if bars % 2 else ")"  # |..| opens and closes like parentheses
        else:
            role = tok
        if depth_name == 0 and prev is not None and _ends_atom(prev) and _starts_atom(role):
            out.append(r" \cdot ")
        expect_name_group = "sub" if tok == "_" else "env" if tok in ENV_COMMANDS else False
        out.append(tok)
        prev = role
    return "".join(out)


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


#: while :func:`parse_with_denominators` runs: every denominator of the formula as written
_DENOMINATORS: list[Any] | None = None


def parse_with_denominators(tex: str) -> tuple[Any, list[Any]]:
    """:func:`parse`, and every denominator of the formula as written, before anything cancels.

    The formula is undefined where one of them vanishes, although sympy's evaluation may have cancelled it
    (``\\frac{a}{a}`` evaluates to 1).

    >>> parse_with_denominators(r"\\frac{\\epsilon - 1}{\\epsilon - 1}")
    (1, [epsilon - 1])
    """
    global _DENOMINATORS
    outer, _DENOMINATORS = _DENOMINATORS, []
    try:
        e = parse(tex)
        return e, list(dict.fromkeys(_map_symbols(d) for d in _DENOMINATORS))
    finally:
        _DENOMINATORS = outer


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
        out = _build_pow(*args)
    else:
        out = e.func(*args)
    if isinstance(out, _INFINITE) or out is sp.nan:
        raise LatexError("division by zero in the formula")
    if isinstance(out, sp.Basic):
        for x in (out, *out.args):  # evaluation combines: x^600 x^600 is x^1200, 2^{999/2} is 2^499 sqrt(2)
            _check_size(x)
    return out


def _split_top(t: str) -> list[str]:
    parts, depth, cur = [], 0, ""
    for ch in t:
        if ch in "({[":
            depth += 1
        elif ch in ")}]":
            depth -= 1
        if ch == "," and depth == 0:
            parts.append(cur)
            cur = ""
        else:
            cur += ch
    parts.append(cur)
    return parts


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
    known = ", ".join(sorted(k for k in _NAME if k != "i"))
    hint = " (derivatives are not supported: the paper's formulas are algebraic)" if name == "d" else ""
    raise LatexError(f"unknown symbol {name!r}{hint} (known: {known})")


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

    Raises :class:`LatexError` for anything that is not one of the paper's algebraic formulas.
    """
    from sympy.parsing.latex import parse_latex

    if not isinstance(tex, str):
        raise LatexError(f"expected LaTeX text, got {type(tex).__name__}")
    if len(tex) > MAX_LENGTH:
        raise LatexError(f"the formula is longer than {MAX_LENGTH} characters (the limit)")
    t = normalise(tex)
    _vet_text(t)
    bracketed = (t.startswith("(") and t.endswith(")")) or (t.startswith("[") and t.endswith("]"))
    inner = t[1:-1] if bracketed else None
    if inner is not None and len(_split_top(inner)) > 1:
        return tuple(parse(part) for part in _split_top(inner))
    try:
        with sp.evaluate(False):  # nothing is computed before the tree is vetted
            e = parse_latex(t, backend="lark")
    except Exception as exc:  # the lark parser raises several unrelated types
        raise LatexError(f"LaTeX does not parse: {_first_line(exc)}") from None
    e = _resolve(e)
    if _atoms(e, AppliedUndef):
        raise LatexError(f"formula applies undefined functions: {_atoms(e, AppliedUndef)}")
    e = _map_symbols(e)
    if isinstance(e, sp.MatrixExpr):  # e.g. a printed row vector written as a transposed column
        e = e.as_explicit()
    if _atoms(e, sp.Float):  # a decimal is exact (rule 7); a binary float would decide nothing
        raise LatexError(_FLOAT)
    return e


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
