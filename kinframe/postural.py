"""The postural Jacobian: move the arm so the finger climbs its manipulability field (§3.6.3).

A finger carried by an arm works best where its manipulability is high. With the fingertip held
fixed in space (on a workpiece), moving the arm changes where the fingertip sits in the finger's
own frame, x, and with it the best manipulability the finger can have there, M(x) (the field of
Figure 3.1). The chapter's postural Jacobian is the chain rule

    dM/dθ_arm = (∂M/∂x) · fR_arm · (∂X/∂θ_arm)                                    (§3.6.3)

and the controller ascends it, Δθ_arm = K_m dM/dθ_arm, while the finger joints are re-solved so
that the fingertip stays put. Here:

* ∂M/∂x, the gradient of the field at the fingertip in the finger (``palm``) frame, is exact:
  the finger is kept at the most manipulable configuration of its self-motion, where the
  gradient of p = √det(J_f J_fᵀ) is a combination of the task rows, ∇p = J_fᵀ λ, and by the
  envelope theorem ∂M/∂x = λ = (J_f⁺)ᵀ ∇p (∇p from Pinocchio's kinematic Hessians,
  :func:`kinframe.metrics.manipulability_gradient`);
* fR_arm is the rotation from the arm (world) axes to the finger axes, R_palmᵀ;
* ∂X/∂θ_arm is the motion of the finger base relative to the fixed tip: minus the velocity of
  the point of the palm body that coincides with the fingertip, −(J_palm,lin + ω_palm × (X −
  p_palm)), from the arm's (palm's) Pinocchio Jacobian;
* after each arm step the finger joints return the tip to its world position (Gauss–Newton,
  :func:`kinframe.redundancy.project_onto_task`) and move along their self-motion to the most
  manipulable configuration (:func:`kinframe.redundancy.ascend_self_motion`).

Joint limits are ignored, as in the chapter's manipulability field; the trajectory reports
whether it stayed within them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from kinframe.exceptions import KinframeError
from kinframe.metrics import manipulability, manipulability_gradient
from kinframe.redundancy import ascend_self_motion, project_onto_task
from kinframe.robot import Robot

__all__ = [
    "PosturalController",
    "PosturalError",
    "PosturalGains",
    "PosturalJacobian",
    "PosturalTrajectory",
]


class PosturalError(KinframeError):
    """A postural controller cannot be built or run as asked."""


@dataclass(frozen=True)
class PosturalJacobian:
    """The factors of dM/dθ_arm = (∂M/∂x) · fR_arm · (∂X/∂θ_arm) at one posture.

    Attributes:
        dM_dtheta_arm: the postural Jacobian (n_arm,) [m² per rad].
        dM_dx: gradient of the manipulability field at the fingertip, finger axes (2,) [m].
        R_finger_arm: fR_arm, rotation from arm (world) axes to finger axes (2×2).
        dX_dtheta_arm: motion of the finger base relative to the fixed fingertip, arm axes
            (2, n_arm) [m/rad].
        manipulability: the finger's manipulability M at the fingertip [m²].
        x_finger: the fingertip in the finger frame (2,) [m].
    """

    dM_dtheta_arm: np.ndarray
    dM_dx: np.ndarray
    R_finger_arm: np.ndarray
    dX_dtheta_arm: np.ndarray
    manipulability: float
    x_finger: np.ndarray


@dataclass(frozen=True)
class PosturalTrajectory:
    """A run of the postural controller (one curve of Figure 3.12).

    Attributes:
        q: configurations (K, nq) [rad], the first one with the finger already optimised.
        x_finger: fingertip in the finger frame (K, 2) [m] (the relative trajectory).
        manipulability: M along the run (K,) [m²].
        tip: fingertip world position (K, 3) [m].
        tip_drift: largest distance [m] of the fingertip from its start.
        converged: True when the arm step fell below the tolerance before ``max_steps``.
        within_limits: True when every configuration respected the joint limits.
    """

    q: np.ndarray
    x_finger: np.ndarray
    manipulability: np.ndarray
    tip: np.ndarray
    tip_drift: float
    converged: bool
    within_limits: bool

    @property
    def steps(self) -> int:
        """Arm steps taken."""
        return int(self.q.shape[0] - 1)


@dataclass(frozen=True)
class PosturalGains:
    """The step control of :class:`PosturalController` (validated once).

    Attributes:
        gain: K_m [rad per (m²/rad)] of Δθ_arm = K_m dM/dθ_arm.
        max_step: largest arm step per iteration [rad] (‖Δθ_arm‖ is clipped to it).
        tol: the run has converged when ‖Δθ_arm‖ falls below this [rad].
    """

    gain: float = 0.5
    max_step: float = 0.005
    tol: float = 1e-6

    def __post_init__(self) -> None:
        for name in ("gain", "max_step", "tol"):
            value = getattr(self, name)
            if not (value > 0 and math.isfinite(value)):
                raise PosturalError(f"{name} must be a positive number, got {value!r}")


class PosturalController:
    """Manipulability-based postural control of a finger on an arm (section 3.6.3).

    Args:
        robot: a planar robot whose chain to ``tip_frame`` passes through ``finger_frame``
            (e.g. ``finger_on_arm``).
        finger_frame: the finger base frame (``palm``); the joints before it are the arm's,
            the joints between it and the tip are the finger's.
        tip_frame: the fingertip frame (the robot's default frame if ``None``).
        gains: ``gain``, ``max_step``, ``tol`` (see :class:`PosturalGains`).

    Raises:
        PosturalError: the frames do not split the chain into an arm and a redundant finger,
            or a gain is invalid.
    """

    def __init__(
        self,
        robot: Robot,
        finger_frame: str = "palm",
        tip_frame: str | None = None,
        **gains: float,
    ) -> None:
        self.gains = PosturalGains(**gains)
        self.robot = robot
        self.finger_frame = finger_frame
        self.tip_frame = robot.default_frame if tip_frame is None else tip_frame
        arm = robot.chain(finger_frame).joints
        tip_chain = robot.chain(self.tip_frame).joints
        if tip_chain[: len(arm)] != arm:
            raise PosturalError(
                f"{robot.name}: frame {self.tip_frame!r} is not carried by {finger_frame!r}"
            )
        finger = tip_chain[len(arm) :]
        if len(arm) == 0 or len(finger) < 3:
            raise PosturalError(
                f"{robot.name}: need arm joints before {finger_frame!r} and at least 3 finger "
                f"joints after it (a redundant planar finger), got {len(arm)} and {len(finger)}"
            )
        self.arm_joints = tuple(j.name for j in arm)
        self.finger_joints = tuple(j.name for j in finger)
        self.arm_columns = np.array([j.idx_v for j in arm])
        self.finger_columns = np.array([j.idx_v for j in finger])
        self._finger_q = np.array([j.idx_q for j in finger])
        # The finger alone (arm locked): its manipulability and gradient do not depend on where
        # the arm holds it, since a rigid motion of the base rotates J_f without changing σ_i.
        self.finger = robot.locked(list(self.arm_joints))

    # -- finger quantities --------------------------------------------------------------------
    def finger_configuration(self, q: np.ndarray) -> np.ndarray:
        """The finger joints of ``q``: a configuration of :attr:`finger` (the arm locked)."""
        return np.asarray(q, dtype=float)[self._finger_q].copy()

    def finger_manipulability(self, q: np.ndarray) -> float:
        """p = √det(J_f J_fᵀ) of the finger's planar fingertip Jacobian [m²]."""
        qf = np.asarray(q, dtype=float)[self._finger_q]
        return manipulability(self.finger.task_jacobian(qf, self.tip_frame, "planar"))

    def _finger_gradient(self, q: np.ndarray) -> np.ndarray:
        qf = np.asarray(q, dtype=float)[self._finger_q]
        g = np.zeros(self.robot.nv)
        g[self.finger_columns] = manipulability_gradient(self.finger, qf, self.tip_frame, "planar")
        return g

    def x_finger(self, q: np.ndarray) -> np.ndarray:
        """Fingertip position in the finger (palm) frame (2,) [m]."""
        T_palm = self.robot.fk(q, self.finger_frame)
        tip = self.robot.fk(q, self.tip_frame)[:3, 3]
        return (T_palm[:3, :3].T @ (tip - T_palm[:3, 3]))[:2]

    def optimize_finger(self, q: np.ndarray, tip: np.ndarray | None = None) -> np.ndarray:
        """``q`` with the finger joints moved to the most manipulable configuration that puts
        the fingertip at ``tip`` (world [m]; its current position if ``None``); the arm joints
        do not move."""
        q = self.robot.check_q(q)
        goal = self.robot.fk(q, self.tip_frame).copy()
        if tip is not None:
            goal[:3, 3] = np.asarray(tip, dtype=float).reshape(3)
        q, err = project_onto_task(
            self.robot, q, goal, self.tip_frame, "planar", joints=self.finger_columns
        )
        if err > 1e-9:
            raise PosturalError(
                f"the finger cannot put the fingertip back at {goal[:3, 3].round(6).tolist()} "
                f"(error {err:.3g} m): the arm moved it out of the finger's reach"
            )
        q, _ = ascend_self_motion(
            self.robot,
            q,
            goal,
            self.finger_manipulability,
            self._finger_gradient,
            frame=self.tip_frame,
            task="planar",
            joints=self.finger_columns,
        )
        return q

    # -- the postural Jacobian ----------------------------------------------------------------
    def jacobian(self, q: np.ndarray) -> PosturalJacobian:
        """The postural Jacobian at ``q``; the finger should be optimised
        (:meth:`optimize_finger`) for ∂M/∂x to be the gradient of the field M."""
        robot = self.robot
        q = robot.check_q(q)
        T_palm = robot.fk(q, self.finger_frame)
        tip = robot.fk(q, self.tip_frame)[:3, 3]
        R_world_finger = T_palm[:2, :2]
        # ∂M/∂x = (J_f⁺)ᵀ ∇p, J_f in finger axes (envelope theorem at the self-motion optimum).
        J_f = (
            R_world_finger.T
            @ robot.task_jacobian(q, self.tip_frame, "planar")[:, self.finger_columns]
        )
        grad_p = self._finger_gradient(q)[self.finger_columns]
        dM_dx = np.linalg.pinv(J_f).T @ grad_p
        # Velocity of the palm-body point at the fingertip: v = v_palm + ω × (X − p_palm).
        J_palm = robot.task_jacobian(q, self.finger_frame, "full")[:, self.arm_columns]
        d = tip - T_palm[:3, 3]
        J_point = J_palm[:2] + np.outer([-d[1], d[0]], J_palm[5])
        dX = -J_point  # the finger base moves by −v relative to the fixed tip
        R_finger_arm = R_world_finger.T
        dM = dM_dx @ R_finger_arm @ dX
        return PosturalJacobian(
            dM_dtheta_arm=dM,
            dM_dx=dM_dx,
            R_finger_arm=R_finger_arm,
            dX_dtheta_arm=dX,
            manipulability=self.finger_manipulability(q),
            x_finger=(R_finger_arm @ d[:2]),
        )

    def step(self, q: np.ndarray, tip: np.ndarray) -> tuple[np.ndarray, float]:
        """One control step from an optimised ``q``: Δθ_arm = K_m dM/dθ_arm (clipped), then the
        finger re-solved to keep the fingertip at ``tip`` (world [m]).

        Returns:
            ``(q_next, ‖Δθ_arm‖)``.
        """
        dM = self.jacobian(q).dM_dtheta_arm
        gains = self.gains
        dtheta = gains.gain * dM
        norm = float(np.linalg.norm(dtheta))
        if norm > gains.max_step:
            dtheta *= gains.max_step / norm
            norm = gains.max_step
        q_next = np.array(q, dtype=float)
        q_next[self.arm_columns] += dtheta
        return self.optimize_finger(q_next, tip), norm

    def run(self, q0: np.ndarray, max_steps: int = 500) -> PosturalTrajectory:
        """Ascend the postural Jacobian from ``q0`` with the fingertip fixed where it starts."""
        if not (isinstance(max_steps, int) and max_steps > 0):
            raise PosturalError(f"max_steps must be a positive integer, got {max_steps!r}")
        robot = self.robot
        tip = robot.fk(robot.check_q(q0), self.tip_frame)[:3, 3].copy()
        q = self.optimize_finger(q0, tip)
        path = [q]
        converged = False
        for _ in range(max_steps):
            q, moved = self.step(q, tip)
            path.append(q)
            if moved < self.gains.tol:
                converged = True
                break
        Q = np.array(path)
        tips = np.array([robot.fk(qk, self.tip_frame)[:3, 3] for qk in Q])
        return PosturalTrajectory(
            q=Q,
            x_finger=np.array([self.x_finger(qk) for qk in Q]),
            manipulability=np.array([self.finger_manipulability(qk) for qk in Q]),
            tip=tips,
            tip_drift=float(np.max(np.linalg.norm(tips - tip, axis=1))),
            converged=converged,
            within_limits=all(robot.within_limits(qk) for qk in Q),
        )
