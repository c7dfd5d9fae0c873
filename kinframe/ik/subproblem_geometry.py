"""The product-of-exponentials geometry of a 6R chain, read from the Pinocchio model: what a
subproblem-decomposition backend (:mod:`kinframe.ik.subproblem`) needs, and the checks that
the backend took it right.

Geometry (all vectors in the world frame at q = 0):
    h_i   the axis of joint i (unit vector),
    p_0   world origin → a point on axis 1 (the fixed transform base → first joint),
    p_i   point on axis i → point on axis i+1 (i = 1..5),
    p_6   point on axis 6 → the target frame's origin (last joint → tool frame),
    R_6T  the target frame's orientation at q = 0,
so that T(q) = [R(h_1,q_1)…R(h_6,q_6) R_6T, p_0 + R(h_1,q_1) p_1 + … + R(h_1,q_1)…R(h_6,q_6) p_6].
The fixed base and tool transforms are folded into p_0, p_6 and R_6T once, so the backend takes
the world-frame target pose as it is.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from kinframe.ik.analytic.base import NoClosedFormError
from kinframe.robot import Robot

__all__ = ["ChainGeometry", "backend_disagreement", "chain_geometry", "check_configurations"]


@dataclass(frozen=True)
class ChainGeometry:
    """The product-of-exponentials geometry of a 6R chain at q = 0, in the world frame.

    Attributes:
        joints: Pinocchio joint ids of the chain, base to tip.
        idx_q: configuration indices of those joints.
        idx_v: velocity indices (Jacobian columns) of those joints.
        H: joint axes (6×3, unit vectors).
        P: offsets (7×3) [m]: world origin → axis 1, axis i → axis i+1, axis 6 → frame.
        R_6T: orientation of the target frame at q = 0 (3×3).
    """

    joints: tuple[int, ...]
    idx_q: np.ndarray
    idx_v: np.ndarray
    H: np.ndarray
    P: np.ndarray
    R_6T: np.ndarray


def chain_geometry(robot: Robot, frame: str | None = None) -> ChainGeometry:
    """Read the joint axes and offsets of the chain that moves ``frame``, at q = 0.

    The axes are the angular parts of the joints' world Jacobian columns and the points on
    them are the joint origins (``oMi`` at the neutral configuration); the world → first joint
    and last joint → ``frame`` transforms are folded into ``P[0]``, ``P[6]`` and ``R_6T``.

    Raises:
        FrameNotFoundError: ``frame`` is not a frame of the model.
        NoClosedFormError: the chain is not six 1-DOF revolute joints.
    """
    chain = robot.chain(frame)
    if len(chain) != 6:
        raise NoClosedFormError(
            robot.name,
            chain.frame,
            f"subproblem decomposition needs a chain of 6 revolute joints, this chain has "
            f"{len(chain)}",
        )
    for joint in chain.joints:
        if joint.kind != "revolute":
            raise NoClosedFormError(
                robot.name,
                chain.frame,
                f"joint {joint.name!r} is {joint.kind}, subproblem decomposition needs 1-DOF "
                f"revolute joints",
            )
    model = robot.model
    data = model.createData()
    pin.computeJointJacobians(model, data, pin.neutral(model))
    M = pin.updateFramePlacement(model, data, chain.frame_id)
    J = data.J  # world-frame spatial columns [v; ω]; ω is the joint axis in the world
    # six revolute joints, none a mimic: the chain's q and v indices are theirs, base outward
    idx_q, idx_v = chain.q_indices, chain.v_indices
    H = np.array([J[3:, v] / np.linalg.norm(J[3:, v]) for v in idx_v])
    points = np.array([data.oMi[j].translation for j in chain.joint_ids])
    P = np.vstack([points[0], np.diff(points, axis=0), M.translation - points[-1]])
    return ChainGeometry(chain.joint_ids, idx_q, idx_v, H, P, M.rotation.copy())


def check_configurations(neutral: np.ndarray, idx_q: np.ndarray) -> list[np.ndarray]:
    """Eight fixed random configurations: ``neutral`` with the chain angles drawn in [−π, π]
    from a fixed seed (a solver's construction stays deterministic)."""
    rng = np.random.default_rng(0)
    out = []
    for _ in range(8):
        q = neutral.copy()
        q[idx_q] = rng.uniform(-math.pi, math.pi, len(idx_q))
        out.append(q)
    return out


def backend_disagreement(backend, robot: Robot, frame: str, configurations: list) -> float:
    """The largest difference of an entry of the frame's pose by the backend's forward
    kinematics (eaik's ``fwdkin`` of the chain angles) and by Pinocchio's, over
    ``configurations``: a wrongly read geometry shows here."""
    idx_q = robot.chain(frame).q_indices
    worst = 0.0
    for q in configurations:
        T_pin = robot.fk(q, frame)
        T_backend = np.asarray(backend.fwdkin(q[idx_q]))
        worst = max(worst, float(np.max(np.abs(T_pin - T_backend))))
    return worst
