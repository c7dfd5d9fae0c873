"""The joints that move one frame, and what follows from them.

A :class:`Chain` is the one home of the facts every solver, metric and plot asks about a frame:
which joints move it (base outward), where their entries sit in ``q`` and their columns in a
Jacobian, their kinds, and a ball that contains every position the frame can reach. A
:class:`~kinframe.Robot` hands one out per frame (:meth:`kinframe.Robot.chain`), built once.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np
import pinocchio as pin

from kinframe.joints import Joint, JointSpace

__all__ = ["Chain"]

# Joint kinds that keep the distance from their origin to the next joint origin constant.
_ROTATING = ("revolute", "continuous", "spherical")


@dataclass(frozen=True, eq=False)
class Chain:
    """The joints that move ``frame``, base outward.

    Attributes:
        frame: the frame's name.
        frame_id: its Pinocchio frame index.
        joints: the joints that move it, base outward (the universe left out; mimic joints
            included: they move the frame through their leader).
        joint_space: the joints of the whole model (:class:`~kinframe.joints.JointSpace`).
    """

    frame: str
    frame_id: int
    joints: tuple[Joint, ...]
    joint_space: JointSpace

    @classmethod
    def of(cls, joint_space: JointSpace, frame: str, frame_id: int) -> Chain:
        """The chain of ``frame`` (Pinocchio frame index ``frame_id``) of ``joint_space``'s
        model."""
        model = joint_space.model
        by_index = {j.index: j for j in joint_space.joints}
        parent = model.frames[frame_id].parentJoint
        joints = tuple(by_index[int(j)] for j in model.supports[parent] if j != 0)
        return cls(frame, frame_id, joints, joint_space)

    @property
    def model(self) -> pin.Model:
        """The Pinocchio model."""
        return self.joint_space.model

    # -- indices --------------------------------------------------------------------------------
    @cached_property
    def joint_ids(self) -> tuple[int, ...]:
        """Pinocchio joint indices, base outward."""
        return tuple(j.index for j in self.joints)

    @cached_property
    def independent(self) -> tuple[Joint, ...]:
        """The joints whose own values move the frame: the chain's non-mimic joints, plus the
        leader of each mimic joint in the chain (in ``q`` order)."""
        names = {j.name for j in self.joints if j.kind != "mimic"}
        names |= {j.leader for j in self.joints if j.kind == "mimic" and j.leader}
        own = [j for j in self.joints if j.name in names]
        leaders = [self.joint_space.joint(n) for n in names - {j.name for j in own}]
        return tuple(sorted({*own, *leaders}, key=lambda j: j.idx_q))

    @cached_property
    def q_indices(self) -> np.ndarray:
        """The entries of ``q`` that move the frame (int array, ascending)."""
        return np.array(
            [i for j in self.independent for i in range(j.idx_q, j.idx_q + j.nq)], dtype=int
        )

    @cached_property
    def v_indices(self) -> np.ndarray:
        """The Jacobian columns that move the frame (int array, ascending)."""
        return np.array(
            [i for j in self.independent for i in range(j.idx_v, j.idx_v + j.nv)], dtype=int
        )

    @property
    def kinds(self) -> tuple[str, ...]:
        """The kind of each joint of :attr:`joints` (see :data:`kinframe.joints.JOINT_KINDS`)."""
        return tuple(j.kind for j in self.joints)

    @property
    def names(self) -> tuple[str, ...]:
        """The name of each joint of :attr:`joints`, base outward."""
        return tuple(j.name for j in self.joints)

    def __len__(self) -> int:
        return len(self.joints)

    # -- reach ----------------------------------------------------------------------------------
    @cached_property
    def origin(self) -> np.ndarray:
        """World position [m] of the first joint's origin (the frame's own position when no
        joint moves it)."""
        if not self.joints:
            return self.model.frames[self.frame_id].placement.translation.copy()
        return self.model.jointPlacements[self.joints[0].index].translation.copy()

    @cached_property
    def reach(self) -> float | None:
        """Radius [m] of a ball about :attr:`origin` that holds every reachable position of the
        frame; ``None`` when the chain's travel is unbounded (a floating or planar base, a
        prismatic joint without limits).

        By the triangle inequality along the chain: a rotating joint keeps the distance from
        its origin to the next joint origin constant, a prismatic one adds at most its stroke.
        """
        if not self.joints:
            return 0.0  # the frame is fixed in the world: it reaches its own position only
        model = self.model
        radius = float(np.linalg.norm(model.frames[self.frame_id].placement.translation))
        for k, joint in enumerate(self.joints):
            if k > 0:
                radius += float(np.linalg.norm(model.jointPlacements[joint.index].translation))
            stroke = self._stroke(joint)
            if stroke is None:
                return None
            radius += stroke
        return radius

    def _stroke(self, joint: Joint) -> float | None:
        """How far ``joint`` moves its child's origin along its axis at most [m] (0 for a
        rotating joint), ``None`` when unbounded."""
        kind, scale, offset = joint.kind, 1.0, 0.0
        if kind == "mimic":
            leader = self.joint_space.joint(joint.leader or "")
            kind, scale, offset = leader.kind, joint.scaling, joint.offset
            joint = leader
        if kind in _ROTATING:
            return 0.0
        if kind != "prismatic":
            return None
        lo = self.model.lowerPositionLimit[joint.idx_q]
        hi = self.model.upperPositionLimit[joint.idx_q]
        stroke = abs(scale) * max(abs(lo), abs(hi)) + abs(offset)
        return float(stroke) if math.isfinite(stroke) and stroke < 1e10 else None
