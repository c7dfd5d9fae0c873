"""Errors raised by kinframe.

Every error derives from :class:`KinframeError`, carries the data that caused it, and says in its
message what would have been valid, so that a command-line user gets one clear line and a
programmer can catch one type.
"""

from __future__ import annotations

import difflib
from collections.abc import Iterable, Sequence
from pathlib import Path


class KinframeError(Exception):
    """Root of every error kinframe raises."""


def close_matches(name: str, candidates: Iterable[str], n: int = 5) -> list[str]:
    """Names from ``candidates`` that look like ``name`` (for "did you mean" messages)."""
    candidates = list(candidates)
    matches = difflib.get_close_matches(name, candidates, n=n, cutoff=0.5)
    if not matches:
        lowered = name.lower()
        matches = [c for c in candidates if lowered in c.lower() or c.lower() in lowered][:n]
    return matches


def _listing(names: Sequence[str], limit: int = 12) -> str:
    names = list(names)
    shown = ", ".join(names[:limit])
    if len(names) > limit:
        shown += f", … ({len(names) - limit} more)"
    return shown


class RobotNotFoundError(KinframeError):
    """A robot name is neither bundled, a URDF path, nor an example-robot-data robot."""

    def __init__(self, name: str, available: Sequence[str]):
        self.name = name
        self.available = list(available)
        self.suggestions = close_matches(name, self.available)
        hint = f"did you mean {', '.join(self.suggestions)}? " if self.suggestions else ""
        super().__init__(
            f"unknown robot {name!r}: {hint}give a bundled name, a path to a .urdf file, or an "
            f"example-robot-data name (see `kinframe robots`); available: "
            f"{_listing(self.available, limit=20)}"
        )


class URDFError(KinframeError):
    """A URDF file is missing, unreadable or malformed."""

    def __init__(self, path: str, problem: str):
        self.path = str(path)
        self.problem = problem
        super().__init__(f"cannot load URDF {self.path}: {problem}")


class NameNotFoundError(KinframeError):
    """A name (of a frame, a joint, …) that does not exist; the message suggests close ones."""

    kind = "name"

    def __init__(self, name: str, available: Sequence[str], where: str = "model"):
        self.name = name
        self.available = list(available)
        self.suggestions = close_matches(name, self.available)
        hint = (
            f"did you mean {', '.join(self.suggestions)}?"
            if self.suggestions
            else f"{self.kind}s: {_listing(self.available)}"
        )
        super().__init__(f"{self.kind} {name!r} not found in {where}; {hint}")


class FrameNotFoundError(NameNotFoundError):
    """A frame name does not exist in a model or a frame graph."""

    kind = "frame"


class JointNotFoundError(NameNotFoundError):
    """A joint name does not exist in the model."""

    kind = "joint"


class ConfigurationError(KinframeError):
    """A joint configuration has the wrong size or non-finite entries."""

    def __init__(self, message: str, expected: int | None = None, got: object = None):
        self.expected = expected
        self.got = got
        super().__init__(message)


class NotConnectedError(KinframeError):
    """Two frames of a :class:`~kinframe.FrameGraph` are not linked by any chain of transforms."""

    def __init__(self, source: str, target: str, component: Sequence[str]):
        self.source = source
        self.target = target
        self.component = list(component)
        super().__init__(
            f"no chain of known transforms links frame {source!r} to {target!r}; "
            f"{source!r} is connected only to: {_listing(self.component) or 'nothing'}. "
            f"Add a transform that joins the two groups."
        )


class TransformError(KinframeError):
    """A matrix is not a valid homogeneous transform (or cannot be completed into one)."""


class UnreachableTargetError(KinframeError):
    """An IK target has no solution (out of reach, outside joint limits, or singular)."""

    def __init__(self, message: str, reason: str = "out of reach"):
        self.reason = reason
        super().__init__(message)


class MissingExtraError(KinframeError):
    """An optional dependency is not installed."""

    def __init__(self, module: str, extra: str):
        self.module = module
        self.extra = extra
        super().__init__(
            f"{module} is not installed; install it with: pip install 'kinframe[{extra}]'"
        )


class MeshNotFoundError(KinframeError):
    """A visual mesh of a URDF cannot be found, or Pinocchio cannot load it.

    Attributes:
        uri: the mesh's ``filename`` as the URDF writes it (``package://NAME/…``, a path, …).
        urdf: the URDF file.
        searched: the folders that were searched, in order.
        detail: what was looked for, or Pinocchio's complaint.
        others: how many other meshes of the URDF are missing too.
    """

    def __init__(
        self,
        uri: str,
        urdf: str,
        searched: Sequence[str | Path] = (),
        detail: str = "",
        others: int = 0,
    ):
        self.uri = uri
        self.urdf = str(urdf)
        self.searched = [str(s) for s in searched]
        self.detail = detail or "not found"
        self.others = others
        where = f" in {_listing(self.searched, limit=8)}" if self.searched else ""
        more = f" (and {others} other mesh(es) missing)" if others else ""
        if self.searched:
            fix = (
                "give the folder that holds its package with --package-dir DIR "
                "(Python: package_dirs=[DIR]) or set ROS_PACKAGE_PATH"
            )
        else:  # an absolute path, a file:// URI or a file Pinocchio cannot read
            fix = "fix the mesh or its path in the URDF"
        super().__init__(
            f"mesh {uri!r} of {self.urdf}: {self.detail}{where}{more}; {fix}, "
            f"or show the robot without meshes with --no-visuals"
        )


class MeshOutsideFoldersError(MeshNotFoundError):
    """A visual mesh (or a texture of one) lies outside every folder meshes may be read from.

    Meshes are read only from the URDF's folder (or its package), the package folders its
    ``package://`` URIs resolve to, and the folders given by the user or ``ROS_PACKAGE_PATH``:
    a path that climbs out of them (``../../x.obj``, an absolute path, a symlink) would
    otherwise be read and served to every viewer client.

    Attributes:
        path: the file the URI resolves to, symlinks resolved.
        allowed: the folders meshes may be read from (in ``searched`` too).
    """

    def __init__(self, uri: str, urdf: str, path: str, allowed: Sequence[str | Path]):
        self.uri = uri
        self.urdf = str(urdf)
        self.path = str(path)
        self.allowed = self.searched = [str(a) for a in allowed]
        self.detail = f"resolves to {self.path}, outside the folders meshes may be read from"
        self.others = 0
        KinframeError.__init__(
            self,
            f"mesh {uri!r} of {self.urdf} refused: it resolves to {self.path}, outside the "
            f"folders meshes may be read from ({_listing(self.allowed, limit=8)}); move it "
            f"inside one of them or add its folder with --package-dir DIR (Python: "
            f"package_dirs=[DIR]), or show the robot without meshes with --no-visuals",
        )


class SceneError(KinframeError):
    """A scene file (obstacles of a workcell) cannot be read or describes an impossible obstacle.

    Attributes:
        path: the scene file (``"<scene>"`` for a scene built in Python).
        obstacle: the obstacle's name (or its position ``obstacles[k]``), empty for the file.
        problem: what is wrong and how to fix it.
    """

    def __init__(self, path: str | Path, obstacle: str, problem: str):
        self.path = str(path)
        self.obstacle = obstacle
        self.problem = problem
        where = f", obstacle {obstacle!r}" if obstacle else ""
        super().__init__(f"scene {self.path}{where}: {problem}")


class CollisionError(KinframeError):
    """A configuration or a motion would collide (raised where colliding is refused, e.g. a
    hardware move); ``contact`` is the :class:`kinframe.collision.Contact` (or ``None``)."""

    def __init__(self, message: str, contact: object = None):
        self.contact = contact
        super().__init__(message)
