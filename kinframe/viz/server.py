"""A meshcat server process that kinframe starts, owns and stops.

meshcat-python's own launcher cannot choose the web port, blocks forever if the server dies
while starting, and leaves the process running when Python is killed. :class:`MeshcatServer` runs
the same server (meshcat's ``ZMQWebSocketBridge``) in its own process group, waits for its two
addresses with a deadline, maps a busy port to :class:`PortInUseError`, and kills the whole
group on :meth:`MeshcatServer.stop` (or when the object is garbage collected, or at exit).

Run ``python -m kinframe.viz.server --port 7010`` to start a server by hand.
"""

from __future__ import annotations

import argparse
import errno
import os
import selectors
import signal
import subprocess
import sys
import tempfile
import time
import weakref
from collections.abc import Sequence

from kinframe._launch import python_module_command
from kinframe.viz.errors import PortInUseError, ServerStartError

__all__ = ["MeshcatServer", "main"]

# Exit codes of main(), read by MeshcatServer to raise the right error.
_EXIT_PORT_IN_USE = 3
_EXIT_ZMQ_IN_USE = 4


class MeshcatServer:
    """A meshcat server subprocess (web page + ZMQ command socket) on this machine.

    Args:
        port: web port of the viewer page; ``None`` lets meshcat take the first free port from
            7000.
        zmq_url: ZMQ address to bind (``"tcp://127.0.0.1:6010"``); ``None`` lets meshcat take
            the first free port from 6000.
        timeout: seconds to wait for the server to report its addresses.

    Raises:
        PortInUseError: ``port`` or ``zmq_url`` is taken.
        ServerStartError: the process exited or said nothing within ``timeout``.

    Attributes:
        web_url: the viewer page, e.g. ``http://127.0.0.1:7000/static/``.
        zmq_url: the command socket, e.g. ``tcp://127.0.0.1:6000``.
    """

    def __init__(
        self, *, port: int | None = None, zmq_url: str | None = None, timeout: float = 15.0
    ) -> None:
        options = []
        if port is not None:
            options += ["--port", str(int(port))]
        if zmq_url is not None:
            options += ["--zmq-url", zmq_url]
        # Not `python -m`: the current folder must not shadow the installed kinframe (a source
        # checkout has no compiled module).
        args = python_module_command("kinframe.viz.server", *options, unbuffered=True)
        # A new session puts the server in its own process group: Ctrl-C in a terminal does not
        # reach it (kinframe stops it cleanly instead), and stop() can kill the whole group.
        # stderr goes to a file, not a pipe: the server logs every browser connection there, and
        # a pipe nobody reads would eventually fill up and freeze it.
        self._stderr = tempfile.TemporaryFile()
        self._proc = subprocess.Popen(
            args,
            stdin=subprocess.DEVNULL,
            stdout=subprocess.PIPE,
            stderr=self._stderr,
            start_new_session=True,
        )
        self._finalizer = weakref.finalize(self, _kill_group, self._proc)
        try:
            lines = _read_lines(self._proc, ("zmq_url=", "web_url="), timeout)
        except BaseException:
            self.stop()
            raise
        if lines is None:
            code = self._proc.poll()
            self.stop()
            stderr = self.stderr_text()
            if code == _EXIT_PORT_IN_USE:
                raise PortInUseError(port if port is not None else "?")
            if code == _EXIT_ZMQ_IN_USE:
                raise PortInUseError(zmq_url or "?", what="ZMQ address")
            state = f"exited with code {code}" if code is not None else f"silent for {timeout:g} s"
            raise ServerStartError(f"the meshcat server {state}", stderr)
        self.zmq_url = lines["zmq_url="]
        self.web_url = lines["web_url="]

    @property
    def pid(self) -> int:
        """Process id of the server (also its process-group id)."""
        return self._proc.pid

    @property
    def running(self) -> bool:
        """True while the server process is alive."""
        return self._proc.poll() is None

    def stop(self) -> None:
        """Terminate the server's process group and reap it (idempotent)."""
        self._finalizer()
        if self._proc.stdout is not None:
            self._proc.stdout.close()

    def stderr_text(self) -> str:
        """What the server wrote to its standard error so far (connections, warnings)."""
        try:
            self._stderr.seek(0)
            return self._stderr.read().decode("utf-8", "replace")
        except (OSError, ValueError):
            return ""

    def __enter__(self) -> MeshcatServer:
        return self

    def __exit__(self, *exc: object) -> None:
        self.stop()

    def __repr__(self) -> str:
        state = "running" if self.running else "stopped"
        return f"MeshcatServer({getattr(self, 'web_url', '?')}, pid={self.pid}, {state})"


def _kill_group(proc: subprocess.Popen) -> None:
    """SIGTERM the process group, then SIGKILL it if it lingers."""
    if proc.poll() is not None:
        return
    for sig, grace in ((signal.SIGTERM, 3.0), (signal.SIGKILL, 3.0)):
        try:
            os.killpg(proc.pid, sig)
        except ProcessLookupError:
            break
        try:
            proc.wait(grace)
            break
        except subprocess.TimeoutExpired:
            continue


def _read_lines(
    proc: subprocess.Popen, prefixes: Sequence[str], timeout: float
) -> dict[str, str] | None:
    """Values of the stdout lines starting with ``prefixes``; ``None`` on exit or timeout."""
    found: dict[str, str] = {}
    deadline = time.monotonic() + timeout
    buffer = b""
    fd = proc.stdout.fileno()
    with selectors.DefaultSelector() as sel:
        sel.register(fd, selectors.EVENT_READ)
        while len(found) < len(prefixes):
            remaining = deadline - time.monotonic()
            if remaining <= 0 or not sel.select(remaining):
                return None
            chunk = os.read(fd, 4096)
            if not chunk:  # EOF: the process exited
                proc.wait(1.0)
                return None
            buffer += chunk
            *complete, buffer = buffer.split(b"\n")
            for raw in complete:
                line = raw.decode("utf-8", "replace").strip()
                for prefix in prefixes:
                    if line.startswith(prefix):
                        found[prefix] = line[len(prefix) :]
    return found


def main(argv: Sequence[str] | None = None) -> int:
    """Run meshcat's server in this process; print ``zmq_url=`` and ``web_url=`` lines."""
    parser = argparse.ArgumentParser(
        prog="python -m kinframe.viz.server", description="Run a meshcat server."
    )
    parser.add_argument("--port", type=int, help="web port (default: first free from 7000)")
    parser.add_argument("--zmq-url", help="ZMQ address to bind (default: first free from 6000)")
    args = parser.parse_args(argv)

    import zmq
    from meshcat.servers.zmqserver import ZMQWebSocketBridge

    try:
        bridge = ZMQWebSocketBridge(zmq_url=args.zmq_url, port=args.port)
    except zmq.ZMQError as exc:
        print(f"error: ZMQ address {args.zmq_url} unusable: {exc}", file=sys.stderr)
        return _EXIT_ZMQ_IN_USE
    except OSError as exc:
        if exc.errno == errno.EADDRINUSE:
            print(f"error: port {args.port} is in use", file=sys.stderr)
            return _EXIT_PORT_IN_USE
        raise
    print(f"zmq_url={bridge.zmq_url}")
    print(f"web_url={bridge.web_url}", flush=True)
    # Nobody reads stdout after the two address lines: send the rest to /dev/null so that a
    # full pipe can never block the server.
    devnull = os.open(os.devnull, os.O_WRONLY)
    os.dup2(devnull, sys.stdout.fileno())
    os.close(devnull)
    try:
        bridge.run()
    except KeyboardInterrupt:
        pass
    return 0


if __name__ == "__main__":  # pragma: no cover - run as a subprocess
    sys.exit(main())
