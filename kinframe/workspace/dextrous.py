"""The dextrous workspace: per cell, the share of an orientation set the frame reaches there.

Planar robots: each sample's end orientation φ falls in one of n equal bins of [−π, π). 3-D
robots: each sample's rotation is assigned to the nearest of a set of reference rotations
(default :func:`cube_rotations`), by the angle of R_refᵀ R.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from kinframe.robot import Robot
from kinframe.workspace.base import (
    WorkspaceError,
    angle_bins,
    centred_grid,
    grid_cells,
    reach_bound,
)
from kinframe.workspace.sampling import (
    PlanarSampler,
    Sampling,
    SamplingOptions,
    draw_chunk,
    pose_sampler,
)
from kinframe.workspace.voxel import VoxelGrid

if TYPE_CHECKING:
    from typing_extensions import Unpack

__all__ = ["DextrousMap", "cube_rotations", "dextrous_workspace"]

#: Assigns each sample's orientation (angles φ (N,) or rotations (N, 3, 3)) to a bin (N,).
Classifier = Callable[[np.ndarray], np.ndarray]


@dataclass(frozen=True)
class DextrousMap:
    """Per cell, the fraction of an orientation set the frame reaches (section 3.4).

    Attributes:
        grid: sample counts per cell (2-D for planar robots, 3-D otherwise).
        fraction: fraction of the orientation bins reached in each cell, same shape as the grid
            (NaN where no sample fell).
        n_orientations: size of the orientation set (φ bins, or reference rotations).
    """

    grid: VoxelGrid
    fraction: np.ndarray
    n_orientations: int

    def dextrous(self, threshold: float = 1.0) -> np.ndarray:
        """Cells reaching at least ``threshold`` of the orientation set (boolean grid)."""
        return np.nan_to_num(self.fraction, nan=0.0) >= threshold - 1e-12

    def dextrous_centers(self, threshold: float = 1.0) -> np.ndarray:
        """Centres [m] of the cells reaching at least ``threshold`` of the orientations."""
        idx = np.argwhere(self.dextrous(threshold))
        return self.grid.origin + (idx + 0.5) * self.grid.voxel_size


def cube_rotations() -> np.ndarray:
    """The 24 rotations of the cube (24, 3, 3): an evenly spread orientation set of SO(3)."""
    out = []
    for perm in ((0, 1, 2), (1, 2, 0), (2, 0, 1), (1, 0, 2), (0, 2, 1), (2, 1, 0)):
        for signs in np.ndindex(2, 2, 2):
            R = np.zeros((3, 3))
            for row, col in enumerate(perm):
                R[row, col] = 1.0 - 2.0 * signs[row]
            if np.linalg.det(R) > 0:
                out.append(R)
    return np.array(out)


def dextrous_workspace(
    robot: Robot,
    cell_size: float,
    frame: str | None = None,
    *,
    n_orientations: int = 36,
    orientations: np.ndarray | None = None,
    **options: Unpack[SamplingOptions],
) -> DextrousMap:
    """Estimate the dextrous workspace: where the frame reaches every orientation.

    A cell is reached by positions spread over its width, so a finite cell near a point of
    dextrous workspace reaches more orientations than the point itself: for the 2R arm with
    l1 = l2 only the cell holding the base reaches them all (Figure 3.7).

    Args:
        robot: the robot.
        cell_size: cell edge [m].
        frame: the frame (the robot's default if ``None``).
        n_orientations: φ bins for planar robots.
        orientations: reference rotations (K, 3, 3) for 3-D robots.
        **options: :class:`~kinframe.workspace.SamplingOptions` (n_samples, default 400 000;
            seed, respect_limits, chunk_size, where the chunks run).
    """
    sampling = Sampling.of(options, 400_000)
    sampler = pose_sampler(robot, frame, sampling, rotations=True)
    centre, radius = reach_bound(robot, frame)
    if isinstance(sampler, PlanarSampler):
        k, classify = _phi_bins(n_orientations)
        origin, shape = centred_grid(centre[:2], radius, cell_size)
    else:
        k, classify = _nearest_rotation(orientations)
        origin, shape = centred_grid(centre, radius, cell_size)
    n_cells = int(np.prod(shape))
    counts = np.zeros(n_cells, dtype=np.int64)
    hit = np.zeros(n_cells * k, dtype=bool)
    for _, (p, orientation) in sampling.map(draw_chunk, sampler):
        which = classify(orientation)
        flat, inside = grid_cells(p, origin, cell_size, shape)
        counts += np.bincount(flat, minlength=n_cells)
        hit[flat * k + which[inside]] = True
    reached = hit.reshape(n_cells, k).sum(axis=1)
    fraction = np.where(counts > 0, reached / k, np.nan).reshape(shape)
    return DextrousMap(VoxelGrid(origin, float(cell_size), counts.reshape(shape)), fraction, k)


def _phi_bins(n_orientations: int) -> tuple[int, Classifier]:
    """The φ bins of a planar frame: ``n_orientations`` equal bins of [−π, π)."""
    if not (isinstance(n_orientations, int) and n_orientations >= 2):
        raise WorkspaceError(f"n_orientations must be an integer ≥ 2, got {n_orientations!r}")

    def classify(phi: np.ndarray) -> np.ndarray:
        return angle_bins(np.mod(phi + math.pi, math.tau) - math.pi, n_orientations)

    return n_orientations, classify


def _nearest_rotation(orientations: np.ndarray | None) -> tuple[int, Classifier]:
    """The nearest of the reference rotations (default :func:`cube_rotations`)."""
    refs = cube_rotations() if orientations is None else np.asarray(orientations, float)
    if refs.ndim != 3 or refs.shape[1:] != (3, 3):
        raise WorkspaceError(f"orientations must have shape (K, 3, 3), got {refs.shape}")

    def classify(rotations: np.ndarray) -> np.ndarray:
        # trace(R_refᵀ R) = 1 + 2 cos(angle) is largest for the nearest reference rotation.
        return np.argmax(np.einsum("kij,nij->nk", refs, rotations), axis=1)

    return refs.shape[0], classify
