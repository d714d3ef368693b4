"""The lecture notebooks: each executes from a clean kernel, in bounded time, without an error.

The sources are the jupytext scripts ``notebooks/NN_name.py``; they are converted and executed with the
same functions as ``notebooks/build.py`` (one fresh kernel per notebook, matplotlib's Agg backend, a
per-cell timeout). ``NOTEBOOK_TIME_LIMIT`` (seconds, default 180) bounds the execution of one notebook;
the notebooks are written to run in well under a minute on an idle machine.
"""

from __future__ import annotations

import importlib.util
import os
import time
from pathlib import Path

import pytest

pytest.importorskip("jupytext")
pytest.importorskip("nbclient")
pytest.importorskip("ipykernel")
pytest.importorskip("matplotlib")

ROOT = Path(__file__).resolve().parents[1]
NOTEBOOK_DIR = ROOT / "notebooks"
NOTEBOOKS = sorted(NOTEBOOK_DIR.glob("[0-9][0-9]_*.py"))
CELL_TIMEOUT = 180
TIME_LIMIT = float(os.environ.get("NOTEBOOK_TIME_LIMIT", "180"))


def _build_module():
    spec = importlib.util.spec_from_file_location("notebooks_build", NOTEBOOK_DIR / "build.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


build = _build_module()


def test_the_five_lectures_are_there():
    assert [p.stem for p in NOTEBOOKS] == [
        "01_sphere_model",
        "02_line_images",
        "03_duality",
        "04_calibration",
        "05_errata",
    ]


@pytest.mark.parametrize("path", NOTEBOOKS, ids=[p.stem for p in NOTEBOOKS])
def test_notebook_structure(path):
    """A lecture: a title, displayed mathematics, a figure, exercises, and solution cells that run."""
    nb = build.to_notebook(path)
    markdown = "\n".join(c.source for c in nb.cells if c.cell_type == "markdown")
    code = "\n".join(c.source for c in nb.cells if c.cell_type == "code")
    assert markdown.lstrip().startswith("# Lecture")
    assert "## Exercises" in markdown and "## Solutions" in markdown
    assert "Math(" in code and "plt.show()" in code
    solutions = [c for c in nb.cells if c.cell_type == "code" and "solution" in c.metadata.get("tags", [])]
    assert len(solutions) >= 2, "2-3 exercises, each with a solution cell"
    assert all(c.metadata.get("jupyter", {}).get("source_hidden") for c in solutions), "solutions collapsed"


@pytest.mark.parametrize("path", NOTEBOOKS, ids=[p.stem for p in NOTEBOOKS])
def test_notebook_executes(path):
    nb = build.to_notebook(path)
    t0 = time.perf_counter()
    build.execute(nb, NOTEBOOK_DIR, timeout=CELL_TIMEOUT, backend="Agg")  # raises on a failing cell
    seconds = time.perf_counter() - t0
    errors = [
        o
        for c in nb.cells
        if c.cell_type == "code"
        for o in c.get("outputs", [])
        if o.get("output_type") == "error"
    ]
    assert not errors, errors
    assert all(c.get("execution_count") for c in nb.cells if c.cell_type == "code"), "every code cell ran"
    print(f"{path.stem}: {seconds:.1f} s")
    assert seconds < TIME_LIMIT, f"{path.stem} took {seconds:.0f} s (limit {TIME_LIMIT:.0f} s)"
