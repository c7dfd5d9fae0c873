"""The Rhino XR gripper's pitch and roll: the goals that give them, and the rotations they mean.

:func:`rhino_target` builds a goal from the tool point and the gripper pitch and roll; the
functions below turn pitch and roll into a tool rotation and back, and find the nearest rotation a
5-DOF arm can reach. The angles are defined in :mod:`kinframe.ik.analytic.rhino`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from kinframe.exceptions import KinframeError
from kinframe.ik.base import Target

__all__ = [
    "RhinoTarget",
    "cross",
    "nearest_reachable_rotation",
    "pitch_roll_of",
    "pitch_roll_rotation",
    "rhino_target",
    "rotation_angle",
    "wrapped",
]

_Z = np.array([0.0, 0.0, 1.0])


@dataclass(frozen=True)
class RhinoTarget(Target):
    """A Rhino XR goal: the tool point, and the gripper pitch and roll (:func:`rhino_target`).

    Attributes:
        pitch: the gripper pitch [rad], or ``None``: a position goal of a 5-DOF arm then has
            infinitely many solutions (the solver samples the pitches).
        roll: the gripper roll [rad] about the approach axis, or ``None``: the wrist roll keeps
            its ``q_ref`` value.

    Raises:
        KinframeError: ``pitch`` or ``roll`` is not a finite number, or a ``rotation`` is given
            as well (a rotation and the pitch/roll both set the orientation).
    """

    pitch: float | None = None
    roll: float | None = None

    def __post_init__(self) -> None:
        super().__post_init__()
        for name in ("pitch", "roll"):
            value = getattr(self, name)
            if value is None:
                continue
            try:
                angle = float(value)
            except (TypeError, ValueError):
                raise KinframeError(
                    f"rhino_target: {name} is an angle [rad], got {value!r}"
                ) from None
            if not math.isfinite(angle):
                raise KinframeError(f"rhino_target: {name} must be finite [rad], got {angle}")
            object.__setattr__(self, name, angle)
        if self.rotation is not None and (self.pitch is not None or self.roll is not None):
            raise KinframeError(
                "a Rhino XR goal gives its orientation either as a rotation or as the gripper "
                "pitch/roll, not both"
            )

    @property
    def has_orientation(self) -> bool:
        return self.rotation is not None or self.pitch is not None


def rhino_target(
    position: Sequence[float] | np.ndarray, pitch: float | None = None, roll: float | None = None
) -> RhinoTarget:
    """A Rhino XR goal: the tool point ``position`` [m] (world frame) with the gripper ``pitch``
    and ``roll`` [rad] (:mod:`kinframe.ik.analytic.rhino`).

    Without ``pitch`` the goal leaves the pitch free (infinitely many solutions, a sampled
    family); without ``roll`` the wrist roll keeps its ``q_ref`` value.
    """
    return RhinoTarget(np.asarray(position, dtype=float), pitch=pitch, roll=roll)


def cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The cross product of two 3-vectors (np.cross has a large fixed cost on 3-vectors)."""
    return np.array(
        [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
    )


def pitch_roll_rotation(u: np.ndarray, pitch: float, roll: float) -> np.ndarray:
    """The tool rotation (3×3, waist-base frame) of a gripper pitch and roll [rad].

    Args:
        u: horizontal unit vector from the waist axis toward the tool, shape (2,) or (3,).
        pitch, roll: as defined in :mod:`kinframe.ik.analytic.rhino`.
    """
    u3 = np.array([u[0], u[1], 0.0])
    a = math.cos(pitch) * u3 - math.sin(pitch) * _Z
    x_ref = math.sin(pitch) * u3 + math.cos(pitch) * _Z
    y_ref = cross(a, x_ref)
    x = math.cos(roll) * x_ref + math.sin(roll) * y_ref
    return np.column_stack((x, cross(a, x), a))


def wrapped(angle: float | None) -> float | None:
    """``angle`` [rad] wrapped into [−π, π]; unchanged when it already is (or is ``None``)."""
    if angle is None or -math.pi <= angle <= math.pi:
        return angle
    # sin and cos reduce their argument exactly (θ − 2πk in floats does not, for huge θ).
    return math.atan2(math.sin(angle), math.cos(angle))


def rotation_angle(R_a: np.ndarray, R_b: np.ndarray) -> float:
    """Angle [rad] of the rotation between two rotation matrices (robust near 0 and π)."""
    # atan2 of the sine and cosine parts, unlike acos((trace − 1) / 2), keeps its precision.
    D = R_a.T @ R_b
    sine = 0.5 * math.sqrt(
        (D[2, 1] - D[1, 2]) ** 2 + (D[0, 2] - D[2, 0]) ** 2 + (D[1, 0] - D[0, 1]) ** 2
    )
    return math.atan2(sine, 0.5 * (D[0, 0] + D[1, 1] + D[2, 2] - 1.0))


def pitch_roll_of(R: np.ndarray, u: np.ndarray) -> tuple[float, float]:
    """The gripper (pitch, roll) [rad] of the tool rotation ``R`` (3×3, waist-base frame), with
    ``u`` as in :func:`pitch_roll_rotation` (the inverse of that function)."""
    u3 = np.array([u[0], u[1], 0.0])
    a = R[:, 2]
    pitch = math.atan2(-a[2], float(a @ u3))
    x_ref = math.sin(pitch) * u3 + math.cos(pitch) * _Z
    y_ref = cross(a, x_ref)
    return pitch, math.atan2(float(R[:, 0] @ y_ref), float(R[:, 0] @ x_ref))


def nearest_reachable_rotation(R: np.ndarray, u: np.ndarray) -> tuple[np.ndarray, float]:
    """The rotation nearest to ``R`` whose approach axis (z) lies in the vertical plane of ``u``.

    A 5-DOF arm reaches exactly the rotations whose approach axis a is perpendicular to the
    plane normal n = z × u. Turning a by δ moves it by at most δ, so the nearest such rotation
    (in rotation angle) tilts a straight onto its projection on the plane, about a × n: the
    residual is δ = asin|a · n|. When a is along n every direction of the plane is as near; the
    rotation by π/2 about u is chosen.

    Args:
        R: goal rotation (3×3) in the waist-base frame.
        u: horizontal unit vector spanning the plane with z, shape (2,) or (3,).

    Returns:
        ``(R_nearest, residual)`` with the residual angle [rad].
    """
    u3 = np.array([u[0], u[1], 0.0])
    n = cross(_Z, u3)
    a = R[:, 2]
    s = float(a @ n)
    residual = math.asin(min(1.0, abs(s)))
    projected = a - s * n
    norm = float(np.linalg.norm(projected))
    if norm < 1e-12:
        return pin.exp3(u3 * (math.pi / 2)) @ R, residual
    axis = cross(a, projected / norm)
    if np.linalg.norm(axis) < 1e-15:
        return R.copy(), residual
    return pin.exp3(axis / np.linalg.norm(axis) * residual) @ R, residual
