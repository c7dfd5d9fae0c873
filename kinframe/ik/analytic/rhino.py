"""Closed-form IK of the Rhino XR 5-DOF arm (homework 9; urdf/rhino_xr.urdf).

The arm follows the standard Denavit–Hartenberg table of ``hardware/PROTOCOL.md``
(waist θ1 about the vertical; shoulder θ2, elbow θ3 and wrist pitch θ4 about parallel horizontal
axes; wrist roll θ5 about the approach axis; the tool point d5 along it). Every length is read
from the Pinocchio model (:class:`RhinoDH`), so an edited URDF keeps working.

Geometry, in the arm's vertical plane with coordinates (radial along the waist direction x1,
*down*), measured from the shoulder: a **positive** shoulder, elbow or wrist-pitch angle turns
the arm from x1 toward down (it **lowers** the arm), and with θ234 = θ2 + θ3 + θ4::

    tool = a2 e(θ2) + a3 e(θ2 + θ3) + a4 e(θ234) + d5 e(θ234 + π/2),    e(θ) = (cos θ, sin θ)

so the approach axis (tool z) is e(θ234 + π/2) — straight down at q = 0. Given the tool position
and the gripper pitch, the wrist point ``tool − a4 e(θ234) − d5 e(θ234 + π/2)`` is a 2R goal for
the shoulder and elbow (Figure 3.9), θ4 closes θ234, and θ5 follows from the roll.

**Pitch and roll** (also :func:`gripper_pitch_roll`). Let u be the horizontal unit vector from
the waist axis toward the tool point, and z the waist axis (up), in the frame of the waist
joint's base. Then

* **pitch** [rad] is the angle of the approach axis a *below the horizontal* in the vertical
  plane (u, z): ``a = cos(pitch) u − sin(pitch) z``. pitch = 0 points horizontally outward,
  +π/2 straight down (the posture at q = 0), −π/2 straight up, ±π horizontally back toward
  the waist axis.
* **roll** [rad] is the angle about a from the reference axis ``x_ref = sin(pitch) u +
  cos(pitch) z`` (a turned 90° upward in the vertical plane; at pitch = π/2 it is u) to the tool
  x axis, positive counter-clockwise about a. At q = 0, roll = 0.

Both describe the tool orientation alone, so a target (position, pitch, roll) is one physical
pose reached by up to four branches: **front** (θ1 = atan2(y, x)) and **back** (θ1 + π, the arm
reaching over its own base), each **elbow-up** and **elbow-down** (the elbow above or below the
shoulder–wrist line).

**Angles.** A finite pitch or roll of any size is wrapped into [−π, π] first, through
``atan2(sin, cos)``: the library sine and cosine reduce their argument exactly, while
``θ − 2πk`` in floating point loses every digit for huge θ (at 10³⁰⁸ the float 2π alone is off
by about 10²⁹¹ turns). A non-finite angle is refused by :func:`rhino_target`.

**FK check.** Every branch the closed form builds is checked by Pinocchio FK before it is
returned (as a solution, a rejected branch, a family member or a nearest solution): a branch
that misses the tool point by more than :data:`FK_CHECK_POSITION` or the orientation by more
than :data:`FK_CHECK_ORIENTATION` is dropped and listed in ``details["unverified"]``; when every
branch fails, the reason is :attr:`~kinframe.ik.IKReason.NOT_CONVERGED`.

Waist singularity: on the waist axis (x = y = 0) the waist angle is free. The solver keeps the
waist angle of ``q_ref`` (its direction is u; only the front branches are formed) and sets
``details["waist_singular"]``; :func:`gripper_pitch_roll` likewise measures pitch and roll from
the waist direction there.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
import pinocchio as pin

from kinframe.ik.analytic.base import (
    FAMILY_SIZE,
    TOL_POSITION,
    AnalyticSolver,
    Branch,
    ClosedForm,
    FreeAngle,
    NoClosedFormError,
)
from kinframe.ik.analytic.chain import joint_axis
from kinframe.ik.analytic.gripper import (
    RhinoTarget,
    cross,
    nearest_reachable_rotation,
    pitch_roll_of,
    pitch_roll_rotation,
    rhino_target,
    rotation_angle,
    wrapped,
)
from kinframe.ik.analytic.planar import two_link_ik
from kinframe.ik.base import IKReason, Target
from kinframe.ik.inputs import IKInput
from kinframe.robot import Robot

__all__ = [
    "FK_CHECK_ORIENTATION",
    "FK_CHECK_POSITION",
    "ORIENTATION_RESIDUAL_TOL",
    "RhinoDH",
    "RhinoTarget",
    "RhinoXRSolver",
    "gripper_pitch_roll",
    "nearest_reachable_rotation",
    "pitch_roll_rotation",
    "rhino_target",
]

#: A goal rotation farther than this [rad] from every reachable one is "orientation not reachable".
ORIENTATION_RESIDUAL_TOL = 1e-6
#: A branch whose FK misses the tool point by more than this [m] is never returned.
FK_CHECK_POSITION = 1e-6
#: A branch whose FK misses the (nearest reachable) orientation by more than this [rad] is never
#: returned.
FK_CHECK_ORIENTATION = 1e-6
# Model placements must match the DH structure to this precision [m, unitless].
_TOL_MODEL = 1e-9
_Z = np.array([0.0, 0.0, 1.0])
_RX_MINUS_HALF_PI = pin.utils.rotate("x", -math.pi / 2)
_FREE_PITCH = FreeAngle(
    "pitch",
    sampled="gripper pitches",
    redundancy="a 5-DOF arm leaves the gripper pitch free for a position goal",
    needs=IKInput.PITCH,
)


@dataclass(frozen=True)
class RhinoDH:
    """The Rhino's standard-DH lengths [m], read from the model.

    Attributes:
        d1: shoulder height above the waist base.
        a1: shoulder offset from the waist axis (0 on the XR-3).
        a2: upper arm (shoulder to elbow).
        a3: forearm (elbow to wrist pitch).
        a4: wrist offset (wrist pitch to the roll axis).
        d5: tool point along the approach axis.
        roll_offset: constant rotation [rad] of the tool frame about the approach axis.
    """

    d1: float
    a1: float
    a2: float
    a3: float
    a4: float
    d5: float
    roll_offset: float = 0.0


def _e(theta: float) -> np.ndarray:
    return np.array([math.cos(theta), math.sin(theta)])


def _elbow(label: str, theta3: float, sign: float) -> str:
    """The name of a shoulder-elbow branch of the front (``sign`` +1) or back (−1) side."""
    if "boundary" in label:
        return label
    # In (radial, down) coordinates θ3 > 0 puts the elbow above the line from the shoulder to
    # the wrist on the front branch, below it on the back one.
    return "elbow-up" if (theta3 > 0) == (sign > 0) else "elbow-down"


class _Plane(NamedTuple):
    """The arm's vertical plane through a goal, in the waist-base frame.

    Attributes:
        p: the tool point [m].
        u: the horizontal unit vector from the waist axis toward ``p``, shape (2,); on the
            waist axis, the waist direction.
        on_axis: ``p`` is on the waist axis (its waist angle is free).
    """

    p: np.ndarray
    u: np.ndarray
    on_axis: bool


class RhinoXRSolver(AnalyticSolver):
    """Every closed-form solution of the Rhino XR arm for a tool pose (homework 9).

    Targets (world frame): the tool point ``target.position`` [m] with

    * the gripper pitch and roll [rad] of a :func:`rhino_target` (module docstring). Without
      the roll, the wrist roll keeps its ``q_ref`` value. Without the pitch, a 5-DOF position
      goal has infinitely many solutions: the reason is :attr:`~kinframe.ik.IKReason.SINGULAR`
      (``needs`` :attr:`~kinframe.ik.IKInput.PITCH`) and ``family`` samples
      :data:`FAMILY_SIZE` pitches.
    * or ``target.rotation`` (3×3): the arm only reaches orientations whose approach axis lies
      in the vertical plane through the waist axis and the target. The solver uses the
      **nearest reachable orientation** (:func:`nearest_reachable_rotation`) and reports the
      residual angle in ``details["orientation_residual"]``. Above
      :data:`ORIENTATION_RESIDUAL_TOL` the reason is
      :attr:`~kinframe.ik.IKReason.ORIENTATION_UNREACHABLE`; the solution for the nearest
      orientation closest to ``q_ref`` is ``best`` and all of them are in
      ``details["nearest"]`` (never in ``solutions``, so a caller cannot move to a wrong
      orientation by mistake).

    The gripper joint (and any joint outside the chain) keeps its ``q_ref`` value.

    Args:
        robot: a Rhino XR model (the DH structure of PROTOCOL.md; lengths are read from it).
        frame: the tool frame, rigidly attached after the wrist roll on its axis.

    Raises:
        NoClosedFormError: the chain from the world to ``frame`` does not have that structure.
    """

    def __init__(self, robot: Robot, frame: str = "tool") -> None:
        super().__init__(robot, frame)
        self._indices, self._base, self.dh = _read_geometry(robot, self.frame)
        self._base_inv = self._base.inverse()

    @property
    def q_indices(self) -> np.ndarray:
        return self._indices

    # -- orientation helpers --------------------------------------------------------------------
    def _local(self, T_world: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Position and rotation in the waist-base frame."""
        M = self._base_inv * pin.SE3(T_world[:3, :3].copy(), T_world[:3, 3].copy())
        return M.translation.copy(), M.rotation.copy()

    @staticmethod
    def _plane(p: np.ndarray, waist: float) -> _Plane:
        """The vertical plane through ``p`` (waist-base frame), or through the waist direction
        ``waist`` [rad] when ``p`` is on the waist axis."""
        rho = math.hypot(p[0], p[1])
        if rho > TOL_POSITION:
            return _Plane(p, np.array([p[0] / rho, p[1] / rho]), False)
        return _Plane(p, _e(waist), True)

    def pitch_roll(self, q: np.ndarray) -> tuple[float, float]:
        """Gripper (pitch, roll) [rad] at ``q`` from Pinocchio FK (module docstring)."""
        q = self.robot.check_q(q)
        p, R = self._local(self.robot.fk(q, self.frame))
        return pitch_roll_of(R, self._plane(p, q[self._indices[0]]).u)

    def orientation_error(self, q: np.ndarray, target: Target) -> float:
        """Rotation angle [rad] between the tool at ``q`` and the goal; with a pitch but no
        roll, the angle between the approach axes."""
        if not isinstance(target, RhinoTarget) or target.pitch is None:
            return super().orientation_error(q, target)
        _, R = self._local(self.robot.fk(q, self.frame))
        u = self._plane(self._base_inv.act(target.position), q[self._indices[0]]).u
        goal = pitch_roll_rotation(u, target.pitch, 0.0 if target.roll is None else target.roll)
        if target.roll is None:
            a, b = goal[:, 2], R[:, 2]
            return math.atan2(float(np.linalg.norm(cross(a, b))), float(a @ b))
        return float(np.linalg.norm(pin.log3(goal.T @ R)))

    # -- the closed form ------------------------------------------------------------------------
    def closed_form(self, target: Target, q_ref: np.ndarray) -> ClosedForm:
        p = self._base_inv.act(target.position)
        if target.rotation is not None:
            return self._rotation_goal(p, target.rotation, q_ref)
        plane = self._plane(p, q_ref[self._indices[0]])
        if not isinstance(target, RhinoTarget):
            return self._pitch_family(plane, None, q_ref)
        # Huge angles are wrapped first: the geometry below forms θ234 = pitch − π/2, which in
        # floating point is pitch itself once |pitch| ≫ 1 (10³⁰⁸ missed the tool by 0.29 m).
        pitch, roll = wrapped(target.pitch), wrapped(target.roll)
        if pitch is None:
            return self._pitch_family(plane, roll, q_ref)
        return self._branches(plane, pitch, roll, q_ref)

    def _rotation_goal(self, p: np.ndarray, rotation: np.ndarray, q_ref: np.ndarray) -> ClosedForm:
        """The branches for the reachable rotation nearest to ``rotation`` (world frame)."""
        R = self._base.rotation.T @ rotation
        waist_ref = q_ref[self._indices[0]]
        approach = R[:2, 2]
        if math.hypot(p[0], p[1]) <= TOL_POSITION and np.linalg.norm(approach) > 1e-9:
            # On the waist axis, turn the waist so that its plane holds the approach axis.
            waist_ref = math.atan2(approach[1], approach[0])
        plane = self._plane(p, waist_ref)
        R_near, residual = nearest_reachable_rotation(R, plane.u)
        pitch, roll = pitch_roll_of(R_near, plane.u)
        found = self._branches(plane, pitch, roll, q_ref)
        details = {**found.details, "orientation_residual": residual, "pitch": pitch, "roll": roll}
        if residual > ORIENTATION_RESIDUAL_TOL:
            return ClosedForm(
                reason=IKReason.ORIENTATION_UNREACHABLE,
                detail=f"the nearest reachable orientation is {residual:.6g} rad away (the "
                f"approach axis must lie in the arm's vertical plane)",
                nearest=found.branches,
                details=details,
            )
        return ClosedForm(
            found.branches, found.reason, found.detail, family=found.family, details=details
        )

    def _branches(
        self, plane: _Plane, pitch: float, roll: float | None, q_ref: np.ndarray
    ) -> ClosedForm:
        dh = self.dh
        p, u = plane.p, plane.u
        rho = float(p[:2] @ u)
        front = math.atan2(u[1], u[0])
        sides = [("front", front, 1.0)]
        if not plane.on_axis:
            sides.append(("back", front + math.pi, -1.0))
        branches: list[Branch] = []
        family: list[Branch] = []
        reasons, wrists = [], {}
        for side, waist, sign in sides:
            # The radial axis x1 is ±u: the back branch sees the target at −ρ and the approach
            # axis mirrored, hence θ234 = π/2 − pitch and the roll turned by π.
            theta234 = pitch - math.pi / 2 if sign > 0 else math.pi / 2 - pitch
            if roll is None:
                theta5 = q_ref[self._indices[4]]
            else:
                theta5 = roll - dh.roll_offset - (0.0 if sign > 0 else math.pi)
            # wrist = tool − a4 e(θ234) − d5 e(θ234 + π/2), in (radial, down) from the shoulder
            c, s = math.cos(theta234), math.sin(theta234)
            wrist = (
                sign * rho - dh.a1 - dh.a4 * c + dh.d5 * s,
                dh.d1 - p[2] - dh.a4 * s - dh.d5 * c,
            )
            wrists[side] = np.array(wrist)

            angles = (waist, theta234, theta5)
            sol = two_link_ik(float(wrist[0]), float(wrist[1]), dh.a2, dh.a3)
            if sol.reason is IKReason.SINGULAR:
                # The wrist is on the shoulder axis (a2 = a3, elbow folded): θ2 is free.
                family.extend(
                    Branch(self._config(q_ref, angles, float(t2), math.pi), f"{side}/folded")
                    for t2 in np.linspace(-math.pi, math.pi, FAMILY_SIZE, endpoint=False)
                )
            elif sol.reason is not None:
                reasons.append(f"{side}: {sol.reason}: {sol.detail}")
            branches.extend(
                Branch(
                    self._config(q_ref, angles, theta2, theta3),
                    f"{side}/{_elbow(label, theta3, sign)}",
                )
                for theta2, theta3, label in sol.branches
            )
        details: dict = {"wrist": wrists, "waist_singular": plane.on_axis}
        built = len(branches) + len(family)
        goal = pitch_roll_rotation(u, pitch, 0.0 if roll is None else roll)
        unverified: list[tuple[str, float, float]] = []
        branches = self._fk_checked(branches, p, goal, roll is not None, unverified)
        family = self._fk_checked(family, p, goal, roll is not None, unverified)
        if unverified:
            details["unverified"] = unverified
        if branches or family:
            return ClosedForm(tuple(branches), family=tuple(family), details=details)
        if built:
            _, miss, turn = min(unverified, key=lambda item: (item[1], item[2]))
            return ClosedForm(
                reason=IKReason.NOT_CONVERGED,
                detail=f"none of the closed form's {built} branch(es) passes its FK check (the "
                f"best misses the tool point by {miss:.3g} m and the orientation by "
                f"{turn:.3g} rad)",
                details=details,
            )
        return ClosedForm(
            reason=IKReason.OUT_OF_REACH,
            detail="the wrist point is outside the shoulder-elbow annulus "
            f"[{abs(dh.a2 - dh.a3):.6g}, {dh.a2 + dh.a3:.6g}] m ({'; '.join(reasons)})",
            details=details,
        )

    def _fk_checked(
        self,
        branches: list[Branch],
        p: np.ndarray,
        goal: np.ndarray,
        with_roll: bool,
        unverified: list[tuple[str, float, float]],
    ) -> list[Branch]:
        """The branches whose Pinocchio FK reaches the tool point ``p`` and the rotation
        ``goal`` (both in the waist-base frame; only its approach axis without a roll); the
        others are appended to ``unverified`` as (label, miss [m], turn [rad])."""
        kept = []
        for branch in branches:
            reached, R = self._local(self.robot.fk(branch.q, self.frame))
            miss = math.dist(reached.tolist(), p.tolist())
            if with_roll:
                turn = rotation_angle(goal, R)
            else:
                a, b = goal[:, 2], R[:, 2]
                turn = math.atan2(float(np.linalg.norm(cross(a, b))), float(a @ b))
            if miss <= FK_CHECK_POSITION and turn <= FK_CHECK_ORIENTATION:
                kept.append(branch)
            else:
                unverified.append((branch.label, miss, turn))
        return kept

    def _config(
        self, q_ref: np.ndarray, angles: tuple[float, float, float], theta2: float, theta3: float
    ) -> np.ndarray:
        """q_ref with the five arm joints set; ``angles`` = (waist, θ234, wrist roll)."""
        waist, theta234, theta5 = angles
        q = q_ref.copy()
        q[self._indices] = (waist, theta2, theta3, theta234 - theta2 - theta3, theta5)
        return q

    def _pitch_family(self, plane: _Plane, roll: float | None, q_ref: np.ndarray) -> ClosedForm:
        dh = self.dh
        rho = float(plane.p[:2] @ plane.u)
        reach = math.hypot(dh.a4, dh.d5)
        inner, outer = abs(dh.a2 - dh.a3), dh.a2 + dh.a3
        # Over all pitches the wrist point sweeps a circle of radius |(a4, d5)| about the tool.
        reachable = False
        for sign in (1.0,) if plane.on_axis else (1.0, -1.0):
            dist = math.hypot(sign * rho - dh.a1, dh.d1 - plane.p[2])
            reachable |= dist - reach <= outer + TOL_POSITION and dist + reach >= inner - (
                TOL_POSITION
            )
        if not reachable:
            return ClosedForm(
                reason=IKReason.OUT_OF_REACH,
                detail="no gripper pitch brings the wrist point within the shoulder-elbow "
                f"annulus [{inner:.6g}, {outer:.6g}] m",
            )
        return self._free_angle_family(
            lambda pitch: self._branches(plane, pitch, roll, q_ref), _FREE_PITCH
        )


def gripper_pitch_roll(robot: Robot, q: np.ndarray, frame: str = "tool") -> tuple[float, float]:
    """The gripper (pitch, roll) [rad] of a Rhino XR at ``q``, from Pinocchio FK.

    ``RhinoXRSolver(robot).solve(rhino_target(p, pitch, roll))`` with these values (and ``p``
    the tool position) returns ``q`` among its solutions. See the module docstring for the
    definitions.
    """
    return RhinoXRSolver(robot, frame).pitch_roll(q)


def _read_geometry(robot: Robot, frame: str) -> tuple[np.ndarray, pin.SE3, RhinoDH]:
    """Joint indices, waist base placement and DH lengths of a Rhino-like chain."""
    model = robot.model
    chain = robot.chain(frame)
    pin_frame = model.frames[chain.frame_id]

    def fail(problem: str) -> NoClosedFormError:
        return NoClosedFormError(robot.name, frame, f"not a Rhino XR chain: {problem}")

    about_z = [
        j.kind == "revolute" and np.max(np.abs(joint_axis(model, j) - _Z)) < _TOL_MODEL
        for j in chain.joints
    ]
    if len(about_z) != 5 or not all(about_z):
        found = ", ".join(
            f"{j.name} ({j.kind}{'' if z or j.kind != 'revolute' else ', not about z'})"
            for j, z in zip(chain.joints, about_z, strict=True)
        )
        raise fail(f"expected 5 revolute joints about their z axes, found: {found or 'none'}")
    names = list(chain.names)
    placements = [model.jointPlacements[j.index] for j in chain.joints]

    def dh_row(index: int, alpha_rotation: np.ndarray, allow_d: bool) -> tuple[float, float]:
        # The URDF joint origin holds Tz(d) Tx(a) Rx(α) of the previous DH row.
        M = placements[index]
        t = M.translation
        if np.max(np.abs(M.rotation - alpha_rotation)) > _TOL_MODEL:
            expected = "Rx(-π/2)" if alpha_rotation is _RX_MINUS_HALF_PI else "no rotation"
            raise fail(f"joint {names[index]!r} must be placed with {expected}")
        if abs(t[1]) > _TOL_MODEL or (not allow_d and abs(t[2]) > _TOL_MODEL):
            raise fail(
                f"joint {names[index]!r} is offset sideways (xyz = {np.round(t, 6).tolist()}); "
                f"only the DH lengths a (x) and, for the shoulder, d (z) are supported"
            )
        return float(t[0]), float(t[2])

    a1, d1 = dh_row(1, _RX_MINUS_HALF_PI, allow_d=True)
    a2, _ = dh_row(2, np.eye(3), allow_d=False)
    a3, _ = dh_row(3, np.eye(3), allow_d=False)
    a4, _ = dh_row(4, _RX_MINUS_HALF_PI, allow_d=False)
    tool = pin_frame.placement
    if (
        np.max(np.abs(tool.rotation[:, 2] - _Z)) > _TOL_MODEL
        or np.max(np.abs(tool.translation[:2])) > _TOL_MODEL
    ):
        raise fail(f"frame {frame!r} must sit on the wrist-roll axis (a translation along z)")
    if not (a2 > 0 and a3 > 0):
        raise fail(f"the upper arm and forearm must have positive lengths (a2={a2}, a3={a3})")
    dh = RhinoDH(
        d1,
        a1,
        a2,
        a3,
        a4,
        float(tool.translation[2]),
        math.atan2(tool.rotation[1, 0], tool.rotation[0, 0]),
    )
    indices = np.array([j.idx_q for j in chain.joints], dtype=int)
    return indices, placements[0], dh
