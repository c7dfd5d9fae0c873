"""Errors raised by the Rhino XR hardware front end.

Every error derives from :class:`RhinoError`, itself a :class:`kinframe.KinframeError`, so the
``kinframe`` command line prints it as one line and exits non-zero. Each message names the
problem and what would fix it.
"""

from __future__ import annotations

from collections.abc import Sequence

from kinframe.exceptions import KinframeError

__all__ = [
    "CalibrationError",
    "EmulatorError",
    "HomingError",
    "JournalError",
    "MotionError",
    "MotionTimeoutError",
    "NotHomedError",
    "PortInUseError",
    "ReplyError",
    "RhinoError",
    "RhinoLinkError",
    "RhinoProtocolError",
    "SoftLimitError",
    "StallError",
    "StopFailedError",
]


class RhinoError(KinframeError):
    """Root of every error of the :mod:`kinframe_hardware` package."""


class RhinoProtocolError(RhinoError):
    """A Mark III command cannot be encoded (unknown motor letter, step count out of range)."""


class ReplyError(RhinoProtocolError):
    """One reply byte is not a valid answer to the command that was sent.

    Raised by the reply decoders; :class:`~kinframe_hardware.link.RhinoLink` catches it,
    retries, and reports the last problem in a :class:`RhinoLinkError` when the retries run
    out.
    """

    def __init__(self, problem: str):
        self.problem = problem
        super().__init__(problem)


class RhinoLinkError(RhinoError):
    """The serial link failed: the port cannot be opened, or a reply is missing or garbled.

    Attributes:
        port: the pyserial URL of the link.
        command: the command being sent (printable), or ``None`` when opening the port.
        got: what came back, as hex (``"nothing"`` for a timeout).
    """

    def __init__(self, port: str, problem: str, command: str | None = None, got: str = ""):
        self.port = port
        self.command = command
        self.got = got
        self.problem = problem
        where = f"{port}: " if command is None else f"{port}: command {command!r}: "
        received = f"; received {got}" if got else ""
        super().__init__(f"{where}{problem}{received}")


class PortInUseError(RhinoLinkError):
    """The port is held by another process (another session would reset the arm under it).

    Attributes:
        pid: the holder's process id, when it could be found (else ``None``).
        holder: what the holder is and since when, e.g. ``"kinframe rhino session, since
            2025-01-02 10:00:00"`` (empty when unknown).
    """

    def __init__(self, port: str, pid: int | None = None, holder: str = ""):
        self.port = port
        self.command = None
        self.got = ""
        self.pid = pid
        self.holder = holder
        who = f"pid {pid}" if pid is not None else "another process"
        self.problem = f"in use by {who}" + (f" ({holder})" if holder else "")
        RhinoError.__init__(self, f"port {port} is {self.problem}; stop it first")


class CalibrationError(RhinoError):
    """A calibration file or value is invalid (the message names the entry and the fix)."""

    def __init__(self, problem: str, source: str | None = None):
        self.problem = problem
        self.source = source
        prefix = f"calibration {source}: " if source else "calibration: "
        super().__init__(prefix + problem)


class HomingError(RhinoError):
    """Homing one axis failed (the motors have been stopped when this reaches the caller)."""

    def __init__(self, motor: str, joint: str, problem: str):
        self.motor = motor
        self.joint = joint
        self.problem = problem
        super().__init__(f"homing motor {motor} ({joint}) failed: {problem}")


class NotHomedError(RhinoError):
    """A move was asked for before the arm was homed (the host does not know where it is)."""


class SoftLimitError(RhinoError):
    """A target lies outside the soft limits; nothing was sent to the controller.

    Attributes:
        violations: one human-readable line per joint out of range.
    """

    def __init__(self, violations: Sequence[str]):
        self.violations = list(violations)
        super().__init__(
            "target outside the soft limits, nothing sent: "
            + "; ".join(self.violations)
            + " (limits: the URDF and the calibration ranges)"
        )


class MotionError(RhinoError):
    """A move did not complete (the motors have been stopped when this reaches the caller)."""


class StallError(MotionError):
    """A motor's error register stopped draining: the joint is blocked (end stop, obstacle)."""

    def __init__(self, motor: str, outstanding: int, stalled_for: float):
        self.motor = motor
        self.outstanding = outstanding
        self.stalled_for = stalled_for
        super().__init__(
            f"motor {motor} stalled: {outstanding} steps still outstanding and none done for "
            f"{stalled_for:.2f} s (an end stop or an obstacle; check the arm, then home it)"
        )


class MotionTimeoutError(MotionError):
    """A move took longer than its timeout."""

    def __init__(self, timeout: float, pending: dict[str, int]):
        self.timeout = timeout
        self.pending = dict(pending)
        left = ", ".join(f"{m}: {n}" for m, n in sorted(self.pending.items()))
        super().__init__(
            f"move not finished after {timeout:.2f} s (steps left per motor: {left}); "
            f"give a longer timeout or check that the motors turn"
        )


class StopFailedError(RhinoError):
    """An error happened during a session AND the motors could not be stopped afterwards."""

    def __init__(self, original: BaseException, stop_error: BaseException):
        self.original = original
        self.stop_error = stop_error
        super().__init__(
            f"{original}; and the motors could NOT be stopped ({stop_error}): "
            f"switch the controller off"
        )


class JournalError(RhinoError):
    """A session journal cannot be written or read."""


class EmulatorError(RhinoError):
    """The controller emulator process could not be started or stopped."""
