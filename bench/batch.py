"""The generated C batch functions against copies of their own bytes, and the same functions from Python.

    python bench/batch.py [--quick]

Two tables, every number from this run:

* **C batch / copy**: each ``cat_<name>_batch`` at N points (10^6; 10^5 with --quick), built with
  codegen.cbuild.FLAGS into one library with bench/harness.c, which times the call and two copies of the
  same bytes from C in interleaved rounds (a fresh random order per round). The copy of a round is the
  faster of a plain C loop and memcpy/memset (both read every input byte and write every output byte and
  flag). Ratio: the median over the rounds of call / copy.
* **Python / C**: ``catadioptric.fast.<name>`` (the installed package's compiled module) at N = 10^6, its
  time over the C call's (the harness, same inputs, interleaved rounds, median); at N = 10^3 the extra cost
  of the Python call over the C work, in microseconds (means of many calls per round, median over rounds).
  When the compiled module is absent (``catadioptric.fast.BACKEND != "c"``) the table says so.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from codegen import cbuild  # noqa: E402
from codegen.generate import GEN_DIR  # noqa: E402

HARNESS = Path(__file__).resolve().parent / "harness.c"
L, M = 0.8, 0.9  # a hyperbolic mirror (Theorem 1, case 3)



def cdef() -> str:
    """The harness's declarations for cffi: the part of harness.c between its CDEF markers."""
    text = HARNESS.read_text()
    return text[text.index("/* BEGIN CDEF") : text.index("/* END CDEF */")].split("*/", 1)[1]


@dataclass(frozen=True)
class Batch:
    """A batch function as the harness sees it: its id (enum bench_function), widths and a point sampler."""

    name: str
    function: int
    in_width: int
    out_widths: tuple[int, ...]
    flags: int
    points: Callable[[np.random.Generator, int], np.ndarray]


def _scene(rng: np.random.Generator, n: int) -> np.ndarray:
    return rng.normal(size=(n, 3))


def _images(rng: np.random.Generator, n: int) -> np.ndarray:
    """Image points of random scene points (where a camera's pixels are)."""
    X = rng.normal(size=(n, 3))
    r = np.sqrt((X * X).sum(axis=1))
    return (L + M) * X[:, :2] / (L * r - X[:, 2])[:, None]


def _normals(rng: np.random.Generator, n: int) -> np.ndarray:
    """Unit normals of great circles (lines in space through the viewpoint)."""
    v = rng.normal(size=(n, 3))
    return v / np.sqrt((v * v).sum(axis=1))[:, None]


BATCHES = (
    Batch("spherical_projection", 0, 3, (2, 2), 2, _scene),
    Batch("projection_jacobian", 1, 3, (6, 4), 1, _scene),
    Batch("lift", 2, 2, (3,), 1, _images),
    Batch("line_image_conic", 3, 3, (9,), 1, _normals),
    Batch("line_image_axes", 4, 3, (2, 2), 1, _normals),
    Batch("line_image_foci", 5, 3, (4,), 1, _normals),
)


def build(out_dir: Path) -> tuple[Any, Any]:
    """The generated library and the harness, one shared object, the documented flags."""
    import subprocess

    import cffi

    lib_path = out_dir / "libbench.so"
    cmd = ["gcc", *cbuild.FLAGS, f"-I{GEN_DIR}", "-o", str(lib_path), str(GEN_DIR / "catadioptric.c"),
           str(HARNESS), "-lm"]
    done = subprocess.run(cmd, capture_output=True, text=True, check=False)
    if done.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)} failed:\n{done.stderr}")
    ffi = cffi.FFI()
    ffi.cdef(cdef())
    return ffi, ffi.dlopen(str(lib_path))


class Case:
    """One batch function's arrays at n points, and the harness's view of them (kept alive here)."""

    def __init__(self, ffi: Any, b: Batch, n: int, rng: np.random.Generator) -> None:
        self.batch = b
        self.points = np.ascontiguousarray(b.points(rng, n))
        self.outs = [np.empty((n, w)) for w in b.out_widths]
        self.flags = [np.empty(n, np.uint8) for _ in range(b.flags)]
        c = ffi.new("bench_case *")
        c.function, c.l, c.m, c.n = b.function, L, M, n
        self._keep = [ffi.from_buffer("double[]", self.points)]
        setattr(c, "in", self._keep[0])  # the field is named `in`, a Python keyword
        c.in_width = b.in_width
        for k, (o, w) in enumerate(zip(self.outs, b.out_widths, strict=True)):
            self._keep.append(ffi.from_buffer("double[]", o))
            c.out[k], c.out_width[k] = self._keep[-1], w
        for k, f in enumerate(self.flags):
            self._keep.append(ffi.from_buffer("unsigned char[]", f))
            c.flag[k] = self._keep[-1]
        self.c = c


def copy_ratios(ffi: Any, lib: Any, case: Case, rounds: int, reps: int) -> dict[str, float]:
    """Median over rounds of call/copy (copy: the faster of loop and memcpy in that round), points/s."""
    times = np.empty((rounds, 3))
    lib.bench_rounds(case.c, rounds, reps, 12345, ffi.from_buffer("double[]", times))
    call, loop, mem = times[:, 0], times[:, 1], times[:, 2]
    copy = np.minimum(loop, mem)
    n = len(case.points)
    return {
        "ratio": float(np.median(call / copy)),
        "call_rate": n / float(call.min()),
        "copy_rate": n / float(copy.min()),
        "loop_over_memcpy": float(np.median(loop / mem)),
    }


def fast_module() -> Any | None:
    try:
        from catadioptric import fast
    except ImportError:
        return None
    return fast


def python_over_c(ffi: Any, lib: Any, case: Case, fn: Callable[..., Any], rounds: int) -> float:
    """Median over interleaved rounds of (one Python call) / (one C call), same inputs."""
    ratios = []
    X = case.points
    order = np.random.default_rng(3)
    for _ in range(rounds):
        t_py = t_c = 0.0
        for which in order.permutation(2):
            if which == 0:
                t0 = time.perf_counter()
                fn(L, M, X)
                t_py = time.perf_counter() - t0
            else:
                t_c = lib.bench_call_time(case.c, 1)
        ratios.append(t_py / t_c)
    return statistics.median(ratios)


def python_overhead_us(
    ffi: Any, lib: Any, case: Case, fn: Callable[..., Any], rounds: int, reps: int
) -> float:
    """Median over rounds of (mean Python call) - (mean C call), microseconds, at the case's n."""
    diffs = []
    X = case.points
    for _ in range(rounds):
        t0 = time.perf_counter()
        for _ in range(reps):
            fn(L, M, X)
        t_py = (time.perf_counter() - t0) / reps
        t_c = lib.bench_call_time(case.c, reps)
        diffs.append((t_py - t_c) * 1e6)
    return statistics.median(diffs)


def main(argv: list[str] | None = None) -> dict[str, Any]:
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true", help="10^5 points, fewer rounds")
    args = ap.parse_args(argv)
    rng = np.random.default_rng(1)
    ffi, lib = build(Path(tempfile.mkdtemp()))
    n_big = 10**5 if args.quick else 10**6
    rounds = 5 if args.quick else 31
    results: dict[str, Any] = {"n": n_big, "copy": {}, "python": {}, "overhead": {}}
    print(f"compiler flags: {' '.join(cbuild.FLAGS)}")
    print(f"C batch at N = {n_big} against a copy of its own bytes (median of {rounds} interleaved rounds)")
    print(f"{'batch function':<36} {'points/s':>10} {'copy points/s':>14} {'loop/memcpy':>12} "
          f"{'time / copy':>12}")
    cases = {b.name: Case(ffi, b, n_big, rng) for b in BATCHES}
    for name, case in cases.items():
        r = copy_ratios(ffi, lib, case, rounds, 1)
        results["copy"][name] = r["ratio"]
        print(f"{'cat_' + name + '_batch':<36} {r['call_rate']:>10.3g} {r['copy_rate']:>14.3g} "
              f"{r['loop_over_memcpy']:>12.2f} {r['ratio']:>12.2f}")
    fast = fast_module()
    backend = getattr(fast, "BACKEND", None)
    print(f"catadioptric.fast: backend {backend!r}" if fast else "catadioptric.fast: not importable")
    if fast is not None and backend == "c":
        small = {b.name: Case(ffi, b, 1000, rng) for b in BATCHES}
        print(f"{'function':<24} {'Python / C at N = ' + str(n_big):>24} {'extra us at N = 1000':>22}")
        for name, case in cases.items():
            fn = getattr(fast, name)
            ratio = python_over_c(ffi, lib, case, fn, rounds)
            over = python_overhead_us(ffi, lib, small[name], fn, rounds, 200 if args.quick else 2000)
            results["python"][name], results["overhead"][name] = ratio, over
            print(f"{name:<24} {ratio:>24.2f} {over:>22.2f}")
    return results


if __name__ == "__main__":
    main()
