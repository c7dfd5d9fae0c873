"""Collision avoidance for resolved-rate control: a velocity damper on the pair distances.

Every checked pair (robot–robot or robot–obstacle, :class:`~kinframe.collision.CollisionChecker`)
closer than the *influence* distance d_i gives one inequality on the joint velocity θ̇,

    ḋ = nᵀ (J_b(p_b) − J_a(p_a)) θ̇  ≥  −(d − d_s) · min(ξ/dt, ξ_v/(d_i − d_s)),

where p_a, p_b are the witness points, n the unit normal from a to b, J(p) the linear Jacobian
of a point fixed to its body (world-aligned axes; an obstacle's is 0), d_s the *safety*
distance, ξ the dimensionless ``gain`` and ξ_v the optional approach ``speed`` [m/s]. This is
the velocity damper of Faverjon & Tournassoud (ḋ ≥ −ξ_v (d − d_s)/(d_i − d_s)) capped by the
discrete form mink's ``CollisionAvoidanceLimit`` uses (ḋ ≥ −ξ (d − d_s)/dt): in one step of
length dt a pair closes at most the fraction ξ ≤ 1 of its margin d − d_s, so, to first order,
no step crosses the safety distance, and a pair already inside it is pushed back out at that
rate. A pair moving apart (ḋ ≥ 0) never binds.

The chapter's controllers solve equalities by (pseudo)inverses, so the inequalities are
enforced by projection, not by a QP: the controller's θ̇ is replaced by the nearest θ̇' that
satisfies them (:func:`project_onto`, an active set on the violated rows). "Nearest" is
measured by default in the *task* metric ‖J (θ̇' − θ̇)‖² + ε‖θ̇' − θ̇‖² of the controlled
task Jacobian J: the correction changes the endpoint velocity as little as it can, so only
the component of the command that drives a pair together is removed and the tangential part
is still tracked — the tool *slides* along the obstacle to the point of the surface nearest
its target, and a redundant arm uses its self-motion (chapter section 3.7) to keep a link
clear without disturbing the tool. The plain joint metric ‖θ̇' − θ̇‖² (``metric="joint"``)
also slides, but can stall short of that point: its correction moves the endpoint along the
surface too.

:func:`kinframe.controllers.loop.track` applies it with ``avoid=CollisionAvoidance(...)``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, NamedTuple

import numpy as np
import pinocchio as pin

from kinframe.collision.checker import CollisionChecker, Distance
from kinframe.controllers.base import ControllerError, require_positive

if TYPE_CHECKING:
    from kinframe.robot import Robot

__all__ = [
    "SAFETY_MARGIN",
    "AvoidedStep",
    "CollisionAvoidance",
    "DistanceConstraints",
    "project_onto",
]

#: Default safety distance above the checker's padding [m]. The damper brings a pair *onto*
#: d_s (exponentially), so d_s = padding would leave a sliding arm at the padding, where the
#: checker — and a hardware session checking the same motion — reports a collision.
SAFETY_MARGIN = 1e-3

_LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
_ROW_NORM_MIN = 1e-9  # a row this small cannot be influenced by θ̇ [m/rad]: dropped
_METRICS = ("task", "joint")
_GUARD_HALVINGS = 12  # 2⁻¹² of the step, then stop
_GUARD_TOLERANCE = 1e-9  # [m]: round-off of a pair held exactly at d_s


def project_onto(
    qdot: np.ndarray,
    A: np.ndarray,
    b: np.ndarray,
    *,
    metric: np.ndarray | None = None,
    max_iterations: int = 50,
) -> np.ndarray:
    """The θ̇' nearest to ``qdot`` with A θ̇' ≥ b: min (θ̇' − θ̇)ᵀ M (θ̇' − θ̇) s.t. A θ̇' ≥ b.

    An active set: the most violated row joins the working set W, θ̇' becomes the projection
    θ̇ + M⁻¹A_Wᵀ λ onto {A_W θ̇' = b_W} with λ = (A_W M⁻¹ A_Wᵀ)⁺ (b_W − A_W θ̇), and a row whose
    multiplier λ_i turns negative (the equality would pull its pair *together* rather than
    hold it) leaves W. When the rows conflict (no θ̇' satisfies them all within
    ``max_iterations``) the answer is θ̇' = 0: stop.

    Args:
        qdot: the unconstrained joint velocity (nv,).
        A: (m, nv) rows; b: (m,) bounds.
        metric: M, symmetric positive definite (nv, nv); ``None``: the identity.
        max_iterations: cap on the rows added.
    """
    qdot = np.asarray(qdot, dtype=float)
    if np.all(A @ qdot >= b - 1e-10 * (1.0 + np.abs(b))):
        return qdot  # feasible already: unchanged, to the bit
    if metric is None:
        return _project_identity(qdot, A, b, max_iterations)
    # With M = L Lᵀ and y = Lᵀθ̇ the metric becomes the identity: project y, map back.
    L = np.linalg.cholesky(metric)
    to_joint = np.linalg.inv(L.T)
    y = _project_identity(L.T @ qdot, A @ to_joint, b, max_iterations)
    return to_joint @ y


def _project_identity(
    qdot: np.ndarray, A: np.ndarray, b: np.ndarray, iterations: int
) -> np.ndarray:
    tolerance = 1e-10 * (1.0 + np.abs(b))
    x = qdot
    active: list[int] = []
    for _ in range(iterations):
        slack = A @ x - b
        slack[active] = 0.0
        worst = int(np.argmin(slack)) if slack.size else 0
        if not slack.size or slack[worst] >= -tolerance[worst]:
            return x
        active.append(worst)
        x = _solve_working_set(qdot, A, b, active)
    return np.zeros_like(qdot)


def _solve_working_set(
    qdot: np.ndarray, A: np.ndarray, b: np.ndarray, active: list[int]
) -> np.ndarray:
    """θ̇ projected onto {A_W θ̇' = b_W}, dropping rows with a negative multiplier (in place)."""
    while active:
        rows = A[active]
        residual = b[active] - rows @ qdot
        multipliers = np.linalg.lstsq(rows @ rows.T, residual, rcond=1e-12)[0]
        k = int(np.argmin(multipliers))
        if multipliers[k] >= 0.0:
            return qdot + rows.T @ multipliers
        del active[k]
    return qdot


@dataclass(frozen=True)
class DistanceConstraints:
    """The damper's rows at one configuration: A θ̇ ≥ b, one per pair within the influence.

    Attributes:
        A: (m, nv) distance Jacobians ∂d/∂θ [m/rad, m/m] (world-aligned witness velocities).
        b: (m,) the smallest allowed ḋ of each pair [m/s] (negative: it may still approach).
        pairs: the m pairs, closest first.
        min_distance: the smallest distance of any checked pair [m] (+inf without pairs),
            including those beyond the influence.
        damping: ε of the task metric JᵀJ + εI [units of JᵀJ]; ``None``: the joint metric.
    """

    A: np.ndarray
    b: np.ndarray
    pairs: tuple[Distance, ...]
    min_distance: float
    damping: float | None = None

    def project(self, qdot: np.ndarray, task_jacobian: np.ndarray | None = None) -> np.ndarray:
        """The joint velocity nearest to ``qdot`` that satisfies every row.

        Args:
            qdot: the controller's θ̇ (nv,).
            task_jacobian: the controlled task's J (d×nv), for the task metric (the module
                docstring); ignored with the joint metric, required with the task metric.
        """
        qdot = np.asarray(qdot, dtype=float)
        if not self.pairs:
            return qdot
        metric = None
        if self.damping is not None:
            if task_jacobian is None:
                raise ControllerError(
                    "the task metric needs the task Jacobian: project(qdot, J), or build "
                    'CollisionAvoidance(..., metric="joint")'
                )
            J = np.asarray(task_jacobian, dtype=float)
            metric = J.T @ J + self.damping * np.eye(qdot.size)
        return project_onto(qdot, self.A, self.b, metric=metric)

    def violated(self, qdot: np.ndarray, tolerance: float = 1e-9) -> list[Distance]:
        """The pairs whose damper ``qdot`` violates (A θ̇ < b − tolerance)."""
        slack = self.A @ np.asarray(qdot, dtype=float) - self.b
        return [pair for pair, s in zip(self.pairs, slack, strict=True) if s < -tolerance]


class AvoidedStep(NamedTuple):
    """What :meth:`CollisionAvoidance.step` did to one joint velocity.

    Attributes:
        qdot: the joint velocity to apply (``nv``).
        constraints: the damper's rows at q (with ``min_distance`` there).
        scale: the fraction of the projected velocity the guard kept (1: all; 0: stopped).
    """

    qdot: np.ndarray
    constraints: DistanceConstraints
    scale: float


class CollisionAvoidance:
    """A velocity damper on every pair distance of ``checker`` (module docstring).

    Args:
        checker: the robot, its scene and the checked pairs.
        influence: d_i [m]: pairs closer than this are constrained (> ``safety``).
        safety: d_s [m]: the distance the damper keeps (default: the checker's padding plus
            :data:`SAFETY_MARGIN`, so the checker never reports a damped motion).
        gain: ξ ∈ (0, 1]: the fraction of the margin d − d_s a pair may close in one step.
        speed: ξ_v [m/s]: Faverjon & Tournassoud's approach speed at the influence distance,
            falling linearly to 0 at d_s (``None``: only the per-step bound of ``gain``).
        metric: ``"task"`` (least change of the endpoint velocity) or ``"joint"`` (least
            change of θ̇) for the projection.
        damping: ε > 0 of the task metric JᵀJ + εI [m²/rad² for position rows]: the price of
            joint motion that the task does not see.

    Raises:
        ControllerError: a bound is not a finite number, influence ≤ safety, or an unknown
            metric.
    """

    def __init__(  # noqa: PLR0913  the damper's parameters, each documented and validated once
        self,
        checker: CollisionChecker,
        *,
        influence: float = 0.05,
        safety: float | None = None,
        gain: float = 0.5,
        speed: float | None = None,
        metric: str = "task",
        damping: float = 1e-3,
    ) -> None:
        if not isinstance(checker, CollisionChecker):
            raise ControllerError(
                f"CollisionAvoidance needs a CollisionChecker, got {type(checker).__name__}"
            )
        self.checker = checker
        self.safety = float(checker.padding + SAFETY_MARGIN if safety is None else safety)
        self.influence = float(influence)
        if not (math.isfinite(self.safety) and math.isfinite(self.influence)):
            raise ControllerError(
                f"influence and safety are distances [m], got {influence!r}, {safety!r}"
            )
        if self.influence <= self.safety:
            raise ControllerError(
                f"influence ({self.influence} m) must exceed the safety distance "
                f"({self.safety} m): pairs are damped between the two"
            )
        self.gain = require_positive("gain", gain)
        if self.gain > 1.0:
            raise ControllerError(f"gain is a fraction in (0, 1] of the margin, got {gain}")
        self.speed = None if speed is None else require_positive("speed", speed)
        if metric not in _METRICS:
            raise ControllerError(f"metric is one of {', '.join(_METRICS)}, got {metric!r}")
        self.metric = metric
        self.damping = require_positive("damping", damping)
        self._data = checker.model.createData()

    @property
    def robot(self) -> Robot:
        """The checker's robot."""
        return self.checker.robot

    def constraints(self, q: np.ndarray, dt: float) -> DistanceConstraints:
        """The damper's rows A θ̇ ≥ b at ``q`` for a step of ``dt`` [s]."""
        dt = require_positive("dt", dt)
        q = self.robot.check_q(q)
        distances = self.checker.distances(q)
        close = [d for d in distances if d.distance < self.influence]
        nv = self.checker.model.nv
        closest = distances[0].distance if distances else math.inf
        damping = self.damping if self.metric == "task" else None
        if not close:
            return DistanceConstraints(np.zeros((0, nv)), np.zeros(0), (), closest, damping)
        pin.computeJointJacobians(self.checker.model, self._data, q)
        rows = np.array([self._row(pair) for pair in close])
        margin = np.array([pair.distance for pair in close]) - self.safety
        rate = self.gain / dt
        if self.speed is not None:
            rate = min(rate, self.speed / (self.influence - self.safety))
        keep = np.linalg.norm(rows, axis=1) > _ROW_NORM_MIN  # e.g. a pair no joint moves
        pairs = tuple(p for p, k in zip(close, keep, strict=True) if k)
        return DistanceConstraints(rows[keep], -rate * margin[keep], pairs, closest, damping)

    def step(
        self,
        q: np.ndarray,
        qdot: np.ndarray,
        dt: float,
        task_jacobian: np.ndarray | None = None,
    ) -> AvoidedStep:
        """``qdot`` made to respect the damper at ``q`` for a step of ``dt`` [s], then guarded.

        The damper is exact to first order in θ̇·dt. The guard checks the step it allows,
        q ⊕ θ̇' dt, with the checker: if the smallest distance there falls below d_s (or
        below its value at q, when q is already closer) — a large step on a curved motion —
        θ̇' is halved until it does not (at most ``_GUARD_HALVINGS`` times, then θ̇' = 0: stop).
        The guard costs one more distance query per step, and more only when it acts.

        Args:
            q: the configuration (``nq``); qdot: the controller's θ̇ (``nv``).
            dt: the step [s] the velocity will be held for.
            task_jacobian: the controlled task's J (d×nv), required by the task metric.
        """
        q = self.robot.check_q(q)
        limits = self.constraints(q, dt)
        projected = limits.project(qdot, task_jacobian)
        floor = min(self.safety - _GUARD_TOLERANCE, limits.min_distance)
        scale = 1.0
        for _ in range(_GUARD_HALVINGS):
            if self._closest(pin.integrate(self.checker.model, q, scale * projected * dt)) >= floor:
                return AvoidedStep(scale * projected, limits, scale)
            scale *= 0.5
        return AvoidedStep(np.zeros_like(projected), limits, 0.0)

    def apply(
        self,
        q: np.ndarray,
        qdot: np.ndarray,
        dt: float,
        task_jacobian: np.ndarray | None = None,
    ) -> np.ndarray:
        """The joint velocity of :meth:`step`."""
        return self.step(q, qdot, dt, task_jacobian).qdot

    def _closest(self, q: np.ndarray) -> float:
        found = self.checker.min_distance(q)
        return math.inf if found is None else found.distance

    def distance_jacobian(self, q: np.ndarray, pair: Distance) -> np.ndarray:
        """∂d/∂θ (nv,) of ``pair`` (a :class:`~kinframe.collision.Distance` at ``q``):
        ḋ = nᵀ (J_b(p_b) − J_a(p_a)) θ̇ with the witness points held fixed to their bodies."""
        q = self.robot.check_q(q)
        pin.computeJointJacobians(self.checker.model, self._data, q)
        return self._row(pair)

    def _row(self, pair: Distance) -> np.ndarray:
        """nᵀ (J_b(p_b) − J_a(p_a)) on the current Jacobians of ``self._data``."""
        return pair.normal @ (
            self._point_jacobian(pair.joint_b, pair.point_b)
            - self._point_jacobian(pair.joint_a, pair.point_a)
        )

    def _point_jacobian(self, joint: int, point: np.ndarray) -> np.ndarray:
        """3×nv linear Jacobian of ``point`` (world) fixed to ``joint``'s body: the joint's
        world-aligned Jacobian shifted from its origin o, J_p = J_lin − [p − o]× J_ang."""
        model = self.checker.model
        if joint == 0:
            return np.zeros((3, model.nv))  # the world (obstacles) does not move
        J = pin.getJointJacobian(model, self._data, joint, _LWA)
        arm = point - self._data.oMi[joint].translation
        return J[:3] - pin.skew(arm) @ J[3:]
