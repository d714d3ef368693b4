"""Emit ``catadioptric_np.py``: vectorised numpy versions of the same functions.

The mathematics is printed by :class:`codegen.printing.NumpyPrinter` after ``sympy.cse``; this module
writes the frame (parameter validation raising ``ValueError``, the validity masks, NaN only where a mask
says invalid) and prints each function's :class:`codegen.docs.FunctionDoc` as its docstring
(:func:`docstring`).
"""

from __future__ import annotations

import ast
import json
import re
import textwrap
from collections.abc import Callable, Sequence

import sympy as sp

from .docs import FunctionDoc
from .lowering import Lowered
from .printing import WIDTH, Line, NumpyPrinter, block, python_condition, wide_block
from .spec import code_symbol

HELPERS = '''

#: points per chunk of a function with a batch fast form (its temporaries stay in cache)
_CHUNK = 8192
#: the numpy functions of the fast forms, called by these names: per call a global name, not an attribute
#: of numpy (with the output as ``out=``: a positional output is slower in numpy 2)
_add, _subtract, _multiply, _divide = numpy.add, numpy.subtract, numpy.multiply, numpy.divide
_negative, _absolute, _square, _sqrt = numpy.negative, numpy.absolute, numpy.square, numpy.sqrt
_minimum, _maximum, _hypot = numpy.minimum, numpy.maximum, numpy.hypot
_greater, _greater_equal, _equal = numpy.greater, numpy.greater_equal, numpy.equal
_less, _less_equal, _not_equal = numpy.less, numpy.less_equal, numpy.not_equal
_logical_and, _logical_or, _logical_not = numpy.logical_and, numpy.logical_or, numpy.logical_not
#: numpy.where, numpy.putmask and numpy.count_nonzero without the __array_function__ dispatch (the
#: implementation each dispatches to, for ndarrays the same call; a fast form and its driver pass only
#: arrays they made): half a microsecond less per call. The public function if numpy has no such attribute
_where = getattr(numpy.where, "_implementation", numpy.where)
_putmask = getattr(numpy.putmask, "_implementation", numpy.putmask)
_count_nonzero = getattr(numpy.count_nonzero, "_implementation", numpy.count_nonzero)
#: what a function with ``return_masks`` returns: outputs (float) and masks (bool)
_Arrays = tuple[NDArray[numpy.float64] | NDArray[numpy.bool_], ...]

def _param(function: str, name: str, value: float) -> float:
    """A parameter as a finite Python float, or ValueError."""
    if type(value) is float and math.isfinite(value):  # the common case, without numpy's overhead
        return value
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
    if type(value) is numpy.ndarray and value.dtype == numpy.float64 and value.ndim and value.shape[-1] == n:
        return value  # the common case, without numpy's conversions
    a = numpy.asarray(value)
    if a.dtype.kind not in "biuf":
        raise ValueError(f"{function}: {name} must be real numbers, got dtype {a.dtype}")
    if a.ndim == 0 or a.shape[-1] != n:
        raise ValueError(f"{function}: {name} must have shape (..., {n}), got {a.shape}")
    return numpy.asarray(a, dtype=numpy.float64)  # no copy if already float64 (never written to)


def _scaled_product(a: ArrayLike, t: ArrayLike, d1: ArrayLike, d2: ArrayLike) -> NDArray[numpy.float64]:
    """a t/(d1 d2) for a component a of a scaled input (codegen.devices.ScaledProduct): (a/d1/d2) t where
    a/d1 and a/d1/d2 are normal (or a = 0), else a ((t/d2)/d1), which keeps the digits of a component
    far below the largest one."""
    scaled1 = a / d1
    scaled = scaled1 / d2
    normal = (abs(scaled1) >= 2.0**-1022) & (abs(scaled) >= 2.0**-1022)
    return numpy.where((a == 0) | normal, scaled * t, a * ((t / d2) / d1))


def _power_of_two(v: ArrayLike) -> NDArray[numpy.float64]:
    """2^(e - 1) for v = f 2^e, 1/2 <= |f| < 1 (codegen.devices.PowerOfTwo): the power of two at or below
    |v|, exactly (frexp and ldexp, as the C helper; log2 is not exact)."""
    return numpy.ldexp(1.0, numpy.frexp(v)[1] - 1)


#: an extended-exponent value (codegen.printing.WidePrinter): mantissas m (0 or 1/2 <= |m| < 1) and int
#: exponents e, v = m 2^e; the C helpers cat_w_* do the same operations
_Wide = tuple[Any, Any]


def _w(v: ArrayLike) -> _Wide:
    return numpy.frexp(v)


def _w_norm(m: ArrayLike, e: ArrayLike) -> _Wide:
    f, k = numpy.frexp(m)
    return f, e + k


def _w_value(a: _Wide) -> NDArray[numpy.float64]:
    return numpy.ldexp(a[0], a[1])


def _w_mul(a: _Wide, b: _Wide) -> _Wide:
    return _w_norm(a[0] * b[0], a[1] + b[1])


def _w_div(a: _Wide, b: _Wide) -> _Wide:
    return _w_norm(a[0] / b[0], a[1] - b[1])


def _w_neg(a: _Wide) -> _Wide:
    return -a[0], a[1]


def _w_abs(a: _Wide) -> _Wide:
    return abs(a[0]), a[1]


def _w_either(a: _Wide, b: _Wide, both: _Wide) -> _Wide:
    """b where a is 0, else a where b is 0, else both (cat_w_add's and cat_w_hypot's first two cases)."""
    m = numpy.where(a[0] == 0, b[0], numpy.where(b[0] == 0, a[0], both[0]))
    return m, numpy.where(a[0] == 0, b[1], numpy.where(b[0] == 0, a[1], both[1]))


def _w_add(a: _Wide, b: _Wide) -> _Wide:
    e = numpy.maximum(a[1], b[1])
    return _w_either(a, b, _w_norm(numpy.ldexp(a[0], a[1] - e) + numpy.ldexp(b[0], b[1] - e), e))


def _w_sqrt(a: _Wide) -> _Wide:
    odd = a[1] % 2 != 0
    return _w_norm(numpy.sqrt(numpy.where(odd, 2 * a[0], a[0])), (a[1] - odd) // 2)


def _w_hypot(a: _Wide, b: _Wide) -> _Wide:
    e = numpy.maximum(a[1], b[1])
    both = _w_norm(numpy.hypot(numpy.ldexp(a[0], a[1] - e), numpy.ldexp(b[0], b[1] - e)), e)
    return _w_either(_w_abs(a), _w_abs(b), both)


def _w_where(c: ArrayLike, a: _Wide, b: _Wide) -> _Wide:
    return numpy.where(c, a[0], b[0]), numpy.where(c, a[1], b[1])


def _sum(terms: ArrayLike) -> float:
    """The sum of the terms added in order, ((t_0 + t_1) + t_2) + ... (the C loop's bits; numpy.sum adds
    pairwise)."""
    t = numpy.asarray(terms, dtype=numpy.float64)
    return float(numpy.cumsum(t)[-1]) if t.size else 0.0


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


# -- documentation: a printer of codegen.docs.FunctionDoc ---------------------------------------------------


def _items(items: list[str], indent: str, bullet: str = "    ", hang: str = "        ") -> list[str]:
    """Each item wrapped with a hanging indent."""
    out: list[str] = []
    for it in items:
        out += textwrap.wrap(it, WIDTH - len(indent) - 4, initial_indent=bullet, subsequent_indent=hang)
    return out


def _quoted(body: list[str], indent: str) -> list[str]:
    """``body`` as the lines of a docstring (backslashes escaped)."""
    body = [ln.replace("\\", "\\\\") for ln in body]
    return [f'{indent}"""{body[0]}'] + [f"{indent}{ln}".rstrip() for ln in body[1:]] + [f'{indent}"""']


def _fit_docstring(doc: FunctionDoc, indent: str) -> list[str]:
    pt, fit = doc.point, doc.fit
    assert pt is not None and fit is not None
    shape = f"shape (n, {pt.dim}) with n >= {fit.min_count}"
    body = [*textwrap.wrap(f"{doc.summary[0].upper()}{doc.summary[1:]}.", WIDTH - len(indent) - 3), ""]
    body += textwrap.wrap(doc.description, WIDTH - len(indent)) + ["", "Args:"]
    body += _items([f"{pt.name}: {pt.doc}, {shape}."], indent)
    body += ["", "Returns:"]
    body += _items([f"{o.name}: {o.doc}" + (f", shape ({o.size},)" if o.size else "") + "."
                    for o in doc.outputs], indent)
    body += ["", "Raises:"]
    invalid = "".join(f", fails: {c}" for c in fit.point_checks)
    body += _items([f"ValueError: if {pt.name} is not of {shape}, has a NaN or inf{invalid}, or if "
                    f"{fit.failure}."], indent)
    if fit.note:
        body += ["", *textwrap.wrap(f"Tolerances: {fit.note}", WIDTH - len(indent))]
    claims = ", ".join(c.id for c in doc.claims)
    body += ["", *textwrap.wrap(f"Claims (each runs to \"holds\" before emission): {claims}.",
                                WIDTH - len(indent)), "",
             f"Proved with {doc.decided_by} before emission:"]
    body += _items(list(doc.proofs), indent, "* ", "  ")
    return _quoted(body, indent)


def docstring(doc: FunctionDoc, indent: str) -> list[str]:
    """The docstring of the numpy function (Args, Returns, Raises; claims, proofs, numerics)."""
    if doc.fit is not None:
        return _fit_docstring(doc, indent)
    pt = doc.point
    args = [f"{a.name}: {a.doc}." for a in doc.params]
    if pt is not None:
        args.append(f"{pt.name}: {pt.doc}, shape (..., {pt.dim}).")
    rets = []
    for o in doc.outputs:
        shape = f", shape (..., {', '.join(map(str, o.shape))})" if o.shape else ""
        nan = f"; NaN exactly where {o.mask} is False." if pt else "."
        rets.append(f"{o.name}: {o.doc}{shape}{nan}")
    if pt is not None:
        why = "; ".join(doc.point_conditions)
        why = f", {why}" if why else ""
        for mk in doc.masks:
            rets.append(f"{mk.name}: boolean, shape (...): {', '.join(mk.outputs)} is finite and valid "
                        f"(input finite{why}, no vanishing denominator, no overflow)"
                        + ("." if mk.returned else " -- returned only with return_masks=True."))
        if doc.masks_on_request:
            args.append("return_masks: also return the masks not returned by default (all outputs, then "
                        f"every mask: {', '.join(mk.name for mk in doc.masks)}).")
    checks = "; ".join(doc.checks)
    params = ", ".join(a.name for a in doc.params)
    params += " are finite real scalars" if len(doc.params) > 1 else " is a finite real scalar"
    raises = f"ValueError: unless {params} and: {checks}"
    if pt is None:
        raises += "; or if a result overflows"
    else:
        raises += f"; or if {pt.name} does not have shape (..., {pt.dim})"
        if doc.strict_point:
            why = "".join(f" and {c}" for c in doc.point_conditions)
            raises += f"; or unless every point of {pt.name} is finite{why}"
    proofs = ["Claims (each runs to \"holds\" before emission): "
              + ", ".join(f"{c.id} ({c.where})" for c in doc.claims) + ".",
              f"Proved with {doc.decided_by} before emission:"]
    if doc.fast:
        proofs.append("Points where the batch fast form's guard holds (see Numerics) are computed by that "
                      "form, as by the C batch and scalar functions (bit for bit, values and masks); the "
                      "other points by the careful form.")
    body: list[str] = []
    for para in (f"{doc.summary}.", doc.description):
        body += textwrap.wrap(para, WIDTH - len(indent)) + [""]
    for title, items in (("Args", args), ("Returns", rets), ("Raises", [raises])):
        body += [f"{title}:", *_items(items, indent), ""]
    for para in proofs:
        body += textwrap.wrap(para, WIDTH - len(indent)) + [""]
    body += _items(list(doc.proofs), indent, "* ", "  ")
    if doc.numerics:
        body += ["", "Numerics:", *_items(list(doc.numerics), indent, "* ", "  ")]
    return _quoted(body, indent)


def _room(indent: str) -> Callable[[str], int]:
    """For :func:`codegen.printing.block`: the characters left for the expression of ``name = ...``."""
    return lambda name: WIDTH - len(indent) - len(name) - 3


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
    tail = f'f"(got {got})"' if "{" in got else json.dumps(f"(got {got})")
    lits = [f"{indent}    {json.dumps(c)}" for c in chunks] + [f"{indent}    {tail}"]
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


def _reduction_function(lw: Lowered, printer: NumpyPrinter) -> list[str]:
    """A fit over a set of points: validation, the means and centred sums, the closed form, ValueError."""
    s, red = lw.spec, lw.spec.reduction
    assert s.point is not None and red is not None
    ind, ind2, pt = "    ", "        ", s.point
    d = len(pt.symbols)
    rtypes = ["NDArray[numpy.float64]" if o.size else "float" for o in s.outputs]
    out = [f"def {s.name}({pt.name}: ArrayLike) -> tuple[{', '.join(rtypes)}]:"]
    out += docstring(lw.doc, ind)
    out.append(f'{ind}{pt.name} = _points("{s.name}", "{pt.name}", {pt.name}, {d})')
    out += [f"{ind}if {pt.name}.ndim != 2 or {pt.name}.shape[0] < {red.min_count}:"]
    out += _raise(ind2, f"{s.name}: ", f"{pt.name} must have shape (n, {d}) with n >= {red.min_count}",
                  f"shape {{{pt.name}.shape}}")
    out += [f"{ind}if not numpy.isfinite({pt.name}).all():"]
    out += _raise(ind2, f"{s.name}: ", f"{pt.name} must be finite", "NaN or inf")
    idx = {n: j for j, n in enumerate(pt.names)}
    cols = {code_symbol(n): sp.Symbol(f"{pt.name}[:, {j}]") for n, j in idx.items()}
    for cond, msg in red.point_checks:
        conjuncts = sorted(sp.And.make_args(sp.sympify(cond)), key=sp.default_sort_key)  # not hash order
        tests = [printer.doprint(c.xreplace(cols)) for c in conjuncts]
        out += [f"{ind}bad = ~{_parenthesized(tests[0])}"]
        out += [f"{ind}bad |= ~{_parenthesized(t)}" for t in tests[1:]]
        out += [f"{ind}if bad.any():"]
        out += _raise(ind2, f"{s.name}: ", f"{pt.name}: {msg}", "{int(bad.sum())} violations")
    pairs = list(zip(red.means, red.centred, strict=True))
    # sums in the order of the points (numpy.sum and numpy.mean add pairwise): the C loop's bits
    out += [f"{ind}{m.name} = float(_sum({pt.name}[:, {idx[c]}])) / {pt.name}.shape[0]" for m, c in pairs]
    out += [f"{ind}{dev.name} = {pt.name}[:, {idx[c]}] - {m.name}"
            for dev, c, m in zip(red.deviations, red.centred, red.means, strict=True)]
    used = set().union(*[t.free_symbols for _, t in red.sums])
    out += [f"{ind}{n} = {pt.name}[:, {j}]" for j, n in enumerate(pt.names)
            if n not in red.centred and code_symbol(n) in used]
    room = _room(ind2)
    terms = [(f"term_{sym.name}", term) for sym, term in red.sums]
    out.append(f'{ind}with numpy.errstate(all="ignore"):  # tested below: no silent NaN or inf')
    out += [f"{ind2}{ln.name} = {ln.code}" for ln in block(printer, (), terms, room)]
    out += [f"{ind2}{sym.name} = float(_sum(term_{sym.name}))" for sym, _ in red.sums]
    out.append(f"{ind2}{red.count.name} = float({pt.name}.shape[0])")
    out += [f"{ind2}{ln.name} = {ln.code}" for ln in block(printer, lw.locals, lw.targets, room)]
    vals = [c for o in s.outputs for c in lw.components[o.name]]
    finite = f"all(math.isfinite(v) for v in ({', '.join(vals)}))"
    out += [f"{ind}if not ({lw.conditions[s.masks[0]]} and {finite}):"]
    out += _raise(ind2, f"{s.name}: ", red.failure, "no finite real solution")
    rets = []
    for o in s.outputs:
        comps = lw.components[o.name]
        rets.append(f"numpy.array([{', '.join(comps)}])" if o.size else f"float({comps[0]})")
    out.append(f"{ind}return {', '.join(rets)}")
    return out


def _function(lw: Lowered, printer: NumpyPrinter) -> list[str]:
    s = lw.spec
    if s.reduction is not None:
        return _reduction_function(lw, printer)
    ind, ind2 = "    ", "        "
    args = [f"{p.name}: float" for p in s.params]
    if s.point is not None:
        args.append(f"{s.point.name}: ArrayLike")
        rtypes = ["NDArray[numpy.float64]"] * len(s.outputs) + ["NDArray[numpy.bool_]"] * len(s.masks)
    else:
        rtypes = ["float"] * len(s.outputs)
    rtype = rtypes[0] if len(rtypes) == 1 else f"tuple[{', '.join(rtypes)}]"
    if s.point is not None and s.returned_masks is not None:
        args += ["*", "return_masks: bool = False"]
        n_short = len(s.outputs) + len(s.returned_masks)
        short = rtypes[:len(s.outputs)] + ["NDArray[numpy.bool_]"] * len(s.returned_masks)
        rtype = f"{short[0]} | _Arrays" if n_short == 1 else "_Arrays"
    out = [f"def {s.name}(", *[f"{ind}{a}," for a in args], f") -> {rtype}:"]
    out += docstring(lw.doc, ind)
    for p in s.params:
        out.append(f'{ind}{p.name} = _param("{s.name}", "{p.name}", {p.name})')
    got = ", ".join(f"{p.name}={{{p.name}!r}}" for p in s.params)
    for cond, msg in lw.checks:
        out += [f"{ind}if not {_parenthesized(python_condition(cond))}:"]
        out += _raise(ind2, f"{s.name}: invalid parameters: ", msg, got)
    if s.point is not None:
        pt = s.point
        out.append(f'{ind}{pt.name} = _points("{s.name}", "{pt.name}", {pt.name}, {len(pt.symbols)})')
    else:
        out.append(f'{ind}with numpy.errstate(all="ignore"):  # tested below: no silent NaN or inf')
        room = _room(ind2)
        out += [f"{ind2}{ln.name} = {ln.code}" for ln in block(printer, lw.locals, lw.targets, room)]
    if s.point is None:
        vals = [c for o in s.outputs for c in lw.components[o.name]]
        floats = ", ".join(f"float({v})" for v in vals) + ("," if len(vals) == 1 else "")
        out += [f"{ind}result = ({floats})",
                f"{ind}if not ({lw.conditions[s.masks[0]]} and all(math.isfinite(v) for v in result)):"]
        out += _raise(ind2, f"{s.name}: ", "the result is not finite (overflow)", got)
        out += [f"{ind}return result" + ("[0]" if len(vals) == 1 else "")]
        return out
    if lw.fast is not None:
        return out + _fast_driver(lw, printer)
    out += _careful_body(lw, printer, ind)
    return out + _returns(lw, ind)


def _returns(lw: Lowered, ind: str) -> list[str]:
    """The return statement(s): every output and the returned masks (all masks with ``return_masks``)."""
    s = lw.spec
    full = [o.name for o in s.outputs] + list(s.masks)
    if s.returned_masks is None:
        return [f"{ind}return {', '.join(full)}"]
    short = [o.name for o in s.outputs] + list(s.returned_masks)
    return [f"{ind}if return_masks:", f"{ind}    return {', '.join(full)}", f"{ind}return {', '.join(short)}"]


#: at most this many parameter-only branch conditions are decided in Python per block (2^k copies)
_MAX_DECIDED = 2
#: comparisons of the numpy printer, as Python operators (on Python floats: the same IEEE comparison)
_COMPARE = {"greater": ">", "greater_equal": ">=", "less": "<", "less_equal": "<=", "equal": "==",
            "not_equal": "!="}


def _call_name(node: ast.AST) -> str | None:
    """``f`` for a call ``numpy.f(...)``, else None."""
    if isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute):
        if isinstance(node.func.value, ast.Name) and node.func.value.id == "numpy":
            return node.func.attr
    return None


def _names(node: ast.AST) -> set[str]:
    return {n.id for n in ast.walk(node) if isinstance(n, ast.Name)}


def _reads(code: str) -> frozenset[str]:
    """The variables an expression reads (not the functions it calls, not ``numpy``)."""
    tree = ast.parse(code, mode="eval")
    called = {n.func.id for n in ast.walk(tree) if isinstance(n, ast.Call) and isinstance(n.func, ast.Name)}
    return frozenset(_names(tree) - called - {"numpy"})


def _decidable(code: str, scalar: set[str], flags: dict[str, list[str]]) -> list[str]:
    """The parameter-only truth values that ``code`` selects on (``numpy.where`` conditions and the
    operands of ``numpy.logical_and``/``or``/``not``: comparisons of scalars, or scalar flags, given by
    the conditions they are made of, ``flags``), as Python conditions, in order of appearance."""
    found: list[str] = []
    for node in ast.walk(ast.parse(code, mode="eval")):
        name = _call_name(node)
        if name not in ("where", "logical_and", "logical_or", "logical_not"):
            continue
        assert isinstance(node, ast.Call)
        for arg in node.args[:1] if name == "where" else node.args:
            cond = _python_truth(arg, scalar, set(flags))
            for base in flags.get(cond, [cond]) if cond is not None else []:
                if base not in found:
                    found.append(base)
    return found


def _python_truth(node: ast.AST, scalar: set[str], flags: set[str]) -> str | None:
    """``node`` as a Python condition if it is a truth value of scalars only (a flag's name, or a numpy
    comparison of scalars), else None."""
    if isinstance(node, ast.Name) and node.id in flags:
        return node.id
    op = _COMPARE.get(_call_name(node) or "")
    if op is not None and _names(node) - {"numpy"} <= scalar:
        assert isinstance(node, ast.Call)
        return f"{ast.unparse(node.args[0])} {op} {ast.unparse(node.args[1])}"
    return None


def _decide(code: str, truth: dict[str, bool], scalar: set[str], flags: set[str]) -> str | bool:
    """``code`` with the scalar conditions of ``truth`` decided: ``numpy.where(c, a, b)`` becomes ``a`` or
    ``b``, ``logical_and``/``or``/``not`` of a decided operand the other operand or a constant. The other
    text is kept as printed (the same operations in the same order); a truth value is returned as a bool."""
    tree = ast.parse(code, mode="eval").body

    def text(node: ast.AST) -> str:
        seg = ast.get_source_segment(code, node)
        assert seg is not None
        return seg

    def visit(node: ast.AST) -> str | bool:
        cond = _python_truth(node, scalar, flags)
        if cond is not None and cond in truth:
            return truth[cond]
        if not isinstance(node, ast.Call) or not any(isinstance(a, ast.Call) or isinstance(a, ast.Name)
                                                     for a in node.args):
            return text(node)
        args = [visit(a) for a in node.args]
        name = _call_name(node)
        if name == "where" and isinstance(args[0], bool):
            return args[1] if args[0] else args[2]
        if name in ("logical_and", "logical_or") and any(isinstance(a, bool) for a in args):
            absorbing = name == "logical_or"
            if absorbing in args:
                return absorbing
            rest = [a for a in args if not isinstance(a, bool)]
            return rest[0] if rest else not absorbing
        if name == "logical_not" and isinstance(args[0], bool):
            return not args[0]
        if all(a == text(n) for a, n in zip(args, node.args, strict=True)):
            return text(node)
        # an argument changed: the call again around the arguments (each a whole argument: no parentheses
        # needed); a decided truth value as a Python bool
        return f"{text(node.func)}({', '.join(str(a) for a in args)})"

    return visit(tree)


def _decided_lines(
    lines: Sequence[Line], params: Sequence[str], keep: Sequence[str], indent: str,
    render: Callable[[str, str], str] = lambda name, code: f"{name} = {code}",
    finish: Callable[[list[tuple[str, str]], set[str]], list[str]] | None = None,
) -> list[str]:
    """``lines`` (a block of assignments) with each parameter-only branch condition decided once in Python.

    ``numpy.where(c, a, b)`` on a scalar ``c`` computes both ``a`` and ``b`` for every point; here the lines
    of scalars come first, then ``if c:`` / ``else:`` blocks, each with the lines its branch needs (``c``
    replaced by its truth value: every point gets the same operations on the same operands as the select
    gives it, so the same bits). At most ``_MAX_DECIDED`` conditions; ``keep``: the names that must be
    assigned in every block (the results); ``render(name, code)``: the printed assignment; ``finish``, if
    given, prints a block's assignments instead (from the pairs and the names of scalars).
    """
    scalar: set[str] = set(params)
    flags: dict[str, list[str]] = {}  # scalar flag -> the conditions it is made of (itself if none)
    head, body, flag_lines = [], [], []
    for ln in lines:
        if ln.uses <= scalar and ln.name not in keep:
            scalar.add(ln.name)
            if ln.boolean:
                made_of = _decidable(f"numpy.logical_and({ln.code}, True)", scalar, flags)
                flags[ln.name] = made_of if made_of != [ln.name] and made_of else [ln.name]
                if flags[ln.name] != [ln.name]:
                    flag_lines.append(ln)
            head.append(ln)
        else:
            body.append(ln)
    atoms: list[str] = []
    for ln in body:
        atoms += [a for a in _decidable(ln.code, scalar, flags) if a not in atoms]
    atoms = atoms[:_MAX_DECIDED]

    def leaf(truth: dict[str, bool], ind: str) -> list[str]:
        known = dict(truth)
        for ln in flag_lines:  # a flag made of decided conditions is decided too
            value = _decide(ln.code, known, scalar, set(flags) | set(known))
            if isinstance(value, bool):
                known[ln.name] = value
        kept: list[tuple[str, str | bool]] = []
        for ln in body:
            code = _decide(ln.code, known, scalar, set(flags) | set(known)) if known else ln.code
            if isinstance(code, bool) and ln.name not in keep:
                known[ln.name] = code  # a flag decided: later lines select on it too
            else:
                kept.append((ln.name, code))
        wanted, pairs = set(keep), []
        for name, code in reversed(kept):
            if name in wanted:
                pairs.append((name, str(code)))
                wanted |= _names(ast.parse(str(code), mode="eval"))
        pairs.reverse()
        if finish is not None:
            return [f"{ind}{ln}" for ln in finish(pairs, scalar)]
        return [f"{ind}{render(name, code)}" for name, code in pairs]

    def tree(depth: int, truth: dict[str, bool], ind: str) -> list[str]:
        if depth == len(atoms):
            return leaf(truth, ind)
        return [f"{ind}if {atoms[depth]}:", *tree(depth + 1, {**truth, atoms[depth]: True}, ind + "    "),
                f"{ind}else:", *tree(depth + 1, {**truth, atoms[depth]: False}, ind + "    ")]

    out = tree(0, {}, indent)
    wanted = set().union(*[_names(ast.parse(a, mode="eval")) for a in atoms])
    wanted |= set().union(*[_names(ast.parse(ln.strip(), mode="exec")) for ln in out
                            if not ln.strip().endswith(":")])
    used = []
    for ln in reversed(head):  # the scalars some block reads
        if ln.name in wanted or ln.name in keep:
            used.append(f"{indent}{render(ln.name, ln.code)}")
            wanted |= ln.uses
    return list(reversed(used)) + out


def _decided_block(
    printer: NumpyPrinter,
    locals_: Sequence[tuple[sp.Symbol, sp.Basic]],
    targets: Sequence[tuple[str, sp.Basic]],
    params: Sequence[str], room: Callable[[str], int], indent: str,
    render: Callable[[str, str], str] = lambda name, code: f"{name} = {code}",
    transform: Callable[[list[Line]], list[Line]] = lambda lines: lines,
    finish: Callable[[list[tuple[str, str]], set[str]], list[str]] | None = None,
) -> list[str]:
    """:func:`codegen.printing.block`, ``transform``, then :func:`_decided_lines`; printed again with less
    room if a line in the ``if`` blocks is too long."""
    keep = [n for n, _ in targets]
    lines = transform(block(printer, locals_, targets, room))
    out = _decided_lines(lines, params, keep, indent, render, finish)
    for extra in (4, 8, 12):
        if max(len(ln) for ln in out) <= WIDTH:
            break
        lines = block(printer, locals_, targets, lambda name, extra=extra: room(name) - extra)
        out = _decided_lines(transform(lines), params, keep, indent, render, finish)
    return out


def _careful_body(lw: Lowered, printer: NumpyPrinter, ind: str) -> list[str]:
    """From validated points ``pt`` of shape (..., d): every output (packed, NaN where invalid) and mask."""
    s = lw.spec
    assert s.point is not None
    ind2 = ind + "    "
    pt = s.point
    out = [f"{ind}{n} = {pt.name}[..., {i}]" for i, n in enumerate(pt.names)]
    out.append(f'{ind}with numpy.errstate(all="ignore"):  # masked below: no silent NaN or inf')
    room = _room(ind2)
    if s.wide:
        lines = wide_block(printer, "py", lw.locals, lw.targets, lambda name: room(name) - 2)
        out += [f"{ind2}{ln.name} = {ln.code}" for ln in lines]
    else:
        params = [p.name for p in s.params]
        out += _decided_block(printer.with_scalars(params), lw.locals, lw.targets, params, room, ind2)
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
    return out


#: the numpy functions of a fast form that are one ufunc (``out=`` allowed), by result kind
_UFUNCS = {
    **{f: "f" for f in ("add", "subtract", "multiply", "divide", "negative", "absolute", "square", "sqrt",
                        "minimum", "maximum", "hypot")},
    **{f: "b" for f in ("greater", "greater_equal", "less", "less_equal", "equal", "not_equal",
                        "logical_and", "logical_or", "logical_not")},
}
_BINOPS = {ast.Add: "add", ast.Sub: "subtract", ast.Mult: "multiply", ast.Div: "divide"}


def _flat_ops(
    pairs: list[tuple[str, str]], arrays: set[str], constants: dict[str, str], prefix: str
) -> list[tuple[str, str, list[str], str]]:
    """The assignments ``pairs`` as single operations ``(dest, function, operands, kind)``: a ufunc call per
    operator of the printed expression (the same tree, so the same operations on the same operands),
    ``kind`` "f" or "b" (float or bool result), "=" for a plain assignment of ``operands[0]`` (a scalar, a
    name or a call kept whole). Subexpressions of scalars only stay Python expressions; literal operands
    become the module constants ``constants`` (literal -> name ``prefix_<i>``, filled in here)."""
    ops: list[tuple[str, str, list[str], str]] = []
    fresh = (f"_v{i}" for i in range(10**6))
    arrays = set(arrays)

    def is_array(node: ast.AST) -> bool:
        return bool(_names(node) & arrays)

    def operand(code: str, node: ast.AST) -> str:
        if is_array(node):
            return value(code, node)
        seg = ast.get_source_segment(code, node)
        assert seg is not None
        return seg if isinstance(node, (ast.Name, ast.Constant, ast.Call)) else f"({seg})"

    def value(code: str, node: ast.AST, dest: str | None = None) -> str:
        name = _call_name(node)
        if isinstance(node, ast.Name):
            if dest is None:
                return node.id
            ops.append((dest, "", [node.id], "="))
            return dest
        if isinstance(node, ast.BinOp) and type(node.op) in _BINOPS:
            func, args = _BINOPS[type(node.op)], [node.left, node.right]
        elif isinstance(node, ast.UnaryOp) and isinstance(node.op, ast.USub):
            func, args = "negative", [node.operand]
        elif isinstance(node, ast.Call) and isinstance(node.func, ast.Name) and node.func.id == "abs":
            func, args = "absolute", list(node.args)
        elif name in _UFUNCS or name == "where":
            assert isinstance(node, ast.Call) and name is not None
            func, args = name, list(node.args)
        else:  # kept whole
            seg = ast.get_source_segment(code, node)
            assert seg is not None
            out = dest or next(fresh)
            ops.append((out, "", [seg], "="))
            arrays.add(out)
            return out
        texts = []
        for a in args:
            text = operand(code, a)
            if func != "where" and not _names(a) and isinstance(a, (ast.Constant, ast.BinOp, ast.UnaryOp)):
                text = constants.setdefault(text, f"{prefix}_{len(constants)}")
            texts.append(text)
        out = dest or next(fresh)
        kind = _UFUNCS.get(func, "w")
        ops.append((out, func, texts, kind))
        arrays.add(out)
        return out

    for dest, code in pairs:
        node = ast.parse(code, mode="eval").body
        if is_array(node):
            value(code, node, dest)
            arrays.add(dest)
        else:
            ops.append((dest, "", [code], "="))
    return ops


def _private_rows(
    ops: list[tuple[str, str, list[str], str]], private: dict[str, dict[int, str]], keep: Sequence[str]
) -> dict[str, str]:
    """The names bound to rows of the arrays in ``private`` (arrays the fast form made itself: its copy of
    the points, their squares; ``private[array]``: its rows bound to names before the block, index ->
    name), by ``name = array[i]`` in ``ops`` or before the block, that may be written once they are dead:
    the array is not read whole by the block and each of those rows is bound to that one name and read
    through it only. Name -> "f"."""
    if not private:
        return {}
    uses: dict[str, list[str]] = {}  # a private array -> how each read of it in ops reads it
    for dest, _, args, kind in ops:
        for a in args:
            node = ast.parse(a, mode="eval").body
            for n in _names(node) & set(private):
                row = (kind == "=" and isinstance(node, ast.Subscript) and isinstance(node.value, ast.Name)
                       and isinstance(node.slice, ast.Constant) and type(node.slice.value) is int)
                uses.setdefault(n, []).append(f"{node.slice.value}:{dest}" if row else "whole")  # type: ignore
    out: dict[str, str] = {}
    for array, bound in private.items():
        reads = uses.get(array, [])
        if "whole" in reads:
            continue
        rows = [*(f"{i}:{name}" for i, name in bound.items()), *reads]
        index = [r.split(":")[0] for r in rows]
        for r in rows:
            i, name = r.split(":")
            if index.count(i) == 1 and name not in keep:
                out[name] = "f"
    return out


def _flat_block(
    pairs: list[tuple[str, str]], arrays: set[str], columns: dict[str, str], keep: Sequence[str],
    constants: dict[str, str], prefix: str, private: dict[str, dict[int, str]] | None = None,
) -> list[str]:
    """The assignments ``pairs`` as one numpy call per operation, each result written into a buffer that
    is no longer needed (``out=``; a select by ``numpy.putmask`` into its dead "else" operand) and every
    output component straight into its column ``columns[name]``. Only the storage changes: the same
    operations on the same operands, in the same order for each value. ``private``: arrays the caller
    made for this block alone (see :func:`_private_rows`): their rows are buffers too once dead."""
    ops = _flat_ops(pairs, arrays, constants, prefix)
    reads = [n for _, _, args, _ in ops for a in args for n in _names(ast.parse(a, mode="eval"))]
    made = {dest: i for i, (dest, _, _, kind) in enumerate(ops) if kind in "fb"}
    for j, (dest, _, args, kind) in enumerate(list(ops)):
        # ``S_2 = S_z`` into a column: the operation that makes S_z writes the column itself
        src = args[0]
        if kind == "=" and dest in columns and src in made and reads.count(src) == 1 and src not in keep:
            i = made[src]
            ops[i] = (dest, *ops[i][1:])
            ops[j] = ("", "", [], "skip")
    ops = [op for op in ops if op[3] != "skip"]
    last: dict[str, int] = {}
    for i, (_, _, args, _) in enumerate(ops):
        for a in args:
            for n in _names(ast.parse(a, mode="eval")):
                last[n] = i
    rows = _private_rows(ops, private or {}, keep)
    # name -> kind, for arrays this block allocated (or private rows) and nothing aliases
    bound = {n for p in (private or {}).values() for n in p.values()}
    owned: dict[str, str] = {n: k for n, k in rows.items() if n in bound}
    free: dict[str, list[str]] = {"f": [], "b": []}
    kinds = {a: "f" for a in arrays}  # the inputs are points (or their squares)
    for dest, _, args, kind in ops:
        kinds[dest] = kinds.get(args[1], kinds.get(args[2], "?")) if kind == "w" else kind
    lines = []
    for i, (dest, func, args, kind) in enumerate(ops):
        dead = [a for a in args if a in owned and last.get(a) == i and a not in keep]
        column = columns.get(dest)
        needed = last.get(dest, -1) > i or (dest in keep and not column)
        if kind == "=":
            for n in _names(ast.parse(args[0], mode="eval")):
                owned.pop(n, None)  # aliased (or read by a call kept whole): never reused
            lines.append(f"{column} = {args[0]}" if column else f"{dest} = {args[0]}")
            if column and needed:
                lines.append(f"{dest} = {column}")
            elif not column and dest in rows:
                owned[dest] = rows[dest]  # a private row: a buffer once dead
            continue
        if kind == "w":
            c, a, b = args
            if b in dead and kinds.get(a) == owned[b] == "f" and kinds.get(c) == "b" and not column:
                lines += [f"_putmask({b}, {c}, {a})", f"{dest} = {b}"]
                del owned[b]
                owned[dest] = "f"
            else:
                target = column or dest
                lines.append(f"{target} = _where({', '.join(args)})")
                if column and needed:
                    lines.append(f"{dest} = {column}")
                elif not column and kinds[dest] in free:
                    owned[dest] = kinds[dest]
            for a in dead:
                if a in owned and a != dest:
                    free[owned.pop(a)].append(a)
            continue
        call = f"_{func}({', '.join(args)}"
        reuse = next((a for a in dead if owned[a] == kind), None)
        if column:
            target = column
        elif reuse is not None:
            target = reuse
        elif free[kind]:
            target = free[kind].pop()
        else:
            target = None
        for a in dead:
            if a in owned and a != target:
                free[owned.pop(a)].append(a)
        if target is None:
            lines.append(f"{dest} = {call})")
        elif column:
            lines.append(f"{call}, out={target})" if not needed else f"{dest} = {call}, out={target})")
        else:
            owned.pop(target, None)
            lines.append(f"{dest} = {call}, out={target})")
        if not column:
            owned[dest] = kind
    return lines


#: comparisons whose conjunction over several operands is one comparison of their minimum (maximum)
_BOUND = {"greater_equal": "minimum", "greater": "minimum", "less_equal": "maximum", "less": "maximum"}


def _conjuncts(code: str, node: ast.AST, defs: dict[str, str], used: set[str]) -> list[str]:
    """The operands (as printed) of a tree of ``numpy.logical_and`` in ``code``, through the flags defined
    in ``defs`` (name -> code; those read are recorded in ``used``)."""
    if isinstance(node, ast.Name) and node.id in defs:
        used.add(node.id)
        return _conjuncts(defs[node.id], ast.parse(defs[node.id], mode="eval").body, defs, used)
    if _call_name(node) == "logical_and":
        assert isinstance(node, ast.Call)
        return [c for a in node.args for c in _conjuncts(code, a, defs, used)]
    seg = ast.get_source_segment(code, node)
    assert seg is not None
    return [seg]


def _grouped_guard(lines: list[Line], ok: str) -> list[Line]:
    """The flag ``ok`` with its bounds grouped: ``a >= c and b >= c`` as ``minimum(a, b) >= c`` (``<=``:
    maximum), one comparison and no ``logical_and`` per extra operand. Exact: ``minimum`` propagates a NaN,
    which fails the comparison as it failed the conjunction."""
    by_name = {ln.name: ln for ln in lines}
    if ok not in by_name:
        return lines
    uses = [u for ln in lines for u in ln.uses]
    # the flags only the guard reads: inlined into it
    defs = {ln.name: ln.code for ln in lines if ln.boolean and ln.name != ok and uses.count(ln.name) == 1}
    used: set[str] = set()
    code = by_name[ok].code
    groups: dict[tuple[str, str], list[str]] = {}
    others: list[str] = []
    for c in _conjuncts(code, ast.parse(code, mode="eval").body, defs, used):
        node = ast.parse(c, mode="eval").body
        name = _call_name(node)
        if name in _BOUND and isinstance(node, ast.Call) and len(node.args) == 2 and not _names(node.args[1]):
            bound = ast.get_source_segment(c, node.args[1])
            operand = ast.get_source_segment(c, node.args[0])
            assert bound is not None and operand is not None
            groups.setdefault((name, bound), []).append(operand)
        else:
            others.append(c)
    if all(len(g) == 1 for g in groups.values()):
        return lines
    tests = []
    for (name, bound), operands in groups.items():
        value = operands[-1]
        for o in reversed(operands[:-1]):
            value = f"numpy.{_BOUND[name]}({o}, {value})"
        tests.append(f"numpy.{name}({value}, {bound})")
    tests += others
    parts = [Line(f"{ok}_{i}", t, True, _reads(t)) for i, t in enumerate(tests[:-1])]
    last = tests[-1]
    for part in reversed(parts):
        last = f"numpy.logical_and({part.name}, {last})"
    new = Line(ok, last, True, _reads(last))
    out = []
    for ln in lines:
        if ln.name == ok:
            out += [*parts, new]
        elif ln.name not in used:
            out.append(ln)
    return out


def _squares_at_once(
    lines: list[Line], point: str, components: Sequence[str]
) -> tuple[list[str], list[Line]]:
    """``numpy.square(x)`` of two or more point components as columns of one ``numpy.square`` of the
    points (the same products; one call instead of one per component)."""
    squared = [c for c in components if any(f"numpy.square({c})" in ln.code for ln in lines)]
    if len(squared) < 2:
        return [], lines
    name = f"{point}_squared"
    out = []
    for ln in lines:
        code = ln.code
        for i, c in enumerate(components):
            code = re.sub(rf"numpy\.square\({c}\)", f"{name}[{i}]", code)
        out.append(Line(ln.name, code, ln.boolean, _reads(code)))
    return [f"{name} = numpy.square({point})"], out


def _condition(indent: str, line: str) -> list[str]:
    """``if not (a and b ...):`` on one line, or one conjunct per line when it is too long."""
    if len(indent) + len(line) <= WIDTH:
        return [f"{indent}{line}"]
    head, cond = line[: line.index("(") + 1], line[line.index("(") + 1 : -2]
    parts, depth, start = [], 0, 0
    for i, ch in enumerate(cond):
        depth += {"(": 1, ")": -1}.get(ch, 0)
        if depth == 0 and cond.startswith(" and ", i):
            parts.append(cond[start:i])
            start = i + len(" and ")
    parts.append(cond[start:])
    body = [f"{indent}    {parts[0]}", *[f"{indent}    and {p}" for p in parts[1:]]]
    return [f"{indent}{head}", *body, f"{indent}):"]


def _fast_driver(lw: Lowered, printer: NumpyPrinter) -> list[str]:
    """The public function of a spec with a fast form: chunks of points through ``_<name>_fast``, the
    points it leaves through ``_<name>_careful``."""
    s, fast = lw.spec, lw.fast
    assert s.point is not None and fast is not None
    ind, pt = "    ", s.point
    d = len(pt.symbols)
    params = [p.name for p in s.params]
    out = [f"{ind}flat = {pt.name} if {pt.name}.ndim == 2 else {pt.name}.reshape(-1, {d})",
           f"{ind}count = flat.shape[0]"]
    out += [f"{ind}{o.name} = numpy.empty((count, {o.width}))" for o in s.outputs]
    first, others = s.masks[0], s.masks[1:]
    # masks that are not returned by default are copied and merged only when asked for
    asked = [mk for mk in others if s.returned_masks is not None and mk not in s.returned_masks]
    args = [*params, "flat", *[o.name for o in s.outputs]]
    chunk_args = [*params, "flat[part]", *[f"{o.name}[part]" for o in s.outputs]]
    out += [f"{ind}# the fast form needs these parameters",
            *_condition(ind, f"if not ({python_condition(fast.param_guard)}):"),
            f"{ind}    {first} = numpy.zeros(count, dtype=bool)",
            f"{ind}elif count <= _CHUNK:"]
    out += _call(ind + "    ", f"{first} = _{s.name}_fast", args)
    out += [f"{ind}else:", f"{ind}    {first} = numpy.empty(count, dtype=bool)",
            f"{ind}    for start in range(0, count, _CHUNK):",
            f"{ind}        part = slice(start, start + _CHUNK)"]
    out += _call(ind + "        ", f"{first}[part] = _{s.name}_fast", chunk_args)
    copies = [f"{mk} = {first}.copy()  # the fast form: every output where it stands" for mk in others]
    out += [f"{ind}{c}" for c, mk in zip(copies, others, strict=True) if mk not in asked]
    if asked:
        out += [f"{ind}if return_masks:", *[f"{ind}    {c}" for c, mk in zip(copies, others, strict=True)
                                            if mk in asked]]
    # count_nonzero: a third of the cost of .all() on a thousand flags
    out += [f"{ind}if _count_nonzero({s.masks[0]}) != count:",
            f"{ind}    rest = numpy.flatnonzero(~{s.masks[0]})"]
    got = [f"{o.name}[rest]" for o in s.outputs] + [f"{mk}_rest" if mk in asked else f"{mk}[rest]"
                                                    for mk in s.masks]
    out += [f"{ind}    ({', '.join(got)}) = (",
            f"{ind}        _{s.name}_careful({', '.join(params)}, flat[rest])", f"{ind}    )"]
    if asked:
        out += [f"{ind}    if return_masks:", *[f"{ind}        {mk}[rest] = {mk}_rest" for mk in asked]]
    flat_shapes = all(o.shape is None or len(o.shape) == 1 for o in s.outputs)
    # points of shape (n, d) need no reshape unless an output is a matrix
    rs = ind + "    " if flat_shapes else ind
    if flat_shapes:
        out.append(f"{ind}if {pt.name}.ndim != 2:")
    out.append(f"{rs}shape = {pt.name}.shape[:-1]")
    for o in s.outputs:
        dims = ", ".join(map(str, o.shape or (o.width,)))
        out.append(f"{rs}{o.name} = {o.name}.reshape((*shape, {dims}))")
    out += [f"{rs}{mk} = {mk}.reshape(shape)" for mk in s.masks if mk not in asked]
    if asked:
        out += [f"{rs}if return_masks:", *[f"{rs}    {mk} = {mk}.reshape(shape)" for mk in asked]]
    out += _returns(lw, ind)
    return out


def _fast_functions(lw: Lowered, printer: NumpyPrinter) -> list[str]:
    """``_<name>_fast`` (the branch-free form on a chunk) and ``_<name>_careful`` (the careful form)."""
    s, fast = lw.spec, lw.fast
    assert s.point is not None and fast is not None
    ind, pt = "    ", s.point
    params = [f"{p.name}: float" for p in s.params]
    outs = [f"{o.name}: NDArray[numpy.float64]" for o in s.outputs]
    pts = f"{pt.name}: NDArray[numpy.float64]"
    # a decorator, not a with-block: half the cost per call (a call per chunk)
    out = ["", "", '@numpy.errstate(all="ignore")  # the guard below rejects what over- or underflows',
           f"def _{s.name}_fast(", *[f"{ind}{a}," for a in [*params, pts, *outs]],
           ") -> NDArray[numpy.bool_]:",
           f'{ind}"""The batch fast form of {s.name} on a chunk of points: writes every output and',
           f'{ind}returns where the values stand (elsewhere the careful form decides). See {s.name}."""']
    # the components as contiguous rows of one transposed copy: every later operation reads them at unit
    # stride (a column of the points is read at a stride of d values, which costs more than the copy)
    out += [f"{ind}{pt.name}_t = {pt.name}.T.copy()"]
    out += [f"{ind}{n} = {pt.name}_t[{i}]" for i, n in enumerate(pt.names)]
    column = {c: f"{o.name}[:, {j}]" for o in s.outputs for j, c in enumerate(lw.components[o.name])}
    names = [p.name for p in s.params]
    head: list[str] = []
    constants: dict[str, str] = {}

    def transform(lines: list[Line]) -> list[Line]:
        squares, lines = _squares_at_once(_grouped_guard(lines, fast.ok), f"{pt.name}_t", pt.names)
        head[:] = squares
        return lines

    flag_is_array: list[bool] = []

    def finish(pairs: list[tuple[str, str]], scalar: set[str]) -> list[str]:
        arrays = {*pt.names, f"{pt.name}_t", f"{pt.name}_t_squared"}
        # the copy of the points and their squares are this form's own: their rows are buffers once dead
        private = {f"{pt.name}_t": dict(enumerate(pt.names)), f"{pt.name}_t_squared": {}}
        lines = _flat_block(pairs, arrays, column, [n for n, _ in fast.targets], constants,
                            f"_{s.name.upper()}_BOUND", private)
        flag_is_array.append(any(ln.startswith(f"{fast.ok} = _") for ln in lines))
        return lines

    # the room of the former with-block (the same lines, so the same cuts as before)
    body = _decided_block(printer.with_scalars(names), fast.locals, fast.targets, names, _room(ind + "    "),
                          ind, transform=transform, finish=finish)
    out += [f"{ind}{h}" for h in head] + body
    # numpy scalars, made once: a Python number is converted on every call
    bounds = [f"{name} = numpy.array({literal}, dtype=numpy.float64)" for literal, name in constants.items()]
    out = out[:2] + (bounds + ["", ""] if bounds else []) + out[2:]
    if not all(flag_is_array):  # a parameter decided in Python left a flag that is not per point
        out += [f"{ind}if not isinstance({fast.ok}, numpy.ndarray):",
                f"{ind}    return numpy.full({pt.name}.shape[0], bool({fast.ok}))"]
    out += [f"{ind}return {fast.ok}"]
    rtypes = ["NDArray[numpy.float64]"] * len(s.outputs) + ["NDArray[numpy.bool_]"] * len(s.masks)
    out += ["", "", f"def _{s.name}_careful(", *[f"{ind}{a}," for a in [*params, pts]],
            f") -> tuple[{', '.join(rtypes)}]:",
            f'{ind}"""{s.name} by the careful form on points of shape (n, {len(pt.symbols)})."""']
    out += _careful_body(lw, printer, ind)
    # the driver stores rows of o.width components: an output of shape (3, 3) is returned flat (a view)
    rows = [f"{o.name}.reshape(-1, {o.width})" if o.shape is not None and len(o.shape) > 1 else o.name
            for o in s.outputs]
    out += [f"{ind}return {', '.join(rows + list(s.masks))}"]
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
        if lw.fast is not None:
            bodies += _fast_functions(lw, printer)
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
        "from typing import Any",
        "",
        "import numpy",
        "from numpy.typing import ArrayLike, NDArray",
        "",
        *_all(functions),
    ]
    return "\n".join(head) + "\n" + HELPERS.rstrip("\n") + "\n" + "\n".join(bodies) + "\n"
