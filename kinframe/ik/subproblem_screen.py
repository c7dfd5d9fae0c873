"""The branches of a closed-form backend checked by Pinocchio FK, and approximate ones finished
by Newton steps (for :mod:`kinframe.ik.subproblem`).

A backend flags a branch as least-squares when one of its subproblems had no exact solution.
A screened branch (a flagged one, or any when every branch is checked) that reproduces the
target within :data:`TOL_REFINE` (m and rad) is kept, even if flagged (backends flag exact
solutions at singular poses, e.g. a straight elbow). An inexact one within :data:`TOL_NEAR` of
the target position (the backend's answer at a wrist singularity, wrist angles approximated),
or an inexact unflagged one, gets up to :data:`NEWTON_STEPS` Gauss–Newton steps
Δq = J⁺ log6(T(q)⁻¹ T_target) and is kept if it then reaches :data:`TOL_ACCEPT`; other
flagged branches are dropped.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin

from kinframe import _accel
from kinframe.exceptions import KinframeError

__all__ = [
    "NEWTON_STEPS",
    "TOL_ACCEPT",
    "TOL_NEAR",
    "TOL_ORTHONORMAL",
    "TOL_REFINE",
    "BranchScreen",
    "check_pose",
]

#: A solution whose pose error exceeds this [m and rad] gets Newton steps.
TOL_REFINE = 1e-10
#: After refinement, a solution whose pose error still exceeds this [m and rad] is dropped.
TOL_ACCEPT = 1e-9
#: A least-squares branch within this position error [m] is refined (the backend flags exact
#: solutions at singular poses, and approximates the wrist angles at a wrist singularity);
#: farther ones are dropped.
TOL_NEAR = 1e-6
#: Newton steps at most per solution that needs refinement.
NEWTON_STEPS = 6
#: A target rotation R must satisfy |RᵀR − I| ≤ this (the tolerance of a Target).
TOL_ORTHONORMAL = 1e-6

# Verdicts on a screened branch besides its refined angles (BranchScreen._verdict).
_EXACT, _FAR = "exact", "far"
_forward_kinematics = pin.forwardKinematics
_update_frame_placement = pin.updateFramePlacement


def check_pose(T: np.ndarray) -> None:
    """Raise :class:`KinframeError` unless the 4×4 ``T`` is finite with a proper rotation
    (its bottom row is not read)."""
    top = T[:3]
    if not np.all(np.isfinite(top)):
        raise KinframeError(f"a target pose must be finite, got {top.tolist()}")
    R = top[:, :3]
    if np.max(np.abs(R.T @ R - np.eye(3))) > TOL_ORTHONORMAL or np.linalg.det(R) < 0.0:
        raise KinframeError(
            "a target rotation must be a 3×3 orthonormal matrix with determinant +1, got "
            f"{R.tolist()}"
        )


class BranchScreen:
    """Pinocchio FK checks and Newton steps for the branches of one chain of ``model``.

    Args:
        model: the Pinocchio model.
        frame_id: the frame the branches place.
        idx_q, idx_v: the chain's configuration indices and Jacobian columns (a branch holds
            one angle per chain joint).

    It owns a :class:`pinocchio.Data`: use one per thread.
    """

    def __init__(
        self, model: pin.Model, frame_id: int, idx_q: np.ndarray, idx_v: np.ndarray
    ) -> None:
        self._model, self._data, self._fid = model, model.createData(), frame_id
        self._idx_q, self._idx_v = idx_q, idx_v
        # A model that is only the chain takes a branch's angles as a configuration as it is.
        self._chain_only = model.nq == len(idx_q) and bool(np.all(idx_q == np.arange(model.nq)))

    def fk_error(self, q: np.ndarray, T: np.ndarray) -> tuple[float, float]:
        """Position [m] and rotation [rad] error of the frame at ``q`` against the 4×4 ``T``."""
        _forward_kinematics(self._model, self._data, q)
        placement = _update_frame_placement(self._model, self._data, self._fid)
        return _accel.pose_error(placement.homogeneous, T)

    def screen(
        self, Q: np.ndarray, flagged: list[bool], every: bool, base: np.ndarray, T: np.ndarray
    ) -> tuple[np.ndarray, int, int]:
        """``Q`` (one branch per row) without the branches that miss ``T``, among the flagged
        ones (every one if ``every``), after Newton steps for those that may be finished;
        with the counts of branches refined and dropped. Joints off the chain hold their
        ``base`` value. ``Q`` itself is not changed (it may be a backend's read-only buffer).
        """
        rows = range(len(flagged)) if every else [k for k, f in enumerate(flagged) if f]
        drop: list[int] = []
        refined: dict[int, np.ndarray] = {}
        attempts = 0
        M_target: list[pin.SE3] = []  # made once, for the first branch that needs Newton steps
        for k in rows:
            verdict = self._verdict(Q[k], flagged[k], base, T, M_target)
            if isinstance(verdict, str):
                if verdict == _FAR:
                    drop.append(k)
                continue
            attempts += 1
            values, error = verdict
            if error <= TOL_ACCEPT:
                refined[k] = values
            else:
                drop.append(k)
        if not drop and not refined:
            return Q, attempts, 0
        Q = np.array(Q)  # a writable copy
        for k, values in refined.items():
            Q[k] = values
        if drop:
            Q = Q[[k for k in range(len(Q)) if k not in drop]]
        return Q, attempts, len(drop)

    def _verdict(
        self, values: np.ndarray, flagged: bool, base: np.ndarray, T: np.ndarray, M: list
    ) -> tuple[np.ndarray, float] | str:
        """The verdict on one branch: :data:`_EXACT`, :data:`_FAR` (out of this branch's
        reach: dropped unrefined), else its angles after Newton steps and their error. ``M``
        holds the target as a :class:`pinocchio.SE3`, made on first use."""
        q = values if self._chain_only else _with(base, self._idx_q, values)
        position_error, orientation_error = self.fk_error(q, T)
        if position_error <= TOL_REFINE and orientation_error <= TOL_REFINE:
            return _EXACT  # (NaN is not)
        # A least-squares branch is dropped (the target is out of that branch's reach) unless
        # it reaches the target position: then it is the backend's answer at a wrist
        # singularity (aligned wrist axes, a continuum of wrist angles), which Newton steps
        # finish in orientation. An unflagged branch that misses gets them too.
        if flagged and not position_error <= TOL_NEAR:
            return _FAR
        if not M:
            check_pose(T)  # Newton steps need a rigid target
            M.append(pin.SE3(T[:3, :3].copy(), T[:3, 3].copy()))
        return self._newton(values, base, M[0])

    def _newton(
        self, values: np.ndarray, base: np.ndarray, M_target: pin.SE3
    ) -> tuple[np.ndarray, float]:
        """Gauss–Newton on e = log6(T(q)⁻¹ T_target): Δq = J⁺ e, J = Jlog6 · J_local.

        Returns the refined chain angles and the larger of the final position [m] and
        rotation [rad] errors.
        """
        model, data, fid, idx_q = self._model, self._data, self._fid, self._idx_q
        q = _with(base, idx_q, values)
        error = math.inf
        for step in range(NEWTON_STEPS + 1):
            pin.computeJointJacobians(model, data, q)
            iMd = pin.updateFramePlacement(model, data, fid).actInv(M_target)
            e = pin.log6(iMd).vector
            error = max(float(np.linalg.norm(e[:3])), float(np.linalg.norm(e[3:])))
            if error <= TOL_REFINE or step == NEWTON_STEPS:
                break
            J = pin.Jlog6(iMd.inverse()) @ pin.getFrameJacobian(model, data, fid, pin.LOCAL)
            q[idx_q] += np.linalg.lstsq(J[:, self._idx_v], e, rcond=None)[0]
        return q[idx_q], error


def _with(base: np.ndarray, idx: np.ndarray, values: np.ndarray) -> np.ndarray:
    """A copy of ``base`` with the entries ``idx`` set to ``values``."""
    q = base.copy()
    q[idx] = values
    return q
