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

The HTML renders offline: the mathematics with the MathJax copy of the PyPI package
``jupyter-server-mathjax`` (the ``notebooks`` extra), copied to ``notebooks/_build/mathjax/`` and loaded
by a relative URL; figures are embedded PNG; nothing is loaded from a CDN (require.js, which only
widgets need, and the mermaid loader are left out: ``notebooks/offline.html.j2``). The kernels talk to
the client over IPC sockets, not TCP (ipykernel warns about unencrypted TCP).
"""

from __future__ import annotations

import argparse
import os
import re
import shutil
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import IO

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
BUILD = HERE / "_build"
#: Seconds a single cell may run before the build fails (the notebooks are designed for < 60 s in all).
CELL_TIMEOUT = 300
KERNEL = "python3"
INLINE = "module://matplotlib_inline.backend_inline"
#: the MathJax copy beside the HTML lectures, and how they load it (MathJax 2: nbconvert's template's API)
MATHJAX_DIR = BUILD / "mathjax"
MATHJAX_URL = "mathjax/MathJax.js?config=TeX-AMS-MML_HTMLorMML-full,Safe"
#: nbconvert's lab template without its CDN loaders
TEMPLATE = HERE / "offline.html.j2"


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


def execute(
    nb,
    cwd: Path,
    timeout: int = CELL_TIMEOUT,
    backend: str = INLINE,
    kernel_stderr: IO[str] | None = None,
    on_cell_executed: Callable[..., None] | None = None,
):  # -> NotebookNode
    """Execute ``nb`` in place from a fresh kernel (started for this notebook and shut down after).

    ``backend`` is the matplotlib backend of the kernel (``MPLBACKEND``); ``"Agg"`` draws figures without
    showing them (the tests), the inline backend (the default) embeds them as PNG in the outputs.
    ``kernel_stderr``: a file for what the kernel process writes to stderr (default: this process').
    ``on_cell_executed``: nbclient's hook, called with ``cell``, ``cell_index`` and ``execute_reply`` after
    each cell, while the kernel still runs (the tests mark where the lecture ends and the shutdown begins).
    The kernel listens on IPC sockets (TCP without encryption would make ipykernel warn).
    """
    from nbclient import NotebookClient
    from traitlets.config import Config

    sockets = tempfile.TemporaryDirectory(prefix="catadioptric-kernel-")
    config = Config()
    config.KernelManager.transport = "ipc"
    config.KernelManager.ip = os.path.join(sockets.name, "kernel")  # absolute: the kernel runs in ``cwd``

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
            config=config,
            **({} if on_cell_executed is None else {"on_cell_executed": on_cell_executed}),
        )
        client.execute(**({} if kernel_stderr is None else {"stderr": kernel_stderr}))
    finally:
        if old is None:
            os.environ.pop("MPLBACKEND", None)
        else:
            os.environ["MPLBACKEND"] = old
        if old_path is None:
            os.environ.pop("PYTHONPATH", None)
        else:
            os.environ["PYTHONPATH"] = old_path
        sockets.cleanup()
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


def vendor_mathjax(target: Path = MATHJAX_DIR) -> Path:
    """Copy MathJax from the installed package ``jupyter-server-mathjax`` to ``target`` (once per version)."""
    try:
        import jupyter_server_mathjax
    except ImportError as exc:
        raise SystemExit(
            "--html renders the mathematics offline with the MathJax of jupyter-server-mathjax: "
            "pip install '.[notebooks]' (or pip install jupyter-server-mathjax)"
        ) from exc
    source = Path(jupyter_server_mathjax.__file__).resolve().parent / "static"
    stamp = target / ".source"
    if not (stamp.exists() and stamp.read_text() == str(source) and (target / "MathJax.js").exists()):
        shutil.rmtree(target, ignore_errors=True)
        shutil.copytree(source, target)
        stamp.write_text(str(source))
    return target


#: a script, stylesheet or module loaded from outside the page's folder (a CDN): the offline HTML has none
REMOTE = re.compile(
    r"""<(?:script|link)\b[^>]*\b(?:src|href)=["']?(?:https?:)?//|import\(["']https?:""", re.I
)


def write_html(nb, target: Path) -> None:
    try:
        from nbconvert import HTMLExporter
    except ImportError as exc:
        raise SystemExit("--html needs nbconvert: pip install nbconvert") from exc
    vendor_mathjax(target.parent / MATHJAX_DIR.name)
    # the lab template less its CDN loaders (notebooks/offline.html.j2), MathJax from the copy beside the page
    exporter = HTMLExporter(
        template_name="lab",
        template_file=TEMPLATE.name,
        extra_template_paths=[str(TEMPLATE.parent)],
        mathjax_url=MATHJAX_URL,
    )
    body, _ = exporter.from_notebook_node(nb)
    body = body.replace("</body>", FOLD_SOLUTIONS + "</body>", 1)
    remote = REMOTE.search(body)
    if remote:
        raise RuntimeError(f"{target.name}: the HTML would load {remote.group(0)!r}... from the network")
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
