"""The plausible values of a Rhino XR calibration, and the checks that refuse the others.

A calibration drives the arm: a 10× typo in a scale, or an offset outside the joint's range,
sends it past its limits. Every value is checked against a documented range and a file outside
it is refused in one line naming the file, the key, the value and the range allowed:

* counts per degree (per mm for the gripper) within :data:`COUNTS_TOLERANCE` of PROTOCOL.md's
  value for the joint's gear train, on a Mark III (:data:`DEFAULT_COUNTS`) or a Mark IV
  (:data:`MARK_IV_COUNTS`, four times finer): ±10 % for the geared joints, whose counts are
  known within a few percent, ±25 % for the gripper, whose counts per mm are an estimate;
* offsets within the joint's range (homing leaves the joint at its offset);
* coupling: a diagonal of ones (each joint's own scale is its counts per degree) and
  off-diagonal entries within ±:data:`MAX_COUPLING`.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

import numpy as np

from .exceptions import CalibrationError
from .protocol import MOTORS

if TYPE_CHECKING:
    from .calibration import JointCalibration

__all__ = [
    "COUNTS_TOLERANCE",
    "DEFAULT_COUNTS",
    "MARK_IV_COUNTS",
    "MAX_COUPLING",
    "check_coupling",
    "check_joint",
    "check_scale",
    "plausible_scales",
]

#: Default motor and scale per joint: PROTOCOL.md's XR-3 / Mark III counts per degree; the
#: gripper's 70–80 counts of travel over the URDF's 0–30 mm opening (about 2.5 counts/mm).
DEFAULT_COUNTS: dict[str, tuple[str, float]] = {
    "waist": ("F", 4.4),
    "shoulder": ("E", 8.7),
    "elbow": ("D", 8.7),
    "wrist_pitch": ("C", 8.7),
    "wrist_roll": ("B", 3.2),
    "gripper": ("A", 2.5),
}
#: The same on a Mark IV, which counts four times finer (PROTOCOL.md: B 12.8, C/D/E 34.9,
#: F 17.5 counts per degree; the gripper four times its Mark III estimate).
MARK_IV_COUNTS: dict[str, float] = {
    "waist": 17.5,
    "shoulder": 34.9,
    "elbow": 34.9,
    "wrist_pitch": 34.9,
    "wrist_roll": 12.8,
    "gripper": 10.0,
}
#: Relative distance from a documented scale that a calibration may hold: the gear trains'
#: counts are known within a few percent (±10 %); the gripper's counts per mm are an estimate
#: from "about 70–80 counts of travel" (±25 %).
COUNTS_TOLERANCE: dict[str, float] = {
    "waist": 0.10,
    "shoulder": 0.10,
    "elbow": 0.10,
    "wrist_pitch": 0.10,
    "wrist_roll": 0.10,
    "gripper": 0.25,
}
#: Largest magnitude of an off-diagonal coupling entry (1: a chain drive passing a joint turns
#: the next one by that joint's whole angle).
MAX_COUPLING = 1.0


def check_joint(
    j: JointCalibration, source: str | None, urdf: JointCalibration | None = None
) -> None:
    """Refuse an entry with an implausible value (one line naming the key, the value and the
    range allowed); with ``urdf``, also a range beyond the URDF's limits."""
    if not isinstance(j.motor, str) or j.motor not in MOTORS:
        raise CalibrationError(f"{j.joint}.motor must be one of A–H, got {j.motor!r}", source)
    unit = "counts_per_mm" if j.prismatic else "counts_per_degree"
    if not (math.isfinite(j.counts_per_unit) and j.counts_per_unit > 0):
        shown = j.counts_per_mm if j.prismatic else j.counts_per_degree
        raise CalibrationError(
            f"{j.joint}.{unit} must be a positive number, got {shown:g} "
            f"(use sign = -1 to reverse a joint)",
            source,
        )
    if j.joint in DEFAULT_COUNTS:
        check_scale(j, source)
    if isinstance(j.sign, bool) or j.sign not in (1, -1):
        raise CalibrationError(f"{j.joint}.sign must be 1 or -1, got {j.sign!r}", source)
    if not math.isfinite(j.offset):
        raise CalibrationError(f"{j.joint}: the offset must be finite", source)
    if not j.lower < j.upper:
        raise CalibrationError(
            f"{j.joint}: the range [{j.lower:g}, {j.upper:g}] is empty (lower < upper)", source
        )
    if not j.lower <= j.offset <= j.upper:
        key, unit = ("offset_m", "m") if j.prismatic else ("offset_rad", "rad")
        raise CalibrationError(
            f"{j.joint}.{key} = {j.offset:.6g} {unit} is outside the joint's range "
            f"[{j.lower:.6g}, {j.upper:.6g}] {unit} (homing leaves the joint at its offset); "
            f"allowed: a value in that range",
            source,
        )
    if urdf is not None and (j.lower < urdf.lower - 1e-9 or j.upper > urdf.upper + 1e-9):
        unit = "m" if j.prismatic else "rad"
        raise CalibrationError(
            f"{j.joint}: the range [{j.lower:g}, {j.upper:g}] {unit} exceeds the URDF limits "
            f"[{urdf.lower:g}, {urdf.upper:g}] {unit}; narrow it (or change urdf/rhino_xr.urdf)",
            source,
        )


def plausible_scales(joint: str) -> list[tuple[str, float, float, float]]:
    """The counts per degree (per mm for the gripper) a calibration may give ``joint``:
    ``[(controller, documented, low, high), ...]`` for the Mark III and the Mark IV."""
    tolerance = COUNTS_TOLERANCE[joint]
    return [
        (name, value, value * (1.0 - tolerance), value * (1.0 + tolerance))
        for name, value in (
            ("Mark III", DEFAULT_COUNTS[joint][1]),
            ("Mark IV", MARK_IV_COUNTS[joint]),
        )
    ]


def check_scale(j: JointCalibration, source: str | None) -> None:
    """Refuse counts per degree (per mm) outside :func:`plausible_scales`."""
    key = "counts_per_mm" if j.prismatic else "counts_per_degree"
    value = j.counts_per_mm if j.prismatic else j.counts_per_degree
    ranges = plausible_scales(j.joint)
    # A relative tolerance on the documented value: rounding in a saved file stays inside it.
    if any(low * (1 - 1e-12) <= value <= high * (1 + 1e-12) for _, _, low, high in ranges):
        return
    percent = f"{COUNTS_TOLERANCE[j.joint]:.0%}"
    allowed = " or ".join(
        f"[{low:.4g}, {high:.4g}] ({name}: {documented:g} ± {percent})"
        for name, documented, low, high in ranges
    )
    raise CalibrationError(
        f"{j.joint}.{key} = {value:.6g} is outside the plausible range {allowed} "
        f"(PROTOCOL.md's counts; a typo?)",
        source,
    )


def check_coupling(C: Any, n: int, source: str | None) -> np.ndarray:
    """``C`` as an n×n float matrix, refused unless its diagonal is ones, its off-diagonal
    entries are within ±:data:`MAX_COUPLING` and it is invertible."""
    C = np.array(C, dtype=float)
    if C.shape != (n, n):
        raise CalibrationError(
            f"coupling must be {n}×{n} (or {n - 1}×{n - 1} for the arm joints), "
            f"got shape {'×'.join(map(str, C.shape))}",
            source,
        )
    if not np.all(np.isfinite(C)):
        raise CalibrationError("coupling entries must be finite", source)
    diagonal = np.diag(C)
    if np.any(np.abs(diagonal - 1.0) > 1e-12):
        i = int(np.argmax(np.abs(diagonal - 1.0)))
        raise CalibrationError(
            f"coupling[{i}][{i}] = {diagonal[i]:.6g} must be 1 (each joint's own scale is its "
            f"counts per degree; put a scale there, not in the coupling)",
            source,
        )
    off = np.abs(C - np.diag(diagonal))
    if np.any(off > MAX_COUPLING):
        row, col = (int(n) for n in np.unravel_index(int(np.argmax(off)), off.shape))
        raise CalibrationError(
            f"coupling[{row}][{col}] = {C[row, col]:.6g} is outside the plausible range "
            f"[{-MAX_COUPLING:g}, {MAX_COUPLING:g}] of an off-diagonal entry",
            source,
        )
    if np.linalg.cond(C) > 1e8:
        raise CalibrationError(
            f"coupling matrix is singular (condition number {np.linalg.cond(C):.3g}): "
            f"counts could not be turned back into joint angles",
            source,
        )
    return C
