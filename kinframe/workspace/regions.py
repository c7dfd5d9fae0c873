"""The region map of the 2R arm: how many IK solutions each point has (section 3.4)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from kinframe.ik.analytic.planar import planar_2r_ik_batch
from kinframe.robot import Robot
from kinframe.workspace.base import WorkspaceError
from kinframe.workspace.kinematics import planar_kinematics

__all__ = ["INFINITE_SOLUTIONS", "SolutionCountMap", "solution_count_map"]

#: Solution count of a point reached by infinitely many configurations (the base of an l1 = l2
#: 2R arm), in :class:`SolutionCountMap`.
INFINITE_SOLUTIONS = -1


@dataclass(frozen=True)
class SolutionCountMap:
    """How many IK solutions each point of a grid has (the 2R region map of section 3.4).

    Attributes:
        x, y: grid coordinates [m], shapes (nx,) and (ny,).
        counts: solutions per point, shape (nx, ny): 0 out of reach, 1 on a workspace boundary,
            2 inside, :data:`INFINITE_SOLUTIONS` at the base of an l1 = l2 arm.
        lengths: the link lengths (l1, l2) [m].
        tol: the boundary tolerance [m].
    """

    x: np.ndarray
    y: np.ndarray
    counts: np.ndarray
    lengths: tuple[float, float]
    tol: float


def solution_count_map(
    robot: Robot,
    x: np.ndarray,
    y: np.ndarray,
    frame: str | None = None,
    *,
    tol: float | None = None,
) -> SolutionCountMap:
    """Count the 2R IK solutions within the joint limits at every point of the grid x × y.

    Uses the vectorised Figure 3.9 closed form
    (:func:`kinframe.ik.analytic.planar.planar_2r_ik_batch`); points within ``tol`` of the
    circles r = l1 + l2 or r = |l1 − l2| are on the boundary (one solution).

    Args:
        robot: a planar RR chain with links along the joint x axes (as in ``planar_2r``).
        x, y: grid coordinates [m] in the world.
        frame: the end frame (the robot's default if ``None``).
        tol: boundary tolerance [m]; default half the grid spacing.
    """
    kin = planar_kinematics(robot, frame)
    if (
        kin.kinds != ("R", "R")
        or np.any(kin.angles != 0)
        or np.any(kin.offsets[1:, 1] != 0)
        or (kin.tool_angle != 0 or kin.tool_offset[1] != 0 or np.any(kin.signs != 1))
    ):
        raise WorkspaceError(
            f"{robot.name}: the region map needs a 2R chain with links along x "
            f"(got structure {''.join(kin.kinds)})"
        )
    l1, l2 = float(kin.offsets[1, 0]), float(kin.tool_offset[0])
    x = np.asarray(x, dtype=float).reshape(-1)
    y = np.asarray(y, dtype=float).reshape(-1)
    if tol is None:
        spacing = [np.min(np.diff(a)) for a in (x, y) if a.size > 1]
        tol = 0.5 * min(spacing) if spacing else 1e-9
    X, Y = np.meshgrid(x, y, indexing="ij")
    xy = np.column_stack([X.ravel(), Y.ravel()]) - kin.base
    angles, valid = planar_2r_ik_batch(xy, l1, l2, tol=tol)
    lo, hi = kin.lower, kin.upper
    # A branch counts when its angles (or the same angles ± 2π) lie within the limits.
    ok = valid.copy()
    for j in range(2):
        a = angles[:, :, j]
        within = np.zeros_like(ok)
        for shift in (-math.tau, 0.0, math.tau):
            within |= (a + shift >= lo[j] - 1e-9) & (a + shift <= hi[j] + 1e-9)
        ok &= within
    # On a boundary the two branches are one configuration (θ2 = π and −π are the same angle).
    diff = np.abs((angles[:, 0] - angles[:, 1] + math.pi) % math.tau - math.pi)
    same = np.all(diff <= 1e-9, axis=1)
    counts = ok.sum(axis=1) - (ok[:, 0] & ok[:, 1] & same)
    r = np.hypot(xy[:, 0], xy[:, 1])
    # Within tol of a boundary circle the two branches are (nearly) one: θ2 = 0 or π.
    boundary = (np.abs(r - (l1 + l2)) <= tol) | (np.abs(r - abs(l1 - l2)) <= tol)
    counts[boundary] = np.minimum(counts[boundary], 1)
    counts[(r <= tol) & (abs(l1 - l2) <= tol)] = INFINITE_SOLUTIONS
    return SolutionCountMap(x, y, counts.reshape(X.shape).astype(int), (l1, l2), float(tol))
