"""Read a planar serial chain out of a Pinocchio model.

The closed forms of section 3.5 need the link lengths and joint offsets of the chain that moves a
frame. They are read here from ``model.jointPlacements`` and the frame placement, never written
by hand, so an edited URDF keeps working. A chain is *planar* when every joint between the world
and the frame is a rotation about the world z axis or a slide in the x–y plane, and every fixed
placement is a rotation about z plus a translation.

In the plane, each placement is (γ, t): a rotation Rz(γ) [rad] and a translation t = (x, y) [m];
the world pose of the frame is ``M_0 J_1 M_1 J_2 … J_n M_f``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from kinframe.ik.analytic.base import NoClosedFormError
from kinframe.joints import Joint
from kinframe.robot import Robot

__all__ = ["PlanarChain", "PlanarJoint", "PlanarPlacement", "joint_axis", "planar_chain"]

# A rotation whose z column is this close to world z counts as a rotation about z.
_TOL_AXIS = 1e-12


@dataclass(frozen=True)
class PlanarPlacement:
    """A rigid placement in the x–y plane.

    Attributes:
        angle: rotation about z [rad].
        xy: translation in the parent frame [m], shape (2,).
    """

    angle: float
    xy: np.ndarray

    @property
    def length(self) -> float:
        """Length of the translation [m] (a link length)."""
        return float(math.hypot(self.xy[0], self.xy[1]))

    @property
    def direction(self) -> float:
        """Direction of the translation in the parent frame [rad]."""
        return float(math.atan2(self.xy[1], self.xy[0]))


@dataclass(frozen=True)
class PlanarJoint:
    """One joint of a planar chain.

    Attributes:
        name: the joint name.
        kind: ``"R"`` (revolute about z) or ``"P"`` (prismatic in the plane).
        q_index: its index in the configuration vector.
        sign: +1 when a positive joint value turns counter-clockwise about world z, −1 for an
            axis along −z (revolute only).
        axis: slide direction in the joint frame, shape (2,) (prismatic only).
        lower, upper: position limits [rad or m].
    """

    name: str
    kind: str
    q_index: int
    sign: float
    axis: np.ndarray
    lower: float
    upper: float


@dataclass(frozen=True)
class PlanarChain:
    """The serial chain from the world to one frame, in the plane.

    Attributes:
        frame: the end frame.
        joints: the moving joints from the base outward.
        placements: the placement of each joint in its parent joint's frame (the first one in
            the world), one per joint.
        tool: the placement of ``frame`` in the last joint's frame.
        height: the z [m] of the plane the chain moves in.
    """

    frame: str
    joints: tuple[PlanarJoint, ...]
    placements: tuple[PlanarPlacement, ...]
    tool: PlanarPlacement
    height: float

    @property
    def structure(self) -> str:
        """Joint kinds from the base outward, e.g. ``"RR"``, ``"RP"``, ``"RRR"``."""
        return "".join(j.kind for j in self.joints)

    @property
    def q_indices(self) -> np.ndarray:
        """Configuration indices of the chain's joints."""
        return np.array([j.q_index for j in self.joints], dtype=int)


def joint_axis(model: pin.Model, joint: Joint) -> np.ndarray:
    """The unit axis of a 1-DOF ``joint`` in its own frame, shape (3,): the rotation axis of a
    revolute joint, the slide direction of a prismatic one (its motion subspace)."""
    jm = model.joints[joint.index]
    data = jm.createData()
    jm.calc(data, pin.neutral(model))
    S = np.asarray(data.S, dtype=float).reshape(6)
    return S[3:] if joint.kind == "revolute" else S[:3]


def planar_chain(robot: Robot, frame: str | None = None) -> PlanarChain:
    """The planar chain that moves ``frame``, read from the Pinocchio model.

    Raises:
        FrameNotFoundError: ``frame`` is not in the model.
        NoClosedFormError: a joint or placement of the chain leaves the x–y plane (the message
            names it).
    """
    model = robot.model
    chain = robot.chain(frame)
    pin_frame = model.frames[chain.frame_id]
    joints, placements, height = [], [], 0.0
    for joint in chain.joints:
        placement, dz = _planar_placement(
            model.jointPlacements[joint.index], robot.name, chain.frame, joint.name
        )
        placements.append(placement)
        height += dz
        joints.append(_planar_joint(model, joint, robot.name, chain.frame))
    tool, dz = _planar_placement(
        pin_frame.placement, robot.name, chain.frame, f"frame {chain.frame}"
    )
    return PlanarChain(chain.frame, tuple(joints), tuple(placements), tool, height + dz)


def _planar_placement(
    M: pin.SE3, robot: str, frame: str, what: str
) -> tuple[PlanarPlacement, float]:
    R = M.rotation
    if np.max(np.abs(R[:, 2] - (0.0, 0.0, 1.0))) > _TOL_AXIS:
        raise NoClosedFormError(
            robot, frame, f"the placement of {what} tilts the z axis (not a planar chain)"
        )
    t = M.translation
    return PlanarPlacement(math.atan2(R[1, 0], R[0, 0]), np.array(t[:2], dtype=float)), t[2]


def _planar_joint(model: pin.Model, joint: Joint, robot: str, frame: str) -> PlanarJoint:
    lower = float(model.lowerPositionLimit[joint.idx_q])
    upper = float(model.upperPositionLimit[joint.idx_q])
    if joint.kind in ("revolute", "prismatic"):
        axis = joint_axis(model, joint)
        if joint.kind == "revolute" and np.max(np.abs(np.abs(axis) - (0, 0, 1))) < _TOL_AXIS:
            sign = float(np.sign(axis[2]))
            return PlanarJoint(joint.name, "R", joint.idx_q, sign, np.zeros(2), lower, upper)
        if joint.kind == "prismatic" and abs(axis[2]) < _TOL_AXIS:
            slide = axis[:2] / np.linalg.norm(axis[:2])
            return PlanarJoint(joint.name, "P", joint.idx_q, 1.0, slide, lower, upper)
    raise NoClosedFormError(
        robot,
        frame,
        f"joint {joint.name!r} ({joint.kind}) is neither a rotation about z nor a slide in the "
        "x-y plane",
    )
