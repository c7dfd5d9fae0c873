"""What every workspace summary shares: its error, the reach ball, and regular grids.

Grids. Cells are indexed x first (``grid[ix, iy(, iz)]``); cell ``i`` along an axis covers
``[origin + i·size, origin + (i + 1)·size)`` [m]. Grids built here are centred on the robot's
first joint, which is the centre of a cell.
"""

from __future__ import annotations

import math

import numpy as np

from kinframe.exceptions import KinframeError
from kinframe.robot import Robot

__all__ = ["WorkspaceError", "angle_bins", "centred_grid", "grid_cells", "reach_bound"]


class WorkspaceError(KinframeError):
    """Invalid workspace request (sample count, cell size, robot structure …)."""


def reach_bound(robot: Robot, frame: str | None = None) -> tuple[np.ndarray, float]:
    """A ball that contains the whole reachable workspace of ``frame`` (see
    :attr:`kinframe.Chain.reach`).

    Returns:
        ``(centre, radius)``: the world position [m] of the first joint of the frame's chain and
        a bound [m] on the frame's distance from it.

    Raises:
        WorkspaceError: the frame's travel is unbounded (a floating or planar base, a prismatic
            joint without limits).
    """
    chain = robot.chain(frame)
    if chain.reach is None:
        raise WorkspaceError(
            f"{robot.name}: the travel of frame {chain.frame!r} is unbounded (a floating or "
            "planar base, or a prismatic joint without limits); hold those joints with "
            "robot.locked([...])"
        )
    return chain.origin.copy(), chain.reach


def centred_grid(centre: np.ndarray, radius: float, size: float) -> tuple[np.ndarray, tuple]:
    """``(origin, shape)`` of a grid of cells of edge ``size`` [m] covering the ball
    (``centre``, ``radius``), with ``centre`` at the centre of its middle cell."""
    if not (size > 0 and math.isfinite(size)):
        raise WorkspaceError(f"cell size must be a positive length [m], got {size!r}")
    n = math.ceil(radius / size + 0.5)
    origin = np.asarray(centre, dtype=float) - (n + 0.5) * size
    return origin, (2 * n + 1,) * len(origin)


def grid_cells(
    points: np.ndarray, origin: np.ndarray, size: float, shape: tuple
) -> tuple[np.ndarray, np.ndarray]:
    """Flat indices of the cells holding ``points`` (N, d) [m] that fall in the grid, and which
    points those are (a boolean mask (N,))."""
    idx = np.floor((points - origin) / size).astype(np.int64)
    inside = np.all((idx >= 0) & (idx < np.array(shape)), axis=1)
    return np.ravel_multi_index(tuple(idx[inside].T), shape), inside


def angle_bins(angle: np.ndarray, bins: int) -> np.ndarray:
    """Index of the bin of each angle [rad] in [−π, π) among ``bins`` equal bins."""
    b = np.floor((angle + math.pi) * (bins / math.tau)).astype(np.int64)
    return np.clip(b, 0, bins - 1)
