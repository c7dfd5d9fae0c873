"""Loading cost: an example-robot-data robot by name against the same URDF by path, and the CLI's
cold start.

    python benchmarks/loading.py [--repeats 7] [--robots ur5,panda,talos,solo12]

For each robot: the median wall time of ``load_robot(name)`` against ``load_robot(path)`` on the
same URDF (each in a fresh ``Robot``; Python's import caches warm), bare Pinocchio's
``buildModelFromUrdf`` on that file, and example-robot-data's own loader (which builds visual and
collision geometry eagerly). Then the cold start of ``kinframe fk planar_2r`` in a new process
(interpreter start, imports and the answer), the median of ``--repeats`` runs.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import warnings
from pathlib import Path

import pinocchio as pin
from _timing import median_seconds

from kinframe import load_robot
from kinframe.registry import example_robot_data_urdf


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=7)
    parser.add_argument("--robots", default="ur5,panda,talos,solo12")
    args = parser.parse_args()

    import example_robot_data

    print(
        "| robot | by name [ms] | by path [ms] | name / path | bare Pinocchio [ms] | "
        "example-robot-data loader [ms] |"
    )
    print("|---|---|---|---|---|---|")
    for name in args.robots.split(","):
        path = str(example_robot_data_urdf(name))
        by_name = median_seconds(lambda n=name: load_robot(n), args.repeats)
        by_path = median_seconds(lambda p=path: load_robot(p), args.repeats)
        bare = median_seconds(lambda p=path: pin.buildModelFromUrdf(p, mimic=True), args.repeats)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            erd = median_seconds(
                lambda n=name: example_robot_data.load(n), max(1, args.repeats // 3)
            )
        print(
            f"| {name} | {by_name * 1e3:.1f} | {by_path * 1e3:.1f} | {by_name / by_path:.2f}× | "
            f"{bare * 1e3:.1f} | {erd * 1e3:.0f} |"
        )

    script = Path(sys.executable).with_name("kinframe")  # the console script a user runs
    command = (
        [str(script), "fk", "planar_2r"]
        if script.exists()
        else [sys.executable, "-m", "kinframe", "fk", "planar_2r"]
    )
    subprocess.run(command, check=True, capture_output=True)  # warm the OS file cache
    cold = median_seconds(
        lambda: subprocess.run(command, check=True, capture_output=True), args.repeats
    )
    bare_python = median_seconds(
        lambda: subprocess.run([sys.executable, "-c", "pass"], check=True), args.repeats
    )
    print(
        f"\nCLI cold start `kinframe fk planar_2r`: {cold * 1e3:.0f} ms "
        f"(of which the bare interpreter start: {bare_python * 1e3:.0f} ms)"
    )


if __name__ == "__main__":
    main()
