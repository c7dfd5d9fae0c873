"""The one interface every IK solver shares: a :class:`Target` in, an :class:`IKResult` out.

Analytic solvers (closed forms of the chapter's robots) and numeric solvers (Jacobian iterations
for any URDF) live side by side behind :func:`kinframe.ik.solve_ik`.
"""

from __future__ import annotations

import enum
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin

from kinframe.exceptions import KinframeError, UnreachableTargetError
from kinframe.ik.inputs import API_NAMES, IKInput, IKInputError

if TYPE_CHECKING:
    from kinframe.ik.collision_free import CollidingSolution

__all__ = ["REASONS", "IKReason", "IKResult", "StopCause", "Target"]


class _Worded(enum.Enum):
    """An enumeration whose members print as their words."""

    def __str__(self) -> str:
        return str(self.value)


class IKReason(_Worded):
    """Why a solver returned no solution (a program branches on this, a person reads
    :attr:`IKResult.message`)."""

    OUT_OF_REACH = "out of reach"
    OUTSIDE_LIMITS = "outside joint limits"
    SINGULAR = "singular: infinitely many"
    ORIENTATION_UNREACHABLE = "orientation not reachable"
    NOT_CONVERGED = "did not converge"
    #: Every solution found collides (with itself or the scene of ``solve_ik(..., scene=)``);
    #: :attr:`IKResult.colliding` holds them with their pairs.
    IN_COLLISION = "in collision"


#: The text of every :class:`IKReason`, in order.
REASONS = tuple(r.value for r in IKReason)


class StopCause(_Worded):
    """Why an iterative solver stopped (``None`` for closed forms)."""

    CONVERGED = "converged"
    ITERATIONS = "iteration limit"
    TIME_BUDGET = "time budget"
    STALLED = "stalled"
    RESTARTS = "restarts exhausted"
    OUT_OF_REACH = "out of reach"


@dataclass(frozen=True)
class Target:
    """A world-frame goal for one frame of a robot.

    Robot-specific goals are built by their solvers' constructors: a planar chain's end
    orientation φ by :func:`kinframe.ik.analytic.planar.planar_target` (a rotation about z), the
    Rhino XR's gripper pitch and roll by :func:`kinframe.ik.analytic.rhino.rhino_target`.

    Attributes:
        position: goal position of the frame origin in the world frame [m], shape (3,); a
            2-vector is a point of the plane z = 0.
        rotation: goal orientation (3×3, world frame), or ``None`` for a position-only goal.
    """

    position: np.ndarray
    rotation: np.ndarray | None = None

    def __post_init__(self) -> None:
        p = np.asarray(self.position, dtype=float).reshape(-1)
        if p.shape == (2,):
            p = np.append(p, 0.0)
        if p.shape != (3,):
            raise IKInputError(IKInput.POSITION, f" has 3 coordinates [m], got {p.shape[0]}")
        if not np.all(np.isfinite(p)):
            raise IKInputError(IKInput.POSITION, f" must be finite, got {p.tolist()}")
        object.__setattr__(self, "position", p)
        if self.rotation is not None:
            R = np.asarray(self.rotation, dtype=float)
            if R.shape != (3, 3) or not np.allclose(R.T @ R, np.eye(3), atol=1e-6):
                raise KinframeError("a target rotation must be a 3×3 orthonormal matrix")
            object.__setattr__(self, "rotation", R)

    @classmethod
    def from_rpy(cls, position: Sequence[float], rpy: Sequence[float] | None = None) -> Target:
        """Position [m] and optional roll-pitch-yaw [rad] (R = Rz(yaw) Ry(pitch) Rx(roll))."""
        if rpy is None:
            return cls(np.asarray(position, dtype=float))
        angles = np.asarray(rpy, dtype=float).reshape(-1)
        if angles.shape != (3,):
            raise KinframeError(f"roll-pitch-yaw has 3 angles [rad], got {angles.shape[0]}")
        return cls(np.asarray(position, dtype=float), rotation=pin.rpy.rpyToMatrix(angles))

    @classmethod
    def from_transform(cls, T: np.ndarray) -> Target:
        """A full pose goal from a 4×4 world-frame transform."""
        T = np.asarray(T, dtype=float)
        return cls(T[:3, 3].copy(), rotation=T[:3, :3].copy())

    @property
    def has_orientation(self) -> bool:
        """True when the goal constrains the orientation."""
        return self.rotation is not None


# Not frozen: a frozen dataclass sets each of its 14 fields through object.__setattr__, which
# is most of the cost of building a result on the closed-form hot path; solvers build it once.
@dataclass(slots=True)
class IKResult:
    """What an IK solver found.

    Attributes:
        solutions: every solution found (each of size ``nq``), within joint limits, best first;
            empty when there is none.
        reason: ``None`` on success, else the :class:`IKReason` there is none.
        detail: a sentence for a person that says more about ``reason`` ("" when none).
        position_error: world position error [m] of the best solution (inf when none).
        orientation_error: rotation error [rad] of the best solution (0 for position-only goals).
        iterations: iterations used (0 for closed forms).
        method: the solver that produced it (``"analytic"``, ``"dls"``, …).
        stop: why an iterative solver stopped (``None`` for closed forms).
        restarts: restarts from new initial guesses an iterative solver made (0 for closed forms).
        best: the configuration closest to the goal, also when it is not a solution (``None``
            when the solver has none to offer).
        family: for ``IKReason.SINGULAR``, sample configurations of the infinite family of
            solutions within the limits; empty otherwise.
        details: solver-specific extras for a person or a plot (e.g. the residual of a 5-DOF
            orientation); programs branch on the typed fields, never on these keys.
        needs: the input that would settle the goal (e.g. :attr:`IKInput.PHI` for a position
            goal of a redundant planar 3R chain), or ``None``; :attr:`message` ends by asking
            for it.
        conclusive: ``False`` when a closed form may have missed solutions that exist (a
            backend at a singular pose); :func:`~kinframe.ik.solve_ik` then asks a numeric
            solver. Always ``True`` for numeric solvers.
        colliding: with a scene (``solve_ik(..., scene=)``), the solutions left out because
            they collide, each with its pairs
            (:class:`~kinframe.ik.collision_free.CollidingSolution`): a closed form's dropped
            branches, in their order, or the converged configurations a numeric search
            refused and restarted from; empty without a scene.
    """

    solutions: list[np.ndarray]
    reason: IKReason | None = None
    detail: str = ""
    position_error: float = float("inf")
    orientation_error: float = float("inf")
    iterations: int = 0
    method: str = ""
    stop: StopCause | None = None
    restarts: int = 0
    best: np.ndarray | None = None
    family: list[np.ndarray] = field(default_factory=list)
    details: dict = field(default_factory=dict)
    needs: IKInput | None = None
    conclusive: bool = True
    # A tuple, not a default_factory list: the closed-form hot path builds no extra object.
    colliding: tuple[CollidingSolution, ...] = ()

    def __post_init__(self) -> None:
        if self.reason is not None and not isinstance(self.reason, IKReason):
            raise TypeError(f"IKResult.reason is an IKReason or None, got {self.reason!r}")

    @property
    def message(self) -> str:
        """``reason: detail`` for a person, and the input it :attr:`needs` ("" on success)."""
        return self.describe(API_NAMES)

    def describe(self, names: Mapping[IKInput, str]) -> str:
        """:attr:`message` with the input it needs spelt by ``names`` (a front end's terms)."""
        if self.reason is None:
            return ""
        text = f"{self.reason.value}: {self.detail}" if self.detail else self.reason.value
        return text if self.needs is None else f"{text}; give {names[self.needs]}"

    @property
    def success(self) -> bool:
        """True when at least one solution was found."""
        return bool(self.solutions) and self.reason is None

    @property
    def q(self) -> np.ndarray:
        """The best solution; raises :class:`~kinframe.UnreachableTargetError` when none."""
        if not self.solutions:
            raise UnreachableTargetError(
                f"no IK solution: {self.message or 'unknown'}",
                reason=self.reason.value if self.reason else "",
            )
        return self.solutions[0]
