"""Check a formula, given in LaTeX, against a derived quantity.

>>> from proofs.kernel.registry import load_all
>>> load_all()
>>> print(check("theorem1.hyperbolic.l", r"\\frac{2\\epsilon}{1+\\epsilon^2}").verdict)
holds
>>> print(check("theorem1.hyperbolic.l", r"\\frac{2\\epsilon}{1-\\epsilon^2}").verdict)
fails
"""

from __future__ import annotations

import difflib
from typing import Any

import sympy as sp

from ..kernel.engine import FAILS, HOLDS, HOLDS_GENERICALLY, Relation, Undefined, Verdict, decide
from ..kernel.registry import QUANTITIES, Quantity
from ..kernel.symbols import LATEX
from .latex import INDEX, LatexError, UnknownSymbol, expand_pair, has_index, parse_written


class CheckError(ValueError):
    """Bad input to ``check``: unknown quantity, unreadable LaTeX, unknown symbols, wrong shape.

    ``column`` (1-based, in the formula as given) says where, when known."""

    def __init__(self, message: str, column: int | None = None):
        super().__init__(message)
        self.column = column


def accepted_symbols(q: Quantity) -> str:
    """The symbols ``q`` accepts, as the paper spells them."""
    return ", ".join(LATEX.get(s, str(s)) for s in q.domain.order) or "no symbols"


def unknown_quantity(name: str) -> CheckError:
    """The error for a name that is no quantity, proposing the closest names (difflib)."""
    names = list(QUANTITIES)
    close = [k for k in names if k.lower() == name.lower()]
    close += [k for k in difflib.get_close_matches(name, names, n=5, cutoff=0.6) if k not in close]
    if not close:  # e.g. a right section with a wrong last part: the names of that section
        head = name.rsplit(".", 1)[0]
        close = [k for k in names if k.startswith(head + ".")][:5]
    hint = (
        f"; did you mean {', '.join(close[:5])}?"
        if close
        else " (list them with `python -m proofs quantities`)"
    )
    return CheckError(f"unknown quantity {name!r}{hint}")


def _shape(v: Any) -> tuple[int, ...]:
    if isinstance(v, sp.MatrixBase):
        return v.shape
    if isinstance(v, tuple | list):
        return (len(v),)
    return ()


def _as_value(c: Any, like: Any) -> Any:
    """Bring a parsed candidate to the form of the derived value (tuple -> column Matrix)."""
    if isinstance(like, sp.MatrixBase) and isinstance(c, tuple):
        if like.shape == (len(c) + 1, 1):
            c = (*c, 1)  # a Cartesian point against a homogeneous one: w = 1
        c = sp.Matrix(c)
    if isinstance(like, sp.MatrixBase) and isinstance(c, sp.MatrixBase) and c.shape != like.shape:
        if c.T.shape == like.shape and 1 in c.shape:
            c = c.T
        else:
            raise CheckError(f"shape {c.shape} does not match the quantity's shape {like.shape}")
    if not isinstance(like, sp.MatrixBase) and _shape(c) != ():
        raise CheckError(f"expected a single expression, got {c}")
    return c


def candidate_for(q: Quantity, tex: str) -> Any:
    """Parse ``tex`` into the form of ``q``'s value; unknown symbols and wrong shapes are errors."""
    return parsed_candidate(q, tex)[0]


def parsed_candidate(q: Quantity, tex: str) -> tuple[Any, list[sp.Expr], list[sp.Expr]]:
    """:func:`candidate_for`, and the denominators and square roots' radicands of the formula as written
    (it is undefined where a denominator vanishes, imaginary where a radicand is negative, even when
    evaluation cancelled them)."""
    try:
        written = parse_written(tex)
    except UnknownSymbol as exc:  # name only the quantity's own symbols
        raise CheckError(
            f"unknown symbol {exc.name!r}{exc.hint}: {q.name} accepts {accepted_symbols(q)}"
        ) from None
    except LatexError as exc:
        raise CheckError(str(exc), exc.column) from None
    return as_candidate(q, written.value), _per_member(written.denominators), _per_member(written.radicands)


def _per_member(pieces: list[sp.Expr]) -> list[sp.Expr]:
    """Pieces of a formula; one written with a pair's index i becomes one for each member (i = 1, 2)."""
    return [p.xreplace({INDEX: k}) for p in pieces if INDEX in p.free_symbols for k in (1, 2)] + [
        p for p in pieces if INDEX not in p.free_symbols
    ]


def as_candidate(q: Quantity, c: Any) -> Any:
    """Bring a parsed formula (pairs still written with the index i) to the form of ``q``'s value."""
    extra = _free(c) - set(q.domain.order) - {INDEX}
    if extra:
        names = ", ".join(sorted(LATEX.get(s, str(s)) for s in extra))
        raise CheckError(f"symbols {names} are not known to {q.name} (it accepts: {accepted_symbols(q)})")
    if q.relation == Relation.SAME_PAIR:
        scalar_pair = not isinstance(q.value[0], sp.MatrixBase | tuple | list)
        if scalar_pair and isinstance(c, tuple) and len(c) == 2 and not has_index(c):
            return c  # an unordered pair of numbers written as (a, b)
        if not has_index(c):
            raise CheckError(f"{q.name} is a pair: write it with (-1)^i (i = 1, 2)")
        c1, c2 = expand_pair(c)
        return _as_value(c1, q.value[0]), _as_value(c2, q.value[1])
    if has_index(c):
        raise CheckError(f"{q.name} is not a pair, but the formula uses the index i")
    return _as_value(c, q.value)


def _free(v: Any) -> set[sp.Symbol]:
    if isinstance(v, tuple | list):
        return set().union(*[_free(e) for e in v]) if v else set()
    return set(sp.sympify(v).free_symbols)


def check(name: str, tex: str, *, budget: float = 30.0) -> Verdict:
    """Verdict of the formula ``tex`` against the derived quantity ``name``."""
    if name not in QUANTITIES:
        raise unknown_quantity(name)
    return check_quantity(QUANTITIES[name], tex, budget=budget)


def check_quantity(q: Quantity, tex: str, *, budget: float = 30.0) -> Verdict:
    """:func:`check` against a :class:`Quantity` object (also one entry of a matrix quantity, as the
    catalog builds them): the one place that turns printed LaTeX into a decision."""
    cand, dens, rads = parsed_candidate(q, tex)
    try:
        return decide(
            q.relation,
            q.value,
            cand,
            q.domain,
            convention=q.convention,
            budget=budget,
            labelled=q.labelled,
            denominators=dens,
            radicands=rads,
        )
    except Undefined as exc:
        raise CheckError(f"the formula is undefined on {q.name}'s domain: {exc}") from None


def verdict_word(v: Verdict) -> str:
    """The verdict as ``check`` prints it, in the report's words: ``holds-with-convention`` for a formula
    that holds under a stated convention (the quantity's, e.g. the sign of m, or an imaginary square
    root's: :attr:`Verdict.complex_reading`), else the engine's verdict."""
    return "holds-with-convention" if v.verdict == HOLDS and v.convention else str(v.verdict)


def undefined_where(v: Verdict) -> list[str]:
    """Where a formula that holds is undefined, in words: ``["epsilon - 2 = 0"]``
    (:attr:`Verdict.undefined_where`)."""
    return [f"{d} = 0" for d in v.undefined_where]


def exit_code(v: Verdict) -> int:
    """0 holds; 1 fails, or holds only generically with an exact degenerate point; 2 otherwise."""
    if v.verdict == HOLDS:
        return 0
    if v.verdict == FAILS:
        return 1
    if v.verdict == HOLDS_GENERICALLY and degenerate_point(v.certificate) is not None:
        return 1
    return 2


def degenerate_point(cert: Any) -> Any:
    """The exact admissible point where a holds-generically candidate is the zero vector, if found."""
    if "degenerate_point" in cert.data:
        return cert.data["degenerate_point"]
    for part in cert.data.get("parts", []):
        if "degenerate_point" in part.data:
            return part.data["degenerate_point"]
    return None


# -- a counterexample in words ---------------------------------------------------------------------


def _point_text(point: dict[Any, Any]) -> str:
    return ", ".join(
        f"{LATEX.get(k, str(k))} = {v}" for k, v in sorted(point.items(), key=lambda kv: str(kv[0]))
    )


def _value(v: Any) -> str:
    return sp.sstr(sp.nsimplify(v) if isinstance(v, float) else v)


def _entry_names(shape: Any, n: int) -> list[str]:
    if isinstance(shape, sp.MatrixBase) and shape.cols > 1:
        return [f"entry ({i + 1}, {j + 1})" for i in range(shape.rows) for j in range(shape.cols)]
    return [f"entry {k + 1}" for k in range(n)] if n > 1 else [""]


def _difference(d: Any, c: Any) -> str:
    """How ``yours`` (c) differs from ``derived`` (d), in words."""
    diff = sp.radsimp(c - d)
    if diff.is_Rational or diff.is_number and diff.is_real:
        if diff.is_positive:
            return f"yours is larger by {sp.sstr(diff)}"
        if diff.is_negative:
            return f"yours is smaller by {sp.sstr(-diff)}"
    return f"yours minus derived is {sp.sstr(diff)}"


def _equal_words(d: list[Any], c: list[Any], like: Any) -> list[str]:
    names = _entry_names(like, len(d))
    out = []
    for name, dv, cv in zip(names, d, c, strict=True):
        if sp.radsimp(dv - cv) != 0:
            head = f"{name}: " if name else ""
            out.append(f"{head}derived {_value(dv)}, yours {_value(cv)} ({_difference(dv, cv)})")
    return out


def _proportional_words(d: list[Any], c: list[Any], like: Any) -> list[str]:
    names = _entry_names(like, len(d))
    shown = f"derived ({', '.join(map(_value, d))}), yours ({', '.join(map(_value, c))})"
    ratios = []
    for name, dv, cv in zip(names, d, c, strict=True):
        if dv == 0 and cv != 0:
            return [f"{shown}: not proportional, {name} is 0 in derived but {_value(cv)} in yours"]
        if dv != 0 and cv == 0:
            return [f"{shown}: not proportional, {name} is {_value(dv)} in derived but 0 in yours"]
        if dv != 0:
            ratios.append((name, sp.radsimp(cv / dv)))
    for (n1, r1), (n2, r2) in zip(ratios, ratios[1:], strict=False):
        if sp.radsimp(r1 - r2) != 0:
            return [
                f"{shown}: not proportional, yours/derived is {sp.sstr(r1)} in {n1} but {sp.sstr(r2)} in {n2}"
            ]
    return [f"{shown}: not proportional"]


def counterexample_words(v: Verdict) -> str | None:
    """A counterexample as the two values and their difference in words ("derived -9/25, yours 9/25 (yours
    is larger by 18/25)"), or None when the verdict has none."""
    cert = v.certificate
    if cert.kind != "counterexample" or "point" not in cert.data:
        return None
    data = cert.data
    head = cert.detail.split("at the admissible point")[0].strip()
    where = f"at {_point_text(data['point'])}"
    d, c = data["derived"], data["candidate"]
    like = data.get("a")
    relation = data.get("relation")
    if relation == Relation.SAME_PAIR:
        half = len(d) // 2
        lines = [
            f"derived pair ({', '.join(map(_value, d[:half]))}) and ({', '.join(map(_value, d[half:]))}), "
            f"yours ({', '.join(map(_value, c[:half]))}) and ({', '.join(map(_value, c[half:]))})"
        ]
    elif relation == Relation.PROPORTIONAL:
        lines = _proportional_words(d, c, like)
    else:
        lines = _equal_words(d, c, like) or [
            f"derived ({', '.join(map(_value, d))}), yours ({', '.join(map(_value, c))})"
        ]
    text = f"{where}: " + "; ".join(lines)
    return f"{head} {text}".strip() if head else text
