"""Building the off-line model by streamed chunks of sampled configurations (Figure 3.1).

Only the per-cell best of each chunk is kept, so a 10⁷-sample map never holds more than one chunk
of samples. The merge is order-independent (ties go to the lower chunk index), so every
execution mode gives the same model for the same seed.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from kinframe.ik.analytic.base import NoClosedFormError
from kinframe.offline.errors import OfflineModelError
from kinframe.offline.model import ManipulabilityModel
from kinframe.robot import Robot
from kinframe.workspace.base import centred_grid, grid_cells, reach_bound
from kinframe.workspace.kinematics import planar_kinematics
from kinframe.workspace.sampling import PlanarSampler, Sampling, SamplingOptions

if TYPE_CHECKING:
    from typing_extensions import Unpack

__all__ = ["build_manipulability_model"]


@dataclass(frozen=True)
class _MapJob:
    """What a chunk needs: the sampler (kinematics and sampling box) and the grid."""

    sampler: PlanarSampler
    origin: np.ndarray
    cell_size: float
    shape: tuple[int, int]


def _best_in_chunk(job: _MapJob, index: int, n: int) -> tuple[np.ndarray, ...]:
    """The best sample of each cell hit by chunk ``index``: (cells, manipulability, θ)."""
    theta = job.sampler.configurations(index, n)
    p, m = job.sampler.kinematics.manipulability(theta)
    cells, inside = grid_cells(p, job.origin, job.cell_size, job.shape)
    m, theta = m[inside], theta[inside]
    # Sort by cell, then by decreasing p (stable: ties keep the sample order); the first entry
    # of each cell is its best sample.
    order = np.lexsort((-m, cells))
    sorted_cells = cells[order]
    first = np.ones(sorted_cells.size, dtype=bool)
    first[1:] = sorted_cells[1:] != sorted_cells[:-1]
    pick = order[first]
    return cells[pick], m[pick], theta[pick]


def build_manipulability_model(
    robot: Robot,
    frame: str | None = None,
    *,
    cell_size: float,
    **options: Unpack[SamplingOptions],
) -> ManipulabilityModel:
    """Build the maximum-manipulability off-line IK model of a planar frame (Figure 3.1).

    Args:
        robot: a planar robot (e.g. ``utah_mit_finger``).
        frame: the modelled frame (the robot's default if ``None``).
        cell_size: grid cell edge [m] (1 mm suits the finger, whose reach is 0.102 m).
        **options: :class:`~kinframe.workspace.SamplingOptions`:

            * ``n_samples``: configurations sampled uniformly (default 10⁶; 10⁷ is fine:
              memory is one chunk);
            * ``seed``: random seed; the model depends only on (seed, n_samples, chunk_size);
            * ``respect_limits``: sample within the joint limits (the default), so every stored
              configuration is one the robot can take; False reproduces the chapter's
              Figure 3.1, whose revolute joints span [−π, π) (the model then answers with
              configurations outside the limits, which
              :meth:`ManipulabilityModel.limit_violations` names);
            * ``chunk_size``: samples per chunk;
            * ``executor``, or ``workers`` (processes for a local pool), ``scheduler`` (a Dask
              ``distributed.Client`` or scheduler address ``"tcp://…:8786"``) and ``progress``
              (a tqdm progress bar): where the chunks run (:mod:`kinframe.executors`).

    Raises:
        OfflineModelError: the frame's chain is not planar (the model is of x–y positions).
    """
    try:
        kin = planar_kinematics(robot, frame)
    except NoClosedFormError as exc:
        raise OfflineModelError(
            f"the off-line model (Figure 3.1) maps x–y positions of a planar chain, and "
            f"{exc.robot}'s frame {exc.frame!r} is not one: {exc.problem}; for the IK of "
            f"{exc.robot} use `kinframe ik {exc.robot} --target X Y Z`"
        ) from None
    sampling = Sampling.of(options, 1_000_000)
    centre, radius = reach_bound(robot, kin.frame)
    origin, shape = centred_grid(centre[:2], radius, cell_size)
    job = _MapJob(PlanarSampler.of(kin, sampling), origin, float(cell_size), shape)
    n_cells = int(np.prod(shape))
    best_m = np.full(n_cells, -np.inf)
    best_chunk = np.full(n_cells, np.iinfo(np.int64).max, dtype=np.int64)
    best_theta = np.full((n_cells, kin.n_joints), np.nan)
    for index, (cells, m, theta) in sampling.map(
        _best_in_chunk, job, f"{robot.name} manipulability map"
    ):
        # Order-independent merge: a larger p wins; equal p goes to the lower chunk index.
        old_m, old_chunk = best_m[cells], best_chunk[cells]
        win = (m > old_m) | ((m == old_m) & (index < old_chunk))
        cells = cells[win]
        best_m[cells] = m[win]
        best_chunk[cells] = index
        best_theta[cells] = theta[win]
    filled = np.isfinite(best_m)
    q = np.full((n_cells, robot.nq), np.nan)
    q[filled] = robot.neutral()
    q[np.ix_(filled, kin.q_indices)] = best_theta[filled]
    m = np.where(filled, best_m, np.nan)
    return ManipulabilityModel(
        robot=robot.name,
        frame=kin.frame,
        joint_names=tuple(robot.joint_names),
        origin=origin,
        cell_size=float(cell_size),
        height=kin.height,
        q=q.reshape(*shape, robot.nq),
        manipulability=m.reshape(shape),
        n_samples=sampling.n_samples,
        seed=sampling.seed,
        respect_limits=sampling.respect_limits,
        lower=robot.lower,
        upper=robot.upper,
    )
