"""The session under a :class:`~kinframe_hardware.arm.RhinoArm`: its link, controller, journal
and stop signals, the state estimate (host-kept counts → joint values → tool pose), and the
safety stops that keep the arm still when anything goes wrong.

* Any exception while the controller is driven (:meth:`Session.guard`), and any exception that
  ends an open session other than a refused target (:data:`REFUSALS`), sends ``Q`` (every motor
  stops) before it reaches the caller; if even ``Q`` cannot be sent the caller gets
  :class:`~kinframe_hardware.exceptions.StopFailedError`.
* A normal close sends ``Q`` too, unless nothing was sent since the last one.
* A stop signal that arrives while the motors are being stopped, a journal record is being
  written or the session is closing waits until that is done
  (:mod:`kinframe_hardware.signals`).
* Each ``Q`` that cuts a motor's move short widens that motor's count error bound by
  ``max_outstanding`` counts until the arm is homed again (:meth:`Session.count_bounds`).
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping
from contextlib import contextmanager
from dataclasses import dataclass, field, fields
from pathlib import Path

from kinframe.exceptions import CollisionError, ConfigurationError, UnreachableTargetError
from kinframe.robot import Robot

from .calibration import Calibration
from .controller import MarkIIIController, MotionSettings
from .exceptions import (
    CalibrationError,
    NotHomedError,
    RhinoError,
    SoftLimitError,
    StopFailedError,
)
from .homing import HomingReport, HomingSettings, home_arm
from .journal import Journal, resume_counts
from .link import LinkSettings, RhinoLink
from .protocol import ProtocolSettings
from .signals import StopSignals, signal_exception
from .state import ArmState

__all__ = ["REFUSALS", "Session", "SessionSettings"]

#: Errors raised before anything is sent: the target was refused and every motor is idle.
REFUSALS: tuple[type[Exception], ...] = (
    SoftLimitError,
    UnreachableTargetError,
    CollisionError,
    NotHomedError,
    ConfigurationError,
    CalibrationError,
)


@dataclass(frozen=True)
class SessionSettings:
    """How a session talks to the controller and what it keeps (validated on construction).

    Attributes:
        link: serial settings, timeouts, retries.
        protocol: the uncertain parts of the Mark III protocol.
        motion: chunking, polling, stall detection and default timeouts.
        homing: homing procedure parameters.
        journal: path of the session journal (JSON lines, appended to), or ``None``.
        resume: continue from the last state of a cleanly closed session in ``journal``.
        catch_signals: catch the stop signals that have their default disposition while the
            session is open.
    """

    link: LinkSettings = field(default_factory=LinkSettings)
    protocol: ProtocolSettings = field(default_factory=ProtocolSettings)
    motion: MotionSettings = field(default_factory=MotionSettings)
    homing: HomingSettings = field(default_factory=HomingSettings)
    journal: Path | None = None
    resume: bool = False
    catch_signals: bool = True

    def __post_init__(self) -> None:
        if self.resume and self.journal is None:
            raise RhinoError("resume needs the journal of the previous session (journal=PATH)")
        object.__setattr__(self, "catch_signals", bool(self.catch_signals))

    def record(self) -> dict:
        """The settings as the journal's ``open`` record holds them."""
        return {
            "link": _plain(self.link),
            "protocol": _plain(self.protocol),
            "motion": _plain(self.motion),
            "homing": _plain(self.homing),
        }


class Session:
    """One session's link, controller, journal, stop signals, state estimate and safety stops.

    Args:
        port: pyserial URL of the controller.
        calibration: the encoder map (its motors are the ones the session drives).
        robot: the kinematic model (the state's tool pose).
        settings: link, protocol, motion and homing settings, the journal, resume and signals.
    """

    def __init__(
        self, port: str, calibration: Calibration, robot: Robot, settings: SessionSettings
    ) -> None:
        self.port = port
        self.calibration = calibration
        self.robot = robot
        self.settings = settings
        self.journal = Journal(None)
        #: True once homing succeeded (or a session was resumed).
        self.homed = False
        # The exception the session already stopped the motors for (None: none since homing).
        self.handled: BaseException | None = None
        self._link: RhinoLink | None = None
        self._controller: MarkIIIController | None = None
        self._signals = StopSignals()
        # The journal's count of commands sent, right after the last Q (None: no Q yet):
        # nothing sent since means every motor is already stopped.
        self._stop_mark: int | None = None
        self._stop_failed = False
        # Resets that cut each motor's move short since it was homed (its count's error bound
        # is that many times max_outstanding).
        self._cuts: dict[str, int] = dict.fromkeys(calibration.motors, 0)

    # -- lifetime -------------------------------------------------------------------------------
    def open(self) -> None:
        """Open the link, reset the controller (``Q``, flush) and start the journal; from here
        until :meth:`close` the stop signals are caught (``catch_signals``)."""
        settings = self.settings
        resumed = (
            resume_counts(settings.journal, self.port)
            if settings.resume and settings.journal is not None
            else None
        )
        self.journal = Journal(settings.journal)
        self._signals = StopSignals()
        self.journal.guard = self._signals  # a signal never cuts a record in two
        if settings.catch_signals:
            self._signals.install()
        self.journal.record(
            "open",
            port=self.port,
            **settings.record(),
            calibration=self.calibration.to_dict(),
            calibration_source=self.calibration.source,
            resume=resumed is not None,
        )
        self._link = RhinoLink(self.port, settings.link, self.journal)
        try:
            self._link.open()
        except BaseException as exc:
            self.journal.record(
                "error", operation="open", type=type(exc).__name__, message=str(exc)
            )
            self.close(exc)
            raise
        self._controller = MarkIIIController(
            self._link, settings.protocol, settings.motion, self.journal
        )
        try:
            with self.guard("connect"):
                self.send_stop()
                if resumed is not None:
                    self._controller.set_positions(resumed)
                    self.homed = True
        except BaseException as exc:
            self.close(exc)  # __exit__ does not run when __enter__ fails
            raise
        self.record_state()

    def close(self, ending: BaseException | None) -> None:
        """Stop every motor (unless nothing was sent since the last ``Q``), record the close,
        close the link and the journal and give the stop signals back their handlers.

        ``ending`` is the exception ending the session (None for a normal end): a stop signal
        received while closing a session that ends normally is raised here.
        """
        signals = self._signals
        signals.depth += 1  # nothing cuts the close short; a signal waits for its end
        try:
            if self._controller is not None:
                self._record_close(self._controller)
        finally:
            try:
                if self._link is not None:
                    self._link.close()
                self._link = None
                self._controller = None
                self.journal.close()
            finally:
                signals.restore()
                signals.depth -= 1
        pending = signals.take_pending()
        if pending is not None and ending is None:
            # Received while closing a session that was ending normally: it ends the program
            # now, as it would have without the session.
            raise signal_exception(pending)

    def _record_close(self, controller: MarkIIIController) -> None:
        stopped = True
        if self._stop_mark != self.journal.sends and not self._stop_failed:
            # A normal end too: whatever may still be queued must not run on alone.
            try:
                self.send_stop()
                self.journal.record("event", what="stop_all", at="close")
            except RhinoError as exc:
                stopped = False
                self.journal.record("stop", ok=False, error=str(exc))
        motors = self.calibration.motors
        # A refused target (the exception ending a `with` block) sent nothing: clean.
        clean = (
            stopped
            and self.handled is None
            and all(controller.is_idle(m) and controller.is_exact(m) for m in motors)
        )
        extra = {"signals": list(self._signals.received)} if self._signals.received else {}
        self.journal.record(
            "close", clean=clean, homed=self.homed, counts=controller.positions(motors), **extra
        )

    def end(self, exc: BaseException | None) -> None:
        """End the session on leaving a ``with`` block that ``exc`` (or nothing) ended."""
        try:
            if (
                exc is not None
                and exc is not self.handled
                and not isinstance(exc, REFUSALS)
                and self._controller is not None
            ):
                # An error in the caller's code inside the session (or a stop signal between
                # two commands): stop everything too. (A refused target sent nothing and left
                # every motor idle: nothing to stop.)
                self._abort("session", exc)
        except BaseException as failure:
            self.close(failure)
            raise
        self.close(exc)

    # -- safety ---------------------------------------------------------------------------------
    @contextmanager
    def guard(self, operation: str) -> Iterator[MarkIIIController]:
        """Drive the controller; on ANY exception stop all motors before re-raising."""
        controller = self.require_open()
        try:
            yield controller
        except BaseException as exc:
            self._abort(operation, exc)
            raise

    def _abort(self, operation: str, exc: BaseException) -> None:
        # A second signal (or the first, arriving now) must not cut the stop short: it is
        # raised once the motors are stopped and the stop is journaled.
        with self._signals:
            self.handled = exc
            self.journal.record(
                "error", operation=operation, type=type(exc).__name__, message=str(exc)
            )
            controller = self._controller
            if controller is None:
                return
            motors = self.calibration.motors
            if self._stop_mark == self.journal.sends:
                # Nothing was sent since the last Q: every motor is stopped already.
                self.journal.record(
                    "stop", ok=True, counts=controller.positions(motors), already=True
                )
                return
            try:
                self.send_stop()
            except RhinoError as stop_error:
                self.journal.record("stop", ok=False, error=str(stop_error))
                failure = StopFailedError(exc, stop_error)
                self.handled = failure
                raise failure from exc
            self.journal.record("stop", ok=True, counts=controller.positions(motors))

    def send_stop(self) -> None:
        """``Q``: every motor stops; motors it cut short widen their counts' error bound."""
        controller = self.require_open()
        moving = [m for m in self.calibration.motors if not controller.is_idle(m)]
        try:
            controller.reset()
        except RhinoError:
            self._stop_failed = True
            raise
        self._stop_mark = self.journal.sends
        for motor in moving:
            self._cuts[motor] += 1

    def require_open(self) -> MarkIIIController:
        """The controller of the open session."""
        if self._controller is None:
            raise RhinoError("the session is not open: use `with RhinoArm(port) as arm:`")
        return self._controller

    def require_homed(self) -> None:
        """Refuse to move an arm that was not homed."""
        if not self.homed:
            raise NotHomedError(
                "the arm is not homed: the host does not know where the joints are; call "
                "home it first (home() in Python, `home` in a session, `kinframe rhino home`), or "
                "resume a cleanly closed session's journal"
            )

    # -- state ----------------------------------------------------------------------------------
    def estimate(self) -> ArmState:
        """The current estimate: host-kept counts → joint values → tool pose (no traffic)."""
        controller = self.require_open()
        motors = self.calibration.motors
        counts = controller.positions(motors)
        q = self.calibration.counts_to_q(counts)
        return ArmState(
            counts=counts,
            q=q,
            T_world_tool=self.robot.fk(q, "tool").copy(),
            homed=self.homed,
            exact=all(controller.is_exact(m) for m in motors),
            count_bounds=self.count_bounds(),
        )

    def record_state(self) -> ArmState:
        """:meth:`estimate`, journaled."""
        state = self.estimate()
        self.journal.record(
            "state",
            counts=state.counts,
            q=state.q,
            position=state.position,
            homed=state.homed,
            exact=state.exact,
        )
        return state

    # -- homing and count bounds ----------------------------------------------------------------
    def home(self) -> HomingReport:
        """Home every axis; every count is exact again and no cut is left (state journaled)."""
        with self.guard("home") as controller:
            self.homed = False
            report = home_arm(controller, self.calibration, self.settings.homing, self.journal)
            self.homed = True
            self.handled = None  # every position is exact again
            self._cuts = dict.fromkeys(self.calibration.motors, 0)
        self.record_state()
        return report

    def count_bounds(self) -> dict[str, int]:
        """How far [counts] each motor's host-kept count may be from the truth."""
        controller = self.require_open()
        bounds = {}
        for motor in self.calibration.motors:
            cuts = self._cuts[motor]
            if not controller.is_exact(motor):
                cuts = max(cuts, 1)  # cut short by a reset this session did not make itself
            bounds[motor] = cuts * self.settings.motion.max_outstanding
        return bounds

    @property
    def cuts(self) -> int:
        """The most moves a reset cut short on one motor since homing (at least 1)."""
        return max(self._cuts.values(), default=0) or 1


def _plain(settings: LinkSettings | ProtocolSettings | MotionSettings | HomingSettings) -> dict:
    """A settings dataclass as a JSON-friendly dict (for the journal)."""
    out = {}
    for f in fields(settings):
        value = getattr(settings, f.name)
        out[f.name] = dict(value) if isinstance(value, Mapping) else value
    return out
