"""The end effector of a robot, read from the structure of its Pinocchio model.

A URDF does not say which frame is the tool. This module infers it from the kinematic tree
alone, so that any robot gets a sensible default frame without a table of robot names:

* **Chains.** Every joint of the model moves (Pinocchio turns fixed URDF joints into frames);
  mimic joints (``nq = 0``) move too. A chain's *length* is the number of such joints from the
  root, not counting a floating base (free-flyer or planar root joint), which every chain shares.
* **Fingers.** A *hand* is a joint whose rigid body carries only short branches: two or more
  sibling branches of at most two joints each (or longer, if every joint of the branch is named
  like a finger: ``finger``, ``thumb``, ``index``, ``knuckle``, ``jaw``, …), or one unbranched
  branch of at most two joints named like a gripper's (``gripper_left_joint``). A branch is
  always shorter than the chain that carries it, which keeps two arms on a torso from being
  read as fingers, and the highest joint that qualifies is the hand. The joints of its
  branches are the gripper's finger joints; they cannot move the tool, so chains end at the
  hand.
* **Sensors.** A frame named like a sensor (``camera``, ``imu``, ``laser``, ``lidar``, ``sonar``,
  ``radar``, ``rgbd``, ``depth``, ``optical``, ``gps``, ``ft``, …) with no joint below it is
  never a tool, unless its name also says tool (``wrist_ft_tool_link``: the tool side of a
  force-torque sensor).
* **Tips.** Each chain tip is a joint with no further (non-finger) joint below it; its tool
  frame is the best of the frames fixed to it: a conventional tool name first (``tcp`` /
  ``grasp`` → ``tool`` → ``end_effector`` / ``ee`` → ``flange`` → ``gripper`` → ``hand`` /
  ``palm`` → ``foot`` / ``sole`` → ``tip``), then a frame at or below the hand's branching
  point, then a leaf, then the one farthest from the joint.
* **Default.** The tip of the longest chain; ties go to the conventional tool name, then to the
  model's order (the first of two equal arms, e.g. the left one when the URDF lists it first).

Every function here is a pure function of a :class:`pinocchio.Model`.
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
import pinocchio as pin

from kinframe.exceptions import KinframeError
from kinframe.joints import joint_kind

__all__ = ["end_effector_frame", "gripper_joints", "tool_frame_candidates"]

# Kinds of root joint that place the whole robot in the world: shared by every chain, so not
# counted.
_BASE_KINDS = frozenset({"floating", "planar", "translation"})

# A branch at most this long is short enough to be a gripper finger whatever its name.
_SHORT_BRANCH = 2

_SENSOR_WORDS = frozenset(
    {
        "accel",
        "accelerometer",
        "barometer",
        "cam",
        "camera",
        "depth",
        "force",
        "ft",
        "gnss",
        "gps",
        "gyro",
        "gyroscope",
        "hokuyo",
        "imu",
        "infrared",
        "ir",
        "kinect",
        "laser",
        "lidar",
        "livox",
        "magnetometer",
        "optical",
        "ouster",
        "radar",
        "range",
        "rangefinder",
        "realsense",
        "rgb",
        "rgbd",
        "scan",
        "scanner",
        "sensor",
        "sensors",
        "sonar",
        "stereo",
        "thermal",
        "tof",
        "torque",
        "ultra",
        "ultrasonic",
        "ultrasound",
        "velodyne",
        "wrench",
        "xtion",
        "zed",
    }
)

# Words that name a part of a finger ("gripper" or "hand" alone name the hand, not a finger).
_FINGER_PART_WORDS = frozenset(
    {
        "claw",
        "digit",
        "finger",
        "fingers",
        "fingertip",
        "jaw",
        "jaws",
        "knuckle",
        "phalanx",
        "thumb",
    }
)
# Words of a gripper's moving joint ("gripper_left_joint", "jointGripper").
_GRIPPER_WORDS = _FINGER_PART_WORDS | {"grip", "gripper"}
# Words of the fingers of a hand, weaker alone ("middle_cervical_x" is a neck joint), so only
# read on two or more sibling branches.
_HAND_FINGER_WORDS = _GRIPPER_WORDS | {"index", "little", "middle", "pinky", "ring"}

# Conventional tool-frame words, best first; a name takes the rank of its best word.
_TOOL_TIERS: tuple[frozenset[str], ...] = (
    frozenset({"tcp", "grasp", "grasping"}),
    frozenset({"tool"}),
    frozenset({"ee", "eef", "effector", "endeffector", "end_effector"}),
    frozenset({"flange"}),
    frozenset({"gripper"}),
    frozenset({"hand", "palm"}),
    frozenset({"foot", "feet", "sole", "toe"}),
    frozenset({"tip", "fingertip"}),
)
_TOOL_RANK = {word: rank for rank, words in enumerate(_TOOL_TIERS) for word in words}
# Ranks of names with no tool word: plain names, then names of finger parts (a finger fixed to
# the hand, as on some Kinova models, is still a finger).
_PLAIN = len(_TOOL_TIERS)
_FINGER_PART = _PLAIN + 1
# Names ranked at most this are listed as candidates even when they are not chain tips.
_LISTED_RANK = _TOOL_RANK["palm"]

_CANDIDATE_TYPES = (pin.FrameType.BODY, pin.FrameType.OP_FRAME)


@lru_cache(maxsize=4096)
def _name_words(name: str) -> tuple[str, ...]:
    """Lower-case words of a frame or joint name (``"TorsoIMULink"`` → torso, imu, link).

    Splits at non-alphanumeric characters, camelCase humps and letter/digit boundaries.
    """
    spaced = re.sub(r"([a-z0-9])([A-Z])", r"\1 \2", name)
    spaced = re.sub(r"([A-Z]+)([A-Z][a-z])", r"\1 \2", spaced)
    spaced = re.sub(r"([A-Za-z])([0-9])|([0-9])([A-Za-z])", r"\1\3 \2\4", spaced)
    words = tuple(w.lower() for w in re.split(r"[^A-Za-z0-9]+", spaced) if w)
    # "end_effector" and "end-effector" also read as one word.
    joined = "_".join(words)
    return (*words, "end_effector") if "end_effector" in joined else words


def _tool_rank(name: str) -> int:
    words = _name_words(name)
    ranks = [_TOOL_RANK[w] for w in words if w in _TOOL_RANK]
    if ranks:
        return min(ranks)
    return _FINGER_PART if _FINGER_PART_WORDS.intersection(words) else _PLAIN


def _says_sensor(name: str) -> bool:
    # "wrist_ft_tool_link" is the tool side of a force-torque sensor: a tool, not a sensor.
    if _tool_rank(name) <= _TOOL_RANK["flange"]:
        return False
    return bool(_SENSOR_WORDS.intersection(_name_words(name)))


@dataclass(frozen=True)
class _Structure:
    """What the functions of this module read from one model (indices are Pinocchio's)."""

    depth: tuple[int, ...]  # per joint: moving joints from the root, floating base excluded
    fingers: frozenset[int]  # joint ids of gripper fingers
    hand_frames: dict[int, int]  # joint id of a hand → frame id of its branching point
    tips: tuple[int, ...]  # joint ids of chain tips (no non-finger joint below)
    sensors: frozenset[int]  # frame ids of sensor frames
    frame_parent: tuple[int, ...]  # parent frame id of each frame (the universe frame: itself)
    frame_children: tuple[tuple[int, ...], ...]


@dataclass(frozen=True)
class _JointTree:
    """The joints of a model as a tree (indices are Pinocchio's; 0 is the universe)."""

    parents: list[int]
    children: list[list[int]]
    is_base: list[bool]  # a root joint that places the whole robot (floating, planar base)
    depth: list[int]  # moving joints from the root, floating base excluded
    deepest: list[int]  # length from the root of the longest chain through each joint

    @classmethod
    def of(cls, model: pin.Model) -> _JointTree:
        njoints = model.njoints
        parents = [int(p) for p in model.parents]
        children: list[list[int]] = [[] for _ in range(njoints)]
        for j in range(1, njoints):
            children[parents[j]].append(j)
        is_base = [
            j > 0 and parents[j] == 0 and joint_kind(model.joints[j]) in _BASE_KINDS
            for j in range(njoints)
        ]
        # Pinocchio numbers every joint after its parent: one pass down, one pass up.
        depth = [0] * njoints
        for j in range(1, njoints):
            depth[j] = depth[parents[j]] + (0 if is_base[j] else 1)
        deepest = depth.copy()
        for j in range(njoints - 1, 0, -1):
            deepest[parents[j]] = max(deepest[parents[j]], deepest[j])
        return cls(parents, children, is_base, depth, deepest)

    def subtree(self, j: int) -> list[int]:
        """``j`` and every joint below it (``j`` first)."""
        out, stack = [], [j]
        while stack:
            out.append(stack.pop())
            stack.extend(self.children[out[-1]])
        return out


@dataclass(frozen=True)
class _FrameTree:
    """The frames of a model as a tree, and the frame of each joint."""

    parent: list[int]  # parent frame id of each frame (the universe frame: itself)
    children: list[list[int]]
    of_joint: dict[int, int]  # joint id → id of its JOINT frame

    @classmethod
    def of(cls, model: pin.Model) -> _FrameTree:
        frames = list(model.frames)
        nframes = len(frames)
        parent = [int(f.parentFrame) if 0 <= f.parentFrame < nframes else 0 for f in frames]
        parent[0] = 0
        children: list[list[int]] = [[] for _ in range(nframes)]
        for f in range(1, nframes):
            if parent[f] != f:
                children[parent[f]].append(f)
        of_joint = {f.parentJoint: i for i, f in enumerate(frames) if f.type == pin.FrameType.JOINT}
        return cls(parent, children, of_joint)


@dataclass(frozen=True)
class _JointNames:
    """What each joint's name says (per joint id)."""

    finger_part: list[bool]  # a finger's own joint
    gripper: list[bool]  # a gripper's moving joint
    hand_finger: list[bool]  # a finger of a hand (read only on two or more sibling branches)

    @classmethod
    def of(cls, model: pin.Model, frames: _FrameTree) -> _JointNames:
        def words(j: int) -> tuple[str, ...]:
            # The joint's name and that of the link it moves (the body right below its frame).
            own = _name_words(model.names[j])
            for f in frames.children[frames.of_joint[j]] if j in frames.of_joint else ():
                if model.frames[f].type == pin.FrameType.BODY:
                    return (*own, *_name_words(model.frames[f].name))
            return own

        joints = range(model.njoints)
        # A finger's own joint: named like a finger part, or moving a link named like one
        # ("gripper" alone names the hand that a wrist joint turns, not a finger).
        finger_part = [j > 0 and bool(_FINGER_PART_WORDS.intersection(words(j))) for j in joints]
        named = [_name_words(model.names[j]) for j in joints]
        return cls(
            finger_part,
            [finger_part[j] or bool(_GRIPPER_WORDS.intersection(named[j])) for j in joints],
            [finger_part[j] or bool(_HAND_FINGER_WORDS.intersection(named[j])) for j in joints],
        )


def _analyse(model: pin.Model) -> _Structure:
    joints = _JointTree.of(model)
    frames = _FrameTree.of(model)
    fingers, hand_frames = _hands(joints, _JointNames.of(model, frames), frames)
    tips = tuple(
        j
        for j in range(model.njoints)
        if j not in fingers and all(c in fingers for c in joints.children[j])
    )
    return _Structure(
        tuple(joints.depth),
        frozenset(fingers),
        hand_frames,
        tips,
        _sensor_frames(model, frames),
        tuple(frames.parent),
        tuple(tuple(c) for c in frames.children),
    )


def _hands(
    joints: _JointTree, names: _JointNames, frames: _FrameTree
) -> tuple[set[int], dict[int, int]]:
    """The joints of gripper fingers, and for each hand joint the frame its fingers branch
    from."""
    fingers: set[int] = set()
    hand_frames: dict[int, int] = {}
    # Top-down, so that a hand is the highest joint that qualifies and its fingers are not
    # searched again.
    for j in range(len(joints.parents)):
        members = None if j in fingers else _finger_branches(joints, names, j)
        if members is None:
            continue
        for m in members:
            fingers.update(m)
        roots = [frames.parent[frames.of_joint[m[0]]] for m in members if m[0] in frames.of_joint]
        if roots:
            hand_frames[j] = _common_ancestor(frames.parent, roots)
    return fingers, hand_frames


def _finger_branches(joints: _JointTree, names: _JointNames, j: int) -> list[list[int]] | None:
    """The joints of each finger branch when joint ``j`` is a hand, else None."""
    branches = [c for c in joints.children[j] if not joints.is_base[c]]
    if not branches or joints.depth[j] == 0 or names.finger_part[j]:
        return None
    lengths = [joints.deepest[c] - joints.depth[j] for c in branches]
    if max(lengths) >= joints.depth[j]:  # as long as the chain that carries it: an arm
        return None
    members = [joints.subtree(c) for c in branches]
    if len(branches) >= 2:
        is_hand = all(
            n <= _SHORT_BRANCH or all(names.hand_finger[k] for k in m)
            for n, m in zip(lengths, members, strict=True)
        )
    else:
        # One finger alone: a short unbranched chain of gripper joints (a wrist that carries a
        # two-finger gripper is the branch's root, not a finger).
        (m,) = members
        is_hand = (
            lengths[0] <= _SHORT_BRANCH
            and all(len(joints.children[k]) <= 1 for k in m)
            and all(names.gripper[k] for k in m)
        )
    return members if is_hand else None


def _sensor_frames(model: pin.Model, frames: _FrameTree) -> frozenset[int]:
    """The frames whose name says sensor and below which no joint hangs."""
    has_joint_below = [f.type == pin.FrameType.JOINT for f in model.frames]
    for f in reversed(_frames_top_down(frames.children)):
        if has_joint_below[f] and f != 0:
            has_joint_below[frames.parent[f]] = True
    return frozenset(
        f
        for f, frame in enumerate(model.frames)
        if not has_joint_below[f]
        and (frame.type == pin.FrameType.SENSOR or _says_sensor(frame.name))
    )


def _frames_top_down(frame_children: Sequence[Sequence[int]]) -> list[int]:
    order, stack = [], [0]
    while stack:
        order.append(stack.pop())
        stack.extend(frame_children[order[-1]])
    return order


def _frame_ancestors(frame_parent: Sequence[int], frame: int) -> list[int]:
    """``frame`` and its ancestors up to the universe frame, nearest first."""
    chain = [frame]
    while chain[-1] != 0 and len(chain) <= len(frame_parent):
        chain.append(frame_parent[chain[-1]])
    return chain


def _common_ancestor(frame_parent: Sequence[int], frames: list[int]) -> int:
    common = _frame_ancestors(frame_parent, frames[0])
    for f in frames[1:]:
        others = set(_frame_ancestors(frame_parent, f))
        common = [a for a in common if a in others]
    return common[0] if common else 0


def _best_frame(model: pin.Model, s: _Structure, joint: int) -> tuple[int, int] | None:
    """(rank, frame id) of the best tool frame fixed to ``joint``'s body, or None if none."""
    group = [
        f
        for f, frame in enumerate(model.frames)
        if frame.parentJoint == joint and frame.type in _CANDIDATE_TYPES and f not in s.sensors
    ]
    if not group:
        return None
    hand = s.hand_frames.get(joint)
    below_hand = set()
    if hand is not None:
        below_hand = {f for f in group if hand in _frame_ancestors(s.frame_parent, f)}

    def key(f: int) -> tuple:
        leaf = all(c in s.sensors for c in s.frame_children[f])
        # Frame placements are relative to the parent joint: the distance from the joint [m].
        reach = float(np.linalg.norm(model.frames[f].placement.translation))
        return (_tool_rank(model.frames[f].name), f not in below_hand, not leaf, -reach, f)

    best = min(group, key=key)
    return _tool_rank(model.frames[best].name), best


def _ranked(model: pin.Model) -> tuple[list[str], _Structure]:
    """Every candidate tool frame, best first, and the structure they came from."""
    s = _analyse(model)
    tips = []
    for j in s.tips:
        best = _best_frame(model, s, j)
        if best is not None:
            rank, f = best
            tips.append((-s.depth[j], rank, f))
    tips.sort()
    names = list(dict.fromkeys(model.frames[f].name for _, _, f in tips))
    # Then frames with a conventional tool name elsewhere on the chains (not on a finger).
    extras = sorted(
        (_tool_rank(frame.name), -s.depth[frame.parentJoint], f)
        for f, frame in enumerate(model.frames)
        if frame.type in _CANDIDATE_TYPES
        and f not in s.sensors
        and frame.parentJoint not in s.fingers
        and not _FINGER_PART_WORDS.intersection(_name_words(frame.name))
        and _tool_rank(frame.name) <= _LISTED_RANK
    )
    names += [model.frames[f].name for _, _, f in extras if model.frames[f].name not in names]
    return names, s


def end_effector_frame(model: pin.Model) -> str:
    """Name of the frame most likely to be the robot's end effector.

    The tip of the longest chain of moving joints (floating base not counted), skipping sensor
    frames and gripper fingers; see the module docstring for the rules.

    Args:
        model: a Pinocchio model (built from a URDF, with or without mimic joints and a
            floating base).

    Returns:
        A frame name of ``model`` (``"universe"`` for a model with no other frame).
    """
    names, _ = _ranked(model)
    return names[0] if names else model.frames[len(model.frames) - 1].name


def tool_frame_candidates(model: pin.Model, limit: int = 8) -> list[str]:
    """Frames that could be the tool, best first; the first is :func:`end_effector_frame`.

    One frame per chain tip (longest chains first), then other frames with a conventional tool
    name (``tool0``, ``tcp``, ``gripper``, ``hand``, …) that are neither sensors nor fingers.

    Args:
        model: a Pinocchio model.
        limit: at most this many names (≥ 1).

    Returns:
        Frame names of ``model``.

    Raises:
        KinframeError: ``limit`` is below 1.
    """
    if limit < 1:
        raise KinframeError(f"limit must be at least 1 frame, got {limit}")
    names, _ = _ranked(model)
    if not names:
        names = [model.frames[len(model.frames) - 1].name]
    return names[:limit]


def gripper_joints(model: pin.Model) -> list[str]:
    """Joints of the gripper fingers (the short branches at each hand), in model order.

    Mimic finger joints are included: they move with their leader and never move the tool.
    These are the joints to hold still by default when solving for the tool.

    Args:
        model: a Pinocchio model.

    Returns:
        Joint names of ``model`` (empty for a robot without a gripper).
    """
    s = _analyse(model)
    return [model.names[j] for j in sorted(s.fingers)]
