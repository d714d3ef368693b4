"""The generated library installs as `catadioptric` (numpy only); the toolchain comes with [verify]."""

from __future__ import annotations

import os
import shutil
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


# -- fresh installs: the compiled module, or the numpy functions and a warning -------------------------------


def _source_tree(tmp: Path) -> Path:
    """What `pip install .` reads, copied (the build writes build/ and *.egg-info into its tree; no .so)."""
    src = tmp / "src"
    ignore = shutil.ignore_patterns("__pycache__", "*.so", "*.pyc")
    for name in ("pyproject.toml", "setup.py", "README.md"):
        src.mkdir(exist_ok=True)
        shutil.copy(ROOT / name, src / name)
    for folder in ("codegen/catadioptric", "codegen/gen", "proofs"):
        shutil.copytree(ROOT / folder, src / folder, ignore=ignore)
    return src


def _fresh_venv(tmp: Path) -> Path:
    """A new venv (no pip: this venv's pip installs into it with --python) that sees this venv's
    site-packages through a path entry, for numpy (and setuptools without build isolation): what is tested
    is the package's build, not numpy's install. The path entry does not run this venv's .pth files, so the
    editable install of the checkout is not visible there."""
    subprocess.run([sys.executable, "-m", "venv", "--without-pip", str(tmp / "venv")], check=True)
    py = tmp / "venv" / "bin" / "python"
    site = subprocess.run([str(py), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
                          capture_output=True, text=True, check=True).stdout.strip()
    Path(site, "checkout_venv.pth").write_text(str(Path(np.__file__).resolve().parents[1]) + "\n")
    return py


def _install(tmp: Path, *options: str, env: dict[str, str] | None = None) -> tuple[Path, str]:
    py = _fresh_venv(tmp)
    cmd = [sys.executable, "-m", "pip", "--python", str(py), "install", "--no-deps", *options,
           str(_source_tree(tmp))]
    done = subprocess.run(cmd, capture_output=True, text=True, env={**os.environ, **(env or {})}, check=False)
    assert done.returncode == 0, done.stdout + done.stderr
    return py, done.stdout + done.stderr


CHECK = (
    "import catadioptric, numpy as np\n"
    "from catadioptric import fast\n"
    "from catadioptric._gen import catadioptric_np as npm\n"
    "q = np.random.default_rng(0).normal(size=(100, 2))\n"
    "same = all(a.tobytes() == b.tobytes() for a, b in zip(fast.lift(0.8, 0.9, q), npm.lift(0.8, 0.9, q)))\n"
    "print(fast.BACKEND, same, catadioptric.__file__)\n"
)


def test_pip_install_builds_the_compiled_module(tmp_path):
    """`pip install .` (with build isolation: numpy's headers come from the build requirements)."""
    py, _ = _install(tmp_path, "-q")
    done = subprocess.run([str(py), "-c", CHECK], capture_output=True, text=True, check=True, cwd="/")
    backend, same, where = done.stdout.split()
    assert (backend, same) == ("c", "True"), done.stderr
    assert where.startswith(str(tmp_path / "venv"))
    assert done.stderr == ""  # no warning


def test_pip_install_without_a_compiler_installs_the_numpy_functions_and_says_so(tmp_path):
    """CC=false: the compile fails, the install goes on and says so; catadioptric.fast warns and is numpy."""
    py, log = _install(tmp_path, "-v", "--no-build-isolation", env={"CC": "false"})
    assert "catadioptric: the C extension catadioptric._ext was not built" in log
    assert "will use the numpy functions" in log
    quiet = subprocess.run([str(py), "-c", "import catadioptric"], capture_output=True, text=True, check=True)
    assert quiet.stderr == ""  # the numpy package itself has nothing to say
    done = subprocess.run([str(py), "-c", CHECK], capture_output=True, text=True, check=True, cwd="/")
    backend, same, _ = done.stdout.split()
    assert (backend, same) == ("numpy", "True")
    said = "RuntimeWarning: catadioptric.fast uses the numpy functions: the C extension catadioptric._ext"
    assert f"{said} is not built" in done.stderr
