"""Encoder counts ↔ joint values of the Rhino XR: the calibration file.

PROTOCOL.md: "Signs, offsets and any mechanical coupling between joints depend on the unit and
its wiring: the encoder-to-joint map must be a calibration file (counts per degree, sign, offset,
an optional coupling matrix)". With ``K`` the diagonal of signed counts per unit (per radian,
or per metre for the gripper), ``C`` the coupling matrix (dimensionless, identity by default)
and ``q0`` the joint values at the home landmark (the offsets)::

    counts = K · C · (q − q0)          q = q0 + C⁻¹ · K⁻¹ · counts

Counts are host-kept motor positions, zero at the middle of each home switch's band (the
gripper: a fixed opening from its closed stall, see :mod:`kinframe_hardware.homing`).

**Plausible values only.** A calibration drives the arm: every value is checked against a
documented range (:mod:`kinframe_hardware.plausibility`: PROTOCOL.md's counts per degree on a
Mark III or a Mark IV, offsets within the joint's range, small couplings) and a file outside it
is refused in one line naming the file, the key, the value and the range allowed. Every count
computed stays within ±:data:`MAX_COUNTS` (and is finite): a target beyond it is refused before
any byte is sent, instead of wrapping around an int64.

File format (JSON, or TOML with the same keys); every key is optional and defaults to the XR-3
values of PROTOCOL.md and the limits of ``urdf/rhino_xr.urdf``::

    {
      "format": "kinframe-rhino-calibration/1",
      "joints": {
        "waist":   {"motor": "F", "counts_per_degree": 4.4, "sign": 1, "offset_rad": 0.0,
                    "range_rad": [-2.97, 2.97]},
        "gripper": {"motor": "A", "counts_per_mm": 2.5, "sign": 1, "offset_m": 0.004,
                    "range_m": [0.0, 0.03]}
      },
      "coupling": [[1, 0, 0, 0, 0, 0], ...]     (6×6, or 5×5 for the arm joints only)
    }
"""

from __future__ import annotations

import json
import math
import os
import sys
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from .exceptions import CalibrationError
from .plausibility import (
    COUNTS_TOLERANCE,
    DEFAULT_COUNTS,
    MARK_IV_COUNTS,
    MAX_COUPLING,
    check_coupling,
    check_joint,
    plausible_scales,
)

__all__ = [
    "COUNTS_TOLERANCE",
    "DEFAULT_COUNTS",
    "FORMAT",
    "JOINTS",
    "MARK_IV_COUNTS",
    "MAX_COUNTS",
    "MAX_COUPLING",
    "Calibration",
    "JointCalibration",
    "default_calibration",
    "load_calibration",
    "plausible_scales",
]

FORMAT = "kinframe-rhino-calibration/1"

#: URDF joint order of ``rhino_xr`` (the gripper last, prismatic).
JOINTS = ("waist", "shoulder", "elbow", "wrist_pitch", "wrist_roll", "gripper")

#: Largest host-kept motor position [counts] the driver computes or accepts. Every joint's
#: whole range lies well within it at any plausible scale (the widest, the elbow's 4.72 rad on
#: a Mark IV at +10 %, is about 10,400 counts); beyond it a target is refused, never wrapped.
MAX_COUNTS = 32767
#: Gripper opening at its home [m]: homing opens it 10 counts from the closed stall.
DEFAULT_GRIPPER_OFFSET = 10 / 2.5 / 1000.0

_DEG = math.pi / 180.0


@dataclass(frozen=True)
class JointCalibration:
    """Encoder map of one joint.

    Attributes:
        joint: URDF joint name.
        motor: Mark III motor letter.
        counts_per_unit: counts per radian (revolute) or per metre (the prismatic gripper), > 0.
        sign: +1 or −1, the direction of positive counts relative to positive joint values.
        offset: joint value at count 0, the home landmark [rad or m].
        lower, upper: the joint's range [rad or m], part of the soft limits.
        prismatic: True for the gripper (values in metres).
    """

    joint: str
    motor: str
    counts_per_unit: float
    sign: int = 1
    offset: float = 0.0
    lower: float = -math.pi
    upper: float = math.pi
    prismatic: bool = False

    @property
    def counts_per_degree(self) -> float:
        """Counts per degree (revolute joints)."""
        return self.counts_per_unit * _DEG

    @property
    def counts_per_mm(self) -> float:
        """Counts per millimetre (the gripper)."""
        return self.counts_per_unit / 1000.0

    @property
    def resolution(self) -> float:
        """One count in joint units [rad or m]."""
        return 1.0 / self.counts_per_unit

    def to_dict(self) -> dict[str, Any]:
        """The entry as written in a calibration file."""
        if self.prismatic:
            unit, scale_key, scale = "m", "counts_per_mm", self.counts_per_mm
        else:
            unit, scale_key, scale = "rad", "counts_per_degree", self.counts_per_degree
        return {
            "motor": self.motor,
            scale_key: scale,
            "sign": self.sign,
            f"offset_{unit}": self.offset,
            f"range_{unit}": [self.lower, self.upper],
        }


@dataclass(frozen=True, eq=False)
class Calibration:
    """The encoder ↔ joint map of the whole arm (validated on construction).

    Attributes:
        joints: one entry per joint, in URDF order (:data:`JOINTS`).
        coupling: n×n matrix ``C`` (dimensionless), ``counts = K · C · (q − q0)``.
        source: the file it came from, for messages.
    """

    joints: tuple[JointCalibration, ...]
    coupling: np.ndarray = field(default_factory=lambda: np.eye(len(JOINTS)))
    source: str | None = None
    # Derived once, read-only: C⁻¹, sign × counts per unit, and the home joint values.
    _inverse: np.ndarray = field(init=False, repr=False)
    _scale: np.ndarray = field(init=False, repr=False)
    _offsets: np.ndarray = field(init=False, repr=False)

    def __post_init__(self) -> None:
        names = [j.joint for j in self.joints]
        if tuple(names) != JOINTS:
            raise CalibrationError(
                f"joints must be {', '.join(JOINTS)} in that order, got {', '.join(names)}",
                self.source,
            )
        for j in self.joints:
            check_joint(j, self.source)
        motors = [j.motor for j in self.joints]
        if len(set(motors)) != len(motors):
            raise CalibrationError(f"two joints share a motor: {motors}", self.source)
        C = check_coupling(self.coupling, len(self.joints), self.source)
        C.setflags(write=False)
        inverse = np.linalg.inv(C)
        inverse.setflags(write=False)
        object.__setattr__(self, "coupling", C)
        object.__setattr__(self, "_inverse", inverse)
        scale = np.array([j.sign * j.counts_per_unit for j in self.joints])
        scale.setflags(write=False)
        object.__setattr__(self, "_scale", scale)
        offsets = np.array([j.offset for j in self.joints])
        offsets.setflags(write=False)
        object.__setattr__(self, "_offsets", offsets)

    # -- queries --------------------------------------------------------------------------------
    @property
    def motors(self) -> tuple[str, ...]:
        """Motor letter per joint, in joint order."""
        return tuple(j.motor for j in self.joints)

    @property
    def lower(self) -> np.ndarray:
        """Lower joint range [rad, m] per joint."""
        return np.array([j.lower for j in self.joints])

    @property
    def upper(self) -> np.ndarray:
        """Upper joint range [rad, m] per joint."""
        return np.array([j.upper for j in self.joints])

    @property
    def offsets(self) -> np.ndarray:
        """Joint values at the home (count 0) [rad, m]."""
        return self._offsets.copy()

    def joint(self, name: str) -> JointCalibration:
        """The entry of one joint (by URDF name or motor letter)."""
        for j in self.joints:
            if name in (j.joint, j.motor):
                return j
        raise CalibrationError(
            f"unknown joint {name!r}; joints: {', '.join(JOINTS)} (motors {''.join(self.motors)})",
            self.source,
        )

    # -- the map --------------------------------------------------------------------------------
    def counts_to_q(self, counts: Sequence[float] | Mapping[str, float]) -> np.ndarray:
        """Joint values [rad ×5, m] from motor counts (joint-order vector or ``{motor: n}``)."""
        c = self._vector(counts)
        return self._offsets + self._inverse @ (c / self._scale)

    def q_margin(self, count_bounds: Sequence[float] | Mapping[str, float]) -> np.ndarray:
        """How far [rad, m] each joint may be from its estimate when each motor's count may be
        off by up to ``count_bounds`` counts (joint-order vector or ``{motor: n}``).

        ``|C⁻¹ K⁻¹| · bounds``, entry by entry: through a coupling one motor's error reaches
        several joints.
        """
        b = np.abs(self._vector(count_bounds))
        return np.abs(self._inverse / self._scale[np.newaxis, :]) @ b

    def q_to_counts(self, q: ArrayLike) -> np.ndarray:
        """Motor counts (integers, rounded to the nearest count) for joint values ``q``.

        Raises:
            CalibrationError: wrong size, or a count that is not finite or beyond
                ±:data:`MAX_COUNTS` (never wrapped around an integer type).
        """
        q = np.asarray(q, dtype=float).reshape(-1)
        if q.shape != (len(self.joints),):
            raise CalibrationError(
                f"expected {len(self.joints)} joint values ({', '.join(JOINTS)}), got {q.shape[0]}"
            )
        if not np.all(np.isfinite(q)):
            raise CalibrationError(
                f"joint values must be finite, got {', '.join(f'{v:.6g}' for v in q)}; "
                f"nothing sent",
                self.source,
            )
        with np.errstate(over="ignore", invalid="ignore"):
            exact = self._scale * (self.coupling @ (q - self._offsets))
        beyond = [
            f"{m}={c:.6g}"
            for m, c in zip(self.motors, exact, strict=True)
            if not abs(c) <= MAX_COUNTS  # also catches a NaN (inf − inf)
        ]
        if beyond:
            raise CalibrationError(
                f"joint values {', '.join(f'{v:.6g}' for v in q)} give motor counts "
                f"{', '.join(beyond)}, beyond the ±{MAX_COUNTS} counts the driver handles; "
                f"nothing sent",
                self.source,
            )
        return np.rint(exact).astype(np.int64)

    def counts_by_motor(self, q: ArrayLike) -> dict[str, int]:
        """:meth:`q_to_counts` as ``{motor: counts}``."""
        return dict(zip(self.motors, (int(c) for c in self.q_to_counts(q)), strict=True))

    def _vector(self, counts: Sequence[float] | Mapping[str, float]) -> np.ndarray:
        if isinstance(counts, Mapping):
            missing = [m for m in self.motors if m not in counts]
            if missing:
                raise CalibrationError(f"counts missing for motors {', '.join(missing)}")
            return np.array([float(counts[m]) for m in self.motors])
        c = np.asarray(counts, dtype=float).reshape(-1)
        if c.shape != (len(self.joints),):
            raise CalibrationError(
                f"expected {len(self.joints)} motor counts ({''.join(self.motors)}), "
                f"got {c.shape[0]}"
            )
        return c

    # -- files ----------------------------------------------------------------------------------
    def to_dict(self) -> dict[str, Any]:
        """The calibration as a file's content."""
        return {
            "format": FORMAT,
            "joints": {j.joint: j.to_dict() for j in self.joints},
            "coupling": self.coupling.tolist(),
        }

    def save(self, path: str | os.PathLike) -> None:
        """Write the calibration as JSON."""
        Path(path).write_text(json.dumps(self.to_dict(), indent=2) + "\n", encoding="utf-8")

    @classmethod
    def from_dict(
        cls,
        data: Mapping[str, Any],
        source: str | None = None,
        base: Calibration | None = None,
    ) -> Calibration:
        """Build from a file's content; keys left out keep the values of ``base`` (defaults)."""
        base = base or default_calibration()
        if not isinstance(data, Mapping):
            raise CalibrationError("the file must hold one object (a JSON dict)", source)
        unknown = set(data) - {"format", "joints", "coupling"}
        if unknown:
            raise CalibrationError(
                f"unknown key(s) {', '.join(sorted(unknown))}; keys: format, joints, coupling",
                source,
            )
        if data.get("format", FORMAT) != FORMAT:
            raise CalibrationError(f"format {data['format']!r} is not {FORMAT!r}", source)
        entries = data.get("joints", {})
        if not isinstance(entries, Mapping):
            raise CalibrationError("'joints' must map joint names to entries", source)
        for name in entries:
            if name not in JOINTS:
                from kinframe.exceptions import close_matches

                hint = close_matches(str(name), JOINTS)
                raise CalibrationError(
                    f"unknown joint {name!r}"
                    + (f" (did you mean {', '.join(hint)}?)" if hint else "")
                    + f"; joints: {', '.join(JOINTS)}",
                    source,
                )
        joints = tuple(_joint_from_entry(j, entries.get(j.joint, {}), source) for j in base.joints)
        coupling = data.get("coupling")
        if coupling is None:
            C = base.coupling
        else:
            C = _coupling_from_entry(coupling, len(JOINTS), source)
        return cls(joints, C, source)

    def with_limits(self, lower: Sequence[float], upper: Sequence[float]) -> Calibration:
        """The same map with ranges clipped into ``[lower, upper]`` (e.g. a URDF's limits)."""
        joints = tuple(
            replace(j, lower=max(j.lower, float(lo)), upper=min(j.upper, float(hi)))
            for j, lo, hi in zip(self.joints, lower, upper, strict=True)
        )
        return Calibration(joints, self.coupling, self.source)


def default_calibration() -> Calibration:
    """PROTOCOL.md's XR-3 counts, sign +1, zero offsets, no coupling, the URDF's ranges."""
    joints = []
    for name, lo, hi in zip(JOINTS, _URDF_LOWER, _URDF_UPPER, strict=True):
        motor, scale = DEFAULT_COUNTS[name]
        prismatic = name == "gripper"
        joints.append(
            JointCalibration(
                joint=name,
                motor=motor,
                counts_per_unit=scale * 1000.0 if prismatic else scale / _DEG,
                offset=DEFAULT_GRIPPER_OFFSET if prismatic else 0.0,
                lower=lo,
                upper=hi,
                prismatic=prismatic,
            )
        )
    return Calibration(tuple(joints), np.eye(len(JOINTS)), None)


def load_calibration(path: str | os.PathLike, base: Calibration | None = None) -> Calibration:
    """Read a calibration file (``.json`` or ``.toml``) and validate it.

    Raises:
        CalibrationError: the file is missing, unreadable, or holds an invalid value (the
            message names the entry and what would be valid).
    """
    path = Path(path)
    source = str(path)
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as exc:
        raise CalibrationError(f"cannot read the file ({exc.strerror})", source) from None
    if path.suffix.lower() == ".toml":
        if sys.version_info >= (3, 11):
            import tomllib
        else:  # the same parser, as a package (a dependency of the hardware extra there)
            import tomli as tomllib
        try:
            data = tomllib.loads(text)
        except tomllib.TOMLDecodeError as exc:
            raise CalibrationError(f"not valid TOML ({exc})", source) from None
    else:
        try:
            data = json.loads(text)
        except json.JSONDecodeError as exc:
            raise CalibrationError(f"not valid JSON ({exc})", source) from None
    return Calibration.from_dict(data, source, base)


# The URDF limits of urdf/rhino_xr.urdf, mirrored so that the calibration needs no model;
# tests check that they match the URDF.
_URDF_LOWER = (-2.97, -2.36, -2.36, -2.36, -math.pi, 0.0)
_URDF_UPPER = (2.97, 0.79, 2.36, 2.36, math.pi, 0.03)


def _number(value: Any, what: str, source: str | None) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise CalibrationError(f"{what} must be a number, got {value!r}", source)
    if not math.isfinite(value):
        raise CalibrationError(f"{what} must be finite, got {value!r}", source)
    return float(value)


def _joint_from_entry(base: JointCalibration, entry: Any, source: str | None) -> JointCalibration:
    name = base.joint
    if not isinstance(entry, Mapping):
        raise CalibrationError(f"{name}: the entry must be an object, got {entry!r}", source)
    if base.prismatic:
        scale_key, offset_key, range_key, to_unit = "counts_per_mm", "offset_m", "range_m", 1000.0
    else:
        scale_key, offset_key, range_key, to_unit = (
            "counts_per_degree",
            "offset_rad",
            "range_rad",
            1.0 / _DEG,
        )
    allowed = {"motor", "sign", scale_key, offset_key, range_key}
    unknown = set(entry) - allowed
    if unknown:
        raise CalibrationError(
            f"{name}: unknown key(s) {', '.join(sorted(unknown))}; keys: "
            f"{', '.join(sorted(allowed))}",
            source,
        )
    values: dict[str, Any] = {}
    if "motor" in entry:
        values["motor"] = entry["motor"]
    if "sign" in entry:
        values["sign"] = entry["sign"]
    if scale_key in entry:
        values["counts_per_unit"] = (
            _number(entry[scale_key], f"{name}.{scale_key}", source) * to_unit
        )
    if offset_key in entry:
        values["offset"] = _number(entry[offset_key], f"{name}.{offset_key}", source)
    if range_key in entry:
        pair = entry[range_key]
        if not isinstance(pair, Sequence) or isinstance(pair, str) or len(pair) != 2:
            raise CalibrationError(
                f"{name}.{range_key} must be [lower, upper], got {pair!r}", source
            )
        values["lower"] = _number(pair[0], f"{name}.{range_key}[0]", source)
        values["upper"] = _number(pair[1], f"{name}.{range_key}[1]", source)
    joint = replace(base, **values)
    check_joint(joint, source, base)
    return joint


def _coupling_from_entry(value: Any, n: int, source: str | None) -> np.ndarray:
    try:
        C = np.array(value, dtype=float)
    except (TypeError, ValueError):
        raise CalibrationError(
            f"coupling must be a square matrix of numbers, got {value!r}", source
        ) from None
    if C.shape == (n - 1, n - 1):
        # 5×5 for the arm joints: the gripper is not coupled.
        full = np.eye(n)
        full[: n - 1, : n - 1] = C
        C = full
    return check_coupling(C, n, source)
