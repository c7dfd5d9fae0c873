"""The reachable workspace of any frame as a voxel grid of sample counts (section 3.4)."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from kinframe.robot import Robot
from kinframe.workspace.base import centred_grid, grid_cells, reach_bound
from kinframe.workspace.sampling import Sampling, SamplingOptions, draw_chunk, pose_sampler

if TYPE_CHECKING:
    from typing_extensions import Unpack

__all__ = ["VoxelGrid", "voxel_workspace"]


@dataclass(frozen=True)
class VoxelGrid:
    """A regular 2-D or 3-D grid of sample counts.

    Attributes:
        origin: lower corner of cell (0, 0[, 0]) [m], shape (d,).
        voxel_size: edge length of a cell [m].
        counts: samples that fell in each cell, shape (nx, ny[, nz]), x first.
        occupied: ``counts > 0``: the cells of the sampled workspace.
    """

    origin: np.ndarray
    voxel_size: float
    counts: np.ndarray
    occupied: np.ndarray = field(init=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "origin", np.asarray(self.origin, dtype=float))
        object.__setattr__(self, "occupied", self.counts > 0)

    @property
    def shape(self) -> tuple[int, ...]:
        return tuple(self.counts.shape)

    @property
    def n_occupied(self) -> int:
        """Number of occupied cells."""
        return int(self.occupied.sum())

    @property
    def volume(self) -> float:
        """Occupied volume [m³] (area [m²] for a 2-D grid)."""
        return self.n_occupied * self.voxel_size**self.counts.ndim

    def indices(self, points: np.ndarray) -> np.ndarray:
        """Integer cell indices (N, d) of points (N, d) [m] (possibly outside the grid)."""
        points = np.asarray(points, dtype=float).reshape(-1, self.origin.size)
        return np.floor((points - self.origin) / self.voxel_size).astype(np.int64)

    def contains(self, points: np.ndarray) -> np.ndarray:
        """True for each point (N, d) that falls in an occupied cell."""
        idx = self.indices(points)
        inside = np.all((idx >= 0) & (idx < np.array(self.shape)), axis=1)
        out = np.zeros(idx.shape[0], dtype=bool)
        out[inside] = self.occupied[tuple(idx[inside].T)]
        return out

    def centers(self, occupied_only: bool = True) -> np.ndarray:
        """Cell centres (M, d) [m] of the occupied cells (or of every cell)."""
        idx = (
            np.argwhere(self.occupied) if occupied_only else np.argwhere(np.ones(self.shape, bool))
        )
        return self.origin + (idx + 0.5) * self.voxel_size

    def axis(self, k: int) -> np.ndarray:
        """Cell-centre coordinates [m] along axis ``k``."""
        return self.origin[k] + (np.arange(self.shape[k]) + 0.5) * self.voxel_size

    def extent(self) -> tuple[float, ...]:
        """(xmin, xmax, ymin, ymax[, zmin, zmax]) [m] of the grid."""
        hi = self.origin + np.array(self.shape) * self.voxel_size
        return tuple(float(v) for pair in zip(self.origin, hi, strict=True) for v in pair)


def voxel_workspace(
    robot: Robot, voxel_size: float, frame: str | None = None, **options: Unpack[SamplingOptions]
) -> VoxelGrid:
    """Voxel occupancy of the reachable workspace (3-D), streamed chunk by chunk.

    The grid is centred on the first joint and spans :func:`~kinframe.workspace.reach_bound`;
    only per-voxel counts are kept, never the samples. Planar robots are sampled with the
    closed form.

    Args:
        robot: any robot with plain revolute/prismatic joints.
        voxel_size: voxel edge [m].
        frame: the frame (the robot's default if ``None``).
        **options: :class:`~kinframe.workspace.SamplingOptions` (n_samples, default 200 000;
            seed, respect_limits, chunk_size, where the chunks run).
    """
    centre, radius = reach_bound(robot, frame)
    origin, shape = centred_grid(centre, radius, voxel_size)
    sampling = Sampling.of(options, 200_000)
    sampler = pose_sampler(robot, frame, sampling)
    counts = np.zeros(int(np.prod(shape)), dtype=np.int64)
    for _, (p, _) in sampling.map(draw_chunk, sampler, "voxels"):
        flat, _ = grid_cells(sampler.world(p), origin, voxel_size, shape)
        counts += np.bincount(flat, minlength=counts.size)
    return VoxelGrid(origin, float(voxel_size), counts.reshape(shape))
