"""Cartesian paths of the tool — straight lines and circular arcs — and their joint motion.

A :class:`CartesianPath` is a pose of the tool for each path parameter s ∈ [0, 1] (world frame,
metres): the position runs along a line or a circular arc, the orientation is held or
interpolated on SO(3) (slerp: R(s) = R₀ exp(s log(R₀ᵀR₁))). :func:`plan_cartesian` times it
with a quintic (minimum-jerk) profile whose peak tool speed is ``speed``, and turns it into
joint motion with one of the chapter's resolved-rate controllers (section 3.6–3.7), integrated
by :func:`kinframe.controllers.track` at ``rate`` [Hz] with position feedback.

Nothing moves until the whole joint path is checked: the tool pose is recomputed by Pinocchio
FK at ``density`` points per control step (joint-space interpolation between steps, which is
what a streamed joint path does) and compared with the ideal pose at the same instant. A path
that exceeds the tolerance, crosses a singularity (σmin of the task Jacobian below
``sigma_threshold``, for controllers that are not singularity-robust), leaves the workspace,
a joint range, or collides (:class:`kinframe.collision.CollisionChecker`) is refused with
:class:`PathRefused`, naming where (fraction s and point) and why.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import pinocchio as pin

from kinframe.collision import CollisionChecker, Scene
from kinframe.controllers import (
    BackProjectionController,
    Controller,
    ControlState,
    NullspaceController,
    PseudoinverseController,
    SRInverseController,
    sr_inverse,
    track,
)
from kinframe.exceptions import KinframeError
from kinframe.motion.cartesian_paths import (
    CartesianPath,
    CartesianPlanError,
    arc,
    arc_through,
    line,
)
from kinframe.robot import Robot
from kinframe.tasks import HeldTask, pose_coordinates, resolve_task
from kinframe.trajectory import Trajectory

__all__ = [
    "CONTROLLERS",
    "REASONS",
    "CartesianPath",
    "CartesianPlan",
    "CartesianPlanError",
    "PathRefused",
    "arc",
    "arc_through",
    "line",
    "plan_cartesian",
]

#: Controller names accepted by :func:`plan_cartesian` (``--controller``).
CONTROLLERS = ("pinv", "sr", "dls", "back-projection", "nullspace")
#: Controllers that keep θ̇ bounded at a singularity, so crossing one is judged by the deviation.
_ROBUST = ("sr", "dls", "back-projection")
#: Refusal reasons of :class:`PathRefused`.
REASONS = ("singularity", "unreachable", "joint_limit", "collision", "deviation")
_SECONDARY = {"manipulability": "manipulability", "centring": "joint_limits"}
#: Default null-space gains K [rad/s per unit of ∂p/∂θ]: the centring index is ~1/range² smaller.
_SECONDARY_GAIN = {"manipulability": 3.0, "centring": 100.0}


class PathRefused(KinframeError):
    """A Cartesian path cannot be executed; nothing was moved.

    Attributes:
        reason: one of :data:`REASONS`.
        s: where along the path [0, 1] the first problem is.
        where: the ideal tool position there (3,) [m, world].
        q: the planned configuration there (``nq``).
        detail: what was found (e.g. the joint, the contact pair, the deviation).
    """

    def __init__(self, reason: str, s: float, where: np.ndarray, q: np.ndarray, detail: str):
        self.reason = reason
        self.s = float(s)
        self.where = np.asarray(where, dtype=float).copy()
        self.q = np.asarray(q, dtype=float).copy()
        self.detail = detail
        x, y, z = self.where
        super().__init__(
            f"path refused at s = {self.s:.3f} (tool at [{x:.4f}, {y:.4f}, {z:.4f}] m): "
            f"{reason} — {detail}; {_FIXES[reason]}"
        )


_FIXES = {
    "singularity": "move the path away from it or use controller='sr', 'dls' or 'back-projection'",
    "unreachable": "shorten the path or bring it closer to the base",
    "joint_limit": "start from another configuration or change the path",
    "collision": "move the path away from the obstacle",
    "deviation": "raise rate or tolerance, or slow down (speed)",
}


# -- timing --------------------------------------------------------------------------------------
#: Peak of the quintic profile's ds/dτ: the timing gives the peak speed, not the mean.
_QUINTIC_PEAK = 1.875


def _timing(tau: float) -> tuple[float, float]:
    """Quintic time scaling s(τ) = 10τ³ − 15τ⁴ + 6τ⁵ and ds/dτ, τ ∈ [0, 1]."""
    tau = min(max(tau, 0.0), 1.0)
    return tau**3 * (10 - 15 * tau + 6 * tau**2), 30 * tau**2 * (1 - tau) ** 2


# -- planning ------------------------------------------------------------------------------------
@dataclass(frozen=True)
class PlanOptions:
    """The options of :func:`plan_cartesian` (validated once; see there)."""

    frame: str | None = None
    task: str | None = None
    controller: str = "sr"
    tolerance: float = 1e-3
    angular_tolerance: float = 1e-2
    speed: float = 0.05
    angular_speed: float = 0.5
    rate: float = 100.0
    density: int = 8
    sigma_threshold: float = 1e-2
    feedback_gain: float | None = None
    scene: Scene | str | None = None
    self_collision: bool = False
    secondary: str | None = None
    secondary_gain: float | None = None

    def __post_init__(self) -> None:
        for name in ("tolerance", "angular_tolerance", "speed", "angular_speed", "rate"):
            value = getattr(self, name)
            if not (isinstance(value, int | float) and value > 0 and math.isfinite(value)):
                raise CartesianPlanError(f"{name} must be a finite number > 0, got {value!r}")
        if self.controller not in CONTROLLERS:
            raise CartesianPlanError(
                f"unknown controller {self.controller!r}; use one of {', '.join(CONTROLLERS)}"
            )
        if self.secondary is not None and self.secondary not in _SECONDARY:
            raise CartesianPlanError(
                f"unknown secondary goal {self.secondary!r}; use {' or '.join(_SECONDARY)}"
            )
        if self.secondary is not None and self.controller != "nullspace":
            raise CartesianPlanError("a secondary goal needs controller='nullspace'")
        if not (isinstance(self.density, int) and self.density >= 1):
            raise CartesianPlanError(f"density must be an integer ≥ 1, got {self.density!r}")

    @property
    def gain(self) -> float:
        """Position feedback K_p [1/s]: 20 /s by default, kept below half the rate (K_p·dt < 1)."""
        return min(20.0, 0.5 * self.rate) if self.feedback_gain is None else self.feedback_gain


class DampedLeastSquares(Controller):
    """θ̇ = J*ẋ with damping only near a singularity (Nakamura–Hanafusa / Maciejewski).

    k = k₀ (1 − σmin/ε)² when σmin < ε, else 0: exact (J#) where well conditioned, the
    SR-inverse of Eq. 3.26 (bounded θ̇) close to a singularity.

    Args:
        epsilon: ε [units of J], where damping starts.
        k_max: k₀ [units of J²], the damping at σmin = 0.
        feedback_gain: K_p ≥ 0 [1/s].
    """

    def __init__(self, epsilon: float = 0.05, k_max: float = 1e-2, feedback_gain: float = 0.0):
        super().__init__(feedback_gain)
        self.epsilon, self.k_max = float(epsilon), float(k_max)

    def resolve(self, J: np.ndarray, xdot: np.ndarray, state: ControlState) -> np.ndarray:
        sigma = float(np.linalg.svd(J, compute_uv=False)[-1])
        k = self.k_max * (1 - sigma / self.epsilon) ** 2 if sigma < self.epsilon else 0.0
        return sr_inverse(J, k) @ xdot


def _controller(options: PlanOptions) -> Controller:
    g = options.gain
    if options.controller == "pinv":
        return PseudoinverseController(feedback_gain=g)
    if options.controller == "sr":
        return SRInverseController(k=1e-4, feedback_gain=g)
    if options.controller == "dls":
        return DampedLeastSquares(feedback_gain=g)
    if options.controller == "back-projection":
        return BackProjectionController(sigma_threshold=options.sigma_threshold, feedback_gain=g)
    secondary = options.secondary or "manipulability"
    gain = options.secondary_gain
    gain = _SECONDARY_GAIN[secondary] if gain is None else gain
    return NullspaceController(_SECONDARY[secondary], gain=gain, feedback_gain=g)


@dataclass(frozen=True)
class CartesianPlan:
    """A checked joint path for a Cartesian path (nothing has moved).

    Attributes:
        path: the Cartesian path.
        t: sample times (N,) [s], one per control step (1/rate).
        s: path parameter at each sample (N,).
        q: configurations (N, nq) [rad, m]: the joint path to stream.
        deviation: max tool position error from the ideal path at the same instant, over the
            FK-checked dense samples [m].
        angular_deviation: the same for the orientation [rad] (0 for position-only tasks).
        sigma_min: σmin of the task Jacobian at each sample (N,).
        checked: how many dense samples were FK-checked.
        controller: the controller's name.
        trajectory: what :func:`kinframe.controllers.track` recorded (metrics included).
    """

    path: CartesianPath
    t: np.ndarray
    s: np.ndarray
    q: np.ndarray
    deviation: float
    angular_deviation: float
    sigma_min: np.ndarray
    checked: int
    controller: str
    trajectory: Trajectory

    @property
    def duration(self) -> float:
        """Duration of the motion [s]."""
        return float(self.t[-1])


def plan_cartesian(robot: Robot, path: CartesianPath, q0: Any, **options: Any) -> CartesianPlan:
    """Plan the joint motion that moves ``frame`` along ``path`` from ``q0``, or refuse it.

    Args:
        robot: the model.
        path: a :class:`CartesianPath`; it must start where ``frame`` is at ``q0``.
        q0: the start configuration (``nq``).
        options: ``frame``, ``task`` (robot defaults), ``controller`` (one of
            :data:`CONTROLLERS`, default ``"sr"``), ``tolerance`` [m] (1e-3),
            ``angular_tolerance`` [rad] (1e-2, full task), ``speed`` peak tool speed [m/s]
            (0.05), ``angular_speed`` [rad/s] (0.5), ``rate`` control rate [Hz] (100),
            ``density`` FK checks per step (8), ``sigma_threshold`` (1e-2, units of J),
            ``feedback_gain`` [1/s], ``scene`` (a Scene or TOML path: checked for collisions),
            ``self_collision`` (check self-collisions without a scene), ``secondary``
            (``"manipulability"`` or ``"centring"``, with ``controller="nullspace"``) and
            ``secondary_gain`` (K of Eq. 3.24; 3 for manipulability, 100 for centring).

    Raises:
        PathRefused: the path crosses a singularity, leaves the workspace or a joint range,
            deviates beyond the tolerance, or collides (the first such point along it).
        CartesianPlanError: invalid options, or ``q0`` does not start the path.
    """
    try:
        opts = PlanOptions(**options)
    except TypeError as error:
        raise CartesianPlanError(f"plan_cartesian: {error}") from None
    task = resolve_task(robot, opts.task)
    frame = opts.frame or robot.default_frame
    q0 = robot.check_q(q0)
    _check_start(robot, path, q0, frame, task, opts)
    duration = max(
        _QUINTIC_PEAK * path.length / opts.speed, _QUINTIC_PEAK * path.turn / opts.angular_speed
    )
    dt = 1.0 / opts.rate
    duration = max(dt, math.ceil(duration / dt - 1e-9) * dt)

    def desired(t: float) -> tuple[np.ndarray, np.ndarray]:
        s, ds = _timing(t / duration)
        x = pose_coordinates(path.pose(s), task)
        velocity = np.concatenate([path.tangent(s), path.angular_velocity(s)]) * (ds / duration)
        return x, velocity[list(_ROWS[task])]

    trajectory = track(
        robot,
        _controller(opts),
        desired,
        q0=q0,
        dt=dt,
        duration=duration,
        frame=frame,
        task=task,
        clip_to_limits=False,
    )
    s_of = np.array([_timing(t / duration)[0] for t in trajectory.t])
    context = _Context(robot, path, frame, task, opts, trajectory, duration)
    deviation, angular, checked = context.verify()
    return CartesianPlan(
        path,
        trajectory.t,
        s_of,
        trajectory.q,
        deviation,
        angular,
        trajectory.metrics["sigma_min"],
        checked,
        opts.controller,
        trajectory,
    )


#: The rows of (v, ω) each task keeps (as :data:`kinframe.robot.TASKS`).
_ROWS = {
    "full": (0, 1, 2, 3, 4, 5),
    "position": (0, 1, 2),
    "planar": (0, 1),
    "planar_pose": (0, 1, 5),
}


def _check_start(  # noqa: PLR0913  the planning context, unpacked once
    robot: Robot, path: CartesianPath, q0: np.ndarray, frame: str, task: str, opts: PlanOptions
) -> None:
    position, angle = _errors(robot.fk(q0, frame), path.pose(0.0), task)
    if position > opts.tolerance or angle > opts.angular_tolerance:
        p = robot.fk(q0, frame)[:3, 3]
        raise CartesianPlanError(
            f"q0 puts {frame} at {np.round(p, 4).tolist()} m, {position:.4g} m / {angle:.3g} rad "
            "from the path's start: build the path from robot.fk(q0) or solve IK for its start"
        )


def _errors(T: np.ndarray, T_des: np.ndarray, task: str) -> tuple[float, float]:
    """Position [m] and orientation [rad] error of ``T`` from ``T_des`` on the task's rows."""
    n = 2 if task in ("planar", "planar_pose") else 3
    position = float(np.linalg.norm(T_des[:n, 3] - T[:n, 3]))
    if task == "full":
        return position, float(np.linalg.norm(pin.log3(T_des[:3, :3] @ T[:3, :3].T)))
    if task == "planar_pose":
        phi = math.atan2(T_des[1, 0], T_des[0, 0]) - math.atan2(T[1, 0], T[0, 0])
        return position, abs(math.remainder(phi, math.tau))
    return position, 0.0


@dataclass
class _Context:
    """The verification of one tracked path: dense FK, limits, singularities, collisions."""

    robot: Robot
    path: CartesianPath
    frame: str
    task: str
    opts: PlanOptions
    trajectory: Trajectory
    duration: float

    def s_at(self, t: float) -> float:
        return _timing(t / self.duration)[0]

    def verify(self) -> tuple[float, float, int]:
        """(deviation, angular deviation, samples) or raise the earliest :class:`PathRefused`."""
        found = [self._singularity(), self._limits(), self._collision()]
        deviation, angular, checked, first = self._dense()
        found.append(first)
        candidates = [f for f in found if f is not None]
        if candidates:
            raise min(candidates, key=lambda refusal: refusal.s)
        return deviation, angular, checked

    def refusal(self, reason: str, t: float, q: np.ndarray, detail: str) -> PathRefused:
        s = self.s_at(t)
        return PathRefused(reason, s, self.path.position(s), q, detail)

    def _singularity(self) -> PathRefused | None:
        if self.opts.controller in _ROBUST:
            return None  # bounded θ̇: the crossing is judged by the deviation it causes
        sigma = self.trajectory.metrics["sigma_min"]
        low = np.flatnonzero(sigma < self.opts.sigma_threshold)
        if low.size == 0:
            return None
        k = int(low[0])
        q, t = self.trajectory.q[k], float(self.trajectory.t[k])
        if not self._reachable(q, t):
            return self.refusal("unreachable", t, q, "the path leaves the workspace here")
        detail = f"σmin = {sigma[k]:.3g} < {self.opts.sigma_threshold:.3g}"
        return self.refusal("singularity", t, q, detail)

    def _limits(self) -> PathRefused | None:
        for q, t in zip(self.trajectory.q, self.trajectory.t, strict=True):
            violated = self.robot.limit_violations(q)
            if violated:
                return self.refusal("joint_limit", float(t), q, violated[0])
        return None

    def _collision(self) -> PathRefused | None:
        if self.opts.scene is None and not self.opts.self_collision:
            return None
        check = CollisionChecker(self.robot, self.opts.scene).check_waypoints(self.trajectory.q)
        if check.free or check.s is None or check.q is None:
            return None
        t = float(np.interp(check.s, np.arange(len(self.trajectory.t)), self.trajectory.t))
        contact = check.contact
        what = f"{contact.a} touches {contact.b}" if contact is not None else "contact"
        return self.refusal("collision", t, check.q, what)

    def _dense(self) -> tuple[float, float, int, PathRefused | None]:
        """Max FK deviations over ``density`` joint-interpolated samples per step."""
        qs, ts, m = self.trajectory.q, self.trajectory.t, self.opts.density
        model = self.robot.model
        worst, worst_angle, checked = 0.0, 0.0, 0
        first: PathRefused | None = None
        for k in range(len(ts)):
            for i in range(m if k + 1 < len(ts) else 1):
                f = i / m
                q = qs[k] if i == 0 else pin.interpolate(model, qs[k], qs[k + 1], f)
                t = float(ts[k] + f * (ts[k + 1] - ts[k])) if i else float(ts[k])
                T_des = self.path.pose(self.s_at(t))
                position, angle = _errors(self.robot.fk(q, self.frame), T_des, self.task)
                checked += 1
                worst, worst_angle = max(worst, position), max(worst_angle, angle)
                over = position > self.opts.tolerance or angle > self.opts.angular_tolerance
                if over and first is None:
                    first = self._deviation(q, t, position, angle)
        return worst, worst_angle, checked, first

    def _deviation(self, q: np.ndarray, t: float, position: float, angle: float) -> PathRefused:
        if not self._reachable(q, t):
            return self.refusal("unreachable", t, q, "the path leaves the workspace here")
        sigma = float(np.linalg.svd(self.robot.task_jacobian(q, self.frame, self.task))[1][-1])
        if sigma < self.opts.sigma_threshold:
            detail = f"σmin = {sigma:.3g} < {self.opts.sigma_threshold:.3g}, the tool strays"
            return self.refusal("singularity", t, q, detail)
        detail = (
            f"the tool is {position * 1e3:.3g} mm / {angle:.3g} rad off the path (tolerance "
            f"{self.opts.tolerance * 1e3:.3g} mm / {self.opts.angular_tolerance:.3g} rad)"
        )
        return self.refusal("deviation", t, q, detail)

    def _reachable(self, q: np.ndarray, t: float) -> bool:
        """Whether Gauss–Newton from ``q`` reaches the ideal pose at ``t`` within the limits."""
        goal = self.path.pose(self.s_at(t))
        held = HeldTask(self.robot, goal, self.frame, self.task)
        q_goal, error = held.project(q, tol=0.1 * self.opts.tolerance, max_iterations=50)
        return error <= self.opts.tolerance and self.robot.within_limits(q_goal)
