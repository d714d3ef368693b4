"""Reading formulas as printed: sympy's LaTeX parser (lark backend) plus a documented normalisation.

The lark grammar of sympy 1.14 rejects or mis-reads a few spellings the paper uses; :func:`normalise`
rewrites exactly these, and nothing else:

1. juxtaposition right after a superscript (``l^2 n_y^2``, ``(-1)^i \\sqrt{..}``) and before a root
   or a fraction (``\\epsilon\\sqrt{..}``): an explicit ``\\cdot`` is inserted;
2. primes (``l'``, ``{\\epsilon'}``): renamed to a subscript ``l_{prime}`` the grammar accepts;
3. ``\\left`` / ``\\right`` and thin spaces are dropped.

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
}

_STOP = ("cdot", "times", "right", "end", "over", "le", "ge")


def normalise(tex: str) -> str:
    """The documented rewrites that let the lark grammar read the paper's spelling."""
    t = tex.strip()
    t = re.sub(r"\\left\s*|\\right\s*", "", t)
    t = re.sub(r"\\[,;!]|\\quad|~", " ", t)
    t = re.sub(r"\\hat\{([^{}]*)\}|\\widehat\{([^{}]*)\}", lambda mm: mm.group(1) or mm.group(2), t)
    # primes: {\epsilon'} -> \epsilon_{prime}; l' -> l_{prime}
    t = re.sub(r"\{(\\?[A-Za-z]+)'\}", r"\1_{prime}", t)
    t = re.sub(r"(\\?[A-Za-z]+)'", r"\1_{prime}", t)
    # explicit product before a root or fraction that follows a factor (``\epsilon\sqrt{..}``)
    t = re.sub(
        r"(\\[A-Za-z]+|[A-Za-z0-9)}])\s*(?=\\sqrt|\\frac)",
        lambda mm: mm.group(0) if mm.group(1)[1:] in _STOP + ("pm", "mp") else mm.group(1) + r" \cdot ",
        t,
    )
    # explicit product after a superscript followed by another factor
    out = []
    i = 0
    while i < len(t):
        out.append(t[i])
        if t[i] == "^":
            j = i + 1
            if j < len(t) and t[j] == "{":
                depth = 0
                while j < len(t):
                    depth += t[j] == "{"
                    depth -= t[j] == "}"
                    j += 1
                    if depth == 0:
                        break
            else:
                j += 1
            out.append(t[i + 1 : j])
            k = j
            while k < len(t) and t[k] == " ":
                k += 1
            nxt = t[k : k + 8]
            if k < len(t) and (
                t[k].isalpha()
                or t[k] == "("
                or (t[k] == "\\" and not any(nxt[1:].startswith(s) for s in _STOP))
            ):
                out.append(r" \cdot ")
            i = j
            continue
        i += 1
    return "".join(out)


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
    inner = t[1:-1] if t.startswith("(") and t.endswith(")") else None
    if inner is not None and len(_split_top(inner)) > 1:
        return tuple(parse(part) for part in _split_top(inner))
    try:
        e = parse_latex(t, backend="lark")
    except Exception as exc:  # the lark parser raises several unrelated types
        raise LatexError(f"LaTeX does not parse: {str(exc).splitlines()[0]}") from None
    e = _resolve(e)
    if e.atoms(AppliedUndef):
        raise LatexError(f"formula applies undefined functions: {e.atoms(AppliedUndef)}")
    return _map_symbols(e)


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
