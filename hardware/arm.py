"""A Rhino XR session: connect, home, track the state, move in joint space or the world frame.

Homework 9 asks for an interface that homes the robot, keeps track of its state "by
transforming the encoder values on the robot to joint angles expressed in radians", and maps
tasks between the world frame and joint space. :class:`RhinoArm` does that on top of
:class:`~kinframe_hardware.controller.MarkIIIController`:

* the state is the host-kept motor counts → joint angles
  (:mod:`kinframe_hardware.calibration`) → the tool pose by kinframe's forward kinematics
  (``load_robot("rhino_xr").fk(q)``, frame ``tool``);
* world-frame moves ask kinframe's IK (``solve_ik`` with a ``rhino_target``: the Rhino's closed
  form, every branch), and take the branch within the soft limits nearest the current posture;
* safety: targets outside the soft limits (the URDF's limits ∩ the calibration's ranges) or
  unreachable are refused before any byte is sent; any error, timeout or KeyboardInterrupt
  while the controller is being driven stops every motor (``Q``) before it reaches the caller;
* every catchable end of a session sends ``Q`` first: an exception, a normal close, and the
  stop signals SIGINT, SIGTERM, SIGHUP and SIGQUIT (:mod:`kinframe_hardware.signals`), which the
  session turns into exceptions (``KeyboardInterrupt``, ``SignalReceived``) while it is open. A
  signal that arrives while the motors are being stopped or a journal record is being written
  waits until that is done, so the stop is never cut short and the journal never loses a line;
* after a ``Q`` cut a move short the counts are estimates, off by up to ``max_outstanding``
  counts per cut (:meth:`RhinoArm.count_bounds`): until the arm is homed again, joints that move
  keep that margin from every soft limit (:class:`EstimateMarginError`);
* nothing is lost: every command, reply and state estimate goes to the session journal
  (:mod:`kinframe_hardware.journal`).

Example::

    with RhinoArm("/dev/ttyUSB0", journal="rhino.jsonl") as arm:
        arm.home()
        arm.move_joints([0.3, -0.5, 0.8, 0.4, 0.0])      # waist..wrist_roll [rad]
        arm.move_to([0.35, 0.1, 0.15], pitch=1.2, roll=0.0)  # tool point [m], world frame
        arm.grip("close")
        print(arm.state().position)
"""

from __future__ import annotations

import os
from collections.abc import Iterator, Mapping, Sequence
from contextlib import contextmanager
from dataclasses import dataclass, field, fields
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike

from kinframe.exceptions import ConfigurationError, UnreachableTargetError
from kinframe.ik import IKReason, solve_ik
from kinframe.ik.analytic.rhino import rhino_target
from kinframe.robot import Robot, load_robot

from .calibration import (
    JOINTS,
    Calibration,
    default_calibration,
    load_calibration,
)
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
from .protocol import ProtocolSettings, check_motor
from .signals import StopSignals, signal_exception

__all__ = [
    "GRIP_ACTIONS",
    "REFUSALS",
    "ArmState",
    "EstimateMarginError",
    "RhinoArm",
]

GRIP_ACTIONS = ("open", "close")

#: Errors raised before anything is sent: the target was refused and every motor is idle.
REFUSALS: tuple[type[Exception], ...] = (
    SoftLimitError,
    UnreachableTargetError,
    NotHomedError,
    ConfigurationError,
    CalibrationError,
)


class EstimateMarginError(SoftLimitError):
    """A target within the margin that estimated counts keep from a soft limit; nothing sent.

    Attributes:
        violations: one line per joint too near a limit.
        margins: ``{joint: margin}`` [rad, m] of the joints that move.
    """

    def __init__(self, violations: Sequence[str], margins: Mapping[str, float], cuts: int):
        self.violations = list(violations)
        self.margins = dict(margins)
        RhinoError.__init__(
            self,
            "target too near a soft limit for counts that are estimates, nothing sent: "
            + "; ".join(self.violations)
            + f" (a reset cut a move short {cuts} time(s) since homing, so each motor may be "
            f"off by up to that many times its outstanding steps, and moves keep that margin "
            f"from every limit; home the arm to move over the full range)",
        )


@dataclass(frozen=True, eq=False)
class ArmState:
    """The host's estimate of the arm.

    Attributes:
        counts: host-kept motor positions [counts], ``{motor: n}`` (zero at home).
        q: joint values in URDF order (waist, shoulder, elbow, wrist_pitch, wrist_roll [rad],
            gripper [m]).
        T_world_tool: pose of the ``tool`` frame (DH frame 5) in the world frame, 4×4 [m].
        homed: the counts are relative to the home landmarks (else to the power-up position).
        exact: False when a reset cut a move short and some counts are estimates.
        count_bounds: how far [counts] each motor's count may be from the truth, ``{motor:
            n}`` (all 0 when exact).
    """

    counts: dict[str, int]
    q: np.ndarray
    T_world_tool: np.ndarray
    homed: bool
    exact: bool
    count_bounds: dict[str, int] = field(default_factory=dict)

    @property
    def position(self) -> np.ndarray:
        """Tool point in the world frame [m]."""
        return self.T_world_tool[:3, 3].copy()

    @property
    def joints(self) -> dict[str, float]:
        """``{joint name: value}`` [rad, m]."""
        return dict(zip(JOINTS, (float(v) for v in self.q), strict=True))

    def to_dict(self) -> dict:
        """A JSON-friendly form (journal, ``--json`` output)."""
        return {
            "counts": dict(self.counts),
            "q": self.q.tolist(),
            "joints": self.joints,
            "position": self.position.tolist(),
            "T_world_tool": self.T_world_tool.tolist(),
            "homed": self.homed,
            "exact": self.exact,
            "count_bounds": dict(self.count_bounds),
        }


class RhinoArm:
    """One session with a Rhino XR on a Mark III controller (a context manager).

    Args:
        port: pyserial URL of the controller (``/dev/ttyUSB0``, a pty path, ``socket://...``).
        calibration: a :class:`~kinframe_hardware.calibration.Calibration`, a path to a calibration
            file, or ``None`` for PROTOCOL.md's XR-3 defaults.
        journal: path of the session journal (JSON lines, appended to), or ``None``.
        link: serial settings, timeouts, retries.
        protocol: the uncertain parts of the Mark III protocol.
        motion: chunking, polling, stall detection and default timeouts.
        homing: homing procedure parameters.
        robot: the kinematic model (default ``load_robot("rhino_xr")``).
        gripper_open: opening of ``grip("open")`` [m].
        gripper_squeeze: counts beyond the closed position that ``grip("close")`` commands, so
            the jaws close to a stall.
        resume: continue from the last state of a cleanly closed session in ``journal`` (the
            arm must not have moved since); otherwise the arm must be homed before moving.
        catch_signals: while the session is open, catch the stop signals that have
            their default disposition (in the main thread) so that each stops the motors and
            closes the journal before the program ends; handlers a program set itself are
            left alone.
    """

    def __init__(  # noqa: PLR0913  keyword-only settings of one session, each optional
        self,
        port: str,
        *,
        calibration: Calibration | str | os.PathLike | None = None,
        journal: str | os.PathLike | None = None,
        link: LinkSettings | None = None,
        protocol: ProtocolSettings | None = None,
        motion: MotionSettings | None = None,
        homing: HomingSettings | None = None,
        robot: Robot | None = None,
        gripper_open: float = 0.026,
        gripper_squeeze: int = 20,
        resume: bool = False,
        catch_signals: bool = True,
    ) -> None:
        self.port = str(port)
        if calibration is None:
            calibration = default_calibration()
        elif not isinstance(calibration, Calibration):
            calibration = load_calibration(calibration)
        self.calibration = calibration
        self.robot = robot or load_robot("rhino_xr")
        if tuple(self.robot.joint_names) != JOINTS:
            raise RhinoError(
                f"the robot model must have joints {', '.join(JOINTS)}, "
                f"got {', '.join(self.robot.joint_names)}"
            )
        # Soft limits: the URDF's limits and the calibration's ranges, whichever is tighter.
        self.lower = np.maximum(self.robot.lower, calibration.lower)
        self.upper = np.minimum(self.robot.upper, calibration.upper)
        units = ("rad",) * (len(JOINTS) - 1) + ("m",)
        for name, offset, lo, hi, unit in zip(
            JOINTS, calibration.offsets, self.lower, self.upper, units, strict=True
        ):
            # Homing leaves every joint at its offset: it must be a posture within the limits.
            if not lo <= offset <= hi:
                raise CalibrationError(
                    f"{name}: the offset {offset:.6g} {unit} is outside the soft limits "
                    f"[{lo:.6g}, {hi:.6g}] {unit} (the robot model's limits ∩ the calibration "
                    f"range)",
                    calibration.source,
                )
        if not self.lower[-1] <= gripper_open <= self.upper[-1]:
            raise RhinoError(
                f"gripper_open {gripper_open} m is outside the gripper's range "
                f"[{self.lower[-1]:g}, {self.upper[-1]:g}] m"
            )
        self.gripper_open = float(gripper_open)
        if isinstance(gripper_squeeze, bool) or not 0 <= int(gripper_squeeze) <= 80:
            raise RhinoError(
                f"gripper_squeeze must be 0..80 counts (the gripper's whole travel is about "
                f"70–80 counts), got {gripper_squeeze!r}"
            )
        self.gripper_squeeze = int(gripper_squeeze)
        self.link_settings = link or LinkSettings()
        self.protocol = protocol or ProtocolSettings()
        self.motion = motion or MotionSettings()
        self.homing_settings = homing or HomingSettings()
        self.journal_path = Path(journal) if journal is not None else None
        if resume and self.journal_path is None:
            raise RhinoError("resume needs the journal of the previous session (journal=PATH)")
        self.resume = resume
        self.journal = Journal(None)
        self._link: RhinoLink | None = None
        self._controller: MarkIIIController | None = None
        self._homed = False
        self._handled: BaseException | None = None
        self.catch_signals = bool(catch_signals)
        self._signals = StopSignals()
        # The journal's count of commands sent, right after the last Q (None: no Q yet):
        # nothing sent since means every motor is already stopped.
        self._stop_mark: int | None = None
        self._stop_failed = False
        # Resets that cut each motor's move short since it was homed (its count's error bound
        # is that many times max_outstanding).
        self._cuts: dict[str, int] = dict.fromkeys(calibration.motors, 0)

    # -- lifetime -------------------------------------------------------------------------------
    def open(self) -> RhinoArm:
        """Open the link, reset the controller (``Q``, flush) and start the journal.

        From here until :meth:`close`, the stop signals are caught (``catch_signals``).
        """
        resumed = (
            resume_counts(self.journal_path, self.port)
            if self.resume and self.journal_path is not None
            else None
        )
        self.journal = Journal(self.journal_path)
        self._signals = StopSignals()
        self.journal.guard = self._signals  # a signal never cuts a record in two
        if self.catch_signals:
            self._signals.install()
        self.journal.record(
            "open",
            port=self.port,
            link=_plain(self.link_settings),
            protocol=_plain(self.protocol),
            motion=_plain(self.motion),
            homing=_plain(self.homing_settings),
            calibration=self.calibration.to_dict(),
            calibration_source=self.calibration.source,
            resume=resumed is not None,
        )
        self._link = RhinoLink(self.port, self.link_settings, self.journal)
        try:
            self._link.open()
        except BaseException as exc:
            self.journal.record(
                "error", operation="open", type=type(exc).__name__, message=str(exc)
            )
            self._close(exc)
            raise
        self._controller = MarkIIIController(self._link, self.protocol, self.motion, self.journal)
        try:
            with self._guard("connect"):
                self._send_stop()
                if resumed is not None:
                    self._controller.set_positions(resumed)
                    self._homed = True
        except BaseException as exc:
            self._close(exc)  # __exit__ does not run when __enter__ fails
            raise
        self._record_state()
        return self

    def close(self) -> None:
        """End the session: stop every motor (``Q``, unless nothing was sent since the last
        one), record the last state, close the link and the journal, and give the stop
        signals back their handlers. A stop signal received meanwhile is raised here."""
        self._close(None)

    def _close(self, ending: BaseException | None) -> None:
        signals = self._signals
        signals.depth += 1  # nothing cuts the close short; a signal waits for its end
        try:
            if self._controller is not None:
                controller = self._controller
                stopped = True
                if self._stop_mark != self.journal.sends and not self._stop_failed:
                    # A normal end too: whatever may still be queued must not run on alone.
                    try:
                        self._send_stop()
                        self.journal.record("event", what="stop_all", at="close")
                    except RhinoError as exc:
                        stopped = False
                        self.journal.record("stop", ok=False, error=str(exc))
                # A refused target (the exception ending a `with` block) sent nothing: clean.
                clean = (
                    stopped
                    and self._handled is None
                    and all(
                        controller.is_idle(m) and controller.is_exact(m)
                        for m in self.calibration.motors
                    )
                )
                extra = {"signals": list(signals.received)} if signals.received else {}
                self.journal.record(
                    "close",
                    clean=clean,
                    homed=self._homed,
                    counts=controller.positions(self.calibration.motors),
                    **extra,
                )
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

    def __enter__(self) -> RhinoArm:
        return self.open()

    def __exit__(self, exc_type, exc, tb) -> None:
        try:
            if (
                exc is not None
                and exc is not self._handled
                and not isinstance(exc, REFUSALS)
                and self._controller is not None
            ):
                # An error in the caller's code inside the session (or a stop signal between
                # two commands): stop everything too. (A refused target sent nothing and left
                # every motor idle: nothing to stop.)
                self._abort("session", exc)
        except BaseException as failure:
            self._close(failure)
            raise
        self._close(exc)

    # -- safety ---------------------------------------------------------------------------------
    @contextmanager
    def _guard(self, operation: str) -> Iterator[MarkIIIController]:
        """Drive the controller; on ANY exception stop all motors before re-raising."""
        controller = self._require_open()
        try:
            yield controller
        except BaseException as exc:
            self._abort(operation, exc)
            raise

    def _abort(self, operation: str, exc: BaseException) -> None:
        # A second signal (or the first, arriving now) must not cut the stop short: it is
        # raised once the motors are stopped and the stop is journaled.
        with self._signals:
            self._handled = exc
            self.journal.record(
                "error", operation=operation, type=type(exc).__name__, message=str(exc)
            )
            controller = self._controller
            if controller is None:
                return
            if self._stop_mark == self.journal.sends:
                # Nothing was sent since the last Q: every motor is stopped already.
                self.journal.record(
                    "stop",
                    ok=True,
                    counts=controller.positions(self.calibration.motors),
                    already=True,
                )
                return
            try:
                self._send_stop()
            except RhinoError as stop_error:
                self.journal.record("stop", ok=False, error=str(stop_error))
                failure = StopFailedError(exc, stop_error)
                self._handled = failure
                raise failure from exc
            self.journal.record(
                "stop", ok=True, counts=controller.positions(self.calibration.motors)
            )

    def _send_stop(self) -> None:
        """``Q``: every motor stops; motors it cut short widen their counts' error bound."""
        controller = self._require_open()
        moving = [m for m in self.calibration.motors if not controller.is_idle(m)]
        try:
            controller.reset()
        except RhinoError:
            self._stop_failed = True
            raise
        self._stop_mark = self.journal.sends
        for motor in moving:
            self._cuts[motor] += 1

    def _require_open(self) -> MarkIIIController:
        if self._controller is None:
            raise RhinoError("the session is not open: use `with RhinoArm(port) as arm:`")
        return self._controller

    def _require_homed(self) -> None:
        if not self._homed:
            raise NotHomedError(
                "the arm is not homed: the host does not know where the joints are; call "
                "home it first (home() in Python, `home` in a session, `kinframe rhino home`), or "
                "resume a cleanly closed session's journal"
            )

    # -- state ----------------------------------------------------------------------------------
    @property
    def homed(self) -> bool:
        """True once :meth:`home` succeeded (or a session was resumed)."""
        return self._homed

    @property
    def controller(self) -> MarkIIIController:
        """The motor-level driver (for low-level use; moves through it skip the soft limits)."""
        return self._require_open()

    def state(self) -> ArmState:
        """The current estimate: counts → joint angles → tool pose (journaled).

        Reads the error registers of motors not known to be idle; idle motors cost no traffic.
        """
        controller = self._require_open()
        with self._guard("state"):
            for motor in self.calibration.motors:
                if not controller.is_idle(motor):
                    controller.read_outstanding(motor)
        return self._record_state()

    def count_bounds(self) -> dict[str, int]:
        """How far [counts] each motor's host-kept count may be from the truth, ``{motor: n}``.

        A ``Q`` that cuts a move short stops the motor somewhere within the steps last read
        outstanding, at most ``motion.max_outstanding``; each such cut since the motor was
        homed adds that bound. 0 for a motor whose count is exact.
        """
        controller = self._require_open()
        bounds = {}
        for motor in self.calibration.motors:
            cuts = self._cuts[motor]
            if not controller.is_exact(motor):
                cuts = max(cuts, 1)  # cut short by a reset this session did not make itself
            bounds[motor] = cuts * self.motion.max_outstanding
        return bounds

    def _estimate(self) -> ArmState:
        controller = self._require_open()
        counts = controller.positions(self.calibration.motors)
        q = self.calibration.counts_to_q(counts)
        return ArmState(
            counts=counts,
            q=q,
            T_world_tool=self.robot.fk(q, "tool").copy(),
            homed=self._homed,
            exact=all(controller.is_exact(m) for m in self.calibration.motors),
            count_bounds=self.count_bounds(),
        )

    def _record_state(self) -> ArmState:
        state = self._estimate()
        self.journal.record(
            "state",
            counts=state.counts,
            q=state.q,
            position=state.position,
            homed=state.homed,
            exact=state.exact,
        )
        return state

    def switches(self) -> dict[str, bool]:
        """Home switch states ``{motor: closed}`` for A–H."""
        with self._guard("switches") as controller:
            closed = controller.switches()
        self.journal.record("event", what="switches", closed=closed)
        return closed

    # -- homing ---------------------------------------------------------------------------------
    def home(self) -> HomingReport:
        """Home every axis (PROTOCOL.md's robust procedure); the arm ends at q = the offsets.

        Raises:
            HomingError: a switch never closed, a motor stalls both ways, or the gripper never
                stalls; all motors are stopped first.
        """
        with self._guard("home") as controller:
            self._homed = False
            report = home_arm(controller, self.calibration, self.homing_settings, self.journal)
            self._homed = True
            self._handled = None  # every position is exact again
            self._cuts = dict.fromkeys(self.calibration.motors, 0)
        self._record_state()
        return report

    # -- joint space ----------------------------------------------------------------------------
    def check_target(self, q_target: ArrayLike) -> np.ndarray:
        """Validate a joint target (5 arm values, or 6 with the gripper) against the soft limits.

        Returns the 6-vector (the current gripper opening filled in). Sends nothing.

        Raises:
            ConfigurationError: wrong size or non-finite values.
            SoftLimitError: some joint outside the soft limits.
        """
        values = np.asarray(q_target, dtype=float).reshape(-1)
        if values.shape == (len(JOINTS) - 1,):
            values = np.append(values, self._estimate().q[-1])
        q = self.robot.check_q(values)
        violations = self._violations(q, self.lower, self.upper)
        if violations:
            self.journal.record(
                "event", what="refused", reason="soft limits", q=q, violations=violations
            )
            raise SoftLimitError(violations)
        lower, upper, margins = self._estimate_limits(q)
        violations = self._violations(q, lower, upper)
        if violations:
            self.journal.record(
                "event",
                what="refused",
                reason="estimate margin",
                q=q,
                violations=violations,
                count_bounds=self.count_bounds(),
            )
            cuts = max(self._cuts.values(), default=0) or 1
            raise EstimateMarginError(violations, margins, cuts)
        return q

    @staticmethod
    def _violations(q: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> list[str]:
        units = ["rad"] * (len(JOINTS) - 1) + ["m"]
        return [
            f"{name}={v:.6g} not in [{lo:.6g}, {hi:.6g}] {unit}"
            for name, v, lo, hi, unit in zip(JOINTS, q, lower, upper, units, strict=True)
            if not lo - 1e-12 <= v <= hi + 1e-12
        ]

    def _estimate_limits(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray, dict[str, float]]:
        """The soft limits a move to ``q`` must keep while the counts are estimates.

        Each joint that moves keeps, from both of its limits, the joint error the motors' count
        bounds allow (:meth:`count_bounds` through the calibration); a joint that keeps its
        value is where it already is and is not narrowed. Returns (lower, upper, {joint:
        margin} of the joints narrowed).
        """
        bounds = self.count_bounds()
        if not any(bounds.values()):
            return self.lower, self.upper, {}
        margin = self.calibration.q_margin(bounds)
        moving = np.abs(q - self._estimate().q) > 1e-12
        margin = np.where(moving, margin, 0.0)
        narrowed = {n: float(m) for n, m in zip(JOINTS, margin, strict=True) if m > 0}
        return self.lower + margin, self.upper - margin, narrowed

    def _targets(self, q: np.ndarray) -> dict[str, int]:
        """Motor counts for ``q``, checked to map back onto it (a calibration fault sends
        nothing)."""
        targets = self.calibration.counts_by_motor(q)
        back = self.calibration.counts_to_q(targets)
        # Rounding to whole counts moves a joint by half a count of each motor it involves.
        allowed = 0.5 * self.calibration.q_margin(dict.fromkeys(targets, 1)) + 1e-9
        if np.any(np.abs(back - q) > allowed):
            raise CalibrationError(
                f"the counts {targets} do not map back onto the target (a calibration fault); "
                f"nothing sent",
                self.calibration.source,
            )
        return targets

    def move_joints(self, q_target: ArrayLike, timeout: float | None = None) -> ArmState:
        """Move to joint values (waist..wrist_roll [rad], optional gripper [m]) and wait.

        The target is checked against the soft limits before anything is sent; the move is
        chunked so that at most ``motion.max_outstanding`` steps are outstanding per motor.

        Args:
            q_target: 5 or 6 joint values.
            timeout: seconds for the whole move (default: from the travel, see
                :class:`~kinframe_hardware.controller.MotionSettings`).

        Raises:
            SoftLimitError: outside the soft limits (nothing sent).
            NotHomedError: the arm was not homed (nothing sent).
            StallError, MotionTimeoutError, RhinoLinkError: during the move (motors stopped).
        """
        q = self.check_target(q_target)
        self._require_homed()
        targets = self._targets(q)
        self.journal.record("event", what="move", q=q, targets=targets)
        with self._guard("move") as controller:
            controller.run(targets, timeout)
        return self._record_state()

    def jog(self, joint: str, delta: float, timeout: float | None = None) -> ArmState:
        """Move one joint (name or motor letter) by ``delta`` [rad, or m for the gripper]."""
        index = self.calibration.motors.index(self.calibration.joint(joint).motor)
        q = self._estimate().q
        q[index] += float(delta)
        return self.move_joints(q, timeout)

    # -- world frame ----------------------------------------------------------------------------
    def solve(self, position: ArrayLike, pitch: float, roll: float = 0.0) -> np.ndarray:
        """Joint values (6, gripper kept) that put the tool point at ``position`` (x, y, z) [m,
        world frame] with gripper ``pitch`` and ``roll`` [rad] (see
        :mod:`kinframe.ik.analytic.rhino`): of every closed-form branch within the soft limits,
        the one nearest the current posture. Sends nothing.

        Raises:
            ConfigurationError: ``position`` is not 3 coordinates.
            UnreachableTargetError: no IK solution, or none within the soft limits.
        """
        point = np.asarray(position, dtype=float).reshape(-1)
        if point.shape != (3,):
            raise ConfigurationError(
                f"a tool position has 3 coordinates x, y, z [m], got {point.size}"
            )
        goal = rhino_target(point, pitch=pitch, roll=roll)
        where = (
            f"tool at ({', '.join(f'{v:g}' for v in goal.position)}) m, pitch {pitch:g}, "
            f"roll {roll:g} rad"
        )
        q_now = self._estimate().q
        # The resolution layer picks the Rhino's closed form from the model and returns every
        # branch within the URDF's limits, nearest to q_now first.
        result = solve_ik(self.robot, goal, "tool", method="analytic", q0=q_now)
        if not result.solutions:
            self.journal.record(
                "event", what="refused", reason=result.message, target=goal.position
            )
            raise UnreachableTargetError(
                f"{where} is not reachable ({result.message or 'no solution'}); nothing sent",
                reason=(result.reason or IKReason.OUT_OF_REACH).value,
            )
        best = self._nearest_admissible(result.solutions, q_now, where, goal.position)
        reached = self.robot.fk(best, "tool")[:3, 3]
        miss = float(np.linalg.norm(reached - goal.position))
        if miss > 1e-6:
            raise RhinoError(
                f"the IK solution misses {where} by {miss:.3g} m (a solver fault); nothing sent"
            )
        return best

    def _nearest_admissible(
        self, solutions: Sequence[np.ndarray], q_now: np.ndarray, where: str, point: np.ndarray
    ) -> np.ndarray:
        """The IK solution within the soft limits (and the estimate margin) nearest ``q_now``,
        the gripper kept at its opening."""
        candidates = []
        narrowed = False
        for solution in solutions:
            q = np.asarray(solution, dtype=float).reshape(-1).copy()
            q[-1] = q_now[-1]  # the gripper keeps its opening
            if self._violations(q, self.lower, self.upper):
                continue
            lower, upper, _ = self._estimate_limits(q)
            if self._violations(q, lower, upper):
                narrowed = True
                continue
            candidates.append(q)
        if not candidates:
            self.journal.record("event", what="refused", reason="soft limits", target=point)
            why = (
                " (narrowed by the margin estimated counts keep until the arm is homed again)"
                if narrowed
                else ""
            )
            raise UnreachableTargetError(
                f"{where}: every IK solution is outside the soft limits{why}; nothing sent",
                reason=IKReason.OUTSIDE_LIMITS.value,
            )
        # The branch nearest the current posture moves the arm least.
        return min(candidates, key=lambda q: float(np.linalg.norm(q[:-1] - q_now[:-1])))

    def move_to(
        self,
        position: ArrayLike,
        pitch: float,
        roll: float = 0.0,
        timeout: float | None = None,
    ) -> ArmState:
        """Move the tool point to ``position`` (x, y, z) [m, world frame] with ``pitch``,
        ``roll`` [rad].

        Unreachable targets and solutions outside the soft limits are refused before any byte
        is sent. See :meth:`solve` and :meth:`move_joints`.
        """
        self._require_homed()
        q = self.solve(position, pitch, roll)
        self.journal.record(
            "event",
            what="goto",
            target=np.asarray(position, dtype=float),
            pitch=pitch,
            roll=roll,
            q=q,
        )
        return self.move_joints(q, timeout)

    # -- gripper --------------------------------------------------------------------------------
    def grip(self, action: str, timeout: float | None = None) -> ArmState:
        """``"open"``: open to ``gripper_open`` [m]. ``"close"``: close until the jaws stall
        (on an object or on each other), then stop the motor there."""
        if action not in GRIP_ACTIONS:
            raise RhinoError(f"grip action {action!r} is not 'open' or 'close'")
        if action == "open":
            q = self._estimate().q
            q[-1] = self.gripper_open
            return self.move_joints(q, timeout)
        self._require_homed()
        gripper = self.calibration.joint("gripper")
        q_closed = self._estimate().q
        q_closed[-1] = self.lower[-1]
        closed = self.calibration.q_to_counts(q_closed)[-1]
        target = int(closed) - gripper.sign * self.gripper_squeeze
        with self._guard("grip") as controller:
            result = controller.run({gripper.motor: target}, timeout, on_stall="stop")
            stalled = gripper.motor in result.stalled
        self.journal.record("event", what="grip", action=action, stalled=stalled)
        return self._record_state()

    # -- stopping -------------------------------------------------------------------------------
    def stop(self, motor: str) -> ArmState:
        """Stop one motor (letter or joint name): read ``M?`` and send the opposite move."""
        letter = self.calibration.joint(motor).motor if len(motor) > 1 else check_motor(motor)
        with self._guard("stop") as controller:
            controller.stop(letter)
        return self._record_state()

    def stop_all(self) -> ArmState:
        """``Q``: reset the controller, stopping every motor at once."""
        with self._guard("stop_all"):
            self._send_stop()
        self.journal.record("event", what="stop_all")
        return self._record_state()


def _plain(settings: LinkSettings | ProtocolSettings | MotionSettings | HomingSettings) -> dict:
    """A settings dataclass as a JSON-friendly dict (for the journal)."""
    out = {}
    for f in fields(settings):
        value = getattr(settings, f.name)
        out[f.name] = dict(value) if isinstance(value, Mapping) else value
    return out
