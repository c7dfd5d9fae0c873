"""A graph of named coordinate frames (section 3.3, Figure 3.5).

Frames such as *world*, *base*, *wrist*, *tool*, *object*, *goal*, *station* and *camera* are nodes;
every known relative transform is an edge. :meth:`FrameGraph.transform` answers ``T_ab`` for any two
connected frames by chaining known transforms and inverting them (closed form) where an edge is
walked backwards — exactly the bookkeeping of homework exercises 3 and 4.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Iterator, Sequence
from itertools import pairwise

import numpy as np
import pinocchio as pin

from kinframe.exceptions import FrameNotFoundError, KinframeError, NotConnectedError
from kinframe.transforms import as_transform, inverse, transform_point

__all__ = ["FrameGraph"]


class FrameGraph:
    """Named frames linked by known homogeneous transforms.

    Example:
        >>> g = FrameGraph()
        >>> g.add("world", "A", T_WA)          # T_WA maps A coordinates into world coordinates
        >>> g.add("world", "B", T_WB)
        >>> T_AB = g.transform("A", "B")       # = inverse(T_WA) @ T_WB
    """

    def __init__(self) -> None:
        # _edges[a][b] = T_ab for every known edge, stored in both directions.
        self._edges: dict[str, dict[str, np.ndarray]] = {}

    # -- building -------------------------------------------------------------------------------
    def add_frame(self, name: str) -> None:
        """Declare a frame with no known transform yet."""
        self._edges.setdefault(self._check_name(name), {})

    def add(self, parent: str, child: str, T_parent_child: np.ndarray | pin.SE3) -> None:
        """Record ``T_parent_child`` (pose of ``child`` in ``parent``). Replaces a previous edge."""
        parent, child = self._check_name(parent), self._check_name(child)
        if parent == child:
            raise KinframeError(f"a transform from frame {parent!r} to itself is always identity")
        T = as_transform(T_parent_child)
        self._edges.setdefault(parent, {})[child] = T
        self._edges.setdefault(child, {})[parent] = inverse(T)

    def remove(self, a: str, b: str) -> None:
        """Forget the known transform between ``a`` and ``b``."""
        self._require(a)
        self._require(b)
        if b not in self._edges[a]:
            raise KinframeError(f"no transform is stored between {a!r} and {b!r}")
        del self._edges[a][b]
        del self._edges[b][a]

    # -- queries --------------------------------------------------------------------------------
    @property
    def frames(self) -> list[str]:
        """All frame names, in insertion order."""
        return list(self._edges)

    def __contains__(self, name: object) -> bool:
        return name in self._edges

    def __iter__(self) -> Iterator[str]:
        return iter(self._edges)

    def __len__(self) -> int:
        return len(self._edges)

    def path(self, a: str, b: str) -> list[str]:
        """Shortest chain of frames from ``a`` to ``b`` (inclusive)."""
        self._require(a)
        self._require(b)
        previous: dict[str, str | None] = {a: None}
        queue = deque([a])
        while queue:
            node = queue.popleft()
            if node == b:
                chain = [b]
                while (before := previous[chain[-1]]) is not None:
                    chain.append(before)
                return chain[::-1]
            for nxt in self._edges[node]:
                if nxt not in previous:
                    previous[nxt] = node
                    queue.append(nxt)
        raise NotConnectedError(a, b, sorted(f for f in previous if f != a))

    def connected(self, a: str, b: str) -> bool:
        """True if a chain of known transforms links ``a`` and ``b``."""
        try:
            self.path(a, b)
        except NotConnectedError:
            return False
        return True

    def transform(self, a: str, b: str) -> np.ndarray:
        """``T_ab``: the pose of frame ``b`` written in frame ``a`` (4×4)."""
        chain = self.path(a, b)
        T = np.eye(4)
        for u, v in pairwise(chain):
            T = T @ self._edges[u][v]
        return T

    def se3(self, a: str, b: str) -> pin.SE3:
        """``T_ab`` as a :class:`pinocchio.SE3`."""
        T = self.transform(a, b)
        return pin.SE3(T[:3, :3].copy(), T[:3, 3].copy())

    def point(self, point: Sequence[float], in_frame: str, to_frame: str) -> np.ndarray:
        """Coordinates [m] in ``to_frame`` of a point given in ``in_frame``."""
        return transform_point(self.transform(to_frame, in_frame), point)

    # -- helpers --------------------------------------------------------------------------------
    @staticmethod
    def _check_name(name: str) -> str:
        if not isinstance(name, str) or not name.strip():
            raise KinframeError(f"a frame name must be a non-empty string, got {name!r}")
        return name

    def _require(self, name: str) -> None:
        if name not in self._edges:
            raise FrameNotFoundError(name, self.frames, where="the frame graph")

    def __repr__(self) -> str:
        n_edges = sum(len(v) for v in self._edges.values()) // 2
        return f"FrameGraph({len(self)} frames, {n_edges} transforms)"
