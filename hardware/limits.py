"""The soft limits of a Rhino XR session and the checks a joint target passes before any byte
is sent.

The soft limits are the robot model's (URDF) limits ∩ the calibration's ranges. After a ``Q``
cut a move short the counts are estimates, off by up to ``max_outstanding`` counts per cut: until
the arm is homed again every joint that moves keeps, from both of its limits, the joint error
those count bounds allow (:class:`EstimateMarginError`). A target whose motor counts do not map
back onto it is a calibration fault and is refused too.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from kinframe.robot import Robot

from .calibration import JOINTS, Calibration
from .exceptions import CalibrationError, RhinoError, SoftLimitError
from .state import ArmState

__all__ = ["UNITS", "EstimateMarginError", "SoftLimits"]

#: Unit of each joint value, in :data:`~kinframe_hardware.calibration.JOINTS` order.
UNITS = ("rad",) * (len(JOINTS) - 1) + ("m",)


class EstimateMarginError(SoftLimitError):
    """A target within the margin that estimated counts keep from a soft limit; nothing sent.

    Attributes:
        violations: one line per joint too near a limit.
        margins: ``{joint: margin}`` [rad, m] of the joints that move.
    """

    def __init__(self, violations: Sequence[str], margins: Mapping[str, float], cuts: int):
        self.violations = list(violations)
        self.margins = dict(margins)
        RhinoError.__init__(
            self,
            "target too near a soft limit for counts that are estimates, nothing sent: "
            + "; ".join(self.violations)
            + f" (a reset cut a move short {cuts} time(s) since homing, so each motor may be "
            f"off by up to that many times its outstanding steps, and moves keep that margin "
            f"from every limit; home the arm to move over the full range)",
        )


@dataclass(frozen=True, eq=False)
class SoftLimits:
    """The joint range a session may command (build it with :meth:`of`).

    Attributes:
        calibration: the encoder map the limits were taken from.
        lower, upper: the soft limits per joint [rad ×5, m].
    """

    calibration: Calibration
    lower: np.ndarray
    upper: np.ndarray

    @classmethod
    def of(cls, robot: Robot, calibration: Calibration) -> SoftLimits:
        """The URDF's limits and the calibration's ranges, whichever is tighter.

        Raises:
            RhinoError: the robot model is not the Rhino XR's six joints.
            CalibrationError: a calibration offset (where homing leaves the joint) lies
                outside the soft limits.
        """
        if tuple(robot.joint_names) != JOINTS:
            raise RhinoError(
                f"the robot model must have joints {', '.join(JOINTS)}, "
                f"got {', '.join(robot.joint_names)}"
            )
        lower = np.maximum(robot.lower, calibration.lower)
        upper = np.minimum(robot.upper, calibration.upper)
        for name, offset, lo, hi, unit in zip(
            JOINTS, calibration.offsets, lower, upper, UNITS, strict=True
        ):
            # Homing leaves every joint at its offset: it must be a posture within the limits.
            if not lo <= offset <= hi:
                raise CalibrationError(
                    f"{name}: the offset {offset:.6g} {unit} is outside the soft limits "
                    f"[{lo:.6g}, {hi:.6g}] {unit} (the robot model's limits ∩ the calibration "
                    f"range)",
                    calibration.source,
                )
        return cls(calibration, lower, upper)

    def violations(self, q: np.ndarray, margin: np.ndarray | float = 0.0) -> list[str]:
        """One line per joint of ``q`` outside the soft limits narrowed by ``margin``."""
        lower, upper = self.lower + margin, self.upper - margin
        return [
            f"{name}={v:.6g} not in [{lo:.6g}, {hi:.6g}] {unit}"
            for name, v, lo, hi, unit in zip(JOINTS, q, lower, upper, UNITS, strict=True)
            if not lo - 1e-12 <= v <= hi + 1e-12
        ]

    def margin(self, q: np.ndarray, now: ArmState) -> np.ndarray:
        """The margin [rad, m] a move from ``now`` to ``q`` keeps from each limit.

        Each joint that moves keeps, from both of its limits, the joint error the motors'
        count bounds (``now.count_bounds``) allow through the calibration; a joint that keeps
        its value is where it already is and is not narrowed. All zero when the counts are
        exact.
        """
        if not any(now.count_bounds.values()):
            return np.zeros(len(JOINTS))
        margin = self.calibration.q_margin(now.count_bounds)
        moving = np.abs(q - now.q) > 1e-12
        return np.where(moving, margin, 0.0)

    def check(self, q: np.ndarray) -> None:
        """Refuse ``q`` (6 joint values) outside the soft limits: :class:`SoftLimitError`."""
        violations = self.violations(q)
        if violations:
            raise SoftLimitError(violations)

    def check_margin(self, q: np.ndarray, now: ArmState, cuts: int) -> None:
        """Refuse a move from ``now`` to ``q`` that comes within the estimate margin of a limit.

        Args:
            q: the target, 6 joint values within the soft limits.
            now: the current estimate (its posture and count bounds).
            cuts: the most moves a reset cut short on one motor since homing (for the message).

        Raises:
            EstimateMarginError: some joint that moves within the estimate margin of a limit.
        """
        margin = self.margin(q, now)
        violations = self.violations(q, margin)
        if violations:
            narrowed = {n: float(m) for n, m in zip(JOINTS, margin, strict=True) if m > 0}
            raise EstimateMarginError(violations, narrowed, cuts)

    def counts(self, q: np.ndarray) -> dict[str, int]:
        """Motor counts for ``q``, checked to map back onto it (a calibration fault sends
        nothing)."""
        calibration = self.calibration
        targets = calibration.counts_by_motor(q)
        back = calibration.counts_to_q(targets)
        # Rounding to whole counts moves a joint by half a count of each motor it involves.
        allowed = 0.5 * calibration.q_margin(dict.fromkeys(targets, 1)) + 1e-9
        if np.any(np.abs(back - q) > allowed):
            raise CalibrationError(
                f"the counts {targets} do not map back onto the target (a calibration fault); "
                f"nothing sent",
                calibration.source,
            )
        return targets
