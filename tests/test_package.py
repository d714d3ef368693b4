"""The generated library installs as `catadioptric` (numpy only); the toolchain comes with [verify]."""

from __future__ import annotations

import subprocess
import sys
import tomllib
from pathlib import Path

import catadioptric
import numpy as np

from codegen.gen import catadioptric_np

ROOT = Path(__file__).resolve().parents[1]


def test_package_exposes_the_generated_functions_alone():
    assert catadioptric.__all__ == catadioptric_np.__all__
    for name in catadioptric.__all__:
        assert getattr(catadioptric, name) is getattr(catadioptric_np, name) or (
            getattr(catadioptric, name).__qualname__ == getattr(catadioptric_np, name).__qualname__
        )
    X = np.array([[0.3, -0.2, 0.9], [1.0, 2.0, -3.0]])
    for a, b in zip(
        catadioptric.spherical_projection(0.8, 1.2, X),
        catadioptric_np.spherical_projection(0.8, 1.2, X),
        strict=True,
    ):
        assert np.array_equal(a, b, equal_nan=True)


def test_c_sources_ship_with_the_package():
    h, c = catadioptric.c_sources()
    assert h.name == "catadioptric.h" and c.name == "catadioptric.c"
    assert h.read_text().startswith("/* GENERATED") or "generated" in h.read_text().splitlines()[0].lower()
    assert c.exists()


def test_importing_the_package_loads_no_sympy():
    code = "import sys, catadioptric; print('sympy' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True, cwd="/")
    assert out.stdout.strip() == "False"


def test_every_proofs_subpackage_is_packaged():
    """pyproject lists the installed packages explicitly (the directories are mapped to other names)."""
    listed = set(tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]["packages"])
    found = {
        "catadioptric.proofs"
        + ("." + ".".join(p.parent.relative_to(ROOT / "proofs").parts) if p.parent != ROOT / "proofs" else "")
        for p in (ROOT / "proofs").rglob("__init__.py")
    }
    assert found <= listed, found - listed


def test_import_names_are_not_proofs_or_codegen():
    """Both exist on PyPI: the distribution installs neither as a top-level package."""
    listed = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]["packages"]
    assert {p.split(".")[0] for p in listed} == {"catadioptric"}


def test_package_docstring_example_runs():
    import doctest

    result = doctest.testmod(catadioptric, verbose=False)
    assert result.attempted >= 3 and result.failed == 0, result
