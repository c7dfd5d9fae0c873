"""The goal of a numeric solve and the frame's kinematics that measure it.

* error: for a pose goal, the SE(3) logarithm e = log6(T_frame⁻¹ T_target) (6 numbers in the
  frame's axes: translation, then rotation vector), whose Jacobian is −Jlog6(T_target⁻¹
  T_frame) J_local; the iterations step with J_local, the limit of that Jacobian at the goal
  (Jlog6 → I), which keeps the quadratic convergence of Newton's method. For a
  position-only goal, e = p_target − p with the 3 linear rows of the world-aligned Jacobian.
* success is always checked by a fresh forward kinematics (:meth:`FrameKinematics.errors`).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import fields
from typing import NamedTuple

import numpy as np
import pinocchio as pin

from kinframe.ik.base import Target
from kinframe.ik.numeric.options import NumericIKError, NumericOptions

__all__ = ["Evaluate", "FrameKinematics", "Goal", "goal_of"]

#: ``evaluate(q) -> (e, J, ‖e‖², goal met)``, the step Δθ = J⁺e lowering ‖e‖.
Evaluate = Callable[[np.ndarray], tuple[np.ndarray, np.ndarray, float, bool]]

# The goal fields the numeric solver reads (a planar φ goal arrives as the rotation Rz(φ)).
_PLAIN = ("position", "rotation")
_EXTRA_FIELDS: dict[type, tuple[str, ...]] = {}


class Goal(NamedTuple):
    """A world-frame goal and its tolerances (``tol_orientation`` is inf for a position)."""

    placement: pin.SE3
    pose: bool
    tol_position: float
    tol_orientation: float

    def met(self, errors: tuple[float, float]) -> bool:
        """Whether FK errors (position [m], orientation [rad]) are within the tolerances."""
        return errors[0] <= self.tol_position and errors[1] <= self.tol_orientation


def goal_of(target: Target, options: NumericOptions) -> Goal:
    """The :class:`Goal` of ``target``: its position, and its rotation when it has one.

    Raises:
        NumericIKError: the target sets goal fields other than a position and a rotation (the
            Rhino's pitch/roll goals are for its analytic solver).
    """
    kind = type(target)
    extra = () if kind is Target else _set_goal_fields(target, kind)
    if extra:
        raise NumericIKError(
            f"the numeric solver takes a goal as target.position and target.rotation, not "
            f"{'/'.join(extra)}: pitch/roll goals are for the Rhino XR's analytic solver "
            "(method='analytic'), or give the orientation as target.rotation"
        )
    rotation = target.rotation
    pose = rotation is not None
    placement = pin.SE3(rotation if rotation is not None else np.eye(3), target.position)
    tol_orientation = options.tol_orientation if pose else math.inf
    return Goal(placement, pose, options.tol_position, tol_orientation)


def _set_goal_fields(target: Target, kind: type) -> list[str]:
    """The goal fields ``target`` sets beyond those the numeric solver reads."""
    names = _EXTRA_FIELDS.get(kind)
    if names is None:
        names = _EXTRA_FIELDS[kind] = tuple(f.name for f in fields(kind) if f.name not in _PLAIN)
    return [name for name in names if getattr(target, name) is not None]


class FrameKinematics:
    """Forward kinematics and Jacobians of one frame on a solver's own Pinocchio data."""

    def __init__(self, model: pin.Model, frame_id: int) -> None:
        self.model = model
        self.data = model.createData()
        self.frame_id = frame_id
        # eigenpy hands back a 6×1 Jacobian (one degree of freedom) as a flat 6-vector: make
        # it a column again, or J Jᵀ, Jᵀe and the SVD would all see a vector.
        self._single = model.nv == 1

    def placement(self, q: np.ndarray) -> pin.SE3:
        """The frame's world placement at ``q``."""
        pin.forwardKinematics(self.model, self.data, q)
        return pin.updateFramePlacement(self.model, self.data, self.frame_id)

    def errors(self, q: np.ndarray, goal: Goal) -> tuple[float, float]:
        """Position [m] and orientation [rad] errors of ``q``, by a fresh forward kinematics."""
        iMd = self.placement(q).actInv(goal.placement)
        d = iMd.translation  # T⁻¹T_target: ‖translation‖ = ‖p_target − p‖
        position_error = math.sqrt(d.dot(d))
        if not goal.pose:
            return position_error, 0.0
        w = pin.log3(iMd.rotation)  # ‖log3(Rᵀ R_target)‖: the rotation angle
        return position_error, math.sqrt(w.dot(w))

    def jacobian(self, q: np.ndarray, pose: bool) -> np.ndarray:
        """The task Jacobian at ``q``: 6 rows (frame axes) for a pose, 3 (world) for a
        position."""
        reference = pin.LOCAL if pose else pin.LOCAL_WORLD_ALIGNED
        J = pin.computeFrameJacobian(self.model, self.data, q, self.frame_id, reference)
        J = J.reshape(6, self.model.nv)
        return J if pose else J[:3].copy()

    def evaluator(self, goal: Goal, held_v: np.ndarray) -> Evaluate:
        """``evaluate(q) -> (e, J, ‖e‖², goal met)`` for ``goal``, the columns ``held_v`` zeroed.

        One Pinocchio pass (computeJointJacobians) gives both the frame placement and its
        Jacobian; everything else is bound to locals so that the call does no lookups.
        """
        if goal.pose:
            return self._pose_evaluator(goal, held_v)
        model, data, fid, single = self.model, self.data, self.frame_id, self._single
        joint_jacobians = pin.computeJointJacobians
        frame_placement = pin.updateFramePlacement
        frame_jacobian = pin.getFrameJacobian
        held = held_v if held_v.size else None
        tp2 = goal.tol_position * goal.tol_position
        p_target = goal.placement.translation.copy()
        WORLD_ALIGNED = pin.LOCAL_WORLD_ALIGNED

        def evaluate_position(q):
            joint_jacobians(model, data, q)
            e = p_target - frame_placement(model, data, fid).translation
            J = frame_jacobian(model, data, fid, WORLD_ALIGNED)
            J = J.reshape(6, 1)[:3] if single else J[:3]
            if held is not None:
                J[:, held] = 0.0
            cost = float(e.dot(e))
            return e, J, cost, cost <= tp2

        return evaluate_position

    def _pose_evaluator(self, goal: Goal, held_v: np.ndarray) -> Evaluate:
        model, data, fid, single = self.model, self.data, self.frame_id, self._single
        joint_jacobians = pin.computeJointJacobians
        frame_placement = pin.updateFramePlacement
        frame_jacobian = pin.getFrameJacobian
        held = held_v if held_v.size else None
        M_target = goal.placement
        log6, LOCAL = pin.log6, pin.LOCAL
        tp2 = goal.tol_position * goal.tol_position
        tr2 = goal.tol_orientation * goal.tol_orientation
        # ‖e‖² ≤ gate whenever both errors are within tolerance: the log6 translation part is
        # V⁻¹(θ) t with ‖V⁻¹‖² < 4 for θ ≤ π, so the exact test (translation of T⁻¹T_target
        # and ‖log3‖) is only needed near the goal.
        gate = 4.0 * (tp2 + tr2)

        def evaluate(q):
            joint_jacobians(model, data, q)
            iMd = frame_placement(model, data, fid).actInv(M_target)
            e = log6(iMd).vector
            # de/dq = −Jlog6(T_target⁻¹ T) J_local. Jlog6 → I as the error vanishes, so
            # stepping with J_local alone keeps Newton's quadratic convergence (the neglected
            # term is O(‖e‖²)) and every kept step still lowers the true ‖e‖; it saves the
            # Jlog6 product in every iteration at no cost in iterations.
            J = frame_jacobian(model, data, fid, LOCAL)
            if single:
                J = J.reshape(6, 1)
            if held is not None:
                J[:, held] = 0.0
            cost = float(e.dot(e))
            met = False
            if cost <= gate:
                t = iMd.translation
                w = e[3:]
                met = bool(t.dot(t) <= tp2 and w.dot(w) <= tr2)
            return e, J, cost, met

        return evaluate
