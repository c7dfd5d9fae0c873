"""Collision checks of kinframe against bare Pinocchio, and what a scene costs closed-form IK.

Run by hand:  python benchmarks/collisions.py [--repeat 5] [--number 2000] [--targets 500]

Protocol:
    * robots: the Panda of example-robot-data with its own collision meshes and SRDF (fingers
      locked) on a table half-space with a box beside it, and the bundled Rhino XR with its
      primitives in its default workcell (urdf/rhino_xr_workcell.toml);
    * configurations: a pool of random ones within the joint limits, one per call, so nothing
      is cached; the same pool for every contender;
    * "bare Pinocchio" is ``pin.computeCollisions(model, data, geometry_model, geometry_data,
      q, stop_at_first)`` on the very geometry model and data the checker built (so the pairs
      and the padding are the same); kinframe adds validation of q and, for ``collisions``,
      the names of the colliding pairs;
    * first collision (``in_collision``, stop at the first) and all pairs (``collisions`` with
      names against ``computeCollisions(..., False)``); best of ``--repeat`` runs of
      ``--number`` calls;
    * IK: the UR5's closed form (eaik) on ``--targets`` poses reachable in the workcell (FK of
      random configurations free in it: a table half-space 5 mm below the base and a box), all
      branches, with and without the scene, median per call; the floor is the plain solve
      plus one bare ``computeCollisions`` per branch.
"""

from __future__ import annotations

import argparse
import platform
import statistics
import time
import timeit

import numpy as np
import pinocchio as pin

import kinframe
from kinframe.collision import CollisionChecker, Scene, default_scene
from kinframe.collision.scene import Obstacle

PANDA_FINGERS = ("panda_finger_joint1", "panda_finger_joint2")


def box(name: str, size, xyz) -> Obstacle:
    placement = np.eye(4)
    placement[:3, 3] = xyz
    return Obstacle(name, "box", {"size": np.asarray(size, dtype=float)}, placement)


def table(z: float, ignore=()) -> Obstacle:
    return Obstacle("table", "halfspace", {"normal": (0.0, 0.0, 1.0), "offset": z}, ignore=ignore)


def per_call_us(fn, pool, number: int, repeat: int) -> float:
    it = iter(range(10**12))
    n = len(pool)
    return (
        min(timeit.repeat(lambda: fn(pool[next(it) % n]), number=number, repeat=repeat))
        / number
        * 1e6
    )


def bench_checks(label: str, robot, scene: Scene, number: int, repeat: int) -> None:
    checker = CollisionChecker(robot, scene)
    rng = np.random.default_rng(7)
    pool = [robot.random_configuration(rng) for _ in range(1000)]
    model, data = checker.model, checker.data
    geom, gdata = checker.geometry, checker.geometry_data
    share = np.mean([checker.in_collision(q) for q in pool])
    rows = [
        (
            "first collision",
            lambda q: checker.in_collision(q),
            lambda q: pin.computeCollisions(model, data, geom, gdata, q, True),
        ),
        (
            "all pairs, named",
            lambda q: checker.collisions(q),
            lambda q: pin.computeCollisions(model, data, geom, gdata, q, False),
        ),
    ]
    print(f"\n{label}: {checker.n_pairs} pairs, {100 * share:.0f} % of the pool collides")
    print(f"  {'query':18s} {'kinframe µs':>12s} {'bare pin µs':>12s} {'ratio':>6s}")
    for name, ours, bare in rows:
        a = per_call_us(ours, pool, number, repeat)
        b = per_call_us(bare, pool, number, repeat)
        print(f"  {name:18s} {a:12.2f} {b:12.2f} {a / b:6.2f}")


def bench_ik(targets: int) -> None:
    robot = kinframe.load_robot("ur5")
    scene = Scene((table(-0.005), box("crate", (0.3, 0.3, 0.3), (0.45, 0.3, 0.15))))
    try:
        kinframe.solve_ik(robot, np.eye(4), "tool0", scene=scene)
    except TypeError:
        print("\nUR5 IK with a scene: solve_ik takes no scene here; skipped")
        return
    rng = np.random.default_rng(3)
    checker = CollisionChecker(robot, scene)
    # Targets reachable in the workcell: FK of configurations that are free in it.
    free = []
    while len(free) < targets:
        q = robot.random_configuration(rng)
        if not checker.in_collision(q):
            free.append(q)
    poses = [robot.fk(q, "tool0").copy() for q in free]

    def median_us(call) -> float:
        for T in poses[:10]:
            call(T)
        times = []
        for T in poses:
            start = time.perf_counter()
            call(T)
            times.append(time.perf_counter() - start)
        return statistics.median(times) * 1e6

    plain = median_us(lambda T: kinframe.solve_ik(robot, T, "tool0"))
    aware = median_us(lambda T: kinframe.solve_ik(robot, T, "tool0", scene=checker))
    kept = [kinframe.solve_ik(robot, T, "tool0", scene=checker) for T in poses]
    every = [kinframe.solve_ik(robot, T, "tool0") for T in poses]
    dropped = sum(len(a.solutions) - len(b.solutions) for a, b in zip(every, kept, strict=True))
    branches = sum(len(a.solutions) for a in every)
    print(f"\nUR5 closed-form IK, {targets} targets, {checker.n_pairs} pairs checked per branch")
    print(f"  plain {plain:.1f} µs, with the scene {aware:.1f} µs: {aware / plain:.2f}×")
    print(f"  {dropped} of {branches} branches dropped as colliding")
    model, data = checker.model, checker.data
    geom, gdata = checker.geometry, checker.geometry_data
    per_check = per_call_us(
        lambda q: pin.computeCollisions(model, data, geom, gdata, q, True), free, 1000, 3
    )
    floor = plain + branches / len(poses) * per_check
    print(
        f"  floor: the plain solve + {branches / len(poses):.1f} bare computeCollisions "
        f"({per_check:.1f} µs each) = {floor:.1f} µs ({floor / plain:.1f}×)"
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--number", type=int, default=2000)
    parser.add_argument("--targets", type=int, default=500)
    args = parser.parse_args()
    print(f"kinframe {kinframe.__version__}, pinocchio {pin.__version__}, {platform.processor()}")
    panda = kinframe.load_robot("panda", locked_joints=PANDA_FINGERS)
    panda_scene = Scene((table(0.0), box("crate", (0.3, 0.3, 0.3), (0.5, 0.3, 0.15))))
    bench_checks("Panda (meshes)", panda, panda_scene, args.number, args.repeat)
    rhino = kinframe.load_robot("rhino_xr")
    bench_checks("Rhino XR (primitives)", rhino, default_scene(rhino), args.number, args.repeat)
    bench_ik(args.targets)


if __name__ == "__main__":
    main()
