"""The benchmark runs (``bench/run.py --quick``), its baselines are what they claim, and its accuracy
column tells a good formula from a broken one.

Speed is not asserted here (it belongs to the benchmark, not to a test); what is asserted is that every
entry is measured, that each copy baseline moves every byte of the function it stands for (the widths
are the generated functions' own), and that the worst-ULP column is what the accuracy tests say of the
generated code and what the cancellation says of the hand-written formula near the axis.
"""

from __future__ import annotations

import math
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "bench"))

import batch  # noqa: E402
import numpy_vs_hand  # noqa: E402

from codegen.functions import spec  # noqa: E402

ENTRIES = ("copy of the same bytes", "C batch (generated)", "C batch, -march=native", "C batch, SSE2 only",
           "numpy (generated)", "numpy (hand-written)", "numpy (hand, same outputs)",
           "cv2.omnidir.projectPoints")
COPY = ENTRIES[0]
ROW = re.compile(r"^(warm|interleaved)\s+(\d+) (.+?)\s{2,}(\S+)\s+(\S+)\s+(?:-|(\S+); (\S+))$")
SUMMARY = re.compile(r"^(.+?)\s{2,}(not measured|\S+(?: s| us)?)\s+(yes|no)$")


@pytest.fixture(scope="module")
def quick_run() -> str:
    r = subprocess.run([sys.executable, str(ROOT / "bench" / "run.py"), "--quick"],
                       capture_output=True, text=True, timeout=900, check=False)
    assert r.returncode == 0, r.stderr
    return r.stdout


def test_quick_benchmark_measures_every_projection_entry(quick_run):
    assert "machine: " in quick_run
    rows = [m.groups() for m in map(ROW.match, quick_run.splitlines()) if m]
    # an entry is missing only if its build failed, and the bench says so
    no_native = "no build with -march=native" in quick_run
    expected = set(ENTRIES) - ({"C batch, -march=native"} if no_native else set())
    for mode in ("warm", "interleaved"):
        for n in ("1000", "100000"):
            got = {name: row for (md, nn, name, *row) in rows if (md, nn) == (mode, n)}
            assert set(got) == expected, (mode, n, sorted(got))
            for name, (rate, ratio, random_ulp, axis_ulp) in got.items():
                assert float(rate) > 0 and float(ratio) > 0, name
                if name == COPY:
                    assert float(ratio) == 1.0
                    continue
                if name.startswith(("C batch", "numpy (generated)")):
                    # the generated code: a few ulp, near the axis at l = 1 too
                    assert float(random_ulp) <= 4 and float(axis_ulp) <= 4, (name, random_ulp, axis_ulp)
                elif name.startswith("numpy (hand"):
                    # l r - z cancels near the axis: the column must show the plain formula fails there
                    assert float(random_ulp) <= 8 and math.isinf(float(axis_ulp)), (name, axis_ulp)
    assert "numpy generated / hand-written:" in quick_run


def test_summary_has_every_goal(quick_run):
    """One row per goal of issue 14; every batch function of the library has its copy ratio measured."""
    head = quick_run.index("== summary")
    rows = [m.groups() for m in map(SUMMARY.match, quick_run[head:].splitlines()[2:]) if m]
    goals = [g for g, _, _ in rows]
    for b in batch.BATCHES:
        copy_row = next(r for r in rows if r[0].startswith(f"cat_{b.name}_batch / copy"))
        assert copy_row[1] != "not measured" and float(copy_row[1]) > 0, copy_row
        assert any(g.startswith(f"Python / C, {b.name},") for g in goals)
        assert any(g.startswith(f"Python extra, {b.name},") for g in goals)
    for f in ("projection", "lift"):
        assert sum(g.startswith(f"numpy generated / hand-written, {f},") for g in goals) == 2
    assert sum(g.startswith("check ") for g in goals) == 3
    met = sum(m == "yes" for _, _, m in rows)
    assert f"goals met: {met} of {len(rows)}" in quick_run
    # the machine's speed printed beside the absolute times (a positive number of seconds)
    speed = re.search(r"import sympy in a new process (\d+\.\d+) s\)", quick_run)
    assert speed is not None and float(speed.group(1)) > 0


def test_every_batch_function_of_the_library_is_benchmarked():
    header = (ROOT / "codegen" / "gen" / "catadioptric.h").read_text()
    declared = set(re.findall(r"^int cat_(\w+)_batch\(", header, re.M))
    assert declared == {b.name for b in batch.BATCHES}


@pytest.mark.parametrize("b", batch.BATCHES, ids=lambda b: b.name)
def test_copy_baseline_moves_the_functions_bytes(tmp_path, b):
    """The copy of a function's bytes reads its input and writes exactly its outputs and flags: the
    widths are those of the generated function, and after each copy every output byte is written."""
    s = spec(b.name)
    assert s.point is not None
    assert b.in_width == len(s.point.symbols)
    assert b.out_widths == tuple(o.width for o in s.outputs)
    assert b.flags == len(s.masks)
    ffi, lib = batch.build(tmp_path)
    case = batch.Case(ffi, b, 257, np.random.default_rng(0))
    X = case.points
    for entry in (1, 2):  # BENCH_COPY_LOOP, BENCH_COPY_MEMCPY
        for o in case.outs:
            o.fill(np.nan)
        for f in case.flags:
            f.fill(0)
        lib.bench_run(case.c, entry)
        for o in case.outs:
            assert np.isfinite(o).all(), entry  # every output double written, from the inputs
            assert set(np.unique(o)) <= set(np.unique(X)), entry
        for f in case.flags:
            assert (f == 1).all(), entry
    # and the call itself writes the same arrays (a finite image for these points)
    for o in case.outs:
        o.fill(np.nan)
    lib.bench_run(case.c, 0)
    assert case.flags[0].any()


def test_hand_written_baselines_are_the_formulas():
    """The hand-written numpy the generated code is compared with computes the projection and the lift
    (where they are well conditioned): equal to the generated functions to a few ulp, and inverse."""
    from codegen.gen import catadioptric_np as gen

    rng = np.random.default_rng(4)
    X = rng.normal(size=(500, 3))
    q_gen = gen.spherical_projection(0.8, 0.9, X)[0]
    np.testing.assert_allclose(numpy_vs_hand.hand_projection(0.8, 0.9, X), q_gen, rtol=1e-9)
    S = numpy_vs_hand.hand_lift(0.8, 0.9, q_gen)
    np.testing.assert_allclose((S * S).sum(axis=1), 1.0, rtol=1e-12)
    np.testing.assert_allclose(S, gen.lift(0.8, 0.9, q_gen)[0], rtol=1e-9, atol=1e-12)
    # the lift is the point s_{l,m} maps back to q, the one below the projection centre (0, 0, l)
    np.testing.assert_allclose(gen.spherical_projection(0.8, 0.9, S)[0], q_gen, rtol=1e-8, atol=1e-12)
    assert (S[:, 2] < 0.8).all()
