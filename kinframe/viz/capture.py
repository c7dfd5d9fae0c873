"""Screenshots of a viewer page with headless Chromium (for tests and the README images).

A plain ``chromium --screenshot`` does not wait for meshcat: the scene arrives over a websocket,
which Chromium's virtual-time budget does not count, so a heavy scene (meshes of several MB) is
captured before it is drawn. :func:`screenshot` drives Chromium through its DevTools protocol
instead (over a pipe, ``--remote-debugging-pipe``: no port, no extra package): it opens the
page, waits until a JavaScript condition holds (for meshcat, "every scene command received",
see :func:`meshcat_ready`), lets WebGL (SwiftShader, the CPU renderer) draw a few frames, and
captures the page. Each run uses a fresh, empty profile directory and its own process group,
killed at the end.
"""

from __future__ import annotations

import base64
import fcntl
import json
import math
import numbers
import os
import selectors
import shutil
import signal
import subprocess
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from kinframe.viz.errors import BrowserNotFoundError, ScreenshotError, ViewerError

__all__ = ["CHROMIUM_NAMES", "Capture", "find_chromium", "meshcat_ready", "screenshot"]

#: Executable names tried, in order, after ``$KINFRAME_CHROMIUM``.
CHROMIUM_NAMES = ("chromium", "chromium-browser", "google-chrome", "google-chrome-stable")

_FLAGS = (
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    # WebGL through SwiftShader, Chromium's CPU renderer: the only GL there is in a container.
    "--use-angle=swiftshader",
    "--enable-unsafe-swiftshader",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--disable-extensions",
    "--hide-scrollbars",
    "--mute-audio",
    "--remote-debugging-pipe",
)

# Resolves after three animation frames: the last scene command is drawn by then.
_SETTLE_JS = (
    "new Promise(done => requestAnimationFrame(() => requestAnimationFrame("
    "() => requestAnimationFrame(() => done(true)))))"
)


def find_chromium() -> str | None:
    """Path of a Chromium executable: ``$KINFRAME_CHROMIUM``, else the first on ``PATH``."""
    env = os.environ.get("KINFRAME_CHROMIUM")
    if env:
        return env if Path(env).is_file() else shutil.which(env)
    for name in CHROMIUM_NAMES:
        found = shutil.which(name)
        if found:
            return found
    return None


def meshcat_ready(commands: int) -> str:
    """JavaScript that is true once a meshcat page has received ``commands`` scene commands.

    A server replays its scene to each new browser as one websocket message per command;
    :attr:`kinframe.viz.SceneSnapshot.commands` is that count.
    """
    return f"typeof viewer !== 'undefined' && viewer.num_messages_received >= {int(commands)}"


@dataclass(frozen=True)
class Capture:
    """What :func:`screenshot` captures and how long it may take (validated on construction).

    Attributes:
        width, height: viewport and image size [px].
        ready: a JavaScript expression polled until it is true before the capture (e.g.
            :func:`meshcat_ready`); ``None`` waits for the page's load event only.
        settle: extra seconds to wait once ready (textures, late frames).
        timeout: wall-clock limit for the whole run [s].
        chromium: the browser executable; default :func:`find_chromium`.

    Raises:
        ViewerError: a size that is not a positive whole number of pixels, a negative
            ``settle`` or a ``timeout`` that is not positive.
    """

    width: int = 800
    height: int = 600
    ready: str | None = None
    settle: float = 0.3
    timeout: float = 60.0
    chromium: str | None = None

    def __post_init__(self) -> None:
        for name in ("width", "height"):
            value = getattr(self, name)
            if not (_is_number(value) and math.isfinite(value) and value == int(value) >= 1):
                raise ViewerError(
                    f"screenshot {name} must be a whole number ≥ 1 [px], got {value!r}"
                )
            object.__setattr__(self, name, int(value))
        if not (_is_number(self.settle) and self.settle >= 0):
            raise ViewerError(f"screenshot settle must be ≥ 0 [s], got {self.settle!r}")
        if not (_is_number(self.timeout) and self.timeout > 0):
            raise ViewerError(f"screenshot timeout must be > 0 [s], got {self.timeout!r}")


def _is_number(value: object) -> bool:
    return isinstance(value, numbers.Real) and not isinstance(value, bool)


def screenshot(url: str, path: str | Path, capture: Capture | None = None) -> Path:
    """Load ``url`` in headless Chromium and save a PNG at ``path``.

    Args:
        url: the page (a meshcat viewer URL such as ``http://127.0.0.1:7000/static/``).
        path: the PNG to write (parent folders are created).
        capture: image size, ready condition and time limits (default: :class:`Capture`'s,
            800×600 once the page has loaded).

    Raises:
        BrowserNotFoundError: no Chromium is installed.
        ScreenshotError: Chromium failed, the page never became ready, or no image came back.
    """
    capture = Capture() if capture is None else capture
    exe = capture.chromium or find_chromium()
    if exe is None:
        raise BrowserNotFoundError(("$KINFRAME_CHROMIUM", *CHROMIUM_NAMES))
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    deadline = time.monotonic() + capture.timeout
    with tempfile.TemporaryDirectory(prefix="kinframe-chromium-") as profile:
        args = [
            exe,
            *_FLAGS,
            f"--user-data-dir={profile}",
            f"--window-size={capture.width},{capture.height}",
            "about:blank",
        ]
        with _DevTools(args, deadline) as tools:
            data = _capture_page(tools, url, capture, deadline)
    png = base64.b64decode(data)
    if not png.startswith(b"\x89PNG"):
        raise ScreenshotError(f"Chromium returned no PNG for {url}")
    out.write_bytes(png)
    return out


def _capture_page(tools: _DevTools, url: str, capture: Capture, deadline: float) -> str:
    """Open ``url`` in a new tab, wait until it is ready and drawn, and return the PNG (base64)."""
    target = tools.call("Target.createTarget", {"url": "about:blank"})["targetId"]
    session = tools.call("Target.attachToTarget", {"targetId": target, "flatten": True})[
        "sessionId"
    ]
    metrics = {"width": capture.width, "height": capture.height}
    tools.call(
        "Emulation.setDeviceMetricsOverride",
        {**metrics, "deviceScaleFactor": 1, "mobile": False},
        session,
    )
    tools.call("Page.navigate", {"url": url}, session)
    condition = "document.readyState === 'complete'"
    if capture.ready:
        condition = f"{condition} && ({capture.ready})"
    while not tools.evaluate(condition, session):
        if time.monotonic() > deadline:
            raise ScreenshotError(
                f"{url} did not become ready ({condition}) within {capture.timeout:g} s"
            )
        time.sleep(0.05)
    tools.evaluate(_SETTLE_JS, session)
    time.sleep(capture.settle)
    tools.evaluate(_SETTLE_JS, session)
    return tools.call("Page.captureScreenshot", {"format": "png"}, session)["data"]


class _DevTools:
    """A Chromium process and its DevTools protocol over ``--remote-debugging-pipe``.

    Chromium reads NUL-terminated JSON commands on its fd 3 and writes replies and events on
    its fd 4.
    """

    def __init__(self, args: list[str], deadline: float) -> None:
        self._deadline = deadline
        self._next_id = 0
        self._buffer = b""
        to_child_r, self._to_child = os.pipe()
        self._from_child, from_child_w = os.pipe()

        def wire_pipes() -> None:  # runs in the child, between fork and exec
            # Copy both ends above fd 9 first, so that placing them on 3 and 4 cannot overwrite
            # one with the other. dup2 leaves 3 and 4 inheritable; every other descriptor of
            # ours is close-on-exec, so Chromium gets exactly these two.
            r = fcntl.fcntl(to_child_r, fcntl.F_DUPFD_CLOEXEC, 10)
            w = fcntl.fcntl(from_child_w, fcntl.F_DUPFD_CLOEXEC, 10)
            os.dup2(r, 3)
            os.dup2(w, 4)

        try:
            self._proc = subprocess.Popen(
                args,
                stdin=subprocess.DEVNULL,
                stdout=subprocess.DEVNULL,
                stderr=subprocess.DEVNULL,
                close_fds=False,  # closing would happen after wire_pipes and undo it
                preexec_fn=wire_pipes,
                start_new_session=True,
            )
        except (OSError, subprocess.SubprocessError) as exc:
            raise ScreenshotError(f"cannot start Chromium ({args[0]}): {exc}") from None
        finally:
            os.close(to_child_r)
            os.close(from_child_w)

    def __enter__(self) -> _DevTools:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def close(self) -> None:
        """Ask Chromium to quit (it reaps its helpers), then kill its process group anyway."""
        if self._proc.poll() is None:
            try:
                message = {"id": 0, "method": "Browser.close", "params": {}}
                os.write(self._to_child, json.dumps(message).encode() + b"\0")
                self._proc.wait(5.0)
            except (OSError, subprocess.TimeoutExpired):
                pass
        for fd in (self._to_child, self._from_child):
            try:
                os.close(fd)
            except OSError:
                pass
        try:
            os.killpg(self._proc.pid, signal.SIGKILL)  # any helper left behind
        except ProcessLookupError:
            pass
        self._proc.wait()

    def call(self, method: str, params: dict | None = None, session: str | None = None) -> dict:
        """Send one command and return its ``result`` (events in between are skipped)."""
        self._next_id += 1
        message: dict[str, Any] = {"id": self._next_id, "method": method, "params": params or {}}
        if session is not None:
            message["sessionId"] = session
        try:
            os.write(self._to_child, json.dumps(message).encode() + b"\0")
        except BrokenPipeError:
            raise ScreenshotError(f"Chromium exited (code {self._proc.poll()})") from None
        while True:
            reply = self._read()
            if reply.get("id") == self._next_id:
                if "error" in reply:
                    raise ScreenshotError(f"Chromium refused {method}: {reply['error']}")
                return reply.get("result", {})

    def evaluate(self, expression: str, session: str) -> Any:
        """The value of a JavaScript expression in the page (promises are awaited)."""
        result = self.call(
            "Runtime.evaluate",
            {"expression": expression, "returnByValue": True, "awaitPromise": True},
            session,
        )
        return result.get("result", {}).get("value")

    def _read(self) -> dict:
        with selectors.DefaultSelector() as sel:
            sel.register(self._from_child, selectors.EVENT_READ)
            while b"\0" not in self._buffer:
                remaining = self._deadline - time.monotonic()
                if remaining <= 0 or not sel.select(remaining):
                    raise ScreenshotError("Chromium did not answer in time")
                chunk = os.read(self._from_child, 1 << 16)
                if not chunk:
                    raise ScreenshotError(f"Chromium exited (code {self._proc.wait()})")
                self._buffer += chunk
        raw, self._buffer = self._buffer.split(b"\0", 1)
        return json.loads(raw)
