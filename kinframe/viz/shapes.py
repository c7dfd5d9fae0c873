"""meshcat objects for the overlays: bars (links, triad axes), spheres, ellipsoids, points.

Each builder returns a meshcat object ready for ``visualizer[path].set_object(...)``; placement
is left to the node's transform, so the same object can be moved (or animated) by transforms.
"""

from __future__ import annotations

import functools
from collections.abc import Sequence
from typing import Any

import numpy as np

from kinframe.viz import _deps

__all__ = [
    "AXIS_COLORS",
    "bar",
    "ellipsoid",
    "material",
    "point_cloud",
    "rgb_int",
    "segment_transform",
    "sphere",
]

#: Colours of the x, y, z axes of a frame triad (red, green, blue).
AXIS_COLORS = ((0.9, 0.1, 0.1), (0.1, 0.75, 0.1), (0.15, 0.3, 0.95))


def rgb_int(rgb: Sequence[float]) -> int:
    """An RGB triple in [0, 1] as the 0xRRGGBB integer three.js expects."""
    r, g, b = (round(255 * min(max(float(c), 0.0), 1.0)) for c in rgb[:3])
    return (r << 16) + (g << 8) + b


def material(rgb: Sequence[float], opacity: float = 1.0) -> Any:
    """A lit (Phong) material of colour ``rgb`` in [0, 1]; transparent when ``opacity`` < 1."""
    g = _deps.require("meshcat.geometry")
    return g.MeshPhongMaterial(color=rgb_int(rgb), opacity=float(opacity))


def bar(radius: float, rgb: Sequence[float], opacity: float = 1.0) -> Any:
    """A cylinder of unit length from the node's origin along its +x axis.

    Scale the node's x axis by the wanted length (see :func:`segment_transform`); the radius is
    not scaled.
    """
    g = _deps.require("meshcat.geometry")
    return g.Mesh(_bar_geometry()(1.0, radius), material(rgb, opacity))


@functools.lru_cache(maxsize=1)
def _bar_geometry() -> type:
    """meshcat's ``Cylinder`` turned onto +x and shifted to start at the origin."""
    g = _deps.require("meshcat.geometry")
    # three.js cylinders run along y, centred: turn y onto x, then shift by half a length.
    T = np.array(
        [
            [0.0, 1.0, 0.0, 0.5],
            [-1.0, 0.0, 0.0, 0.0],
            [0.0, 0.0, 1.0, 0.0],
            [0.0, 0.0, 0.0, 1.0],
        ]
    )
    # meshcat flattens this matrix row by row, three.js reads it column by column.
    return type("_Bar", (g.Cylinder,), {"intrinsic_transform": lambda self: T.T})


def segment_transform(a: np.ndarray, b: np.ndarray, min_length: float = 1e-6) -> np.ndarray:
    """The 4×4 node transform that makes a :func:`bar` run from point ``a`` to point ``b``.

    Rotation takes x onto ``b − a``, the x column is scaled by the length. Lengths below
    ``min_length`` are kept at ``min_length`` (three.js cannot decompose a zero scale).
    """
    a = np.asarray(a, dtype=float)
    d = np.asarray(b, dtype=float) - a
    length = float(np.linalg.norm(d))
    T = np.eye(4)
    T[:3, 3] = a
    if length < min_length:
        T[:3, :3] = np.diag([min_length, 1.0, 1.0])
        return T
    x = d / length
    helper = np.array([0.0, 0.0, 1.0]) if abs(x[2]) < 0.9 else np.array([0.0, 1.0, 0.0])
    y = np.cross(helper, x)
    y /= np.linalg.norm(y)
    z = np.cross(x, y)
    T[:3, 0] = x * length
    T[:3, 1] = y
    T[:3, 2] = z
    return T


def sphere(radius: float, rgb: Sequence[float], opacity: float = 1.0) -> Any:
    """A sphere of ``radius`` [m] centred on the node's origin."""
    g = _deps.require("meshcat.geometry")
    return g.Mesh(g.Sphere(float(radius)), material(rgb, opacity))


def ellipsoid(rgb: Sequence[float], opacity: float = 0.4) -> Any:
    """A unit sphere, to be stretched into an ellipsoid by the node's transform."""
    return sphere(1.0, rgb, opacity)


def point_cloud(points: np.ndarray, colors: np.ndarray, size: float) -> Any:
    """Points (N×3, world [m]) drawn as squares of ``size`` [m] with per-point RGB colours."""
    g = _deps.require("meshcat.geometry")
    return g.Points(
        g.PointsGeometry(
            np.asarray(points, dtype=np.float32).T, color=np.asarray(colors, dtype=np.float32).T
        ),
        g.PointsMaterial(size=float(size)),
    )
