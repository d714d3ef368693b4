"""Every benchmark in one run, then one table of the goals of issue 14 with what this run measured.

    python bench/run.py [--quick]        (make bench)

Sections, each printed as it runs (see each module's docstring):

1. bench/bench_projection.py: the projection, every implementation, points/s and worst ULP;
2. bench/batch.py: every C batch function over a copy of its own bytes, and the same functions from
   Python (catadioptric.fast) over the C call;
3. bench/numpy_vs_hand.py: the generated numpy over hand-written numpy (projection, lift);
4. bench/checker.py: `check` in a new process, and the whole verification (not with --quick).

Every ratio's baseline is measured in this run, interleaved with the entry (see the modules). No speed is
asserted anywhere in the tests; the summary says, per goal, whether this run met it.
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parent))

import batch  # noqa: E402
import bench_projection  # noqa: E402
import checker  # noqa: E402
import numpy_vs_hand  # noqa: E402

#: the goals of issue 14 on this machine
COPY_GOAL, PY_GOAL, OVERHEAD_GOAL_US, NUMPY_GOAL, CHECK_GOAL_S, VERIFY_GOAL_S = 1.3, 1.3, 2.0, 1.0, 1.0, 45.0


def summary(
    b: dict[str, Any], nv: dict[int, dict[str, float]], ch: dict[str, Any]
) -> list[tuple[str, str, str]]:
    """(goal, measured, met) rows."""
    rows: list[tuple[str, str, str]] = []

    def row(goal: str, value: float | None, limit: float, fmt: str = "{:.2f}") -> None:
        if value is None:
            rows.append((goal, "not measured", "no"))
        else:
            rows.append((goal, fmt.format(value), "yes" if value <= limit else "no"))

    n = b["n"]
    for name, ratio in b["copy"].items():
        row(f"cat_{name}_batch / copy of its bytes, N = {n} (<= {COPY_GOAL})", ratio, COPY_GOAL)
    for name in b["copy"]:
        row(f"Python / C, {name}, N = {n} (<= {PY_GOAL})", b["python"].get(name), PY_GOAL)
        row(f"Python extra, {name}, N = 1000 (<= {OVERHEAD_GOAL_US} us)", b["overhead"].get(name),
            OVERHEAD_GOAL_US, "{:.2f} us")
    for size, r in nv.items():
        for f in ("projection", "lift"):
            row(f"numpy generated / hand-written, {f}, N = {size} (<= {NUMPY_GOAL})", r[f], NUMPY_GOAL)
    for r in ch["check"]:
        goal = f"check {r['quantity']} '{r['formula']}' (<= {CHECK_GOAL_S} s; median)"
        row(goal, r["median"], CHECK_GOAL_S, "{:.2f} s")
    if ch["verify"] is not None:
        row(f"make verify, nothing cached, {os.cpu_count()} cores (<= {VERIFY_GOAL_S:.0f} s)", ch["verify"],
            VERIFY_GOAL_S, "{:.1f} s")
    return rows


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true", help="small sizes, few rounds, no full verification")
    args = ap.parse_args(argv)
    flags = ["--quick"] if args.quick else []
    print("== 1. the projection: every implementation, points/s and worst ULP")
    bench_projection.main(flags)
    print("\n== 2. C batch functions over a copy of their own bytes; Python over C")
    b = batch.main(flags)
    print("\n== 3. generated numpy over hand-written numpy")
    nv = numpy_vs_hand.main(flags)
    print("\n== 4. the checker")
    ch = checker.main(flags)
    print("\n== summary: the goals of issue 14, this run")
    rows = summary(b, nv, ch)
    width = max(len(g) for g, _, _ in rows)
    print(f"{'goal':<{width}} {'measured':>12} {'met':>4}")
    for goal, value, met in rows:
        print(f"{goal:<{width}} {value:>12} {met:>4}")
    met = sum(m == "yes" for _, _, m in rows)
    print(f"goals met: {met} of {len(rows)}")
    print(f"(the machine's speed in this run: import sympy in a new process {ch['import_sympy']:.2f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
