"""The host's estimate of a Rhino XR arm at one instant: :class:`ArmState`."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .calibration import JOINTS

__all__ = ["ArmState"]


@dataclass(frozen=True, eq=False)
class ArmState:
    """The host's estimate of the arm.

    Attributes:
        counts: host-kept motor positions [counts], ``{motor: n}`` (zero at home).
        q: joint values in URDF order (waist, shoulder, elbow, wrist_pitch, wrist_roll [rad],
            gripper [m]).
        T_world_tool: pose of the ``tool`` frame (DH frame 5) in the world frame, 4×4 [m].
        homed: the counts are relative to the home landmarks (else to the power-up position).
        exact: False when a reset cut a move short and some counts are estimates.
        count_bounds: how far [counts] each motor's count may be from the truth, ``{motor:
            n}`` (all 0 when exact).
    """

    counts: dict[str, int]
    q: np.ndarray
    T_world_tool: np.ndarray
    homed: bool
    exact: bool
    count_bounds: dict[str, int] = field(default_factory=dict)

    @property
    def position(self) -> np.ndarray:
        """Tool point in the world frame [m]."""
        return self.T_world_tool[:3, 3].copy()

    @property
    def joints(self) -> dict[str, float]:
        """``{joint name: value}`` [rad, m]."""
        return dict(zip(JOINTS, (float(v) for v in self.q), strict=True))

    def to_dict(self) -> dict:
        """A JSON-friendly form (journal, ``--json`` output)."""
        return {
            "counts": dict(self.counts),
            "q": self.q.tolist(),
            "joints": self.joints,
            "position": self.position.tolist(),
            "T_world_tool": self.T_world_tool.tolist(),
            "homed": self.homed,
            "exact": self.exact,
            "count_bounds": dict(self.count_bounds),
        }
