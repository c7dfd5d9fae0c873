"""A meshcat client connection that gives up instead of hanging.

meshcat's ``ViewerWindow`` sends every command on a ZMQ REQ socket and waits for the reply with
no time limit, so a wrong ``--zmq-url`` or a server that died freezes the program. The
:func:`connect` window below is meshcat's own class with every wait bounded by a timeout: a
server that does not answer raises :class:`ViewerConnectionError` instead.
"""

from __future__ import annotations

import contextlib
import functools
import io
from collections.abc import Callable
from typing import TYPE_CHECKING, Any

from kinframe.viz import _deps
from kinframe.viz.errors import ViewerConnectionError, ViewerError

__all__ = ["connect", "probe"]


def probe(zmq_url: str, timeout: float = 2.0) -> str:
    """The web URL of the meshcat server at ``zmq_url``; raises if it does not answer in time."""
    zmq = _deps.require("zmq")
    socket = zmq.Context.instance().socket(zmq.REQ)
    socket.setsockopt(zmq.LINGER, 0)
    socket.setsockopt(zmq.RCVTIMEO, int(timeout * 1000))
    socket.setsockopt(zmq.SNDTIMEO, int(timeout * 1000))
    try:
        socket.connect(zmq_url)
        socket.send(b"url")
        return socket.recv().decode("utf-8")
    except zmq.Again:
        raise ViewerConnectionError(zmq_url, timeout) from None
    except zmq.ZMQError as exc:
        raise ViewerConnectionError(zmq_url, timeout, during=str(exc)) from None
    finally:
        socket.close()


def connect(zmq_url: str, timeout: float = 5.0) -> Any:
    """A meshcat ``ViewerWindow`` connected to the server at ``zmq_url``, with bounded waits.

    Args:
        zmq_url: the server's ZMQ address (``tcp://127.0.0.1:6000``).
        timeout: seconds to wait for any reply of the server.

    Raises:
        ViewerConnectionError: nothing answered at ``zmq_url`` within ``timeout``.
        MissingExtraError: meshcat is not installed.
    """
    # Probe on a throwaway socket first: meshcat's constructor itself asks for the URL.
    probe(zmq_url, timeout)
    window_cls = _window_class()
    # meshcat prints "You can open the visualizer by visiting ..." on construction; kinframe
    # reports the URL itself.
    with contextlib.redirect_stdout(io.StringIO()):
        return window_cls(zmq_url, timeout)


# The mixin's super() is meshcat's ViewerWindow, which has no type information.
_WindowBase: Any = Any if TYPE_CHECKING else object


class _BoundedWaits(_WindowBase):
    """What meshcat's ``ViewerWindow`` gains in :func:`connect`: every reply must arrive within
    ``timeout`` seconds. Mixed in before ``ViewerWindow`` (see :func:`_window_class`), so
    ``super()`` is meshcat's class."""

    def __init__(self, zmq_url: str, timeout: float) -> None:
        self.timeout = float(timeout)
        self.zmq_socket: Any = None
        super().__init__(zmq_url, start_server=False, server_args=[])

    def connect_zmq(self) -> None:
        zmq = _deps.require("zmq")
        # meshcat reconnects once in its constructor: close the old socket, do not leak it.
        if self.zmq_socket is not None:
            self.zmq_socket.close(linger=0)
        socket = self.context.socket(zmq.REQ)
        socket.setsockopt(zmq.LINGER, 0)
        socket.setsockopt(zmq.RCVTIMEO, int(self.timeout * 1000))
        socket.setsockopt(zmq.SNDTIMEO, int(self.timeout * 1000))
        socket.connect(self.zmq_url)
        self.zmq_socket = socket

    def _bounded(self, call: Callable[[], Any], during: str) -> Any:
        zmq = _deps.require("zmq")
        if self.zmq_socket is None:
            raise ViewerError(f"the connection to {self.zmq_url} is closed")
        try:
            return call()
        except zmq.Again:
            # A REQ socket that missed its reply cannot send again: start afresh.
            self.connect_zmq()
            raise ViewerConnectionError(self.zmq_url, self.timeout, during) from None

    def request_web_url(self) -> str:
        return self._bounded(super().request_web_url, "asking for the viewer URL")

    def send(self, command: Any) -> None:
        self._bounded(functools.partial(super().send, command), "sending")

    def get_scene(self) -> str:
        return self._bounded(super().get_scene, "reading the scene")

    def close(self) -> None:
        """Close the socket (meshcat 0.3.2's Visualizer.close() expects this method)."""
        if self.zmq_socket is not None:
            self.zmq_socket.close(linger=0)
            self.zmq_socket = None


@functools.lru_cache(maxsize=1)
def _window_class() -> type:
    """meshcat's ``ViewerWindow`` with bounded waits (meshcat is imported on first use)."""
    visualizer = _deps.require("meshcat.visualizer")
    return type("TimeoutWindow", (_BoundedWaits, visualizer.ViewerWindow), {})
