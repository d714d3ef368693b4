"""The numpy emitter's storage plan (codegen.emit_numpy._flat_block): buffers written only once dead.

The bit-for-bit agreement of the generated module with C is tested in tests/test_fast.py and
tests/test_generated_bits.py; these tests pin the rule for the rows of a fast form's private arrays (its
copy of the points and their squares), which become buffers once dead, and only when nothing else reads
them.
"""

from __future__ import annotations

import numpy as np

from codegen.emit_numpy import _flat_block

PRIVATE = {"P_t": {0: "x", 1: "y"}, "P_t_squared": {}}
ARRAYS = {"x", "y", "P_t", "P_t_squared"}


def _run(lines: list[str], x: np.ndarray, y: np.ndarray, constants: dict[str, str]) -> dict[str, object]:
    """Execute the printed lines as the fast form does (rows of private arrays bound first)."""
    P_t = np.array([x, y])
    env: dict[str, object] = {"numpy": np, "P_t": P_t, "P_t_squared": np.square(P_t)}
    env |= {"x": P_t[0], "y": P_t[1]}
    env |= {name: np.array(eval(literal)) for literal, name in constants.items()}  # noqa: S307
    env |= {f"_{f}": getattr(np, f) for f in ("add", "subtract", "multiply", "negative", "absolute", "where")}
    exec("\n".join(lines), env)  # noqa: S102
    return env


def test_dead_private_rows_are_reused():
    # u = x^2 + y^2 reads two rows of the squares, dead afterwards: u is written into the first
    pairs = [("u", "P_t_squared[0] + P_t_squared[1]"), ("v", "u*x"), ("w", "v - y")]
    lines = _flat_block(pairs, set(ARRAYS), {}, ["w"], {}, "_B", PRIVATE)
    assert any("out=_v0" in ln for ln in lines), lines
    # x dies at v = u*x: v is written into x (or u), w into y's row or a dead buffer; never a fresh array
    assert not any(ln.startswith(("v = ", "w = ")) and "out=" not in ln for ln in lines), lines
    x, y = np.array([1.0, -2.0, 3.5]), np.array([0.25, 4.0, -1.0])
    assert np.array_equal(_run(lines, x, y, {})["w"], (x * x + y * y) * x - y)


def test_without_private_nothing_of_the_points_is_written():
    pairs = [("u", "P_t_squared[0] + P_t_squared[1]"), ("v", "u*x"), ("w", "v - y")]
    lines = _flat_block(pairs, set(ARRAYS), {}, ["w"], {}, "_B")
    assert not any(f"out={n}" in ln for ln in lines for n in ("x", "y", "_v0", "_v1")), lines


def test_a_row_read_whole_or_twice_is_never_written():
    # P_t read whole by a call kept whole: none of its rows is a buffer
    pairs = [("u", "x + y"), ("s", "numpy.sum(P_t)"), ("w", "u*s")]
    lines = _flat_block(pairs, set(ARRAYS), {}, ["w"], {}, "_B", PRIVATE)
    assert not any(f"out={n}" in ln for ln in lines for n in ("x", "y")), lines
    # the same row of the squares bound to two names: neither is a buffer (the other would see the write)
    pairs = [("a", "P_t_squared[0]"), ("b", "P_t_squared[0]"), ("u", "a + 1.0"), ("w", "u*b")]
    constants: dict[str, str] = {}
    lines = _flat_block(pairs, set(ARRAYS), {}, ["w"], constants, "_B", PRIVATE)
    assert not any(f"out={n}" in ln for ln in lines for n in ("a", "b")), lines
    x, y = np.array([1.0, -2.0, 3.5]), np.array([0.25, 4.0, -1.0])
    assert np.array_equal(_run(lines, x, y, constants)["w"], (x * x + 1.0) * (x * x))


def test_a_row_that_is_a_result_is_kept():
    pairs = [("u", "P_t_squared[0]"), ("w", "u + x")]
    lines = _flat_block(pairs, set(ARRAYS), {}, ["u", "w"], {}, "_B", PRIVATE)
    assert not any("out=u" in ln for ln in lines), lines


def test_select_helpers_are_numpy_s_own_calls():
    """The fast forms' where, putmask and count_nonzero: the implementations numpy's public functions
    dispatch to for ndarrays (no __array_function__ step), or the public functions themselves."""
    from codegen.gen import catadioptric_np as gen

    helpers = {"_where": np.where, "_putmask": np.putmask, "_count_nonzero": np.count_nonzero}
    for helper, public in helpers.items():
        assert getattr(gen, helper) is getattr(public, "_implementation", public)
    c = np.array([True, False, True])
    a, b = np.array([1.0, -0.0, np.nan]), np.array([-0.0, 2.0, 3.0])
    assert np.array_equal(gen._where(c, a, b).view(np.int64), np.where(c, a, b).view(np.int64))
    out = b.copy()
    gen._putmask(out, c, a)
    assert np.array_equal(out.view(np.int64), np.where(c, a, b).view(np.int64))
    assert gen._count_nonzero(c) == 2
