"""A headless Chromium driven over the DevTools protocol, for screenshots and checks of the page.

Standard library only: Chromium's ``--remote-debugging-pipe`` speaks the protocol as
NUL-terminated JSON messages on file descriptors 3 (to the browser) and 4 (from it), so no
websocket client is needed. Used by the viewer's tests and ``freemotion view --screenshot``.
"""

from __future__ import annotations

import base64
import json
import os
import select
import shutil
import subprocess
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from freemotion.errors import RunError

#: Looked up in this order on PATH; ``FREEMOTION_CHROMIUM`` (a path) overrides.
CHROMIUM_NAMES = ("chromium", "chromium-browser", "google-chrome", "google-chrome-stable")
#: The flags the project promises the page works under (WebGL then runs on SwiftShader, or the
#: page falls back to Canvas 2D).
HEADLESS_FLAGS = ("--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking")
#: Extra flags that allow WebGL on SwiftShader (software) in current Chromium.
SWIFTSHADER_FLAGS = ("--use-angle=swiftshader", "--enable-unsafe-swiftshader")
DEFAULT_TIMEOUT_S = 30.0


class BrowserError(RunError):
    """Chromium is missing, did not start, or answered a command with an error."""


def find_chromium() -> str | None:
    """Path of a Chromium/Chrome binary, or None."""
    env = os.environ.get("FREEMOTION_CHROMIUM")
    if env:
        return env if Path(env).is_file() else None
    for name in CHROMIUM_NAMES:
        path = shutil.which(name)
        if path:
            return path
    return None


@dataclass
class ConsoleEntry:
    level: str  # "error", "warning", "log", "exception" …
    text: str


@dataclass
class Browser:
    """``with Browser() as b: page = b.open(url)``. ``extra_flags`` go after
    :data:`HEADLESS_FLAGS`; the window is ``width`` x ``height`` CSS pixels."""

    width: int = 1280
    height: int = 800
    extra_flags: tuple[str, ...] = ()
    timeout_s: float = DEFAULT_TIMEOUT_S
    binary: str | None = None
    console: list[ConsoleEntry] = field(default_factory=list)

    def __enter__(self) -> Browser:
        binary = self.binary or find_chromium()
        if binary is None:
            raise BrowserError(f"no Chromium found (looked for {', '.join(CHROMIUM_NAMES)} on PATH "
                               "and FREEMOTION_CHROMIUM); install the Debian package 'chromium'")
        self._profile = tempfile.TemporaryDirectory(prefix="fm-chromium-")
        to_child_r, self._to_child = os.pipe()
        self._from_child, from_child_w = os.pipe()

        def wire_fds() -> None:  # runs in the child: the protocol's fds 3 and 4
            r, w = os.dup(to_child_r), os.dup(from_child_w)
            os.dup2(r, 3)
            os.dup2(w, 4)

        cmd = [binary, *HEADLESS_FLAGS, *self.extra_flags, "--remote-debugging-pipe",
               f"--user-data-dir={self._profile.name}", f"--window-size={self.width},{self.height}",
               "--no-first-run", "--no-default-browser-check", "--hide-scrollbars",
               "--mute-audio", "about:blank"]
        self._proc = subprocess.Popen(cmd, stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
                                      stderr=subprocess.DEVNULL, preexec_fn=wire_fds,
                                      close_fds=False)
        os.close(to_child_r)
        os.close(from_child_w)
        self._buf = b""
        self._next_id = 0
        self._events: list[dict] = []
        return self

    def __exit__(self, *exc: object) -> None:
        try:
            self.call("Browser.close", timeout_s=5.0)
        except BrowserError:
            pass
        try:
            self._proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            self._proc.kill()
            self._proc.wait()
        for fd in (self._to_child, self._from_child):
            try:
                os.close(fd)
            except OSError:
                pass
        self._profile.cleanup()

    # --- protocol ---------------------------------------------------------------------
    def _read_message(self, deadline: float) -> dict:
        while b"\0" not in self._buf:
            left = deadline - time.monotonic()
            if left <= 0:
                raise BrowserError("Chromium did not answer in time")
            ready, _, _ = select.select([self._from_child], [], [], left)
            if ready:
                chunk = os.read(self._from_child, 1 << 20)
                if not chunk:
                    raise BrowserError(f"Chromium closed the DevTools pipe (exit code "
                                       f"{self._proc.poll()})")
                self._buf += chunk
        raw, self._buf = self._buf.split(b"\0", 1)
        return json.loads(raw)

    def _note_event(self, msg: dict) -> None:
        method, p = msg.get("method"), msg.get("params", {})
        if method == "Runtime.consoleAPICalled":
            text = " ".join(str(a.get("value", a.get("description", "")))
                            for a in p.get("args", []))
            self.console.append(ConsoleEntry(p.get("type", "log"), text))
        elif method == "Runtime.exceptionThrown":
            d = p.get("exceptionDetails", {})
            text = d.get("exception", {}).get("description") or d.get("text", "")
            self.console.append(ConsoleEntry("exception", text))
        elif method == "Log.entryAdded":
            e = p.get("entry", {})
            self.console.append(ConsoleEntry(e.get("level", "info"), e.get("text", "")))
        self._events.append(msg)

    def call(self, method: str, params: dict | None = None, *, session: str | None = None,
             timeout_s: float | None = None) -> dict:
        """Send one protocol command and wait for its result."""
        self._next_id += 1
        msg: dict = {"id": self._next_id, "method": method, "params": params or {}}
        if session:
            msg["sessionId"] = session
        try:
            os.write(self._to_child, json.dumps(msg).encode() + b"\0")
        except OSError as e:
            raise BrowserError(f"cannot talk to Chromium: {e}") from None
        deadline = time.monotonic() + (timeout_s or self.timeout_s)
        while True:
            reply = self._read_message(deadline)
            if reply.get("id") == self._next_id:
                if "error" in reply:
                    raise BrowserError(f"{method}: {reply['error'].get('message')}")
                return reply.get("result", {})
            if "method" in reply:
                self._note_event(reply)

    def wait_event(self, method: str, *, session: str | None = None,
                   timeout_s: float | None = None) -> dict:
        for i, ev in enumerate(self._events):
            if ev.get("method") == method and (session is None or ev.get("sessionId") == session):
                return self._events.pop(i)
        deadline = time.monotonic() + (timeout_s or self.timeout_s)
        while True:
            msg = self._read_message(deadline)
            if "method" in msg:
                self._note_event(msg)
                if msg["method"] == method and (session is None or msg.get("sessionId") == session):
                    self._events.remove(msg)
                    return msg

    def open(self, url: str) -> Page:
        """A new tab showing ``url``, loaded (the ``load`` event has fired)."""
        target = self.call("Target.createTarget", {"url": "about:blank"})["targetId"]
        session = self.call("Target.attachToTarget",
                            {"targetId": target, "flatten": True})["sessionId"]
        page = Page(self, session)
        for domain in ("Page", "Runtime", "Log"):
            self.call(f"{domain}.enable", session=session)
        self.call("Emulation.setDeviceMetricsOverride", {"width": self.width, "height": self.height,
                                                          "deviceScaleFactor": 1, "mobile": False},
                  session=session)
        self.call("Page.navigate", {"url": url}, session=session)
        self.wait_event("Page.loadEventFired", session=session)
        return page


@dataclass
class Page:
    browser: Browser
    session: str

    def evaluate(self, expression: str) -> Any:
        """The value of a JavaScript expression (promises awaited), as JSON gives it."""
        r = self.browser.call("Runtime.evaluate", {"expression": expression, "returnByValue": True,
                                                   "awaitPromise": True}, session=self.session)
        if "exceptionDetails" in r:
            d = r["exceptionDetails"]
            raise BrowserError(f"JavaScript error in {expression!r}: "
                               f"{d.get('exception', {}).get('description') or d.get('text')}")
        return r.get("result", {}).get("value")

    def wait_for(self, expression: str, timeout_s: float = 10.0, poll_s: float = 0.05) -> Any:
        """Poll until ``expression`` is truthy; returns its value."""
        deadline = time.monotonic() + timeout_s
        while True:
            value = self.evaluate(expression)
            if value:
                return value
            if time.monotonic() > deadline:
                raise BrowserError(f"timed out waiting for {expression!r}")
            time.sleep(poll_s)

    def click(self, selector: str) -> None:
        """A real mouse click (press + release) at the centre of the element."""
        box = self.evaluate(
            f"(() => {{ const r = document.querySelector({json.dumps(selector)})"
            ".getBoundingClientRect(); return [r.left + r.width / 2, r.top + r.height / 2]; })()")
        for kind in ("mousePressed", "mouseReleased"):
            self.browser.call("Input.dispatchMouseEvent", {"type": kind, "x": box[0], "y": box[1],
                                                           "button": "left", "clickCount": 1},
                              session=self.session)

    def drag(self, x0: float, y0: float, x1: float, y1: float, steps: int = 8) -> None:
        """Press the left button at (x0, y0), move to (x1, y1), release (CSS pixels)."""
        call = self.browser.call
        call("Input.dispatchMouseEvent", {"type": "mousePressed", "x": x0, "y": y0,
                                          "button": "left", "clickCount": 1}, session=self.session)
        for k in range(1, steps + 1):
            x, y = x0 + (x1 - x0) * k / steps, y0 + (y1 - y0) * k / steps
            call("Input.dispatchMouseEvent", {"type": "mouseMoved", "x": x, "y": y,
                                              "button": "left", "buttons": 1}, session=self.session)
        call("Input.dispatchMouseEvent", {"type": "mouseReleased", "x": x1, "y": y1,
                                          "button": "left", "clickCount": 1}, session=self.session)

    def screenshot(self) -> bytes:
        """PNG of the viewport."""
        r = self.browser.call("Page.captureScreenshot", {"format": "png"}, session=self.session)
        return base64.b64decode(r["data"])


def screenshot_page(html_path: str | Path, png_path: str | Path, *, webgl: bool = True,
                    width: int = 1280, height: int = 800, time_s: float | None = None) -> dict:
    """Open a viewer page headless, optionally seek to ``time_s``, save a PNG; returns the
    viewer's state (renderer, frame, errors)."""
    flags = SWIFTSHADER_FLAGS if webgl else ()
    with Browser(width=width, height=height, extra_flags=flags) as b:
        page = b.open(Path(html_path).resolve().as_uri())
        page.wait_for("window.viewer && window.viewer.state.framesDrawn > 0")
        if time_s is not None:
            page.evaluate(f"window.viewer.seek({float(time_s)})")
        page.evaluate("window.viewer.redraw()")
        Path(png_path).write_bytes(page.screenshot())
        state = page.evaluate("({renderer: viewer.state.renderer, frame: viewer.state.frame, "
                              "errors: viewer.errors})")
    return state
