"""Joint values: what a person means by "the robot's joints", and Pinocchio's ``q``.

A person thinks in **joint values**: one number per degree of freedom of each independent joint,
in the joint's own units. Pinocchio's configuration vector ``q`` is a point on the configuration
manifold instead, and the two differ for some joints:

========================  ==========================  =========================================
joint kind                joint values                entries of Pinocchio's ``q``
========================  ==========================  =========================================
revolute                  the angle θ [rad]           θ
continuous                the angle θ [rad]           (cos θ, sin θ)
prismatic                 the displacement [m]        the displacement
floating (free-flyer)     ``NAME.x, .y, .z`` [m],     x, y, z, then the unit quaternion
                          ``NAME.roll, .pitch, .yaw``  (qx, qy, qz, qw)
                          [rad] (``R = Rz·Ry·Rx``)
spherical                 ``NAME.roll, .pitch, .yaw``  the unit quaternion (qx, qy, qz, qw)
planar                    ``NAME.x, .y`` [m],          x, y, cos θ, sin θ
                          ``NAME.yaw`` [rad]
mimic                     none: it follows its         none
                          leader, ``q = a·q_leader+b``
========================  ==========================  =========================================

:func:`joint_table` reads these facts from a :class:`pinocchio.Model` once; :class:`JointSpace`
converts in both directions and refuses configuration entries that are not on the manifold (a
continuous pair or a quaternion that is not of unit length) instead of using them silently.
"""

from __future__ import annotations

import math
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from functools import cached_property

import numpy as np
import pinocchio as pin

from kinframe.exceptions import ConfigurationError, JointNotFoundError

__all__ = ["JOINT_KINDS", "Joint", "JointSpace", "joint_kind", "joint_table"]

#: Every kind a :class:`Joint` can have.
JOINT_KINDS = (
    "revolute",
    "continuous",
    "prismatic",
    "floating",
    "spherical",
    "planar",
    "translation",
    "mimic",
    "other",
)

#: Relative tolerance on the norm of a continuous pair or a quaternion given as ``q``: within
#: it the entries are renormalised (round-off), beyond it they are refused.
UNIT_TOLERANCE = 1e-6

_POSE_SUFFIXES = ("x", "y", "z", "roll", "pitch", "yaw")
#: Kinds whose ``q`` entries are not their values (unit pairs and quaternions).
_MANIFOLD_KINDS = ("continuous", "floating", "spherical", "planar")


@dataclass(frozen=True)
class Joint:
    """What kinframe knows of one Pinocchio joint (the universe excluded).

    Attributes:
        name: the joint's name in the URDF.
        kind: one of :data:`JOINT_KINDS`.
        index: Pinocchio's joint index (1 for the first joint).
        idx_q, nq: where its entries sit in ``q`` and how many there are.
        idx_v, nv: where its columns sit in a Jacobian and how many there are.
        value_names: the names of its joint values (``()`` for a mimic joint).
        velocity_names: the names of its Jacobian columns: its value names, except for a
            floating base (``NAME.vx`` … ``NAME.wz``: the base's twist in the base frame, as
            Pinocchio's tangent space has it) and a spherical joint (``NAME.wx`` … ``NAME.wz``).
        leader: for a mimic joint, the name of the joint it follows.
        scaling, offset: for a mimic joint, ``q = scaling · q_leader + offset``.
    """

    name: str
    kind: str
    index: int
    idx_q: int
    nq: int
    idx_v: int
    nv: int
    value_names: tuple[str, ...]
    velocity_names: tuple[str, ...] = ()
    leader: str | None = None
    scaling: float = 1.0
    offset: float = 0.0

    @property
    def value_units(self) -> tuple[str, ...]:
        """The unit of each of its values (``"rad"`` or ``"m"``)."""
        if self.kind in ("floating", "planar", "translation"):
            return tuple(
                "m" if n.rsplit(".", 1)[-1] in ("x", "y", "z") else "rad" for n in self.value_names
            )
        return (self.unit,) * len(self.value_names)

    @property
    def unit(self) -> str:
        """The unit of its values, for messages (``"rad"``, ``"m"`` or ``"m, rad"``)."""
        if self.kind in ("revolute", "continuous", "spherical"):
            return "rad"
        if self.kind in ("prismatic", "translation"):
            return "m"
        return "m, rad"


_MIMIC_LEADER = re.compile(r"Mimicked joint id:\s*(\d+)")


def joint_kind(joint: pin.JointModel) -> str:
    """The kind (one of :data:`JOINT_KINDS`) of a Pinocchio joint model: the one place that
    reads Pinocchio's joint type names."""
    short = joint.shortname()
    if short == "JointModelMimic":
        return "mimic"
    if short.startswith(("JointModelRU", "JointModelRevoluteUnbounded")):
        return "continuous"
    if short.startswith(("JointModelR", "JointModelRevolute")):
        return "revolute"
    if short.startswith(("JointModelP", "JointModelPrismatic")) and not short.startswith(
        "JointModelPlanar"
    ):
        return "prismatic"
    return {
        "JointModelFreeFlyer": "floating",
        "JointModelSpherical": "spherical",
        "JointModelPlanar": "planar",
        "JointModelTranslation": "translation",
    }.get(short, "other")


def _value_names(name: str, kind: str, nv: int) -> tuple[str, ...]:
    if kind == "mimic":
        return ()
    if kind == "floating":
        return tuple(f"{name}.{s}" for s in _POSE_SUFFIXES)
    if kind == "spherical":
        return tuple(f"{name}.{s}" for s in ("roll", "pitch", "yaw"))
    if kind == "planar":
        return (f"{name}.x", f"{name}.y", f"{name}.yaw")
    if kind == "translation":
        return (f"{name}.x", f"{name}.y", f"{name}.z")
    if nv == 1:
        return (name,)
    return tuple(f"{name}[{k}]" for k in range(nv))


def _velocity_names(name: str, kind: str, values: tuple[str, ...]) -> tuple[str, ...]:
    if kind == "floating":
        return tuple(f"{name}.{s}" for s in ("vx", "vy", "vz", "wx", "wy", "wz"))
    if kind == "spherical":
        return tuple(f"{name}.{s}" for s in ("wx", "wy", "wz"))
    if kind == "planar":
        return (f"{name}.vx", f"{name}.vy", f"{name}.wz")
    return values


def joint_table(model: pin.Model) -> tuple[Joint, ...]:
    """The :class:`Joint` of every joint of ``model`` after the universe, in model order."""
    joints = []
    names = list(model.names)
    for index in range(1, model.njoints):
        jm = model.joints[index]
        kind = joint_kind(jm)
        leader, scaling, offset = None, 1.0, 0.0
        values = _value_names(names[index], kind, jm.nv)
        if kind == "mimic":
            inner = jm.extract()
            scaling, offset = float(inner.scaling), float(inner.offset)
            found = _MIMIC_LEADER.search(str(inner))
            if found:
                leader = names[int(found.group(1))]
        joints.append(
            Joint(
                name=names[index],
                kind=kind,
                index=index,
                idx_q=jm.idx_q,
                nq=jm.nq,
                idx_v=jm.idx_v,
                nv=jm.nv,
                value_names=values,
                velocity_names=_velocity_names(names[index], kind, values),
                leader=leader,
                scaling=scaling,
                offset=offset,
            )
        )
    if any(j.kind == "other" and j.nq != j.nv for j in joints):
        odd = ", ".join(f"{j.name} ({model.joints[j.index].shortname()})" for j in joints)
        raise ConfigurationError(f"joints kinframe cannot express as joint values: {odd}")
    return tuple(joints)


class JointSpace:
    """Conversion between joint values and Pinocchio's ``q`` for one model.

    Args:
        model: the Pinocchio model.
        name: the robot's name, for messages.
    """

    def __init__(self, model: pin.Model, name: str = "robot") -> None:
        self.model = model
        self.name = name
        self.joints = joint_table(model)
        self.independent = tuple(j for j in self.joints if j.kind != "mimic")
        self.value_names: tuple[str, ...] = tuple(
            n for j in self.independent for n in j.value_names
        )
        self.n_values = len(self.value_names)
        #: One name per Jacobian column (``nv``), see :attr:`Joint.velocity_names`.
        self.velocity_names: tuple[str, ...] = tuple(
            n for j in self.independent for n in j.velocity_names
        )
        self._value_index = {n: i for i, n in enumerate(self.value_names)}
        self._by_name = {j.name: j for j in self.joints}
        # Joints whose q entries are not their values (continuous pairs, quaternions, …).
        self._manifold = tuple(j for j in self.independent if j.kind in _MANIFOLD_KINDS)
        self.identity = not self._manifold  # q and the joint values are the same vector

    # -- masks over q and v ---------------------------------------------------------------------
    @cached_property
    def angle_q(self) -> np.ndarray:
        """True at the ``q`` entries that are an angle θ [rad] (revolute joints: they wrap by
        2π); a continuous joint's (cos θ, sin θ) pair is not."""
        mask = np.zeros(self.model.nq, dtype=bool)
        for j in self.independent:
            if j.kind == "revolute":
                mask[j.idx_q] = True
        return mask

    @cached_property
    def angle_v(self) -> np.ndarray:
        """True at the Jacobian columns (``v`` entries) that turn one angle: revolute and
        continuous joints."""
        mask = np.zeros(self.model.nv, dtype=bool)
        for j in self.independent:
            if j.kind in ("revolute", "continuous"):
                mask[j.idx_v] = True
        return mask

    @cached_property
    def manifold_q(self) -> np.ndarray:
        """True at the ``q`` entries that are not coordinates: a continuous joint's pair, a
        planar joint's (cos θ, sin θ), the quaternion of a floating base or a spherical joint.
        Their position limits bound the entries, not an angle: they are never clipped or
        sampled one by one."""
        mask = np.zeros(self.model.nq, dtype=bool)
        for j in self._manifold:
            start = {"floating": 3, "planar": 2}.get(j.kind, 0)
            mask[j.idx_q + start : j.idx_q + j.nq] = True
        return mask

    @cached_property
    def q_names(self) -> tuple[str, ...]:
        """A label per ``q`` entry: the joint's name, with ``[k]`` for a joint of several."""
        return tuple(
            f"{j.name}[{k}]" if j.nq > 1 else j.name for j in self.joints for k in range(j.nq)
        )

    @property
    def vector_space(self) -> bool:
        """True when every independent joint is a 1-DOF revolute or prismatic one, so that
        ``q + Δq`` integrates a velocity ``Δq``."""
        return all(j.kind in ("revolute", "prismatic") for j in self.independent)

    # -- lookups --------------------------------------------------------------------------------
    def joint(self, name: str) -> Joint:
        """The :class:`Joint` called ``name`` (raises :class:`JointNotFoundError`)."""
        try:
            return self._by_name[name]
        except KeyError:
            raise JointNotFoundError(name, [j.name for j in self.joints], where=self.name) from None

    def value_index(self, name: str) -> int:
        """Position of the joint value ``name`` (a joint name, or ``BASE.x`` style)."""
        try:
            return self._value_index[name]
        except KeyError:
            raise JointNotFoundError(name, list(self.value_names), where=self.name) from None

    def value_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """Lower and upper limits of each joint value [rad or m]; ±inf where there are none.

        A joint value is bounded when its ``q`` entry is that value (revolute, prismatic,
        translation) and the URDF gives limits; URDF "unbounded" limits (±1.8e308, or anything
        beyond 1e10) count as none, as do continuous joints and the angles and position of a
        floating base.
        """
        lower = np.full(self.n_values, -np.inf)
        upper = np.full(self.n_values, np.inf)
        lo_q, hi_q = self.model.lowerPositionLimit, self.model.upperPositionLimit
        k = 0
        for j in self.independent:
            n = len(j.value_names)
            if j.kind not in _MANIFOLD_KINDS and n == j.nq:
                lo, hi = lo_q[j.idx_q : j.idx_q + n], hi_q[j.idx_q : j.idx_q + n]
                bounded = (np.abs(lo) < 1e10) & (np.abs(hi) < 1e10)
                lower[k : k + n] = np.where(bounded, lo, -np.inf)
                upper[k : k + n] = np.where(bounded, hi, np.inf)
            k += n
        return lower, upper

    # -- configurations -------------------------------------------------------------------------
    def neutral(self) -> np.ndarray:
        """Pinocchio's neutral ``q`` with each revolute and prismatic entry clipped into its
        limits (a knee whose range excludes 0 starts at its nearest limit). A new array."""
        return self._neutral.copy()

    @cached_property
    def _neutral(self) -> np.ndarray:
        # Built once: closed-form solvers ask for it on every call without a reference posture.
        q = pin.neutral(self.model)
        i = self._scalar_q
        if i.size:
            q[i] = np.clip(q[i], self.model.lowerPositionLimit[i], self.model.upperPositionLimit[i])
        return q

    @cached_property
    def _scalar_q(self) -> np.ndarray:
        """The ``q`` entries of revolute and prismatic joints (int array)."""
        kinds = ("revolute", "prismatic")
        return np.array([j.idx_q for j in self.joints if j.kind in kinds], dtype=int)

    def random_q(self, rng: np.random.Generator) -> np.ndarray:
        """A uniformly random ``q`` within the joint limits; unbounded entries (free-flyer
        translations, prismatic joints without limits) in [−1, 1] m, continuous joints over
        the full turn, and rotations uniform on the sphere of unit quaternions."""
        lo_q, hi_q = self.model.lowerPositionLimit, self.model.upperPositionLimit
        if self.model.nq == self.model.nv:
            return rng.uniform(
                np.where(np.isfinite(lo_q), lo_q, -1), np.where(np.isfinite(hi_q), hi_q, 1)
            )
        # Joint values, then Pinocchio's q: unit pairs and quaternions stay on the manifold.
        values = np.empty(self.n_values)
        lower, upper = self.value_bounds()
        k = 0
        for joint in self.independent:
            n = len(joint.value_names)
            values[k : k + n] = _random_values(joint.kind, lower[k : k + n], upper[k : k + n], rng)
            k += n
        return self.to_q(values)

    # -- conversions ----------------------------------------------------------------------------
    def to_q(self, values: Sequence[float] | np.ndarray) -> np.ndarray:
        """Pinocchio's ``q`` for the joint values ``values`` (``n_values`` numbers)."""
        v = self._vector(values, self.n_values, "joint values", self.value_names)
        if self.identity:
            return v
        q = np.empty(self.model.nq)
        k = 0
        for j in self.independent:
            n = len(j.value_names)
            part = v[k : k + n]
            k += n
            q[j.idx_q : j.idx_q + j.nq] = _to_q_entries(j.kind, part)
        return q

    def to_values(self, q: Sequence[float] | np.ndarray) -> np.ndarray:
        """The joint values of the configuration ``q`` (checked, see :meth:`check_q`)."""
        q = self.check_q(q)
        if self.identity:
            return q.copy()
        out = []
        for j in self.independent:
            out.extend(_to_values(j.kind, q[j.idx_q : j.idx_q + j.nq]))
        return np.array(out, dtype=float)

    def from_mapping(
        self, values: Mapping[str, float], base: Sequence[float] | np.ndarray | None = None
    ) -> np.ndarray:
        """Joint values with the named entries set and the rest from ``base`` (neutral)."""
        out = (
            self.to_values(pin.neutral(self.model))
            if base is None
            else self._vector(base, self.n_values, "joint values", self.value_names)
        )
        out = out.copy()
        for name, value in values.items():
            if name not in self._value_index and name in self._by_name:
                joint = self._by_name[name]
                if joint.kind == "mimic":
                    raise ConfigurationError(
                        f"{self.name}: joint {name!r} is a mimic of {joint.leader!r} and follows "
                        f"it; set {joint.leader}=… instead"
                    )
                raise ConfigurationError(
                    f"{self.name}: joint {name!r} ({joint.kind}) has several values; set "
                    f"{', '.join(joint.value_names)}"
                )
            out[self.value_index(name)] = float(value)
        return self._vector(out, self.n_values, "joint values", self.value_names)

    # -- validation -----------------------------------------------------------------------------
    def check_q(self, q: Sequence[float] | np.ndarray) -> np.ndarray:
        """``q`` as a float array of ``nq`` finite entries on the configuration manifold.

        A continuous pair or a quaternion within :data:`UNIT_TOLERANCE` of unit length is
        renormalised; further off (``(0.5, 0)``, ``(0, 0, 0, 0)``) it is refused, since Pinocchio
        would otherwise scale the rotation by its length.
        """
        what = "joint values" if self.identity else "configuration entries"
        q = self._vector(q, self.model.nq, what, self.q_names)
        for j in self._manifold:
            sl = slice(
                j.idx_q + (3 if j.kind == "floating" else 2 if j.kind == "planar" else 0),
                j.idx_q + j.nq,
            )
            part = q[sl]
            norm = math.sqrt(float(part @ part))
            if abs(norm - 1.0) > UNIT_TOLERANCE:
                what = "(cos θ, sin θ)" if j.kind in ("continuous", "planar") else "quaternion"
                raise ConfigurationError(
                    f"{self.name}: the {what} of {j.kind} joint {j.name!r} is "
                    f"{_fmt(part)}, of length {norm:.6g}, not 1: it is not a rotation; give "
                    f"joint values instead ({', '.join(j.value_names)} in {j.unit})",
                    expected=self.model.nq,
                    got=q.tolist(),
                )
            q[sl] = part / norm
        return q

    def _vector(self, values: object, size: int, what: str, names: Sequence[str]) -> np.ndarray:
        try:
            arr = np.array(values, dtype=float).reshape(-1)
        except (TypeError, ValueError) as exc:
            raise ConfigurationError(
                f"{self.name}: {what} must be {size} numbers, got {values!r}",
                expected=size,
                got=values,
            ) from exc
        if arr.shape[0] != size:
            listed = ", ".join(names) or "none: the robot has no joints"
            raise ConfigurationError(
                f"{self.name} expects {size} {what} ({listed}), got {arr.shape[0]}",
                expected=size,
                got=arr.shape[0],
            )
        bad = ~np.isfinite(arr)
        if bad.any():
            which = ", ".join(f"{names[i]}={arr[i]}" for i in np.flatnonzero(bad).tolist())
            raise ConfigurationError(
                f"{self.name}: {what} must be finite numbers; got {which}",
                expected=size,
                got=arr.tolist(),
            )
        return arr


def _random_values(
    kind: str, lower: np.ndarray, upper: np.ndarray, rng: np.random.Generator
) -> np.ndarray:
    """Random joint values of one joint of ``kind`` with value bounds ``lower``, ``upper``."""
    if kind in ("floating", "spherical"):
        quat = rng.normal(size=4)  # a uniform rotation
        rpy = pin.rpy.matrixToRpy(pin.Quaternion(quat / np.linalg.norm(quat)).matrix())
        return rpy if lower.size == 3 else np.r_[rng.uniform(-1, 1, 3), rpy]
    if kind == "continuous":
        return np.array([rng.uniform(-np.pi, np.pi)])
    if kind == "planar":
        return np.r_[rng.uniform(-1, 1, 2), rng.uniform(-np.pi, np.pi)]
    # within the limits; [−1, 1] where the URDF gives none
    bounded = np.isfinite(lower) & np.isfinite(upper)
    return rng.uniform(np.where(bounded, lower, -1), np.where(bounded, upper, 1))


def _fmt(values: np.ndarray) -> str:
    return "(" + ", ".join(f"{v:g}" for v in values) + ")"


def _to_q_entries(kind: str, v: np.ndarray) -> np.ndarray:
    if kind == "continuous":
        return np.array([math.cos(v[0]), math.sin(v[0])])
    if kind == "floating":
        quat = pin.Quaternion(pin.rpy.rpyToMatrix(*v[3:6])).coeffs()  # (x, y, z, w)
        return np.concatenate([v[:3], quat])
    if kind == "spherical":
        return pin.Quaternion(pin.rpy.rpyToMatrix(*v[:3])).coeffs()
    if kind == "planar":
        return np.array([v[0], v[1], math.cos(v[2]), math.sin(v[2])])
    return v


def _to_values(kind: str, entries: np.ndarray) -> list[float]:
    if kind == "continuous":
        return [math.atan2(entries[1], entries[0])]
    if kind == "floating":
        rotation = pin.Quaternion(entries[3:7].reshape(4, 1)).matrix()
        return [*entries[:3].tolist(), *pin.rpy.matrixToRpy(rotation).tolist()]
    if kind == "spherical":
        return pin.rpy.matrixToRpy(pin.Quaternion(entries.reshape(4, 1)).matrix()).tolist()
    if kind == "planar":
        return [entries[0], entries[1], math.atan2(entries[3], entries[2])]
    return entries.tolist()
