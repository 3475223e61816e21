"""Test helper: screenshot a local page in headless Chromium and collect the JavaScript errors it logged.

Chromium's own command line does the work (no DevTools client needed): ``--screenshot`` with
``--virtual-time-budget=MS`` renders the page after MS milliseconds of *virtual* time, which drives
``requestAnimationFrame`` and ``performance.now()``, so an animation is shown at that moment of its timeline.
``--enable-logging=stderr --v=0`` prints every console message as ``INFO:CONSOLE...] "text", source: ...``;
uncaught exceptions appear there as ``"Uncaught ..."``. The console level is not printed, so the page is copied
with a small script first in ``<head>`` that also logs ``console.error`` calls, ``error`` events and unhandled
promise rejections with a :data:`ERROR_TAG` prefix.

WebGL runs on SwiftShader (software): ``--enable-unsafe-swiftshader --use-angle=swiftshader``; without the first
flag Chromium 156 still falls back to it but logs a deprecation message into the page console. ``--disable-gpu``
works as well but is not needed. Chromium's own "GL Driver Message ... GPU stall due to ReadPixels" console lines
(from taking the screenshot) are not page errors and are ignored.
"""

from __future__ import annotations

import contextlib
import os
import re
import shutil
import signal
import subprocess
import tempfile
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from numpy.typing import NDArray

#: Prefix the injected script gives to every error it reports on the console.
ERROR_TAG = "LOOPKIN_JS_ERROR"

#: Flags shared by every run (``--user-data-dir``, window size, budget and output are added per shot).
CHROMIUM_FLAGS = (
    "--headless",
    "--no-sandbox",  # running as root in a container
    "--enable-unsafe-swiftshader",
    "--use-angle=swiftshader",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--disable-extensions",
    "--no-first-run",
    "--no-default-browser-check",
    "--hide-scrollbars",
    "--enable-logging=stderr",
    "--v=0",
)

_CANDIDATES = ("chromium", "chromium-browser", "google-chrome", "/usr/bin/chromium")

_HOOK = f"""<script>
(function () {{
  function report(args) {{
    console.log("{ERROR_TAG}: " + Array.prototype.map.call(args, String).join(" "));
  }}
  var error = console.error;
  console.error = function () {{ report(arguments); error.apply(console, arguments); }};
  window.addEventListener("error", function (e) {{ report([e.message + " at " + e.filename + ":" + e.lineno]); }});
  window.addEventListener("unhandledrejection", function (e) {{ report(["unhandled rejection: " + e.reason]); }});
}})();
</script>
"""

_CONSOLE = re.compile(r'INFO:CONSOLE[^\]]*\] "(?P<text>.*)", source: (?P<source>.*)$')


def find_chromium() -> str | None:
    """Path of a Chromium (or Chrome) executable, or None."""
    for name in _CANDIDATES:
        found = shutil.which(name)
        if found:
            return found
    return None


def require_chromium() -> str:
    """The Chromium executable; without one the test fails when ``CI`` is set (CI must have it), else skips."""
    found = find_chromium()
    if found is None:
        message = "headless Chromium is needed for the browser tests: apt-get install chromium"
        if os.environ.get("CI"):
            pytest.fail(f"{message} (CI is set, so this is a failure, not a skip)")
        pytest.skip(message)
    return found


@dataclass(frozen=True)
class Shot:
    """One screenshot: ``png`` written after ``budget_ms`` of virtual time; the page's console lines and errors."""

    png: Path
    budget_ms: int
    console: tuple[str, ...]
    errors: tuple[str, ...]


def instrument(page: Path, out: Path) -> Path:
    """Copy ``page`` to ``out`` with the error-reporting script inserted at the start of ``<head>``."""
    html = page.read_text(encoding="utf-8")
    match = re.search(r"<head[^>]*>", html, flags=re.IGNORECASE)
    at = match.end() if match else 0
    out.write_text(html[:at] + _HOOK + html[at:], encoding="utf-8")
    return out


def _console(stderr: str) -> tuple[tuple[str, ...], tuple[str, ...]]:
    console: list[str] = []
    for line in stderr.splitlines():
        match = _CONSOLE.search(line)
        if match:
            console.append(match["text"])
    errors = [text for text in console if text.startswith(ERROR_TAG) or text.startswith("Uncaught")]
    return tuple(console), tuple(errors)


def screenshots(
    shots: Sequence[tuple[Path, Path, int]], *, size: tuple[int, int] = (1280, 960), timeout: float = 90.0
) -> list[Shot]:
    """For each ``(page, png, budget_ms)``, screenshot the local file ``page`` after ``budget_ms`` of virtual time.

    The runs go in parallel, one Chromium each, with its own throw-away profile; a run that takes longer than
    ``timeout`` [s] is killed (its whole process group). Each page is first copied beside itself with the error
    hook (:func:`instrument`). Raises AssertionError if Chromium fails or writes no screenshot.
    """
    chromium = require_chromium()
    work = Path(tempfile.mkdtemp(prefix="loopkin-chromium-"))
    try:
        runs = []
        for i, (page, png, budget) in enumerate(shots):
            target = instrument(page, page.with_name(f".instrumented-{i}-{page.name}"))
            args = [
                chromium,
                *CHROMIUM_FLAGS,
                f"--user-data-dir={work / f'profile{i}'}",
                f"--window-size={size[0]},{size[1]}",
                f"--virtual-time-budget={int(budget)}",
                f"--screenshot={png}",
                target.resolve().as_uri(),
            ]
            log = (work / f"log{i}.txt").open("w+")
            runs.append((subprocess.Popen(args, stdout=log, stderr=log, start_new_session=True), log, png, budget))
        results = []
        for proc, log, png, budget in runs:
            try:
                proc.wait(timeout=timeout)
            except subprocess.TimeoutExpired:
                os.killpg(proc.pid, signal.SIGKILL)
                proc.wait()
            log.seek(0)
            stderr = log.read()
            log.close()
            tail = "\n".join(stderr.splitlines()[-15:])
            assert proc.returncode == 0 and png.is_file(), f"chromium failed ({proc.returncode}) for {png}:\n{tail}"
            console, errors = _console(stderr)
            results.append(Shot(png, budget, console, errors))
        return results
    finally:
        shutil.rmtree(work, ignore_errors=True)


def dump_dom(page: Path, budget_ms: int, *, timeout: float = 90.0) -> str:
    """The DOM of the local file ``page`` serialised after ``budget_ms`` of virtual time (``--dump-dom``)."""
    chromium = require_chromium()
    work = Path(tempfile.mkdtemp(prefix="loopkin-chromium-"))
    try:
        args = [
            chromium,
            *CHROMIUM_FLAGS,
            f"--user-data-dir={work / 'profile'}",
            f"--virtual-time-budget={int(budget_ms)}",
            "--dump-dom",
            page.resolve().as_uri(),
        ]
        try:
            done = subprocess.run(args, capture_output=True, text=True, timeout=timeout, start_new_session=True)
        except subprocess.TimeoutExpired as exc:
            raise AssertionError(f"chromium --dump-dom took more than {timeout} s for {page}") from exc
        tail = "\n".join(done.stderr.splitlines()[-15:])
        assert done.returncode == 0 and done.stdout, f"chromium --dump-dom failed ({done.returncode}):\n{tail}"
        return done.stdout
    finally:
        shutil.rmtree(work, ignore_errors=True)


def load_rgb(png: Path) -> NDArray[np.uint8]:
    """The screenshot as an (H, W, 3) uint8 array."""
    from PIL import Image

    with Image.open(png) as image:
        return np.asarray(image.convert("RGB"), dtype=np.uint8)


def hue_mask(
    rgb: NDArray[np.uint8], hue: float, width: float, min_saturation: float, min_value: float
) -> NDArray[np.bool_]:
    """Pixels whose hue is within ``width`` [deg] of ``hue`` [deg] and saturation, value (0..1) at least the bounds.

    Lighting changes a surface's value (and specular highlights its saturation) but hardly its hue, so a saturated
    colour can be counted on a shaded mesh.
    """
    x = rgb.astype(float) / 255.0
    r, g, b = x[..., 0], x[..., 1], x[..., 2]
    top, low = x.max(axis=-1), x.min(axis=-1)
    chroma = top - low
    safe = np.where(chroma > 0.0, chroma, 1.0)
    h = np.where(top == r, ((g - b) / safe) % 6.0, np.where(top == g, (b - r) / safe + 2.0, (r - g) / safe + 4.0))
    h = 60.0 * h
    saturation = np.where(top > 0.0, chroma / np.where(top > 0.0, top, 1.0), 0.0)
    distance = np.abs((h - hue + 180.0) % 360.0 - 180.0)
    mask = (chroma > 0.0) & (distance <= width) & (saturation >= min_saturation) & (top >= min_value)
    return np.asarray(mask, dtype=np.bool_)


class DevTools:
    """A headless Chromium showing ``url``, driven over the DevTools protocol on a pipe (``--remote-debugging-pipe``:
    fds 3 and 4, NUL-separated JSON; Chromium opens no port). For live pages, whose content arrives over time:
    :meth:`evaluate` JavaScript, :meth:`wait_for` a condition, :meth:`screenshot` now. Console errors and uncaught
    exceptions are collected in :attr:`errors`. Use as a context manager; closing kills Chromium's process group.
    """

    def __init__(self, url: str, *, size: tuple[int, int] = (1280, 960), timeout: float = 120.0) -> None:
        import fcntl
        import json

        self._json = json
        chromium = require_chromium()
        self.timeout = timeout
        self.errors: list[str] = []
        self._work = Path(tempfile.mkdtemp(prefix="loopkin-chromium-"))
        to_child, self._send_fd = os.pipe()
        self._recv_fd, from_child = os.pipe()

        def onto_3_and_4() -> None:  # in the child: the pipe ends Chromium expects at fds 3 (commands) and 4
            high = [fcntl.fcntl(fd, fcntl.F_DUPFD, 10) for fd in (to_child, from_child)]
            for target, fd in zip((3, 4), high, strict=True):
                os.dup2(fd, target)
                os.set_inheritable(target, True)

        args = [
            chromium,
            *CHROMIUM_FLAGS,
            "--remote-debugging-pipe",
            f"--user-data-dir={self._work / 'profile'}",
            f"--window-size={size[0]},{size[1]}",
            url,
        ]
        self._log = (self._work / "log.txt").open("w+")
        self.proc = subprocess.Popen(
            args,
            stdout=self._log,
            stderr=self._log,
            close_fds=False,  # keeps fds 3 and 4 made in onto_3_and_4 (Python's own fds are never inherited)
            preexec_fn=onto_3_and_4,  # the test process runs no other thread meanwhile
            start_new_session=True,
        )
        os.close(to_child)
        os.close(from_child)
        self._buffer = b""
        self._next = 0
        try:
            targets = self._call("Target.getTargets")["targetInfos"]
            page = next(t for t in targets if t["type"] == "page")
            self._session = self._call("Target.attachToTarget", targetId=page["targetId"], flatten=True)["sessionId"]
            self._call("Runtime.enable", session=True)
            metrics = {"width": size[0], "height": size[1], "deviceScaleFactor": 1, "mobile": False}
            self._call("Emulation.setDeviceMetricsOverride", session=True, **metrics)
        except BaseException:
            self.close()
            raise

    def __enter__(self) -> DevTools:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def _read(self, deadline: float) -> dict[str, Any]:
        import select
        import time

        while b"\0" not in self._buffer:
            ready, _, _ = select.select([self._recv_fd], [], [], max(0.0, deadline - time.monotonic()))
            chunk = os.read(self._recv_fd, 1 << 20) if ready else b""
            if not chunk:
                raise AssertionError(f"no answer from chromium (exited: {self.proc.poll()}):\n{self.log_tail()}")
            self._buffer += chunk
        message, self._buffer = self._buffer.split(b"\0", 1)
        decoded: dict[str, Any] = self._json.loads(message)
        return decoded

    def _call(self, method: str, *, session: bool = False, **params: object) -> dict[str, Any]:
        import time

        self._next += 1
        message: dict[str, Any] = {"id": self._next, "method": method, "params": params}
        if session:
            message["sessionId"] = self._session
        os.write(self._send_fd, self._json.dumps(message).encode("utf-8") + b"\0")
        deadline = time.monotonic() + self.timeout
        while True:
            reply = self._read(deadline)
            if reply.get("id") == self._next:
                if "error" in reply:
                    raise AssertionError(f"{method}: {reply['error']}")
                result: dict[str, Any] = reply.get("result", {})
                return result
            self._note(reply)

    def _note(self, event: dict[str, Any]) -> None:
        params: dict[str, Any] = event.get("params", {})
        if event.get("method") == "Runtime.exceptionThrown":
            self.errors.append(str(params.get("exceptionDetails")))
        elif event.get("method") == "Runtime.consoleAPICalled" and params.get("type") == "error":
            self.errors.append(" ".join(str(a.get("value", a)) for a in params.get("args", [])))

    def evaluate(self, expression: str, *, await_promise: bool = False) -> object:
        """The value of the JavaScript ``expression`` in the page (JSON-serialisable values); with
        ``await_promise``, the value the promise it gives resolves to."""
        result: dict[str, Any] = self._call(
            "Runtime.evaluate", session=True, expression=expression, returnByValue=True, awaitPromise=await_promise
        )["result"]
        if result.get("subtype") == "error":
            raise AssertionError(f"{expression}: {result.get('description')}")
        return result.get("value")

    def wait_for(self, expression: str, timeout: float, what: str) -> object:
        """Evaluate ``expression`` every 50 ms until it is truthy (then return it); fail after ``timeout`` [s]."""
        import time

        deadline = time.monotonic() + timeout
        while True:
            value = self.evaluate(expression)
            if value:
                return value
            if time.monotonic() > deadline:
                raise AssertionError(f"waited {timeout} s for {what}: {expression} is {value!r}")
            time.sleep(0.05)

    def frames(self, count: int = 3) -> None:
        """Return once the page has drawn ``count`` more animation frames: whatever its ``requestAnimationFrame``
        callbacks do (the overlay's clock and labels, meshcat's render) has then run since this call, however slowly
        the machine draws (a fixed sleep would guess at that)."""
        step = "() => (--left > 0 ? requestAnimationFrame(step) : done(true))"
        script = (
            f"new Promise((done) => {{ let left = {int(count)}; const step = {step}; requestAnimationFrame(step) }})"
        )
        self.evaluate(script, await_promise=True)

    def screenshot(self, png: Path) -> Path:
        """The page as it is now, written to ``png``."""
        import base64

        data = self._call("Page.captureScreenshot", session=True, format="png")["data"]
        png.write_bytes(base64.b64decode(str(data)))
        return png

    def log_tail(self) -> str:
        self._log.flush()
        self._log.seek(0)
        return "\n".join(self._log.read().splitlines()[-15:])

    def close(self) -> None:
        if self.proc.poll() is None:
            with contextlib.suppress(OSError, AssertionError):
                self._call("Browser.close")
            try:
                self.proc.wait(timeout=10)
            except subprocess.TimeoutExpired:
                os.killpg(self.proc.pid, signal.SIGKILL)
                self.proc.wait()
        for fd in (self._send_fd, self._recv_fd):
            with contextlib.suppress(OSError):
                os.close(fd)
        self._log.close()
        shutil.rmtree(self._work, ignore_errors=True)


#: The replay page's clock (``t = 0.123 s``, or ``t = 0.123 s (paused)``; ``''`` while the page loads).
CLOCK = "(document.getElementById('loopkin-time')?.textContent ?? '')"

#: True, and the page's animation paused, if it is playing and its clock reads a time in [{lo}, {hi}] [s].
_PAUSE_INSIDE = """(() => {{
  const m = /^t = (\\d+\\.\\d+) s$/.exec({clock});
  if (m === null || !viewer.animator.playing || Number(m[1]) < {lo} || Number(m[1]) > {hi}) return false;
  viewer.animator.pause();
  return true;
}})()"""


def shots_while_playing(
    page: Path, moments: Sequence[tuple[Path, float, float]], *, timeout: float = 120.0
) -> tuple[list[float], list[str]]:
    """Screenshots of loopkin's replay HTML ``page`` as it plays its animation by itself (looping), at moments the
    page's clock tells, not at guessed delays (``--virtual-time-budget`` puts the animation at a different phase in
    every run: 150 ms showed it at t = 0.16-0.41 s, 1100 ms at 0.06-0.48 s in four runs each).

    In one :class:`DevTools` Chromium, for each ``(png, lo, hi)``: wait until the playing animation shows a trajectory
    time in [``lo``, ``hi``] [s], pause it there (in the same script that read the clock), let the page draw the
    paused frame, screenshot it to ``png``, then let it play on. A pause that lands outside the window (the clock
    read one frame before) is let go and the next pass waited for. ``timeout`` [s] bounds each moment's wait only.
    Returns the paused times [s] as the clock reads them (to the millisecond) and the JavaScript errors logged.
    """
    import time

    paused = re.compile(r"t = (\d+\.\d{3}) s \(paused\)")
    with DevTools(page.resolve().as_uri()) as tab:
        times = []
        for png, lo, hi in moments:
            deadline = time.monotonic() + timeout
            while True:
                remaining = max(0.0, deadline - time.monotonic())
                tab.wait_for(_PAUSE_INSIDE.format(clock=CLOCK, lo=lo, hi=hi), remaining, f"t in [{lo}, {hi}] s")
                tab.frames()
                text = str(tab.evaluate(CLOCK))
                match = paused.fullmatch(text)
                assert match, f"the paused page's clock reads {text!r}"
                if lo <= float(match[1]) <= hi:
                    break
                tab.evaluate("viewer.animator.play(); true")
            tab.screenshot(png)
            times.append(float(match[1]))
            tab.evaluate("viewer.animator.play(); true")
        return times, list(tab.errors)
