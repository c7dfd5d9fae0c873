"""Scenes: named obstacles fixed in the world frame, read from a small TOML file.

A scene file (metres, radians, world frame)::

    name = "rhino_xr workcell"      # optional
    padding = 0.005                  # optional clearance [m] every check keeps (default 0)

    [[obstacles]]
    name = "table"
    shape = "halfspace"              # the solid is {x : normal · x <= offset}
    normal = [0, 0, 1]
    offset = 0.0
    ignore = ["base_link"]           # links allowed to touch this obstacle (optional)

    [[obstacles]]
    name = "keep_out"
    shape = "box"                    # box: size = [x, y, z], centred on its pose
    size = [0.2, 0.2, 0.3]
    xyz = [0.3, -0.3, 0.15]          # pose of the obstacle's centre (optional, default 0)
    rpy = [0, 0, 0]                  # roll, pitch, yaw [rad] (optional)

Shapes: ``box`` (``size``), ``sphere`` (``radius``), ``cylinder`` and ``capsule``
(``radius``, ``length`` along the obstacle's z), ``halfspace`` (``normal``, ``offset``) and
``mesh`` (``path``, relative to the scene file, and an optional ``scale``). ``color`` (rgba in
0..1) is for the viewer only. Every problem is a :class:`~kinframe.exceptions.SceneError`
naming the file, the obstacle and what to change.
"""

from __future__ import annotations

import math
import sys
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin

from kinframe.exceptions import SceneError

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - Python 3.10
    import tomli as tomllib

__all__ = ["SHAPES", "SLAB_SIZE", "Obstacle", "Scene", "load_scene"]

#: Each shape's required keys (besides ``name`` and ``shape``).
SHAPES: dict[str, tuple[str, ...]] = {
    "box": ("size",),
    "sphere": ("radius",),
    "cylinder": ("radius", "length"),
    "capsule": ("radius", "length"),
    "halfspace": ("normal", "offset"),
    "mesh": ("path",),
}
_OPTIONAL = ("xyz", "rpy", "ignore", "color", "scale")
_DEFAULT_COLOR = (0.55, 0.45, 0.35, 0.6)
#: Width [m] of the slab a half-space is checked as (:meth:`Obstacle.geometry_object`).
SLAB_SIZE = 100.0


@dataclass(frozen=True)
class Obstacle:
    """One obstacle fixed in the world.

    Attributes:
        name: unique within its scene (reports name it).
        shape: one of :data:`SHAPES`.
        params: the shape's dimensions [m]: ``size`` (3,), ``radius``, ``length``,
            ``normal`` (3, unit), ``offset``, ``path`` (a resolved file), ``scale`` (3,).
        placement: 4×4 pose of the obstacle in the world (a half-space's is the identity).
        ignore: links allowed to touch it (an allowed-collision entry).
        color: rgba for the viewer.
    """

    name: str
    shape: str
    params: Mapping[str, Any]
    placement: np.ndarray = field(default_factory=lambda: np.eye(4))
    ignore: tuple[str, ...] = ()
    color: tuple[float, float, float, float] = _DEFAULT_COLOR

    def geometry(self) -> Any:
        """The obstacle as a coal collision geometry (in its own frame)."""
        import coal

        p = self.params
        if self.shape == "box":
            return coal.Box(*p["size"])
        if self.shape == "sphere":
            return coal.Sphere(p["radius"])
        if self.shape == "cylinder":
            return coal.Cylinder(p["radius"], p["length"])
        if self.shape == "capsule":
            return coal.Capsule(p["radius"], p["length"])
        if self.shape == "halfspace":
            return coal.Halfspace(np.asarray(p["normal"], dtype=float), float(p["offset"]))
        loader = coal.MeshLoader()
        return loader.load(str(p["path"]), np.asarray(p["scale"], dtype=float))

    def geometry_object(self) -> pin.GeometryObject:
        """The obstacle as a Pinocchio geometry object on the world (joint 0, frame 0).

        A half-space is checked as a slab :data:`SLAB_SIZE` wide and half as deep below its
        plane: coal tests a mesh against a half-space triangle by triangle (its bounding
        volumes cannot cull an unbounded solid), against a box through the mesh's bounding
        volumes; the answers are the same for anything within :data:`SLAB_SIZE` / 2 of the
        plane's point nearest the origin.
        """
        if self.shape == "halfspace":
            return self._slab()
        obj = pin.GeometryObject(self.name, 0, 0, pin.SE3(self.placement), self.geometry())
        obj.meshColor = np.array(self.color, dtype=float)
        if self.shape == "mesh":
            obj.meshPath = str(self.params["path"])
            obj.meshScale = np.asarray(self.params["scale"], dtype=float)
        return obj

    def _slab(self) -> pin.GeometryObject:
        import coal

        normal = np.asarray(self.params["normal"], dtype=float)
        depth = SLAB_SIZE / 2
        # z of the slab along the normal; its top face on the plane
        rotation = pin.Quaternion.FromTwoVectors(np.array([0.0, 0.0, 1.0]), normal).matrix()
        centre = normal * (float(self.params["offset"]) - depth / 2)
        slab = coal.Box(SLAB_SIZE, SLAB_SIZE, depth)
        obj = pin.GeometryObject(self.name, 0, 0, pin.SE3(rotation, centre), slab)
        obj.meshColor = np.array(self.color, dtype=float)
        return obj


@dataclass(frozen=True)
class Scene:
    """Named obstacles in the world frame, and the clearance a scene asks for.

    Attributes:
        obstacles: the obstacles, names unique.
        padding: clearance [m] a check keeps by default (a pair closer than this collides).
        name: for messages.
        path: the file it was read from, if any.
    """

    obstacles: tuple[Obstacle, ...] = ()
    padding: float = 0.0
    name: str = "scene"
    path: Path | None = None

    def __post_init__(self) -> None:
        where = self.path or f"<{self.name}>"
        seen: set[str] = set()
        for obstacle in self.obstacles:
            if obstacle.name in seen:
                raise SceneError(where, obstacle.name, "two obstacles share this name: rename one")
            seen.add(obstacle.name)
        if not (math.isfinite(self.padding) and self.padding >= 0.0):
            raise SceneError(where, "", f"padding is a clearance >= 0 [m], got {self.padding}")

    @classmethod
    def from_dict(cls, data: Mapping[str, Any], path: str | Path | None = None) -> Scene:
        """A scene from the parsed TOML table ``data`` (mesh paths relative to ``path``'s
        folder, else to the working directory)."""
        where = str(path) if path is not None else "<scene>"
        unknown = sorted(set(data) - {"name", "padding", "obstacles"})
        if unknown:
            raise SceneError(where, "", f"unknown key(s) {unknown}: use name, padding, obstacles")
        raw = data.get("obstacles", [])
        if not isinstance(raw, list):
            raise SceneError(where, "", "obstacles is a list of tables: write [[obstacles]]")
        folder = Path(path).parent if path is not None else Path.cwd()
        obstacles = tuple(_obstacle(entry, k, where, folder) for k, entry in enumerate(raw))
        padding = _number(data.get("padding", 0.0), where, "", "padding")
        return cls(
            obstacles,
            padding,
            str(data.get("name", Path(where).stem)),
            Path(path) if path is not None else None,
        )

    def __getitem__(self, name: str) -> Obstacle:
        for obstacle in self.obstacles:
            if obstacle.name == name:
                return obstacle
        names = ", ".join(o.name for o in self.obstacles) or "none"
        raise KeyError(f"no obstacle {name!r} in scene {self.name!r} (obstacles: {names})")

    def names(self) -> list[str]:
        return [o.name for o in self.obstacles]


def load_scene(path: str | Path) -> Scene:
    """The scene of a TOML file (format: this module's docstring).

    Raises:
        SceneError: the file is missing, not TOML, or an obstacle is malformed (the message
            names the file, the obstacle and the problem).
    """
    file = Path(path)
    try:
        data = tomllib.loads(file.read_text(encoding="utf-8"))
    except OSError as exc:
        raise SceneError(file, "", f"cannot read it ({exc.strerror or exc})") from None
    except tomllib.TOMLDecodeError as exc:
        raise SceneError(file, "", f"not valid TOML ({exc})") from None
    return Scene.from_dict(data, file)


# -- parsing one obstacle ----------------------------------------------------------------------
def _obstacle(entry: object, k: int, where: str, folder: Path) -> Obstacle:
    if not isinstance(entry, Mapping):
        raise SceneError(where, f"obstacles[{k}]", "each obstacle is a table of keys")
    name = entry.get("name")
    if not isinstance(name, str) or not name:
        raise SceneError(where, f"obstacles[{k}]", 'give it a name = "..."')
    shape = entry.get("shape")
    if shape not in SHAPES:
        raise SceneError(where, name, f"shape {shape!r} is not one of {', '.join(SHAPES)}")
    required = SHAPES[shape]
    missing = [key for key in required if key not in entry]
    if missing:
        raise SceneError(where, name, f"a {shape} needs {', '.join(missing)}")
    unknown = sorted(set(entry) - {"name", "shape", *required, *_OPTIONAL})
    if unknown:
        allowed = ", ".join((*required, *_OPTIONAL))
        raise SceneError(where, name, f"unknown key(s) {unknown} for a {shape} (keys: {allowed})")
    params = _params(entry, shape, where, name, folder)
    placement = _placement(entry, where, name)
    if shape == "halfspace" and ("xyz" in entry or "rpy" in entry):
        raise SceneError(where, name, "a halfspace is placed by normal and offset, not xyz/rpy")
    ignore = entry.get("ignore", [])
    if not (isinstance(ignore, list) and all(isinstance(s, str) for s in ignore)):
        raise SceneError(where, name, 'ignore is a list of link names, e.g. ["base_link"]')
    color = tuple(
        float(c) for c in _vector(entry.get("color", _DEFAULT_COLOR), 4, (where, name), "color")
    )
    if not all(0.0 <= c <= 1.0 for c in color):
        raise SceneError(where, name, f"color is rgba in 0..1, got {list(color)}")
    return Obstacle(name, shape, params, placement, tuple(ignore), color)  # type: ignore[arg-type]


def _params(
    entry: Mapping[str, Any], shape: str, where: str, name: str, folder: Path
) -> dict[str, Any]:
    params: dict[str, Any] = {}
    if "size" in SHAPES[shape]:
        params["size"] = _vector(entry["size"], 3, (where, name), "size", positive=True)
    for key in ("radius", "length"):
        if key in SHAPES[shape]:
            params[key] = _number(entry[key], where, name, key, positive=True)
    if shape == "halfspace":
        normal = _vector(entry["normal"], 3, (where, name), "normal")
        norm = float(np.linalg.norm(normal))
        if norm < 1e-9:
            raise SceneError(where, name, "normal is a non-zero vector, e.g. [0, 0, 1]")
        params["normal"] = tuple(float(v) for v in normal / norm)
        params["offset"] = _number(entry["offset"], where, name, "offset") / norm
    if shape == "mesh":
        mesh = Path(str(entry["path"])).expanduser()
        mesh = mesh if mesh.is_absolute() else folder / mesh
        if not mesh.is_file():
            raise SceneError(
                where, name, f"mesh file {mesh} not found (paths are relative to the scene file)"
            )
        params["path"] = mesh
        params["scale"] = _vector(entry.get("scale", [1, 1, 1]), 3, (where, name), "scale", True)
    elif "scale" in entry:
        raise SceneError(where, name, "scale applies to meshes only")
    return params


def _placement(entry: Mapping[str, Any], where: str, name: str) -> np.ndarray:
    T = np.eye(4)
    T[:3, 3] = _vector(entry.get("xyz", [0, 0, 0]), 3, (where, name), "xyz")
    T[:3, :3] = pin.rpy.rpyToMatrix(*_vector(entry.get("rpy", [0, 0, 0]), 3, (where, name), "rpy"))
    return T


def _number(value: object, where: str, name: str, key: str, positive: bool = False) -> float:
    ok = isinstance(value, (int, float)) and not isinstance(value, bool)
    number = float(value) if ok else math.nan  # type: ignore[arg-type]
    if not math.isfinite(number) or (positive and number <= 0.0):
        kind = "a positive number" if positive else "a finite number"
        raise SceneError(where, name, f"{key} is {kind}, got {value!r}")
    return number


def _vector(
    value: object, n: int, at: tuple[str, str], key: str, positive: bool = False
) -> np.ndarray:
    """``value`` as ``n`` finite numbers; ``at`` is (file, obstacle) for the message."""
    if not (isinstance(value, Sequence) and not isinstance(value, str) and len(value) == n):
        raise SceneError(*at, f"{key} is a list of {n} numbers, got {value!r}")
    return np.array([_number(v, *at, key, positive) for v in value])
