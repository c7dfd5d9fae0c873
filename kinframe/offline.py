"""The maximum-manipulability off-line inverse kinematic model (section 3.6.3, Figure 3.1).

For a planar, redundant robot (the Utah/MIT finger: 3 joints for an x–y fingertip), every
fingertip position has a whole self-motion of configurations. The off-line model keeps, for
each cell of a grid over the plane, the sampled configuration with the largest manipulability
p = √det(J Jᵀ) (planar position task): the chapter's "most manipulable configuration of the
finger at each position in the workspace". Built once, it answers IK queries by a table look-up
(about a microsecond); :meth:`ManipulabilityModel.refine` then finds the most manipulable
configuration *exactly* at the query point.

Joint limits. Models are built within the robot's joint limits by default, so every answer is
a configuration the robot can take. The chapter's Figure 3.1 ignores them (revolute joints over
[−π, π)): ``respect_limits=False`` (``kinframe offline build --ignore-limits``) builds that
model, whose answers may lie outside the limits; :meth:`ManipulabilityModel.limit_violations`
names them. :meth:`ManipulabilityModel.refine` always answers within the limits, at the
constrained optimum of p along the self-motion, and reports the limit-free optimum alongside.

Building (:func:`build_manipulability_model`) streams chunks of uniformly sampled
configurations (closed-form vectorised kinematics, :func:`kinframe.workspace.planar_kinematics`)
and keeps only the per-cell best of each chunk, so a 10⁷-sample map never holds more than one
chunk of samples. The chunks run in this process by default, on a process pool
(``workers``), or on a Dask cluster (``scheduler``, the ``distributed`` extra). The merge is
order-independent (ties go to the lower chunk index), so every execution mode gives the same
model for the same seed.

File format (``.npz``, :data:`FORMAT_VERSION` = 2), written by :meth:`ManipulabilityModel.save`
with NumPy only (no pickles):

=================  ============================  ===============================================
key                shape / type                  meaning
=================  ============================  ===============================================
format_version     int                           2
robot              str                           robot name
frame              str                           the modelled frame (e.g. ``fingertip``)
joint_names        str (nq,)                     order of the configuration entries
origin             float (2,)                    world x, y [m] of the lower corner of cell 0, 0
cell_size          float                         cell edge [m]
height             float                         z [m] of the plane of motion
q                  float (nx, ny, nq)            best configuration per cell [rad]; NaN if empty
manipulability     float (nx, ny)                its manipulability [m²]; NaN if empty
n_samples          int                           configurations sampled
seed               int                           random seed
respect_limits     bool                          whether samples respected the joint limits
lower, upper       float (nq,)                   the robot's joint limits [rad, m]
=================  ============================  ===============================================

Cell ``(ix, iy)`` covers x ∈ [origin_x + ix·h, origin_x + (ix + 1)·h) and likewise in y.
Version 1 files (no limits) are refused with a request to rebuild.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from kinframe.exceptions import KinframeError, UnreachableTargetError
from kinframe.refinement import Refinement, SelfMotionProblem
from kinframe.robot import Robot
from kinframe.workspace import (
    DEFAULT_CHUNK,
    PlanarKinematics,
    centred_grid,
    chunk_rng,
    chunk_sizes,
    map_chunks,
    planar_kinematics,
    sampling_box,
)

__all__ = [
    "FORMAT_VERSION",
    "ManipulabilityModel",
    "OfflineModelError",
    "Refinement",
    "build_manipulability_model",
    "load_model",
]

#: Version of the ``.npz`` layout written by :meth:`ManipulabilityModel.save`.
FORMAT_VERSION = 2

_KEYS = (
    "format_version",
    "robot",
    "frame",
    "joint_names",
    "origin",
    "cell_size",
    "height",
    "q",
    "manipulability",
    "n_samples",
    "seed",
    "respect_limits",
    "lower",
    "upper",
)


class OfflineModelError(KinframeError):
    """An off-line model cannot be built, read or used as asked."""


@dataclass(frozen=True)
class ManipulabilityModel:
    """A grid of the most manipulable configurations of a planar frame.

    Attributes:
        robot: robot name.
        frame: the modelled frame.
        joint_names: the order of the configuration entries.
        origin: world x, y [m] of the lower corner of cell (0, 0).
        cell_size: cell edge h [m].
        height: z [m] of the plane of motion.
        q: best configuration per cell, shape (nx, ny, nq) [rad]; NaN rows for empty cells.
        manipulability: manipulability of that configuration (nx, ny) [m²]; NaN if empty.
        n_samples: configurations sampled to build the model.
        seed: the random seed.
        respect_limits: True if the samples respected the joint limits (the default); False
            for the chapter's Figure 3.1, where revolute joints span [−π, π) and stored
            configurations may lie outside the limits (:meth:`limit_violations` says which).
        lower, upper: the robot's joint limits (``nq``) [rad, m], for :meth:`within_limits`.
    """

    robot: str
    frame: str
    joint_names: tuple[str, ...]
    origin: np.ndarray
    cell_size: float
    height: float
    q: np.ndarray
    manipulability: np.ndarray
    n_samples: int
    seed: int
    respect_limits: bool
    lower: np.ndarray
    upper: np.ndarray
    _lookup: tuple = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        # Own, read-only copies: the model is immutable and never freezes a caller's arrays.
        q = np.array(self.q, dtype=float)
        m = np.array(self.manipulability, dtype=float)
        if q.ndim != 3 or m.shape != q.shape[:2] or q.shape[2] != len(self.joint_names):
            raise OfflineModelError(
                f"inconsistent model arrays: q {q.shape}, manipulability {m.shape}, "
                f"{len(self.joint_names)} joints"
            )
        if not (self.cell_size > 0 and math.isfinite(self.cell_size)):
            raise OfflineModelError(f"cell_size must be a positive length, got {self.cell_size}")
        origin = np.asarray(self.origin, dtype=float).reshape(2)
        lower = np.array(self.lower, dtype=float).reshape(-1)
        upper = np.array(self.upper, dtype=float).reshape(-1)
        if lower.shape != (q.shape[2],) or upper.shape != lower.shape:
            raise OfflineModelError(
                f"inconsistent joint limits: lower {lower.shape}, upper {upper.shape}, "
                f"{q.shape[2]} joints"
            )
        for array in (q, m, lower, upper):
            array.setflags(write=False)
        object.__setattr__(self, "lower", lower)
        object.__setattr__(self, "upper", upper)
        object.__setattr__(self, "q", q)
        object.__setattr__(self, "manipulability", m)
        object.__setattr__(self, "origin", origin)
        # Plain Python numbers: the look-up of :meth:`query` then costs about a microsecond.
        lookup = (float(origin[0]), float(origin[1]), 1.0 / self.cell_size, *q.shape[:2])
        object.__setattr__(self, "_lookup", lookup)

    # -- description ------------------------------------------------------------------------
    @property
    def shape(self) -> tuple[int, int]:
        """Number of cells (nx, ny)."""
        return (int(self.q.shape[0]), int(self.q.shape[1]))

    @property
    def covered(self) -> np.ndarray:
        """Cells holding a configuration (nx, ny) — the sampled reachable workspace."""
        return np.isfinite(self.manipulability)

    def extent(self) -> tuple[float, float, float, float]:
        """(xmin, xmax, ymin, ymax) of the grid [m] (for ``imshow``)."""
        nx, ny = self.shape
        x0, y0 = self.origin
        h = self.cell_size
        return (float(x0), float(x0 + nx * h), float(y0), float(y0 + ny * h))

    def axes(self) -> tuple[np.ndarray, np.ndarray]:
        """Cell-centre coordinates (x (nx,), y (ny,)) [m]."""
        h = self.cell_size
        nx, ny = self.shape
        return (
            self.origin[0] + (np.arange(nx) + 0.5) * h,
            self.origin[1] + (np.arange(ny) + 0.5) * h,
        )

    def best(self) -> tuple[np.ndarray, float, np.ndarray]:
        """The most manipulable cell: (centre x, y [m], manipulability, configuration)."""
        m = np.where(self.covered, self.manipulability, -np.inf)
        i, j = np.unravel_index(int(np.argmax(m)), m.shape)
        centre = self.origin + (np.array([i, j]) + 0.5) * self.cell_size
        return centre, float(m[i, j]), self.q[i, j].copy()

    # -- run-time queries -------------------------------------------------------------------
    def cell(self, x: float, y: float) -> tuple[int, int]:
        """Indices (ix, iy) of the cell holding the world point (x, y) [m] (may be off-grid)."""
        x0, y0, inv, _, _ = self._lookup
        return math.floor((x - x0) * inv), math.floor((y - y0) * inv)

    def query(self, x: float, y: float) -> np.ndarray:
        """The most manipulable configuration (``nq``) stored for the point (x, y) [m].

        Raises:
            UnreachableTargetError: the point is outside the grid or in a cell no sample
                reached (outside the reachable workspace).
        """
        x0, y0, inv, nx, ny = self._lookup
        try:
            i = math.floor((x - x0) * inv)
            j = math.floor((y - y0) * inv)
        except (ValueError, OverflowError, TypeError):
            raise OfflineModelError(
                f"query takes two finite numbers [m], got {x!r}, {y!r}"
            ) from None
        if 0 <= i < nx and 0 <= j < ny:
            row = self.q[i, j]
            if row[0] == row[0]:  # not NaN: the cell holds a configuration
                return row.copy()
        raise UnreachableTargetError(
            f"({x:.6g}, {y:.6g}) m is outside the {self.robot} {self.frame} model "
            f"(no sampled configuration within its cell)",
            reason="out of reach",
        )

    def query_many(self, xy: np.ndarray) -> np.ndarray:
        """Vectorised :meth:`query`: configurations (N, nq) for points (N, 2) [m].

        Rows for points outside the modelled workspace are NaN (see :meth:`contains`).
        """
        idx, ok = self._indices(xy)
        out = np.full((idx.shape[0], self.q.shape[2]), np.nan)
        out[ok] = self.q[idx[ok, 0], idx[ok, 1]]
        return out

    def values(self, xy: np.ndarray) -> np.ndarray:
        """Manipulability (N,) of the stored configuration at points (N, 2) [m]; NaN outside."""
        idx, ok = self._indices(xy)
        out = np.full(idx.shape[0], np.nan)
        out[ok] = self.manipulability[idx[ok, 0], idx[ok, 1]]
        return out

    def contains(self, xy: np.ndarray) -> np.ndarray:
        """True for each point (N, 2) whose cell holds a configuration."""
        return self._indices(xy)[1]

    def _indices(self, xy: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        xy = np.asarray(xy, dtype=float)
        if xy.ndim != 2 or xy.shape[1] != 2:
            raise OfflineModelError(f"points must have shape (N, 2) [m], got {xy.shape}")
        finite = np.all(np.isfinite(xy), axis=1)
        idx = np.zeros((xy.shape[0], 2), dtype=np.int64)
        idx[finite] = np.floor((xy[finite] - self.origin) / self.cell_size).astype(np.int64)
        ok = finite & np.all((idx >= 0) & (idx < np.array(self.shape)), axis=1)
        ok[ok] = self.covered[idx[ok, 0], idx[ok, 1]]
        return idx, ok

    # -- joint limits -------------------------------------------------------------------------
    def limit_violations(self, q: np.ndarray, tol: float = 1e-9) -> list[str]:
        """The entries of ``q`` (``nq``) outside the robot's joint limits, as
        ``"name=value not in [lower, upper]"`` (empty when ``q`` is within them)."""
        q = np.asarray(q, dtype=float).reshape(-1)
        return [
            f"{name}={v:.6g} not in [{lo:.6g}, {hi:.6g}]"
            for name, v, lo, hi in zip(self.joint_names, q, self.lower, self.upper, strict=True)
            if v < lo - tol or v > hi + tol
        ]

    def within_limits(self, q: np.ndarray, tol: float = 1e-9) -> bool:
        """True when ``q`` (``nq``) lies within the robot's joint limits (tolerance ``tol``)."""
        return not self.limit_violations(q, tol)

    def refine(
        self,
        robot: Robot,
        x: float,
        y: float,
        *,
        maximize: bool = True,
        tol: float = 1e-10,
        max_iterations: int = 200,
    ) -> Refinement:
        """The most manipulable configuration *exactly* at (x, y), within the joint limits.

        The cell's configuration sat up to a cell away from the point; this solves

            maximise p(θ) = √det(J Jᵀ)  subject to  x(θ) = (x, y),  lower ≤ θ ≤ upper,

        over the self-motion of the point (Eqs. 3.23–3.24 with a zero task velocity, plus the
        joint bounds). The ascent moves along the projected gradient κ = (I − C⁺C) ∂p/∂θ, where
        C stacks the task Jacobian and the rows of the joints held at a bound (an active set);
        a step that would cross a bound stops on it and holds that joint there; a held joint is
        released when its Lagrange multiplier says p grows inwards. It ends at a KKT point:
        κ = 0 and every held joint's gradient points out of the limits.

        Starts: the cell's configuration, projected onto the point (Gauss–Newton); when the
        self-motion is a curve (one redundant joint, e.g. the finger), the whole curve is traced
        (:func:`kinframe.redundancy.trace_self_motion`) and the best sample of each arc within
        the limits starts an ascent, so the answer is the best over the curve, not only near
        the cell. Without a start within the limits, the numeric solver looks for one.

        The limit-free optimum (the chapter's Figure 3.1 value at the point, from the same
        ascent without bounds) is reported alongside, so the cost of the limits shows.

        Args:
            robot: the modelled robot (its limits are the constraints).
            x, y: the point [m] (world).
            maximize: climb p; False returns the first configuration within the limits found
                at the point (no optimisation, no limit-free value).
            tol: position tolerance [m].
            max_iterations: ascent iteration cap.

        Raises:
            UnreachableTargetError: the point is outside the model.
            OfflineModelError: ``robot`` is not the modelled robot.
        """
        if robot.name != self.robot or tuple(robot.joint_names) != self.joint_names:
            raise OfflineModelError(
                f"this model is of {self.robot} ({', '.join(self.joint_names)}); "
                f"got robot {robot.name}"
            )
        q_cell = self.query(x, y)
        goal = np.eye(4)
        goal[:3, 3] = (x, y, self.height)
        problem = SelfMotionProblem.of(robot, self.frame, goal, tol)
        free_starts, bounded_starts = problem.starts(q_cell)
        if not bounded_starts:
            seed = problem.numeric_start(q_cell)
            if seed is None:
                return Refinement.unreachable(
                    f"no configuration within the joint limits puts {self.frame} at "
                    f"({x:.6g}, {y:.6g}) m (the point is in the model's cell, but outside the "
                    "workspace the limits allow)"
                )
            bounded_starts = [seed]
        if not maximize:
            q = bounded_starts[0]
            return problem.result(q, problem.ascent_state(q), None, 0)
        best = max(
            (problem.ascend(q0, max_iterations) for q0 in bounded_starts),
            key=lambda a: a.manipulability,
        )
        runs = [problem.ascend(q0, max_iterations, bounded=False) for q0 in (*free_starts, best.q)]
        top = max(a.manipulability for a in runs)
        # Of equally manipulable limit-free optima (the finger's mirror postures), name one
        # within the limits when there is one: then the limits cost nothing.
        ties = [a for a in runs if a.manipulability >= top * (1 - 1e-9)]
        free = next((a for a in ties if problem.wrapped(a.q) is not None), ties[0])
        return problem.result(best.q, best, free, best.iterations)

    # -- files ------------------------------------------------------------------------------
    def save(self, path: str | Path) -> Path:
        """Write the model as a compressed ``.npz`` (layout in the module docstring)."""
        path = Path(path)
        if path.suffix != ".npz":
            path = path.with_suffix(".npz")
        np.savez_compressed(
            path,
            format_version=np.int64(FORMAT_VERSION),
            robot=np.str_(self.robot),
            frame=np.str_(self.frame),
            joint_names=np.array(self.joint_names, dtype=str),
            origin=self.origin,
            cell_size=np.float64(self.cell_size),
            height=np.float64(self.height),
            q=self.q,
            manipulability=self.manipulability,
            n_samples=np.int64(self.n_samples),
            seed=np.int64(self.seed),
            respect_limits=np.bool_(self.respect_limits),
            lower=self.lower,
            upper=self.upper,
        )
        return path

    @classmethod
    def load(cls, path: str | Path) -> ManipulabilityModel:
        """Read a model written by :meth:`save`.

        Raises:
            OfflineModelError: the file is missing, not a model, or of another format version.
        """
        path = Path(path)
        if not path.is_file():
            raise OfflineModelError(
                f"no model file {path}; build one with build_manipulability_model"
            )
        try:
            with np.load(path, allow_pickle=False) as npz:
                data = {k: npz[k] for k in npz.files}
        except (OSError, ValueError):
            raise OfflineModelError(
                f"{path} is not a kinframe off-line model (.npz written by "
                "`kinframe offline build` or ManipulabilityModel.save)"
            ) from None
        if "format_version" not in data:
            raise OfflineModelError(
                f"{path} is not a kinframe off-line model: missing ['format_version']"
            )
        version = int(data["format_version"])
        if version != FORMAT_VERSION:
            raise OfflineModelError(
                f"{path} has format version {version}; this kinframe reads version "
                f"{FORMAT_VERSION}: rebuild the model (kinframe offline build)"
            )
        missing = [k for k in _KEYS if k not in data]
        if missing:
            raise OfflineModelError(f"{path} is not a kinframe off-line model: missing {missing}")
        return cls(
            robot=str(data["robot"]),
            frame=str(data["frame"]),
            joint_names=tuple(str(n) for n in data["joint_names"]),
            origin=data["origin"],
            cell_size=float(data["cell_size"]),
            height=float(data["height"]),
            q=data["q"],
            manipulability=data["manipulability"],
            n_samples=int(data["n_samples"]),
            seed=int(data["seed"]),
            respect_limits=bool(data["respect_limits"]),
            lower=data["lower"],
            upper=data["upper"],
        )


def load_model(path: str | Path) -> ManipulabilityModel:
    """Read a model file (see :meth:`ManipulabilityModel.load`)."""
    return ManipulabilityModel.load(path)


# -- building -------------------------------------------------------------------------------
@dataclass(frozen=True)
class _MapJob:
    """What a chunk needs: the kinematics, the sampling box and the grid."""

    kinematics: PlanarKinematics
    lower: np.ndarray
    upper: np.ndarray
    seed: int
    origin: np.ndarray
    cell_size: float
    shape: tuple[int, int]


def _best_in_chunk(job: _MapJob, index: int, n: int):
    """The best sample of each cell hit by chunk ``index``: (cells, manipulability, θ)."""
    rng = chunk_rng(job.seed, index)
    theta = rng.uniform(job.lower, job.upper, size=(n, job.lower.size))
    p, m = job.kinematics.manipulability(theta)
    idx = np.floor((p - job.origin) / job.cell_size).astype(np.int64)
    inside = np.all((idx >= 0) & (idx < np.array(job.shape)), axis=1)
    cells = np.ravel_multi_index(tuple(idx[inside].T), job.shape)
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
    n_samples: int = 1_000_000,
    seed: int = 0,
    respect_limits: bool = True,
    chunk_size: int = DEFAULT_CHUNK,
    workers: int | None = None,
    scheduler: Any = None,
    progress: bool = False,
) -> ManipulabilityModel:
    """Build the maximum-manipulability off-line IK model of a planar frame (Figure 3.1).

    Args:
        robot: a planar robot (e.g. ``utah_mit_finger``).
        frame: the modelled frame (the robot's default if ``None``).
        cell_size: grid cell edge [m] (1 mm suits the finger, whose reach is 0.102 m).
        n_samples: configurations sampled uniformly (10⁷ is fine: memory is one chunk).
        seed: random seed; the model depends only on (seed, n_samples, chunk_size).
        respect_limits: sample within the joint limits (the default), so every stored
            configuration is one the robot can take; False reproduces the chapter's Figure 3.1,
            whose revolute joints span [−π, π) (the model then answers with configurations
            outside the limits, which :meth:`ManipulabilityModel.limit_violations` names).
        chunk_size: samples per chunk.
        workers: processes for a local pool (see :func:`kinframe.workspace.map_chunks`).
        scheduler: a Dask ``distributed.Client`` or scheduler address (``"tcp://…:8786"``).
        progress: show a tqdm progress bar.

    Raises:
        OfflineModelError: the frame's chain is not planar (the model is of x–y positions).
    """
    from kinframe.ik.analytic.base import NoClosedFormError

    try:
        kin = planar_kinematics(robot, frame)
    except NoClosedFormError as exc:
        raise OfflineModelError(
            f"the off-line model (Figure 3.1) maps x–y positions of a planar chain, and "
            f"{exc.robot}'s frame {exc.frame!r} is not one: {exc.problem}; for the IK of "
            f"{exc.robot} use `kinframe ik {exc.robot} --target X Y Z`"
        ) from None
    lo, hi = sampling_box(kin.lower, kin.upper, np.array(kin.kinds) == "R", respect_limits)
    origin, shape = centred_grid(kin.base, kin.reach, cell_size)
    job = _MapJob(kin, lo, hi, int(seed), origin, float(cell_size), shape)
    n_cells = int(np.prod(shape))
    best_m = np.full(n_cells, -np.inf)
    best_chunk = np.full(n_cells, np.iinfo(np.int64).max, dtype=np.int64)
    best_theta = np.full((n_cells, kin.n_joints), np.nan)
    for index, (cells, m, theta) in map_chunks(
        _best_in_chunk,
        job,
        chunk_sizes(n_samples, chunk_size),
        workers=workers,
        scheduler=scheduler,
        progress=progress,
        description=f"{robot.name} manipulability map",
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
        n_samples=int(n_samples),
        seed=int(seed),
        respect_limits=bool(respect_limits),
        lower=robot.lower,
        upper=robot.upper,
    )
