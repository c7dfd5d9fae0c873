"""``kinframe check``: which pairs collide at a configuration, and the closest pair.

``kinframe check ROBOT --q … [--scene FILE] [--padding M] [--json]`` answers for one
configuration, ``--q-file FILE`` for many (one per line, or the rows of a ``.npy``). The exit
status is the verdict, as ``grep``'s is: 0 when every configuration is free, 1
(:data:`EXIT_COLLIDING`) when one collides, 2 for an error (one line on stderr).

The scene options (:func:`add_scene_options`, :func:`checker_from_args`) are shared with
``kinframe ik --scene``. Without ``--scene`` only self-collisions are checked: a robot's bundled
workcell (the Rhino's table) applies when asked for by ``--scene default``, never implicitly,
so that what is checked is what the command line says.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

import numpy as np

from kinframe.cli.format import fmt_values, fmt_vector, parse_number, print_json
from kinframe.cli.robot_options import (
    add_robot_arguments,
    held_json,
    held_line,
    parse_joint_values,
    robot_from_args,
)
from kinframe.collision import CollisionChecker, Contact, Distance, Scene, default_scene
from kinframe.collision import load_scene as read_scene
from kinframe.exceptions import ConfigurationError, KinframeError
from kinframe.ik.base import IKResult
from kinframe.ik.collision_free import CollidingSolution
from kinframe.robot import Robot

__all__ = [
    "DEFAULT_SCENE",
    "EXIT_COLLIDING",
    "add_scene_options",
    "checker_from_args",
    "contact_json",
    "ik_collision_json",
    "ik_collision_lines",
    "register",
    "scene_json",
    "scene_line",
]

#: Exit status of ``kinframe check`` when a configuration collides (0: free, 2: an error).
EXIT_COLLIDING = 1
#: The ``--scene`` value that names the robot's bundled workcell.
DEFAULT_SCENE = "default"


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``check`` command."""
    p = sub.add_parser(
        "check",
        help="collisions at a configuration: colliding pairs and the minimum distance",
        description="Check a configuration (or the rows of --q-file) against the robot's own "
        "links and a scene's obstacles. Exit status 0 when free, 1 when a configuration "
        "collides, 2 on an error.",
    )
    add_robot_arguments(p, with_frame=False)
    p.add_argument(
        "--q-file",
        type=Path,
        metavar="FILE",
        help="many configurations: one per line of text (like --q: numbers or NAME=VALUE "
        "pairs; # comments), or the rows of a .npy array, in joint values",
    )
    add_scene_options(p)
    p.set_defaults(handler=cmd_check)


# -- the scene options, shared with `kinframe ik` ----------------------------------------------
def add_scene_options(p: argparse.ArgumentParser) -> None:
    """``--scene FILE`` (or ``default``) and ``--padding M``."""
    p.add_argument(
        "--scene",
        metavar="FILE",
        help="obstacles in the world frame (a TOML scene file, see kinframe/collision/scene.py), "
        f"or '{DEFAULT_SCENE}' for the robot's bundled workcell (e.g. the Rhino's table); "
        "without it only self-collisions are checked",
    )
    p.add_argument(
        "--padding",
        type=_clearance,
        metavar="M",
        help="clearance [m] every pair must keep (default: the scene's padding, else 0)",
    )


def _clearance(text: str) -> float:
    try:
        value = parse_number(text, "--padding")
    except KinframeError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None
    if value < 0.0:
        raise argparse.ArgumentTypeError(f"--padding is a clearance >= 0 [m], got {value:g}")
    return value


def scene_from_args(robot: Robot, args: argparse.Namespace) -> Scene | None:
    """The scene of ``--scene`` (``default``: the robot's bundled workcell), or ``None``.

    Raises:
        SceneError: the file is missing or malformed (the message names file and obstacle).
        ConfigurationError: ``--scene default`` for a robot without a bundled workcell.
    """
    given = getattr(args, "scene", None)
    if given is None:
        return None
    if given == DEFAULT_SCENE and not Path(given).exists():
        scene = default_scene(robot)
        if scene is None:
            raise ConfigurationError(
                f"--scene {DEFAULT_SCENE}: {robot.name} has no bundled workcell; give a scene "
                "file (TOML, see kinframe/collision/scene.py)"
            )
        return scene
    return read_scene(given)


def checker_from_args(robot: Robot, args: argparse.Namespace) -> CollisionChecker | None:
    """The checker of ``--scene`` and ``--padding``, or ``None`` when neither is given (a
    padding alone checks self-collisions at that clearance)."""
    scene = scene_from_args(robot, args)
    padding = getattr(args, "padding", None)
    if scene is None and padding is None:
        return None
    return CollisionChecker(robot, scene, padding=padding)


def scene_json(checker: CollisionChecker) -> dict[str, Any]:
    """``scene`` (its file, ``null`` for none), ``obstacles`` (names), ``padding`` [m] and
    ``pairs`` (how many pairs are checked)."""
    scene = checker.scene
    return {
        "scene": None if scene.path is None else str(scene.path),
        "obstacles": scene.names(),
        "padding": checker.padding,
        "pairs": checker.n_pairs,
    }


def scene_line(robot: Robot, checker: CollisionChecker) -> str:
    """``"scene: NAME (FILE): table, keep_out; padding 5 mm; 81 pairs checked"``."""
    scene = checker.scene
    if scene.path is None and not scene.obstacles:
        where = "none, self-collisions only"
        bundled = default_scene(robot) is not None
        hint = f"--scene {DEFAULT_SCENE}" if bundled else "--scene FILE"
        where += f" ({hint} adds obstacles)"
    else:
        names = ", ".join(scene.names()) or "no obstacles"
        where = f"{scene.name} ({scene.path}): {names}" if scene.path else f"{scene.name}: {names}"
    return f"scene: {where}; padding {checker.padding * 1000:g} mm; {checker.n_pairs} pairs checked"


def contact_json(contact: Contact) -> dict[str, Any]:
    """A colliding pair: ``a``, ``b`` (link or obstacle), ``kind``, ``distance`` [m]."""
    return {"a": contact.a, "b": contact.b, "kind": contact.kind, "distance": contact.distance}


def ik_collision_json(
    robot: Robot, checker: CollisionChecker, colliding: tuple[CollidingSolution, ...]
) -> dict[str, Any]:
    """``kinframe ik``'s ``collision``: the scene (:func:`scene_json`), and the solutions left
    out as colliding (``dropped``: how many; ``colliding``: each in joint values with its
    branch and pairs)."""
    left_out = [
        {
            "q": robot.values_from_q(c.q),
            "branch": c.branch,
            "collisions": [contact_json(contact) for contact in c.contacts],
        }
        for c in colliding
    ]
    return {**scene_json(checker), "dropped": len(left_out), "colliding": left_out}


def ik_collision_lines(robot: Robot, result: IKResult, every: bool) -> list[str]:
    """How many IK solutions were left out as colliding, and each one's pairs (the first only
    unless ``every``)."""
    colliding = result.colliding
    n = len(colliding)
    if result.method in ("analytic", "subproblem"):
        what = f"{n} closed-form branch{'es' if n != 1 else ''} dropped as colliding"
    else:
        what = f"{n} converged solution{'s' if n != 1 else ''} refused as colliding (restarted)"
    lines = [f"collisions: {what}"]
    for k, c in enumerate(colliding if every else colliding[:1], start=1):
        lines.append(f"  colliding {k}: {fmt_vector(robot.values_from_q(c.q), 4)}  {c}")
    if not every and n > 1:
        lines.append(f"  (+{n - 1} more: use --all)")
    return lines


def _distance_json(d: Distance | None) -> dict[str, Any] | None:
    if d is None:
        return None
    return {
        "distance": d.distance,
        "a": d.a,
        "b": d.b,
        "kind": d.kind,
        "point_a": d.point_a,
        "point_b": d.point_b,
    }


# -- the command -------------------------------------------------------------------------------
def cmd_check(args: argparse.Namespace) -> int:
    robot = robot_from_args(args)
    if args.q is not None and args.q_file is not None:
        raise KinframeError("give either --q or --q-file, not both")
    checker = CollisionChecker(robot, scene_from_args(robot, args), padding=args.padding)
    if args.q_file is not None:
        rows = _configurations(robot, args.q_file)
    else:
        values = parse_joint_values(robot, args.q, "--q")
        rows = [("", robot.values_from_q(robot.neutral()) if values is None else values)]
    verdicts = [_verdict(robot, checker, values) for _, values in rows]
    if args.json:
        print_json(_check_json(robot, checker, args, rows, verdicts))
    else:
        _print_check(robot, checker, args, rows, verdicts)
    return EXIT_COLLIDING if any(v["collisions"] for v in verdicts) else 0


def _verdict(robot: Robot, checker: CollisionChecker, values: np.ndarray) -> dict[str, Any]:
    q = robot.q_from_values(values)
    return {
        "q": values,
        "collisions": checker.collisions(q),
        "min_distance": checker.min_distance(q),
    }


def _configurations(robot: Robot, path: Path) -> list[tuple[str, np.ndarray]]:
    """(label, joint values) of every configuration of ``--q-file``: the rows of a ``.npy``, or
    the lines of a text file (each parsed as ``--q`` is; blank lines and ``#`` comments
    skipped)."""
    option = f"--q-file {path}"
    if path.suffix == ".npy":
        try:
            rows = np.atleast_2d(np.asarray(np.load(path), dtype=float))
        except (OSError, ValueError) as exc:
            raise KinframeError(f"{option}: cannot read it ({exc})") from None
        out = []
        for k, row in enumerate(rows, start=1):
            tokens = [repr(float(v)) for v in row.reshape(-1)]
            out.append((f"row {k}", _values(robot, tokens, f"{option} row {k}")))
        return out
    try:
        lines = path.read_text(encoding="utf-8").splitlines()
    except (OSError, UnicodeDecodeError) as exc:
        raise KinframeError(f"{option}: cannot read it ({exc})") from None
    out = []
    for number, line in enumerate(lines, start=1):
        text = line.split("#", 1)[0].strip()
        if text:
            out.append((f"line {number}", _values(robot, [text], f"{option} line {number}")))
    if not out:
        raise KinframeError(f"{option}: no configuration in it (one per line, like --q)")
    return out


def _values(robot: Robot, tokens: list[str], option: str) -> np.ndarray:
    values = parse_joint_values(robot, tokens, option)
    assert values is not None  # tokens were given
    return values


def _check_json(
    robot: Robot,
    checker: CollisionChecker,
    args: argparse.Namespace,
    rows: list[tuple[str, np.ndarray]],
    verdicts: list[dict[str, Any]],
) -> dict[str, Any]:
    head = {
        "robot": robot.name,
        "joint_names": robot.value_names,
        "held": held_json(robot, args),
        **scene_json(checker),
    }
    answers = [
        {
            "q": v["q"],
            "in_collision": bool(v["collisions"]),
            "collisions": [contact_json(c) for c in v["collisions"]],
            "min_distance": _distance_json(v["min_distance"]),
        }
        for v in verdicts
    ]
    if args.q_file is None:
        return {**head, **answers[0]}
    labels = [label for label, _ in rows]
    colliding = [k for k, v in enumerate(verdicts) if v["collisions"]]
    return {**head, "configurations": answers, "labels": labels, "colliding": colliding}


def _print_check(
    robot: Robot,
    checker: CollisionChecker,
    args: argparse.Namespace,
    rows: list[tuple[str, np.ndarray]],
    verdicts: list[dict[str, Any]],
) -> None:
    if args.q_file is None:
        print(f"{robot.name}: collision check at {fmt_values(robot.value_names, rows[0][1])}")
    else:
        n = sum(bool(v["collisions"]) for v in verdicts)
        print(
            f"{robot.name}: collision check of {len(rows)} configurations of {args.q_file} "
            f"({n} colliding)"
        )
    print(f"  {scene_line(robot, checker)}")
    line = held_line(robot, args)
    if line:
        print(f"  {line}")
    if not checker.n_pairs and robot.collision_model.ngeoms == 0:
        print(f"  nothing to check: {robot.name} has no collision geometry")
    elif not checker.n_pairs:
        print(
            f"  nothing to check: no two of {robot.name}'s collision shapes can meet (adjacent, "
            "fixed together or disabled by its SRDF) and no moving one faces an obstacle"
        )
    for (label, _), verdict in zip(rows, verdicts, strict=True):
        indent = "  "
        if label:
            print(f"  {label}: {fmt_vector(verdict['q'], 4)}")
            indent = "    "
        for text in _verdict_lines(checker, verdict):
            print(f"{indent}{text}")


def _verdict_lines(checker: CollisionChecker, verdict: dict[str, Any]) -> list[str]:
    collisions: list[Contact] = verdict["collisions"]
    if collisions:
        n = len(collisions)
        lines = [f"in collision: {n} pair{'s' if n != 1 else ''} closer than the padding:"]
        lines += [f"  {c}" for c in collisions]
    else:
        lines = ["free: no pair closer than the padding"]
    d: Distance | None = verdict["min_distance"]
    if d is not None:
        lines.append(
            f"min distance {d.distance * 1000:.1f} mm: {d.a} – {d.b} ({d.kind}), at "
            f"{fmt_vector(d.point_a, 4)} m on {d.a} and {fmt_vector(d.point_b, 4)} m on {d.b}"
        )
    return lines
