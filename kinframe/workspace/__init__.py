"""Reachable and dextrous workspaces by sampling the configuration space (section 3.4).

The reachable workspace is the image of the configuration space, within the joint limits, under
forward kinematics. It is estimated here by sampling configurations uniformly in the joint
ranges and streaming the frame positions into compact summaries:

* planar robots (:func:`planar_workspace`, :mod:`~kinframe.workspace.planar`): the outer and
  inner boundary as radial max / min per polar-angle bin around the first joint, plus a
  sub-sample of the point cloud;
* any robot (:func:`voxel_workspace`, :mod:`~kinframe.workspace.voxel`): a :class:`VoxelGrid`
  of sample counts;
* the dextrous workspace (:func:`dextrous_workspace`, :mod:`~kinframe.workspace.dextrous`): per
  cell, the fraction of an orientation set the frame reaches there (φ bins in the plane, a set
  of rotations in 3-D);
* the region map of the 2R arm (:func:`solution_count_map`, :mod:`~kinframe.workspace.regions`):
  0, 1 or 2 IK solutions per point.

Speed. Planar chains are sampled with their closed-form kinematics on whole arrays
(:func:`planar_kinematics`, :mod:`~kinframe.workspace.kinematics`); other robots go through
Pinocchio one sample at a time, and the chunks of samples can be spread over the machine's
cores or a Dask cluster (:mod:`kinframe.executors`).

Options. Every sampling function takes the keywords of :class:`SamplingOptions` (``n_samples``,
``seed``, ``respect_limits``, ``chunk_size``, and ``executor`` or ``workers`` / ``scheduler`` /
``progress``), validated once into a :class:`Sampling` (:mod:`~kinframe.workspace.sampling`).

Determinism. Chunk ``i`` of a computation seeded with ``seed`` draws from
``SeedSequence(seed, spawn_key=(i,))``, so a result depends only on the seed, the sample count
and the chunk size, never on how the chunks were executed.

Grids (:mod:`~kinframe.workspace.base`). Cells are indexed x first (``grid[ix, iy(, iz)]``);
cell ``i`` along an axis covers ``[origin + i·size, origin + (i + 1)·size)`` [m]. Grids built
here are centred on the robot's first joint, which is the centre of a cell.

The model edits of workspace studies (:func:`with_link_lengths`, :func:`with_planar_wrist`) live
in :mod:`kinframe.model_edits`.
"""

from kinframe.executors import (
    DEFAULT_CHUNK,
    SCHEDULER_CONNECT_TIMEOUT,
    SchedulerConnectionError,
    chunk_rng,
    chunk_sizes,
    map_chunks,
)
from kinframe.model_edits import with_link_lengths, with_planar_wrist
from kinframe.workspace.base import WorkspaceError, centred_grid, reach_bound
from kinframe.workspace.dextrous import DextrousMap, cube_rotations, dextrous_workspace
from kinframe.workspace.kinematics import (
    PlanarKinematics,
    has_planar_closed_form,
    planar_kinematics,
)
from kinframe.workspace.planar import PlanarWorkspace, planar_workspace
from kinframe.workspace.regions import INFINITE_SOLUTIONS, SolutionCountMap, solution_count_map
from kinframe.workspace.sampling import (
    RunOptions,
    Sampling,
    SamplingOptions,
    reachable_points,
    sampling_box,
)
from kinframe.workspace.voxel import VoxelGrid, voxel_workspace

__all__ = [
    "DEFAULT_CHUNK",
    "INFINITE_SOLUTIONS",
    "SCHEDULER_CONNECT_TIMEOUT",
    "DextrousMap",
    "PlanarKinematics",
    "PlanarWorkspace",
    "RunOptions",
    "Sampling",
    "SamplingOptions",
    "SchedulerConnectionError",
    "SolutionCountMap",
    "VoxelGrid",
    "WorkspaceError",
    "centred_grid",
    "chunk_rng",
    "chunk_sizes",
    "cube_rotations",
    "dextrous_workspace",
    "has_planar_closed_form",
    "map_chunks",
    "planar_kinematics",
    "planar_workspace",
    "reach_bound",
    "reachable_points",
    "sampling_box",
    "solution_count_map",
    "voxel_workspace",
    "with_link_lengths",
    "with_planar_wrist",
]
