"""A meshcat server process that kinframe starts, owns and stops.

meshcat-python's own launcher cannot choose the web port, blocks forever if the server dies
while starting, and leaves the process running when Python is killed. :class:`MeshcatServer` runs
the same server (meshcat's ``ZMQWebSocketBridge``) in its own process group, waits for its two
addresses with a deadline, maps a busy port to :class:`PortInUseError`, and kills the whole
group on :meth:`MeshcatServer.stop` (or when the object is garbage collected, or at exit).

The web server listens on 127.0.0.1 only unless told otherwise: meshcat 0.3.2 passes its
``host`` to the ZMQ socket and the printed URL but calls tornado's ``listen(port)`` without an
address, which binds every interface, and any websocket client gets the whole scene, mesh files
included, without authentication. ``host=`` (``kinframe view --host``) shares the page on
another address on purpose; the ZMQ command socket, which can change the scene, stays on
127.0.0.1 whatever the host.

Run ``python -m kinframe.viz.server --port 7010`` to start a server by hand.
"""

from __future__ import annotations

import argparse
import errno
import functools
import ipaddress
import os
import selectors
import signal
import socket
import subprocess
import sys
import tempfile
import time
import urllib.parse
import weakref
from collections.abc import Sequence
from typing import IO, cast

from kinframe._launch import python_module_command
from kinframe.viz.errors import PortInUseError, ServerStartError

__all__ = ["LOCAL_HOST", "MeshcatServer", "is_loopback", "is_wildcard", "main"]

#: The address the web server listens on by default: this machine only.
LOCAL_HOST = "127.0.0.1"

# Exit codes of main(), read by MeshcatServer to raise the right error.
_EXIT_PORT_IN_USE = 3
_EXIT_ZMQ_IN_USE = 4
_EXIT_BAD_HOST = 5


class MeshcatServer:
    """A meshcat server subprocess (web page + ZMQ command socket) on this machine.

    Args:
        port: web port of the viewer page; ``None`` lets meshcat take the first free port from
            7000.
        zmq_url: ZMQ address to bind (``"tcp://127.0.0.1:6010"``); ``None`` lets meshcat take
            the first free port from 6000 on 127.0.0.1.
        host: address the web page is served on. The default, 127.0.0.1, serves this machine
            only; another address (``"0.0.0.0"``: every IPv4 interface, ``"::"``: every IPv6
            one) serves the whole scene, mesh files included, to anyone who can reach it,
            without authentication.
        timeout: seconds to wait for the server to report its addresses.

    Raises:
        PortInUseError: ``port`` or ``zmq_url`` is taken.
        ServerStartError: the process exited or said nothing within ``timeout``, or cannot
            listen on ``host``.

    Attributes:
        web_url: the viewer page, e.g. ``http://127.0.0.1:7000/static/`` (on 127.0.0.1 or ::1
            for a wildcard ``host``).
        zmq_url: the command socket, e.g. ``tcp://127.0.0.1:6000``.
        host: the address the web page is served on.
        port: the web port.
    """

    def __init__(
        self,
        *,
        port: int | None = None,
        zmq_url: str | None = None,
        host: str = LOCAL_HOST,
        timeout: float = 15.0,
    ) -> None:
        self.host = host
        options = ["--host", host]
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
            if code == _EXIT_BAD_HOST:
                reason = (stderr.strip().splitlines() or ["?"])[-1].removeprefix("error: ")
                raise ServerStartError(reason)
            state = f"exited with code {code}" if code is not None else f"silent for {timeout:g} s"
            raise ServerStartError(f"the meshcat server {state}", stderr)
        self.zmq_url = lines["zmq_url="]
        self.web_url = lines["web_url="]
        self.port = urllib.parse.urlsplit(self.web_url).port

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
    """Values of the lines ``proc`` (started with ``stdout=PIPE``) writes that start with
    ``prefixes``; ``None`` on exit or timeout."""
    found: dict[str, str] = {}
    deadline = time.monotonic() + timeout
    buffer = b""
    fd = cast(IO[bytes], proc.stdout).fileno()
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


def is_loopback(host: str) -> bool:
    """True if ``host`` is an address (or ``localhost``) that only this machine can reach."""
    if host.lower() == "localhost":
        return True
    try:
        return ipaddress.ip_address(host.strip("[]")).is_loopback
    except ValueError:
        return False


def is_wildcard(host: str) -> bool:
    """True for an address that means every interface (``0.0.0.0``, ``::``)."""
    try:
        return ipaddress.ip_address(host.strip("[]")).is_unspecified
    except ValueError:
        return False


def _page_host(host: str) -> str:
    """The host part of the page's URL when serving on ``host`` (brackets for IPv6)."""
    host = host.strip("[]")
    if is_wildcard(host):
        # Every interface includes the loopback one of the same family: a URL that works here.
        host = "::1" if ":" in host else LOCAL_HOST
    return f"[{host}]" if ":" in host else host


def _check_host(host: str) -> str | None:
    """Why the web server cannot listen on ``host``, or ``None`` if it can."""
    if not host.strip("[]"):
        return "--host must name an address (127.0.0.1, or 0.0.0.0 for every interface)"
    try:
        infos = socket.getaddrinfo(
            host.strip("[]"), 0, type=socket.SOCK_STREAM, flags=socket.AI_PASSIVE
        )
        for family, kind, proto, _, address in infos:
            with socket.socket(family, kind, proto) as probe:
                probe.bind(address)
    except OSError as exc:
        return (
            f"cannot serve the viewer on --host {host} ({exc.strerror or exc}); give an address "
            f"of this machine, e.g. 127.0.0.1 (the default) or 0.0.0.0 for every interface"
        )
    return None


def _bridge_class() -> type:
    """meshcat's ``ZMQWebSocketBridge`` with its web server bound to one address."""
    from meshcat.servers.zmqserver import ZMQWebSocketBridge

    class Bridge(ZMQWebSocketBridge):
        def __init__(self, *, web_host: str, **kwargs) -> None:
            self._web_host = web_host.strip("[]")
            # meshcat uses its host for the ZMQ socket (and the URL): keep that one local.
            super().__init__(host=LOCAL_HOST, **kwargs)

        def make_app(self):
            app = super().make_app()
            # meshcat calls app.listen(port) (also while looking for a free port): without an
            # address, tornado binds every interface.
            app.listen = functools.partial(app.listen, address=self._web_host)
            return app

    return Bridge


def main(argv: Sequence[str] | None = None) -> int:
    """Run meshcat's server in this process; print ``zmq_url=`` and ``web_url=`` lines."""
    parser = argparse.ArgumentParser(
        prog="python -m kinframe.viz.server", description="Run a meshcat server."
    )
    parser.add_argument("--port", type=int, help="web port (default: first free from 7000)")
    parser.add_argument("--zmq-url", help="ZMQ address to bind (default: first free from 6000)")
    parser.add_argument(
        "--host",
        default=LOCAL_HOST,
        help="address to serve the web page on (default 127.0.0.1: this machine only)",
    )
    args = parser.parse_args(argv)
    problem = _check_host(args.host)
    if problem is not None:
        print(f"error: {problem}", file=sys.stderr)
        return _EXIT_BAD_HOST

    import zmq

    try:
        bridge = _bridge_class()(web_host=args.host, zmq_url=args.zmq_url, port=args.port)
    except zmq.ZMQError as exc:
        print(f"error: ZMQ address {args.zmq_url} unusable: {exc}", file=sys.stderr)
        return _EXIT_ZMQ_IN_USE
    except OSError as exc:
        if exc.errno == errno.EADDRINUSE:
            print(f"error: port {args.port} is in use", file=sys.stderr)
            return _EXIT_PORT_IN_USE
        raise
    bridge.web_url = f"http://{_page_host(args.host)}:{bridge.fileserver_port}/static/"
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
