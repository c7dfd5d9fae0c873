"""Configurations sampled uniformly in the joint ranges, chunk by chunk, and their frame poses.

Every sampling function takes the same keyword options (:class:`SamplingOptions`): how many
configurations, the seed, whether the joint limits bound them, the chunk size, and where the
chunks run (an :class:`~kinframe.executors.Executor`, or the command line's ``workers`` /
``scheduler`` / ``progress``). They are validated once, into a :class:`Sampling`.

A planar chain is sampled with its vectorised closed form (:class:`PlanarSampler`: (N, 2)
positions and angles φ); any other chain through Pinocchio, one configuration at a time
(:class:`PoseSampler`: (N, 3) positions and, on request, rotation matrices).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, TypedDict

import numpy as np
import pinocchio as pin

from kinframe.executors import (
    DEFAULT_CHUNK,
    Executor,
    ExecutorError,
    InProcess,
    Results,
    chunk_rng,
    chunk_sizes,
    executor_for,
    map_chunks,
)
from kinframe.robot import Robot
from kinframe.workspace.base import WorkspaceError
from kinframe.workspace.kinematics import PlanarKinematics, try_planar

if TYPE_CHECKING:
    from typing_extensions import Unpack

__all__ = [
    "PlanarSampler",
    "PoseSampler",
    "RunOptions",
    "Sampling",
    "SamplingOptions",
    "draw_chunk",
    "pose_sampler",
    "reachable_points",
    "sampling_box",
]


class RunOptions(TypedDict, total=False):
    """How configurations are drawn and where the chunks run (see :class:`Sampling`)."""

    seed: int
    respect_limits: bool
    chunk_size: int
    executor: Executor
    workers: int | None
    scheduler: Any
    progress: bool


class SamplingOptions(RunOptions, total=False):
    """:class:`RunOptions` and the number of configurations."""

    n_samples: int


_EXECUTION = ("workers", "scheduler", "progress")
_OPTIONS = frozenset(SamplingOptions.__optional_keys__)


@dataclass(frozen=True)
class Sampling:
    """A validated sampling request.

    Attributes:
        n_samples: configurations sampled uniformly within the joint ranges.
        seed: random seed; a result depends only on (seed, n_samples, chunk_size).
        respect_limits: sample within the joint limits; False: revolute joints over [−π, π)
            (the chapter's Figure 3.1 ignores the limits).
        chunk_size: samples per chunk (bounds the memory).
        executor: where the chunks run (default: this process).
        jobs: ``(chunk index, size)`` of the chunks.
    """

    n_samples: int
    seed: int = 0
    respect_limits: bool = True
    chunk_size: int = DEFAULT_CHUNK
    executor: Executor = field(default_factory=InProcess)
    jobs: list[tuple[int, int]] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        try:
            jobs = chunk_sizes(self.n_samples, self.chunk_size)
        except ExecutorError as exc:
            raise WorkspaceError(str(exc)) from None
        if not isinstance(self.executor, Executor):
            raise WorkspaceError(
                "executor must be an InProcess, ProcessPool or DaskCluster, "
                f"got {type(self.executor).__name__}"
            )
        object.__setattr__(self, "n_samples", int(self.n_samples))
        object.__setattr__(self, "chunk_size", int(self.chunk_size))
        object.__setattr__(self, "seed", int(self.seed))
        object.__setattr__(self, "respect_limits", bool(self.respect_limits))
        object.__setattr__(self, "jobs", jobs)

    @classmethod
    def of(cls, options: Mapping[str, Any], n_samples: int) -> Sampling:
        """The sampling that keyword ``options`` (:class:`SamplingOptions`) ask for.

        Args:
            options: the keywords a sampling function received.
            n_samples: the function's sample count (when ``options`` gives none).

        Raises:
            TypeError: a keyword that is not a sampling option.
            WorkspaceError: an invalid value, or both ``executor`` and ``workers`` /
                ``scheduler`` / ``progress``.
        """
        unknown = sorted(set(options) - _OPTIONS)
        if unknown:
            raise TypeError(
                f"unexpected keyword argument(s) {', '.join(unknown)}; the sampling options "
                f"are {', '.join(sorted(_OPTIONS))}"
            )
        values = dict(options)
        # None and False are what the command line passes on for an option it was not given
        # (by identity: workers=0 means every core).
        given = {k: values.pop(k, None) for k in _EXECUTION}
        shorthand = {k: v for k, v in given.items() if v is not None and v is not False}
        if values.get("executor") is None:
            values["executor"] = executor_for(**shorthand)
        elif shorthand:
            raise WorkspaceError(
                f"give executor= or {'/'.join(shorthand)}=, not both (the executor carries them)"
            )
        values.setdefault("n_samples", n_samples)
        return cls(**values)

    def map(
        self, function: Callable[..., Any], context: Any, description: str = "chunks"
    ) -> Results:
        """Run ``function(context, index, size)`` for every chunk on :attr:`executor` (see
        :func:`kinframe.executors.map_chunks`)."""
        return map_chunks(function, context, self.jobs, self.executor, description=description)


def sampling_box(
    lower: np.ndarray, upper: np.ndarray, revolute: np.ndarray, respect_limits: bool
) -> tuple[np.ndarray, np.ndarray]:
    """Bounds [rad or m] to sample joint values in.

    Revolute joints span their limits, or the full turn [−π, π) when ``respect_limits`` is False
    (the chapter's Figure 3.1 ignores limits); infinite bounds become [−π, π].
    """
    lo = np.asarray(lower, dtype=float).copy()
    hi = np.asarray(upper, dtype=float).copy()
    revolute = np.asarray(revolute, dtype=bool)
    if not respect_limits:
        lo[revolute], hi[revolute] = -math.pi, math.pi
    bad = ~(np.isfinite(lo) & np.isfinite(hi))
    lo[bad], hi[bad] = -math.pi, math.pi
    return lo, hi


@dataclass(frozen=True)
class PlanarSampler:
    """Chunk input of the closed-form path: the kinematics and the sampling box (chain joints)."""

    kinematics: PlanarKinematics
    lower: np.ndarray
    upper: np.ndarray
    seed: int

    @classmethod
    def of(cls, kinematics: PlanarKinematics, sampling: Sampling) -> PlanarSampler:
        revolute = np.array(kinematics.kinds) == "R"
        box = sampling_box(kinematics.lower, kinematics.upper, revolute, sampling.respect_limits)
        return cls(kinematics, *box, sampling.seed)

    def configurations(self, index: int, n: int) -> np.ndarray:
        """The chain joints' values (n, k) of chunk ``index``."""
        return chunk_rng(self.seed, index).uniform(self.lower, self.upper, (n, self.lower.size))

    def draw(self, index: int, n: int) -> tuple[np.ndarray, np.ndarray]:
        """Positions (n, 2) [m] and orientations φ (n,) [rad] of chunk ``index``."""
        return self.kinematics.poses(self.configurations(index, n))

    def world(self, p: np.ndarray) -> np.ndarray:
        """Chunk positions as (N, 3) world points [m], on the plane of motion."""
        return np.column_stack([p, np.full(p.shape[0], self.kinematics.height)])


@dataclass(frozen=True)
class PoseSampler:
    """Chunk input of the Pinocchio path: the model, the frame and the sampling box (nq)."""

    model: pin.Model
    frame_id: int
    lower: np.ndarray
    upper: np.ndarray
    seed: int
    rotations: bool

    @classmethod
    def of(
        cls, robot: Robot, frame: str | None, sampling: Sampling, rotations: bool
    ) -> PoseSampler:
        if robot.nq != robot.nv:
            raise WorkspaceError(
                f"{robot.name}: workspace sampling needs plain revolute/prismatic joints "
                f"(nq == nv), got nq = {robot.nq}, nv = {robot.nv}; lock the other joints with "
                f"robot.locked([...])"
            )
        revolute = robot.joint_space.angle_q
        box = sampling_box(robot.lower, robot.upper, revolute, sampling.respect_limits)
        return cls(robot.model, robot.frame_id(frame), *box, sampling.seed, rotations)

    def draw(self, index: int, n: int) -> tuple[np.ndarray, np.ndarray | None]:
        """Positions (n, 3) [m] and, with :attr:`rotations`, rotations (n, 3, 3) of chunk
        ``index``."""
        Q = chunk_rng(self.seed, index).uniform(self.lower, self.upper, (n, self.lower.size))
        model, fid = self.model, self.frame_id
        data = model.createData()
        positions = np.empty((n, 3))
        rotations = np.empty((n, 3, 3)) if self.rotations else None
        fk, update = pin.forwardKinematics, pin.updateFramePlacement
        for k in range(n):
            fk(model, data, Q[k])
            M = update(model, data, fid)
            positions[k] = M.translation
            if rotations is not None:
                rotations[k] = M.rotation
        return positions, rotations

    def world(self, p: np.ndarray) -> np.ndarray:
        """Chunk positions as (N, 3) world points [m] (they are already)."""
        return p


def pose_sampler(
    robot: Robot, frame: str | None, sampling: Sampling, rotations: bool = False
) -> PlanarSampler | PoseSampler:
    """The chunk input of a sampling run: the vectorised closed form of a planar chain, else
    Pinocchio FK (with rotation matrices when ``rotations``)."""
    kin = try_planar(robot, frame)
    if kin is not None:
        return PlanarSampler.of(kin, sampling)
    return PoseSampler.of(robot, frame, sampling, rotations)


def draw_chunk(sampler: PlanarSampler | PoseSampler, index: int, n: int) -> tuple:
    """Chunk ``index`` (``n`` samples) of ``sampler`` (a module-level function, so that a pool
    or a Dask worker imports it by name)."""
    return sampler.draw(index, n)


def reachable_points(
    robot: Robot, n_samples: int, frame: str | None = None, **options: Unpack[RunOptions]
) -> np.ndarray:
    """World positions (n_samples, 3) [m] of ``frame`` at uniformly sampled configurations.

    Planar robots use the closed form of :func:`~kinframe.workspace.planar_kinematics`; others
    Pinocchio. The result does not depend on where the chunks run.

    Args:
        robot: the robot.
        n_samples: configurations sampled.
        frame: the frame (the robot's default if ``None``).
        **options: :class:`RunOptions` (seed, respect_limits, chunk_size, executor or workers /
            scheduler / progress).
    """
    sampling = Sampling.of(options, n_samples)
    sampler = pose_sampler(robot, frame, sampling)
    out = np.empty((sampling.n_samples, 3))
    starts = np.cumsum([0] + [n for _, n in sampling.jobs])
    for i, (p, _) in sampling.map(draw_chunk, sampler):
        out[starts[i] : starts[i + 1]] = sampler.world(p)
    return out
