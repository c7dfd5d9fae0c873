"""``kinframe view``: show a robot in the browser (meshcat), with frames, targets and motions.

::

    kinframe view planar_2r --q 0.3 1.2 --frame base_link tool --open
    kinframe view rhino_xr --frames all --screenshot rhino.png
    kinframe view ur5 --zmq-url tcp://127.0.0.1:6000      # a running meshcat-server
    kinframe view my_robot.urdf --package-dir ~/ws/src    # where package://NAME/... lives
    kinframe view my_robot.urdf --no-visuals              # no meshes: the kinematic skeleton
    kinframe view ur5 --host 0.0.0.0                      # share the page with other machines
    kinframe view rhino_xr --q 0 0.3 0.3 -1.46 0 --scene default   # the Rhino's workcell
    kinframe view panda --scene cell.toml --padding 0.01 --collisions

Without ``--zmq-url`` the command starts its own meshcat server, prints the viewer URL and
serves until Ctrl-C. With ``--zmq-url`` it sends the scene to that server and returns (the
server keeps the scene). ``--screenshot`` saves a PNG with headless Chromium and returns.

The server kinframe starts serves the page on 127.0.0.1 only. ``--host ADDR`` serves it on
ADDR instead (``0.0.0.0``: every interface), after a warning: whoever can reach ADDR gets the
whole scene, mesh files included, without authentication.

``--scene FILE`` (or ``default``: the robot's bundled workcell) and ``--padding M`` are
``kinframe check``'s options (:mod:`kinframe.cli.check_commands`): the obstacles are drawn under
``scene`` in the viewer's tree, the same :class:`~kinframe.collision.CollisionChecker` checks
``--q``, the colliding pairs are printed as ``check`` prints them, and the links and obstacles
they name are drawn red. ``--collisions`` also draws the robot's collision shapes,
semi-transparent (with ``--no-visuals``: instead of the visual geometry), and checks its
self-collisions even without a scene.

Meshes named ``package://NAME/...`` are looked for in the ``--package-dir`` folders, then
``ROS_PACKAGE_PATH``, then the URDF's own folder and its ancestors (see :mod:`kinframe.packages`);
a mesh that is not found stops the command with one line before any server starts.
"""

from __future__ import annotations

import argparse
import signal
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from types import FrameType
from typing import TYPE_CHECKING, Any

import numpy as np

from kinframe.cli.check_commands import add_scene_options, checker_from_args, scene_line
from kinframe.cli.format import parse_numbers
from kinframe.cli.robot_options import (
    add_robot_arguments,
    held_line,
    joint_values_from_args,
    robot_from_args,
)
from kinframe.collision import CollisionChecker
from kinframe.exceptions import KinframeError
from kinframe.robot import Robot

if TYPE_CHECKING:  # kinframe.viz is imported when a viewer starts
    from kinframe.viz import MeshcatServer, Viewer

__all__ = ["ViewRequest", "cmd_view", "register"]


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``view`` command to the ``kinframe`` parser."""
    p = sub.add_parser(
        "view",
        help="show a robot in the browser (meshcat): frames, targets, point clouds, motions",
        description="Show ROBOT at --q in a meshcat viewer and print its URL.",
    )
    # ROBOT, --q (joint values or NAME=VALUE pairs), --floating-base, --lock, --package-dir.
    add_robot_arguments(p, with_frame=False, with_json=False)
    p.add_argument(
        "--frame",
        nargs="+",
        action="extend",
        default=[],
        metavar="F",
        help="draw x/y/z triads at these frames ('world' for the world origin)",
    )
    p.add_argument(
        "--frames",
        choices=["all"],
        help="'all': draw a triad at every frame of the model",
    )
    p.add_argument(
        "--no-visuals",
        action="store_true",
        help="load no meshes: draw the kinematic skeleton (bars between joint and frame "
        "origins, a triad at every link)",
    )
    p.add_argument(
        "--target",
        nargs="+",
        metavar="X",
        help="mark a target position x y [z] in the world frame [m]",
    )
    p.add_argument(
        "--ghost",
        nargs="+",
        action="append",
        metavar="Q",
        help="also draw a semi-transparent robot at these joint values, as --q takes them "
        "(repeat for more)",
    )
    p.add_argument(
        "--points",
        metavar="FILE",
        type=Path,
        help="draw a point cloud: an N×3 (or N×2) array in .npy, .csv or whitespace text [m]",
    )
    p.add_argument(
        "--trajectory",
        metavar="FILE",
        type=Path,
        help="animate a motion: .npz with arrays t and q (joint values, or Pinocchio's q; with "
        "an array joint_names its columns are matched by name), or text/.npy rows 't q1 … qn'",
    )
    p.add_argument(
        "--ellipsoid",
        choices=("velocity", "force"),
        help="draw the velocity or force ellipsoid of the end effector's position task at q "
        "(planar robots: the planar task; section 3.6.1)",
    )
    p.add_argument(
        "--ik",
        action="store_true",
        help="with --target: solve IK and show every solution as a ghost robot",
    )
    # --scene FILE|default and --padding M, as `kinframe check` takes them.
    add_scene_options(p)
    p.add_argument(
        "--collisions",
        action="store_true",
        help="draw the robot's collision shapes (semi-transparent; with --no-visuals instead of "
        "the visuals) and check self-collisions: colliding links are drawn red",
    )
    p.add_argument("--open", action="store_true", help="open the viewer in the web browser")
    p.add_argument(
        "--zmq-url",
        metavar="URL",
        help="use a running meshcat server (meshcat-server prints its zmq_url)",
    )
    p.add_argument(
        "--port", type=int, help="web port of the server kinframe starts (default: from 7000)"
    )
    p.add_argument(
        "--host",
        metavar="ADDR",
        help="serve the page of the server kinframe starts on ADDR (0.0.0.0: every interface) "
        "instead of 127.0.0.1: anyone who can reach ADDR then sees the whole scene, mesh files "
        "included, without authentication",
    )
    p.add_argument(
        "--timeout",
        type=float,
        default=5.0,
        metavar="S",
        help="seconds to wait for the meshcat server to answer (default 5)",
    )
    p.add_argument(
        "--screenshot",
        metavar="PNG",
        type=Path,
        help="save an 800×600 screenshot with headless Chromium, then exit",
    )
    p.set_defaults(handler=cmd_view)


@dataclass(frozen=True)
class ViewRequest:
    """What ``kinframe view`` draws, read and checked before any server starts.

    Attributes:
        q: the configuration shown (Pinocchio's q).
        frames: frames that get a triad (``["all"]``: every frame).
        ghosts: configurations drawn as semi-transparent robots.
        points: an N×3 (or N×2) point cloud [m], or ``None``.
        trajectory: ``(t, Q)`` of a motion to animate, or ``None``.
        target: a target position [m], or ``None``.
        solve_ik: show the IK solutions of ``target`` as ghosts.
        ellipsoid: ``"velocity"``, ``"force"`` or ``None``.
        checker: checks ``q`` (``--scene``, ``--padding``, ``--collisions``); what collides
            is drawn red. ``None``: nothing is checked.
        collisions: draw the robot's collision shapes.
    """

    q: np.ndarray
    frames: list[str]
    ghosts: list[np.ndarray]
    points: np.ndarray | None
    trajectory: tuple[np.ndarray, np.ndarray] | None
    target: np.ndarray | None
    solve_ik: bool
    ellipsoid: str | None
    checker: CollisionChecker | None = None
    collisions: bool = False

    @classmethod
    def from_args(cls, robot: Robot, args: argparse.Namespace) -> ViewRequest:
        """The request of ``args``; raises the one-line error of the first bad input."""
        _, q = joint_values_from_args(robot, args.q, "--q")
        frames = ["all"] if args.frames == "all" else list(args.frame)
        for name in frames:
            if name not in ("all", "world"):
                robot.frame_id(name)  # fail before starting a server, with close matches
        ghosts = [joint_values_from_args(robot, g, "--ghost")[1] for g in args.ghost or []]
        points = _load_array(args.points, "--points") if args.points else None
        trajectory = _load_trajectory(args.trajectory, robot) if args.trajectory else None
        target = parse_numbers(args.target, "--target") if args.target else None
        # The scene is read, and the collision geometry loaded, before any server starts.
        checker = checker_from_args(robot, args)
        if checker is None and args.collisions:
            # Self-collisions only, as `kinframe check` checks without --scene.
            checker = CollisionChecker(robot)
        return cls(
            q=q,
            frames=frames,
            ghosts=ghosts,
            points=points,
            trajectory=trajectory,
            target=None if target is None else np.asarray(target, dtype=float),
            solve_ik=bool(args.ik),
            ellipsoid=args.ellipsoid,
            checker=checker,
            collisions=bool(args.collisions),
        )


def cmd_view(args: argparse.Namespace) -> int:
    """Run ``kinframe view``; returns the exit code."""
    _check_server_options(args)
    robot = robot_from_args(args)
    request = ViewRequest.from_args(robot, args)
    if not args.no_visuals:
        # Find every mesh before starting a server: a missing one is a one-line error that
        # suggests --package-dir or --no-visuals.
        robot.visual_model  # noqa: B018 - loads and checks the visual geometry
    held = held_line(robot, args)
    if held:
        print(held)

    from kinframe.viz import Viewer
    from kinframe.viz.server import LOCAL_HOST, is_loopback

    viewer = Viewer(
        robot,
        zmq_url=args.zmq_url,
        port=args.port,
        host=LOCAL_HOST if args.host is None else args.host,
        visuals=not args.no_visuals,
        timeout=args.timeout,
    )
    server = viewer.server
    if server is not None and not is_loopback(server.host):
        print(_exposure_warning(server.host, server.port), file=sys.stderr)
    try:
        _draw(viewer, request)
        return _present(viewer, args)
    finally:
        viewer.close()


def _check_server_options(args: argparse.Namespace) -> None:
    """``--port`` and ``--host`` configure the server kinframe starts: not one at --zmq-url."""
    if args.zmq_url is not None and args.port is not None:
        raise KinframeError(
            "--port is for the server kinframe starts; with --zmq-url the running server "
            "already has its port: drop one of them"
        )
    if args.zmq_url is not None and args.host is not None:
        raise KinframeError(
            "--host is for the server kinframe starts; with --zmq-url the running server "
            "already listens where it was started: drop one of them"
        )


def _draw(viewer: Viewer, request: ViewRequest) -> None:
    """Send the robot and every overlay of ``request`` to the viewer."""
    robot = viewer.robot
    viewer.show(request.q)
    if request.collisions:  # before an animation, which then moves the shapes too
        viewer.show_collision_geometry(visuals=viewer.visuals)
    if request.frames:
        viewer.add_frames(request.frames[0] if request.frames == ["all"] else request.frames)
    if request.target is not None and request.solve_ik:
        from kinframe.ik import Target, solve_ik

        result = solve_ik(robot, Target(request.target))
        viewer.show_ik(request.target, result)
        print(
            f"{robot.name}: {len(result.solutions)} IK solution(s) shown as ghosts"
            + (f" ({result.message})" if result.reason else "")
        )
    elif request.target is not None:
        viewer.add_target(request.target)
    if request.ellipsoid:
        _add_ellipsoid(viewer, request.q, request.ellipsoid)
    if request.ghosts:
        viewer.add_ghosts(request.ghosts)
    if request.points is not None:
        viewer.add_point_cloud(request.points)
    if request.trajectory is not None:
        viewer.animate(*request.trajectory)
    if request.checker is not None:
        _report_collisions(viewer, request.checker)


def _report_collisions(viewer: Viewer, checker: CollisionChecker) -> None:
    """Check the shown ``q``, draw what collides red and print the pairs as ``check`` does."""
    robot = viewer.robot
    pairs = viewer.check_collisions(checker)
    print(f"{robot.name}: {scene_line(robot, checker)}")
    if not pairs:
        print(f"{robot.name}: free: no pair closer than the padding")
        return
    n = len(pairs)
    print(
        f"{robot.name}: in collision, {n} pair{'s' if n != 1 else ''} closer than the padding "
        "(drawn red):"
    )
    for contact in pairs:
        print(f"  {contact}")


def _present(viewer: Viewer, args: argparse.Namespace) -> int:
    """Save the screenshot, or print the URL and serve until Ctrl-C (a server of our own)."""
    name = viewer.robot.name
    if args.screenshot is not None:
        path = viewer.screenshot(args.screenshot)
        print(f"{name}: screenshot saved to {path}")
        return 0
    print(f"{name}: viewer at {viewer.url}", flush=True)
    if args.open:
        viewer.open()
    if viewer.server is None:
        print(f"scene sent to the meshcat server at {viewer.zmq_url}")
        return 0
    if _serve(viewer.server):
        print("stopped", file=sys.stderr)
        return 0
    raise KinframeError("the meshcat server stopped unexpectedly")


def _exposure_warning(host: str, port: int | None) -> str:
    """One line: what serving the page on a non-loopback ``host`` gives away, and to whom."""
    from kinframe.viz.server import is_wildcard

    where = f"any address of this machine ({host})" if is_wildcard(host) else host
    return (
        f"warning: --host {host}: the viewer's whole scene, mesh files included, is served "
        f"without authentication to anyone who can reach {where} on port {port}"
    )


def _add_ellipsoid(viewer: Viewer, q: np.ndarray, kind: str) -> None:
    """The end effector's velocity or force ellipsoid, from :mod:`kinframe.metrics`."""
    from kinframe import metrics

    robot = viewer.robot
    task = "planar" if robot.planar else "position"
    J = robot.task_jacobian(q, None, task)
    ellipsoid = metrics.velocity_ellipsoid(J) if kind == "velocity" else metrics.force_ellipsoid(J)
    radii = np.where(np.isfinite(ellipsoid.radii), ellipsoid.radii, 0.0)
    # Size the drawing to the robot: the largest semi-axis is a third of the end effector's
    # reach (of the robot's size in the view where the reach is unbounded).
    reach = robot.chain().reach or viewer.size
    scale = reach / 3.0 / max(float(radii.max()), 1e-12)
    viewer.add_ellipsoid(ellipsoid.axes, radii, scale=scale, name=f"{kind}_ellipsoid")


def _serve(server: MeshcatServer) -> bool:
    """Wait until Ctrl-C (or SIGTERM, SIGHUP): True; or until the server dies: False."""

    def interrupt(signum: int, frame: FrameType | None) -> None:
        raise KeyboardInterrupt

    # The server runs in its own session, so a terminal's signals never reach it: turn the
    # usual "stop" signals into the same clean exit as Ctrl-C, which stops the server.
    previous: dict[signal.Signals, Any] = {}
    try:
        for sig in (signal.SIGTERM, signal.SIGHUP):
            previous[sig] = signal.signal(sig, interrupt)
        # Said only once Ctrl-C (and the signals above) end the serving cleanly.
        print("serving; press Ctrl-C to stop", flush=True)
        while server.running:
            time.sleep(0.2)
        return False
    except KeyboardInterrupt:
        return True
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)


def _load_array(path: Path, what: str) -> np.ndarray:
    """A 2-D float array from .npy, .csv or whitespace-separated text."""
    try:
        if path.suffix == ".npy":
            arr = np.load(path)
        else:
            arr = np.loadtxt(path, delimiter="," if path.suffix == ".csv" else None, ndmin=2)
    except (OSError, ValueError) as exc:
        raise KinframeError(f"{what}: cannot read {path}: {exc}") from None
    return np.atleast_2d(np.asarray(arr, dtype=float))


def _load_trajectory(path: Path, robot: Robot) -> tuple[np.ndarray, np.ndarray]:
    """(t, Q) with Q in Pinocchio's q, from .npz (arrays ``t``, ``q`` and optionally
    ``joint_names``) or rows ``t v1 … vn`` (.npy, .csv, text) of joint values or of q."""
    names = None
    if path.suffix == ".npz":
        try:
            with np.load(path) as data:
                t, Q = np.asarray(data["t"], dtype=float), np.asarray(data["q"], dtype=float)
                if "joint_names" in data:
                    names = [str(n) for n in data["joint_names"]]
        except (OSError, ValueError, KeyError) as exc:
            raise KinframeError(
                f"--trajectory: {path} must hold arrays 't' (N) and 'q' (N×{robot.n_values} "
                f"joint values): {exc}"
            ) from None
        Q = np.atleast_2d(Q)
    else:
        rows = _load_array(path, "--trajectory")
        t, Q = rows[:, 0], rows[:, 1:]
    if names is not None:
        # Columns by name: joints the command holds (a gripper) are dropped.
        missing = [n for n in robot.value_names if n not in names]
        if missing or len(names) != Q.shape[1]:
            raise KinframeError(
                f"--trajectory: {path} names its columns {', '.join(names)}; "
                f"{robot.name} needs {', '.join(missing) or 'one name per column'}"
            )
        Q = Q[:, [names.index(n) for n in robot.value_names]]
    if Q.shape[1] == robot.n_values:
        return t, np.array([robot.q_from_values(row) for row in Q]).reshape(len(Q), robot.nq)
    if Q.shape[1] == robot.nq:
        return t, np.array([robot.check_q(row) for row in Q]).reshape(len(Q), robot.nq)
    raise KinframeError(
        f"--trajectory: each row of {path} must hold {robot.n_values} joint values "
        f"({', '.join(robot.value_names)}), got {Q.shape[1]}"
    )
