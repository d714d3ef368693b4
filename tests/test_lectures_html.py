"""The HTML lectures render offline: each built page opened in headless Chromium shows its mathematics typeset
(no raw TeX left in the text, no MathJax error), every figure loaded, and nothing fetched from the network.

``python notebooks/build.py --html`` writes ``notebooks/_build/NN_name.html`` (rebuilt here when missing or
older than its source; ``LECTURES_REBUILD=1`` forces it). The page is driven through the DevTools protocol
over a pipe (``--remote-debugging-pipe``: no port, no dependency). A screenshot of each page is kept as a
test artifact in ``notebooks/_build/screenshots/NN_name.png``. Skipped, saying why, only when no Chromium is
found (.ci/run installs Debian's ``chromium`` when it is missing).
"""

from __future__ import annotations

import base64
import fcntl
import json
import os
import select
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import pytest

ROOT = Path(__file__).resolve().parents[1]
NOTEBOOKS = ROOT / "notebooks"
BUILD = NOTEBOOKS / "_build"
SCREENSHOTS = BUILD / "screenshots"
SOURCES = sorted(NOTEBOOKS.glob("[0-9][0-9]_*.py"))
#: seconds for a page to load and typeset
PAGE_TIMEOUT = 90
WIDTH = 1200
#: the tallest screenshot kept at full scale (longer pages are scaled down to fit)
MAX_SHOT_HEIGHT = 16000


def chromium() -> str | None:
    for name in ("chromium", "chromium-browser", "google-chrome", "google-chrome-stable"):
        found = shutil.which(name)
        if found:
            return found
    return None


class DevTools:
    """A headless Chromium driven by the DevTools protocol over ``--remote-debugging-pipe`` (fds 3 and 4)."""

    def __init__(self, exe: str, timeout: float = PAGE_TIMEOUT):
        def high(fd: int) -> int:  # away from 3 and 4, where the child expects the pipe
            moved = fcntl.fcntl(fd, fcntl.F_DUPFD_CLOEXEC, 10)
            os.close(fd)
            return moved

        to_browser_r, self._to_browser = (high(fd) for fd in os.pipe())
        self._from_browser, from_browser_w = (high(fd) for fd in os.pipe())

        def child() -> None:  # dup2 leaves the copies inheritable
            os.dup2(to_browser_r, 3)
            os.dup2(from_browser_w, 4)

        self._profile = tempfile.TemporaryDirectory(prefix="catadioptric-chromium-")
        self.proc = subprocess.Popen(
            [exe, "--headless", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage", "--no-first-run",
             "--no-default-browser-check", "--remote-debugging-pipe", f"--user-data-dir={self._profile.name}",
             "about:blank"],
            preexec_fn=child, close_fds=False, stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
        )  # fmt: skip
        os.close(to_browser_r)
        os.close(from_browser_w)
        self.timeout = timeout
        self._buffer = b""
        self._id = 0
        self.events: list[dict[str, Any]] = []

    def _message(self, deadline: float) -> dict[str, Any]:
        while b"\0" not in self._buffer:
            left = deadline - time.monotonic()
            if left <= 0:
                raise TimeoutError("no answer from Chromium")
            ready, _, _ = select.select([self._from_browser], [], [], left)
            if ready:
                chunk = os.read(self._from_browser, 1 << 20)
                if not chunk:
                    raise EOFError(f"Chromium closed the pipe (exit status {self.proc.poll()})")
                self._buffer += chunk
        message, self._buffer = self._buffer.split(b"\0", 1)
        return json.loads(message)

    def call(self, method: str, session: str | None = None, **params: Any) -> dict[str, Any]:
        self._id += 1
        request: dict[str, Any] = {"id": self._id, "method": method, "params": params}
        if session:
            request["sessionId"] = session
        os.write(self._to_browser, json.dumps(request).encode() + b"\0")
        deadline = time.monotonic() + self.timeout
        while True:
            message = self._message(deadline)
            if message.get("id") == self._id:
                if "error" in message:
                    raise RuntimeError(f"{method}: {message['error']}")
                return message["result"]
            self.events.append(message)

    def wait_for(self, event: str, session: str) -> dict[str, Any]:
        deadline = time.monotonic() + self.timeout
        while True:
            for i, message in enumerate(self.events):
                if message.get("method") == event and message.get("sessionId") == session:
                    return self.events.pop(i)
            self.events.append(self._message(deadline))

    def evaluate(self, session: str, expression: str) -> Any:
        result = self.call("Runtime.evaluate", session, expression=expression, awaitPromise=True,
                           returnByValue=True, timeout=int(1000 * self.timeout))  # fmt: skip
        if "exceptionDetails" in result:
            raise RuntimeError(f"{expression[:60]}...: {result['exceptionDetails']}")
        return result["result"].get("value")

    def close(self) -> None:
        try:
            self.call("Browser.close")
        except (OSError, EOFError, TimeoutError, RuntimeError):
            pass
        try:
            self.proc.wait(15)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait()
        os.close(self._to_browser)
        os.close(self._from_browser)
        self._profile.cleanup()


def _stale(html: Path, source: Path) -> bool:
    inputs = (source, NOTEBOOKS / "build.py", NOTEBOOKS / "offline.html.j2")
    return not html.exists() or html.stat().st_mtime < max(p.stat().st_mtime for p in inputs)


@pytest.fixture(scope="module")
def browser():
    exe = chromium()
    if exe is None:
        pytest.skip("no Chromium found (apt-get install chromium; .ci/run installs it when missing)")
    pytest.importorskip("nbconvert", reason="the HTML lectures need the notebooks extra")
    stale = [p.stem[:2] for p in SOURCES if _stale(BUILD / f"{p.stem}.html", p)]
    if os.environ.get("LECTURES_REBUILD"):
        stale = [p.stem[:2] for p in SOURCES]
    if stale:
        done = subprocess.run([sys.executable, str(NOTEBOOKS / "build.py"), "--html", *stale],
                              capture_output=True, text=True, check=False, cwd=ROOT)  # fmt: skip
        assert done.returncode == 0, done.stdout + done.stderr
        assert not done.stderr.strip(), f"the build is not quiet:\n{done.stderr}"
    SCREENSHOTS.mkdir(parents=True, exist_ok=True)
    tools = DevTools(exe)
    yield tools
    tools.close()


#: after MathJax's startup typesetting and the queued typesetting of nbconvert's template, in the page
TYPESET = """new Promise((resolve, reject) => {
  if (!window.MathJax || !MathJax.Hub) { reject(new Error("MathJax did not load")); return; }
  // (the hook must not return the queued callback: MathJax's startup would wait for it, and it for startup)
  MathJax.Hub.Register.StartupHook("End", () => { MathJax.Hub.Queue(() => resolve(true)); });
})"""

#: what the page shows: the text outside code, inputs and typeset mathematics, the math elements, the images
INSPECT = """(async () => {
  await Promise.all([...document.images].map(img => img.decode().catch(() => null)));
  const body = document.body.cloneNode(true);
  body.querySelectorAll(
    "script, style, pre, code, .jp-InputArea, .jp-OutputArea-output[data-mime-type='text/plain'], " +
    ".MathJax, .MathJax_Display, .MathJax_Preview, .MJX_Assistive_MathML, .MathJax_MathML"
  ).forEach(e => e.remove());
  return {
    text: body.textContent,
    typeset: document.querySelectorAll(".MathJax, .MathJax_Display").length,
    math_sources: document.querySelectorAll("script[type^='math/tex']").length,
    errors: [...document.querySelectorAll(".MathJax_Error, merror, .merror")].map(e => e.textContent),
    images: [...document.images].map(img => ({
      src: img.src.slice(0, 60), ok: img.complete && img.naturalWidth > 0, width: img.naturalWidth})),
    height: Math.ceil(document.documentElement.scrollHeight),
  };
})()"""

#: TeX that survived: a $...$ or \\( \\[ delimiter, or a control word of the lectures' mathematics
RAW_TEX = (
    r"\$[^$\n]{1,200}\$|\\\(|\\\[|\\(?:frac|sqrt|begin|end|mathbf|mathrm|hat|epsilon|lambda|left|right|cdot|"
    r"quad|text|pi|theta|infty|to|le|ge|ne|sim)\b"
)


@pytest.mark.parametrize("source", SOURCES, ids=[p.stem for p in SOURCES])
def test_lecture_renders_offline(browser, source):
    import re

    page = BUILD / f"{source.stem}.html"
    target = browser.call("Target.createTarget", url="about:blank")["targetId"]
    session = browser.call("Target.attachToTarget", targetId=target, flatten=True)["sessionId"]
    try:
        for domain in ("Page", "Runtime", "Network"):
            browser.call(f"{domain}.enable", session)
        browser.call("Emulation.setDeviceMetricsOverride", session, width=WIDTH, height=1000,
                     deviceScaleFactor=1, mobile=False)  # fmt: skip
        browser.call("Page.navigate", session, url=page.as_uri())
        browser.wait_for("Page.loadEventFired", session)
        assert browser.evaluate(session, TYPESET) is True
        seen = browser.evaluate(session, INSPECT)

        requests = [
            e["params"]["request"]["url"]
            for e in browser.events
            if e.get("method") == "Network.requestWillBeSent" and e.get("sessionId") == session
        ]
        remote = [u for u in requests if not u.startswith(("file:", "data:", "about:", "blob:"))]
        assert not remote, f"{page.name} fetched from the network: {remote}"

        assert seen["math_sources"] > 0 and seen["typeset"] >= seen["math_sources"] // 2, seen
        assert not seen["errors"], f"MathJax errors: {seen['errors'][:5]}"
        text = seen["text"].replace("Math Processing Error", "<<Math Processing Error>>")
        assert "<<Math Processing Error>>" not in text
        left = sorted({m.group(0) for m in re.finditer(RAW_TEX, text)})
        assert not left, f"raw TeX left in {page.name}: {left[:10]}"

        broken = [img for img in seen["images"] if not img["ok"]]
        assert seen["images"] and not broken, f"figures not loaded: {broken}"

        height = seen["height"]
        scale = min(1.0, MAX_SHOT_HEIGHT / height)
        clip = {"x": 0, "y": 0, "width": WIDTH, "height": height, "scale": scale}
        shot = browser.call("Page.captureScreenshot", session, format="png", captureBeyondViewport=True,
                            clip=clip)  # fmt: skip
        out = SCREENSHOTS / f"{source.stem}.png"
        out.write_bytes(base64.b64decode(shot["data"]))
        print(f"{page.name}: {seen['typeset']} formulas typeset, {len(seen['images'])} figures, "
              f"{height} px -> {out.relative_to(ROOT)}")  # fmt: skip
    finally:
        browser.call("Target.closeTarget", targetId=target)
        browser.events = [e for e in browser.events if e.get("sessionId") != session]
