"""The stop signals of a Rhino session: SIGINT, SIGTERM, SIGHUP and SIGQUIT, turned into
exceptions while a session is open, and held back while the motors are being stopped or a
journal record is being written (so the stop is never cut short and the journal never loses a
line)."""

from __future__ import annotations

import signal
import threading
from collections.abc import Callable
from types import FrameType
from typing import Any

__all__ = ["STOP_SIGNALS", "SignalReceived", "StopSignals", "signal_exception"]

#: The signals an open session catches (where the platform has them): each stops every motor
#: (``Q``) and closes the journal before the session ends. SIGKILL cannot be caught.
STOP_SIGNALS: tuple[int, ...] = tuple(
    getattr(signal, name)
    for name in ("SIGINT", "SIGTERM", "SIGHUP", "SIGQUIT")
    if hasattr(signal, name)
)


class SignalReceived(SystemExit):
    """SIGTERM, SIGHUP or SIGQUIT ended a session (SIGINT stays a ``KeyboardInterrupt``).

    A :class:`SystemExit` whose code is the shell's convention for a death by signal,
    128 + the signal number, so that a program left by it exits with that status.

    Attributes:
        signum: the signal number.
        name: its name (``"SIGTERM"``).
    """

    def __init__(self, signum: int) -> None:
        self.signum = int(signum)
        self.name = signal.Signals(self.signum).name
        super().__init__(128 + self.signum)

    def __str__(self) -> str:
        return f"{self.name} received"


#: What :func:`signal.getsignal` returns: a handler, ``SIG_DFL``/``SIG_IGN``, or ``None``.
_Handler = Callable[[int, FrameType | None], Any] | int | signal.Handlers | None


def signal_exception(signum: int) -> BaseException:
    """What a stop signal raises: ``KeyboardInterrupt`` for SIGINT, else :class:`SignalReceived`."""
    return KeyboardInterrupt() if signum == signal.SIGINT else SignalReceived(signum)


class StopSignals:
    """The stop signals, turned into exceptions in the main thread while a session is open.

    Used as a context manager it marks a section that a signal must not cut short (a stop, a
    journal record, the close): a signal arriving inside waits, and is raised when the
    outermost section ends without an exception of its own.
    """

    def __init__(self) -> None:
        self.depth = 0
        self.pending: int | None = None
        self.received: list[str] = []
        self._previous: dict[int, _Handler] = {}

    def install(self) -> None:
        """Catch the stop signals that still have their default disposition."""
        if threading.current_thread() is not threading.main_thread():
            return  # only the main thread may set handlers (and receives the signals)
        for signum in STOP_SIGNALS:
            current = signal.getsignal(signum)
            default = signal.default_int_handler if signum == signal.SIGINT else signal.SIG_DFL
            # Ignored (nohup) or handled by the program: its choice, left alone.
            if current is default:
                self._previous[signum] = signal.signal(signum, self._handle)

    def restore(self) -> None:
        """Give the signals back their previous handlers."""
        for signum, handler in self._previous.items():
            signal.signal(signum, handler)
        self._previous.clear()

    def take_pending(self) -> int | None:
        signum, self.pending = self.pending, None
        return signum

    def _handle(self, signum: int, frame: object) -> None:
        self.received.append(signal.Signals(signum).name)
        if self.depth:
            # A termination request outranks an interrupt; either waits for the section.
            if self.pending is None or self.pending == signal.SIGINT:
                self.pending = signum
            return
        raise signal_exception(signum)

    def __enter__(self) -> StopSignals:
        self.depth += 1
        return self

    def __exit__(self, exc_type, exc, tb) -> None:
        self.depth -= 1
        if self.depth == 0 and exc_type is None:
            signum = self.take_pending()
            if signum is not None:
                raise signal_exception(signum)
