"""Cartesian paths of the tool: straight lines and circular arcs, with orientation held or slerped.

A :class:`CartesianPath` gives the tool pose (4×4, world frame, metres) for each path parameter
s ∈ [0, 1]; :func:`kinframe.motion.cartesian.plan_cartesian` times it and turns it into joint
motion. The orientation is held or interpolated on SO(3): R(s) = R₀ exp(s log(R₀ᵀR₁)), the
constant-rate rotation from the start to the end rotation (slerp).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pinocchio as pin

from kinframe.exceptions import KinframeError

__all__ = ["CartesianPath", "CartesianPlanError", "arc", "arc_through", "line"]


class CartesianPlanError(KinframeError):
    """A Cartesian path or its planning options are invalid (bad pose, speed, controller…)."""


def _as_pose(pose: Any, name: str) -> np.ndarray:
    """A 4×4 world pose from a 4×4 array, a ``pin.SE3`` or a position (3,) (rotation I)."""
    if isinstance(pose, pin.SE3):
        return np.array(pose.homogeneous)
    arr = np.asarray(pose, dtype=float)
    if arr.shape == (3,):
        T = np.eye(4)
        T[:3, 3] = arr
        arr = T
    if arr.shape != (4, 4) or not np.all(np.isfinite(arr)):
        raise CartesianPlanError(f"{name} must be a 4×4 world pose, a pin.SE3 or a point (3,)")
    return arr


@dataclass(frozen=True)
class CartesianPath:
    """A tool path: position along a line or a circular arc, orientation held or slerped.

    Build one with :func:`line`, :func:`arc` or :func:`arc_through`.

    Attributes:
        start: the start pose (4×4, world) [m].
        kind: ``"line"`` or ``"arc"``.
        end_position: the line's end point (3,) [m] (lines).
        centre: the arc's centre (3,) [m] (arcs).
        axis: the arc's unit rotation axis (3,) (arcs; right hand).
        angle: the arc's swept angle [rad] (arcs).
        rotation: log(R₀ᵀR₁), the tool rotation from start to end in the tool frame [rad]
            (zero: orientation held).
    """

    start: np.ndarray
    kind: str
    end_position: np.ndarray = field(default_factory=lambda: np.zeros(3))
    centre: np.ndarray = field(default_factory=lambda: np.zeros(3))
    axis: np.ndarray = field(default_factory=lambda: np.array([0.0, 0.0, 1.0]))
    angle: float = 0.0
    rotation: np.ndarray = field(default_factory=lambda: np.zeros(3))

    @property
    def length(self) -> float:
        """Length of the position path [m]."""
        if self.kind == "line":
            return float(np.linalg.norm(self.end_position - self.start[:3, 3]))
        radius = np.linalg.norm(np.cross(self.axis, self.start[:3, 3] - self.centre))
        return float(radius * abs(self.angle))

    @property
    def turn(self) -> float:
        """The angle the tool turns through from start to end [rad]."""
        return float(np.linalg.norm(self.rotation))

    def position(self, s: float) -> np.ndarray:
        """Tool position (3,) [m, world] at s ∈ [0, 1]."""
        p0 = self.start[:3, 3]
        if self.kind == "line":
            return p0 + s * (self.end_position - p0)
        return self.centre + pin.exp3(self.axis * (s * self.angle)) @ (p0 - self.centre)

    def tangent(self, s: float) -> np.ndarray:
        """dp/ds (3,) [m]."""
        if self.kind == "line":
            return self.end_position - self.start[:3, 3]
        return self.angle * np.cross(self.axis, self.position(s) - self.centre)

    def pose(self, s: float) -> np.ndarray:
        """Tool pose (4×4, world) at s ∈ [0, 1]."""
        T = np.eye(4)
        T[:3, :3] = self.start[:3, :3] @ pin.exp3(s * self.rotation)
        T[:3, 3] = self.position(s)
        return T

    def angular_velocity(self, s: float) -> np.ndarray:
        """dω/ds (3,) [rad], world axes: the slerp turns at the constant rate R(s) log(R₀ᵀR₁)."""
        return self.start[:3, :3] @ self.rotation


def line(start: Any, end: Any, *, orientation: str = "slerp") -> CartesianPath:
    """A straight line of the tool from the ``start`` pose to the ``end`` pose.

    Args:
        start, end: 4×4 world poses, ``pin.SE3`` or points (3,) [m].
        orientation: ``"slerp"`` (interpolate from the start to the end rotation on SO(3)) or
            ``"hold"`` (keep the start rotation; the end rotation is ignored).
    """
    T0, T1 = _as_pose(start, "start"), _as_pose(end, "end")
    return CartesianPath(
        T0, "line", end_position=T1[:3, 3].copy(), rotation=_turn(T0, T1, orientation)
    )


def arc(  # noqa: PLR0913  the circle (start, centre, axis, angle) and its orientation options
    start: Any,
    centre: Any,
    axis: Any,
    angle: float,
    *,
    orientation: str = "hold",
    end_rotation: Any = None,
) -> CartesianPath:
    """A circular arc of the tool: ``start`` turned by ``angle`` about ``axis`` through ``centre``.

    Args:
        start: the start pose (4×4, ``pin.SE3`` or a point (3,)) [m].
        centre: a point (3,) on the circle's axis [m, world].
        axis: the axis direction (3,) (normalised here; right-hand rule for ``angle``).
        angle: the swept angle [rad] (≠ 0).
        orientation: ``"hold"`` (start rotation kept), ``"follow"`` (the tool turns with the
            arc) or ``"slerp"`` (to ``end_rotation``, a 3×3 world rotation).
    """
    T0 = _as_pose(start, "start")
    c = np.asarray(centre, dtype=float).reshape(-1)
    a = np.asarray(axis, dtype=float).reshape(-1)
    if c.shape != (3,) or a.shape != (3,) or not np.all(np.isfinite(np.r_[c, a])):
        raise CartesianPlanError("an arc's centre and axis are 3 finite numbers each")
    norm = float(np.linalg.norm(a))
    if norm < 1e-12 or not math.isfinite(angle) or angle == 0.0:
        raise CartesianPlanError("an arc needs a non-zero axis and a non-zero finite angle [rad]")
    a = a / norm
    if np.linalg.norm(np.cross(a, T0[:3, 3] - c)) < 1e-9:
        raise CartesianPlanError("the arc's start lies on its axis: its radius is zero")
    T1 = T0.copy()
    if orientation == "follow":
        T1[:3, :3] = pin.exp3(a * angle) @ T0[:3, :3]
        orientation = "slerp"
    elif orientation == "slerp":
        if end_rotation is None:
            raise CartesianPlanError("orientation='slerp' on an arc needs end_rotation (3×3)")
        T1[:3, :3] = np.asarray(end_rotation, dtype=float)
    return CartesianPath(
        T0, "arc", centre=c, axis=a, angle=float(angle), rotation=_turn(T0, T1, orientation)
    )


def arc_through(start: Any, via: Any, end: Any, *, orientation: str = "hold") -> CartesianPath:
    """The circular arc from ``start`` through the point ``via`` to the point ``end`` [m].

    ``orientation`` is ``"hold"`` or ``"slerp"`` (to ``end``'s rotation when it is a pose).
    """
    T0, Tv, T1 = _as_pose(start, "start"), _as_pose(via, "via"), _as_pose(end, "end")
    a, b, c = T0[:3, 3], Tv[:3, 3], T1[:3, 3]
    u, v = b - a, c - a
    n = np.cross(u, v)
    if np.linalg.norm(n) < 1e-9 * max(np.linalg.norm(u) * np.linalg.norm(v), 1e-12):
        raise CartesianPlanError("arc_through needs three points not on one line")
    # Circumcentre of the triangle a, b, c.
    centre = a + (np.dot(u, u) * np.cross(v, n) + np.dot(v, v) * np.cross(n, u)) / (2 * n @ n)
    axis = n / np.linalg.norm(n)

    def swept(p: np.ndarray) -> float:
        r0, r = a - centre, p - centre
        return math.atan2(float(axis @ np.cross(r0, r)), float(r0 @ r)) % math.tau

    end_rotation = T1[:3, :3] if orientation == "slerp" else None
    return arc(T0, centre, axis, swept(c), orientation=orientation, end_rotation=end_rotation)


def _turn(T0: np.ndarray, T1: np.ndarray, orientation: str) -> np.ndarray:
    if orientation == "hold":
        return np.zeros(3)
    if orientation != "slerp":
        raise CartesianPlanError(f"orientation must be 'hold' or 'slerp', got {orientation!r}")
    return np.array(pin.log3(T0[:3, :3].T @ T1[:3, :3]))
