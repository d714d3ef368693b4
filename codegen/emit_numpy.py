"""Emit ``catadioptric_np.py``: vectorised numpy versions of the same functions.

The mathematics is printed by :class:`codegen.printing.NumpyPrinter` after ``sympy.cse``; this module
writes the frame (parameter validation raising ``ValueError``, the validity masks, NaN only where a mask
says invalid).
"""

from __future__ import annotations

import json
import textwrap

import sympy as sp

from .lowering import Lowered, branch_notes
from .printing import NumpyPrinter, block, python_condition

WIDTH = 110

HELPERS = '''

def _param(function: str, name: str, value: float) -> float:
    """A parameter as a finite Python float, or ValueError."""
    if numpy.ndim(value) != 0:
        raise ValueError(f"{function}: parameter {name} must be a scalar, got shape {numpy.shape(value)}")
    if numpy.iscomplexobj(value) or isinstance(value, (str, bytes)):
        raise ValueError(f"{function}: parameter {name} must be real, got {value!r}")
    try:
        v = float(value)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{function}: parameter {name} must be a real number, got {value!r}") from exc
    if not math.isfinite(v):
        raise ValueError(f"{function}: parameter {name} must be finite, got {v!r}")
    return v


def _points(function: str, name: str, value: ArrayLike, n: int) -> NDArray[numpy.float64]:
    """Points as a float64 array of shape (..., n), or ValueError."""
    a = numpy.asarray(value)
    if a.dtype.kind not in "biuf":
        raise ValueError(f"{function}: {name} must be real numbers, got dtype {a.dtype}")
    if a.ndim == 0 or a.shape[-1] != n:
        raise ValueError(f"{function}: {name} must have shape (..., {n}), got {a.shape}")
    return a.astype(numpy.float64)


def _mask(ok: ArrayLike, shape: tuple[int, ...], *components: ArrayLike) -> NDArray[numpy.bool_]:
    """ok and every component finite, as a fresh boolean array of the points' shape."""
    out = numpy.array(numpy.broadcast_to(ok, shape), dtype=bool)
    for c in components:
        out &= numpy.isfinite(c)
    return out


def _pack(valid: NDArray[numpy.bool_], *components: ArrayLike) -> NDArray[numpy.float64]:
    """Stack the components on a last axis; NaN exactly where not valid."""
    cols = numpy.stack([numpy.broadcast_to(c, valid.shape) for c in components], axis=-1)
    return numpy.where(valid[..., None], cols, numpy.nan)
'''


def _docstring(lw: Lowered, indent: str) -> list[str]:
    s = lw.spec
    paras = [f"{s.summary}.", s.doc]
    args = [f"{p.name}: {p.doc}." for p in s.params]
    if s.point is not None:
        args.append(f"{s.point.name}: {s.point.doc}, shape (..., {len(s.point.symbols)}).")
    rets = []
    for o in s.outputs:
        dims = ", ".join(map(str, o.shape or (o.size,)))
        shape = f", shape (..., {dims})" if o.size else ""
        nan = f"; NaN exactly where {o.mask} is False." if s.point else "."
        rets.append(f"{o.name}: {o.doc}{shape}{nan}")
    if s.point is not None:
        for mk in s.masks:
            outs = ", ".join(o.name for o in s.outputs_of(mk))
            why = "; ".join(d for _, d in s.point_nonzero)
            rets.append(f"{mk}: boolean, shape (...): {outs} is finite and valid (input finite"
                        + (f", {why}" if why else "") + ", no vanishing denominator, no overflow).")
    checks = "; ".join(m for _, m in lw.checks)
    many = len(s.params) > 1
    params = ", ".join(p.name for p in s.params)
    params += " are finite real scalars" if many else " is a finite real scalar"
    raises = f"ValueError: unless {params} and: {checks}"
    if s.point is None:
        raises += "; or if a result overflows"
    else:
        raises += f"; or if {s.point.name} does not have shape (..., {len(s.point.symbols)})"
        if s.strict_point:
            why = "".join(f" and {d}" for _, d in s.point_nonzero)
            raises += f"; or unless every point of {s.point.name} is finite{why}"
    proofs = ["Claims (each runs to \"holds\" before emission): "
              + ", ".join(f"{cid} ({where})" for cid, where in lw.evidence.claims) + "."]
    proofs += ["Proved with proofs.engine.decide before emission:"]
    body: list[str] = []
    for para in paras:
        body += textwrap.wrap(para, WIDTH - len(indent)) + [""]
    for title, items in (("Args", args), ("Returns", rets), ("Raises", [raises])):
        body.append(f"{title}:")
        for it in items:
            body += textwrap.wrap(it, WIDTH - len(indent) - 4, initial_indent="    ",
                                  subsequent_indent="        ")
        body.append("")
    for para in proofs:
        body += textwrap.wrap(para, WIDTH - len(indent)) + [""]
    for line in lw.evidence.proofs:
        body += textwrap.wrap(line, WIDTH - len(indent) - 4, initial_indent="* ", subsequent_indent="  ")
    notes = branch_notes(lw)
    if notes:
        body += ["", "Numerics:"]
        for n in notes:
            body += textwrap.wrap(n, WIDTH - len(indent) - 4, initial_indent="* ", subsequent_indent="  ")
    body = [ln.replace("\\", "\\\\") for ln in body]
    return [f'{indent}"""{body[0]}'] + [f"{indent}{ln}".rstrip() for ln in body[1:]] + [f'{indent}"""']


def _raise(indent: str, prefix: str, message: str, got: str) -> list[str]:
    """``raise ValueError(...)``: the message as string literals that fit the width, then ``(got ...)``."""
    room = WIDTH - len(indent) - 8
    chunks, cur = [], ""
    for word in f"{prefix}{message}".split(" "):
        if cur and len(cur) + len(word) + 1 > room:
            chunks.append(cur)
            cur = ""
        cur += word + " "
    chunks.append(cur)
    lits = [f"{indent}    {json.dumps(c)}" for c in chunks] + [f'{indent}    f"(got {got})"']
    return [f"{indent}raise ValueError(", *lits, f"{indent})"]


def _parenthesized(code: str) -> str:
    """``code`` wrapped in one pair of parentheses (not two)."""
    depth = 0
    for i, ch in enumerate(code):
        depth += {"(": 1, ")": -1}.get(ch, 0)
        if depth == 0 and i < len(code) - 1:
            return f"({code})"
    return code if code.startswith("(") else f"({code})"


def _call(indent: str, head: str, args: list[str]) -> list[str]:
    """``head(args)`` on one line, or one argument per line when it does not fit."""
    one = f"{indent}{head}({', '.join(args)})"
    if len(one) <= WIDTH:
        return [one]
    return [f"{indent}{head}(", *[f"{indent}    {a}," for a in args], f"{indent})"]


def _function(lw: Lowered, printer: NumpyPrinter) -> list[str]:
    s = lw.spec
    ind, ind2 = "    ", "        "
    args = [f"{p.name}: float" for p in s.params]
    if s.point is not None:
        args.append(f"{s.point.name}: ArrayLike")
        rtypes = ["NDArray[numpy.float64]"] * len(s.outputs) + ["NDArray[numpy.bool_]"] * len(s.masks)
    else:
        rtypes = ["float"] * len(s.outputs)
    rtype = rtypes[0] if len(rtypes) == 1 else f"tuple[{', '.join(rtypes)}]"
    out = [f"def {s.name}(", *[f"{ind}{a}," for a in args], f") -> {rtype}:"]
    out += _docstring(lw, ind)
    for p in s.params:
        out.append(f'{ind}{p.name} = _param("{s.name}", "{p.name}", {p.name})')
    got = ", ".join(f"{p.name}={{{p.name}!r}}" for p in s.params)
    for cond, msg in lw.checks:
        out += [f"{ind}if not {_parenthesized(python_condition(cond))}:"]
        out += _raise(ind2, f"{s.name}: invalid parameters: ", msg, got)
    if s.point is not None:
        pt = s.point
        out.append(f'{ind}{pt.name} = _points("{s.name}", "{pt.name}", {pt.name}, {len(pt.symbols)})')
        out += [f"{ind}{n} = {pt.name}[..., {i}]" for i, n in enumerate(pt.names)]
    out.append(f'{ind}with numpy.errstate(all="ignore"):  # masked below: no silent NaN or inf')
    room = lambda name: WIDTH - len(ind2) - len(name) - 3  # noqa: E731
    out += [f"{ind2}{ln.name} = {ln.code}" for ln in block(printer, lw.locals, lw.targets, room)]
    if s.point is None:
        vals = [c for o in s.outputs for c in lw.components[o.name]]
        floats = ", ".join(f"float({v})" for v in vals) + ("," if len(vals) == 1 else "")
        out += [f"{ind}result = ({floats})",
                f"{ind}if not ({lw.conditions[s.masks[0]]} and all(math.isfinite(v) for v in result)):"]
        out += _raise(ind2, f"{s.name}: ", "the result is not finite (overflow)", got)
        out += [f"{ind}return result" + ("[0]" if len(vals) == 1 else "")]
        return out
    pt = s.point
    shape = f"{pt.name}.shape[:-1]"
    out.append(f"{ind}finite = numpy.isfinite({pt.name}).all(axis=-1)")
    if s.strict_point:
        conds = ["finite", *(_parenthesized(printer.doprint(sp.Ne(e, 0))) for e, _ in s.point_nonzero)]
        why = "".join(f" and {d}" for _, d in s.point_nonzero)
        out += [f"{ind}bad = ~({' & '.join(conds)})", f"{ind}if bad.any():"]
        out += _raise(ind2, f"{s.name}: ", f"every point of {pt.name} must be finite{why}",
                      "{int(bad.sum())} invalid of {bad.size}")
    for mk in s.masks:
        comps = [c for o in s.outputs_of(mk) for c in lw.components[o.name]]
        out += _call(ind, f"{mk} = _mask", [f"finite & {lw.conditions[mk]}", shape, *comps])
    for o in s.outputs:
        out += _call(ind, f"{o.name} = _pack", [o.mask, *lw.components[o.name]])
        if o.shape is not None:
            out.append(f"{ind}{o.name} = {o.name}.reshape((*{shape}, {', '.join(map(str, o.shape))}))")
    out += [f"{ind}return {', '.join([o.name for o in s.outputs] + list(s.masks))}"]
    return out


def _all(functions: list[Lowered]) -> list[str]:
    """``__all__``, on one line if it fits."""
    names = [f'"{lw.name}"' for lw in functions]
    one = f"__all__ = [{', '.join(names)}]"
    return [one] if len(one) <= WIDTH else ["__all__ = [", *[f"    {n}," for n in names], "]"]


def module(functions: list[Lowered], first_line: str) -> str:
    """The text of ``catadioptric_np.py``."""
    printer = NumpyPrinter()
    bodies: list[str] = []
    for lw in functions:
        bodies += ["", "", *_function(lw, printer)]
    imports = sorted(m for m in printer.module_imports if m != "numpy")
    head = [
        first_line,
        '"""Catadioptric projection in the sphere model s_{l,m} (numpy, vectorised).',
        "",
        "Generated from expressions proved equal to certified derivations of the proofs/ package (see",
        "each function). Parameters are scalars: invalid ones (NaN, inf, out of range) raise ValueError.",
        "Points are arrays with the coordinates on the last axis; an invalid point is reported by a boolean",
        "mask, and its outputs are NaN exactly where the mask is False (never a NaN without it).",
        '"""',
        "",
        "from __future__ import annotations",
        "",
        *[f"import {m}" for m in sorted({*imports, "math"})],
        "",
        "import numpy",
        "from numpy.typing import ArrayLike, NDArray",
        "",
        *_all(functions),
    ]
    return "\n".join(head) + "\n" + HELPERS.rstrip("\n") + "\n" + "\n".join(bodies) + "\n"
