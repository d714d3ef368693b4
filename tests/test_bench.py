"""The benchmark runs (``--quick``) and its accuracy column tells a good formula from a broken one.

Speed is not asserted here (it belongs to the benchmark, not to a test); what is asserted is that every
entry is measured and that the worst-ULP column is what the accuracy tests say of the generated code and
what the cancellation says of the hand-written formula near the axis.
"""

from __future__ import annotations

import math
import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
ENTRIES = ("copy of the same bytes", "C batch (generated)", "C batch, -march=native", "C batch, SSE2 only",
           "numpy (generated)", "numpy (hand-written)", "numpy (hand, same outputs)",
           "cv2.omnidir.projectPoints")
COPY = ENTRIES[0]
ROW = re.compile(r"^(warm|interleaved)\s+(\d+) (.+?)\s{2,}(\S+)\s+(\S+)\s+(?:-|(\S+); (\S+))$")


def test_quick_benchmark_measures_every_entry():
    r = subprocess.run([sys.executable, str(ROOT / "bench" / "bench_projection.py"), "--quick"],
                       capture_output=True, text=True, timeout=600, check=False)
    assert r.returncode == 0, r.stderr
    assert r.stdout.startswith("machine: ")
    rows = [m.groups() for m in map(ROW.match, r.stdout.splitlines()) if m]
    # an entry is missing only if its build failed, and the bench says so
    no_native = "no build with -march=native" in r.stdout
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
    assert "numpy generated / hand-written:" in r.stdout
