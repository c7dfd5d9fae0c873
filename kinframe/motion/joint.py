"""Joint trajectories through waypoints, within per-joint velocity, acceleration and jerk limits.

:func:`joint_trajectory` turns a list of waypoints (joint values, rad or m) into a
:class:`JointTrajectory` that starts and finishes at rest, in which every joint starts and
finishes together, and whose velocity and acceleration (and jerk, when limited) never exceed the
limits. Two well-kept libraries do the work; kinframe only validates, chooses and checks:

* **toppra** (``method="toppra"``, time-optimal path parameterisation): a cubic spline
  (``toppra.SplineInterpolator``, clamped ends) through the waypoints, parametrised by the
  cumulative chord length, is timed as fast as the velocity and acceleration limits allow. The
  arm flows through the inner waypoints without stopping. toppra does not bound jerk.
* **ruckig** (``method="ruckig"``, time-synchronised jerk-limited motion): each pair of
  consecutive waypoints is a rest-to-rest segment computed offline by ``Ruckig.calculate`` with
  phase synchronisation, so every joint of a segment starts and stops together on the straight
  joint-space line (which keeps it inside the joint box). It stops at every waypoint and bounds
  jerk. (Ruckig's Community Version computes paths through intermediate waypoints only through
  a cloud API; kinframe never uses that path: it chains segments instead.)
* ``method="auto"``: ruckig when a jerk limit is given or there are only two distinct waypoints
  (the straight, time-optimal point-to-point move), toppra otherwise; if the toppra spline
  would leave the joint limits between waypoints, ruckig's straight segments are used.

Limits: velocity from the URDF (``robot.model.velocityLimit``) unless ``max_velocity`` is given;
URDFs carry no acceleration limit, so ``max_acceleration`` is required (a scalar applies to every
joint). After planning, the trajectory is sampled densely (at least 2,000 samples and 1 kHz) and,
if a discretised solution (toppra's grid) exceeds a limit between its grid points, time is
stretched uniformly by the smallest factor that brings it back within the limits.
"""

from __future__ import annotations

import importlib.util
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np

from kinframe.exceptions import ConfigurationError, KinframeError, MissingExtraError
from kinframe.robot import Robot
from kinframe.trajectory import Trajectory

__all__ = ["JointLimits", "JointTrajectory", "JointTrajectoryError", "joint_trajectory"]

METHODS = ("auto", "toppra", "ruckig")
_DENSE_MIN = 2000  # samples of the limit check and of the peak velocities
_DENSE_RATE = 1000.0  # [Hz], the same check's minimum rate

# (t) -> (q, qd, qdd), each (N, n) for times t (N,)
Evaluator = Callable[[np.ndarray], tuple[np.ndarray, np.ndarray, np.ndarray]]


class JointTrajectoryError(KinframeError):
    """Waypoints or limits a joint trajectory cannot be planned from."""


@dataclass(frozen=True)
class JointLimits:
    """Per-joint limits of a joint trajectory (each (n,), positive; ``jerk`` None = unbounded).

    Attributes:
        velocity: [rad/s or m/s].
        acceleration: [rad/s² or m/s²].
        jerk: [rad/s³ or m/s³], or None.
    """

    velocity: np.ndarray
    acceleration: np.ndarray
    jerk: np.ndarray | None = None


@dataclass(frozen=True)
class JointTrajectory:
    """A timed joint motion from rest to rest through waypoints (joint values, rad or m).

    The definition is continuous in time: :meth:`at` evaluates it anywhere in ``[0, duration]``
    and :meth:`sample` at any rate.

    Attributes:
        joint_names: one name per joint value.
        waypoints: the waypoints (W, n).
        waypoint_times: when the motion passes each waypoint (W,) [s].
        duration: [s].
        peak_velocity: max |q̇| of each joint over the motion (n,) [rad/s or m/s], from a dense
            sampling (at least 2,000 samples and 1 kHz).
        limits: the limits it was planned within.
        method: ``"toppra"`` or ``"ruckig"``.
        robot_name: the robot's name.
    """

    joint_names: tuple[str, ...]
    waypoints: np.ndarray
    waypoint_times: np.ndarray
    duration: float
    peak_velocity: np.ndarray
    limits: JointLimits
    method: str
    robot_name: str = ""
    _evaluate: Evaluator = field(repr=False, compare=False, default=None)  # type: ignore[assignment]

    def at(self, t: float | np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(q, q̇, q̈) at time(s) ``t`` [s], clamped to ``[0, duration]``: (n,) each for a scalar,
        (N, n) each for an array."""
        ts = np.atleast_1d(np.asarray(t, dtype=float))
        q, qd, qdd = self._evaluate(np.clip(ts, 0.0, self.duration))
        if np.ndim(t) == 0:
            return q[0], qd[0], qdd[0]
        return q, qd, qdd

    def times(self, rate_hz: float) -> np.ndarray:
        """Sample times at ``rate_hz`` from 0, ending exactly at ``duration`` [s]."""
        if not (math.isfinite(rate_hz) and rate_hz > 0):
            raise JointTrajectoryError(f"sampling rate must be positive, got {rate_hz} Hz")
        t = np.arange(0.0, self.duration, 1.0 / rate_hz)
        return np.append(t, self.duration) if self.duration > 0 else np.zeros(1)

    def sample(self, rate_hz: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(t (N,), q, q̇, q̈ (N, n)) at ``rate_hz`` [Hz]; the last sample is at ``duration``."""
        t = self.times(rate_hz)
        return (t, *self._evaluate(t))

    def to_trajectory(
        self, robot: Robot, rate_hz: float = 100.0, frame: str | None = None
    ) -> Trajectory:
        """The motion as a :class:`kinframe.trajectory.Trajectory` (``save`` it to an ``.npz``
        that ``kinframe view ROBOT --trajectory FILE.npz`` plays). ``x`` and ``x_des`` are both
        the world position of ``frame`` (default: the robot's tool frame) [m]; metric
        ``"joint_speed"`` is ‖q̇‖."""
        t, q, qd, _ = self.sample(rate_hz)
        Q = np.array([robot.q_from_values(row) for row in q]).reshape(len(t), robot.nq)
        x = np.array([robot.position(row, frame) for row in Q])
        return Trajectory(
            t=t,
            q=Q,
            x=x,
            x_des=x,
            metrics={"joint_speed": np.linalg.norm(qd, axis=1)},
            robot_name=robot.name,
            frame=frame or robot.default_frame,
            task="position",
        )


def joint_trajectory(  # noqa: PLR0913  the limits are independent keyword options
    robot: Robot,
    waypoints: Sequence[Sequence[float]] | np.ndarray,
    *,
    max_velocity: float | Sequence[float] | np.ndarray | None = None,
    max_acceleration: float | Sequence[float] | np.ndarray | None = None,
    max_jerk: float | Sequence[float] | np.ndarray | None = None,
    method: str = "auto",
) -> JointTrajectory:
    """Plan a synchronised rest-to-rest motion through ``waypoints`` (see the module docstring).

    Args:
        robot: the robot (its joint values must be its configuration: no continuous joint or
            floating base).
        waypoints: (W, n) joint values [rad or m], W ≥ 1, each within the joint limits.
        max_velocity: per-joint (n,) or one value [rad/s, m/s]; default the URDF's limits.
        max_acceleration: per-joint (n,) or one value [rad/s², m/s²]; required.
        max_jerk: per-joint (n,) or one value [rad/s³, m/s³]; None = unbounded (ruckig only).
        method: ``"auto"``, ``"toppra"`` or ``"ruckig"``.

    Raises:
        ConfigurationError: a waypoint of the wrong size or not finite.
        JointTrajectoryError: a waypoint outside the joint limits, a missing or non-positive
            limit, an unknown method, jerk with toppra, or a planner failure.
    """
    if method not in METHODS:
        raise JointTrajectoryError(f"unknown method {method!r}: use one of {', '.join(METHODS)}")
    W = _check_waypoints(robot, waypoints)
    limits = _resolve_limits(robot, max_velocity, max_acceleration, max_jerk)
    distinct = _distinct(W)
    if method == "toppra" and limits.jerk is not None:
        raise JointTrajectoryError("toppra does not bound jerk: use method='ruckig' for max_jerk")
    if method == "toppra" and len(distinct) < 2:
        raise JointTrajectoryError("toppra needs two distinct waypoints: use method='ruckig'")
    plan = None
    if method == "toppra" or (method == "auto" and limits.jerk is None and len(distinct) >= 3):
        plan = _plan_toppra(W, distinct, limits, robot.lower, robot.upper)
        if plan is None and method == "toppra":
            raise JointTrajectoryError(
                "the toppra spline through these waypoints leaves the joint limits between "
                "them: add waypoints or use method='ruckig' (straight segments)"
            )
    if plan is None:
        plan = _plan_ruckig(W, limits)
    evaluate, times, duration, used = plan
    evaluate, times, duration, peak = _within_limits(evaluate, times, duration, limits)
    return JointTrajectory(
        joint_names=tuple(robot.value_names),
        waypoints=_readonly(W),
        waypoint_times=_readonly(times),
        duration=float(duration),
        peak_velocity=_readonly(peak),
        limits=limits,
        method=used,
        robot_name=robot.name,
        _evaluate=evaluate,
    )


# -- validation --------------------------------------------------------------------------------
def _check_waypoints(robot: Robot, waypoints: object) -> np.ndarray:
    if not robot.joint_space.identity:
        raise JointTrajectoryError(
            f"{robot.name} has continuous joints or a floating base: joint trajectories need "
            "joint values that are its configuration (lock or remove those joints)"
        )
    try:
        flat = np.asarray(waypoints, dtype=float)
        single = flat.ndim == 1 and flat.size > 0
    except (TypeError, ValueError):  # ragged rows: each is checked (and named) below
        single = False
    rows = [waypoints] if single else list(waypoints)  # type: ignore[call-overload]
    if not rows:
        raise JointTrajectoryError("no waypoints: give at least one (two for a motion)")
    W = np.empty((len(rows), robot.nq))
    names = robot.value_names
    for i, row in enumerate(rows):
        try:
            W[i] = robot.check_q(row)
        except ConfigurationError as exc:
            raise ConfigurationError(f"waypoint {i}: {exc}", exc.expected, exc.got) from None
        bad = robot.limit_violations(W[i])
        if bad:
            raise JointTrajectoryError(
                f"waypoint {i} is outside the joint limits: {'; '.join(bad)}"
                f" (joints: {', '.join(names)})"
            )
    return W


def _resolve_limits(
    robot: Robot, velocity: object, acceleration: object, jerk: object
) -> JointLimits:
    if acceleration is None:
        raise JointTrajectoryError(
            "no acceleration limit: URDFs carry none, give max_acceleration= (one value or one "
            "per joint, rad/s² or m/s²; on the command line --max-acceleration)"
        )
    v = _limit(robot, robot.velocity_limit if velocity is None else velocity, "velocity")
    a = _limit(robot, acceleration, "acceleration")
    j = None if jerk is None else _limit(robot, jerk, "jerk")
    return JointLimits(velocity=v, acceleration=a, jerk=j)


def _limit(robot: Robot, value: object, what: str) -> np.ndarray:
    names = robot.value_names
    arr = np.asarray(value, dtype=float)
    if arr.ndim == 0:
        arr = np.full(len(names), float(arr))
    if arr.shape != (len(names),):
        raise JointTrajectoryError(
            f"max {what} needs one value or {len(names)} ({', '.join(names)}), got shape "
            f"{arr.shape}"
        )
    bad = [f"{n}={x:g}" for n, x in zip(names, arr, strict=True) if not (np.isfinite(x) and x > 0)]
    if bad:
        source = " (from the URDF: give max_velocity=)" if what == "velocity" else ""
        raise JointTrajectoryError(
            f"max {what} must be positive and finite for every joint: {', '.join(bad)}{source}"
        )
    return _readonly(arr)


def _distinct(W: np.ndarray) -> np.ndarray:
    """Indices of the waypoints that differ from their predecessor (the first always counts)."""
    keep = np.ones(len(W), dtype=bool)
    keep[1:] = np.any(np.abs(np.diff(W, axis=0)) > 1e-12, axis=1)
    return np.flatnonzero(keep)


# -- the planners: (evaluate, waypoint times, duration, method) -------------------------------
Plan = tuple[Evaluator, np.ndarray, float, str]


def _require(module: str) -> None:
    """A one-line :class:`MissingExtraError` naming the ``motion`` extra if ``module`` is
    missing (a plain ``pip install kinframe`` has neither library)."""
    if importlib.util.find_spec(module) is None:
        raise MissingExtraError(module, "motion")


def _plan_toppra(
    W: np.ndarray, distinct: np.ndarray, limits: JointLimits, lower: np.ndarray, upper: np.ndarray
) -> Plan | None:
    """toppra on a clamped cubic spline through the distinct waypoints; None if the spline
    leaves the joint limits."""
    _require("toppra")
    import toppra
    import toppra.algorithm
    import toppra.constraint as tc

    toppra.setup_logging("WARNING")
    knots = W[distinct]
    # Chord length scaled by the velocity limits: the path parameter is ~ time at full speed,
    # so no joint's spline segment is squeezed by a fast joint's long one.
    steps = np.linalg.norm(np.diff(knots, axis=0) / limits.velocity, axis=1)
    s = np.concatenate([[0.0], np.cumsum(steps)])
    path = toppra.SplineInterpolator(s, knots, bc_type="clamped")
    grid = np.unique(np.concatenate([np.linspace(0.0, s[-1], 40 * len(s) + 200), s]))
    q_grid = path(np.linspace(0.0, s[-1], 20 * len(grid)))
    if np.any(q_grid < lower - 1e-9) or np.any(q_grid > upper + 1e-9):
        return None
    vel = tc.JointVelocityConstraint(np.column_stack([-limits.velocity, limits.velocity]))
    acc = tc.JointAccelerationConstraint(
        np.column_stack([-limits.acceleration, limits.acceleration]),
        discretization_scheme=tc.DiscretizationType.Interpolation,
    )
    algo = toppra.algorithm.TOPPRA(
        [vel, acc], path, gridpoints=grid, parametrizer="ParametrizeConstAccel"
    )
    timed = algo.compute_trajectory(0.0, 0.0)
    if timed is None:
        raise JointTrajectoryError(
            f"toppra could not time the path (return code {algo.problem_data.return_code}): "
            "try method='ruckig'"
        )
    # The time of each grid point, as ParametrizeConstAccel integrates it (ds / mean speed).
    sd = np.asarray(algo.problem_data.sd_vec)
    t_grid = np.concatenate([[0.0], np.cumsum(2 * np.diff(grid) / (sd[:-1] + sd[1:]))])
    t_knot = t_grid[np.searchsorted(grid, s)]
    # Repeated waypoints take the time of the distinct one before them.
    times = t_knot[np.searchsorted(distinct, np.arange(len(W)), side="right") - 1]
    duration = float(timed.duration)

    def evaluate(t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        t = np.minimum(np.asarray(t, dtype=float), duration)
        return timed(t, 0), timed(t, 1), timed(t, 2)

    return evaluate, times, duration, "toppra"


def _plan_ruckig(W: np.ndarray, limits: JointLimits) -> Plan:
    """One phase-synchronised rest-to-rest ruckig segment per pair of consecutive waypoints."""
    _require("ruckig")
    import ruckig

    n = W.shape[1]
    otg = ruckig.Ruckig(n)  # no control period: offline calculation only
    segments = []
    for i in range(len(W) - 1):
        inp = ruckig.InputParameter(n)
        inp.current_position, inp.target_position = W[i].tolist(), W[i + 1].tolist()
        inp.current_velocity = inp.current_acceleration = [0.0] * n
        inp.target_velocity = inp.target_acceleration = [0.0] * n
        inp.max_velocity = limits.velocity.tolist()
        inp.max_acceleration = limits.acceleration.tolist()
        inp.max_jerk = [math.inf] * n if limits.jerk is None else limits.jerk.tolist()
        inp.synchronization = ruckig.Synchronization.Phase
        segment = ruckig.Trajectory(n)
        result = otg.calculate(inp, segment)
        if result not in (ruckig.Result.Working, ruckig.Result.Finished):
            raise JointTrajectoryError(f"ruckig failed between waypoints {i} and {i + 1}: {result}")
        segments.append(segment)
    durations = np.array([seg.duration for seg in segments])
    times = np.concatenate([[0.0], np.cumsum(durations)])
    last = W[-1]

    def evaluate(t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        t = np.asarray(t, dtype=float)
        out = np.zeros((3, len(t), n))
        out[0] = last  # at and after the end (and for a single waypoint): at rest on the last
        index = np.searchsorted(times, t, side="right") - 1
        for k, (ti, i) in enumerate(zip(t, index, strict=True)):
            if i < len(segments):
                out[:, k] = segments[i].at_time(ti - times[i])
        return out[0], out[1], out[2]

    return evaluate, times, float(times[-1]), "ruckig"


# -- the dense check ---------------------------------------------------------------------------
def _dense_times(duration: float, extra: np.ndarray) -> np.ndarray:
    n = max(_DENSE_MIN, math.ceil(duration * _DENSE_RATE) + 1)
    return np.unique(np.concatenate([np.linspace(0.0, duration, n), extra]))


def _within_limits(
    evaluate: Evaluator, times: np.ndarray, duration: float, limits: JointLimits
) -> tuple[Evaluator, np.ndarray, float, np.ndarray]:
    """Stretch time uniformly (q(t/k)) if the dense samples exceed the velocity or acceleration
    limits: q̇ scales by 1/k, q̈ by 1/k², q⃛ by 1/k³, so k = max(ratio_v, √ratio_a). Returns
    the (stretched) evaluator, waypoint times, duration and the peak |q̇| of each joint."""
    if duration <= 0:
        return evaluate, times, duration, np.zeros(len(limits.velocity))
    _, qd, qdd = evaluate(_dense_times(duration, times))
    peak = np.abs(qd).max(axis=0)
    ratio_v = float(np.max(peak / limits.velocity))
    ratio_a = float(np.max(np.abs(qdd) / limits.acceleration))
    k = max(ratio_v, math.sqrt(ratio_a))
    if k <= 1.0:
        return evaluate, times, duration, peak
    k *= 1.0 + 1e-9

    def stretched(t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        q, qd, qdd = evaluate(np.asarray(t) / k)
        return q, qd / k, qdd / k**2

    return stretched, times * k, duration * k, peak / k


def _readonly(a: np.ndarray) -> np.ndarray:
    arr = np.array(a, dtype=float)
    arr.setflags(write=False)
    return arr
