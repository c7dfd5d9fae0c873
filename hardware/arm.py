"""A Rhino XR session: connect, home, track the state, move in joint space or the world frame.

Homework 9 asks for an interface that homes the robot, keeps track of its state "by
transforming the encoder values on the robot to joint angles expressed in radians", and maps
tasks between the world frame and joint space. :class:`RhinoArm` does that on top of
:class:`~kinframe_hardware.controller.MarkIIIController`:

* the state is the host-kept motor counts → joint angles
  (:mod:`kinframe_hardware.calibration`) → the tool pose by kinframe's forward kinematics
  (``load_robot("rhino_xr").fk(q)``, frame ``tool``) (:mod:`kinframe_hardware.state`);
* world-frame moves ask kinframe's IK (``solve_ik`` with a ``rhino_target``: the Rhino's closed
  form, every branch), and take the branch within the soft limits nearest the current posture
  (:mod:`kinframe_hardware.world`);
* the workcell: every move (joint, world, jog, gripper) is checked along the path the motors
  really take against the table, the keep-out box and the arm itself before any byte is sent
  (:mod:`kinframe_hardware.collision_guard`; ``scene=`` another workcell, ``padding=``);
* safety: targets outside the soft limits (the URDF's limits ∩ the calibration's ranges,
  :mod:`kinframe_hardware.limits`) or unreachable are refused before any byte is sent; any
  error, timeout or KeyboardInterrupt while the controller is being driven stops every motor
  (``Q``) before it reaches the caller (:mod:`kinframe_hardware.session`);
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
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike

from kinframe.collision import Contact, Scene
from kinframe.exceptions import ConfigurationError
from kinframe.ik.analytic.rhino import rhino_target
from kinframe.robot import Robot, load_robot

from .calibration import JOINTS, Calibration, default_calibration, load_calibration
from .collision_guard import CollisionGuard
from .controller import MarkIIIController, MotionSettings
from .exceptions import SoftLimitError
from .gripper import GRIP_ACTIONS, Gripper
from .homing import HomingReport, HomingSettings
from .journal import Journal
from .limits import EstimateMarginError, SoftLimits
from .link import LinkSettings
from .protocol import ProtocolSettings, check_motor
from .session import REFUSALS, Session, SessionSettings
from .state import ArmState
from .world import tool_solutions

__all__ = [
    "GRIP_ACTIONS",
    "REFUSALS",
    "ArmState",
    "EstimateMarginError",
    "RhinoArm",
]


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
        scene: the workcell every move is checked against: a
            :class:`~kinframe.collision.Scene` or a scene file (TOML); ``None``: the bundled
            ``urdf/rhino_xr_workcell.toml`` (the table and a keep-out box).
        padding: clearance every move keeps from the obstacles and between links [m]
            (default: the scene's).

    Collaborators: :class:`~kinframe_hardware.limits.SoftLimits` (``limits``),
    :class:`~kinframe_hardware.gripper.Gripper` (``gripper``), the world-frame IK
    (:func:`~kinframe_hardware.world.tool_solutions`), the
    :class:`~kinframe_hardware.collision_guard.CollisionGuard` (``guard``) and the open
    :class:`~kinframe_hardware.session.Session` (link, controller, journal, safety stops).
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
        scene: Scene | str | os.PathLike | None = None,
        padding: float | None = None,
    ) -> None:
        self.port = str(port)
        if calibration is None:
            calibration = default_calibration()
        elif not isinstance(calibration, Calibration):
            calibration = load_calibration(calibration)
        self.calibration = calibration
        self.robot = robot or load_robot("rhino_xr")
        self.limits = SoftLimits.of(self.robot, calibration)
        self.gripper = Gripper(self.limits, gripper_open, gripper_squeeze)
        self.settings = SessionSettings(
            link or LinkSettings(),
            protocol or ProtocolSettings(),
            motion or MotionSettings(),
            homing or HomingSettings(),
            Path(journal) if journal is not None else None,
            resume,
            catch_signals,
        )
        self._session = Session(self.port, calibration, self.robot, self.settings)
        self.guard = CollisionGuard(self.robot, calibration, self.settings.motion, scene, padding)

    @property
    def lower(self) -> np.ndarray:
        """Soft lower limits [rad ×5, m] (the URDF's limits ∩ the calibration's ranges)."""
        return self.limits.lower

    @property
    def upper(self) -> np.ndarray:
        """Soft upper limits [rad ×5, m]."""
        return self.limits.upper

    @property
    def journal(self) -> Journal:
        """The session journal (a journal that keeps nothing until the session opens)."""
        return self._session.journal

    @property
    def journal_path(self) -> Path | None:
        """Where the journal is kept, or None."""
        return self.settings.journal

    # -- lifetime -------------------------------------------------------------------------------
    def open(self) -> RhinoArm:
        """Open the link, reset the controller (``Q``, flush) and start the journal.

        From here until :meth:`close`, the stop signals are caught (``catch_signals``).
        """
        self._session.open()
        self.journal.record("event", what="workcell", **self.guard.record())
        if self.homed:  # resumed: the journal's counts say where the arm is
            self.guard.check_posture(self._session.estimate().q, self.journal)
        return self

    def close(self) -> None:
        """End the session: stop every motor (``Q``, unless nothing was sent since the last
        one), record the last state, close the link and the journal, and give the stop
        signals back their handlers. A stop signal received meanwhile is raised here."""
        self._session.close(None)

    def __enter__(self) -> RhinoArm:
        return self.open()

    def __exit__(self, exc_type, exc, tb) -> None:
        self._session.end(exc)

    # -- state ----------------------------------------------------------------------------------
    @property
    def homed(self) -> bool:
        """True once :meth:`home` succeeded (or a session was resumed)."""
        return self._session.homed

    @property
    def controller(self) -> MarkIIIController:
        """The motor-level driver (for low-level use; moves through it skip the soft limits)."""
        return self._session.require_open()

    def state(self) -> ArmState:
        """The current estimate: counts → joint angles → tool pose (journaled).

        Reads the error registers of motors not known to be idle; idle motors cost no traffic.
        """
        controller = self._session.require_open()
        with self._session.guard("state"):
            for motor in self.calibration.motors:
                if not controller.is_idle(motor):
                    controller.read_outstanding(motor)
        return self._session.record_state()

    def count_bounds(self) -> dict[str, int]:
        """How far [counts] each motor's host-kept count may be from the truth, ``{motor: n}``.

        A ``Q`` that cuts a move short stops the motor somewhere within the steps last read
        outstanding, at most ``motion.max_outstanding``; each such cut since the motor was
        homed adds that bound. 0 for a motor whose count is exact.
        """
        return self._session.count_bounds()

    def switches(self) -> dict[str, bool]:
        """Home switch states ``{motor: closed}`` for A–H."""
        with self._session.guard("switches") as controller:
            closed = controller.switches()
        self.journal.record("event", what="switches", closed=closed)
        return closed

    def home(self) -> HomingReport:
        """Home every axis (PROTOCOL.md's robust procedure); the arm ends at q = the offsets.

        Raises:
            HomingError: a switch never closed, a motor stalls both ways, or the gripper never
                stalls; all motors are stopped first.
        """
        report = self._session.home()
        self.guard.check_posture(self._session.estimate().q, self.journal)
        return report

    def collisions(self) -> list[Contact]:
        """The pairs of the present posture (the estimate) closer than the padding, closest
        first; empty when it is free. Sends nothing."""
        return self.guard.contacts(self._session.estimate().q)

    # -- joint space ----------------------------------------------------------------------------
    def check_target(self, q_target: ArrayLike) -> np.ndarray:
        """Validate a joint target (5 arm values, or 6 with the gripper) against the soft limits.

        Returns the 6-vector (the current gripper opening filled in). Sends nothing.

        Raises:
            ConfigurationError: wrong size or non-finite values.
            SoftLimitError: some joint outside the soft limits.
            EstimateMarginError: some joint that moves too near a limit for estimated counts.
            CollisionError: the target collides (and the present posture does not).
        """
        return self._check(q_target, "move")

    def _check(self, q_target: ArrayLike, operation: str) -> np.ndarray:
        """:meth:`check_target`, a refusal journaled as ``operation``'s."""
        values = np.asarray(q_target, dtype=float).reshape(-1)
        if values.shape == (len(JOINTS) - 1,):
            values = np.append(values, self._session.estimate().q[-1])
        q = self.robot.check_q(values)
        try:
            self.limits.check(q)
        except SoftLimitError as exc:
            self.journal.record(
                "event", what="refused", reason="soft limits", q=q, violations=exc.violations
            )
            raise
        now = self._session.estimate()
        try:
            self.limits.check_margin(q, now, self._session.cuts)
        except EstimateMarginError as exc:
            self.journal.record(
                "event",
                what="refused",
                reason="estimate margin",
                q=q,
                violations=exc.violations,
                count_bounds=now.count_bounds,
            )
            raise
        refusal = self.guard.target_refusal(q, now.q)
        if refusal is not None:
            self.guard.refuse(refusal, operation, self.journal, q)
        return q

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
            CollisionError: the target or the motors' path collides (nothing sent).
            StallError, MotionTimeoutError, RhinoLinkError: during the move (motors stopped).
        """
        return self._move(self.check_target(q_target), timeout, "move")

    def _move(self, q: np.ndarray, timeout: float | None, operation: str) -> ArmState:
        """Move to the checked target ``q`` once its whole path is collision free."""
        self._session.require_homed()
        targets = self.limits.counts(q)
        refusal = self.guard.path_refusal(self._session.estimate().counts, targets)
        if refusal is not None:
            self.guard.refuse(refusal, operation, self.journal, q)
        self.journal.record("event", what="move", q=q, targets=targets)
        with self._session.guard("move") as controller:
            controller.run(targets, timeout)
        return self._session.record_state()

    def jog(self, joint: str, delta: float, timeout: float | None = None) -> ArmState:
        """Move one joint (name or motor letter) by ``delta`` [rad, or m for the gripper]."""
        index = self.calibration.motors.index(self.calibration.joint(joint).motor)
        q = self._session.estimate().q
        q[index] += float(delta)
        return self._move(self._check(q, "jog"), timeout, "jog")

    # -- world frame ----------------------------------------------------------------------------
    def solve(self, position: ArrayLike, pitch: float, roll: float = 0.0) -> np.ndarray:
        """Joint values (6, gripper kept) that put the tool point at ``position`` (x, y, z) [m,
        world frame] with gripper ``pitch`` and ``roll`` [rad] (see
        :mod:`kinframe.ik.analytic.rhino`): of every closed-form branch within the soft limits,
        the one nearest the current posture whose target is collision free and, once the arm
        is homed, whose whole move is. Sends nothing.

        Raises:
            ConfigurationError: ``position`` is not 3 coordinates.
            UnreachableTargetError: no IK solution, or none within the soft limits.
            CollisionError: every such branch collides (the nearest one's pair is named).
        """
        point = np.asarray(position, dtype=float).reshape(-1)
        if point.shape != (3,):
            raise ConfigurationError(
                f"a tool position has 3 coordinates x, y, z [m], got {point.size}"
            )
        goal = rhino_target(point, pitch=pitch, roll=roll)
        now = self._session.estimate()
        branches = tool_solutions(self.robot, self.limits, goal, now, self.journal)
        q, refusal = self.guard.first_free(branches, now, self.limits.counts)
        if refusal is not None:
            operation = f"goto (all {len(branches)} IK branches)"
            self.guard.refuse(refusal, operation, self.journal, point)
        return q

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
        self._session.require_homed()
        q = self.solve(position, pitch, roll)
        self.journal.record(
            "event",
            what="goto",
            target=np.asarray(position, dtype=float),
            pitch=pitch,
            roll=roll,
            q=q,
        )
        return self._move(q, timeout, "goto")

    # -- gripper and stopping -------------------------------------------------------------------
    def grip(self, action: str, timeout: float | None = None) -> ArmState:
        """``"open"``: open to ``gripper_open`` [m]. ``"close"``: close until the jaws stall
        (on an object or on each other), then stop the motor there."""
        self.gripper.check_action(action)
        now = self._session.estimate()
        if action == "open":
            return self._move(self._check(self.gripper.opened(now.q), "grip"), timeout, "grip")
        self._session.require_homed()
        # The jaw's path up to closed; beyond, the jaws meet and the motor stalls.
        closed = self.gripper.closed(now.q)
        refusal = self.guard.path_refusal(now.counts, self.limits.counts(closed))
        if refusal is not None:
            self.guard.refuse(refusal, "grip close", self.journal, closed)
        motor, target = self.gripper.close_target(now.q)
        with self._session.guard("grip") as controller:
            result = controller.run({motor: target}, timeout, on_stall="stop")
            stalled = motor in result.stalled
        self.journal.record("event", what="grip", action=action, stalled=stalled)
        return self._session.record_state()

    def stop(self, motor: str) -> ArmState:
        """Stop one motor (letter or joint name): read ``M?`` and send the opposite move."""
        letter = self.calibration.joint(motor).motor if len(motor) > 1 else check_motor(motor)
        with self._session.guard("stop") as controller:
            controller.stop(letter)
        return self._session.record_state()

    def stop_all(self) -> ArmState:
        """``Q``: reset the controller, stopping every motor at once."""
        with self._session.guard("stop_all"):
            self._session.send_stop()
        self.journal.record("event", what="stop_all")
        return self._session.record_state()
