"""Build the lecture notebooks: jupytext script -> executed .ipynb (and HTML) in ``notebooks/_build/``.

Usage::

    python notebooks/build.py [--html] [--timeout SECONDS] [NAME ...]

The reviewable sources are the jupytext percent scripts ``notebooks/NN_name.py``. Each is converted
with the jupytext API, executed from a clean kernel with nbclient (cells run with the notebook
directory as working directory, a per-cell timeout, matplotlib's inline backend, which renders with
Agg), and written to ``notebooks/_build/NN_name.ipynb``; with ``--html`` also to
``notebooks/_build/NN_name.html`` (needs nbconvert). ``NAME`` selects notebooks by prefix (``01``,
``03_duality``). Exit status 1 if a notebook fails to execute; the partially executed notebook is
still written, with the error in the failing cell's output.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
BUILD = HERE / "_build"
#: Seconds a single cell may run before the build fails (the notebooks are designed for < 60 s in all).
CELL_TIMEOUT = 300
KERNEL = "python3"
INLINE = "module://matplotlib_inline.backend_inline"


def sources(selection: list[str] | None = None) -> list[Path]:
    """The notebook scripts ``NN_name.py`` in order, optionally those whose name starts with a selector."""
    found = sorted(p for p in HERE.glob("[0-9][0-9]_*.py"))
    if selection:
        found = [p for p in found if any(p.stem.startswith(s) for s in selection)]
    return found


def to_notebook(path: Path):  # -> nbformat.NotebookNode
    """Read a jupytext percent script as a notebook with the project's kernel."""
    import jupytext

    nb = jupytext.read(path)
    nb.metadata["kernelspec"] = {"name": KERNEL, "display_name": "Python 3", "language": "python"}
    nb.metadata.setdefault("language_info", {"name": "python"})
    return nb


def execute(nb, cwd: Path, timeout: int = CELL_TIMEOUT, backend: str = INLINE):  # -> NotebookNode
    """Execute ``nb`` in place from a fresh kernel (started for this notebook and shut down after).

    ``backend`` is the matplotlib backend of the kernel (``MPLBACKEND``); ``"Agg"`` draws figures without
    showing them (the tests), the inline backend (the default) embeds them as PNG in the outputs.
    """
    from nbclient import NotebookClient

    old = os.environ.get("MPLBACKEND")
    os.environ["MPLBACKEND"] = backend  # inherited by the kernel process
    # the lectures import the repository's proofs/ and codegen/, which are not installed under those names
    old_path = os.environ.get("PYTHONPATH")
    os.environ["PYTHONPATH"] = os.pathsep.join(p for p in (str(ROOT), old_path) if p)
    try:
        client = NotebookClient(
            nb,
            timeout=timeout,
            startup_timeout=120,
            kernel_name=KERNEL,
            resources={"metadata": {"path": str(cwd)}},
        )
        client.execute()
    finally:
        if old is None:
            os.environ.pop("MPLBACKEND", None)
        else:
            os.environ["MPLBACKEND"] = old
        if old_path is None:
            os.environ.pop("PYTHONPATH", None)
        else:
            os.environ["PYTHONPATH"] = old_path
    return nb


#: nbconvert ignores ``jupyter.source_hidden``: fold the cells tagged ``solution`` (input and output) into
#: ``<details>`` elements so that the HTML, like the notebook, shows solutions only on request.
FOLD_SOLUTIONS = """<script>
document.querySelectorAll(".celltag_solution").forEach(function (cell) {
  var d = document.createElement("details");
  var s = document.createElement("summary");
  s.textContent = "Solution (click to show)";
  d.appendChild(s);
  cell.parentNode.insertBefore(d, cell);
  d.appendChild(cell);
});
</script>
"""


def write_html(nb, target: Path) -> None:
    try:
        from nbconvert import HTMLExporter
    except ImportError as exc:
        raise SystemExit("--html needs nbconvert: pip install nbconvert") from exc
    body, _ = HTMLExporter().from_notebook_node(nb)
    body = body.replace("</body>", FOLD_SOLUTIONS + "</body>", 1)
    target.write_text(body, encoding="utf-8")


def build(path: Path, html: bool = False, timeout: int = CELL_TIMEOUT) -> tuple[bool, float]:
    """Convert, execute and write one notebook; returns (success, seconds of execution)."""
    import nbformat
    from nbclient.exceptions import CellExecutionError, CellTimeoutError, DeadKernelError

    BUILD.mkdir(exist_ok=True)
    nb = to_notebook(path)
    t0 = time.perf_counter()
    ok = True
    try:
        execute(nb, HERE, timeout=timeout)
    except (CellExecutionError, CellTimeoutError, DeadKernelError) as exc:
        ok = False
        print(f"FAILED {path.name}:\n{exc}", file=sys.stderr)
    seconds = time.perf_counter() - t0
    target = BUILD / f"{path.stem}.ipynb"
    nbformat.write(nb, target)
    if html:
        write_html(nb, target.with_suffix(".html"))
    return ok, seconds


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("names", nargs="*", help="build only notebooks whose name starts with one of these")
    ap.add_argument("--html", action="store_true", help="also write HTML (needs nbconvert)")
    ap.add_argument("--timeout", type=int, default=CELL_TIMEOUT, help="per-cell timeout in seconds")
    args = ap.parse_args(argv)
    if args.html:
        try:
            import nbconvert  # noqa: F401
        except ImportError:
            print("--html needs nbconvert: pip install nbconvert", file=sys.stderr)
            return 2
    paths = sources(args.names)
    if not paths:
        print("no notebooks selected", file=sys.stderr)
        return 2
    failed = []
    total = 0.0
    for p in paths:
        ok, seconds = build(p, html=args.html, timeout=args.timeout)
        total += seconds
        print(f"{p.stem:<24} {'ok' if ok else 'FAILED':<7} {seconds:6.1f} s", flush=True)
        if not ok:
            failed.append(p.stem)
    print(f"{len(paths)} notebooks in {total:.1f} s -> {BUILD.relative_to(HERE.parent)}/")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
