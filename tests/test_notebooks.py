"""The lecture notebooks: each executes from a clean kernel, in bounded time, without an error, quietly, with
figures a reader can read; and they open in JupyterLab as notebooks.

The sources are the jupytext scripts ``notebooks/NN_name.py``; they are converted and executed with the
same functions as ``notebooks/build.py`` (one fresh kernel per notebook, matplotlib's Agg backend, a
per-cell timeout). ``NOTEBOOK_TIME_LIMIT`` (seconds, default 180) bounds the execution of one notebook;
the notebooks are written to run in well under a minute on an idle machine.

Every figure is checked as it is shown (a cell run before the lecture wraps ``plt.show``): no two labels
overlap (titles, axis and tick labels, texts, annotations, legends, as drawn), an axis that shows tick
labels has a label, and a 3D box has the proportions of its data ranges (a sphere looks like a sphere).
"""

from __future__ import annotations

import importlib.util
import json
import os
import re
import socket
import subprocess
import sys
import time
import urllib.request
from pathlib import Path

import nbformat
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


#: run before a lecture: every figure is checked when it is shown (then closed, as the inline backend does)
FIGURE_CHECK = r"""
import json as _json

import matplotlib.pyplot as _plt
import numpy as _np
from matplotlib.text import Text as _Text

_FIGURE_PROBLEMS = []
_FIGURE_COUNT = [0]
_DRAWN = []
_text_draw = _Text.draw


def _recording_draw(self, renderer):
    _text_draw(self, renderer)
    if self.get_visible() and self.get_text().strip():
        # where it was drawn (3D tick labels move while drawing); the text alone, without an annotation arrow
        _DRAWN.append((self, _Text.get_window_extent(self, renderer)))


_Text.draw = _recording_draw


def _figure_problems(fig):
    _DRAWN.clear()
    fig.canvas.draw()
    found, names, in_legend, boxes = [], {}, set(), []
    for i, ax in enumerate(fig.axes):
        if not ax.get_visible():
            continue
        three_d = ax.name == "3d"
        on = ax._axis3don if three_d else ax.axison
        where = f"axes {i} {ax.get_title()[:40]!r}"
        axes = [("x", ax.xaxis), ("y", ax.yaxis)] + ([("z", ax.zaxis)] if three_d else [])
        if three_d:
            ranges = _np.array([_np.ptp(ax.get_xlim()), _np.ptp(ax.get_ylim()), _np.ptp(ax.get_zlim())])
            box = _np.asarray(ax.get_box_aspect(), dtype=float)
            ratio = box / ranges
            if ratio.max() > 1.03 * ratio.min():
                found.append(f"{where}: 3D box {box.round(3)} is not the data ranges {ranges.round(3)}")
        for letter, axis in axes:
            ticks = [t for t in axis.get_ticklabels() if t.get_visible() and t.get_text().strip()]
            if on and (three_d or axis.get_visible()) and ticks and not axis.label.get_text().strip():
                found.append(f"{where}: the {letter} axis shows tick labels but has no label")
            for t in axis.get_ticklabels():
                names[id(t)] = f"{where} {letter} tick {t.get_text()!r}"
            names[id(axis.label)] = f"{where} {letter} label"
        for t in (ax.title, ax._left_title, ax._right_title):
            names[id(t)] = f"{where} title"
        for t in ax.texts:
            names[id(t)] = f"{where} text {t.get_text()[:30]!r}"
    for leg in [leg for ax in fig.axes if (leg := ax.get_legend()) is not None] + list(fig.legends):
        in_legend.update(id(t) for t in leg.texts)
        in_legend.add(id(leg.get_title()))
        if leg.get_visible():
            entries = ", ".join(t.get_text()[:20] for t in leg.texts[:2])
            boxes.append((f"legend {entries}", leg.get_window_extent()))
    for t, bb in _DRAWN:
        if id(t) not in in_legend and bb.width > 0 and bb.height > 0:
            boxes.append((names.get(id(t), f"text {t.get_text()[:30]!r}"), bb))
    for a in range(len(boxes)):
        for b in range(a + 1, len(boxes)):
            (ka, A), (kb, B) = boxes[a], boxes[b]
            w, h = min(A.x1, B.x1) - max(A.x0, B.x0), min(A.y1, B.y1) - max(A.y0, B.y0)
            if w > 1 and h > 1:
                found.append(f"overlap: {ka} and {kb} ({w:.0f} x {h:.0f} px)")
    title = next((a.get_title() for a in fig.axes if a.get_title()), "")
    return [f"figure {_FIGURE_COUNT[0]} {title[:40]!r}: {p}" for p in found]


_plain_show = _plt.show


def _checked_show(*args, **kwargs):
    for num in _plt.get_fignums():
        _FIGURE_COUNT[0] += 1
        _FIGURE_PROBLEMS.extend(_figure_problems(_plt.figure(num)))
    result = _plain_show(*args, **kwargs)
    _plt.close("all")
    return result


_plt.show = _checked_show
"""
FIGURE_REPORT = 'print("FIGURES" + _json.dumps([_FIGURE_COUNT[0], _FIGURE_PROBLEMS]))'


#: Races of ipykernel 7.4 and libzmq with their own shutdown, seen in CI after the last cell had run:
#: * a control reply's ``sys.stderr.flush()`` reaches the IOPub thread's event pipe after the pipe was
#:   closed, and tornado logs the ZMQError (ENOTSOCK) (ipykernel#1518 catches this in ``_really_send``,
#:   not yet in ``IOPubThread.schedule``);
#: * libzmq's signaler asserts on a socket that another thread is closing (the process is exiting).
#: They are tolerated after the last cell only, as these records: a ZMQError in a ZMQStream callback (any
#: errno of a socket being torn down), or an assertion in libzmq's own sources (src/*.cpp).
KNOWN_SHUTDOWN_RACES = (
    re.compile(
        r"ERROR:tornado\.general:Uncaught exception in ZMQStream callback\n"
        r"Traceback \(most recent call last\):\n"
        r"(?:  .*\n)+"
        r"zmq\.error\.(?:ZMQError|ContextTerminated): [^\n]+\n"
    ),
    re.compile(r"Assertion failed: [^\n]+ \(src/[a-z_]+\.cpp:[0-9]+\)\n"),
)


def shutdown_noise_is_known_race(text: str) -> bool:
    """True if ``text``, what the kernel wrote to stderr after the last cell, is only the known races."""
    rest = text if text.endswith("\n") or not text else text + "\n"
    for race in KNOWN_SHUTDOWN_RACES:
        rest = race.sub("", rest)
    return not rest.strip()


#: what ipykernel 7.4 wrote in CI (2026-12-17), shortened to its frames' first and last lines
RACE_SAMPLE = """ERROR:tornado.general:Uncaught exception in ZMQStream callback
Traceback (most recent call last):
  File "/venv/lib/python3.11/site-packages/zmq/eventloop/zmqstream.py", line 585, in _log_error
    f.result()
  File "/venv/lib/python3.11/site-packages/ipykernel/kernelbase.py", line 408, in process_control
    sys.stderr.flush()
  File "zmq/backend/cython/_zmq.py", line 190, in zmq.backend.cython._zmq._check_rc
zmq.error.ZMQError: Socket operation on non-socket
"""


#: what libzmq wrote in CI (2026-12-17)
SIGNALER_SAMPLE = "Assertion failed: pfd.revents & POLLIN (src/signaler.cpp:238)\n"


def test_only_the_known_shutdown_races_are_tolerated():
    assert shutdown_noise_is_known_race("")
    assert shutdown_noise_is_known_race(RACE_SAMPLE)
    assert shutdown_noise_is_known_race(SIGNALER_SAMPLE)
    assert shutdown_noise_is_known_race(RACE_SAMPLE + SIGNALER_SAMPLE.rstrip("\n"))
    assert not shutdown_noise_is_known_race("Assertion failed: x > 0 (lecture.c:12)\n")
    ebadf = RACE_SAMPLE.replace("Socket operation on non-socket", "Bad file descriptor")
    assert shutdown_noise_is_known_race(ebadf)  # another errno of a socket being torn down
    assert not shutdown_noise_is_known_race(RACE_SAMPLE.replace("zmq.error.ZMQError", "ValueError"))
    assert not shutdown_noise_is_known_race(SIGNALER_SAMPLE + "UserWarning: something\n")
    assert shutdown_noise_is_known_race(RACE_SAMPLE + RACE_SAMPLE.rstrip("\n"))
    # anything else after the last cell still fails the lecture
    assert not shutdown_noise_is_known_race("UserWarning: something\n")
    assert not shutdown_noise_is_known_race(RACE_SAMPLE + "RuntimeWarning: overflow\n")
    assert not shutdown_noise_is_known_race(RACE_SAMPLE.replace("Traceback (most recent call last):\n", ""))


@pytest.mark.parametrize("path", NOTEBOOKS, ids=[p.stem for p in NOTEBOOKS])
def test_notebook_executes(path, tmp_path):
    nb = build.to_notebook(path)
    lecture_cells = len(nb.cells)
    nb.cells.insert(0, nbformat.v4.new_code_cell(FIGURE_CHECK))
    nb.cells.append(nbformat.v4.new_code_cell(FIGURE_REPORT))
    t0 = time.perf_counter()
    with open(tmp_path / "kernel.stderr", "w+") as kernel_stderr:
        lecture_end = []  # the size of the kernel's stderr when the last cell has run, before the shutdown

        def mark(cell, cell_index, execute_reply):
            if cell_index == len(nb.cells) - 1:
                lecture_end.append(os.fstat(kernel_stderr.fileno()).st_size)

        options = {"timeout": CELL_TIMEOUT, "backend": "Agg", "kernel_stderr": kernel_stderr}
        build.execute(nb, NOTEBOOK_DIR, on_cell_executed=mark, **options)
        kernel_stderr.seek(0)
        written = kernel_stderr.read()
    seconds = time.perf_counter() - t0
    assert len(lecture_end) == 1, "the last cell ran once"
    noise, shutdown = written[: lecture_end[0]], written[lecture_end[0] :]
    code = [c for c in nb.cells if c.cell_type == "code"]
    errors = [o for c in code for o in c.get("outputs", []) if o.get("output_type") == "error"]
    assert not errors, errors
    assert all(c.get("execution_count") for c in code), "every code cell ran"
    assert len(nb.cells) == lecture_cells + 2
    print(f"{path.stem}: {seconds:.1f} s")
    assert seconds < TIME_LIMIT, f"{path.stem} took {seconds:.0f} s (limit {TIME_LIMIT:.0f} s)"
    assert not noise.strip(), f"the kernel wrote to stderr:\n{noise}"
    assert shutdown_noise_is_known_race(shutdown), f"the kernel wrote to stderr at shutdown:\n{shutdown}"
    warnings = [o["text"] for c in code for o in c.get("outputs", []) if o.get("name") == "stderr"]
    assert not warnings, f"a cell wrote to stderr (a warning?): {warnings}"
    report = "".join(o.get("text", "") for o in nb.cells[-1].outputs)
    shown, problems = json.loads(report.split("FIGURES", 1)[1])
    assert shown > 0, "the lecture shows no figure"
    assert not problems, "\n".join(problems)


def test_lectures_are_paired_notebooks():
    """jupytext pairs each script with a notebook: JupyterLab opens NN_name.py as a notebook, saves both."""
    import tomllib

    assert tomllib.loads((NOTEBOOK_DIR / "jupytext.toml").read_text())["formats"] == "ipynb,py:percent"
    for path in NOTEBOOKS:
        assert build.to_notebook(path).metadata["jupytext"]["formats"] == "ipynb,py:percent", path.name
    assert "*.ipynb" in (NOTEBOOK_DIR / ".gitignore").read_text().split()


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_jupyterlab_opens_the_lectures_as_notebooks(tmp_path):
    """What ``make lab`` starts: JupyterLab on notebooks/, the .py files served as notebooks (jupytext's
    contents manager) and opened with jupytext's notebook viewer (the settings ``make lab`` writes)."""
    pytest.importorskip("jupyterlab", reason="make lab needs the notebooks extra")
    venv_bin = Path(sys.executable).parent
    jupyter, config = venv_bin / "jupyter", venv_bin / "jupytext-config"
    if not (jupyter.exists() and config.exists()):
        pytest.skip(f"jupyter or jupytext-config not next to {sys.executable}")
    config_dir = tmp_path / "config"
    settings = config_dir / "labconfig" / "default_setting_overrides.json"
    viewer = [str(config), "--settings-file", str(settings), "set-default-viewer", "python"]
    subprocess.run(viewer, check=True, capture_output=True)
    port, token = _free_port(), "lecture-test"
    env = {**os.environ, "JUPYTER_CONFIG_DIR": str(config_dir), "JUPYTER_RUNTIME_DIR": str(tmp_path / "run"),
           "PYTHONPATH": str(ROOT)}  # fmt: skip
    server = subprocess.Popen(
        [str(jupyter), "lab", "--no-browser", f"--notebook-dir={NOTEBOOK_DIR}", "--ServerApp.ip=127.0.0.1",
         f"--ServerApp.port={port}", f"--IdentityProvider.token={token}", "--ServerApp.port_retries=0",
         *(["--allow-root"] if os.geteuid() == 0 else [])],
        env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
    )  # fmt: skip

    def get(path: str):
        request = urllib.request.Request(
            f"http://127.0.0.1:{port}{path}", headers={"Authorization": f"token {token}"}
        )
        with urllib.request.urlopen(request, timeout=30) as answer:
            return json.loads(answer.read())

    try:
        deadline = time.monotonic() + 90
        while True:
            try:
                get("/api/status")
                break
            except OSError:
                if time.monotonic() > deadline or server.poll() is not None:
                    raise
                time.sleep(0.5)
        for path in NOTEBOOKS:
            model = get(f"/api/contents/{path.name}?type=notebook&content=1")
            assert model["type"] == "notebook" and len(model["content"]["cells"]) > 10, path.name
        docmanager = get("/lab/api/settings/@jupyterlab/docmanager-extension:plugin")
        # the override is the schema's default (a user setting would win over it)
        viewers = docmanager["schema"]["properties"]["defaultViewers"]["default"]
        assert viewers["python"] == "Jupytext Notebook", viewers
    finally:
        server.terminate()
        try:
            server.wait(20)
        except subprocess.TimeoutExpired:
            server.kill()
            server.wait()
