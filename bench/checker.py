"""How fast the checker answers: `check` in a new process, and the whole verification.

    python bench/checker.py [--quick]

* ``check``: the README's three examples, each run in a new Python process ``runs`` times (median and
  best wall time). Every run after the first may read the derivation cache of ``check``
  (proofs/kernel/cache.py); the first run of each example starts from an empty cache directory, and its
  time is printed too.
* ``verify`` (skipped with --quick): ``python -m proofs`` on every claim and catalog entry, writing its
  reports into a temporary directory, with an empty cache directory: nothing cached between runs.
* A reference for these absolute times: ``import sympy`` in a new process (median of 5), most of a
  check's start-up. On this shared machine it took 0.45 s at one hour and 0.8 s a few hours later, so
  absolute times of different runs compare only with this line beside them.
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent

#: the README's examples: (quantity, formula, expected exit status)
EXAMPLES = (
    ("theorem1.hyperbolic.l", r"\frac{2\epsilon}{1+\epsilon^2}", 0),
    ("theorem1.hyperbolic.l", r"\frac{2\epsilon}{1-\epsilon^2}", 1),
    ("line_image.foci", r"((l+m)n_x, (l+m)n_y, (-1)^i\sqrt{1-l^2}-n_z)", 0),
)


def _run(args: list[str], env: dict[str, str], expect: int, timeout: float) -> float:
    t0 = time.perf_counter()
    done = subprocess.run([sys.executable, "-m", "proofs", *args], cwd=ROOT, env=env, capture_output=True,
                          text=True, timeout=timeout, check=False)
    wall = time.perf_counter() - t0
    if done.returncode != expect:
        raise RuntimeError(f"python -m proofs {' '.join(args)}: exit {done.returncode}, expected {expect}\n"
                           f"{done.stdout}{done.stderr}")
    return wall


def check_times(runs: int) -> list[dict[str, Any]]:
    rows = []
    for quantity, formula, expect in EXAMPLES:
        with tempfile.TemporaryDirectory() as cache:
            env = {**os.environ, "CATADIOPTRIC_CACHE": cache, "PYTHONPATH": str(ROOT)}
            cold = _run(["check", quantity, formula], env, expect, 120)
            warm = [_run(["check", quantity, formula], env, expect, 120) for _ in range(runs)]
        rows.append({"quantity": quantity, "formula": formula, "cold": cold,
                     "median": statistics.median(warm), "best": min(warm)})
    return rows


def sympy_import_time(runs: int = 5) -> float:
    """Median wall seconds of ``python -c "import sympy"`` in a new process (the machine's speed now)."""
    times = []
    for _ in range(runs):
        t0 = time.perf_counter()
        subprocess.run([sys.executable, "-c", "import sympy"], check=True, timeout=120)
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def verify_time() -> float:
    with tempfile.TemporaryDirectory() as tmp:
        env = {**os.environ, "CATADIOPTRIC_CACHE": str(Path(tmp) / "cache"), "PYTHONPATH": str(ROOT)}
        return _run(["--json", str(Path(tmp) / "report.json"), "--report", str(Path(tmp) / "REPORT.md")],
                    env, 0, 900)


def main(argv: list[str] | None = None) -> dict[str, Any]:
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true", help="fewer runs, no full verification")
    args = ap.parse_args(argv)
    runs = 3 if args.quick else 7
    print(f"check in a new process (wall seconds; median and best of {runs}, "
          "and the first with an empty cache)")
    print(f"{'quantity':<24} {'formula':<48} {'median':>7} {'best':>6} {'empty cache':>12}")
    rows = check_times(runs)
    for r in rows:
        print(f"{r['quantity']:<24} {r['formula']:<48} {r['median']:>7.2f} {r['best']:>6.2f} "
              f"{r['cold']:>12.2f}")
    result: dict[str, Any] = {"check": rows, "verify": None, "import_sympy": sympy_import_time()}
    print(f"reference: import sympy in a new process {result['import_sympy']:.2f} s (median of 5)")
    if not args.quick:
        result["verify"] = verify_time()
        cores = os.cpu_count()
        print(f"make verify (python -m proofs, empty cache, {cores} cores): {result['verify']:.1f} s")
    return result


if __name__ == "__main__":
    main()
