"""The witnesses never use the proofs' algebra: importing them loads no module of proofs.paper or
proofs.kernel, nor sympy, and their sources import none."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
FORBIDDEN = ("proofs.paper", "proofs.kernel", "proofs.errata", "sympy")


def test_importing_the_witnesses_loads_no_proof_module():
    code = (
        "import sys, proofs.witnesses.optics, proofs.witnesses.calibration\n"
        f"print([m for m in sys.modules if m.startswith({FORBIDDEN!r})])"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT, check=True)
    assert out.stdout.strip() == "[]", out.stdout


def test_witness_sources_import_no_proof_module():
    files = sorted((ROOT / "proofs" / "witnesses").rglob("*.py"))
    assert any(f.parent.name == "calibration" for f in files)
    for f in files:
        imports = [
            ln.strip() for ln in f.read_text().splitlines() if ln.lstrip().startswith(("from ", "import "))
        ]
        for ln in imports:
            assert not any(
                name in ln for name in (*FORBIDDEN, "..paper", "..kernel", "...paper", "...kernel")
            ), (
                f,
                ln,
            )
