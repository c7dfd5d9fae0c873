"""The one interface every IK solver shares: a :class:`Target` in, an :class:`IKResult` out.

Analytic solvers (closed forms of the chapter's robots) and numeric solvers (Jacobian iterations
for any URDF) live side by side behind :func:`kinframe.ik.solve_ik`.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin

from kinframe.exceptions import KinframeError

__all__ = ["REASONS", "IKResult", "Target"]

#: Why a solver returned no solution.
REASONS = (
    "out of reach",
    "outside joint limits",
    "singular: infinitely many",
    "orientation not reachable",
    "did not converge",
)


@dataclass(frozen=True)
class Target:
    """A world-frame goal for one frame of a robot.

    Attributes:
        position: goal position of the frame origin in the world frame [m], shape (3,).
        rotation: goal orientation (3×3, world frame), or ``None`` for a position-only goal.
        phi: for planar robots, the goal end orientation φ [rad] about the world z axis
            (equivalent to ``rotation = Rz(phi)``), or ``None``.
        pitch, roll: for the Rhino XR, the gripper pitch [rad] (approach axis below the
            horizontal, in the arm's vertical plane) and roll [rad] about the approach axis.
    """

    position: np.ndarray
    rotation: np.ndarray | None = None
    phi: float | None = None
    pitch: float | None = None
    roll: float | None = None

    def __post_init__(self) -> None:
        p = np.asarray(self.position, dtype=float).reshape(-1)
        if p.shape == (2,):
            p = np.append(p, 0.0)
        if p.shape != (3,):
            raise KinframeError(f"a target position has 3 coordinates [m], got {p.shape[0]}")
        if not np.all(np.isfinite(p)):
            raise KinframeError(f"a target position must be finite, got {p.tolist()}")
        object.__setattr__(self, "position", p)
        if self.rotation is not None:
            R = np.asarray(self.rotation, dtype=float)
            if R.shape != (3, 3) or not np.allclose(R.T @ R, np.eye(3), atol=1e-6):
                raise KinframeError("a target rotation must be a 3×3 orthonormal matrix")
            object.__setattr__(self, "rotation", R)
        for name in ("phi", "pitch", "roll"):
            value = getattr(self, name)
            if value is not None and not np.isfinite(value):
                raise KinframeError(f"target {name} must be finite, got {value}")

    @classmethod
    def from_rpy(cls, position: Sequence[float], rpy: Sequence[float] | None = None) -> Target:
        """Position [m] and optional roll-pitch-yaw [rad] (R = Rz(yaw) Ry(pitch) Rx(roll))."""
        if rpy is None:
            return cls(np.asarray(position, dtype=float))
        rpy = np.asarray(rpy, dtype=float).reshape(-1)
        if rpy.shape != (3,):
            raise KinframeError(f"roll-pitch-yaw has 3 angles [rad], got {rpy.shape[0]}")
        return cls(np.asarray(position, dtype=float), rotation=pin.rpy.rpyToMatrix(rpy))

    @classmethod
    def from_transform(cls, T: np.ndarray) -> Target:
        """A full pose goal from a 4×4 world-frame transform."""
        T = np.asarray(T, dtype=float)
        return cls(T[:3, 3].copy(), rotation=T[:3, :3].copy())

    @property
    def has_orientation(self) -> bool:
        return self.rotation is not None or self.phi is not None


@dataclass(frozen=True, slots=True)
class IKResult:
    """What an IK solver found.

    Attributes:
        solutions: every solution found (each of size ``nq``), within joint limits, best first;
            empty when there is none.
        reason: ``None`` on success, else one of :data:`REASONS` (with detail after a colon).
        position_error: world position error [m] of the best solution (inf when none).
        orientation_error: rotation error [rad] of the best solution (0 for position-only goals).
        iterations: iterations used (0 for closed forms).
        method: the solver that produced it (``"analytic"``, ``"dls"``, …).
        details: solver-specific extras (e.g. the residual of a 5-DOF orientation).
    """

    solutions: list[np.ndarray]
    reason: str | None = None
    position_error: float = float("inf")
    orientation_error: float = float("inf")
    iterations: int = 0
    method: str = ""
    details: dict = field(default_factory=dict)

    @property
    def success(self) -> bool:
        """True when at least one solution was found."""
        return bool(self.solutions) and self.reason is None

    @property
    def reachable(self) -> bool:
        """Alias of :attr:`success` used by the CLI's JSON contract."""
        return self.success

    @property
    def q(self) -> np.ndarray:
        """The best solution; raises :class:`~kinframe.UnreachableTargetError` when none."""
        if not self.solutions:
            from kinframe.exceptions import UnreachableTargetError

            raise UnreachableTargetError(
                f"no IK solution: {self.reason or 'unknown'}", reason=self.reason or ""
            )
        return self.solutions[0]
