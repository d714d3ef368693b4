"""Emit ``catadioptric.h`` and ``catadioptric.c`` (C99, no allocation, no globals).

Per function ``f`` with a point input: ``cat_f`` (one point, returns a status, writes through pointers) and
``cat_f_batch`` (n points, a per-point ``unsigned char`` mask, returns the status of the parameters); a
function of the parameters only has ``cat_f`` alone. The mathematics is printed by
:class:`codegen.printing.CPrinter` after ``sympy.cse``, the prototypes from ``sympy.codegen.ast`` nodes
(:func:`prototype`); this module writes the frame around them (parameter checks, finiteness tests, NaN
fill) and prints each function's :class:`codegen.docs.FunctionDoc` as its comment (:func:`doc_comment`).
"""

from __future__ import annotations

import textwrap
from collections.abc import Callable

import sympy as sp
from sympy.codegen.ast import FunctionPrototype, Pointer, Type, Variable, float64, intc, value_const

from .docs import FunctionDoc
from .lowering import Lowered
from .printing import WIDTH, Array, CPrinter, FastCPrinter, Line, block, wide_block
from .spec import code_symbol

STATUS = (
    ("CAT_OK", 0, "success: every output of the call (or of the point) is finite"),
    ("CAT_INVALID_PARAMETERS", 1, "a parameter is NaN or infinite or outside its range (see each function); "
     "nothing is computed: every output is NaN and every validity flag 0"),
    ("CAT_NO_FINITE_IMAGE", 2, "the point has no finite image (a denominator vanishes, e.g. l r - z = 0, "
     "or X = 0) or a result overflows: the outputs concerned are NaN"),
    ("CAT_NONFINITE_INPUT", 3, "the point input contains a NaN or an infinity: every output of the point is "
     "NaN and every validity flag 0"),
    ("CAT_DEGENERATE", 4, "a fit over a set of points (cat_parabolic_calibration): the data determine no "
     "finite real solution (see the function); the outputs are NaN"),
)
BEGIN, END = "/* BEGIN DECLARATIONS */", "/* END DECLARATIONS */"


def _comment(paragraphs: list[str], indent: str = "") -> list[str]:
    """A block comment; each paragraph is wrapped, items (leading two spaces) get a hanging indent."""
    out = [f"{indent}/*"]
    for para in paragraphs:
        item = para.startswith("  ")
        lines = textwrap.wrap(para.strip(), WIDTH - len(indent) - 3, initial_indent="  " if item else "",
                              subsequent_indent="      " if item else "", break_long_words=False,
                              break_on_hyphens=False)
        out += [f"{indent} * {text}".rstrip() for text in lines] or [f"{indent} *"]
    out.append(f"{indent} */")
    return out


# -- signatures ----------------------------------------------------------------------------------------

SIZE, FLAG = Type("size_t"), Type("unsigned char")


def point_count(point: str | None) -> str:
    """The batch functions' point count: ``n``, or ``count`` where the point input itself is named ``n``."""
    return "count" if point == "n" else "n"


def count_name(lw: Lowered) -> str:
    return point_count(None if lw.spec.point is None else lw.spec.point.name)


def _real(name: str) -> Variable:
    """``double name``."""
    return Variable(sp.Symbol(name), type=float64)


def _reals(name: str, size: int | None = None, const: bool = False) -> Pointer:
    """``double *name``, or ``double name[size]`` (an :class:`~codegen.printing.Array`); ``const`` for an
    input."""
    attrs = {value_const} if const else set()
    if size is None:
        return Pointer(sp.Symbol(name), type=float64, attrs=attrs)
    return Array(sp.Symbol(name), type=float64, size=size, attrs=attrs)


def _flags(names: tuple[str, ...]) -> list[Variable]:
    """``unsigned char *mask`` for each validity mask."""
    return [Pointer(sp.Symbol(mk), type=FLAG) for mk in names]


def prototype(lw: Lowered, batch: bool = False) -> FunctionPrototype:
    """``int cat_f(...)`` (``cat_f_batch`` with ``batch``): parameters, the point input, outputs, flags.

    A scalar function writes a vector output through ``double name[size]``, a scalar one through
    ``double *name``; a batch function (and a fit) reads and writes whole arrays through pointers.
    """
    s, pt = lw.spec, lw.spec.point
    args: list[Variable] = [_real(p.name) for p in s.params]
    if s.reduction is not None and pt is not None:
        args += [Variable(sp.Symbol("count"), type=SIZE), _reals(pt.name, const=True)]
        args += [_reals(o.name, o.size) for o in s.outputs]
        return FunctionPrototype(intc, f"cat_{s.name}", args)
    if pt is not None and batch:
        args += [Variable(sp.Symbol(count_name(lw)), type=SIZE), _reals(pt.name, const=True)]
    elif pt is not None:
        args.append(_reals(pt.name, len(pt.symbols), const=True))
    args += [_reals(o.name, None if batch else o.size) for o in s.outputs]
    if pt is not None:
        args += _flags(s.masks if batch else s.masks[1:])
    return FunctionPrototype(intc, f"cat_{s.name}_batch" if batch else f"cat_{s.name}", args)


def signature(lw: Lowered, batch: bool = False) -> str:
    """The printed :func:`prototype`."""
    return CPrinter().doprint(prototype(lw, batch))


def _kernel_signature(lw: Lowered) -> str:
    """The careful kernel of one point (``static``): every output a pointer, the secondary flags."""
    s = lw.spec
    assert s.point is not None
    args = [_real(p.name) for p in s.params] + [_reals(s.point.name, const=True)]
    args += [_reals(o.name) for o in s.outputs] + _flags(s.masks[1:])
    return "static " + CPrinter().doprint(FunctionPrototype(intc, f"cat_{s.name}_point", args))


def _room(indent: int) -> Callable[[str], int]:
    """For :func:`codegen.printing.block`: the characters left for the expression of ``const double name
    = ...;`` indented by ``indent``."""
    return lambda name: WIDTH - indent - len(name) - 17


# -- documentation: a printer of codegen.docs.FunctionDoc ---------------------------------------------------


def _claims(doc: FunctionDoc) -> list[str]:
    return ["Claims it rests on (each runs to \"holds\" before emission):",
            *[f"  {c.id} ({c.where})" for c in doc.claims]]


def _proofs(doc: FunctionDoc) -> list[str]:
    return [f"Emitted forms, proved with {doc.decided_by} before emission:",
            *[f"  {line}" for line in doc.proofs]]


def _fit_comment(doc: FunctionDoc) -> list[str]:
    pt, fit = doc.point, doc.fit
    assert pt is not None and fit is not None
    d = pt.dim
    paras = [f"cat_{doc.name} -- {doc.summary}.", "", doc.description, ""]
    paras.append(f"  count: number of {pt.name} (at least {fit.min_count}); {pt.name}: count*{d} doubles, "
                 f"item i = ({', '.join(pt.components)}) at {pt.name}[{d}*i + 0..{d - 1}]")
    for o in doc.outputs:
        shape = "" if o.size is None else f" ({o.size} doubles)"
        paras.append(f"  {o.name}: out, {o.doc}{shape}")
    invalid = "".join(f", or a {pt.name[:-1] if pt.name.endswith('s') else pt.name} fails \"{c}\""
                      for c in fit.point_checks)
    paras += ["", f"Returns CAT_INVALID_PARAMETERS if count < {fit.min_count}{invalid}; CAT_NONFINITE_INPUT "
                  f"if an input is NaN or inf; CAT_DEGENERATE if {fit.failure}, or if a result overflows; "
                  "else CAT_OK. On failure every output is NaN.", ""]
    if fit.note:
        paras += ["Tolerances: " + fit.note, ""]
    return _comment(paras + _claims(doc) + _proofs(doc))


def doc_comment(doc: FunctionDoc, batch: bool = False, stack: str = "") -> list[str]:
    """The block comment of ``cat_f`` (or ``cat_f_batch``) in the header; ``stack``: how the batch fast
    form works through the points and what it keeps on the stack (:func:`_fast_stack`)."""
    if doc.fit is not None:
        return _fit_comment(doc)
    name = f"cat_{doc.name}_batch" if batch else f"cat_{doc.name}"
    pt, primary = doc.point, doc.primary.name
    cnt = point_count(None if pt is None else pt.name)
    paras = [f"{name} -- {doc.summary}.", "", doc.description, ""]
    paras += [f"  {a.name}: {a.doc}" for a in doc.params]
    if pt is not None:
        if batch:
            d = pt.dim
            paras.append(f"  {cnt}: number of points; {pt.name}: {cnt}*{d} doubles, point i = "
                         f"({', '.join(pt.components)}) at {pt.name}[{d}*i + 0..{d - 1}]")
        else:
            paras.append(f"  {pt.name}: {pt.doc}, {pt.dim} doubles")
    for o in doc.outputs:
        shape = "" if o.size is None else (f" ({cnt}*{o.size} doubles)" if batch else f" ({o.size} doubles)")
        secondary = pt is not None and (batch or o.mask != primary)
        flag = f"; its validity is {o.mask}" if secondary else ""
        paras.append(f"  {o.name}: out, {o.doc}{shape}{flag}")
    if pt is not None:
        for mk in doc.masks if batch else doc.masks[1:]:
            outs = ", ".join(mk.outputs)
            what = f"{cnt} flags, one per point" if batch else "out flag"
            paras.append(f"  {mk.name}: {what}: 1 where {outs} is finite and valid, else 0 (and {outs} NaN)")
    paras.append("")
    checks = "; ".join(doc.checks)
    params = ", ".join(a.name for a in doc.params) + (" are" if len(doc.params) > 1 else " is")
    if batch:
        paras.append(f"Returns CAT_INVALID_PARAMETERS (all outputs NaN, all flags 0) unless {params} "
                     f"finite and: {checks}; otherwise CAT_OK, with each point's status in {primary}.")
    elif pt is not None:
        why = "; ".join(doc.point_conditions) + (", " if doc.point_conditions else "")
        paras.append(f"Returns CAT_INVALID_PARAMETERS unless {params} finite and: {checks}; "
                     f"CAT_NONFINITE_INPUT if {pt.name} has a NaN or inf; CAT_NO_FINITE_IMAGE if "
                     f"{doc.outputs[0].name} is not finite or not valid ({why}a vanishing denominator, an "
                     "overflow); else CAT_OK. Outputs are NaN exactly where they are reported invalid.")
    else:
        paras.append(f"Returns CAT_INVALID_PARAMETERS unless {params} finite and: {checks}; "
                     "CAT_NO_FINITE_IMAGE if a result overflows; else CAT_OK. On failure the outputs are "
                     "NaN.")
    paras += ["", *_claims(doc)]
    if batch:
        paras += [f"The batch form of cat_{doc.name}; the proofs of the emitted forms are listed there."]
        if doc.fast:
            paras += ["", f"Where the guard of the batch fast form holds (see cat_{doc.name}), points are "
                      "computed by that vectorised form, as by the scalar function and the numpy module: the "
                      f"three agree bit for bit, values and validity flags. {stack}"]
        return _comment(paras)
    paras += _proofs(doc)
    if doc.fast:
        paras += ["Where the guard of the batch fast form holds (see Numerics), this function computes the "
                  f"point by that form too: cat_{doc.name}, cat_{doc.name}_batch and the numpy function "
                  "agree bit for bit, values and validity flags; elsewhere all three use the careful form."]
    if doc.numerics:
        paras += ["Numerics:"] + [f"  {n}" for n in doc.numerics]
    return _comment(paras)


def short_comment(doc: FunctionDoc, batch: bool = False) -> list[str]:
    """The one-paragraph comment above a definition in the source (the header has the full one)."""
    name = f"cat_{doc.name}_batch" if batch else f"cat_{doc.name}"
    claims = ", ".join(c.id for c in doc.claims)
    return _comment([f"{name} -- {doc.summary}. Documented in catadioptric.h. Claims: {claims}."])


def _fast_stack(lw: Lowered) -> str:
    """How the batch fast form works through the points, and the stack it keeps (a sentence)."""
    if _direct(lw):  # the flags of one chunk
        return (f"It works in chunks of {CHUNK_POINTS} points and keeps the flags of one chunk on the stack "
                f"({CHUNK_POINTS * 8 // 1024} KiB).")
    if _vertical(lw):  # one array per point component and per output component
        assert lw.spec.point is not None
        arrays = len(lw.spec.point.symbols)
        return (f"It works in chunks of {SOA_POINTS} points, one array per point component on the stack "
                f"({arrays * SOA_POINTS * 8} bytes).")
    return (f"It works in chunks of {CHUNK_POINTS} points and keeps the factors of two chunks on the stack "
            f"({len(_fast_parts(lw)[2]) * 2 * CHUNK_POINTS * 8 // 1024} KiB).")


# -- bodies ------------------------------------------------------------------------------------------


def _nan_fill(lw: Lowered, index: str | None = None, masks: tuple[str, ...] = ()) -> list[str]:
    out = []
    for o in lw.spec.outputs:
        if o.size is None:
            out.append(f"*{o.name} = NAN;" if index is None else f"{o.name}[{index}] = NAN;")
        else:
            for i in range(o.size):
                at = f"{i}" if index is None else f"{o.size} * {index} + {i}"
                out.append(f"{o.name}[{at}] = NAN;")
    for mk in masks:
        out.append(f"*{mk} = 0;" if index is None else f"{mk}[{index}] = 0;")
    return out


def _check_function(lw: Lowered, printer: CPrinter) -> list[str]:
    s = lw.spec
    check = FunctionPrototype(intc, f"cat_{s.name}_check", [_real(p.name) for p in s.params])
    finite = " && ".join(f"isfinite({p.name})" for p in s.params)
    body = ["static " + printer.doprint(check), "{",
            f"    if (!({finite})) return CAT_INVALID_PARAMETERS;"]
    for cond, msg in lw.checks:
        body.append(f"    if (!({printer.doprint(cond)})) return CAT_INVALID_PARAMETERS; /* {msg} */")
    return [*body, "    return CAT_OK;", "}"]


def _compute(lw: Lowered, printer: CPrinter, indent: str) -> list[str]:
    if lw.spec.wide:
        lines = wide_block(printer, "c", lw.locals, lw.targets, _room(len(indent) + 2))
    else:
        lines = block(printer, lw.locals, lw.targets, _room(len(indent)))
    kind = lambda ln: "cat_wide" if ln.wide else "int" if ln.boolean else "double"  # noqa: E731
    return [f"{indent}const {kind(ln)} {ln.name} = {ln.code};" for ln in lines]


def _finite(names: tuple[str, ...]) -> str:
    return " && ".join(f"isfinite({n})" for n in names)


def _write_group(lw: Lowered, mask: str, ok: str, indent: str) -> list[str]:
    out = []
    for o in lw.spec.outputs_of(mask):
        comps = lw.components[o.name]
        if o.size is None:
            out.append(f"{indent}*{o.name} = {ok} ? {comps[0]} : NAN;")
        else:
            out += [f"{indent}{o.name}[{i}] = {ok} ? {c} : NAN;" for i, c in enumerate(comps)]
    return out


def _ok_line(lw: Lowered, mask: str, indent: str) -> str:
    comps = tuple(c for o in lw.spec.outputs_of(mask) for c in lw.components[o.name])
    return f"{indent}const int ok_{mask} = {lw.conditions[mask]} && {_finite(comps)};"


def _point_functions(lw: Lowered, printer: CPrinter) -> list[str]:
    s = lw.spec
    assert s.point is not None
    pt, masks = s.point, s.masks
    params = [p.name for p in s.params]
    out = [_kernel_signature(lw), "{"]
    out += [f"    (void){n};" for n in lw.unused_params]
    out += [f"    const double {n} = {pt.name}[{i}];" for i, n in enumerate(pt.names)]
    out += [f"    if (!({_finite(pt.names)})) {{"]
    out += [f"        {ln}" for ln in _nan_fill(lw, masks=masks[1:])]
    out += ["        return CAT_NONFINITE_INPUT;", "    }", "    {"]
    out += _compute(lw, printer, "        ")
    for mk in masks:
        out.append(_ok_line(lw, mk, "        "))
    for mk in masks:
        out += _write_group(lw, mk, f"ok_{mk}", "        ")
    out += [f"        *{mk} = (unsigned char)ok_{mk};" for mk in masks[1:]]
    out += [f"        return ok_{masks[0]} ? CAT_OK : CAT_NO_FINITE_IMAGE;", "    }", "}", ""]

    call = ", ".join(params + [pt.name] + [o.name for o in s.outputs] + list(masks[1:]))
    out += short_comment(lw.doc) + [signature(lw), "{",
                                          f"    const int status = cat_{s.name}_check({', '.join(params)});",
                                          "    if (status != CAT_OK) {"]
    out += [f"        {ln}" for ln in _nan_fill(lw, masks=masks[1:])]
    out += ["        return status;", "    }"]
    out += _fast_scalar(lw) if lw.fast is not None else []
    out += [f"    return cat_{s.name}_point({call});", "}", ""]

    if lw.fast is not None:
        return out + _fast_batch(lw, printer)
    out += short_comment(lw.doc, batch=True) + [signature(lw, batch=True), "{",
                                   f"    const int status = cat_{s.name}_check({', '.join(params)});",
                                   "    size_t i;", f"    for (i = 0; i < {count_name(lw)}; ++i) {{",
                                   "        if (status != CAT_OK) {"]
    out += [f"            {ln}" for ln in _nan_fill(lw, index="i", masks=masks)]
    out += ["        } else {", f"            {_kernel_call(lw, 'i')}", "        }", "    }",
            "    return status;", "}"]
    return out


def _kernel_call(lw: Lowered, i: str) -> str:
    """Point ``i`` of a batch through the careful kernel ``cat_<name>_point``: outputs, secondary flags,
    and the first flag from its status."""
    s = lw.spec
    assert s.point is not None
    args = [p.name for p in s.params] + [f"&{s.point.name}[{len(s.point.symbols)} * {i}]"]
    args += [f"&{o.name}[{o.width} * {i}]" for o in s.outputs] + [f"&{mk}[{i}]" for mk in s.masks[1:]]
    return f"{s.masks[0]}[{i}] = (unsigned char)(cat_{s.name}_point({', '.join(args)}) == CAT_OK);"


CHUNK = "CAT_BATCH_CHUNK"
CHUNK_POINTS = 256

#: codegen.devices.ScaledProduct: a t/(d_1 d_2) from the scaled component a/d_1/d_2 where that is normal
SCALED_PRODUCT_HELPER = [
    "/* a t/(d1 d2) for a component a of a scaled input (codegen.devices.ScaledProduct): (a/d1/d2) t where",
    " * a/d1 and a/d1/d2 are normal (or a = 0), else a ((t/d2)/d1), which keeps the digits of a component",
    " * far below the largest one. */",
    "static double cat_scaled_product(double a, double t, double d1, double d2)",
    "{",
    "    const double scaled1 = a/d1;",
    "    const double scaled = scaled1/d2;",
    "    const int normal = fabs(scaled1) >= 0x1p-1022 && fabs(scaled) >= 0x1p-1022;",
    "    return (a == 0 || normal) ? scaled*t : a*((t/d2)/d1);",
    "}",
    "",
]

#: codegen.devices.PowerOfTwo: the power of two at or below |v|, exactly (frexp, as numpy's _power_of_two)
POWER_OF_TWO_HELPER = [
    "/* 2^(e - 1) for v = f 2^e, 1/2 <= |f| < 1 (codegen.devices.PowerOfTwo): the power of two at or below",
    " * |v|, exactly, subnormal v included (frexp and ldexp are exact; log2 is not) */",
    "static double cat_power_of_two(double v)",
    "{",
    "    int e;",
    "    (void)frexp(v, &e);",
    "    return ldexp(1.0, e - 1);",
    "}",
    "",
]
#: extended-exponent arithmetic (codegen.spec.FunctionSpec.wide; numpy's _w helpers do the same operations)
WIDE_HELPER = [
    "/* Extended-exponent values (codegen.printing.WidePrinter): v = m 2^e with m = 0 or 1/2 <= |m| < 1",
    " * (or m non-finite) and e an int. A product, quotient, sum, square root or hypot of two of them rounds",
    " * once, as the double operation would with an unbounded exponent (their mantissas are scaled by powers",
    " * of two only); nothing overflows or underflows until cat_w_value rounds the result to a double.",
    " * Inline: a function need not use every one. */",
    "typedef struct {",
    "    double m;",
    "    int e;",
    "} cat_wide;",
    "",
    "static inline cat_wide cat_w(double v)",
    "{",
    "    cat_wide r;",
    "    r.m = frexp(v, &r.e);",
    "    return r;",
    "}",
    "",
    "static inline cat_wide cat_w_norm(double m, int e)",
    "{",
    "    int k;",
    "    cat_wide r;",
    "    r.m = frexp(m, &k);",
    "    r.e = e + k;",
    "    return r;",
    "}",
    "",
    "static inline double cat_w_value(cat_wide a) { return ldexp(a.m, a.e); }",
    "static inline cat_wide cat_w_mul(cat_wide a, cat_wide b) { return cat_w_norm(a.m*b.m, a.e + b.e); }",
    "static inline cat_wide cat_w_div(cat_wide a, cat_wide b) { return cat_w_norm(a.m/b.m, a.e - b.e); }",
    "static inline cat_wide cat_w_neg(cat_wide a) { a.m = -a.m; return a; }",
    "static inline cat_wide cat_w_abs(cat_wide a) { a.m = fabs(a.m); return a; }",
    "",
    "static inline cat_wide cat_w_add(cat_wide a, cat_wide b)",
    "{",
    "    int e;",
    "    if (a.m == 0) return b;",
    "    if (b.m == 0) return a;",
    "    e = a.e > b.e ? a.e : b.e;",
    "    return cat_w_norm(ldexp(a.m, a.e - e) + ldexp(b.m, b.e - e), e);",
    "}",
    "",
    "static inline cat_wide cat_w_sqrt(cat_wide a)",
    "{",
    "    const int odd = a.e % 2 != 0;",
    "    return cat_w_norm(sqrt(odd ? 2*a.m : a.m), (a.e - odd)/2);",
    "}",
    "",
    "static inline cat_wide cat_w_hypot(cat_wide a, cat_wide b)",
    "{",
    "    int e;",
    "    if (a.m == 0) return cat_w_abs(b);",
    "    if (b.m == 0) return cat_w_abs(a);",
    "    e = a.e > b.e ? a.e : b.e;",
    "    return cat_w_norm(hypot(ldexp(a.m, a.e - e), ldexp(b.m, b.e - e)), e);",
    "}",
    "",
]
#: (what a body calls, the helper that defines it), in the order they are printed
HELPERS = (("cat_scaled_product(", SCALED_PRODUCT_HELPER), ("cat_power_of_two(", POWER_OF_TWO_HELPER),
           ("cat_w(", WIDE_HELPER))


#: indentation level of a statement in the pipelined loop bodies (each part in its own block)
_FAST_DEPTH = 6


def _fast_parts(lw: Lowered) -> tuple[list[Line], list[Line], list[str]]:
    """The fast form's statements, those computing output components (from the point and per-point
    factors), and the factors those read (kept per chunk, so one loop can write the last chunk's outputs)."""
    s, fast = lw.spec, lw.fast
    assert s.point is not None and fast is not None
    body = block(FastCPrinter(), fast.locals, fast.targets, _room(4 * _FAST_DEPTH))
    comp = {c for o in s.outputs for c in lw.components[o.name]}
    final = [ln for ln in body if ln.name in comp]
    point_or_param = set(s.point.names) | {p.name for p in s.params}
    return body, final, sorted(set().union(*[ln.uses for ln in final]) - point_or_param)


def _fast_scalar(lw: Lowered) -> list[str]:
    """In the scalar function: the batch fast form for the one point, where its guard holds (the same
    operations as the vectorised loop, so the same bits and flags as the batch and numpy); else the careful
    kernel decides."""
    s, fast = lw.spec, lw.fast
    assert s.point is not None and fast is not None
    pt = s.point
    body, _, _ = _fast_parts(lw)
    code: Code = [
        f"if ({FastCPrinter().doprint(fast.param_guard)}) {{ /* the batch fast form where its guard holds */",
        [f"const double {nm} = {pt.name}[{j}];" for j, nm in enumerate(pt.names)]
        + [f"const {'int' if ln.boolean else 'double'} {ln.name} = {ln.code};" for ln in body]
        + [f"if ({fast.ok}) {{",
           [f"{o.name}[{j}] = {c};" for o in s.outputs for j, c in enumerate(lw.components[o.name])]
           + [f"*{mk} = 1;" for mk in s.masks[1:]] + ["return CAT_OK;"],
           "}"],
        "}",
    ]
    return _nested(code, 1)


def _flags_pass(lw: Lowered, count: str) -> Code:
    """The flags of the ``count`` points from ``p0`` whose fast-form flags are ``okp``: 1 where the fast
    values stand, else the careful kernel recomputes the point."""
    masks = lw.spec.masks
    return ["/* every flag 1: all equal to the first (one memcmp), and the first is 1 */",
            f"if (okp[0] != 0 && memcmp(okp, okp + 1, ({count} - 1) * sizeof okp[0]) == 0) {{",
            [f"memset({mk} + p0, 1, {count});" for mk in masks],
            "} else {",
            [f"for (i = 0; i < {count}; ++i) {{",
             ["const size_t j = p0 + i;", "if (okp[i] != 0) {", [f"{mk}[j] = 1;" for mk in masks],
              "} else {", [_kernel_call(lw, "j")], "}"],
             "}"],
            "}"]


def _guard_lines(lw: Lowered) -> list[Line]:
    """The statements of the fast form that its flag ``fast_ok`` reads (the guard alone, no output)."""
    assert lw.fast is not None
    body, _, _ = _fast_parts(lw)
    needed, kept = {lw.fast.ok}, []
    for ln in reversed(body):
        if ln.name in needed:
            kept.append(ln)
            needed |= ln.uses
    return kept[::-1]


def _guard_pass(lw: Lowered, count: str) -> Code:
    """The flags of the ``count`` points from ``p0`` of a chunk the fast form has written: all 1 unless
    ``bad_last`` says a point fails the guard; then the guard is evaluated again point by point (the same
    operations as in the vectorised loop: the same flag) and the careful kernel recomputes the points that
    fail it."""
    s = lw.spec
    assert s.point is not None and lw.fast is not None
    pt, masks, d = s.point, s.masks, len(s.point.symbols)
    guard = [f"const double {nm} = {pt.name}[{d} * j + {k}];" for k, nm in enumerate(pt.names)]
    guard += [f"const {'int' if ln.boolean else 'double'} {ln.name} = {ln.code};" for ln in _guard_lines(lw)]
    return ["if (!bad_last) {", [f"memset({mk} + p0, 1, {count});" for mk in masks],
            "} else {",
            [f"for (i = 0; i < {count}; ++i) {{",
             ["const size_t j = p0 + i;", "{",
              [*guard, f"if ({lw.fast.ok}) {{", [f"{mk}[j] = 1;" for mk in masks],
               "} else {", [_kernel_call(lw, "j")], "}"],
              "}"],
             "}"],
            "}"]


def _direct(lw: Lowered) -> bool:
    """Whether the batch fast form stores its outputs in place, in one loop per chunk (not pipelined): where
    an output has more than 4 components (C_n: 9). gcc vectorises a loop over points only for interleaved
    store groups of a power of two or 3 components; a loop that carries a store group of 9 stays scalar, and
    the pipelined loop with it (measured: 1.6 times a copy of the bytes of line_image_conic, against 1.2
    for the direct loop, whose point arithmetic gcc vectorises within the point)."""
    fast = lw.spec.fast
    return any(o.width > 4 for o in lw.spec.outputs) and not (fast is not None and fast.blend)


def _vertical(lw: Lowered) -> bool:
    """Whether the batch fast form computes from arrays of one point component each
    (:func:`_fast_batch_soa`): where every output has 1 to 4 components, store groups that gcc interleaves
    with vector shuffles in the loop. (The pipelined form, one loop computing the factors of a chunk and
    writing the outputs of the last one from the interleaved points, reads the stride-3 points twice.) The
    Jacobian (6 and 4 components) keeps the pipelined form: a loop with a store group of 6 stays scalar,
    and the vertical form was slower (measured: 2.4-2.8 times a copy, against 2.1-2.3)."""
    return all(o.width <= 4 for o in lw.spec.outputs)


def _fast_batch_preamble(lw: Lowered, careful: str) -> Code:
    """The start of a batch entry point with a fast form: the parameter check (every output NaN, every
    flag 0 on failure), then the careful kernel for every point where the fast form's parameter guard
    fails."""
    s, fast = lw.spec, lw.fast
    assert fast is not None
    n, params = count_name(lw), [p.name for p in s.params]
    return [
        f"const int status = cat_{s.name}_check({', '.join(params)});",
        "size_t i0, i;",
        "if (status != CAT_OK) {",
        [f"for (i0 = 0; i0 < {n}; ++i0) {{", _nan_fill(lw, index="i0", masks=s.masks), "}", "return status;"],
        "}",
        f"if (!({FastCPrinter().doprint(fast.param_guard)})) {{ /* the fast form needs these parameters */",
        [f"for (i0 = 0; i0 < {n}; ++i0) {{", ["const size_t j = i0;", careful], "}", "return status;"],
        "}",
    ]


def _fast_loop(lw: Lowered) -> tuple[int, str, str, list[Line], dict[str, str]]:
    """What every batch loop of a fast form starts from: the point's dimension, the names of the count and
    of the points, the fast form's statements and the C type of each (``int`` for a truth value)."""
    assert lw.spec.point is not None and lw.fast is not None
    pt = lw.spec.point
    body, _, _ = _fast_parts(lw)
    kind = {ln.name: "int" if ln.boolean else "double" for ln in body}
    return len(pt.symbols), count_name(lw), pt.name, body, kind


def _fast_batch_direct(lw: Lowered) -> list[str]:
    """The batch entry point with a fast form whose outputs stay in place (:func:`_direct`): per chunk, one
    loop computes every point by the fast form, stores its outputs and a flag saying whether they stand;
    the points without the flag are then recomputed by the careful kernel, ``cat_<name>_point``."""
    s, fast = lw.spec, lw.fast
    assert s.point is not None and fast is not None
    pt = s.point
    d, n, X, body, kind = _fast_loop(lw)
    careful = _kernel_call(lw, "j")
    point_part = ["{",
                  [f"const double {nm} = {X}_c[{d} * i + {j}];" for j, nm in enumerate(pt.names)]
                  + [f"const {kind[ln.name]} {ln.name} = {ln.code};" for ln in body]
                  + [f"{o.name}_c[{o.width} * i + {j}] = {c};"
                     for o in s.outputs for j, c in enumerate(lw.components[o.name])]
                  + [f"okp[i] = {fast.ok} ? 1.0 : 0.0; /* the guard implies finite outputs (the header) */"],
                  "}"]
    chunk = [
        f"const size_t len = {n} - i0 < {CHUNK} ? {n} - i0 : {CHUNK};",
        "const size_t p0 = i0;",
        f"const double *restrict {X}_c = {X} + {d} * i0;",
        *[f"double *restrict {o.name}_c = {o.name} + {o.width} * i0;" for o in s.outputs],
        "for (i = 0; i < len; ++i) {", point_part, "}",
        *_flags_pass(lw, "len"),
    ]
    code: Code = [
        *_fast_batch_preamble(lw, careful),
        "{",
        [f"double okp[{CHUNK}]; /* 1: the fast values stand */",
         f"for (i0 = 0; i0 < {n}; i0 += {CHUNK}) {{", chunk, "}"],
        "}",
        "return status;",
    ]
    head = [f"{CLONES} {signature(lw, batch=True)}", "{"]
    return short_comment(lw.doc, batch=True) + head + [*_nested(code, 1), "}"]


def _fast_batch(lw: Lowered, printer: CPrinter) -> list[str]:
    """The batch entry point with a fast form, over chunks of points: in place (:func:`_direct`), from the
    point components apart (:func:`_vertical`), or else software-pipelined: a branch-free loop (which gcc
    vectorises at -O3) computes the per-point factors of chunk c and whether a point of it fails the guard
    (an OR reduction), a second loop multiplies the factors of chunk c - 1 into its outputs (so that the
    divisions of one chunk overlap the stores of the other); in a chunk with a failing point the guard is
    evaluated again point by point and the points that fail it are recomputed by the careful kernel,
    ``cat_<name>_point`` (:func:`_guard_pass`).
    """
    if _direct(lw):
        return _fast_batch_direct(lw)
    if _vertical(lw):
        return _fast_batch_soa(lw)
    s, fast = lw.spec, lw.fast
    assert s.point is not None and fast is not None
    pt = s.point
    d, n, X, body, kind = _fast_loop(lw)
    _, final, carried = _fast_parts(lw)
    comp = {ln.name for ln in final}
    used = set().union(*[ln.uses for ln in final])

    # the guard implies finite outputs (see the header); an OR reduction, no flag per point: the loop stores
    # only the factors, and a chunk whose points all keep the fast form (the common case) needs no flag pass
    ok_line = f"bad |= !({fast.ok});"
    # the points at X_c -> their factors, into buffer b; whether one of them fails the guard, into bad
    factors_part = ["{ /* factors of this chunk */",
                    [f"const double {nm} = {X}_c[{d} * i + {j}];" for j, nm in enumerate(pt.names)]
                    + [f"const {kind[ln.name]} {ln.name} = {ln.code};" for ln in body if ln.name not in comp]
                    + [f"{c}_b[i] = {c};" for c in carried] + [ok_line],
                    "}"]
    # the factors in buffer 1 - b (of the points at X_p) -> the outputs of those points
    products_part = ["{ /* outputs of the last chunk */",
                     [f"const double {nm} = {X}_p[{d} * i + {j}];"
                      for j, nm in enumerate(pt.names) if nm in used]
                     + [f"const {kind[c]} {c} = {c}_p[i];" for c in carried]
                     + [f"const {kind[ln.name]} {ln.name} = {ln.code};" for ln in final]
                     + [f"{o.name}_p[{o.width} * i + {j}] = {c};"
                        for o in s.outputs for j, c in enumerate(lw.components[o.name])],
                     "}"]
    careful = _kernel_call(lw, "j")
    chunk = [
        f"const size_t len = i0 < {n} ? ({n} - i0 < {CHUNK} ? {n} - i0 : {CHUNK}) : 0;",
        f"const int b = (int)(i0 / {CHUNK} % 2); /* buffers: b of this chunk, 1 - b of the last */",
        f"const size_t p0 = i0 - (last ? {CHUNK} : 0);",
        "long long bad = 0; /* nonzero: a point of this chunk fails the guard (as wide as a double) */",
        *[f"{kind[c]} *restrict {c}_b = {c}_s[b];" for c in carried],
        *[f"const {kind[c]} *restrict {c}_p = {c}_s[1 - b];" for c in carried],
        f"const double *restrict {X}_c = {X} + {d} * (len ? i0 : 0);",
        f"const double *restrict {X}_p = {X} + {d} * p0;",
        *[f"double *restrict {o.name}_p = {o.name} + {o.width} * p0;" for o in s.outputs],
        "for (i = 0; i < last; ++i) {", products_part, "}",
        "for (i = 0; i < len; ++i) {", factors_part, "}",
        "if (last) { /* the last chunk is written: its flags, and the careful kernel where needed */",
        _guard_pass(lw, "last"),
        "}",
        "if (!len) break;",
        "last = len;",
        "bad_last = bad != 0;",
    ]
    code: Code = [
        *_fast_batch_preamble(lw, careful),
        "{",
        [*[f"{kind[c]} {c}_s[2][{CHUNK}];" for c in carried],
         "size_t last = 0; /* points in the last chunk (0: none) */",
         "int bad_last = 0; /* a point of the last chunk fails the guard */",
         f"for (i0 = 0;; i0 += {CHUNK}) {{", chunk, "}"],
        "}",
        "return status;",
    ]
    head = [f"{CLONES} {signature(lw, batch=True)}", "{"]
    return short_comment(lw.doc, batch=True) + head + [*_nested(code, 1), "}"]


def _fast_batch_soa(lw: Lowered) -> list[str]:
    """The batch entry point with a fast form, over chunks of ``CAT_SOA_CHUNK`` points in two passes: the
    chunk's point components are copied apart (one array per component: the shuffles of a plain copy),
    then one loop computes every point by the fast form from those arrays (no interleaved load: gcc
    vectorises it at the full vector width) and stores its outputs in place; a chunk with a point failing
    the guard then evaluates the guard point by point and recomputes those points by the careful kernel
    (:func:`_guard_pass`). Measured here at 10^6 points against a copy of the bytes (bench/batch.py, the
    variants interleaved): projection 1.30, lift 1.32, axes 1.25, foci 1.35, against 1.33, 1.44, 1.45,
    1.53 for the software-pipelined loop it replaced and 1.36, 1.31, 1.37, 1.54 for three passes (the
    outputs too computed into arrays, then interleaved)."""
    s, fast = lw.spec, lw.fast
    assert s.point is not None and fast is not None
    pt = s.point
    d, n, X, body, kind = _fast_loop(lw)
    comps = [(o, j, c) for o in s.outputs for j, c in enumerate(lw.components[o.name])]
    careful = _kernel_call(lw, "j")
    chunk = [
        f"const size_t len = {n} - i0 < {SOA} ? {n} - i0 : {SOA};",
        "const size_t p0 = i0;",
        "long long bad = 0; /* nonzero: a point of this chunk fails the guard (as wide as a double) */",
        "int bad_last;",
        f"const double *restrict {X}_c = {X} + {d} * i0;",
        *[f"double *restrict {o.name}_c = {o.name} + {o.width} * i0;" for o in s.outputs],
        "for (i = 0; i < len; ++i) {",
        [f"{nm}_v[i] = {X}_c[{d} * i + {j}];" for j, nm in enumerate(pt.names)],
        "}",
        "for (i = 0; i < len; ++i) {",
        [f"const double {nm} = {nm}_v[i];" for nm in pt.names]
        + [f"const {kind[ln.name]} {ln.name} = {ln.code};" for ln in body]
        + [f"{o.name}_c[{o.width} * i + {j}] = {c};" for o, j, c in comps]
        + [f"bad |= !({fast.ok});"],
        "}",
        "bad_last = bad != 0;",
        *_guard_pass(lw, "len"),
    ]
    code: Code = [
        *_fast_batch_preamble(lw, careful),
        "{",
        [*[f"double {nm}_v[{SOA}];" for nm in pt.names],
         f"for (i0 = 0; i0 < {n}; i0 += {SOA}) {{", chunk, "}"],
        "}",
        "return status;",
    ]
    head = [f"{CLONES} {signature(lw, batch=True)}", "{"]
    return short_comment(lw.doc, batch=True) + head + [*_nested(code, 1), "}"]


#: the chunk of the vertical form (:func:`_fast_batch_soa`), in points: small, so that the copy apart stays
#: in L1 and the memory streams stay busy (measured: 32 and 16 alike, 64 and more slower at 10^6)
SOA = "CAT_SOA_CHUNK"
SOA_POINTS = 32


CLONES = "CAT_TARGET_CLONES"
#: printed once before the batch functions with a fast form, which carry the attribute
CLONES_DEFINITION = [
    "/* The vectorised batch loops are built once per vector width (GCC function multiversioning on x86-64",
    " * with glibc: the loader picks the AVX-512, AVX2 or baseline clone for the host, so the default flags",
    " * run at the host's vector width). Every clone computes the same bits: floating-point contraction is",
    " * off (above), and vector sqrt, division, products and sums round as the scalar ones. Define",
    " * CAT_NO_TARGET_CLONES to build a single version. */",
    "#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__) && defined(__GLIBC__) \\",
    "    && !defined(CAT_NO_TARGET_CLONES)",
    f'#define {CLONES} __attribute__((target_clones("avx512f", "avx2", "default")))',
    "#else",
    f"#define {CLONES}",
    "#endif",
    "",
]


#: printed after the includes: no fused multiply-add anywhere (the numpy module rounds every operation)
CONTRACTION_OFF = [
    "/* Floating-point contraction off: a*b + c rounds twice, as in the numpy module, never as one fused",
    " * multiply-add (gcc's default, -std=gnu17, contracts under -march=native). C99's pragma says so; gcc",
    " * ignores it and takes its own (the translation unit's optimize options); build with -ffp-contract=off",
    " * as well, for a compiler that honours neither. */",
    "#if defined(__GNUC__) && !defined(__clang__)",
    '#pragma GCC optimize("fp-contract=off")',
    "#else",
    "#pragma STDC FP_CONTRACT OFF",
    "#endif",
    "",
]


#: C statements, a nested list being one level deeper
Code = list["str | Code"]


def _nested(code: Code, depth: int) -> list[str]:
    """The lines of ``code``, indented by four spaces per level."""
    out: list[str] = []
    for item in code:
        out += _nested(item, depth + 1) if isinstance(item, list) else [" " * (4 * depth) + item]
    return out


def _reduction_function(lw: Lowered, printer: CPrinter) -> list[str]:
    """A fit over a set of points: the means of the centred components, then the sums of the per-point
    terms in the deviations, then the closed form."""
    s, red = lw.spec, lw.spec.reduction
    assert s.point is not None and red is not None
    pt, d = s.point, len(s.point.symbols)
    ind, ind2 = "    ", "        "
    means = [m.name for m in red.means]
    sums = [sym.name for sym, _ in red.sums]
    out = short_comment(lw.doc) + [signature(lw), "{", f"{ind}size_t i;"]
    out += [f"{ind}double {n} = 0;" for n in means + sums]
    nan = [f"{ind2}{ln}" for ln in _nan_fill(lw)]
    out += [f"{ind}if (count < {red.min_count}) {{", *nan, f"{ind2}return CAT_INVALID_PARAMETERS;",
            f"{ind}}}"]
    out += [f"{ind}for (i = 0; i < count; ++i) {{"]
    out += [f"{ind2}const double {n} = {pt.name}[{d} * i + {j}];" for j, n in enumerate(pt.names)]
    out += [f"{ind2}if (!({_finite(pt.names)})) {{", *[f"    {ln}" for ln in nan],
            f"{ind2}    return CAT_NONFINITE_INPUT;", f"{ind2}}}"]
    for cond, msg in red.point_checks:
        out += [f"{ind2}if (!({printer.doprint(cond)})) {{ /* {msg} */", *[f"    {ln}" for ln in nan],
                f"{ind2}    return CAT_INVALID_PARAMETERS;", f"{ind2}}}"]
    idx = {n: j for j, n in enumerate(pt.names)}
    out += [f"{ind2}{m} += {c};" for m, c in zip(means, red.centred, strict=True)]
    out += [f"{ind}}}"] + [f"{ind}{m} /= (double)count;" for m in means]
    out += [f"{ind}for (i = 0; i < count; ++i) {{"]
    out += [f"{ind2}const double {dev.name} = {pt.name}[{d} * i + {idx[c]}] - {m};"
            for dev, c, m in zip(red.deviations, red.centred, means, strict=True)]
    used = set().union(*[t.free_symbols for _, t in red.sums])
    out += [f"{ind2}const double {n} = {pt.name}[{d} * i + {j}];" for j, n in enumerate(pt.names)
            if n not in red.centred and code_symbol(n) in used]
    terms = [(f"term_{sym.name}", term) for sym, term in red.sums]
    lines = block(printer, (), terms, _room(len(ind2)))
    out += [f"{ind2}const double {ln.name} = {ln.code};" for ln in lines]
    out += [f"{ind2}{n} += term_{n};" for n in sums]
    out += [f"{ind}}}", f"{ind}{{", f"{ind2}const double {red.count.name} = (double)count;"]
    out += _compute(lw, printer, ind2)
    mk = s.masks[0]
    out.append(_ok_line(lw, mk, ind2))
    out += _write_group(lw, mk, f"ok_{mk}", ind2)
    out += [f"{ind2}return ok_{mk} ? CAT_OK : CAT_DEGENERATE;", f"{ind}}}", "}"]
    return out


def _parameter_function(lw: Lowered, printer: CPrinter) -> list[str]:
    s = lw.spec
    params = ", ".join(p.name for p in s.params)
    out = short_comment(lw.doc) + [signature(lw), "{",
                                         f"    const int status = cat_{s.name}_check({params});",
                                         "    if (status != CAT_OK) {"]
    out += [f"        {ln}" for ln in _nan_fill(lw)]
    out += ["        return status;", "    }", "    {"]
    out += [f"        (void){n};" for n in lw.unused_params]
    out += _compute(lw, printer, "        ")
    mk = s.masks[0]
    out.append(_ok_line(lw, mk, "        "))
    out += _write_group(lw, mk, f"ok_{mk}", "        ")
    out += [f"        return ok_{mk} ? CAT_OK : CAT_NO_FINITE_IMAGE;", "    }", "}"]
    return out


def header(functions: list[Lowered], first_line: str) -> str:
    """The text of ``catadioptric.h``."""
    lines = [first_line]
    lines += _comment([
        "catadioptric.h -- catadioptric projection in the sphere model s_{l,m} of Geyer & Daniilidis, "
        "\"Catadioptric Projective Geometry\" (IJCV 2001). C99; no allocation, no global state.",
        "",
        "Every function is printed by sympy from expressions proved equal to certified derivations of the "
        "project's proofs/ package; its comment names the claims and the proofs.",
        "",
        "Status codes (the int every function returns):",
        *[f"  {name} = {code}: {text}" for name, code, text in STATUS],
        "",
        "A function of points has a scalar form (one point: returns the point's status) and a _batch form "
        "(n points, row-major arrays; returns CAT_OK or CAT_INVALID_PARAMETERS and writes one unsigned char "
        "flag per point: 1 valid, 0 invalid, in which case that point's outputs are NaN). Outputs must not "
        "overlap the inputs. NaN appears in an output only together with a status or flag saying invalid.",
        "",
        "Build catadioptric.c with -O3 -fno-math-errno (the batch loops vectorise only with both) and "
        "-ffp-contract=off, never -ffast-math (the numerics rely on IEEE semantics). Floating-point "
        "contraction (fused multiply-adds) must be off for the C to compute the numpy module's bits: the "
        "source turns it off itself (#pragma STDC FP_CONTRACT OFF; for gcc, which ignores that pragma, "
        "#pragma GCC optimize(\"fp-contract=off\")), and -ffp-contract=off says the same to a compiler that "
        "honours neither. Squares are emitted as products (glibc's pow(x, 2) is not always x*x). With "
        "these, C and numpy agree bit for bit at -O0, -O2, -O3, with -march=native, with -std=c99 and with "
        "gcc's default mode (gnu17; tested). With gcc on x86-64 glibc the vectorised batch loop is built "
        "once per vector width and the loader picks the host's (define CAT_NO_TARGET_CLONES for a single "
        "build); neither the clones nor -march=native change a result.",
    ])
    lines += ["#ifndef CATADIOPTRIC_H", "#define CATADIOPTRIC_H", "", "#include <stddef.h>", "",
              "#ifdef __cplusplus", 'extern "C" {', "#endif", "", BEGIN, "", "enum cat_status {"]
    lines += [f"    {name} = {code}," for name, code, _ in STATUS[:-1]]
    lines += [f"    {STATUS[-1][0]} = {STATUS[-1][1]}"]
    lines += ["};", ""]
    for lw in functions:
        lines += doc_comment(lw.doc) + [signature(lw) + ";", ""]
        if lw.spec.point is not None and lw.spec.reduction is None:
            stack = _fast_stack(lw) if lw.fast is not None else ""
            lines += doc_comment(lw.doc, batch=True, stack=stack)
            lines += [signature(lw, batch=True) + ";", ""]
    lines += [END, "", "#ifdef __cplusplus", "}", "#endif", "", "#endif /* CATADIOPTRIC_H */", ""]
    return "\n".join(lines)


def source(functions: list[Lowered], first_line: str) -> str:
    """The text of ``catadioptric.c``."""
    printer = CPrinter()
    lines = [first_line]
    lines += _comment(["catadioptric.c -- implementation of catadioptric.h (see there for the status codes). "
                       "Compile with -fno-math-errno; no -ffast-math (the numerics rely on IEEE semantics)."])
    lines += ['#include "catadioptric.h"', ""]
    lines += ["#include <math.h>", "#include <stddef.h>", "#include <string.h>", ""]
    lines += CONTRACTION_OFF
    helper_at = len(lines)
    if any(lw.fast is not None for lw in functions):
        lines += ["/* points per chunk of a batch with a fast form: in place or pipelined (the factors of",
                  " * two chunks live on the stack, 2 x CAT_BATCH_CHUNK doubles each), and from the point",
                  " * components apart (one array of CAT_SOA_CHUNK doubles each) */",
                  f"#define {CHUNK} {CHUNK_POINTS}", f"#define {SOA} {SOA_POINTS}", "", *CLONES_DEFINITION]
    body_start = len(lines)
    for lw in functions:
        if lw.spec.reduction is not None:
            lines += _reduction_function(lw, printer) + [""]
            continue
        lines += _check_function(lw, printer) + [""]
        if lw.spec.point is not None:
            lines += _point_functions(lw, printer)
        else:
            lines += _parameter_function(lw, printer)
        lines.append("")
    helpers = [ln for call, text in HELPERS if any(call in b for b in lines[body_start:]) for ln in text]
    lines[helper_at:helper_at] = helpers
    return "\n".join(lines)
