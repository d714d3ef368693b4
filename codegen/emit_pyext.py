"""Emit ``catadioptric_py.c``: the C batch functions as a CPython extension with the numpy module's interface.

Every function with a batch form (``cat_f_batch``: a point input, no fit) becomes ``f(params..., points,
*, return_masks=False)`` of the extension module ``catadioptric._ext``, with the names,
signature, return values (the same tuple, float64 outputs of shape ``points.shape[:-1] + shape``, bool
masks) and docstring of the numpy function of ``catadioptric_np.py``. The numpy function remains the one
definition of the interface: the extension computes only the common case, where the arguments are
positional or named, the parameters are floats (or ints, or numpy float64 scalars) and the points convert
to float64 as ``numpy.asarray`` converts them; it calls ``cat_f_batch`` once on a C-contiguous copy (none
if the points are already one) and returns fresh arrays.

Everything else is the numpy function's: when a parameter is not such a number or not finite, when the
points are not real numbers of shape ``(..., d)``, when ``cat_f_batch`` returns a status other than
``CAT_OK`` (the parameter checks), and, for a function that raises on a bad point (``strict_point``),
when any flag is 0, the extension calls the numpy function with the same arguments, which raises its own
``ValueError`` (one source for every message) or, for a strict function's point whose result overflows,
returns the same arrays. C and numpy compute the same bits (tests/test_generated_bits.py), so either
path returns the same values.

The outputs of a call from ``PY_POOL_POINTS`` points on are allocated through a numpy memory handler that
hands out the buffers of results already dropped (the comment above ``POOL_MIN`` in :data:`FRAME` says why
and how much it keeps); the arrays are ordinary owning numpy arrays.

No mathematics is printed here: the arithmetic is ``catadioptric.c``'s; this module writes the frame
(argument parsing, conversion, allocation) from each spec's names and shapes, and the docstrings by
:func:`codegen.emit_numpy.docstring` (one documentation model, :mod:`codegen.docs`).
"""

from __future__ import annotations

from . import emit_c, emit_numpy
from .lowering import Lowered

#: the extension module's name: ``catadioptric._ext`` (built beside the hand-written glue, so that
#: codegen/gen/ holds generated files only)
MODULE = "_ext"
#: where the extension finds the numpy functions it calls on anything but the common case
NUMPY_MODULE = "catadioptric._gen.catadioptric_np"
#: batches from this many points release the GIL around the C call (below it the release costs more
#: than another thread could gain)
NOGIL_POINTS = 4096


def batch_functions(functions: list[Lowered]) -> list[Lowered]:
    """The functions with a ``cat_f_batch`` form: a point input, not a fit over a point set."""
    return [lw for lw in functions if lw.spec.point is not None and lw.spec.reduction is None]


def _literal(text: str, indent: str) -> list[str]:
    """``text`` as C string literals, one per line (octal escapes: a hex escape would swallow digits)."""
    out = []
    for line in text.split("\n"):
        chars = []
        for byte in (line + "\n").encode("utf-8"):
            ch = chr(byte)
            if ch in '"\\':
                chars.append("\\" + ch)
            elif ch == "\n":
                chars.append("\\n")
            elif 32 <= byte < 127 and ch != "?":  # "?" could start a trigraph
                chars.append(ch)
            else:
                chars.append(f"\\{byte:03o}")
        out.append(f'{indent}"{"".join(chars)}"')
    out[-1] = out[-1][:-3] + '"' if out[-1].endswith('\\n"') else out[-1]
    return out


def _text_signature(lw: Lowered) -> str:
    """The signature line of the docstring (``inspect.signature`` reads it): the numpy function's."""
    s = lw.spec
    assert s.point is not None
    names = [p.name for p in s.params] + [s.point.name]
    tail = ", *, return_masks=False" if s.returned_masks is not None else ""
    return f"{s.name}($module, /, {', '.join(names)}{tail})\n--\n\n"


def _docstring(lw: Lowered) -> str:
    """The numpy function's docstring after a paragraph on what this function is."""
    quoted = emit_numpy.docstring(lw.doc, "")
    body = "\n".join(quoted)
    assert body.startswith('"""') and body.endswith('"""')
    body = body[3:-3].replace("\\\\", "\\")
    note = (f"The C batch function cat_{lw.name}_batch of catadioptric.c behind the interface of the numpy "
            f"function catadioptric.{lw.name} (same arguments, return values and ValueError, the same "
            "bits); for anything but float parameters and real points it calls that function.")
    first, _, rest = body.partition("\n")
    return f"{_text_signature(lw)}{first}\n\n{note}\n{rest}"


def _function(lw: Lowered, index: int) -> list[str]:
    """The C function ``py_f``: parse, convert, allocate, call ``cat_f_batch``, return (or fall back)."""
    s = lw.spec
    pt = s.point
    assert pt is not None
    names = [p.name for p in s.params] + [pt.name]
    npar, d = len(s.params), len(pt.symbols)
    arrays = [(o.name, "NPY_DOUBLE", o.shape or (o.width,)) for o in s.outputs]
    arrays += [(mk, "NPY_BOOL", ()) for mk in s.masks]
    assert all(len(shape) <= 2 for _, _, shape in arrays), "py_array holds at most 2 trailing dimensions"
    full = [a for a, _, _ in arrays]
    short = full if s.returned_masks is None else [o.name for o in s.outputs] + list(s.returned_masks)
    ind = "    "
    quoted = ", ".join(f'"{n}"' for n in names)
    table = [f"    {{{dtype}, {len(shape)}, {{{', '.join(map(str, shape)) or '0'}}}}},  /* {name} */"
             for name, dtype, shape in arrays]
    out = [f"static const char *const py_{s.name}_names[] = {{{quoted}}};",
           f"static const py_array py_{s.name}_outputs[] = {{", *table, "};",
           "",
           f"static PyObject *py_{s.name}(PyObject *self, PyObject *const *args, Py_ssize_t nargs, "
           "PyObject *kwnames)",
           "{",
           f"{ind}PyObject *arg[{len(names)}];",
           f"{ind}double param[{npar}];",
           f"{ind}int return_masks = 0, status;",
           f"{ind}PyArrayObject *points = NULL, *out[{len(arrays)}] = {{NULL}};",
           f"{ind}npy_intp n;",
           f"{ind}(void)self;",
           f"{ind}if (py_arguments(args, nargs, kwnames, py_{s.name}_names, {len(names)}, "
           f"{int(s.returned_masks is not None)}, arg, &return_masks) < 0) goto fallback;",
           ]
    out += [f"{ind}if (!py_param(arg[{i}], &param[{i}])) goto fallback;" for i in range(npar)]
    out += [f"{ind}points = py_points(arg[{npar}], {d});",
            f"{ind}if (points == NULL) goto fallback;",
            f"{ind}n = PyArray_SIZE(points) / {d};"]
    out += [f"{ind}if (py_outputs(points, n, {len(arrays)}, py_{s.name}_outputs, out) < 0) goto fallback;"]
    # the call, in the order of the C prototype (emit_c.prototype): parameters, count, points, outputs, flags
    index_of = {a: i for i, a in enumerate(full)}
    call = []
    for arg in emit_c.prototype(lw, batch=True).parameters:
        name = str(arg.symbol)
        if name in names[:npar]:
            call.append(f"param[{names.index(name)}]")
        elif name == emit_c.count_name(lw):
            call.append("(size_t)n")
        elif name == pt.name:
            call.append("(const double *)PyArray_DATA(points)")
        elif name in s.masks:
            call.append(f"(unsigned char *)PyArray_DATA(out[{index_of[name]}])")
        else:
            call.append(f"(double *)PyArray_DATA(out[{index_of[name]}])")
    out += [f"{ind}{{",
            f"{ind}    PyThreadState *state = n >= {NOGIL_POINTS} ? PyEval_SaveThread() : NULL;",
            f"{ind}    status = cat_{s.name}_batch({', '.join(call)});",
            f"{ind}    if (state != NULL) PyEval_RestoreThread(state);",
            f"{ind}}}",
            f"{ind}if (status != CAT_OK) goto fallback;  /* the numpy function raises the ValueError */"]
    if s.strict_point:
        flags = [f"out[{index_of[mk]}]" for mk in s.masks]
        out += [f"{ind}/* a point flagged invalid: the numpy function raises unless only its result "
                "overflows */"]
        out += [f"{ind}if (!py_all(n, {f})) goto fallback;" for f in flags]
    out += [f"{ind}Py_DECREF(points);"]

    def returned(items: list[str], indent: str) -> str:
        if len(items) == 1:
            return f"{indent}return (PyObject *)out[{index_of[items[0]]}];"
        refs = ", ".join(f"out[{index_of[a]}]" for a in items)
        return f"{indent}return py_tuple({len(items)}, (PyArrayObject *[]){{{refs}}});"

    if short != full:  # the masks not returned by default go unless return_masks
        out += [f"{ind}if (return_masks) {returned(full, '').strip()}"]
        out += [f"{ind}Py_DECREF(out[{index_of[a]}]);" for a in full if a not in short]
    out += [returned(short, ind)]
    out += ["fallback:",
            f"{ind}Py_XDECREF(points);"]
    out += [f"{ind}Py_XDECREF(out[{i}]);" for i in range(len(arrays))]
    out += [f"{ind}return py_fallback({index}, args, nargs, kwnames);", "}"]
    return out


FRAME = r"""
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#define NPY_NO_DEPRECATED_API NPY_1_7_API_VERSION
/* numpy >= 1.22: PyDataMem_SetHandler (the package needs numpy >= 1.26) */
#define NPY_TARGET_VERSION NPY_1_22_API_VERSION
#include <numpy/arrayobject.h>
#include <numpy/arrayscalars.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#ifdef __linux__
#include <sys/mman.h>
#endif

#include "catadioptric.h"

#ifndef CAT_PY_SOURCE_DIGEST
/* setup.py defines it: the SHA-256 of the sources the module is built from, which catadioptric.fast
   compares with the files beside it before it uses the module (a stale build is not used) */
#define CAT_PY_SOURCE_DIGEST ""
#endif

/* the numpy functions (catadioptric_np), called for everything but the common case */
static PyObject *py_numpy[PY_FUNCTIONS];

/* The arguments (positional, then named) into arg[0..count-1], the keyword-only return_masks (truth
   value) if has_masks; -1 for anything else (the numpy function then raises its TypeError). */
static int py_arguments(PyObject *const *args, Py_ssize_t nargs, PyObject *kwnames,
                        const char *const *names, Py_ssize_t count, int has_masks, PyObject **arg,
                        int *return_masks)
{
    Py_ssize_t i, j, nkw = kwnames == NULL ? 0 : PyTuple_GET_SIZE(kwnames);
    if (nargs > count) return -1;
    for (i = 0; i < count; ++i) arg[i] = i < nargs ? args[i] : NULL;
    for (i = 0; i < nkw; ++i) {
        PyObject *key = PyTuple_GET_ITEM(kwnames, i), *value = args[nargs + i];
        for (j = nargs; j < count; ++j) {
            if (PyUnicode_CompareWithASCIIString(key, names[j]) == 0) break;
        }
        if (j < count) {
            if (arg[j] != NULL) return -1;
            arg[j] = value;
        } else if (has_masks && PyUnicode_CompareWithASCIIString(key, "return_masks") == 0) {
            int truth = PyObject_IsTrue(value);
            if (truth < 0) return -1;
            *return_masks = truth;
        } else {
            return -1;
        }
    }
    for (i = 0; i < count; ++i) {
        if (arg[i] == NULL) return -1;
    }
    return 0;
}

/* A parameter the numpy module's _param takes as it is: a float (or numpy float64) or an int, finite;
   0 for anything else (the numpy function converts it or raises). */
static int py_param(PyObject *value, double *out)
{
    if (PyFloat_CheckExact(value)) {
        *out = PyFloat_AS_DOUBLE(value);
    } else if (PyArray_IsScalar(value, Double)) {
        *out = PyArrayScalar_VAL(value, Double);
    } else if (PyLong_CheckExact(value)) {
        *out = PyLong_AsDouble(value);
        if (*out == -1.0 && PyErr_Occurred()) return 0;
    } else {
        return 0;
    }
    return isfinite(*out);
}

/* The points as the numpy module's _points converts them (numpy.asarray, then float64), C-contiguous:
   real numbers (dtype kind b, i, u or f) of shape (..., dim); NULL for anything else. */
static PyArrayObject *py_points(PyObject *value, int dim)
{
    PyArrayObject *a, *b;
    char kind;
    if (PyArray_Check(value)) {
        Py_INCREF(value);
        a = (PyArrayObject *)value;
    } else {
        a = (PyArrayObject *)PyArray_FROM_O(value);
        if (a == NULL) return NULL;
    }
    kind = PyArray_DESCR(a)->kind;
    if (!(kind == 'b' || kind == 'i' || kind == 'u' || kind == 'f') || PyArray_NDIM(a) == 0
        || PyArray_DIM(a, PyArray_NDIM(a) - 1) != dim) {
        Py_DECREF(a);
        return NULL;
    }
    b = (PyArrayObject *)PyArray_FromArray(a, PyArray_DescrFromType(NPY_DOUBLE),
                                           NPY_ARRAY_IN_ARRAY | NPY_ARRAY_FORCECAST);
    Py_DECREF(a);
    return b;
}

/*
 * The output buffers of large calls come from a small pool of the buffers of earlier calls, through a numpy
 * memory handler (PyDataMem_SetHandler, set only while the outputs are allocated; the arrays are ordinary,
 * owning arrays that free through it). Why: numpy's allocator takes buffers above 32 MiB (glibc's largest
 * mmap threshold) from fresh pages, and an array of 10^6 points' outputs is 16-80 MB, whose page faults
 * and zeroing cost 80-140 us per MB here: more than the batch function itself (spherical_projection: 2.6x
 * the C call without the pool, 1.0x with it). A freed buffer of at least POOL_MIN bytes is kept (at most
 * POOL_SLOTS of them, POOL_MAX bytes in all, the oldest released first) and handed to the next request of
 * exactly its size: a loop of calls on the same number of points reuses warm pages, as a C caller reuses
 * its arrays. Each buffer carries its size in a header, so the pool never trusts a size from outside.
 * Every pool operation runs with the GIL held (allocation here, release from an array's deallocation).
 */
#define POOL_MIN ((size_t)1 << 17)
#define POOL_MAX ((size_t)256 << 20)
#define POOL_SLOTS 16
#define POOL_HEADER ((size_t)64) /* keeps malloc's alignment */
#define PY_POOL_POINTS 32768     /* calls from this many points allocate through the pool */

static struct { char *base; size_t size; } pool[POOL_SLOTS]; /* oldest first */
static int pool_count;
static size_t pool_bytes;

static void pool_hugepages(char *p, size_t size)
{
#if defined(__linux__) && defined(MADV_HUGEPAGE)
    /* as numpy's own allocator does for large buffers: fewer page faults on first use */
    if (size >= ((size_t)4 << 20)) {
        const size_t offset = 4096u - (size_t)((uintptr_t)p % 4096u);
        (void)madvise(p + offset, size - offset, MADV_HUGEPAGE);
    }
#else
    (void)p;
    (void)size;
#endif
}

static void pool_drop_oldest(void)
{
    free(pool[0].base);
    pool_bytes -= pool[0].size;
    --pool_count;
    memmove(&pool[0], &pool[1], (size_t)pool_count * sizeof(pool[0]));
}

static void *pool_malloc(void *ctx, size_t size)
{
    char *base;
    int i;
    (void)ctx;
    if (size >= POOL_MIN) {
        for (i = pool_count - 1; i >= 0; --i) {
            if (pool[i].size == size) {
                base = pool[i].base;
                pool_bytes -= size;
                --pool_count;
                memmove(&pool[i], &pool[i + 1], (size_t)(pool_count - i) * sizeof(pool[0]));
                return base + POOL_HEADER;
            }
        }
    }
    if (size > (size_t)-1 - POOL_HEADER) return NULL;
    base = (char *)malloc(size + POOL_HEADER);
    if (base == NULL) return NULL;
    memcpy(base, &size, sizeof(size));
    pool_hugepages(base, size + POOL_HEADER);
    return base + POOL_HEADER;
}

static void *pool_calloc(void *ctx, size_t nelem, size_t elsize)
{
    char *p;
    if (elsize != 0 && nelem > ((size_t)-1 - POOL_HEADER) / elsize) return NULL;
    p = (char *)pool_malloc(ctx, nelem * elsize);
    if (p != NULL) memset(p, 0, nelem * elsize);
    return p;
}

static void *pool_realloc(void *ctx, void *ptr, size_t size)
{
    char *base;
    (void)ctx;
    if (ptr == NULL) return pool_malloc(ctx, size);
    if (size > (size_t)-1 - POOL_HEADER) return NULL;
    base = (char *)realloc((char *)ptr - POOL_HEADER, size + POOL_HEADER);
    if (base == NULL) return NULL;
    memcpy(base, &size, sizeof(size));
    return base + POOL_HEADER;
}

static void pool_free(void *ctx, void *ptr, size_t unused)
{
    char *base;
    size_t size;
    (void)ctx;
    (void)unused;
    if (ptr == NULL) return;
    base = (char *)ptr - POOL_HEADER;
    memcpy(&size, base, sizeof(size));
    if (size < POOL_MIN || size > POOL_MAX) {
        free(base);
        return;
    }
    while (pool_count > 0 && (pool_count == POOL_SLOTS || pool_bytes + size > POOL_MAX)) pool_drop_oldest();
    pool[pool_count].base = base;
    pool[pool_count].size = size;
    ++pool_count;
    pool_bytes += size;
}

static PyDataMem_Handler pool_handler = {
    "catadioptric_pool", 1, {NULL, pool_malloc, pool_calloc, pool_realloc, pool_free}
};
static PyObject *pool_capsule; /* the handler as numpy takes it (never released: arrays refer to it) */

/* _pool(release=False) -> (buffers, bytes) kept by the pool, after releasing them all if release. */
static PyObject *py_pool(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    (void)self;
    if (nargs > 1) {
        PyErr_SetString(PyExc_TypeError, "_pool takes at most one argument (release)");
        return NULL;
    }
    if (nargs == 1) {
        int release = PyObject_IsTrue(args[0]);
        if (release < 0) return NULL;
        while (release && pool_count > 0) pool_drop_oldest();
    }
    return Py_BuildValue("(in)", pool_count, (Py_ssize_t)pool_bytes);
}

/* An output array: its type, the number of its trailing dimensions and those dimensions. */
typedef struct {
    int type;
    int ntrailing;
    npy_intp trailing[2];
} py_array;

/* Fresh arrays of shape points.shape[:-1] + trailing, through the pool for n >= PY_POOL_POINTS. */
static int py_outputs(PyArrayObject *points, npy_intp n, int count, const py_array *arrays,
                      PyArrayObject **out)
{
    npy_intp dims[NPY_MAXDIMS];
    int i, k, lead = PyArray_NDIM(points) - 1, failed = 0;
    PyObject *previous = NULL;
    if (lead + 2 > NPY_MAXDIMS) return -1;
    memcpy(dims, PyArray_DIMS(points), (size_t)lead * sizeof(npy_intp));
    if (n >= PY_POOL_POINTS) {
        previous = PyDataMem_SetHandler(pool_capsule);
        if (previous == NULL) return -1;
    }
    for (i = 0; i < count && !failed; ++i) {
        for (k = 0; k < arrays[i].ntrailing; ++k) dims[lead + k] = arrays[i].trailing[k];
        out[i] = (PyArrayObject *)PyArray_SimpleNew(lead + arrays[i].ntrailing, dims, arrays[i].type);
        failed = out[i] == NULL;
    }
    if (previous != NULL) {
        PyObject *mine = PyDataMem_SetHandler(previous);
        Py_DECREF(previous);
        if (mine == NULL) return -1;
        Py_DECREF(mine);
    }
    return failed ? -1 : 0;
}

/* Whether every one of n flags is 1. */
static int py_all(npy_intp n, PyArrayObject *flags)
{
    const unsigned char *f = (const unsigned char *)PyArray_DATA(flags);
    return n == 0 || (f[0] && memcmp(f, f + 1, (size_t)(n - 1)) == 0);
}

/* A tuple of the arrays (their references move into it). */
static PyObject *py_tuple(Py_ssize_t count, PyArrayObject *const *items)
{
    Py_ssize_t i;
    PyObject *t = PyTuple_New(count);
    if (t == NULL) {
        for (i = 0; i < count; ++i) Py_DECREF(items[i]);
        return NULL;
    }
    for (i = 0; i < count; ++i) PyTuple_SET_ITEM(t, i, (PyObject *)items[i]);
    return t;
}

/* The numpy function with the same arguments. An Exception raised on the way here (a conversion that
   failed) is dropped: the numpy function raises its own; a BaseException (KeyboardInterrupt) is not. */
static PyObject *py_fallback(int index, PyObject *const *args, Py_ssize_t nargs, PyObject *kwnames)
{
    if (PyErr_Occurred()) {
        if (!PyErr_ExceptionMatches(PyExc_Exception)) return NULL;
        PyErr_Clear();
    }
    return PyObject_Vectorcall(py_numpy[index], args, (size_t)nargs, kwnames);
}
"""

INIT = r"""
static struct PyModuleDef py_module = {
    PyModuleDef_HEAD_INIT, "{module}", {doc}, -1, py_methods, NULL, NULL, NULL, NULL
};

PyMODINIT_FUNC PyInit_{module}(void)
{
    PyObject *module, *numpy_module;
    int i;
    import_array();
    pool_capsule = PyCapsule_New(&pool_handler, "mem_handler", NULL);
    if (pool_capsule == NULL) return NULL;
    numpy_module = PyImport_ImportModule("{numpy_module}");
    if (numpy_module == NULL) return NULL;
    for (i = 0; i < PY_FUNCTIONS; ++i) {
        py_numpy[i] = PyObject_GetAttrString(numpy_module, py_methods[i].ml_name);
        if (py_numpy[i] == NULL) {
            Py_DECREF(numpy_module);
            return NULL;
        }
    }
    Py_DECREF(numpy_module);
    module = PyModule_Create(&py_module);
    if (module == NULL) return NULL;
    if (PyModule_AddStringConstant(module, "SOURCE_DIGEST", CAT_PY_SOURCE_DIGEST) < 0) {
        Py_DECREF(module);
        return NULL;
    }
    return module;
}
"""


HEAD = """/*
 * catadioptric_py.c -- the CPython extension catadioptric._ext: the batch functions of catadioptric.c
 * behind the interface of the numpy module (printed by codegen/emit_pyext.py, which says how). Built by
 * setup.py with numpy's headers; catadioptric.fast imports it, or the numpy functions where it is missing.
 */"""


def source(functions: list[Lowered], first_line: str) -> str:
    """The text of ``catadioptric_py.c``."""
    batch = batch_functions(functions)
    doc = (f"The C batch functions of catadioptric.c with the interface of the numpy module ({NUMPY_MODULE}):"
           f" {', '.join(lw.name for lw in batch)}. Imported through catadioptric.fast, which checks "
           "SOURCE_DIGEST against the sources beside it.")
    lines = [first_line, *HEAD.split("\n"), f"#define PY_FUNCTIONS {len(batch)}"]
    lines += FRAME.strip("\n").split("\n")
    for i, lw in enumerate(batch):
        lines += ["", *_function(lw, i)]
    lines += ["", "static PyMethodDef py_methods[] = {"]
    for lw in batch:
        flags = "METH_FASTCALL | METH_KEYWORDS"
        lines += [f'    {{"{lw.name}", (PyCFunction)(void (*)(void))py_{lw.name}, {flags},',
                  *_literal(_docstring(lw), "     "), "    },"]
    pool_doc = ("_pool($module, release=False, /)\n--\n\nThe number and bytes of the output buffers kept "
                "for reuse (after releasing them all if release).")
    lines += ['    {"_pool", (PyCFunction)(void (*)(void))py_pool, METH_FASTCALL,',
              *_literal(pool_doc, "     "), "    },",
              "    {NULL, NULL, 0, NULL}", "};"]
    init = (INIT.replace("{module}", MODULE).replace("{numpy_module}", NUMPY_MODULE)
            .replace("{doc}", "\n".join(_literal(doc, "    ")).strip()))
    lines += init.rstrip("\n").split("\n")
    return "\n".join(lines) + "\n"
