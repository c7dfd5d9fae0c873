"""Edited copies of a robot's model, for workspace studies (section 3.4).

* :func:`with_link_lengths`: new link lengths along a frame's chain (Figure 3.7 varies l2 / l1);
* :func:`with_planar_wrist`: a revolute wrist about z at a frame's origin (the planar
  counterpart of a spherical wrist).

The copies are new :class:`~kinframe.Robot` objects; the original is never modified. They have
no visual geometry.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import pinocchio as pin

from kinframe.exceptions import KinframeError
from kinframe.registry import RobotSpec
from kinframe.robot import Robot

__all__ = ["ModelEditError", "with_link_lengths", "with_planar_wrist"]


class ModelEditError(KinframeError):
    """A model edit cannot be made as asked (lengths, offsets, a chain without links)."""


def with_link_lengths(robot: Robot, lengths: Sequence[float], frame: str | None = None) -> Robot:
    """A copy of ``robot`` with new link lengths along ``frame``'s chain (each link keeps its
    direction).

    The links are the translations between consecutive joints of the chain and from its last
    joint to ``frame``: for ``planar_2r``, ``lengths = (l1, l2)`` (Figure 3.7 varies l2 / l1).
    Other frames attached to the links keep their placement.
    """
    chain = robot.chain(frame)
    values = np.asarray(lengths, dtype=float).reshape(-1)
    if not chain.joints:
        raise ModelEditError(
            f"{robot.name}: no joint moves frame {chain.frame!r}; no link to scale"
        )
    if values.shape != (len(chain),) or not np.all(values > 0):
        raise ModelEditError(
            f"{robot.name}: give {len(chain)} positive link lengths [m] for frame "
            f"{chain.frame!r}, got {values.tolist()}"
        )
    model = pin.Model(robot.model)
    for joint, length in zip(chain.joint_ids[1:], values[:-1], strict=True):
        link = f"joint {model.names[joint]}"
        model.jointPlacements[joint] = _scaled(model.jointPlacements[joint], length, robot, link)
    tool = model.frames[chain.frame_id]
    tool.placement = _scaled(tool.placement, values[-1], robot, f"frame {chain.frame}")
    model.frames[chain.frame_id] = tool
    name = f"{robot.name}[{', '.join(f'{v:g}' for v in values)}]"
    return Robot(model, spec=RobotSpec(name, chain.frame, robot.planar))


def _scaled(M: pin.SE3, length: float, robot: Robot, link: str) -> pin.SE3:
    """``M`` with its translation scaled to ``length`` [m]."""
    norm = float(np.linalg.norm(M.translation))
    if norm == 0.0:
        raise ModelEditError(f"{robot.name}: the link to {link} has zero length; cannot scale it")
    return pin.SE3(M.rotation, M.translation * (length / norm))


def with_planar_wrist(
    robot: Robot,
    frame: str | None = None,
    *,
    offset: float = 0.0,
    name: str = "wrist",
    limits: tuple[float, float] = (-math.pi, math.pi),
) -> Robot:
    """A copy of a planar robot with a revolute wrist (axis z) at ``frame``'s origin.

    The planar counterpart of a spherical wrist (section 3.4): a joint ``name`` whose axis passes
    through the old endpoint, and a new default frame ``{name}_tool`` at ``offset`` [m] along the
    wrist link. With ``offset = 0`` the endpoint is the wrist centre and every reachable point
    reaches every orientation; an offset shrinks the dextrous workspace by the offset.
    """
    fid = robot.frame_id(frame)
    if not math.isfinite(offset):
        raise ModelEditError(f"the wrist offset must be a finite length [m], got {offset!r}")
    model = pin.Model(robot.model)
    parent = model.frames[fid]
    jid = model.addJoint(
        parent.parentJoint,
        pin.JointModelRZ(),
        parent.placement,
        name,
        np.array([1.0]),
        np.array([2.0]),
        np.array([float(limits[0])]),
        np.array([float(limits[1])]),
    )
    joint_frame = model.addJointFrame(jid, fid)
    model.appendBodyToJoint(jid, pin.Inertia.Zero(), pin.SE3.Identity())
    body = model.addBodyFrame(f"{name}_link", jid, pin.SE3.Identity(), joint_frame)
    tool = f"{name}_tool"
    placement = pin.SE3(np.eye(3), np.array([float(offset), 0.0, 0.0]))
    model.addFrame(pin.Frame(tool, jid, body, placement, pin.FrameType.OP_FRAME))
    spec = RobotSpec(f"{robot.name}+{name}", tool, robot.planar)
    return Robot(model, spec=spec)
