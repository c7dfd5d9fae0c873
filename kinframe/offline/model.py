"""The off-line model: a grid of the most manipulable configurations, and its run-time queries."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from kinframe.exceptions import UnreachableTargetError
from kinframe.offline.errors import OfflineModelError
from kinframe.offline.files import read_fields, write_model
from kinframe.refinement import Refinement, SelfMotionProblem
from kinframe.robot import Robot

__all__ = ["ManipulabilityModel", "load_model"]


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
        # Plain Python numbers: the scalar look-up of :meth:`query` stays free of NumPy calls.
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
        """Write the model as a compressed ``.npz`` (layout in :mod:`kinframe.offline.files`)."""
        return write_model(self, path)

    @classmethod
    def load(cls, path: str | Path) -> ManipulabilityModel:
        """Read a model written by :meth:`save`.

        Raises:
            OfflineModelError: the file is missing, not a model, or of another format version.
        """
        return cls(**read_fields(path))


def load_model(path: str | Path) -> ManipulabilityModel:
    """Read a model file (see :meth:`ManipulabilityModel.load`)."""
    return ManipulabilityModel.load(path)
