"""Frame triads: x/y/z bars (red, green, blue) at frames of a robot, posed with it.

A viewer's triads live under ``<root>/frames/<frame>/{x,y,z}``: each frame node carries the
frame's world pose, its three bars are fixed in it.
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any

import numpy as np

from kinframe.robot import Robot
from kinframe.viz import shapes

__all__ = ["WORLD", "FrameTriads", "draw_axes"]

#: Frame name accepted by :meth:`kinframe.viz.Viewer.add_frames` for the world origin.
WORLD = "world"


def draw_axes(visualizer: Any, path: str, length: float, radius: float) -> None:
    """Bars of ``length`` and ``radius`` [m] along x, y and z of the node at ``path``."""
    for k, (axis, rgb) in enumerate(zip("xyz", shapes.AXIS_COLORS, strict=True)):
        end = np.zeros(3)
        end[k] = length
        node = visualizer[f"{path}/{axis}"]
        node.set_object(shapes.bar(radius, rgb))
        node.set_transform(shapes.segment_transform(np.zeros(3), end))


class FrameTriads:
    """The triads one viewer shows: frame name → axis length [m], under ``<root>/frames``.

    The world triad is the frame ``"world"`` (:data:`WORLD`) unless the model has a frame of
    that name.
    """

    def __init__(self, robot: Robot, visualizer: Any, root: str) -> None:
        self.robot = robot
        self._vis = visualizer
        self._root = root
        self.lengths: dict[str, float] = {}

    def __bool__(self) -> bool:
        return bool(self.lengths)

    def names(self, frames: Iterable[str] | str) -> list[str]:
        """The frame names ``frames`` stands for (``"all"``: every frame), checked.

        Raises:
            FrameNotFoundError: a name is not a frame of the robot (the message lists them).
        """
        if isinstance(frames, str):
            names = self.robot.frame_names if frames == "all" else [frames]
        else:
            names = list(frames)
        for name in names:
            if not self.is_world(name):
                self.robot.frame_id(name)  # FrameNotFoundError with close matches
        return list(names)

    def add(self, names: Iterable[str], length: float) -> None:
        """Draw triads with axes of ``length`` [m] at the (checked) frames ``names``."""
        for name in names:
            draw_axes(self._vis, self.path(name), length, length / 30)
            self.lengths[name] = length

    def forget(self, frame: str) -> None:
        """Stop posing the triad of ``frame`` (every triad when ``frame`` is empty)."""
        self.lengths = {k: v for k, v in self.lengths.items() if frame and k != frame}

    def is_world(self, name: str) -> bool:
        """True when ``name`` is the world origin rather than a frame of the model."""
        return name == WORLD and WORLD not in self.robot.frame_names

    def path(self, name: str) -> str:
        """Scene path (below the visualizer) of the triad at frame ``name``."""
        return f"{self._root}/frames/{name.replace('/', '_')}"

    def transforms(self, q: np.ndarray) -> dict[str, np.ndarray]:
        """Scene path → 4×4 world pose of every triad at ``q``."""
        placements = self.robot.frame_placements(q) if self.lengths else {}
        return {
            self.path(name): np.eye(4) if self.is_world(name) else placements[name].copy()
            for name in self.lengths
        }

    def points(self, q: np.ndarray) -> np.ndarray:
        """Origins and axis tips of the triads at ``q`` (world frame [m]), shape (4·n, 3)."""
        tips = np.vstack([np.zeros(3), np.eye(3)])
        transforms = self.transforms(q).values()
        return np.vstack(
            [
                (length * tips) @ T[:3, :3].T + T[:3, 3]
                for length, T in zip(self.lengths.values(), transforms, strict=True)
            ]
        )

    def place(self, q: np.ndarray) -> None:
        """Pose every triad at ``q``."""
        for path, T in self.transforms(q).items():
            self._vis[path].set_transform(T)
