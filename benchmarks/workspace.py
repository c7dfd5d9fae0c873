"""Workspace sampling throughput: closed form vs Pinocchio, one process vs all cores vs Dask.

Run by hand:  python benchmarks/workspace.py [--planar 1000000] [--urdf 400000] [--repeat 3]

Rows (samples per second, best of ``--repeat`` runs; each includes its start-up cost):

* planar 2R, closed-form NumPy FK (:func:`kinframe.workspace.reachable_points`);
* planar 2R, boundary extraction (:func:`~kinframe.workspace.planar_workspace`);
* Utah/MIT finger, FK + Jacobian + manipulability + per-cell best (the off-line model build);
* UR5 through Pinocchio: one process; a process pool over every core (spawned per run, so the
  pool start-up is included); a Dask ``LocalCluster`` with one single-threaded worker process per
  core (started once, outside the timing, as a real cluster would be);
* the off-line model's run-time query, in µs.
"""

from __future__ import annotations

import argparse
import os
import platform
import timeit

import numpy as np
from _timing import best_seconds

import kinframe
from kinframe.offline import build_manipulability_model
from kinframe.workspace import planar_workspace, reachable_points


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--planar", type=int, default=1_000_000, help="planar samples")
    parser.add_argument("--urdf", type=int, default=400_000, help="UR5 samples")
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--no-dask", action="store_true", help="skip the Dask row")
    args = parser.parse_args()
    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
    two_r = kinframe.load_robot("planar_2r")
    finger = kinframe.load_robot("utah_mit_finger")
    ur5 = kinframe.load_robot("ur5")
    rows: list[tuple[str, int, float]] = []

    def add(label, n, fn):
        seconds = best_seconds(fn, args.repeat)
        rows.append((label, n, seconds))
        print(f"  {label}: {n / seconds:,.0f} samples/s", flush=True)

    print(f"kinframe {kinframe.__version__}, Python {platform.python_version()}, {cores} cores")
    n = args.planar
    add("planar_2r reachable_points (closed form)", n, lambda: reachable_points(two_r, n))
    add("planar_2r planar_workspace (radii)", n, lambda: planar_workspace(two_r, n_samples=n))
    add(
        "utah_mit_finger manipulability model",
        n,
        lambda: build_manipulability_model(finger, cell_size=0.001, n_samples=n),
    )
    m = args.urdf
    add("ur5 Pinocchio, 1 process", m, lambda: reachable_points(ur5, m))
    add(f"ur5 Pinocchio, process pool ×{cores}", m, lambda: reachable_points(ur5, m, workers=0))
    if not args.no_dask:
        from distributed import Client, LocalCluster

        with (
            LocalCluster(
                n_workers=cores, threads_per_worker=1, processes=True, dashboard_address=None
            ) as cluster,
            Client(cluster) as client,
        ):
            reachable_points(ur5, 1000, chunk_size=500, scheduler=client)  # warm the workers
            add(
                f"ur5 Pinocchio, Dask LocalCluster ×{cores}",
                m,
                lambda: reachable_points(ur5, m, scheduler=client),
            )
    model = build_manipulability_model(finger, cell_size=0.001, n_samples=200_000)
    query_us = min(timeit.repeat(lambda: model.query(0.05, 0.04), number=20_000, repeat=5))
    query_us *= 1e6 / 20_000
    xy = np.random.default_rng(0).uniform(-0.1, 0.1, size=(100_000, 2))
    many_us = best_seconds(lambda: model.query_many(xy), args.repeat) / xy.shape[0] * 1e6

    print()
    print(f"| {'workload':<46} | {'samples':>9} | {'time [s]':>8} | {'samples/s':>12} |")
    print(f"|{'-' * 48}|{'-' * 11}|{'-' * 10}|{'-' * 14}|")
    for label, count, seconds in rows:
        print(f"| {label:<46} | {count:>9,} | {seconds:>8.3f} | {count / seconds:>12,.0f} |")
    print()
    print(f"off-line model query: {query_us:.2f} µs per call; query_many: {many_us:.3f} µs/point")


if __name__ == "__main__":
    main()
