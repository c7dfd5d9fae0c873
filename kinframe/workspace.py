"""Reachable and dextrous workspaces by sampling the configuration space (section 3.4).

The reachable workspace is the image of the configuration space, within the joint limits, under
forward kinematics. It is estimated here by sampling configurations uniformly in the joint
ranges and streaming the frame positions into compact summaries:

* planar robots (:func:`planar_workspace`): the outer and inner boundary as radial max / min per
  polar-angle bin around the first joint, plus a sub-sample of the point cloud;
* any robot (:func:`voxel_workspace`): a :class:`VoxelGrid` of sample counts;
* the dextrous workspace (:func:`dextrous_workspace`): per cell, the fraction of an orientation
  set the frame reaches there (φ bins in the plane, a set of rotations in 3-D);
* the region map of the 2R arm (:func:`solution_count_map`): 0, 1 or 2 IK solutions per point.

Speed. For the chapter's planar arms, :func:`planar_kinematics` derives the closed-form forward
kinematics and Jacobian of the chain from the Pinocchio model's joint placements (cumulative
angles and link vectors, Eqs. of Figure 3.6 and section 3.7) and evaluates them on whole arrays
of configurations, about 10⁶ samples in a fraction of a second. Other robots go through
Pinocchio one sample at a time; :func:`map_chunks` spreads the chunks of samples over the
machine's cores (a process pool whose workers receive the model once) or over a Dask cluster.

Determinism. Chunk ``i`` of a computation seeded with ``seed`` draws from
``SeedSequence(seed, spawn_key=(i,))``, so a result depends only on the seed, the sample count
and the chunk size, never on how the chunks were executed.

Grids. Cells are indexed x first (``grid[ix, iy(, iz)]``); cell ``i`` along an axis covers
``[origin + i·size, origin + (i + 1)·size)`` [m]. Grids built here are centred on the robot's
first joint, which is the centre of a cell.
"""

from __future__ import annotations

import asyncio
import math
import multiprocessing
import os
import socket
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import (
    FIRST_COMPLETED,
    Future,
    ProcessPoolExecutor,
    ThreadPoolExecutor,
    wait,
)
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pinocchio as pin

from kinframe.exceptions import KinframeError, MissingExtraError
from kinframe.ik.analytic.chain import PlanarChain, planar_chain
from kinframe.registry import RobotSpec
from kinframe.robot import Robot

__all__ = [
    "DEFAULT_CHUNK",
    "INFINITE_SOLUTIONS",
    "SCHEDULER_CONNECT_TIMEOUT",
    "DextrousMap",
    "PlanarKinematics",
    "PlanarWorkspace",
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

#: Solution count of a point reached by infinitely many configurations (the base of an l1 = l2
#: 2R arm), in :class:`SolutionCountMap`.
INFINITE_SOLUTIONS = -1

_TWO_PI = 2.0 * math.pi
#: Samples per chunk: large enough to amortise NumPy calls, small enough for a few MB per chunk.
DEFAULT_CHUNK = 1 << 16


class WorkspaceError(KinframeError):
    """Invalid workspace request (sample count, cell size, robot structure …)."""


class SchedulerConnectionError(WorkspaceError):
    """No Dask scheduler answers at the given address.

    Attributes:
        address: the scheduler address, as given.
    """

    def __init__(self, address: str, problem: str):
        self.address = address
        super().__init__(f"cannot connect to the Dask scheduler at {address}: {problem}")


#: Seconds to wait for a Dask scheduler to answer before giving up.
SCHEDULER_CONNECT_TIMEOUT = 5.0


# -- closed-form planar kinematics on arrays ------------------------------------------------------
@dataclass(frozen=True)
class PlanarKinematics:
    """Vectorised forward kinematics and planar Jacobian of one frame of a planar serial chain.

    Built by :func:`planar_kinematics` from the Pinocchio model: each joint contributes its fixed
    placement (rotation γ_i about z, translation t_i) and its motion (a rotation s_i·q_i about z
    or a slide along a_i), so the world position is the sum of the link vectors rotated by the
    cumulative angles (for the 2R arm, x = l1 c1 + l2 c12, y = l1 s1 + l2 s12; section 3.3).

    Attributes:
        robot: robot name (for messages).
        frame: the end frame.
        nq: size of the robot's configuration vector.
        q_indices: configuration indices of the chain joints, base outward.
        kinds: ``"R"`` or ``"P"`` per chain joint.
        signs: +1 (axis +z) or −1 (axis −z) per chain joint (revolute).
        axes: slide direction in the joint frame per chain joint, shape (k, 2) (prismatic).
        angles: fixed rotation γ_i [rad] of each joint placement, shape (k,).
        offsets: fixed translation t_i [m] of each joint placement, shape (k, 2).
        tool_angle: rotation [rad] of the frame in the last joint's frame.
        tool_offset: translation [m] of the frame in the last joint's frame, shape (2,).
        lower, upper: limits of the chain joints [rad or m], shape (k,).
        height: z [m] of the plane of motion.
    """

    robot: str
    frame: str
    nq: int
    q_indices: np.ndarray
    kinds: tuple[str, ...]
    signs: np.ndarray
    axes: np.ndarray
    angles: np.ndarray
    offsets: np.ndarray
    tool_angle: float
    tool_offset: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    height: float

    @property
    def n_joints(self) -> int:
        """Number of joints in the chain."""
        return len(self.kinds)

    @property
    def base(self) -> np.ndarray:
        """World x–y position [m] of the first joint (the centre of the workspace)."""
        return self.offsets[0].copy()

    @property
    def reach(self) -> float:
        """Upper bound [m] on the distance from :attr:`base` to the frame."""
        r = float(np.linalg.norm(self.offsets[1:], axis=1).sum() + np.hypot(*self.tool_offset))
        for kind, lo, hi in zip(self.kinds, self.lower, self.upper, strict=True):
            if kind == "P":
                r += max(abs(lo), abs(hi))
        return r

    def chain_values(self, Q: np.ndarray) -> np.ndarray:
        """The chain joints' columns (N, k) of configurations ``Q`` of shape (N, nq) or (N, k)."""
        Q = np.asarray(Q, dtype=float)
        if Q.ndim == 1:
            Q = Q[None, :]
        if Q.ndim != 2 or Q.shape[1] not in (self.nq, self.n_joints):
            raise WorkspaceError(
                f"{self.robot}: configurations must have shape (N, {self.nq}) (full q) or "
                f"(N, {self.n_joints}) (chain joints), got {Q.shape}"
            )
        return Q[:, self.q_indices] if Q.shape[1] == self.nq else Q

    def _walk(self, theta: np.ndarray, jacobian: bool):
        n = theta.shape[0]
        gamma = np.zeros(n)
        p = np.zeros((n, 2))
        pivots: list[tuple[int, np.ndarray | None, np.ndarray | None]] = []
        for i, kind in enumerate(self.kinds):
            c, s = np.cos(gamma), np.sin(gamma)
            tx, ty = self.offsets[i]
            p[:, 0] += c * tx - s * ty
            p[:, 1] += s * tx + c * ty
            gamma = gamma + self.angles[i]
            if kind == "R":
                if jacobian:
                    pivots.append((i, p.copy(), None))
                gamma = gamma + self.signs[i] * theta[:, i]
            else:
                c, s = np.cos(gamma), np.sin(gamma)
                ax, ay = self.axes[i]
                direction = np.stack([c * ax - s * ay, s * ax + c * ay], axis=1)
                p += direction * theta[:, i : i + 1]
                if jacobian:
                    pivots.append((i, None, direction))
        c, s = np.cos(gamma), np.sin(gamma)
        tx, ty = self.tool_offset
        p[:, 0] += c * tx - s * ty
        p[:, 1] += s * tx + c * ty
        return p, gamma + self.tool_angle, pivots

    def poses(self, Q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Positions (N, 2) [m] and orientations φ (N,) [rad, unwrapped] of the frame."""
        p, phi, _ = self._walk(self.chain_values(Q), jacobian=False)
        return p, phi

    def positions(self, Q: np.ndarray) -> np.ndarray:
        """World x–y positions (N, 2) [m] of the frame at configurations ``Q``."""
        return self.poses(Q)[0]

    def chain_jacobians(self, Q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Positions (N, 2) and the 2×k planar Jacobians (N, 2, k) w.r.t. the chain joints.

        Column i of a revolute joint is s_i ẑ × (p − p_i) (Eq. 3.21 for the 2R arm), of a
        prismatic joint its world slide direction.
        """
        theta = self.chain_values(Q)
        p, _, pivots = self._walk(theta, jacobian=True)
        J = np.empty((theta.shape[0], 2, self.n_joints))
        for i, pivot, direction in pivots:
            if pivot is not None:
                r = p - pivot
                J[:, 0, i] = -self.signs[i] * r[:, 1]
                J[:, 1, i] = self.signs[i] * r[:, 0]
            else:
                J[:, :, i] = direction
        return p, J

    def jacobians(self, Q: np.ndarray) -> np.ndarray:
        """Planar Jacobians (N, 2, nq): the rows [ẋ, ẏ] of :meth:`Robot.task_jacobian`."""
        _, Jc = self.chain_jacobians(Q)
        J = np.zeros((Jc.shape[0], 2, self.nq))
        J[:, :, self.q_indices] = Jc
        return J

    def manipulability(self, Q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Positions (N, 2) [m] and manipulability √det(J Jᵀ) (N,) of the planar task.

        For a 2×k Jacobian with rows a and b, det(J Jᵀ) = |a|²|b|² − (a·b)² (section 3.6.3).
        """
        p, J = self.chain_jacobians(Q)
        a, b = J[:, 0], J[:, 1]
        det = np.einsum("ij,ij->i", a, a) * np.einsum("ij,ij->i", b, b)
        det -= np.einsum("ij,ij->i", a, b) ** 2
        return p, np.sqrt(np.maximum(det, 0.0))


def planar_kinematics(robot: Robot, frame: str | None = None) -> PlanarKinematics:
    """The closed-form, vectorised kinematics of ``frame``'s planar chain, read from the model.

    Raises:
        FrameNotFoundError: unknown frame.
        NoClosedFormError: the chain leaves the x–y plane (use the Pinocchio sampling path).
    """
    chain: PlanarChain = planar_chain(robot, frame)
    joints = chain.joints
    return PlanarKinematics(
        robot=robot.name,
        frame=chain.frame,
        nq=robot.nq,
        q_indices=chain.q_indices,
        kinds=tuple(j.kind for j in joints),
        signs=np.array([j.sign for j in joints]),
        axes=np.array([j.axis for j in joints]).reshape(-1, 2),
        angles=np.array([p.angle for p in chain.placements]),
        offsets=np.array([p.xy for p in chain.placements]).reshape(-1, 2),
        tool_angle=chain.tool.angle,
        tool_offset=np.asarray(chain.tool.xy, dtype=float),
        lower=np.array([j.lower for j in joints]),
        upper=np.array([j.upper for j in joints]),
        height=chain.height,
    )


def has_planar_closed_form(robot: Robot, frame: str | None = None) -> bool:
    """True when ``frame`` of a planar robot is sampled with the vectorised closed form."""
    return _try_planar(robot, frame) is not None


def _try_planar(robot: Robot, frame: str | None) -> PlanarKinematics | None:
    if not robot.planar:
        return None
    from kinframe.ik.analytic.base import NoClosedFormError

    try:
        return planar_kinematics(robot, frame)
    except NoClosedFormError:
        return None


# -- sampling and chunked execution ---------------------------------------------------------------
def chunk_rng(seed: int, index: int) -> np.random.Generator:
    """The generator of chunk ``index`` of a computation seeded with ``seed``."""
    return np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(index,)))


def chunk_sizes(n_samples: int, chunk_size: int) -> list[tuple[int, int]]:
    """``(chunk index, size)`` of the chunks of ``n_samples`` samples (the last may be short)."""
    if not (isinstance(n_samples, (int, np.integer)) and n_samples > 0):
        raise WorkspaceError(f"n_samples must be a positive integer, got {n_samples!r}")
    if not (isinstance(chunk_size, (int, np.integer)) and chunk_size > 0):
        raise WorkspaceError(f"chunk_size must be a positive integer, got {chunk_size!r}")
    full, rest = divmod(int(n_samples), int(chunk_size))
    sizes = [int(chunk_size)] * full + ([rest] if rest else [])
    return list(enumerate(sizes))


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


def _cpu_count() -> int:
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # pragma: no cover - not Linux
        return os.cpu_count() or 1


# The context of a pool worker, set once per process by the pool's initializer so that the robot
# (model, sampler) is shipped to each worker once, not with every chunk.
_WORKER_CONTEXT: Any = None


def _init_worker(context: Any) -> None:
    global _WORKER_CONTEXT
    _WORKER_CONTEXT = context


def _call_in_worker(function: Callable, job: tuple) -> Any:
    return function(_WORKER_CONTEXT, *job)


def map_chunks(
    function: Callable[..., Any],
    context: Any,
    jobs: Sequence[tuple],
    *,
    workers: int | None = None,
    scheduler: Any = None,
    progress: bool = False,
    description: str = "chunks",
) -> Iterator[tuple[int, Any]]:
    """Run ``function(context, *job)`` for every job and yield ``(job index, result)``.

    Results arrive in completion order, so a caller must reduce them order-independently (or
    sort them). At most twice as many jobs as workers are in flight, so memory stays bounded.
    Pool workers are started with "spawn": as in any multiprocessing program, a script that
    uses ``workers > 1`` must guard its entry point with ``if __name__ == "__main__":``.

    Args:
        function: a module-level (picklable) function.
        context: the shared, picklable input (a model, a sampler); sent to each worker once.
        jobs: argument tuples, one per chunk.
        workers: ``None`` or 1: run in this process; ``n > 1``: a pool of n processes;
            0 or −1: one process per available core.
        scheduler: a Dask ``distributed.Client`` or a scheduler address (``"tcp://host:8786"``)
            to run the chunks on a Dask cluster (the ``distributed`` extra); overrides
            ``workers``. The cluster's workers need kinframe installed, since they import
            ``function`` by name.
        progress: show a tqdm progress bar (the ``plot`` extra).
        description: the progress bar's label.

    Raises:
        SchedulerConnectionError: no scheduler answers at the address within
            :data:`SCHEDULER_CONNECT_TIMEOUT` (nothing listens there: at once).
    """
    jobs = list(jobs)
    # Connect before the progress bar starts, so an unreachable cluster fails in one line.
    client, own = _dask_client(scheduler) if scheduler is not None else (None, False)
    bar = None
    try:
        bar = _progress_bar(len(jobs), description) if progress else None
        if client is not None:
            runner = _run_dask(function, context, jobs, client)
        else:
            n = _cpu_count() if workers in (0, -1) else (workers or 1)
            if n < 1:
                raise WorkspaceError(f"workers must be ≥ 1, 0 or −1 (all cores), got {workers}")
            if n == 1 or len(jobs) <= 1:
                runner = ((i, function(context, *job)) for i, job in enumerate(jobs))
            else:
                runner = _run_pool(function, context, jobs, min(n, len(jobs)))
        for item in runner:
            if bar is not None:
                bar.update(1)
            yield item
    finally:
        if bar is not None:
            bar.close()
        if own:
            client.close()


def _progress_bar(total: int, description: str):
    try:
        from tqdm.auto import tqdm
    except ImportError:
        raise MissingExtraError("tqdm", "plot") from None
    return tqdm(total=total, desc=description, unit="chunk")


def _run_pool(function, context, jobs, n_workers) -> Iterator[tuple[int, Any]]:
    # "spawn" rather than fork: the parent may run threads (a Dask client, a progress bar)
    # that a forked child would inherit in an undefined state.
    ctx = multiprocessing.get_context("spawn")
    with ProcessPoolExecutor(
        max_workers=n_workers, mp_context=ctx, initializer=_init_worker, initargs=(context,)
    ) as pool:
        pending: dict[Future, int] = {}
        queue = iter(enumerate(jobs))
        for i, job in queue:
            pending[pool.submit(_call_in_worker, function, job)] = i
            if len(pending) >= 2 * n_workers:
                break
        while pending:
            done, _ = wait(pending, return_when=FIRST_COMPLETED)
            for future in done:
                index = pending.pop(future)
                yield index, future.result()
                nxt = next(queue, None)
                if nxt is not None:
                    pending[pool.submit(_call_in_worker, function, nxt[1])] = nxt[0]


def _dask_client(scheduler: Any) -> tuple[Any, bool]:
    """The Dask client of ``scheduler`` and whether this call opened it (and must close it)."""
    try:
        from distributed import Client
    except ImportError:
        raise MissingExtraError("dask.distributed", "distributed") from None
    if isinstance(scheduler, Client):
        return scheduler, False
    if not isinstance(scheduler, str):
        raise WorkspaceError(
            f"scheduler must be a distributed.Client or an address such as 'tcp://host:8786', "
            f"got {type(scheduler).__name__}"
        )
    _check_scheduler(scheduler)
    try:
        client = Client(scheduler, timeout=SCHEDULER_CONNECT_TIMEOUT, set_as_default=False)
    except OSError:
        raise SchedulerConnectionError(
            scheduler,
            f"no answer within {SCHEDULER_CONNECT_TIMEOUT:g} s: check that `dask scheduler` "
            "runs there and listens on that port",
        ) from None
    return client, True


def _check_scheduler(address: str) -> None:
    """Fail fast, in one line, unless a Dask scheduler answers at ``address``.

    ``distributed.Client`` retries a refused connection until its timeout, and waits for ever on
    a port that accepts TCP but never speaks the Dask protocol (another service), so a bounded
    probe runs first: a TCP connection (tcp:// addresses), then the scheduler's ``identity``
    call under :data:`SCHEDULER_CONNECT_TIMEOUT`.
    """
    from distributed.comm import parse_address, parse_host_port

    try:
        scheme, location = parse_address(address)
        host, port = parse_host_port(location) if scheme == "tcp" else (None, None)
    except ValueError as exc:
        raise SchedulerConnectionError(
            address, f"not a scheduler address ({exc}); give one such as tcp://host:8786"
        ) from None
    if host is not None:
        try:
            with socket.create_connection((host, port), timeout=SCHEDULER_CONNECT_TIMEOUT):
                pass
        except OSError as exc:
            why = (
                f"no answer within {SCHEDULER_CONNECT_TIMEOUT:g} s"
                if isinstance(exc, TimeoutError)
                else (exc.strerror or str(exc) or type(exc).__name__).lower()
            )
            raise SchedulerConnectionError(
                address, f"{why}: check that `dask scheduler` runs there"
            ) from None
    try:
        # In a thread of its own: the caller may already run an event loop (a notebook).
        with ThreadPoolExecutor(max_workers=1) as pool:
            identity = pool.submit(asyncio.run, _scheduler_identity(address)).result()
    except ValueError as exc:  # an unknown transport, a malformed address
        raise SchedulerConnectionError(
            address, f"not a scheduler address ({exc}); give one such as tcp://host:8786"
        ) from None
    except Exception as exc:
        # Whatever the probe meets means "no scheduler here": a silent port times out, another
        # service's bytes can fail anywhere in the Dask protocol (even as a MemoryError, when
        # read as a frame length).
        detail = (
            f"no answer from a Dask scheduler within {SCHEDULER_CONNECT_TIMEOUT:g} s"
            if isinstance(exc, TimeoutError)
            else f"the server there does not speak the Dask protocol ({type(exc).__name__})"
        )
        raise SchedulerConnectionError(
            address, f"{detail}: check that `dask scheduler` runs there and listens on that port"
        ) from None
    kind = identity.get("type") if isinstance(identity, dict) else None
    if kind != "Scheduler":
        raise SchedulerConnectionError(
            address, f"a Dask {kind or 'server'} answers there, not a scheduler"
        )


async def _scheduler_identity(address: str) -> Any:
    from distributed.core import rpc

    remote = rpc(address, timeout=SCHEDULER_CONNECT_TIMEOUT)
    try:
        return await asyncio.wait_for(remote.identity(), SCHEDULER_CONNECT_TIMEOUT)
    finally:
        await remote.close_rpc()


def _run_dask(function, context, jobs, client) -> Iterator[tuple[int, Any]]:
    from distributed import as_completed

    shared = None
    try:
        # A unique key (hash=False): two runs with equal contexts must not share, and release,
        # one scattered object.
        shared = client.scatter(context, broadcast=True, hash=False)
        n_workers = max(1, len(client.scheduler_info().get("workers", {})))
        queue = iter(enumerate(jobs))
        index_of: dict[str, int] = {}

        def submit(i: int, job: tuple):
            future = client.submit(function, shared, *job, pure=False)
            index_of[future.key] = i
            return future

        first = [submit(i, job) for i, job in _take(queue, 2 * n_workers)]
        stream = as_completed(first, loop=client.loop)  # this client, not a default one
        for future in stream:
            index = index_of.pop(future.key)
            result = future.result()
            future.release()
            nxt = next(queue, None)
            if nxt is not None:
                stream.add(submit(*nxt))
            yield index, result
    finally:
        if shared is not None:
            shared.release()


def _take(iterator: Iterator, n: int) -> list:
    out = []
    for item in iterator:
        out.append(item)
        if len(out) >= n:
            break
    return out


@dataclass(frozen=True)
class _PlanarSampler:
    """Chunk input of the closed-form path: kinematics plus the sampling box."""

    kinematics: PlanarKinematics
    lower: np.ndarray
    upper: np.ndarray
    seed: int


def _planar_chunk(sampler: _PlanarSampler, index: int, n: int) -> tuple[np.ndarray, np.ndarray]:
    rng = chunk_rng(sampler.seed, index)
    theta = rng.uniform(sampler.lower, sampler.upper, size=(n, sampler.lower.size))
    return sampler.kinematics.poses(theta)


@dataclass(frozen=True)
class _PoseSampler:
    """Chunk input of the Pinocchio path: the model, the frame and the sampling box (nq)."""

    model: pin.Model
    frame_id: int
    lower: np.ndarray
    upper: np.ndarray
    seed: int
    rotations: bool


def _pinocchio_chunk(
    sampler: _PoseSampler, index: int, n: int
) -> tuple[np.ndarray, np.ndarray | None]:
    rng = chunk_rng(sampler.seed, index)
    Q = rng.uniform(sampler.lower, sampler.upper, size=(n, sampler.lower.size))
    model, fid = sampler.model, sampler.frame_id
    data = model.createData()
    positions = np.empty((n, 3))
    rotations = np.empty((n, 3, 3)) if sampler.rotations else None
    fk, update = pin.forwardKinematics, pin.updateFramePlacement
    for k in range(n):
        fk(model, data, Q[k])
        M = update(model, data, fid)
        positions[k] = M.translation
        if rotations is not None:
            rotations[k] = M.rotation
    return positions, rotations


def _revolute_mask(robot: Robot) -> np.ndarray:
    mask = np.zeros(robot.nq, dtype=bool)
    for joint, kind in zip(list(robot.model.joints)[1:], robot.joint_types(), strict=True):
        if kind in ("revolute", "continuous"):
            mask[joint.idx_q : joint.idx_q + joint.nq] = True
    return mask


def _pose_sampler(
    robot: Robot, frame: str | None, seed: int, respect_limits: bool, rotations: bool
) -> _PoseSampler:
    if robot.nq != robot.nv:
        raise WorkspaceError(
            f"{robot.name}: workspace sampling needs plain revolute/prismatic joints "
            f"(nq == nv), got nq = {robot.nq}, nv = {robot.nv}; lock the other joints with "
            f"robot.locked([...])"
        )
    lo, hi = sampling_box(robot.lower, robot.upper, _revolute_mask(robot), respect_limits)
    return _PoseSampler(robot.model, robot.frame_id(frame), lo, hi, int(seed), rotations)


def _planar_sampler(kin: PlanarKinematics, seed: int, respect_limits: bool) -> _PlanarSampler:
    lo, hi = sampling_box(kin.lower, kin.upper, np.array(kin.kinds) == "R", respect_limits)
    return _PlanarSampler(kin, lo, hi, int(seed))


def _chunk_sampler(
    robot: Robot,
    kin: PlanarKinematics | None,
    frame: str | None,
    seed: int,
    respect_limits: bool,
    rotations: bool = False,
) -> tuple[Any, Callable]:
    """The chunk input and function of a sampling run: the vectorised closed form ``kin`` of a
    planar chain ((N, 2) positions and angles φ), else Pinocchio FK ((N, 3) positions and, with
    ``rotations``, rotation matrices)."""
    if kin is not None:
        return _planar_sampler(kin, seed, respect_limits), _planar_chunk
    return _pose_sampler(robot, frame, seed, respect_limits, rotations), _pinocchio_chunk


def _world_positions(p: np.ndarray, kin: PlanarKinematics | None) -> np.ndarray:
    """Chunk positions as (N, 3) world points [m]: planar ones lifted to the plane's height."""
    if kin is None:
        return p
    return np.column_stack([p, np.full(p.shape[0], kin.height)])


def _chain_joint_ids(model: pin.Model, fid: int) -> list[int]:
    """The joints that move frame ``fid``, base outward (``model.supports`` without the world)."""
    return list(model.supports[model.frames[fid].parentJoint])[1:]


def reach_bound(robot: Robot, frame: str | None = None) -> tuple[np.ndarray, float]:
    """A ball that contains the whole reachable workspace of ``frame``.

    Returns:
        ``(centre, radius)``: the world position [m] of the first joint of the frame's chain and
        the sum of the link offsets after it, plus the travel of prismatic joints [m].
    """
    model = robot.model
    fid = robot.frame_id(frame)
    pin_frame = model.frames[fid]
    chain = _chain_joint_ids(model, fid)
    if not chain:
        return robot.fk(robot.neutral(), frame)[:3, 3].copy(), 0.0
    centre = model.jointPlacements[chain[0]].translation.copy()
    radius = sum(float(np.linalg.norm(model.jointPlacements[j].translation)) for j in chain[1:])
    radius += float(np.linalg.norm(pin_frame.placement.translation))
    for j in chain:
        joint = model.joints[j]
        if joint.shortname().startswith("JointModelP"):
            lo = model.lowerPositionLimit[joint.idx_q]
            hi = model.upperPositionLimit[joint.idx_q]
            radius += float(max(abs(lo), abs(hi)))
    return centre, radius


def reachable_points(
    robot: Robot,
    n_samples: int,
    frame: str | None = None,
    *,
    seed: int = 0,
    respect_limits: bool = True,
    chunk_size: int = DEFAULT_CHUNK,
    workers: int | None = None,
    scheduler: Any = None,
) -> np.ndarray:
    """World positions (n_samples, 3) [m] of ``frame`` at uniformly sampled configurations.

    Planar robots use the closed form of :func:`planar_kinematics`; others Pinocchio, over
    ``workers`` processes or a Dask ``scheduler`` (see :func:`map_chunks`). The result does not
    depend on the execution mode.
    """
    jobs = chunk_sizes(n_samples, chunk_size)
    out = np.empty((int(n_samples), 3))
    kin = _try_planar(robot, frame)
    sampler, function = _chunk_sampler(robot, kin, frame, seed, respect_limits)
    starts = np.cumsum([0] + [n for _, n in jobs])
    for i, (p, _) in map_chunks(function, sampler, jobs, workers=workers, scheduler=scheduler):
        out[starts[i] : starts[i + 1]] = _world_positions(p, kin)
    return out


# -- planar boundary --------------------------------------------------------------------------
@dataclass(frozen=True)
class PlanarWorkspace:
    """Reachable workspace of a planar frame, summarised around the first joint.

    Attributes:
        centre: world x–y of the first joint [m] (the polar origin).
        angles: polar angle of each bin centre [rad], shape (bins,), in [−π, π).
        outer: largest sampled distance from ``centre`` per bin [m] (NaN for an empty bin).
        inner: smallest sampled distance per bin [m] (NaN for an empty bin).
        points: a uniform sub-sample of the sampled positions (M, 2) [m], for plots.
        n_samples: how many configurations were sampled.
    """

    centre: np.ndarray
    angles: np.ndarray
    outer: np.ndarray
    inner: np.ndarray
    points: np.ndarray
    n_samples: int

    @property
    def outer_radius(self) -> float:
        """Largest sampled radius [m] over all bins."""
        return float(np.nanmax(self.outer))

    @property
    def inner_radius(self) -> float:
        """Smallest sampled radius [m] over all bins."""
        return float(np.nanmin(self.inner))

    def boundary(self, which: str = "outer") -> np.ndarray:
        """The ``"outer"`` or ``"inner"`` boundary curve as world x–y points (bins, 2) [m]."""
        if which not in ("outer", "inner"):
            raise WorkspaceError(f"boundary is 'outer' or 'inner', got {which!r}")
        r = self.outer if which == "outer" else self.inner
        return self.centre + r[:, None] * np.stack([np.cos(self.angles), np.sin(self.angles)], 1)


def planar_workspace(
    robot: Robot,
    frame: str | None = None,
    *,
    n_samples: int = 1_000_000,
    bins: int = 360,
    seed: int = 0,
    respect_limits: bool = True,
    chunk_size: int = DEFAULT_CHUNK,
    max_points: int = 50_000,
) -> PlanarWorkspace:
    """Sample the reachable workspace of a planar robot and extract its boundary radii.

    Args:
        robot: a planar robot (see :func:`planar_kinematics`).
        frame: the frame (the robot's default if ``None``).
        n_samples: configurations sampled uniformly within the joint ranges.
        bins: polar-angle bins of the boundary curves.
        seed: random seed.
        respect_limits: sample within the joint limits (False: revolute joints over [−π, π)).
        chunk_size: samples per vectorised chunk (bounds the memory).
        max_points: size of the kept point cloud.

    For the 2R arm the outer radius tends to l1 + l2 (θ2 = 0) and the inner to |l1 − l2|
    (θ2 = π), Figure 3.7.
    """
    if not (isinstance(bins, int) and bins >= 4):
        raise WorkspaceError(f"bins must be an integer ≥ 4, got {bins!r}")
    kin = planar_kinematics(robot, frame)
    sampler = _planar_sampler(kin, seed, respect_limits)
    jobs = chunk_sizes(n_samples, chunk_size)
    outer = np.full(bins, -np.inf)
    inner = np.full(bins, np.inf)
    keep = min(int(max_points), int(n_samples))
    stride = max(1, int(n_samples) // max(keep, 1))
    kept: dict[int, np.ndarray] = {}
    centre = kin.base
    for i, (p, _) in map_chunks(_planar_chunk, sampler, jobs):
        d = p - centre
        r = np.hypot(d[:, 0], d[:, 1])
        b = _angle_bins(np.arctan2(d[:, 1], d[:, 0]), bins)
        np.maximum.at(outer, b, r)
        np.minimum.at(inner, b, r)
        kept[i] = p[::stride]
    points = np.concatenate([kept[i] for i in sorted(kept)])[:keep]
    outer[~np.isfinite(outer)] = np.nan
    inner[~np.isfinite(inner)] = np.nan
    angles = -math.pi + (np.arange(bins) + 0.5) * (_TWO_PI / bins)
    return PlanarWorkspace(centre, angles, outer, inner, points, int(n_samples))


def _angle_bins(angle: np.ndarray, bins: int) -> np.ndarray:
    b = np.floor((angle + math.pi) * (bins / _TWO_PI)).astype(np.int64)
    return np.clip(b, 0, bins - 1)


# -- voxel grids ------------------------------------------------------------------------------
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


def centred_grid(centre: np.ndarray, radius: float, size: float) -> tuple[np.ndarray, tuple]:
    """``(origin, shape)`` of a grid of cells of edge ``size`` [m] covering the ball
    (``centre``, ``radius``), with ``centre`` at the centre of its middle cell."""
    if not (size > 0 and math.isfinite(size)):
        raise WorkspaceError(f"cell size must be a positive length [m], got {size!r}")
    n = math.ceil(radius / size + 0.5)
    origin = np.asarray(centre, dtype=float) - (n + 0.5) * size
    return origin, (2 * n + 1,) * len(origin)


def _flat(idx: np.ndarray, shape: tuple) -> tuple[np.ndarray, np.ndarray]:
    inside = np.all((idx >= 0) & (idx < np.array(shape)), axis=1)
    return np.ravel_multi_index(tuple(idx[inside].T), shape), inside


def voxel_workspace(
    robot: Robot,
    voxel_size: float,
    frame: str | None = None,
    *,
    n_samples: int = 200_000,
    seed: int = 0,
    respect_limits: bool = True,
    chunk_size: int = DEFAULT_CHUNK,
    workers: int | None = None,
    scheduler: Any = None,
    progress: bool = False,
) -> VoxelGrid:
    """Voxel occupancy of the reachable workspace (3-D), streamed chunk by chunk.

    The grid is centred on the first joint and spans :func:`reach_bound`; only per-voxel
    counts are kept, never the samples. Planar robots are sampled with the closed form.

    Args:
        robot: any robot with plain revolute/prismatic joints.
        voxel_size: voxel edge [m].
        frame: the frame (the robot's default if ``None``).
        n_samples, seed, respect_limits, chunk_size: as in :func:`planar_workspace`.
        workers, scheduler, progress: execution (see :func:`map_chunks`).
    """
    centre, radius = reach_bound(robot, frame)
    origin, shape = centred_grid(centre, radius, voxel_size)
    counts = np.zeros(int(np.prod(shape)), dtype=np.int64)
    kin = _try_planar(robot, frame)
    jobs = chunk_sizes(n_samples, chunk_size)
    sampler, function = _chunk_sampler(robot, kin, frame, seed, respect_limits)
    for _, (p, _) in map_chunks(
        function,
        sampler,
        jobs,
        workers=workers,
        scheduler=scheduler,
        progress=progress,
        description="voxels",
    ):
        p = _world_positions(p, kin)
        flat, _ = _flat(np.floor((p - origin) / voxel_size).astype(np.int64), shape)
        counts += np.bincount(flat, minlength=counts.size)
    return VoxelGrid(origin, float(voxel_size), counts.reshape(shape))


# -- dextrous workspace -----------------------------------------------------------------------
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
    n_samples: int = 400_000,
    seed: int = 0,
    respect_limits: bool = True,
    chunk_size: int = DEFAULT_CHUNK,
    workers: int | None = None,
    scheduler: Any = None,
) -> DextrousMap:
    """Estimate the dextrous workspace: where the frame reaches every orientation.

    Planar robots: each sample's end orientation φ falls in one of ``n_orientations`` equal
    bins of [−π, π), and a cell's fraction is the share of bins reached there. 3-D robots: each
    sample's rotation is assigned to the nearest of ``orientations`` (default
    :func:`cube_rotations`), by the angle of R_refᵀ R.

    A cell is reached by positions spread over its width, so a finite cell near a point of
    dextrous workspace reaches more orientations than the point itself: for the 2R arm with
    l1 = l2 only the cell holding the base reaches them all (Figure 3.7).

    Args:
        robot: the robot.
        cell_size: cell edge [m].
        frame: the frame (the robot's default if ``None``).
        n_orientations: φ bins for planar robots.
        orientations: reference rotations (K, 3, 3) for 3-D robots.
        n_samples, seed, respect_limits, chunk_size, workers, scheduler: as in
            :func:`voxel_workspace`.
    """
    kin = _try_planar(robot, frame)
    jobs = chunk_sizes(n_samples, chunk_size)
    centre, radius = reach_bound(robot, frame)
    if kin is not None:
        if not (isinstance(n_orientations, int) and n_orientations >= 2):
            raise WorkspaceError(f"n_orientations must be an integer ≥ 2, got {n_orientations!r}")
        origin, shape = centred_grid(centre[:2], radius, cell_size)
        k = n_orientations
    else:
        refs = cube_rotations() if orientations is None else np.asarray(orientations, float)
        if refs.ndim != 3 or refs.shape[1:] != (3, 3):
            raise WorkspaceError(f"orientations must have shape (K, 3, 3), got {refs.shape}")
        origin, shape = centred_grid(centre, radius, cell_size)
        k = refs.shape[0]
    sampler, function = _chunk_sampler(robot, kin, frame, seed, respect_limits, rotations=True)
    n_cells = int(np.prod(shape))
    counts = np.zeros(n_cells, dtype=np.int64)
    hit = np.zeros(n_cells * k, dtype=bool)
    for _, (p, orientation) in map_chunks(
        function, sampler, jobs, workers=workers, scheduler=scheduler
    ):
        if kin is not None:  # orientation: the angles φ (N,)
            which = _angle_bins(np.mod(orientation + math.pi, _TWO_PI) - math.pi, k)
        else:  # orientation: rotation matrices (N, 3, 3)
            # trace(R_refᵀ R) = 1 + 2 cos(angle) is largest for the nearest reference rotation.
            which = np.argmax(np.einsum("kij,nij->nk", refs, orientation), axis=1)
        flat, inside = _flat(np.floor((p - origin) / cell_size).astype(np.int64), shape)
        counts += np.bincount(flat, minlength=n_cells)
        hit[flat * k + which[inside]] = True
    reached = hit.reshape(n_cells, k).sum(axis=1)
    fraction = np.where(counts > 0, reached / k, np.nan).reshape(shape)
    return DextrousMap(VoxelGrid(origin, float(cell_size), counts.reshape(shape)), fraction, k)


# -- number of IK solutions (2R) --------------------------------------------------------------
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
    from kinframe.ik.analytic.planar import planar_2r_ik_batch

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
        for shift in (-_TWO_PI, 0.0, _TWO_PI):
            within |= (a + shift >= lo[j] - 1e-9) & (a + shift <= hi[j] + 1e-9)
        ok &= within
    # On a boundary the two branches are one configuration (θ2 = π and −π are the same angle).
    diff = np.abs((angles[:, 0] - angles[:, 1] + math.pi) % _TWO_PI - math.pi)
    same = np.all(diff <= 1e-9, axis=1)
    counts = ok.sum(axis=1) - (ok[:, 0] & ok[:, 1] & same)
    r = np.hypot(xy[:, 0], xy[:, 1])
    # Within tol of a boundary circle the two branches are (nearly) one: θ2 = 0 or π.
    boundary = (np.abs(r - (l1 + l2)) <= tol) | (np.abs(r - abs(l1 - l2)) <= tol)
    counts[boundary] = np.minimum(counts[boundary], 1)
    counts[(r <= tol) & (abs(l1 - l2) <= tol)] = INFINITE_SOLUTIONS
    return SolutionCountMap(x, y, counts.reshape(X.shape).astype(int), (l1, l2), float(tol))


# -- model edits for workspace studies --------------------------------------------------------
def with_link_lengths(robot: Robot, lengths: Sequence[float], frame: str | None = None) -> Robot:
    """A copy of a planar chain with new link lengths (each link keeps its direction).

    The links are the translations between consecutive joints and from the last joint to
    ``frame``: for ``planar_2r``, ``lengths = (l1, l2)`` (Figure 3.7 varies l2 / l1). Other
    frames attached to the links keep their placement. The copy has no visual geometry.
    """
    frame = robot.default_frame if frame is None else frame
    kin = planar_kinematics(robot, frame)
    lengths = np.asarray(lengths, dtype=float).reshape(-1)
    if lengths.shape != (kin.n_joints,) or not np.all(lengths > 0):
        raise WorkspaceError(
            f"{robot.name}: give {kin.n_joints} positive link lengths [m] for frame {frame!r}, "
            f"got {lengths.tolist()}"
        )
    model = pin.Model(robot.model)
    chain = _chain_joint_ids(model, robot.frame_id(frame))
    targets = [*[("joint", j) for j in chain[1:]], ("frame", robot.frame_id(frame))]
    for (kind, ident), length in zip(targets, lengths, strict=True):
        M = model.jointPlacements[ident] if kind == "joint" else model.frames[ident].placement
        t = M.translation
        norm = float(np.linalg.norm(t))
        if norm == 0.0:
            raise WorkspaceError(f"{robot.name}: link {kind} {ident} has zero length; cannot scale")
        M = pin.SE3(M.rotation, t * (length / norm))
        if kind == "joint":
            model.jointPlacements[ident] = M
        else:
            f = model.frames[ident]
            f.placement = M
            model.frames[ident] = f
    name = f"{robot.name}[{', '.join(f'{v:g}' for v in lengths)}]"
    return Robot(model, spec=RobotSpec(name, frame, robot.planar))


def with_planar_wrist(
    robot: Robot,
    frame: str | None = None,
    *,
    offset: float = 0.0,
    name: str = "wrist",
    limits: tuple[float, float] = (-math.pi, math.pi),
) -> Robot:
    """A copy of a planar robot with a revolute wrist (axis z) at ``frame``'s origin.

    The planar counterpart of a spherical wrist (section 3.4): a joint ``name`` whose axis passes
    through the old endpoint, and a new default frame ``{name}_tool`` at ``offset`` [m] along the
    wrist link. With ``offset = 0`` the endpoint is the wrist centre and every reachable point
    reaches every orientation; an offset shrinks the dextrous workspace by the offset.
    """
    frame = robot.default_frame if frame is None else frame
    fid = robot.frame_id(frame)
    if not math.isfinite(offset):
        raise WorkspaceError(f"the wrist offset must be a finite length [m], got {offset!r}")
    model = pin.Model(robot.model)
    parent = model.frames[fid]
    jid = model.addJoint(
        parent.parentJoint,
        pin.JointModelRZ(),
        parent.placement,
        name,
        np.array([1.0]),
        np.array([2.0]),
        np.array([float(limits[0])]),
        np.array([float(limits[1])]),
    )
    joint_frame = model.addJointFrame(jid, fid)
    model.appendBodyToJoint(jid, pin.Inertia.Zero(), pin.SE3.Identity())
    body = model.addBodyFrame(f"{name}_link", jid, pin.SE3.Identity(), joint_frame)
    tool = f"{name}_tool"
    placement = pin.SE3(np.eye(3), np.array([float(offset), 0.0, 0.0]))
    model.addFrame(pin.Frame(tool, jid, body, placement, pin.FrameType.OP_FRAME))
    spec = RobotSpec(f"{robot.name}+{name}", tool, robot.planar)
    return Robot(model, spec=spec)
