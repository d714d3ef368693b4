"""The layout is a picture of the flow: the kernel stands alone, the paper's results are loaded from above."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_kernel_imports_nothing_above_it():
    code = (
        "import sys, proofs.kernel.engine, proofs.kernel.independent, proofs.kernel.registry, "
        "proofs.kernel.domains, proofs.kernel.geometry\n"
        "above = ('proofs.paper', 'proofs.errata', 'proofs.witnesses')\n"
        "print([m for m in sys.modules if m.startswith(above)])"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT, check=True)
    assert out.stdout.strip() == "[]", out.stdout


def test_kernel_sources_name_no_upper_package():
    for f in (ROOT / "proofs" / "kernel").glob("*.py"):
        text = f.read_text()
        for upper in ("paper", "errata", "witnesses"):
            imports = [ln for ln in text.splitlines() if ln.lstrip().startswith(("from ", "import "))]
            assert not any(f"..{upper}" in ln or f"proofs.{upper}" in ln for ln in imports
                           if "load_all" not in ln and "import paper  # noqa" not in ln), (f, upper)


def test_paper_modules_read_as_the_table_of_contents():
    names = sorted(p.stem for p in (ROOT / "proofs" / "paper").glob("*.py") if p.stem != "__init__")
    paper_order = ["sec2", "sec3", "sec3p1", "sec3p2", "sec4", "sec5", "sec_a1", "sec_x"]
    longest_first = sorted(paper_order, key=len, reverse=True)
    prefixes = [next(p for p in longest_first if n.startswith(p + "_")) for n in names]
    assert prefixes == sorted(prefixes, key=paper_order.index), names  # the listing is in paper order
