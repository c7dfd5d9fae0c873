"""Obstacles and collision geometry in meshcat, and what collides drawn red.

What a :class:`~kinframe.viz.Viewer` adds with these methods (:class:`CollisionOverlays`):

* :meth:`~CollisionOverlays.add_scene` draws the obstacles of a
  :class:`~kinframe.collision.Scene` under ``<root>/scene/<obstacle>``, each in its own
  ``color`` (untick ``scene`` in meshcat's tree to hide them). A half-space has no edge to draw:
  it is shown as a :data:`HALFSPACE_SIZE` × :data:`HALFSPACE_SIZE` slab, :data:`HALFSPACE_DEPTH`
  thick, whose top face is the bounding plane and whose centre lies below the world origin
  (the point of the plane closest to it). The camera frames the finite obstacles, never a
  half-space.
* :meth:`~CollisionOverlays.show_collision_geometry` draws ``robot.collision_model`` (the
  shapes every check uses) in semi-transparent :data:`COLLISION_RGBA` under
  ``<root>/robot/collisions/<geometry>``, with or without the visuals.
* :meth:`~CollisionOverlays.check_collisions` attaches a
  :class:`~kinframe.collision.CollisionChecker`: at every :meth:`~kinframe.viz.Viewer.show`,
  the links and obstacles that :meth:`CollisionChecker.collisions(q)
  <kinframe.collision.CollisionChecker.collisions>` names are drawn in :data:`HIT_RGB` (their
  visuals, their collision shapes if shown, the obstacle), everything else in its own colours.

How a node turns red and back: kinframe's own nodes (obstacles, collision shapes: one Phong
material each) by meshcat's ``color`` property, opacity kept; a visual by the same property,
except a Collada (``.dae``) mesh, whose materials live in its file (often several, which the
property cannot reach) and which is sent again as its shape in red; a visual gets its own look
back by being sent again as the robot drawing first sent it (pinocchio's loader). Only the
nodes whose state changes are sent. Animations (:meth:`~kinframe.viz.Viewer.animate`) move the
collision shapes with the robot but are not checked: the colours are those of the last
:meth:`~kinframe.viz.Viewer.show`.
"""

from __future__ import annotations

import functools
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import pinocchio as pin

from kinframe.collision import CollisionChecker, Contact, Obstacle, Scene, load_scene
from kinframe.exceptions import KinframeError
from kinframe.robot import Robot
from kinframe.viz import _deps, shapes

if TYPE_CHECKING:
    from kinframe.viz.drawing import RobotDrawing

_Paint = Callable[[], None]

__all__ = [
    "COLLISION_RGBA",
    "HALFSPACE_DEPTH",
    "HALFSPACE_SIZE",
    "HIT_RGB",
    "CollisionOverlays",
    "CollisionShapes",
    "CollisionView",
    "obstacle_object",
    "obstacle_points",
    "obstacle_transform",
    "shape_geometry",
]

#: Colour of whatever collides (links, collision shapes, obstacles); opacity is kept.
HIT_RGB = (1.0, 0.0, 0.0)
#: Colour and opacity of the robot's collision shapes.
COLLISION_RGBA = (0.55, 0.3, 0.95, 0.45)
#: Side [m] of the square slab that stands for a half-space.
HALFSPACE_SIZE = 2.0
#: Thickness [m] of that slab, below the bounding plane.
HALFSPACE_DEPTH = 0.02

_Z = np.array([0.0, 0.0, 1.0])
_CUBE = np.array([[i, j, k] for i in (0, 1) for j in (0, 1) for k in (0, 1)], dtype=float)


# -- coal shapes and obstacles as meshcat objects -------------------------------------------
@functools.lru_cache(maxsize=1)
def _z_cylinder() -> type:
    """meshcat's ``Cylinder`` (along y in three.js) turned onto z, as coal's are."""
    g = _deps.require("meshcat.geometry")
    T = np.array([[1.0, 0, 0, 0], [0, 0, -1.0, 0], [0, 1.0, 0, 0], [0, 0, 0, 1.0]])
    # meshcat flattens this matrix row by row, three.js reads it column by column.
    return type("_ZCylinder", (g.Cylinder,), {"intrinsic_transform": lambda self: T.T})


def shape_geometry(shape: Any) -> Any:
    """The meshcat geometry of a coal collision shape, in the shape's own frame [m]; ``None``
    for a shape meshcat cannot draw (a half-space: see :func:`obstacle_object`).

    Meshes are drawn from coal's own triangles (scale applied), which is what is checked; their
    normals are computed by the browser (files with zero normals would draw black).
    """
    import coal

    g = _deps.require("meshcat.geometry")
    pin_meshcat = _deps.require("pinocchio.visualize.meshcat_visualizer")
    if isinstance(shape, coal.Box):
        return g.Box((2.0 * np.asarray(shape.halfSide)).tolist())
    if isinstance(shape, coal.Sphere):
        return g.Sphere(float(shape.radius))
    if isinstance(shape, coal.Cylinder):
        return _z_cylinder()(2.0 * float(shape.halfLength), float(shape.radius))
    if isinstance(shape, coal.Capsule):
        return pin_meshcat.createCapsule(2.0 * float(shape.halfLength), float(shape.radius))
    if isinstance(shape, coal.Ellipsoid):
        return g.Ellipsoid(np.asarray(shape.radii).tolist())
    if isinstance(shape, (coal.BVHModelBase, coal.ConvexBase)):
        return pin_meshcat.loadMesh(shape)
    return None


def obstacle_object(obstacle: Obstacle) -> Any:
    """``obstacle`` as a meshcat mesh in its colour, in the frame :func:`obstacle_transform`
    places (a half-space: the slab of the module notes)."""
    g = _deps.require("meshcat.geometry")
    if obstacle.shape == "halfspace":
        geometry = g.Box([HALFSPACE_SIZE, HALFSPACE_SIZE, HALFSPACE_DEPTH])
    else:
        geometry = shape_geometry(obstacle.geometry())
    r, gr, b, a = obstacle.color
    return g.Mesh(geometry, shapes.material((r, gr, b), a))


def obstacle_transform(obstacle: Obstacle) -> np.ndarray:
    """The 4×4 world pose of the node that carries ``obstacle`` [m].

    A half-space's slab is turned so that its z axis is the outward normal, and sits below the
    plane (the solid side) centred under the plane point closest to the world origin.
    """
    if obstacle.shape != "halfspace":
        return np.array(obstacle.placement, dtype=float)
    n = np.asarray(obstacle.params["normal"], dtype=float)
    T = np.eye(4)
    T[:3, :3] = pin.Quaternion.FromTwoVectors(_Z, n).toRotationMatrix()
    T[:3, 3] = (float(obstacle.params["offset"]) - HALFSPACE_DEPTH / 2) * n
    return T


def obstacle_points(obstacle: Obstacle) -> np.ndarray:
    """Corners of the obstacle's bounding box in the world [m], (8, 3); none, (0, 3), for a
    half-space (unbounded: it says nothing about where to look)."""
    if obstacle.shape == "halfspace":
        return np.zeros((0, 3))
    shape = obstacle.geometry()
    shape.computeLocalAABB()
    lo, hi = np.asarray(shape.aabb_local.min_), np.asarray(shape.aabb_local.max_)
    corners = lo + _CUBE * (hi - lo)
    T = obstacle.placement
    return corners @ T[:3, :3].T + T[:3, 3]


# -- the robot's collision shapes -----------------------------------------------------------
class CollisionShapes:
    """``robot.collision_model`` drawn under ``path`` (``<path>/<geometry>``), posed by
    :meth:`place`, in :data:`COLLISION_RGBA`.

    Raises:
        MeshNotFoundError: a collision mesh of the URDF cannot be found.
    """

    def __init__(self, robot: Robot, visualizer: Any, path: str) -> None:
        g = _deps.require("meshcat.geometry")
        self.model = robot.model
        self.geometry = robot.collision_model
        self.data = robot.model.createData()
        self.geometry_data = self.geometry.createData()
        self.path = path
        self._vis = visualizer
        #: Geometry id → scene path, for the shapes meshcat can draw.
        self.paths: dict[int, str] = {}
        rgb, opacity = COLLISION_RGBA[:3], COLLISION_RGBA[3]
        for gid, geom in enumerate(self.geometry.geometryObjects):
            shape = shape_geometry(geom.geometry)
            if shape is None:
                continue
            node_path = f"{path}/{geom.name}"
            visualizer[node_path].set_object(g.Mesh(shape, shapes.material(rgb, opacity)))
            self.paths[gid] = node_path

    def links(self) -> dict[str, list[str]]:
        """Link name → the scene paths of its shapes."""
        frames = self.model.frames
        out: dict[str, list[str]] = {}
        for gid, path in self.paths.items():
            link = frames[self.geometry.geometryObjects[gid].parentFrame].name
            out.setdefault(link, []).append(path)
        return out

    def transforms(self, q: np.ndarray) -> dict[str, np.ndarray]:
        """Scene path → 4×4 world pose of every shape at ``q`` (coal's placements: the shapes
        that are checked)."""
        pin.updateGeometryPlacements(self.model, self.data, self.geometry, self.geometry_data, q)
        return {path: self.geometry_data.oMg[gid].homogeneous for gid, path in self.paths.items()}

    def place(self, q: np.ndarray) -> None:
        """Pose every shape at ``q``."""
        for path, T in self.transforms(q).items():
            self._vis[path].set_transform(T)


# -- the state one viewer keeps -----------------------------------------------------------------
class CollisionView:
    """Obstacles, collision shapes and red recolouring of one viewer (scene paths below the
    visualizer, e.g. ``kinframe/scene/table``).

    Args:
        robot: the viewer's robot.
        visualizer: the ``meshcat.Visualizer`` at ``/meshcat``.
        root: the viewer's root path.
        drawing: the viewer's robot drawing (its visual nodes are recoloured).
    """

    def __init__(self, robot: Robot, visualizer: Any, root: str, drawing: RobotDrawing) -> None:
        self.robot = robot
        self._vis = visualizer
        self._root = root
        self.scene: Scene | None = None
        self.checker: CollisionChecker | None = None
        self.contacts: list[Contact] = []
        self.shapes: CollisionShapes | None = None
        self._shown = False
        self._loader: Any = None  # pinocchio's loader of the visuals (_visual_loader)
        # name (link or obstacle) → [(node path, draw it red, give it back its own look)]
        self._nodes: dict[str, list[tuple[str, _Paint, _Paint]]] = {}
        self._red: dict[str, _Paint] = {}  # node path drawn red → its restore
        if drawing.has_geometry:
            self._add_visual_nodes(drawing)

    # -- what can turn red -----------------------------------------------------------------
    def _add_visual_nodes(self, drawing: RobotDrawing) -> None:
        frames = self.robot.model.frames
        visual_model = self.robot.visual_model
        for geom, path in zip(visual_model.geometryObjects, drawing.geometry_paths, strict=True):

            def restore(geom: pin.GeometryObject = geom) -> None:
                self._visual_loader(drawing).loadViewerGeometryObject(geom, pin.GeometryType.VISUAL)

            def paint(geom: pin.GeometryObject = geom, path: str = path) -> None:
                if geom.meshPath.lower().endswith(".dae"):
                    # A Collada mesh keeps the materials of its file (often several, which
                    # meshcat's colour property cannot reach): send its shape in red instead.
                    g = _deps.require("meshcat.geometry")
                    red = g.Mesh(
                        g.DaeMeshGeometry.from_file(geom.meshPath), shapes.material(HIT_RGB)
                    )
                    self._vis[path].set_object(red)
                else:
                    self._vis[path].set_property("color", [*HIT_RGB, 1.0])

            self._nodes.setdefault(frames[geom.parentFrame].name, []).append((path, paint, restore))

    def _visual_loader(self, drawing: RobotDrawing) -> Any:
        """pinocchio's loader of the drawing's visuals, which sends one again as the drawing
        first sent it (a mesh with the materials of its file): made on first use."""
        if self._loader is None:
            visualize = _deps.require("pinocchio.visualize")
            self._loader = visualize.MeshcatVisualizer(
                self.robot.model, None, self.robot.visual_model
            )
            self._loader.initViewer(viewer=self._vis)
            self._loader.viewerVisualGroupName = f"{drawing.path}/visuals"  # as loadViewerModel
        return self._loader

    def _recolour(self, path: str, rgba: Iterable[float]) -> _Paint:
        values = [float(c) for c in rgba]
        return lambda: self._vis[path].set_property("color", values)

    def _add_coloured(self, name: str, path: str, rgba: tuple[float, ...]) -> None:
        """A node made by kinframe (one Phong material): red and back by its colour."""
        red = self._recolour(path, (*HIT_RGB, rgba[3]))
        self._nodes.setdefault(name, []).append((path, red, self._recolour(path, rgba)))

    # -- obstacles ----------------------------------------------------------------------------
    def draw_scene(self, scene: Scene) -> dict[str, np.ndarray]:
        """Draw ``scene``'s obstacles (replacing a scene drawn before); returns each obstacle's
        scene key (``scene/<name>``) → the points the camera should keep in view."""
        self.clear_scene()
        extents = {}
        for obstacle in scene.obstacles:
            path = f"{self._root}/scene/{obstacle.name.replace('/', '_')}"
            node = self._vis[path]
            node.set_object(obstacle_object(obstacle))
            node.set_transform(obstacle_transform(obstacle))
            if obstacle.shape != "halfspace":
                # A hit table would turn its whole 2 m slab red and hide the links that hit it:
                # only finite obstacles change colour (the links say where the contact is).
                self._add_coloured(obstacle.name, path, obstacle.color)
            points = obstacle_points(obstacle)
            if len(points):
                extents[f"scene/{obstacle.name}"] = points
        self.scene = scene
        self.repaint()
        return extents

    def clear_scene(self) -> None:
        """Delete the drawn obstacles."""
        if self.scene is not None:
            for name in self.scene.names():
                for path, _, _ in self._nodes.pop(name, []):
                    self._red.pop(path, None)
        self._vis[f"{self._root}/scene"].delete()
        self.scene = None

    # -- collision geometry -------------------------------------------------------------------
    def show_shapes(self, visible: bool, q: np.ndarray) -> None:
        """Show (drawing them the first time) or hide the robot's collision shapes at ``q``."""
        if self.shapes is None and visible:
            self.shapes = CollisionShapes(self.robot, self._vis, f"{self._root}/robot/collisions")
            for link, paths in self.shapes.links().items():
                for path in paths:
                    self._add_coloured(link, path, COLLISION_RGBA)
            self.repaint()
        self._shown = bool(visible)
        # pinocchio's loader of the visuals hid this group when the robot was drawn.
        self._vis[f"{self._root}/robot/collisions"].set_property("visible", self._shown)
        self.place(q)

    def place(self, q: np.ndarray) -> None:
        """Pose the collision shapes (if shown) at ``q``."""
        if self.shapes is not None and self._shown:
            self.shapes.place(q)

    def transforms(self, q: np.ndarray) -> dict[str, np.ndarray]:
        """Scene path → pose at ``q`` of the collision shapes, if shown (for animations)."""
        if self.shapes is None or not self._shown:
            return {}
        return self.shapes.transforms(q)

    # -- red -----------------------------------------------------------------------------------
    def attach(self, checker: CollisionChecker | None) -> None:
        """Check with ``checker`` from now on (``None``: stop, and draw everything in its own
        colours)."""
        if checker is not None and checker.robot.frame_names != self.robot.frame_names:
            raise KinframeError(
                f"the checker is for {checker.robot.name}, this viewer shows {self.robot.name}: "
                f"make it with CollisionChecker(viewer.robot, scene)"
            )
        self.checker = checker
        if checker is None:
            self.contacts = []
            self.repaint()

    def update(self, q: np.ndarray) -> list[Contact]:
        """Check ``q`` (if a checker is attached) and draw what collides red."""
        if self.checker is not None:
            self.contacts = self.checker.collisions(q)
            self.repaint()
        return self.contacts

    def repaint(self) -> None:
        """Draw red exactly the nodes of the names in :attr:`contacts`; restore the others."""
        hit = {name for contact in self.contacts for name in (contact.a, contact.b)}
        wanted = {
            path: (paint, restore)
            for name in hit
            for path, paint, restore in self._nodes.get(name, [])
        }
        for path in [p for p in self._red if p not in wanted]:
            self._red.pop(path)()
        for path, (paint, restore) in wanted.items():
            if path not in self._red:
                paint()
                self._red[path] = restore


# -- the Viewer's methods ---------------------------------------------------------------------
class CollisionOverlays:
    """Obstacles, collision geometry and colliding links of :class:`~kinframe.viz.Viewer`
    (the methods ``Viewer`` has from this class; module notes above)."""

    if TYPE_CHECKING:  # provided by Viewer
        robot: Robot
        q: np.ndarray
        _collision: CollisionView

        def set_visible(self, name: str, visible: bool) -> None: ...
        def _set_extent(self, key: str, points: np.ndarray) -> None: ...
        def remove(self, name: str) -> None: ...

    def add_scene(self, scene: Scene | str | Path) -> Scene:
        """Draw the obstacles of ``scene`` (a :class:`~kinframe.collision.Scene` or a TOML
        file) under ``<root>/scene``, replacing those drawn before, in their own colours.

        Raises:
            SceneError: the file cannot be read or an obstacle is malformed.
        """
        loaded = scene if isinstance(scene, Scene) else load_scene(scene)
        self.remove("scene")
        for key, points in self._collision.draw_scene(loaded).items():
            self._set_extent(key, points)
        return loaded

    def check_collisions(
        self,
        checker: CollisionChecker | Scene | str | Path | None = None,
        *,
        padding: float | None = None,
    ) -> list[Contact]:
        """Draw red what collides, now and at every :meth:`show`: the links and obstacles that
        ``checker.collisions(q)`` names.

        Args:
            checker: a :class:`~kinframe.collision.CollisionChecker` of this robot; or a scene
                (or TOML path) to make one with, ``None`` for self-collisions only. Its
                obstacles are drawn (:meth:`add_scene`) unless that scene is drawn already.
            padding: clearance [m] of a checker made here (default: the scene's).

        Returns:
            The colliding pairs at the shown configuration, closest first.
        """
        if not isinstance(checker, CollisionChecker):
            checker = CollisionChecker(self.robot, checker, padding=padding)
        elif padding is not None:
            raise KinframeError("padding is for a checker made here: give it to CollisionChecker")
        self._collision.attach(checker)
        if checker.scene.obstacles and self._collision.scene is not checker.scene:
            self.add_scene(checker.scene)
        return self._collision.update(self.q)

    def stop_checking(self) -> None:
        """Detach the checker: everything is drawn in its own colours again."""
        self._collision.attach(None)

    @property
    def contacts(self) -> list[Contact]:
        """The colliding pairs at the shown configuration (empty without a checker)."""
        return list(self._collision.contacts)

    def show_collision_geometry(self, show: bool = True, *, visuals: bool = True) -> None:
        """Draw the robot's collision shapes (``robot.collision_model``) semi-transparent,
        posed with the robot, under ``<root>/robot/collisions``.

        Args:
            show: draw them (``False``: hide them).
            visuals: keep the visual geometry; ``False`` shows the collision shapes instead.

        Raises:
            MeshNotFoundError: a collision mesh of the URDF cannot be found.
        """
        self._collision.show_shapes(show, self.q)
        self.set_visible("robot/visuals", visuals)
