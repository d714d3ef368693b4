"""Reading formulas as printed: sympy's LaTeX parser (lark backend) plus a documented normalisation.

The lark grammar of sympy 1.14 rejects or mis-reads a few spellings the paper uses; :func:`normalise`
rewrites exactly these, and nothing else:

1. juxtaposition of factors (``l^2 n_y^2``, ``(-1)^i \\sqrt{..}``, ``\\epsilon\\sqrt{..}``, ``2f``,
   ``x(...)``): an explicit ``\\cdot`` is inserted (names in subscripts are left alone);
2. primes (``l'``, ``{\\epsilon'}``): renamed to a subscript ``l_{prime}`` the grammar accepts;
3. ``\\left`` / ``\\right``, thin spaces, ``\\hat`` and ``\\mathbf`` are dropped;
4. the pair label ``\\pm`` is read as the paper's ``(-1)^i``;
5. ``\\sin\\theta_k``, ``\\cos\\theta_k`` (Lemma 4) become two symbols with cos^2 + sin^2 = 1;
6. a bracketed list ``[a, b, c]`` (plane coordinates) is read as a tuple like ``(a, b, c)``.

When the grammar is ambiguous between a function application ``a(b)`` and a product ``a*(b)``, the
parser returns every reading; :func:`parse` keeps the readings without undefined functions and
requires them to agree.

>>> parse(r"\\frac{2\\epsilon}{1+\\epsilon^2}")
2*epsilon/(epsilon**2 + 1)
"""

from __future__ import annotations

import re
from typing import Any

import sympy as sp
from sympy.core.function import AppliedUndef

from . import symbols as S

INDEX = sp.Symbol("i", integer=True)  # the pair index of (-1)^i


class LatexError(ValueError):
    """A formula that cannot be read, with the reason."""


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
    t = tex.strip()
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


def _resolve(tree: Any) -> sp.Expr:
    """Pick the reading of an ambiguous parse that has no undefined functions."""
    from lark import Tree

    if not isinstance(tree, Tree):
        return tree
    readings = []
    for child in tree.children:
        e = _resolve(child)
        if isinstance(e, sp.Basic) and not e.atoms(AppliedUndef):
            readings.append(e)
    if not readings:
        raise LatexError("ambiguous formula: every reading applies an undefined function")
    first = readings[0]
    for other in readings[1:]:
        if sp.simplify(sp.expand(other - first)) != 0:
            raise LatexError(f"ambiguous formula: readings {first} and {other} differ")
    return first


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
        name = str(s)
        if name not in _NAME:
            known = ", ".join(sorted(k for k in _NAME if k != "i"))
            raise LatexError(f"unknown symbol {name!r} (known: {known})")
        rep[s] = _NAME[name]
    return e.xreplace(rep)


def parse(tex: str) -> Any:
    """Parse printed LaTeX into a sympy expression, a Matrix, or a tuple of expressions ``(a, b, c)``."""
    from sympy.parsing.latex import parse_latex

    t = normalise(tex)
    bracketed = (t.startswith("(") and t.endswith(")")) or (t.startswith("[") and t.endswith("]"))
    inner = t[1:-1] if bracketed else None
    if inner is not None and len(_split_top(inner)) > 1:
        return tuple(parse(part) for part in _split_top(inner))
    try:
        e = parse_latex(t, backend="lark")
    except Exception as exc:  # the lark parser raises several unrelated types
        raise LatexError(f"LaTeX does not parse: {str(exc).splitlines()[0]}") from None
    e = _resolve(e)
    if e.atoms(AppliedUndef):
        raise LatexError(f"formula applies undefined functions: {e.atoms(AppliedUndef)}")
    e = _map_symbols(e)
    if isinstance(e, sp.MatrixExpr):  # e.g. a printed row vector written as a transposed column
        e = e.as_explicit()
    return e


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
