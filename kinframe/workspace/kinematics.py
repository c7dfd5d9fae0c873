"""Closed-form forward kinematics and planar Jacobians of a planar chain, on whole arrays.

For the chapter's planar arms, :func:`planar_kinematics` derives the forward kinematics and
Jacobian of a frame's chain from the Pinocchio model's joint placements (cumulative angles and
link vectors, Eqs. of Figure 3.6 and section 3.7) and evaluates them on arrays of
configurations at once; other robots go through Pinocchio one configuration at a time.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from kinframe.ik.analytic.base import NoClosedFormError
from kinframe.ik.analytic.chain import PlanarChain, planar_chain
from kinframe.robot import Robot
from kinframe.workspace.base import WorkspaceError

__all__ = ["PlanarKinematics", "has_planar_closed_form", "planar_kinematics", "try_planar"]


@dataclass(frozen=True)
class PlanarKinematics:
    """Vectorised forward kinematics and planar Jacobian of one frame of a planar serial chain.

    Built by :func:`planar_kinematics` from the Pinocchio model: each joint contributes its fixed
    placement (rotation γ_i about z, translation t_i) and its motion (a rotation s_i·q_i about z
    or a slide along a_i), so the world position is the sum of the link vectors rotated by the
    cumulative angles (for the 2R arm, x = l1 c1 + l2 c12, y = l1 s1 + l2 s12; section 3.3).

    Attributes:
        robot: robot name (for messages).
        frame: the end frame.
        nq: size of the robot's configuration vector.
        q_indices: configuration indices of the chain joints, base outward.
        kinds: ``"R"`` or ``"P"`` per chain joint.
        signs: +1 (axis +z) or −1 (axis −z) per chain joint (revolute).
        axes: slide direction in the joint frame per chain joint, shape (k, 2) (prismatic).
        angles: fixed rotation γ_i [rad] of each joint placement, shape (k,).
        offsets: fixed translation t_i [m] of each joint placement, shape (k, 2).
        tool_angle: rotation [rad] of the frame in the last joint's frame.
        tool_offset: translation [m] of the frame in the last joint's frame, shape (2,).
        lower, upper: limits of the chain joints [rad or m], shape (k,).
        height: z [m] of the plane of motion.
    """

    robot: str
    frame: str
    nq: int
    q_indices: np.ndarray
    kinds: tuple[str, ...]
    signs: np.ndarray
    axes: np.ndarray
    angles: np.ndarray
    offsets: np.ndarray
    tool_angle: float
    tool_offset: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    height: float

    @property
    def n_joints(self) -> int:
        """Number of joints in the chain."""
        return len(self.kinds)

    @property
    def base(self) -> np.ndarray:
        """World x–y position [m] of the first joint (the centre of the workspace)."""
        return self.offsets[0].copy()

    def chain_values(self, Q: np.ndarray) -> np.ndarray:
        """The chain joints' columns (N, k) of configurations ``Q`` of shape (N, nq) or (N, k)."""
        Q = np.asarray(Q, dtype=float)
        if Q.ndim == 1:
            Q = Q[None, :]
        if Q.ndim != 2 or Q.shape[1] not in (self.nq, self.n_joints):
            raise WorkspaceError(
                f"{self.robot}: configurations must have shape (N, {self.nq}) (full q) or "
                f"(N, {self.n_joints}) (chain joints), got {Q.shape}"
            )
        return Q[:, self.q_indices] if Q.shape[1] == self.nq else Q

    def _walk(self, theta: np.ndarray, jacobian: bool):
        n = theta.shape[0]
        gamma = np.zeros(n)
        p = np.zeros((n, 2))
        pivots: list[tuple[int, np.ndarray | None, np.ndarray | None]] = []
        for i, kind in enumerate(self.kinds):
            c, s = np.cos(gamma), np.sin(gamma)
            tx, ty = self.offsets[i]
            p[:, 0] += c * tx - s * ty
            p[:, 1] += s * tx + c * ty
            gamma = gamma + self.angles[i]
            if kind == "R":
                if jacobian:
                    pivots.append((i, p.copy(), None))
                gamma = gamma + self.signs[i] * theta[:, i]
            else:
                c, s = np.cos(gamma), np.sin(gamma)
                ax, ay = self.axes[i]
                direction = np.stack([c * ax - s * ay, s * ax + c * ay], axis=1)
                p += direction * theta[:, i : i + 1]
                if jacobian:
                    pivots.append((i, None, direction))
        c, s = np.cos(gamma), np.sin(gamma)
        tx, ty = self.tool_offset
        p[:, 0] += c * tx - s * ty
        p[:, 1] += s * tx + c * ty
        return p, gamma + self.tool_angle, pivots

    def poses(self, Q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Positions (N, 2) [m] and orientations φ (N,) [rad, unwrapped] of the frame."""
        p, phi, _ = self._walk(self.chain_values(Q), jacobian=False)
        return p, phi

    def positions(self, Q: np.ndarray) -> np.ndarray:
        """World x–y positions (N, 2) [m] of the frame at configurations ``Q``."""
        return self.poses(Q)[0]

    def chain_jacobians(self, Q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Positions (N, 2) and the 2×k planar Jacobians (N, 2, k) w.r.t. the chain joints.

        Column i of a revolute joint is s_i ẑ × (p − p_i) (Eq. 3.21 for the 2R arm), of a
        prismatic joint its world slide direction.
        """
        theta = self.chain_values(Q)
        p, _, pivots = self._walk(theta, jacobian=True)
        J = np.empty((theta.shape[0], 2, self.n_joints))
        for i, pivot, direction in pivots:
            if pivot is not None:
                r = p - pivot
                J[:, 0, i] = -self.signs[i] * r[:, 1]
                J[:, 1, i] = self.signs[i] * r[:, 0]
            else:
                J[:, :, i] = direction
        return p, J

    def jacobians(self, Q: np.ndarray) -> np.ndarray:
        """Planar Jacobians (N, 2, nq): the rows [ẋ, ẏ] of :meth:`Robot.task_jacobian`."""
        _, Jc = self.chain_jacobians(Q)
        J = np.zeros((Jc.shape[0], 2, self.nq))
        J[:, :, self.q_indices] = Jc
        return J

    def manipulability(self, Q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Positions (N, 2) [m] and manipulability √det(J Jᵀ) (N,) of the planar task.

        For a 2×k Jacobian with rows a and b, det(J Jᵀ) = |a|²|b|² − (a·b)² (section 3.6.3).
        """
        p, J = self.chain_jacobians(Q)
        a, b = J[:, 0], J[:, 1]
        det = np.einsum("ij,ij->i", a, a) * np.einsum("ij,ij->i", b, b)
        det -= np.einsum("ij,ij->i", a, b) ** 2
        return p, np.sqrt(np.maximum(det, 0.0))


def planar_kinematics(robot: Robot, frame: str | None = None) -> PlanarKinematics:
    """The closed-form, vectorised kinematics of ``frame``'s planar chain, read from the model.

    Raises:
        FrameNotFoundError: unknown frame.
        NoClosedFormError: the chain leaves the x–y plane (use the Pinocchio sampling path).
    """
    chain: PlanarChain = planar_chain(robot, frame)
    joints = chain.joints
    return PlanarKinematics(
        robot=robot.name,
        frame=chain.frame,
        nq=robot.nq,
        q_indices=chain.q_indices,
        kinds=tuple(j.kind for j in joints),
        signs=np.array([j.sign for j in joints]),
        axes=np.array([j.axis for j in joints]).reshape(-1, 2),
        angles=np.array([p.angle for p in chain.placements]),
        offsets=np.array([p.xy for p in chain.placements]).reshape(-1, 2),
        tool_angle=chain.tool.angle,
        tool_offset=np.asarray(chain.tool.xy, dtype=float),
        lower=np.array([j.lower for j in joints]),
        upper=np.array([j.upper for j in joints]),
        height=chain.height,
    )


def has_planar_closed_form(robot: Robot, frame: str | None = None) -> bool:
    """True when ``frame`` of a planar robot is sampled with the vectorised closed form."""
    return try_planar(robot, frame) is not None


def try_planar(robot: Robot, frame: str | None) -> PlanarKinematics | None:
    """The closed form of ``frame``'s chain, or ``None`` when it must go through Pinocchio."""
    if not robot.planar:
        return None
    try:
        return planar_kinematics(robot, frame)
    except NoClosedFormError:
        return None
