"""Where the chunks of a sampling computation run: this process, a process pool, a Dask cluster.

A computation is a list of jobs (argument tuples, one per chunk) and a function applied as
``function(context, *job)``, the context being what every chunk shares (a model, a sampler).
:func:`map_chunks` runs it on an :class:`Executor`:

* :class:`InProcess`: one chunk after the other, here;
* :class:`ProcessPool`: a pool of processes whose workers receive the context once;
* :class:`DaskCluster`: the workers of a Dask cluster (the ``distributed`` extra), the context
  scattered to them once.

Each can show a progress bar (``progress=True``, the ``plot`` extra). :func:`executor_for` turns
the command line's ``--workers`` / ``--scheduler`` options into an executor.

Determinism. Chunk ``i`` of a computation seeded with ``seed`` draws from
``SeedSequence(seed, spawn_key=(i,))`` (:func:`chunk_rng`), so a result depends only on the
seed, the sample count and the chunk size (:func:`chunk_sizes`), never on the executor.
"""

from __future__ import annotations

import asyncio
import concurrent.futures
import multiprocessing
import os
import socket
from abc import ABC, abstractmethod
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import (
    FIRST_COMPLETED,
    Future,
    ProcessPoolExecutor,
    ThreadPoolExecutor,
    wait,
)
from contextlib import contextmanager
from dataclasses import dataclass, field
from functools import partial
from typing import Any

import numpy as np

from kinframe.exceptions import KinframeError, MissingExtraError

__all__ = [
    "DEFAULT_CHUNK",
    "SCHEDULER_CONNECT_TIMEOUT",
    "DaskCluster",
    "Executor",
    "ExecutorError",
    "InProcess",
    "ProcessPool",
    "SchedulerConnectionError",
    "chunk_rng",
    "chunk_sizes",
    "executor_for",
    "map_chunks",
]

#: Samples per chunk: large enough to amortise NumPy calls, small enough for a few MB per chunk.
DEFAULT_CHUNK = 1 << 16

#: Seconds to wait for a Dask scheduler to answer before giving up.
SCHEDULER_CONNECT_TIMEOUT = 5.0

#: ``(job index, result)`` pairs, in completion order.
Results = Iterator[tuple[int, Any]]
#: Runs ``function(context, *job)`` for every job of a list.
Runner = Callable[[Callable[..., Any], Any, list[tuple]], Results]


class ExecutorError(KinframeError):
    """Invalid execution request (chunk counts, workers, scheduler)."""


class SchedulerConnectionError(ExecutorError):
    """No Dask scheduler answers at the given address.

    Attributes:
        address: the scheduler address, as given.
    """

    def __init__(self, address: str, problem: str):
        self.address = address
        super().__init__(f"cannot connect to the Dask scheduler at {address}: {problem}")


# -- chunks ---------------------------------------------------------------------------------------
def chunk_rng(seed: int, index: int) -> np.random.Generator:
    """The generator of chunk ``index`` of a computation seeded with ``seed``."""
    return np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(index,)))


def chunk_sizes(n_samples: int, chunk_size: int) -> list[tuple[int, int]]:
    """``(chunk index, size)`` of the chunks of ``n_samples`` samples (the last may be short)."""
    if not (isinstance(n_samples, (int, np.integer)) and n_samples > 0):
        raise ExecutorError(f"n_samples must be a positive integer, got {n_samples!r}")
    if not (isinstance(chunk_size, (int, np.integer)) and chunk_size > 0):
        raise ExecutorError(f"chunk_size must be a positive integer, got {chunk_size!r}")
    full, rest = divmod(int(n_samples), int(chunk_size))
    sizes = [int(chunk_size)] * full + ([rest] if rest else [])
    return list(enumerate(sizes))


# -- executors ------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Executor(ABC):
    """Where the chunks run.

    Attributes:
        progress: show a tqdm progress bar (the ``plot`` extra) while the chunks run.
    """

    progress: bool = field(default=False, kw_only=True)

    @abstractmethod
    @contextmanager
    def session(self) -> Iterator[Runner]:
        """Hold what one computation needs (a pool, a Dask client) and yield its runner."""


@dataclass(frozen=True)
class InProcess(Executor):
    """Run the chunks one after the other in this process."""

    @contextmanager
    def session(self) -> Iterator[Runner]:
        yield _run_here


@dataclass(frozen=True)
class ProcessPool(Executor):
    """Run the chunks on a pool of local processes, started for each computation.

    Pool workers are started with "spawn": as in any multiprocessing program, a script that
    uses a pool must guard its entry point with ``if __name__ == "__main__":``.

    Attributes:
        workers: the number of processes; 0 or −1: one per available core.
    """

    workers: int = 0

    def __post_init__(self) -> None:
        w = self.workers
        if not (isinstance(w, (int, np.integer)) and (w >= 1 or w in (0, -1))):
            raise ExecutorError(f"workers must be ≥ 1, 0 or −1 (all cores), got {w}")

    @property
    def n_workers(self) -> int:
        """The number of processes the pool starts (at most one per chunk)."""
        return _cpu_count() if self.workers in (0, -1) else int(self.workers)

    @contextmanager
    def session(self) -> Iterator[Runner]:
        yield self._run

    def _run(self, function: Callable[..., Any], context: Any, jobs: list[tuple]) -> Results:
        n = min(self.n_workers, len(jobs))
        return (
            _run_here(function, context, jobs) if n <= 1 else _run_pool(function, context, jobs, n)
        )


@dataclass(frozen=True)
class DaskCluster(Executor):
    """Run the chunks on a Dask cluster (the ``distributed`` extra).

    The cluster's workers need kinframe installed, since they import the chunk function by name.

    Attributes:
        scheduler: a ``distributed.Client``, or a scheduler address (``"tcp://host:8786"``) for
            which each computation opens, and closes, a client of its own.
    """

    scheduler: Any

    def __post_init__(self) -> None:
        client_type = _client_type()
        if not isinstance(self.scheduler, (client_type, str)):
            raise ExecutorError(
                "scheduler must be a distributed.Client or an address such as "
                f"'tcp://host:8786', got {type(self.scheduler).__name__}"
            )

    @contextmanager
    def session(self) -> Iterator[Runner]:
        if isinstance(self.scheduler, str):
            client = _connect(self.scheduler)
            try:
                yield partial(_run_dask, client=client)
            finally:
                client.close()
        else:
            yield partial(_run_dask, client=self.scheduler)


def executor_for(
    workers: int | None = None, scheduler: Any = None, progress: bool = False
) -> Executor:
    """The executor the command line's options name.

    Args:
        workers: ``None`` or 1: this process; ``n > 1``: a pool of n processes; 0 or −1: one
            process per available core.
        scheduler: a Dask ``distributed.Client`` or scheduler address; overrides ``workers``.
        progress: show a progress bar.
    """
    if scheduler is not None:
        return DaskCluster(scheduler, progress=progress)
    if workers is None or workers == 1:
        return InProcess(progress=progress)
    return ProcessPool(workers, progress=progress)


def map_chunks(
    function: Callable[..., Any],
    context: Any,
    jobs: Sequence[tuple],
    executor: Executor | None = None,
    *,
    description: str = "chunks",
) -> Results:
    """Run ``function(context, *job)`` for every job and yield ``(job index, result)``.

    Results arrive in completion order, so a caller must reduce them order-independently (or
    sort them). At most twice as many jobs as workers are in flight, so memory stays bounded.

    Args:
        function: a module-level (picklable) function.
        context: the shared, picklable input (a model, a sampler); sent to each worker once.
        jobs: argument tuples, one per chunk.
        executor: where the chunks run (default: :class:`InProcess`).
        description: the progress bar's label.

    Raises:
        SchedulerConnectionError: no scheduler answers at a :class:`DaskCluster`'s address
            within :data:`SCHEDULER_CONNECT_TIMEOUT` (nothing listens there: at once).
    """
    jobs = list(jobs)
    executor = InProcess() if executor is None else executor
    # The session opens before the progress bar starts, so an unreachable cluster fails in one
    # line.
    with executor.session() as run:
        bar = _progress_bar(len(jobs), description) if executor.progress else None
        try:
            for item in run(function, context, jobs):
                if bar is not None:
                    bar.update(1)
                yield item
        finally:
            if bar is not None:
                bar.close()


def _progress_bar(total: int, description: str) -> Any:
    try:
        from tqdm.auto import tqdm
    except ImportError:
        raise MissingExtraError("tqdm", "plot") from None
    return tqdm(total=total, desc=description, unit="chunk")


def _run_here(function: Callable[..., Any], context: Any, jobs: list[tuple]) -> Results:
    return ((i, function(context, *job)) for i, job in enumerate(jobs))


# -- process pool ---------------------------------------------------------------------------------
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


def _call_in_worker(function: Callable[..., Any], job: tuple) -> Any:
    return function(_WORKER_CONTEXT, *job)


def _run_pool(
    function: Callable[..., Any], context: Any, jobs: list[tuple], n_workers: int
) -> Results:
    # "spawn" rather than fork: the parent may run threads (a Dask client, a progress bar)
    # that a forked child would inherit in an undefined state.
    ctx = multiprocessing.get_context("spawn")
    with ProcessPoolExecutor(
        max_workers=n_workers, mp_context=ctx, initializer=_init_worker, initargs=(context,)
    ) as pool:
        pending: dict[Future, int] = {}
        queue = iter(enumerate(jobs))
        for i, job in _take(queue, 2 * n_workers):
            pending[pool.submit(_call_in_worker, function, job)] = i
        while pending:
            done, _ = wait(pending, return_when=FIRST_COMPLETED)
            for future in done:
                index = pending.pop(future)
                yield index, future.result()
                nxt = next(queue, None)
                if nxt is not None:
                    pending[pool.submit(_call_in_worker, function, nxt[1])] = nxt[0]


def _take(iterator: Iterator, n: int) -> list:
    out = []
    for item in iterator:
        out.append(item)
        if len(out) >= n:
            break
    return out


# -- Dask -----------------------------------------------------------------------------------------
def _client_type() -> type:
    try:
        from distributed import Client
    except ImportError:
        raise MissingExtraError("dask.distributed", "distributed") from None
    return Client


def _connect(address: str) -> Any:
    """A client of the scheduler at ``address``, after :func:`_check_scheduler`."""
    _check_scheduler(address)
    try:
        return _client_type()(address, timeout=SCHEDULER_CONNECT_TIMEOUT, set_as_default=False)
    except OSError:
        raise SchedulerConnectionError(
            address,
            f"no answer within {SCHEDULER_CONNECT_TIMEOUT:g} s: check that `dask scheduler` "
            "runs there and listens on that port",
        ) from None


def _check_scheduler(address: str) -> None:
    """Fail fast, in one line, unless a Dask scheduler answers at ``address``.

    ``distributed.Client`` retries a refused connection until its timeout, and waits for ever on
    a port that accepts TCP but never speaks the Dask protocol (another service), so a bounded
    probe runs first: a TCP connection (tcp:// addresses), then the scheduler's ``identity``
    call under :data:`SCHEDULER_CONNECT_TIMEOUT`.
    """
    _check_tcp(address)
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
            if isinstance(exc, _TIMEOUTS)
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


# Before Python 3.11, asyncio's and concurrent.futures' TimeoutError are not the built-in one.
_TIMEOUTS = (TimeoutError, asyncio.TimeoutError, concurrent.futures.TimeoutError)


def _check_tcp(address: str) -> None:
    """For a tcp:// address, fail in one line unless something accepts a TCP connection."""
    from distributed.comm import parse_address, parse_host_port

    try:
        scheme, location = parse_address(address)
        if scheme != "tcp":
            return
        host, port = parse_host_port(location)
    except ValueError as exc:
        raise SchedulerConnectionError(
            address, f"not a scheduler address ({exc}); give one such as tcp://host:8786"
        ) from None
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


async def _scheduler_identity(address: str) -> Any:
    from distributed.core import rpc

    remote = rpc(address, timeout=SCHEDULER_CONNECT_TIMEOUT)
    try:
        return await asyncio.wait_for(remote.identity(), SCHEDULER_CONNECT_TIMEOUT)
    finally:
        await remote.close_rpc()


def _run_dask(
    function: Callable[..., Any], context: Any, jobs: list[tuple], client: Any
) -> Results:
    from distributed import as_completed

    shared = None
    try:
        # A unique key (hash=False): two runs with equal contexts must not share, and release,
        # one scattered object.
        shared = client.scatter(context, broadcast=True, hash=False)
        n_workers = max(1, len(client.scheduler_info().get("workers", {})))
        queue = iter(enumerate(jobs))
        index_of: dict[str, int] = {}

        def submit(i: int, job: tuple) -> Any:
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
