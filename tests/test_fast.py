"""catadioptric.fast: the C batch functions behind the numpy module's interface (catadioptric._ext).

Everything here compares catadioptric.fast with the numpy module it stands in for, bit for bit: values, NaN
payloads, masks, dtypes, shapes, the returned tuple, the exceptions and their messages. The checkout's
build is the editable install's (make ext rebuilds it when its sources change); a build from other sources
is refused by catadioptric.fast, and the first two tests say so instead of comparing numpy with itself.
"""

from __future__ import annotations

import inspect
import shutil
import subprocess
import sys
import threading
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from catadioptric import fast
from catadioptric._gen import catadioptric_np as npm

from codegen.functions import specs
from codegen.generate import GEN_DIR

SPECS = {s.name: s for s in specs()}
#: the functions with a C batch form (a point input, no fit), as codegen.emit_pyext.batch_functions
BATCH = [s.name for s in SPECS.values() if s.point is not None and s.reduction is None]
REBUILD = "run `make ext` (or `pip install -e .`)"

#: hyperbolic, parabolic, perspective, l + m < 0, l + m tiny, huge m, tiny l (the last three: careful forms)
PARAMS = [(0.8, 0.9), (1.0, 0.5), (0.0, 1.0), (0.5, -1.2), (1.0, -1.0 + 2.0**-60), (0.3, 1e200),
          (2.0**-110, 3.0)]


def dim(name: str) -> int:
    point = SPECS[name].point
    assert point is not None
    return len(point.symbols)


def points(name: str, n: int, seed: int = 0) -> np.ndarray:
    """n points of the function's input with the edge cases a batch must flag or get right: NaN, inf, 0,
    -0, huge, tiny, subnormal components; the strict functions (line images) get finite nonzero ones."""
    rng = np.random.default_rng(seed)
    d = dim(name)
    p = rng.normal(size=(n, d)) * rng.choice([1.0, 1e-3, 1e3], size=(n, 1))
    special = [np.full(d, 1e300), np.full(d, 2.0**-1070), np.r_[np.zeros(d - 1), 1e-200],
               np.r_[1e-300, np.full(d - 1, 1e300)], np.r_[-0.0, np.ones(d - 1)]]
    if not SPECS[name].strict_point:
        special += [np.full(d, np.nan), np.r_[np.inf, np.ones(d - 1)], np.zeros(d), -np.zeros(d)]
    for i, row in enumerate(special[: n // 2]):
        p[(7 * i + 3) % n] = row
    return p


def outcome(fn: Any, *args: Any, **kwargs: Any) -> tuple[str, Any]:
    """("ok", the result) or ("raised", (type, message))."""
    try:
        return "ok", fn(*args, **kwargs)
    except Exception as exc:  # noqa: BLE001 - the exception itself is what is compared
        return "raised", (type(exc), str(exc))


def assert_same(a: tuple[str, Any], b: tuple[str, Any]) -> None:
    """Two outcomes are the same: the same exception and message, or the same arrays bit for bit."""
    assert a[0] == b[0], (a, b)
    if a[0] == "raised":
        assert a[1] == b[1]
        return
    x, y = a[1], b[1]
    assert type(x) is type(y), (type(x), type(y))
    xs, ys = (x, y) if isinstance(x, tuple) else ((x,), (y,))
    assert len(xs) == len(ys)
    for u, v in zip(xs, ys, strict=True):
        assert type(u) is type(v) is np.ndarray
        assert (u.dtype, u.shape) == (v.dtype, v.shape)
        assert u.tobytes() == v.tobytes(), "not the same bits"  # NaN payloads, signed zeros, masks


def both(name: str, *args: Any, **kwargs: Any) -> None:
    assert_same(outcome(getattr(fast, name), *args, **kwargs), outcome(getattr(npm, name), *args, **kwargs))


# -- the build in use ---------------------------------------------------------------------------------------


def test_the_checkout_uses_the_compiled_module():
    assert fast.BACKEND == "c", fast.FALLBACK_REASON
    assert fast.FALLBACK_REASON is None


def test_the_compiled_module_is_built_from_the_committed_sources():
    """The digest compiled in by setup.py is the one catadioptric.fast computes from codegen/gen/ now."""
    from catadioptric import _ext

    assert _ext.SOURCE_DIGEST == fast.source_digest(GEN_DIR), f"catadioptric._ext is stale: {REBUILD}"


def test_a_build_from_other_sources_is_refused(tmp_path):
    for name in fast.SOURCES:
        shutil.copy(GEN_DIR / name, tmp_path / name)
    assert fast.load_extension(tmp_path)[0] is not None
    c = tmp_path / "catadioptric.c"
    c.write_bytes(c.read_bytes().replace(b"CAT_OK", b"CAT_OK ", 1))
    module, reason = fast.load_extension(tmp_path)
    assert module is None and "stale" in str(reason)
    (tmp_path / "catadioptric.h").unlink()
    module, reason = fast.load_extension(tmp_path)
    assert module is None and "cannot be read" in str(reason)


def test_missing_extension_falls_back_to_numpy_and_says_so():
    """A process without the compiled module (as after an install without a compiler)."""
    code = (
        "import sys, warnings\n"
        "sys.modules['catadioptric._ext'] = None  # import fails as if it were not built\n"
        "with warnings.catch_warnings(record=True) as caught:\n"
        "    warnings.simplefilter('always')\n"
        "    from catadioptric import fast\n"
        "from catadioptric._gen import catadioptric_np as npm\n"
        "assert all(getattr(fast, n) is getattr(npm, n) for n in npm.__all__)\n"
        "S, valid = fast.lift(0.8, 0.9, [[0.1, 0.2]])\n"
        "said = [str(w.message) for w in caught if w.category is RuntimeWarning]\n"
        "print(fast.BACKEND, bool(valid[0]), said)\n"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    backend, valid, rest = done.stdout.split(" ", 2)
    assert (backend, valid) == ("numpy", "True")
    assert "catadioptric.fast uses the numpy functions: the C extension catadioptric._ext is not " \
           "built" in rest


# -- the interface ------------------------------------------------------------------------------------------


def test_the_same_names_as_the_numpy_module():
    from catadioptric import _ext

    assert fast.__all__ == npm.__all__
    assert set(BATCH) == {"spherical_projection", "projection_jacobian", "lift", "line_image_conic",
                          "line_image_axes", "line_image_foci"}
    for name in fast.__all__:
        expected = getattr(_ext, name) if name in BATCH else getattr(npm, name)
        assert getattr(fast, name) is expected, name


@pytest.mark.parametrize("name", BATCH)
def test_signature_and_docstring_are_the_numpy_function_s(name):
    c, py = inspect.signature(getattr(fast, name)), inspect.signature(getattr(npm, name))
    assert [(p.name, p.kind, p.default) for p in c.parameters.values()] == [
        (p.name, p.kind, p.default) for p in py.parameters.values()
    ]
    doc = getattr(fast, name).__doc__
    assert f"cat_{name}_batch" in doc
    assert getattr(npm, name).__doc__.split("\n")[0] in doc  # the summary line


# -- bit for bit --------------------------------------------------------------------------------------------


@pytest.mark.parametrize("name", BATCH)
@pytest.mark.parametrize("lm", PARAMS, ids=lambda lm: f"l={lm[0]:.3g},m={lm[1]:.3g}")
def test_bit_for_bit_on_every_shape(name, lm):
    l, m = lm
    p = points(name, 600)
    masks = [{}] if SPECS[name].returned_masks is None else [{}, {"return_masks": True}]
    for kw in masks:
        for shaped in (p, p[0], p[5], p.reshape(20, 30, -1), p[:0], np.zeros((4, 0, p.shape[1])), p[:1]):
            both(name, l, m, shaped, **kw)


@pytest.mark.parametrize("name", BATCH)
def test_bit_for_bit_on_large_batches(name):
    """Above the pool's threshold (32768 points: the outputs come from its buffers, the GIL is released)."""
    p = points(name, 50_000, seed=1)
    for l, m in PARAMS[:3]:
        both(name, l, m, p)


@pytest.mark.parametrize("name", ["line_image_conic", "line_image_axes", "line_image_foci"])
def test_a_bad_point_of_a_strict_function_raises_the_numpy_error(name):
    p = points(name, 100)
    for bad in (np.nan, np.inf, 0.0):
        q = p.copy()
        q[17] = bad
        assert outcome(getattr(npm, name), 0.8, 0.9, q)[0] == "raised"
        both(name, 0.8, 0.9, q)
        both(name, 0.8, 0.9, q, return_masks=True)


# -- arguments ----------------------------------------------------------------------------------------------


BAD_PARAMETERS = [np.nan, np.inf, -np.inf, 2.0, -0.5, "0.5", 1 + 1j, np.array([0.5]), np.float32(0.5),
                  np.float64(0.5), np.array(0.5), True, 10**400, 1, 0, None]


@pytest.mark.parametrize("name", BATCH)
def test_parameters_as_the_numpy_function_takes_or_refuses_them(name):
    p = points(name, 10)
    for v in BAD_PARAMETERS:
        both(name, v, 0.9, p)
        both(name, 0.8, v, p)
    both(name, 0.5, -0.5, p)  # l + m = 0
    both(name, 0.5, -0.5, p[:0])  # refused without a point too


@pytest.mark.parametrize("name", BATCH)
def test_points_as_the_numpy_function_takes_or_refuses_them(name):
    d = dim(name)
    p = points(name, 40)
    big = np.asfortranarray(points(name, 60).reshape(3, 20, d))
    with np.errstate(over="ignore"):  # 1e300 as float32 is inf, as the numpy function sees it too
        single = p.astype(np.float32)
    cases: list[Any] = [
        p[::2], p[:, ::-1].copy()[:, ::-1], big, p.astype(">f8"), single, p.tolist(),
        p[0].tolist(), np.arange(4 * d).reshape(4, d), np.arange(4 * d, dtype=np.uint8).reshape(4, d),
        np.ones((3, d), dtype=bool), np.full((2, d), 2**62, dtype=np.int64),
        p.astype(object), p.astype(complex), p.astype(str), np.ones((4, d + 1)), np.ones(d + 1), 1.0,
        np.float64(2.0), [[1.0] * d, [1.0] * (d - 1)], "points", None, np.ma.masked_array(p),
    ]
    for c in cases:
        both(name, 0.8, 0.9, c)


@pytest.mark.parametrize("name", BATCH)
def test_keywords_and_wrong_calls_as_the_numpy_function(name):
    s = SPECS[name]
    assert s.point is not None
    p = points(name, 8)
    kw = {s.params[0].name: 0.8, s.params[1].name: 0.9, s.point.name: p}
    both(name, **kw)
    both(name, 0.8, **{k: v for k, v in list(kw.items())[1:]})
    both(name, 0.8, 0.9)
    both(name, 0.8, 0.9, p, p)
    both(name, 0.8, 0.9, p, bogus=1)
    both(name, 0.8, 0.9, p, **{s.params[0].name: 0.8})
    if s.returned_masks is not None:
        for flag in (False, True, 0, 1, np.True_, [], [0], np.array([True, False])):
            both(name, 0.8, 0.9, p, return_masks=flag)
        both(name, 0.8, 0.9, p, True)  # return_masks is keyword-only
    else:
        both(name, 0.8, 0.9, p, return_masks=True)


# -- the buffer pool and the released GIL -------------------------------------------------------------------


def test_pooled_buffers_never_overwrite_a_live_result():
    from catadioptric import _ext

    _ext._pool(True)
    n = 40_000
    X = [points("spherical_projection", k, seed=k) for k in (n, n, n + 1, n)]
    kept = fast.spherical_projection(0.8, 0.9, X[0], return_masks=True)
    copy = [a.copy() for a in kept]
    for x in X[1:]:  # each result is dropped at once: its buffers go back to the pool
        both("spherical_projection", 0.8, 0.9, x, return_masks=True)
        fast.projection_jacobian(0.8, 0.9, x)
    assert _ext._pool()[0] > 0  # the dropped results' buffers are kept for the next call
    for a, b in zip(kept, copy, strict=True):
        assert a.tobytes() == b.tobytes()
    again = fast.spherical_projection(0.8, 0.9, X[1], return_masks=True)
    assert_same(("ok", again), ("ok", npm.spherical_projection(0.8, 0.9, X[1], return_masks=True)))
    assert again[0].flags.owndata and again[0].flags.writeable
    again[0].resize((2 * n, 2), refcheck=False)  # an ordinary owning array: numpy reallocates it
    assert np.array_equal(again[0][:n], npm.spherical_projection(0.8, 0.9, X[1])[0], equal_nan=True)
    del again, kept
    assert _ext._pool(True) == (0, 0)
    assert _ext._pool() == (0, 0)


def test_calls_from_threads():
    X = points("lift", 100_000, seed=2)
    expected = npm.lift(0.8, 0.9, X)
    results: list[Any] = []

    def work() -> None:
        for _ in range(3):
            results.append(fast.lift(0.8, 0.9, X))

    threads = [threading.Thread(target=work) for _ in range(3)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert len(results) == 9
    for r in results:
        assert_same(("ok", r), ("ok", expected))


# -- the generated source -----------------------------------------------------------------------------------


def test_the_extension_source_compiles_without_warnings(tmp_path):
    import sysconfig

    cmd = ["gcc", "-std=c99", "-Wall", "-Wextra", "-Werror", "-fsyntax-only", f"-I{GEN_DIR}",
           f"-I{np.get_include()}", f"-I{sysconfig.get_paths()['include']}",
           str(GEN_DIR / "catadioptric_py.c")]
    done = subprocess.run(cmd, capture_output=True, text=True, check=False)
    assert done.returncode == 0, done.stderr


def test_every_batch_function_is_in_the_extension_source():
    text = (GEN_DIR / "catadioptric_py.c").read_text()
    for name in BATCH:
        assert f"status = cat_{name}_batch(" in text, name
        assert f'{{"{name}", ' in text, name
    assert Path(GEN_DIR / "catadioptric_py.c").read_text().splitlines()[0].startswith("/* GENERATED")


@pytest.mark.parametrize("name", BATCH)
def test_no_reference_is_leaked_on_any_path(name):
    """The arguments' reference counts after many calls of the C path and of each way to the numpy one."""
    p = points(name, 20)
    l, m = 0.8, 0.9
    calls = [lambda: getattr(fast, name)(l, m, p), lambda: getattr(fast, name)(l, m, p.tolist()),
             lambda: getattr(fast, name)(2.0, m, p), lambda: getattr(fast, name)(l, m, p, bogus=p),
             lambda: getattr(fast, name)(l, m, np.zeros_like(p))]
    before = sys.getrefcount(p), sys.getrefcount(l), sys.getrefcount(m)
    for call in calls:
        for _ in range(300):
            outcome(call)
    assert (sys.getrefcount(p), sys.getrefcount(l), sys.getrefcount(m)) == before
