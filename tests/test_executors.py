"""Executors (kinframe.executors): chunking and seeding, the same results in this process, on a
process pool and on a Dask cluster, the command line's options, and argument errors."""

from __future__ import annotations

import builtins

import numpy as np
import pytest

from kinframe.exceptions import MissingExtraError
from kinframe.executors import (
    DaskCluster,
    ExecutorError,
    InProcess,
    ProcessPool,
    chunk_rng,
    chunk_sizes,
    executor_for,
    map_chunks,
)

N_SAMPLES, CHUNK, SEED = 10_000, 1_500, 17


def chunk_sums(seed: int, index: int, n: int) -> tuple[int, float]:
    """A seeded chunk: (its size, the sum of its uniform draws); module-level, so picklable."""
    return n, float(chunk_rng(seed, index).uniform(size=n).sum())


def run(executor=None) -> list[tuple[int, float]]:
    results = dict(map_chunks(chunk_sums, SEED, chunk_sizes(N_SAMPLES, CHUNK), executor))
    return [results[i] for i in sorted(results)]


def test_chunks_cover_the_samples_and_each_has_its_own_stream():
    assert chunk_sizes(10, 4) == [(0, 4), (1, 4), (2, 2)]
    assert sum(n for _, n in chunk_sizes(N_SAMPLES, CHUNK)) == N_SAMPLES
    a, b = chunk_rng(SEED, 0).uniform(size=5), chunk_rng(SEED, 1).uniform(size=5)
    assert not np.array_equal(a, b)
    np.testing.assert_array_equal(a, chunk_rng(SEED, 0).uniform(size=5))


def test_one_and_two_processes_give_the_same_seeded_result():
    here = run()
    assert [n for n, _ in here] == [n for _, n in chunk_sizes(N_SAMPLES, CHUNK)]
    assert run(InProcess()) == here
    assert run(ProcessPool(1)) == here
    assert run(ProcessPool(2)) == here


def test_a_dask_cluster_gives_the_same_seeded_result():
    distributed = pytest.importorskip("distributed")
    here = run()
    with (
        distributed.LocalCluster(
            n_workers=2, processes=True, threads_per_worker=1, dashboard_address=None
        ) as cluster,
        distributed.Client(cluster) as client,
    ):
        assert run(DaskCluster(client)) == here
        assert run(DaskCluster(cluster.scheduler_address)) == here


def test_the_command_line_options_name_an_executor():
    assert executor_for() == InProcess()
    assert executor_for(1, progress=True) == InProcess(progress=True)
    assert executor_for(0) == ProcessPool(0)
    assert executor_for(3).n_workers == 3
    assert ProcessPool(-1).n_workers == ProcessPool(0).n_workers >= 1
    pytest.importorskip("distributed")
    # A scheduler overrides workers; nothing connects before a computation runs.
    assert executor_for(4, "tcp://127.0.0.1:1") == DaskCluster("tcp://127.0.0.1:1")


def test_argument_errors():
    with pytest.raises(ExecutorError, match="n_samples"):
        chunk_sizes(0, 4)
    with pytest.raises(ExecutorError, match="chunk_size"):
        chunk_sizes(4, 2.5)
    with pytest.raises(ExecutorError, match="workers"):
        ProcessPool(-5)
    with pytest.raises(ExecutorError, match="workers"):
        executor_for(-5)
    pytest.importorskip("distributed")
    with pytest.raises(ExecutorError, match="scheduler"):
        DaskCluster(42)


def test_missing_dask_names_the_extra(monkeypatch):
    real_import = builtins.__import__

    def fake_import(name, *args, **kwargs):
        if name == "distributed":
            raise ImportError("no distributed")
        return real_import(name, *args, **kwargs)

    monkeypatch.setattr(builtins, "__import__", fake_import)
    with pytest.raises(MissingExtraError, match=r"kinframe\[distributed\]"):
        DaskCluster("tcp://127.0.0.1:1")
