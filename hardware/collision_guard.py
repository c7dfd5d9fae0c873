"""The collision guard of a Rhino XR session: every commanded move is checked against the
workcell along the path the motors really take, before any byte is sent.

**The workcell** is a :class:`kinframe.collision.CollisionChecker`: the Rhino's collision
geometry (``urdf/rhino_xr.urdf``, pairs filtered by ``urdf/rhino_xr.srdf``) among the obstacles
of a scene, by default the bundled one (:func:`kinframe.collision.default_scene`:
``urdf/rhino_xr_workcell.toml``, the table top z = 0 that only ``base_link`` may touch and an
editable keep-out box), with the scene's padding unless one is given. There is no "no scene"
switch: a workcell without the table is a scene file someone wrote (one with no
``[[obstacles]]`` is valid), so the journal names it; self-collisions are always checked.

**The path the arm takes.** The Mark III starts every motor of a move together and each motor
stops when its steps run out (PROTOCOL.md: a move runs its steps on its own; the host keeps
at most ``max_outstanding`` of them queued and tops up as the register drains, so a motor
runs without a pause from its first chunk to its last). The driver sends no speed: motor ``m``
steps at its own rate ``r_m`` [steps/s], so its count is
``c_m(t) = a_m + sign(Δ_m) · min(r_m t, |Δ_m|)``. The counts therefore move along a piecewise
linear path whose breakpoints are the instants ``t_m = |Δ_m| / r_m`` at which the motors
finish, not along the straight segment from start to target (they coincide only when every
motor takes the same time). Joint values are an affine function of the counts (the
calibration: ``q = q0 + C⁻¹ K⁻¹ c``), so the joint path is piecewise linear with the same
breakpoints. :func:`motor_path` builds those waypoints, and
:meth:`~kinframe.collision.CollisionChecker.check_waypoints` samples them at its guaranteed
step (no body point moves more than the resolution between two samples; with the default
resolution = padding, a free verdict means no contact anywhere along the modeled path), not
at a fixed number of samples.

**The rates.** PROTOCOL.md documents no motor speeds and the driver sets none; the emulator
steps every motor at one rate. The guard takes each motor's rate from
:attr:`MotionSettings.motor_rates <kinframe_hardware.motion.MotionSettings.motor_rates>` (a
motor not listed steps at ``nominal_rate``), so by default every motor steps at the same rate;
only the ratios shape the path. Measure them on your arm and set them.

**What the model leaves out** (stated, not bounded): the first chunks of a move leave one
command after another (about 6 ms each at 9600 baud, 7E2), so the last of five motors starts
some 25 ms after the first (about 8 counts at 300 steps/s); a host that stalls for longer than
a motor needs to drain its queue (79 steps when a top-up is due: 0.26 s at 300 steps/s) lets
that motor pause while the others go on; and after a ``Q`` cut a move short the counts are estimates
(``count_bounds``): the path is checked from the estimate. The padding (5 mm in the default
workcell) is the margin for the first two; for the third, home the arm before moving near an
obstacle. Homing is not checked (the host does not know where the arm is until it ends; its
search stays within the search windows of where the arm was parked: park it clear), nor are
stops (they only cut a move short) or moves sent through ``RhinoArm.controller``.

**A refused move** raises :class:`~kinframe.exceptions.CollisionError` whose one line names the
pair (link – obstacle, or link – link), how deep, where along the move (percent of its
duration) and the joint values there; it is journaled (a ``collision`` record) and nothing is
sent: the motors were never started, so it is a refusal, not a fault.

**A posture already in collision** (a scene edited to cover where the arm is parked, a resumed
session, an estimate after a cut) is reported when it is found (a ``collision`` record with
``where: "posture"``; the state reports of the shell and the CLI say so) and only moves that
back out are allowed: at every sample of the path (the samples of ``check_waypoints``), no
pair that was clear at the start comes within the padding, and no pair in contact at the start
gets closer than it was. Refusing every move would leave someone pushing a powered arm by hand;
allowing any move could drive the contact deeper.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, NoReturn

import numpy as np

from kinframe.collision import CollisionChecker, Contact, Scene, as_scene, default_scene
from kinframe.collision.path import waypoint_samples
from kinframe.exceptions import CollisionError

from .calibration import JOINTS, Calibration
from .limits import UNITS

if TYPE_CHECKING:
    import os

    from kinframe.robot import Robot

    from .journal import Journal
    from .motion import MotionSettings
    from .state import ArmState

__all__ = ["CollisionGuard", "MotorPath", "Refusal", "motor_path", "posture_note"]

#: How much closer [m] a pair in contact at the start may get along a move that backs out
#: (numerical noise of the distance, far below any real motion).
DEEPER_TOLERANCE = 1e-6


@dataclass(frozen=True, eq=False)
class MotorPath:
    """The path of one move as the motors take it (module docstring).

    Attributes:
        times: the breakpoints [s at the modeled rates], from 0 to the move's duration.
        counts: the motor counts at each breakpoint, ``(k, motors)`` in calibration order.
        q: the joint values at each breakpoint, ``(k, 6)`` [rad ×5, m].
    """

    times: np.ndarray
    counts: np.ndarray
    q: np.ndarray

    @property
    def duration(self) -> float:
        """How long the move takes at the modeled rates [s]."""
        return float(self.times[-1])

    def fraction(self, where: float) -> float:
        """The fraction of the move's duration at ``where`` (``k + s`` on segment ``k``, as
        :meth:`~kinframe.collision.CollisionChecker.check_waypoints` reports it)."""
        segments = len(self.times) - 1
        if segments < 1 or self.duration <= 0.0:
            return 0.0
        k = min(int(where), segments - 1)
        t = self.times[k] + (where - k) * (self.times[k + 1] - self.times[k])
        return float(t / self.duration)


def motor_path(
    calibration: Calibration,
    start: Mapping[str, float],
    targets: Mapping[str, float],
    rates: Mapping[str, float],
) -> MotorPath:
    """The piecewise-linear path of a move from counts ``start`` to ``targets`` (``{motor: n}``;
    a motor missing from ``targets`` stays) when motor ``m`` steps at ``rates[m]`` [steps/s]:
    one breakpoint at the start and one where each motor finishes."""
    motors = calibration.motors
    a = np.array([float(start[m]) for m in motors])
    b = np.array([float(targets.get(m, start[m])) for m in motors])
    r = np.array([float(rates[m]) for m in motors])
    delta = b - a
    times = np.unique(np.concatenate(([0.0], np.abs(delta) / r)))
    counts = a + np.sign(delta) * np.minimum(np.outer(times, r), np.abs(delta))
    q = np.array([calibration.counts_to_q(c) for c in counts])
    return MotorPath(times, counts, q)


@dataclass(frozen=True, eq=False)
class Refusal:
    """Why a move is refused.

    Attributes:
        where: ``"target"`` (the target collides), ``"path"`` (somewhere along the move) or
            ``"posture"`` (the arm is there now).
        contact: the colliding pair (the closest one there), or ``None`` if coal named none.
        q: the configuration where it collides [rad ×5, m].
        fraction: where along the move, as a fraction of its duration (``None``: a posture).
        escaping: the arm starts in collision and the move does not back out.
    """

    where: str
    contact: Contact | None
    q: np.ndarray
    fraction: float | None = None
    escaping: bool = False

    def message(self, operation: str, workcell: str) -> str:
        """One line: the operation, the pair, how deep, where, the joint values, the fix."""
        pair = _pair(self.contact)
        values = _values(self.q)
        if self.where == "target":
            what = f"the target puts {pair} ({values})"
        elif self.escaping:
            what = (
                f"the arm starts in collision and this move brings {pair} at "
                f"{100 * (self.fraction or 0.0):.0f} % of the move ({values}); only moves that "
                f"back out are allowed"
            )
        else:
            what = (
                f"the motors' path brings {pair} at {100 * (self.fraction or 0.0):.0f} % of the "
                f"move ({values})"
            )
        return (
            f"{operation} refused by the collision check, nothing sent: {what}; choose another "
            f"target, or change the workcell ({workcell})"
        )


def _pair(contact: Contact | None) -> str:
    if contact is None:
        return "the arm into collision"
    depth = (
        f"{-contact.distance * 1000:.1f} mm deep"
        if contact.distance <= 0.0
        else f"{contact.distance * 1000:.1f} mm apart, inside the padding"
    )
    kind = "obstacle" if contact.kind == "scene" else "link"
    return f"{contact.a} – {contact.b} ({kind}, {depth})"


def _values(q: np.ndarray) -> str:
    angles = " ".join(f"{n}={v:.4f}" for n, v in zip(JOINTS[:-1], q[:-1], strict=True))
    return f"{angles} {UNITS[0]}, {JOINTS[-1]}={q[-1]:.4f} {UNITS[-1]}"


def _closest(contacts: Iterable[Contact]) -> dict[tuple[str, str], float]:
    """The smallest distance per pair of names (a link may carry several shapes)."""
    closest: dict[tuple[str, str], float] = {}
    for c in contacts:
        closest[(c.a, c.b)] = min(c.distance, closest.get((c.a, c.b), np.inf))
    return closest


class CollisionGuard:
    """Checks the moves of a Rhino XR session against a workcell (module docstring).

    Args:
        robot: the Rhino XR model with its collision geometry.
        calibration: the encoder map (counts ↔ joint values).
        motion: the motion settings (each motor's rate).
        scene: a :class:`~kinframe.collision.Scene` or a scene file; ``None``: the robot's
            bundled workcell.
        padding: the clearance every pair keeps [m] (default: the scene's).

    Raises:
        SceneError: the scene file cannot be read, or does not fit the robot.
    """

    def __init__(
        self,
        robot: Robot,
        calibration: Calibration,
        motion: MotionSettings,
        scene: Scene | str | os.PathLike | None = None,
        padding: float | None = None,
    ) -> None:
        if scene is None:
            workcell = default_scene(robot)
        else:
            workcell = as_scene(scene if isinstance(scene, (Scene, str)) else Path(scene))
        self.checker = CollisionChecker(robot, workcell, padding=padding)
        self.calibration = calibration
        self.rates = {m: motion.motor_rates.get(m, motion.nominal_rate) for m in calibration.motors}

    @property
    def scene(self) -> Scene:
        """The workcell's obstacles."""
        return self.checker.scene

    @property
    def workcell(self) -> str:
        """The workcell for messages: its file (or name) and padding."""
        scene = self.scene
        where = str(scene.path) if scene.path is not None else f"scene {scene.name!r}"
        return f"{where}, padding {self.checker.padding * 1000:g} mm"

    def record(self) -> dict:
        """The workcell as the journal keeps it."""
        scene = self.scene
        return {
            "scene": scene.name,
            "path": scene.path,
            "obstacles": scene.names(),
            "padding": self.checker.padding,
            "rates": self.rates,
        }

    # -- checks ---------------------------------------------------------------------------------
    def contacts(self, q: np.ndarray) -> list[Contact]:
        """The pairs closer than the padding at ``q``, closest first (empty: free)."""
        return self.checker.collisions(q)

    def target_refusal(self, q: np.ndarray, now: np.ndarray) -> Refusal | None:
        """A refusal if the target ``q`` collides (when the present posture ``now`` is free; a
        move out of a collision is judged along its path, :meth:`path_refusal`)."""
        if self.checker.in_collision(now):
            return None
        contacts = self.contacts(q)
        return Refusal("target", contacts[0], np.asarray(q, float), 1.0) if contacts else None

    def path_refusal(
        self, start: Mapping[str, float], targets: Mapping[str, float]
    ) -> Refusal | None:
        """A refusal if the motors' path from counts ``start`` to ``targets`` collides (from a
        posture in collision: if it does not back out), else ``None``."""
        path = motor_path(self.calibration, start, targets, self.rates)
        initial = self.contacts(path.q[0])
        if initial:
            return self._escape(path, initial)
        check = self.checker.check_waypoints(path.q)
        if check.free or check.q is None:
            return None
        return Refusal("path", check.contact, check.q, path.fraction(check.s or 0.0))

    def first_free(
        self,
        branches: Sequence[np.ndarray],
        now: ArmState,
        counts: Callable[[np.ndarray], Mapping[str, int]],
    ) -> tuple[np.ndarray, Refusal | None]:
        """The first of ``branches`` (IK solutions, nearest first) whose target is free and,
        once the arm is homed (``now.homed``), whose whole move from ``now`` is (``counts``:
        joint values → motor counts); else the first branch and its refusal."""
        first: Refusal | None = None
        for q in branches:
            refusal = self.target_refusal(q, now.q)
            if refusal is None and now.homed:
                refusal = self.path_refusal(now.counts, counts(q))
            if refusal is None:
                return q, None
            first = first or refusal
        return branches[0], first

    def _escape(self, path: MotorPath, initial: Sequence[Contact]) -> Refusal | None:
        """From a posture in collision: the first sample where a new pair comes within the
        padding or a starting contact gets closer, else ``None``."""
        allowed = _closest(initial)
        for where, q in waypoint_samples(self.checker, path.q):
            for contact in self.contacts(q):  # closest first
                start = allowed.get((contact.a, contact.b), np.inf)
                if contact.distance < start - DEEPER_TOLERANCE:
                    return Refusal("path", contact, q, path.fraction(where), escaping=True)
        return None

    # -- reporting ------------------------------------------------------------------------------
    def refuse(
        self, refusal: Refusal, operation: str, journal: Journal, target: np.ndarray
    ) -> NoReturn:
        """Journal ``refusal`` (a ``collision`` record) and raise its
        :class:`~kinframe.exceptions.CollisionError`."""
        message = refusal.message(operation, self.workcell)
        journal.record(
            "collision",
            where=refusal.where,
            operation=operation,
            **_contact_fields(refusal.contact),
            percent=None if refusal.fraction is None else 100 * refusal.fraction,
            q=refusal.q,
            target=target,
            escaping=refusal.escaping,
            message=message,
        )
        raise CollisionError(message, refusal.contact)

    def check_posture(self, q: np.ndarray, journal: Journal) -> list[Contact]:
        """The contacts of the present posture ``q``; journaled (``where: "posture"``) if any."""
        contacts = self.contacts(q)
        if contacts:
            journal.record(
                "collision",
                where="posture",
                **_contact_fields(contacts[0]),
                pairs=[f"{c.a} – {c.b}" for c in contacts],
                q=q,
            )
        return contacts


def _contact_fields(contact: Contact | None) -> dict:
    if contact is None:
        return {"a": None, "b": None, "pair": None, "distance": None}
    return {"a": contact.a, "b": contact.b, "pair": contact.kind, "distance": contact.distance}


def posture_note(contacts: Sequence[Contact]) -> str:
    """One line for a posture in collision (the shell and the CLI print it)."""
    pairs = "; ".join(_pair(c) for c in contacts)
    return (
        f"the arm is in collision per the workcell model: {pairs}; only moves that back out "
        f"are allowed (check the arm and the scene file)"
    )
