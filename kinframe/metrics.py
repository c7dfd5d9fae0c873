"""Kinematic conditioning metrics (sections 3.6.1 and 3.6.3 of the chapter) and statics.

Every metric is a function of a task Jacobian ``J`` of shape (n, m): n task rows (the chapter's
Cartesian dimensions, e.g. 2 for the planar ``[ẋ, ẏ]``) by m joints. The ``robot``-level helpers
build ``J`` with :meth:`kinframe.Robot.task_jacobian` (world-aligned axes, velocity of the frame
origin; linear rows before angular ones).

Conventions:
    * Singular values are the n values of ``J`` seen as a map onto the n-dimensional task space,
      largest first: when the task has more rows than the robot has joints (n > m), the missing
      n − m values are 0, because those task directions cannot be produced at all. Then
      σ_i = √e_i for the n eigenvalues e_i of ``J Jᵀ`` (section 3.6.1), with no exception.
    * A matrix is *singular* (rank-deficient) when σ_min ≤ σ_max · max(n, m) · ε, NumPy's rank
      tolerance; then κ = inf, 1/κ = 0 and the manipulability is exactly 0.
    * Eigenpairs of ``J Jᵀ`` are sorted by decreasing eigenvalue, matching the singular values;
      each eigenvector is signed so that its largest-magnitude entry is positive.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from kinframe.chain import Chain
from kinframe.exceptions import KinframeError
from kinframe.robot import Robot
from kinframe.tasks import TASKS, resolve_task

__all__ = [
    "Conditioning",
    "Ellipsoid",
    "JacobianError",
    "condition_number",
    "conditioning",
    "conditioning_of",
    "force_ellipsoid",
    "inverse_condition_number",
    "jacobian_derivatives",
    "jjt_eigen",
    "joint_torques",
    "manipulability",
    "manipulability_gradient",
    "min_singular_value",
    "resolve_task",
    "singular_values",
    "velocity_ellipsoid",
]

_EPS = np.finfo(float).eps


class JacobianError(KinframeError):
    """A matrix given as a Jacobian (or a force given to it) has the wrong shape or values."""


def _as_jacobian(J: np.ndarray) -> np.ndarray:
    arr = np.asarray(J, dtype=float)
    if arr.ndim == 1:
        # A 1-D array is one task row (e.g. a 1-DOF robot's scalar task).
        arr = arr.reshape(1, -1)
    if arr.ndim != 2 or arr.size == 0:
        raise JacobianError(
            f"a Jacobian is a non-empty 2-D array (task rows × joints), got shape {arr.shape}"
        )
    if not np.all(np.isfinite(arr)):
        raise JacobianError("a Jacobian must contain only finite numbers (no NaN or inf)")
    return arr


def _svd(J: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Thin SVD ``J = U diag(s) Vᵀ`` with s padded by zeros to the n task rows.

    U is n×n, s has n entries, Vt is n×m; the rows of Vt past min(n, m) are zero (they belong
    to the zero singular values of a tall J).
    """
    n, m = J.shape
    U, s, Vt = np.linalg.svd(J, full_matrices=n > m)
    if n > m:
        s = np.concatenate([s, np.zeros(n - m)])
        Vt = np.vstack([Vt, np.zeros((n - m, m))])
    return U, s, Vt


def _rank_tolerance(J: np.ndarray, sigma_max: float) -> float:
    return sigma_max * max(J.shape) * _EPS


def singular_values(J: np.ndarray) -> np.ndarray:
    """The n singular values of the n×m Jacobian ``J``, largest first.

    σ_i = √e_i with e_i the eigenvalues of ``J Jᵀ`` (section 3.6.1); for n > m the last n − m
    values are 0 (task directions the joints cannot produce).

    Units: those of ``J`` (m/rad for position rows, dimensionless for angular rows).
    """
    J = _as_jacobian(J)
    s = np.linalg.svd(J, compute_uv=False)
    n = J.shape[0]
    return np.concatenate([s, np.zeros(n - s.size)]) if s.size < n else s


def min_singular_value(J: np.ndarray) -> float:
    """σ_min(J): how close the configuration is to losing rank (0 at a singularity)."""
    return float(singular_values(J)[-1])


def _is_singular(J: np.ndarray, s: np.ndarray) -> bool:
    return bool(s[-1] <= _rank_tolerance(J, s[0]))


def condition_number(J: np.ndarray) -> float:
    """κ(J) = σ_max / σ_min ∈ [1, ∞]: the error amplification of section 3.6.3.

    Returns ``inf`` for a singular (rank-deficient) ``J``, including the zero matrix.
    """
    J = _as_jacobian(J)
    s = singular_values(J)
    if _is_singular(J, s):
        return float("inf")
    return float(s[0] / s[-1])


def inverse_condition_number(J: np.ndarray) -> float:
    """1/κ = σ_min / σ_max ∈ [0, 1] (Eq. 3.22): 0 at singularities, 1 when isotropic."""
    J = _as_jacobian(J)
    s = singular_values(J)
    if _is_singular(J, s):
        return 0.0
    return float(s[-1] / s[0])


def manipulability(J: np.ndarray) -> float:
    """Yoshikawa's manipulability p = √det(J Jᵀ) = σ_1 σ_2 … σ_n (section 3.6.3).

    It is proportional to the volume of the velocity ellipsoid. It is exactly 0 when ``J`` is
    rank-deficient, in particular always when the task has more rows than there are joints
    (n > m): choose a task with n ≤ m (``"position"``, ``"planar"``) for such robots.
    """
    J = _as_jacobian(J)
    s = singular_values(J)
    if _is_singular(J, s):
        return 0.0
    # The product of singular values, not √det: det(J Jᵀ) underflows and loses digits first.
    return float(np.prod(s))


def jjt_eigen(J: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Eigenvalues and eigenvectors of ``J Jᵀ`` (n×n), the force amplifier of section 3.6.1.

    Returns:
        ``(e, E)``: eigenvalues e (n,) in DECREASING order, and the unit eigenvectors as the
        COLUMNS of E (n×n), ``E[:, i]`` belonging to ``e[i]``; each column is signed so that
        its largest-magnitude entry is positive. ``(J Jᵀ)⁻¹`` has the same eigenvectors with
        eigenvalues 1/e_i.

    They are computed from the SVD J = U Σ Vᵀ (e_i = σ_i², E = U), which keeps the small
    eigenvalues accurate: forming J Jᵀ first would square the round-off of σ_min.
    """
    J = _as_jacobian(J)
    U, s, _ = _svd(J)
    return s**2, _sign_columns(U)


def _sign_columns(E: np.ndarray) -> np.ndarray:
    pivot = np.argmax(np.abs(E), axis=0)
    signs = np.sign(E[pivot, np.arange(E.shape[1])])
    signs[signs == 0] = 1.0
    return E * signs


@dataclass(frozen=True)
class Ellipsoid:
    """A conditioning ellipsoid in task space: ``{Σ_i c_i r_i axes[:, i] : Σ c_i² ≤ 1}``.

    Attributes:
        kind: ``"velocity"`` or ``"force"``.
        axes: the principal directions ê_i as the unit COLUMNS of an n×n matrix (the
            eigenvectors of ``J Jᵀ``, largest velocity semi-axis first).
        radii: the semi-axis lengths r_i (n,) along ``axes[:, i]``; 0 along a direction the
            robot cannot move (velocity) and inf along one it resists without torque (force).
    """

    kind: str
    axes: np.ndarray
    radii: np.ndarray

    @property
    def volume_ratio(self) -> float:
        """Π r_i: the ellipsoid volume divided by that of the unit n-ball."""
        return float(np.prod(self.radii))


def velocity_ellipsoid(J: np.ndarray) -> Ellipsoid:
    """Task velocities reachable with joint speeds ‖θ̇‖ ≤ 1 (section 3.6.1).

    With ẋ = J θ̇, the unit sphere θ̇ᵀθ̇ ≤ 1 maps onto ẋᵀ (J Jᵀ)⁻¹ ẋ ≤ 1. Writing
    J Jᵀ = Σ e_i ê_i ê_iᵀ, this is Σ (ê_iᵀẋ)² / e_i ≤ 1: an ellipsoid with semi-axes √e_i = σ_i
    along ê_i (for a singular J, the flat limit with zero semi-axes). A LARGE eigenvalue of
    J Jᵀ is thus a direction of large endpoint speed per unit joint speed.

    Note: the chapter prints the velocity axes as (1/√e_i) ê_i. That is the ellipsoid of
    endpoint velocities that *cost* one unit of joint speed measured with (J Jᵀ)⁻¹ — i.e. the
    force ellipsoid below; with the chapter's own derivation ẋᵀ(J Jᵀ)⁻¹ẋ ≤ 1 the semi-axes
    are √e_i, which is what this function returns.

    Units: those of ``J`` per rad/s of joint speed.
    """
    J = _as_jacobian(J)
    U, s, _ = _svd(J)
    return Ellipsoid("velocity", _sign_columns(U), s)


def force_ellipsoid(J: np.ndarray) -> Ellipsoid:
    """Endpoint forces produced by joint torques ‖τ‖ ≤ 1 (section 3.6.1).

    Statics give τ = Jᵀ f, so τᵀτ = fᵀ (J Jᵀ) f ≤ 1: the ellipsoid Σ e_i (ê_iᵀf)² ≤ 1 with
    semi-axes 1/√e_i along the same ê_i. Force and velocity trade off: the direction of the
    largest velocity semi-axis √e_1 has the smallest force semi-axis 1/√e_1, and a singular
    direction (e_i = 0) resists any force without torque (radius inf).

    Units: N (or N·m for angular rows) per unit joint torque.
    """
    J = _as_jacobian(J)
    U, s, _ = _svd(J)
    tol = _rank_tolerance(J, float(s[0]))
    radii = np.full(s.shape, np.inf)
    np.divide(1.0, s, out=radii, where=s > tol)
    return Ellipsoid("force", _sign_columns(U), radii)


def joint_torques(J: np.ndarray, force: np.ndarray) -> np.ndarray:
    """Joint torques τ = Jᵀ f that hold the endpoint force ``force`` (statics).

    Args:
        J: n×m task Jacobian.
        force: the force the endpoint applies on the environment, n task components in the
            rows of ``J`` (N for position rows, N·m for angular rows), world-aligned axes.

    Returns:
        τ (m,) [N·m for revolute joints, N for prismatic ones].
    """
    J = _as_jacobian(J)
    f = np.asarray(force, dtype=float).reshape(-1)
    if f.shape != (J.shape[0],) or not np.all(np.isfinite(f)):
        raise JacobianError(
            f"the force must be {J.shape[0]} finite numbers (one per task row), got {f.shape[0]}"
        )
    return J.T @ f


@dataclass(frozen=True)
class Conditioning:
    """Every conditioning measure of one task Jacobian (sections 3.6.1, 3.6.3).

    Attributes:
        singular_values: σ (n,), largest first.
        condition_number: κ = σ_max/σ_min (inf when singular).
        inverse_condition_number: 1/κ ∈ [0, 1] (Eq. 3.22).
        manipulability: √det(J Jᵀ) (0 when rank-deficient).
        jjt_eigenvalues: e (n,) of J Jᵀ, decreasing (e_i = σ_i²).
        velocity: the velocity ellipsoid (semi-axes σ_i).
        force: the force ellipsoid (semi-axes 1/σ_i).
    """

    singular_values: np.ndarray
    condition_number: float
    inverse_condition_number: float
    manipulability: float
    jjt_eigenvalues: np.ndarray
    velocity: Ellipsoid
    force: Ellipsoid

    @property
    def min_singular_value(self) -> float:
        """σ_min: distance to the nearest rank loss."""
        return float(self.singular_values[-1])


def conditioning(
    robot: Robot, q: np.ndarray, frame: str | None = None, task: str | None = None
) -> Conditioning:
    """All conditioning metrics of ``robot``'s ``frame`` at ``q`` for a task space.

    Args:
        robot: the model.
        q: configuration (``nq``) [rad, m].
        frame: end-effector frame (the robot's default if ``None``).
        task: ``"full"``, ``"position"``, ``"planar"`` or ``"planar_pose"`` (the robot's
            default task if ``None``); rows of the world-aligned Jacobian.
    """
    J = robot.task_jacobian(q, frame, resolve_task(robot, task))
    return conditioning_of(J)


def conditioning_of(J: np.ndarray) -> Conditioning:
    """All conditioning metrics of a given Jacobian ``J``."""
    J = _as_jacobian(J)
    s = singular_values(J)
    velocity = velocity_ellipsoid(J)
    return Conditioning(
        singular_values=s,
        condition_number=condition_number(J),
        inverse_condition_number=inverse_condition_number(J),
        manipulability=manipulability(J),
        jjt_eigenvalues=velocity.radii**2,
        velocity=velocity,
        force=force_ellipsoid(J),
    )


def jacobian_derivatives(
    robot: Robot, q: np.ndarray, frame: str | None = None, task: str | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """The task Jacobian and its derivatives ∂J/∂q_k, from Pinocchio's kinematic Hessians.

    Models with mimic joints, for which Pinocchio has no Hessians, get the same derivatives
    from the joints' Jacobians (Lie brackets of the motion axes).

    Args:
        robot, q, frame, task: as in :func:`conditioning`.

    Returns:
        ``(J, dJ)``: J (n×nv) as :meth:`~kinframe.Robot.task_jacobian`, and dJ (nv, n, nv) with
        ``dJ[k] = ∂J/∂q_k`` — the derivative along the k-th tangent direction of the
        configuration space (``pin.integrate``), i.e. along joint k for revolute and prismatic
        joints.
    """
    task = resolve_task(robot, task)
    q = robot.check_q(q)
    model, data = robot.model, robot.data
    chain = robot.chain(frame)
    fid = chain.frame_id
    jid = model.frames[fid].parentJoint
    nv = model.nv
    pin.computeJointJacobians(model, data, q)
    pin.updateFramePlacement(model, data, fid)
    # A rigid body has one spatial (WORLD) Jacobian whatever point of it we look at, so the
    # frame's WORLD Jacobian and Hessian are those of its parent joint: the placement offset of
    # the frame enters only through the change of point below.
    # reshape: eigenpy hands back the 6×1 Jacobian of a 1-DOF robot as a flat 6-vector.
    J_w = pin.getJointJacobian(model, data, jid, pin.WORLD).reshape(6, nv)
    if any(joint.kind == "mimic" for joint in robot.joints):
        # Pinocchio's kinematic Hessians refuse mimic joints (a gripper): the same Hessian
        # from the joints' WORLD Jacobians.
        dJ_w = _world_hessian(chain, data)
    else:
        pin.computeJointKinematicHessians(model, data)
        H = pin.getJointKinematicHessian(model, data, jid, pin.WORLD)
        # Pinocchio 4.1 hands back the column-major Eigen tensor H(r, j, k) = ∂J[r, j]/∂q_k
        # as a C-ordered (6, nv, nv) array; reading its memory in order gives [k, j, r].
        dJ_w = np.transpose(H.ravel(order="K").reshape(nv, nv, 6), (0, 2, 1))  # (k, 6, nv)
    p = data.oMf[fid].translation
    lin_w, ang_w = J_w[:3], J_w[3:]
    # Change of point from the world origin to the frame origin p (world-aligned axes):
    # v_p = v_0 + ω × p, i.e. J_lin = J_w,lin − [p]× J_w,ang.
    J_lin = lin_w - np.cross(p, ang_w, axis=0)
    dJ_lin = (
        dJ_w[:, :3]
        - np.cross(p[None, :, None], dJ_w[:, 3:], axis=1)
        # ∂p/∂q_k = J_lin[:, k] (product rule on [p]× J_w,ang)
        - np.cross(J_lin.T[:, :, None], ang_w[None], axis=1)
    )
    J = np.vstack([J_lin, ang_w])
    dJ = np.concatenate([dJ_lin, dJ_w[:, 3:]], axis=1)
    rows = list(TASKS[task])
    return J[rows], dJ[:, rows]


def _world_hessian(chain: Chain, data: pin.Data) -> np.ndarray:
    """∂J/∂q_k (nv, 6, nv) of the WORLD Jacobian J of ``chain``'s last joint (the parent of its
    frame), after computeJointJacobians.

    Along the chain from the root, joint j adds T_j = J_j − J_parent(j) to J (its
    motion axes S, in the columns of the joints that drive it: its own, or its leader's
    scaled for a mimic joint). A motion along column k moves the axes of joint j by the Lie
    bracket [J_j[:, k], ·] of the motion axis J_j[:, k] of everything up to and including j:
    ∂T_j[:, c]/∂q_k = J_j[:, k] × T_j[:, c] (spatial cross product), which is Pinocchio's
    kinematic Hessian (equal to it on models without mimic joints).
    """
    model = chain.model
    nv = model.nv
    dJ = np.zeros((nv, 6, nv))
    parent = np.zeros((6, nv))
    for j in chain.joint_ids:
        J_j = pin.getJointJacobian(model, data, j, pin.WORLD).reshape(6, nv)
        T = J_j - parent
        v_a, w_a = J_j[:3].T[:, None, :], J_j[3:].T[:, None, :]  # (k, 1, 3)
        v_b, w_b = T[:3].T[None], T[3:].T[None]  # (1, c, 3)
        # (v_a, ω_a) × (v_b, ω_b) = (ω_a × v_b + v_a × ω_b, ω_a × ω_b)
        linear = np.cross(w_a, v_b) + np.cross(v_a, w_b)
        angular = np.cross(w_a, w_b)
        dJ += np.concatenate((linear, angular), axis=2).transpose(0, 2, 1)
        parent = J_j
    return dJ


def manipulability_gradient(
    robot: Robot, q: np.ndarray, frame: str | None = None, task: str | None = None
) -> np.ndarray:
    """Analytic gradient ∂p/∂q of the manipulability p = √det(J Jᵀ) (nv,).

    Away from singularities ∂p/∂q_k = p · tr((J Jᵀ)⁻¹ (∂J/∂q_k) Jᵀ). Written with the SVD
    J = Σ σ_i u_i v_iᵀ this is Σ_i (Π_{j≠i} σ_j) u_iᵀ (∂J/∂q_k) v_i, which needs no inverse and
    stays finite at a singularity: there p = |σ_n| · … has a kink and the formula returns a
    one-sided derivative whose direction increases p (ascending it moves the robot away from
    the singularity). With two or more zero singular values, or n > nv, the gradient is 0.
    ∂J/∂q_k comes from Pinocchio's kinematic Hessians (:func:`jacobian_derivatives`).

    Units: those of p per rad (or per m for prismatic joints).
    """
    J, dJ = jacobian_derivatives(robot, q, frame, task)
    n, m = J.shape
    if n > m:
        return np.zeros(m)
    U, s, Vt = _svd(J)
    # c_i = Π_{j≠i} σ_j from prefix and suffix products (no division by a zero σ).
    prefix = np.concatenate([[1.0], np.cumprod(s[:-1])])
    suffix = np.concatenate([np.cumprod(s[::-1][:-1])[::-1], [1.0]])
    c = prefix * suffix
    # Σ_i c_i u_iᵀ dJ_k v_i = ⟨U diag(c) Vᵀ, dJ_k⟩ for every k at once.
    W = (U * c) @ Vt
    return np.einsum("krj,rj->k", dJ, W)
