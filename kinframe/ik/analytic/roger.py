"""Roger-the-Crab (homework 8): depth from vergence, then "touch what you see".

The chapter asks for two maps. Φ ↦ X: two eyes on a known baseline pan to fixate one feature;
the feature is where the two gaze rays cross (:func:`eyes_to_point`). X ↦ Θ: a planar 2R arm
reaches it (:class:`RogerArmSolver`, the Figure 3.9 closed form on the arm's sub-chain). Both
read the geometry from the Pinocchio model: the eye centres and gaze axes (local +x) by FK of the
``left_eye`` / ``right_eye`` frames, the shoulder position and link lengths from the joint
placements. :func:`look_and_touch` chains the two.

Everything is in the world x–y plane; angles in radians, lengths in metres.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import replace

import numpy as np

from kinframe.exceptions import ConfigurationError, KinframeError
from kinframe.ik.analytic.base import TOL_POSITION, NoClosedFormError
from kinframe.ik.analytic.chain import planar_chain
from kinframe.ik.analytic.planar import PlanarSolver
from kinframe.ik.base import IKResult, Target
from kinframe.robot import Robot

__all__ = [
    "ARMS",
    "EYE_FRAMES",
    "RogerArmSolver",
    "VergenceError",
    "eyes_to_point",
    "look_and_touch",
    "point_to_eyes",
]

#: The eye frames, left then right (the order of ``eye_angles``).
EYE_FRAMES = ("left_eye", "right_eye")
#: Arm name → hand frame.
ARMS = {"left": "left_hand", "right": "right_hand"}
# Gaze rays closer than this to parallel (sine of the angle between them) do not triangulate.
_TOL_PARALLEL = 1e-9


class VergenceError(KinframeError):
    """The eyes do not fixate one point: parallel or diverging gaze rays, or a point no eye
    pan can look at.

    Attributes:
        eye_angles: the eye pan angles [rad], when the error is about them.
        point: the point [m], when the error is about it.
    """

    def __init__(self, message: str, eye_angles=None, point=None):
        self.eye_angles = None if eye_angles is None else np.asarray(eye_angles, dtype=float)
        self.point = None if point is None else np.asarray(point, dtype=float)
        super().__init__(message)


def _eye_indices(robot: Robot) -> np.ndarray:
    """Configuration indices of the left and right eye pan joints (the joint moving each eye)."""
    indices = []
    for frame in EYE_FRAMES:
        chain = planar_chain(robot, frame)
        if chain.structure != "R":
            raise NoClosedFormError(
                robot.name, frame, f"an eye must hang from one pan joint, found {chain.structure!r}"
            )
        indices.append(chain.joints[0].q_index)
    return np.array(indices, dtype=int)


def _check_eye_angles(eye_angles: Sequence[float] | np.ndarray) -> np.ndarray:
    angles = np.asarray(eye_angles, dtype=float).reshape(-1)
    if angles.shape != (2,) or not np.all(np.isfinite(angles)):
        raise ConfigurationError(
            f"eye_angles are the two pan angles [rad] (left, right), got {eye_angles!r}",
            expected=2,
            got=eye_angles,
        )
    return angles


def _gaze(robot: Robot, eye_angles: np.ndarray) -> list[tuple[np.ndarray, np.ndarray]]:
    """(centre, unit gaze direction) in the x–y plane of each eye, by Pinocchio FK."""
    q = robot.neutral()
    q[_eye_indices(robot)] = eye_angles
    rays = []
    for frame in EYE_FRAMES:
        T = robot.fk(q, frame)
        gaze = T[:2, 0] / np.linalg.norm(T[:2, 0])
        rays.append((T[:2, 3].copy(), gaze))
    return rays


def eyes_to_point(robot: Robot, eye_angles: Sequence[float] | np.ndarray) -> np.ndarray:
    """Φ ↦ X: the world x–y [m] of the feature both eyes fixate (vergence triangulation).

    Solves ``c_L + s g_L = c_R + t g_R`` for the two gaze rays (eye centre c, gaze g = the eye
    frame's local +x, from FK) and requires both ray lengths s, t to be positive.

    Args:
        robot: Roger (any model with ``left_eye`` / ``right_eye`` frames on pan joints).
        eye_angles: (left, right) pan angles [rad].

    Raises:
        VergenceError: the gaze rays are parallel, or they meet behind an eye (diverging).
    """
    angles = _check_eye_angles(eye_angles)
    (c_left, g_left), (c_right, g_right) = _gaze(robot, angles)
    # [g_L, −g_R] (s, t)ᵀ = c_R − c_L (Cramer's rule).
    det = -(g_left[0] * g_right[1] - g_left[1] * g_right[0])
    if abs(det) < _TOL_PARALLEL:
        raise VergenceError(
            f"the gaze rays are parallel at eye angles {angles.tolist()} rad: the eyes fixate no "
            f"point (verge them: the left eye must turn toward the right one)",
            eye_angles=angles,
        )
    rhs = c_right - c_left
    s = (-rhs[0] * g_right[1] + rhs[1] * g_right[0]) / det
    t = (g_left[0] * rhs[1] - g_left[1] * rhs[0]) / det
    if s <= 0 or t <= 0:
        raise VergenceError(
            f"the gaze rays diverge at eye angles {angles.tolist()} rad: they cross "
            f"{'behind' if min(s, t) < 0 else 'at'} the eyes, not in front",
            eye_angles=angles,
        )
    return c_left + s * g_left


def point_to_eyes(robot: Robot, point: Sequence[float] | np.ndarray) -> np.ndarray:
    """X ↦ Φ: the (left, right) eye pan angles [rad] that fixate a world point.

    Each eye turns about its pan joint until its gaze ray (local +x, from the eye frame's
    placement in the model) passes through the point; the angle is wrapped into the joint limits.

    Args:
        robot: Roger.
        point: world (x, y) or (x, y, z) [m]; z is ignored (Roger lives in the x–y plane).

    Raises:
        VergenceError: the point is at an eye, or an eye would have to turn past its limits
            (for instance to look behind the body).
    """
    p = np.asarray(point, dtype=float).reshape(-1)
    if p.shape not in ((2,), (3,)) or not np.all(np.isfinite(p)):
        raise KinframeError(f"a point is (x, y) or (x, y, z) [m], got {point!r}")
    p = p[:2]
    angles = []
    for frame in EYE_FRAMES:
        chain = planar_chain(robot, frame)
        (joint,), (pivot,), eye = chain.joints, chain.placements, chain.tool
        # In the joint frame the eye centre is o and the gaze g; the point, at distance ρ from
        # the pivot, must lie on the ray o + λ g (λ > 0): |o + λ g| = ρ.
        o = eye.xy
        g = np.array([math.cos(eye.angle), math.sin(eye.angle)])
        d = p - pivot.xy
        rho = math.hypot(d[0], d[1])
        b = float(o @ g)
        disc = b * b - float(o @ o) + rho * rho
        lam = -b + math.sqrt(max(disc, 0.0))
        if disc < 0 or lam <= TOL_POSITION:
            raise VergenceError(
                f"{frame} cannot fixate {p.tolist()}: the point is at the eye", point=p
            )
        v = o + lam * g
        theta = joint.sign * (math.atan2(d[1], d[0]) - math.atan2(v[1], v[0]) - pivot.angle)
        lo, hi = joint.lower, joint.upper
        theta -= math.tau * round((theta - 0.5 * (lo + hi)) / math.tau)
        if not lo - 1e-9 <= theta <= hi + 1e-9:
            raise VergenceError(
                f"{frame} cannot fixate {p.tolist()}: it would need {joint.name} = {theta:.6g} "
                f"rad, outside [{lo:.6g}, {hi:.6g}] (the point is behind the eye)",
                point=p,
            )
        angles.append(min(hi, max(lo, theta)))
    return np.array(angles)


class RogerArmSolver(PlanarSolver):
    """X ↦ Θ for one of Roger's arms: the Figure 3.9 closed form, both elbow branches.

    The arm's sub-chain (shoulder, elbow, hand) is read from the model: the shoulder position
    and the link lengths come from its joint placements. The eyes and the other arm keep their
    ``q_ref`` values in every solution.

    Args:
        robot: Roger.
        arm: ``"left"`` or ``"right"``.

    Raises:
        KinframeError: ``arm`` is not one of :data:`ARMS`.
        NoClosedFormError: the hand's chain is not a planar 2R.
    """

    def __init__(self, robot: Robot, arm: str = "left") -> None:
        if arm not in ARMS:
            raise KinframeError(f"unknown arm {arm!r}: Roger's arms are {', '.join(ARMS)}")
        super().__init__(robot, ARMS[arm])
        if self.structure != "RR":
            raise NoClosedFormError(
                robot.name, self.frame, f"an arm must be a planar 2R, found {self.structure!r}"
            )
        self.arm = arm

    def __repr__(self) -> str:
        return f"RogerArmSolver({self.robot.name!r}, arm={self.arm!r})"


def look_and_touch(
    robot: Robot,
    eye_angles: Sequence[float] | np.ndarray,
    arm: str = "left",
    q_ref: np.ndarray | None = None,
) -> IKResult:
    """Look at a feature, then touch it: Φ ↦ X ↦ Θ in one call.

    Args:
        robot: Roger.
        eye_angles: (left, right) pan angles [rad] fixating the feature.
        arm: the arm that touches (``"left"`` or ``"right"``).
        q_ref: reference configuration: the other arm's joints and the order of the solutions
            (neutral if ``None``).

    Returns:
        The arm's :class:`IKResult`, whose solutions are full configurations with the eye joints
        at ``eye_angles``; ``details["point"]`` is the fixated point (x, y) [m].

    Raises:
        VergenceError: the eyes fixate no point (parallel or diverging gaze).
        ConfigurationError: ``eye_angles`` are outside the eye joints' limits.
    """
    angles = _check_eye_angles(eye_angles)
    point = eyes_to_point(robot, angles)
    solver = RogerArmSolver(robot, arm)
    q = robot.neutral() if q_ref is None else robot.check_q(q_ref)
    for frame, angle in zip(EYE_FRAMES, angles, strict=True):
        joint = planar_chain(robot, frame).joints[0]
        if not joint.lower - 1e-9 <= angle <= joint.upper + 1e-9:
            raise ConfigurationError(
                f"{joint.name} = {angle:.6g} rad is outside its limits "
                f"[{joint.lower:.6g}, {joint.upper:.6g}]",
                got=angles.tolist(),
            )
        q[joint.q_index] = angle
    result = solver.solve(Target(np.append(point, solver.chain.height)), q_ref=q)
    return replace(result, details={**result.details, "point": point, "eye_angles": angles})
