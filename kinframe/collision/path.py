"""Joint-space paths checked for collisions with a stated guarantee, not a fixed sample count.

A segment ``q(s) = q_a ⊕ s·Δv`` (``Δv = q_b ⊖ q_a``, Pinocchio's ``difference``, s in [0, 1])
moves every point of a body at most ``Σ_j c_j |Δv_j|`` over the whole segment, where ``c_j`` is
1 for a translational coordinate of joint ``j`` and, for a rotational one, an upper bound on the
point's distance to that joint's origin: the lengths of the joint placements down the chain,
the travel of the prismatic joints between, and the geometry's own bounding sphere. The bound
holds for every configuration (it never reads the angles), so it is computed once per robot.

The segment is sampled so that between two samples no point of any body moves more than
``resolution`` [m]; every sample is checked at the padding. Any configuration of the segment is
then within ``resolution / 2`` of a sample for every body, so two bodies (or a body and an
obstacle) come no closer than ``padding − resolution`` anywhere along it. With the default
``resolution = padding`` (when the padding is positive) a free verdict means *no contact on the
whole segment*; with no padding it means no penetration deeper than the resolution was missed,
so nothing thicker than that can be passed through.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin

from kinframe.exceptions import ConfigurationError

if TYPE_CHECKING:
    from collections.abc import Iterator

    from kinframe.collision.checker import CollisionChecker, Contact

__all__ = [
    "DEFAULT_RESOLUTION",
    "PathCheck",
    "check_segment",
    "check_waypoints",
    "sweep_bound",
    "waypoint_samples",
]

#: The step [m] of a path check without padding: no point moves more than this between samples.
DEFAULT_RESOLUTION = 0.002

_ROTATIONAL = {"revolute", "continuous"}
# Tangent-space layout of the multi-dof joints: which velocity components are translations.
_LINEAR = {
    "floating": (True, True, True, False, False, False),
    "planar": (True, True, False),
    "spherical": (False, False, False),
    "translation": (True, True, True),
}


@dataclass(frozen=True)
class PathCheck:
    """The verdict on a joint path.

    Attributes:
        free: no sample collides.
        s: where the first collision is (0..1 along a segment; along waypoints, ``k + s`` on
            segment ``k``), ``None`` when free.
        q: the first colliding configuration, ``None`` when free.
        contact: the closest colliding pair there, ``None`` when free.
        samples: configurations checked.
        resolution: the most any body point moves between two samples [m].
        clearance: ``padding − resolution`` [m]: the distance every checked pair keeps along the
            whole path when ``free`` (negative: only penetrations deeper than that are excluded).
        segments: how many straight segments the path has.
    """

    free: bool
    s: float | None
    q: np.ndarray | None
    contact: Contact | None
    samples: int
    resolution: float
    clearance: float
    segments: int = 1

    def describe(self) -> str:
        """One line: free, or which pair collides where."""
        if self.free:
            return f"free ({self.samples} samples, step {self.resolution * 1000:.1f} mm)"
        s = self.s or 0.0
        if self.segments > 1:
            k = min(int(s), self.segments - 1)
            where = f"on segment {k + 1} of {self.segments}, {100 * (s - k):.0f} % along it"
        else:
            where = f"at {100 * s:.0f} % of the path"
        return f"collides {where}: {self.contact}"


def sweep_bound(checker: CollisionChecker) -> np.ndarray:
    """The matrix ``C`` (robot geometries × nv): a body point of geometry ``g`` moves at most
    ``(C @ |Δv|)[g]`` [m] along a segment whose tangent is ``Δv`` (module docstring)."""
    model, geometry = checker.model, checker.geometry
    joints = checker.robot.joint_space.joints
    by_index = {j.index: j for j in joints}
    by_name = {j.name: j for j in joints}
    C = np.zeros((checker._robot_geoms, model.nv))
    for g in range(checker._robot_geoms):
        obj = geometry.geometryObjects[g]
        shape = obj.geometry
        shape.computeLocalAABB()
        reach = float(np.linalg.norm(obj.placement.act(shape.aabb_center))) + shape.aabb_radius
        joint = obj.parentJoint
        while joint > 0:
            _add_joint(C[g], by_index[joint], reach, by_name)
            reach += _link_length(model, by_index[joint], by_name)
            joint = model.parents[joint]
    return C


def _add_joint(row: np.ndarray, joint, reach: float, by_name: dict) -> None:
    """Add joint ``joint``'s coefficients for a point at most ``reach`` [m] from its origin."""
    scale = 1.0
    if joint.kind == "mimic":
        scale, joint = abs(joint.scaling), by_name[joint.leader]
    if joint.kind in _ROTATIONAL:
        row[joint.idx_v] += scale * reach
    elif joint.kind == "prismatic":
        row[joint.idx_v] += scale
    else:
        linear = _LINEAR.get(joint.kind)
        if linear is None:
            raise ConfigurationError(
                f"cannot bound the motion of joint {joint.name!r} ({joint.kind}): give the path "
                "as waypoints close enough together"
            )
        for k, is_linear in enumerate(linear):
            row[joint.idx_v + k] += scale * (1.0 if is_linear else reach)


def _link_length(model: pin.Model, joint, by_name: dict) -> float:
    """The most a point fixed to the parent of ``joint`` is from ``joint``'s origin, beyond the
    placement: the placement's length plus a prismatic joint's travel."""
    length = float(np.linalg.norm(model.jointPlacements[joint.index].translation))
    travel_joint = by_name[joint.leader] if joint.kind == "mimic" else joint
    if travel_joint.kind == "prismatic":
        lo = model.lowerPositionLimit[travel_joint.idx_q]
        hi = model.upperPositionLimit[travel_joint.idx_q]
        scale = abs(joint.scaling) if joint.kind == "mimic" else 1.0
        length += scale * max(abs(lo), abs(hi))
    return length


def check_segment(
    checker: CollisionChecker, q_a: np.ndarray, q_b: np.ndarray, *, resolution: float | None = None
) -> PathCheck:
    """Check the joint-space segment ``q_a → q_b`` (module docstring for the guarantee).

    Args:
        checker: the robot, its scene and padding.
        q_a, q_b: the segment's ends (``nq``).
        resolution: the most a body point moves between samples [m] (default: the padding if
            positive, else :data:`DEFAULT_RESOLUTION`).

    Raises:
        ConfigurationError: a bad configuration, or a joint whose motion cannot be bounded.
    """
    q_a, q_b = checker.robot.check_q(q_a), checker.robot.check_q(q_b)
    step = _resolution(checker, resolution)
    n = _steps(checker, q_a, q_b, step)
    return _sweep(checker, [(q_a, q_b, n)], step)


def check_waypoints(
    checker: CollisionChecker, Q: np.ndarray, *, resolution: float | None = None
) -> PathCheck:
    """Check the piecewise-linear joint path through the rows of ``Q`` (each segment as
    :func:`check_segment` checks it); ``s`` of a collision is ``k + fraction`` on segment k."""
    rows = [checker.robot.check_q(q) for q in np.atleast_2d(np.asarray(Q, dtype=float))]
    step = _resolution(checker, resolution)
    segments = [(a, b, _steps(checker, a, b, step)) for a, b in itertools.pairwise(rows)]
    if not segments:
        segments = [(rows[0], rows[0], 1)]
    return _sweep(checker, segments, step)


def waypoint_samples(
    checker: CollisionChecker, Q: np.ndarray, *, resolution: float | None = None
) -> Iterator[tuple[float, np.ndarray]]:
    """The configurations :func:`check_waypoints` checks along the path through the rows of
    ``Q``, in order, each with where it is (``k + s`` on segment ``k``): between two of them no
    body point moves more than the resolution (module docstring). For a caller that judges
    each sample itself (e.g. that a contact only gets shallower)."""
    rows = [checker.robot.check_q(q) for q in np.atleast_2d(np.asarray(Q, dtype=float))]
    step = _resolution(checker, resolution)
    segments = [(a, b, _steps(checker, a, b, step)) for a, b in itertools.pairwise(rows)]
    for k, (q_a, q_b, n) in enumerate(segments or [(rows[0], rows[0], 1)]):
        for i in range(0 if k == 0 else 1, n + 1):
            yield k + i / n, pin.interpolate(checker.model, q_a, q_b, i / n)


def _resolution(checker: CollisionChecker, resolution: float | None) -> float:
    if resolution is None:
        return checker.padding if checker.padding > 0.0 else DEFAULT_RESOLUTION
    if not (math.isfinite(resolution) and resolution > 0.0):
        raise ConfigurationError(f"resolution is a positive distance [m], got {resolution!r}")
    return float(resolution)


def _steps(checker: CollisionChecker, q_a: np.ndarray, q_b: np.ndarray, step: float) -> int:
    if checker._bound is None:
        checker._bound = sweep_bound(checker)
    bound: np.ndarray = checker._bound
    dv = np.abs(pin.difference(checker.model, q_a, q_b))
    travel = float(np.max(bound @ dv)) if bound.size else 0.0
    return max(1, math.ceil(travel / step))


def _sweep(checker: CollisionChecker, segments, step: float) -> PathCheck:
    samples = 0
    for k, (q_a, q_b, n) in enumerate(segments):
        for i in range(0 if k == 0 else 1, n + 1):
            s = i / n
            q = pin.interpolate(checker.model, q_a, q_b, s)
            samples += 1
            if checker.in_collision(q):
                contacts = checker.collisions(q)
                where = s if len(segments) == 1 else k + s
                return PathCheck(
                    False,
                    where,
                    q,
                    contacts[0] if contacts else None,
                    samples,
                    step,
                    checker.padding - step,
                    len(segments),
                )
    return PathCheck(True, None, None, None, samples, step, checker.padding - step, len(segments))
