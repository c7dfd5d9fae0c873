"""The gripper of a Rhino XR session: ``open`` to a set opening, ``close`` to a stall.

Closing commands the gripper motor ``squeeze`` counts past the closed position (the lower soft
limit), so the jaws close until they stall on an object or on each other; the controller then
stops the motor there (``run(on_stall="stop")``). The jaw has collision geometry: both actions
are checked against the workcell before anything is sent (:mod:`kinframe_hardware.collision_guard`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .exceptions import RhinoError
from .limits import SoftLimits

__all__ = ["GRIP_ACTIONS", "Gripper"]

GRIP_ACTIONS = ("open", "close")


@dataclass(frozen=True, eq=False)
class Gripper:
    """The two grip actions within the soft limits (validated on construction).

    Attributes:
        limits: the session's soft limits (the gripper's range is the last joint's).
        opening: opening of ``grip("open")`` [m].
        squeeze: counts beyond the closed position that ``grip("close")`` commands, 0..80.
    """

    limits: SoftLimits
    opening: float = 0.026
    squeeze: int = 20

    def __post_init__(self) -> None:
        lower, upper = self.limits.lower[-1], self.limits.upper[-1]
        if not lower <= self.opening <= upper:
            raise RhinoError(
                f"gripper_open {self.opening} m is outside the gripper's range "
                f"[{lower:g}, {upper:g}] m"
            )
        object.__setattr__(self, "opening", float(self.opening))
        squeeze = self.squeeze
        if isinstance(squeeze, bool) or not 0 <= int(squeeze) <= 80:
            raise RhinoError(
                f"gripper_squeeze must be 0..80 counts (the gripper's whole travel is about "
                f"70–80 counts), got {squeeze!r}"
            )
        object.__setattr__(self, "squeeze", int(squeeze))

    @staticmethod
    def check_action(action: str) -> None:
        """Refuse an action that is not ``"open"`` or ``"close"``."""
        if action not in GRIP_ACTIONS:
            raise RhinoError(f"grip action {action!r} is not 'open' or 'close'")

    def opened(self, q: np.ndarray) -> np.ndarray:
        """``q`` with the gripper at its opening (the joint target of ``grip("open")``)."""
        q = np.array(q, dtype=float)
        q[-1] = self.opening
        return q

    def closed(self, q: np.ndarray) -> np.ndarray:
        """``q`` with the jaws closed (the lower soft limit): where ``grip("close")`` ends with
        nothing between the jaws, and how far the collision guard checks the jaw's path
        (beyond it the jaws meet and stall)."""
        q_closed = np.array(q, dtype=float)
        q_closed[-1] = self.limits.lower[-1]
        return q_closed

    def close_target(self, q: np.ndarray) -> tuple[str, int]:
        """``(motor, count)`` that ``grip("close")`` runs the gripper motor to from posture
        ``q``: ``squeeze`` counts past the closed position."""
        calibration = self.limits.calibration
        gripper = calibration.joint("gripper")
        closed = calibration.q_to_counts(self.closed(q))[-1]
        return gripper.motor, int(closed) - gripper.sign * self.squeeze
