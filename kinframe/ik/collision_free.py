"""Collision-aware IK: a solver's answer with the colliding solutions taken out.

:func:`~kinframe.ik.solve_ik` with a ``scene`` (or a ``padding``) relies on this module alone:

- :func:`collision_checker`: the :class:`~kinframe.collision.CollisionChecker` of a robot in a
  scene at a padding, built once per (robot, scene, padding) and kept in
  ``robot.solver_cache`` (a checker given by the caller is used as it is);
- :func:`drop_colliding`: a closed form's solutions (every branch) less the colliding ones, in
  the same order; each dropped branch is a :class:`CollidingSolution` in
  :attr:`IKResult.colliding <kinframe.ik.IKResult.colliding>`, and when every one collides
  the reason is :attr:`IKReason.IN_COLLISION <kinframe.ik.IKReason.IN_COLLISION>`, naming
  the pairs;
- :func:`with_acceptance` and :func:`numeric_verdict`: a numeric search whose converged
  configurations must also be collision-free (a colliding one counts as a failed attempt and
  the search restarts from its next start, within the same ``restarts`` budget), and the
  refused configurations reported the same way.

A configuration collides when some checked pair (robot–robot or robot–obstacle) is closer
than the checker's padding: the same verdict as ``CollisionChecker.in_collision``, and so as
every other check of the workcell (paths, hardware moves).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import replace
from pathlib import Path
from typing import TYPE_CHECKING, Any, cast

import numpy as np
import pinocchio as pin

from kinframe.collision import CollisionChecker, Contact, Scene
from kinframe.exceptions import ConfigurationError
from kinframe.ik.base import IKReason, IKResult, Target

if TYPE_CHECKING:
    from kinframe.robot import Robot

__all__ = [
    "CollidingSolution",
    "SceneLike",
    "collision_checker",
    "drop_colliding",
    "numeric_verdict",
    "with_acceptance",
]

#: What ``solve_ik(..., scene=)`` takes: a scene, a TOML scene file, or a ready checker.
SceneLike = Scene | str | Path | CollisionChecker

# The key kind of the checkers in robot.solver_cache, and how many are kept per robot (a
# program that loads many scenes, or edits one file, must not grow the cache for ever).
_CACHE_KIND = "collision_checker"
_CACHE_SIZE = 8
# Details of a closed form that hold one entry per solution (kept aligned when some drop).
_ALIGNED = ("branches",)


class CollidingSolution:
    """A solution of the goal that collides, left out of the answer.

    Attributes:
        q: the configuration (``nq``).
        branch: the closed-form branch it is (e.g. ``"elbow up"``), ``None`` when the solver
            names none.
    """

    __slots__ = ("_checker", "_contacts", "branch", "q")

    def __init__(self, q: np.ndarray, checker: CollisionChecker, branch: str | None = None):
        self.q = q
        self.branch = branch
        self._checker = checker
        self._contacts: tuple[Contact, ...] | None = None

    @property
    def contacts(self) -> tuple[Contact, ...]:
        """Its colliding pairs, by link and obstacle name, closest (deepest) first, each pair
        of names once (:meth:`CollisionChecker.collisions`). Found on first use: naming
        every pair checks every pair, while the verdict that dropped it stopped at the first
        (on a UR5 with its meshes, several times the cost of the closed form itself)."""
        if self._contacts is None:
            self._contacts = tuple(self._checker.collisions(self.q))
        return self._contacts

    def __repr__(self) -> str:
        return f"CollidingSolution(q={self.q.tolist()}, branch={self.branch!r})"

    @property
    def pair(self) -> tuple[str, str]:
        """The closest colliding pair ``(a, b)``."""
        return (self.contacts[0].a, self.contacts[0].b) if self.contacts else ("", "")

    def __str__(self) -> str:
        where = f"{self.branch}: " if self.branch else ""
        return where + (", ".join(map(str, self.contacts)) or "collides")


# -- the checker of a scene --------------------------------------------------------------------
def collision_checker(
    robot: Robot, scene: SceneLike | None, padding: float | None = None
) -> CollisionChecker:
    """The checker of ``robot`` in ``scene`` at ``padding`` [m] (``None``: the scene's).

    ``scene`` is a :class:`~kinframe.collision.Scene`, a TOML scene file, ``None`` (the
    robot's self-collisions only) or a :class:`~kinframe.collision.CollisionChecker` built for
    this robot, used as it is. Checkers are built once per (robot, scene, padding) and kept in
    ``robot.solver_cache``: a scene object by identity, a file by its path and modification
    time (an edited file is read again).

    Raises:
        SceneError: the file cannot be read, or its obstacles do not fit the robot.
        ConfigurationError: a checker of another robot, or a padding that contradicts a
            given checker's; a padding that is not a clearance >= 0.
    """
    if isinstance(scene, CollisionChecker):
        return _given_checker(robot, scene, padding)
    held = scene if isinstance(scene, Scene) else None  # kept with its checker (see below)
    if scene is None:
        token = "no scene"
    elif held is not None:
        token = f"scene {id(held)}"  # the cache holds the scene, so its id is not reused
    else:
        path = Path(scene).expanduser().resolve()  # type: ignore[arg-type]
        stat = path.stat() if path.is_file() else None
        token = f"file {path} {stat.st_mtime_ns if stat else 0} {stat.st_size if stat else -1}"
    key = (_CACHE_KIND, f"{token} padding {padding!r}")
    cache = robot.solver_cache
    cached = cache.get(key)
    if isinstance(cached, tuple) and cached[0] is held:
        return cast("CollisionChecker", cached[1])
    checker = CollisionChecker(robot, scene, padding=padding)
    mine = [k for k in cache if k[0] == _CACHE_KIND]
    if len(mine) >= _CACHE_SIZE:
        for old in mine:
            del cache[old]
    cache[key] = (held, checker)
    return checker


def _given_checker(
    robot: Robot, checker: CollisionChecker, padding: float | None
) -> CollisionChecker:
    if checker.robot is not robot:
        raise ConfigurationError(
            f"the collision checker was built for another robot ({checker.robot.name}); build "
            f"one for this {robot.name}: CollisionChecker(robot, scene)"
        )
    if padding is not None and float(padding) != checker.padding:
        raise ConfigurationError(
            f"padding={padding!r} m contradicts the checker's {checker.padding!r} m: give the "
            "padding to CollisionChecker(..., padding=) or pass the scene instead of a checker"
        )
    return checker


# -- closed forms ------------------------------------------------------------------------------
def drop_colliding(
    result: IKResult,
    checker: CollisionChecker,
    solver: object,
    target: Target | np.ndarray | Sequence[float],
) -> IKResult:
    """``result`` (a closed form's) with its colliding solutions left out, in the same order.

    The dropped ones are :attr:`IKResult.colliding` (with their branch labels, which leave
    ``details["branches"]``); the errors are those of the new best solution. When every
    solution collides: no solution, reason :attr:`IKReason.IN_COLLISION` with the pairs in
    the detail, ``best`` the nearest of them. A sample of an infinite family
    (:attr:`IKResult.family`) that collides leaves the sample. ``result`` is not changed.
    """
    if not result.solutions:
        family = [q for q in result.family if not checker.in_collision(q)]
        return result if len(family) == len(result.family) else replace(result, family=family)
    kept, dropped = _split(result, checker)
    if not dropped:
        return result
    details = dict(result.details)
    for name in _ALIGNED:
        if name in details and len(details[name]) == len(result.solutions):
            details[name] = [details[name][k] for k in kept]
    if not kept:
        return replace(
            result,
            solutions=[],
            reason=IKReason.IN_COLLISION,
            detail=_every_one_collides(dropped),
            position_error=math.inf,
            orientation_error=math.inf,
            best=dropped[0].q,
            details=details,
            colliding=tuple(dropped),
        )
    solutions = [result.solutions[k] for k in kept]
    changes: dict[str, Any] = {}
    if kept[0] != 0:  # the best one collided: the errors are the new best's
        position_error, orientation_error = _errors(checker.robot, solver, target, solutions[0])
        changes = {"position_error": position_error, "orientation_error": orientation_error}
        if result.best is not None:
            changes["best"] = solutions[0]
    return replace(
        result, solutions=solutions, details=details, colliding=tuple(dropped), **changes
    )


def _split(
    result: IKResult, checker: CollisionChecker
) -> tuple[list[int], list[CollidingSolution]]:
    """The indices of the free solutions of ``result``, and the colliding ones (labelled by
    ``details["branches"]`` where the solver names them)."""
    labels = result.details.get("branches")
    if not (isinstance(labels, list) and len(labels) == len(result.solutions)):
        labels = [None] * len(result.solutions)
    kept: list[int] = []
    dropped: list[CollidingSolution] = []
    for k, q in enumerate(result.solutions):
        if checker.in_collision(q):
            dropped.append(CollidingSolution(q, checker, labels[k]))
        else:
            kept.append(k)
    return kept, dropped


def _every_one_collides(dropped: Sequence[CollidingSolution]) -> str:
    """``"all 4 solutions collide: forearm – table, …"`` (each distinct closest pair once)."""
    pairs = list(dict.fromkeys(" – ".join(d.pair) for d in dropped if d.contacts))
    what = (
        "the only solution collides"
        if len(dropped) == 1
        else (f"all {len(dropped)} solutions collide")
    )
    return f"{what}: {', '.join(pairs)}" if pairs else what


def _errors(
    robot: Robot, solver: object, target: Target | np.ndarray | Sequence[float], q: np.ndarray
) -> tuple[float, float]:
    """Position [m] and orientation [rad] errors of ``q`` for a closed form's goal (Pinocchio
    FK; the solver's own orientation error where it has one, e.g. the Rhino's pitch/roll)."""
    frame = getattr(solver, "frame", robot.default_frame)
    T = robot.fk(q, frame)
    if isinstance(target, Target):
        goal = target
        measure = getattr(solver, "orientation_error", None)
        if callable(measure):
            return float(np.linalg.norm(T[:3, 3] - goal.position)), float(measure(q, goal))
    else:
        array = np.asarray(target, dtype=float)
        goal = Target.from_transform(array) if array.shape == (4, 4) else Target(array)
    rotation = goal.rotation
    angle = 0.0 if rotation is None else float(np.linalg.norm(pin.log3(rotation.T @ T[:3, :3])))
    return float(np.linalg.norm(T[:3, 3] - goal.position)), angle


# -- numeric solvers ---------------------------------------------------------------------------
def with_acceptance(checker: CollisionChecker, options: dict[str, Any]) -> dict[str, Any]:
    """The numeric options ``options`` (keyword overrides of
    :class:`~kinframe.ik.numeric.NumericOptions`) whose ``accept`` also refuses colliding
    configurations (on top of a caller's own ``accept``, if any)."""
    given: Callable[[np.ndarray], bool] | None = options.get("accept")
    if given is None and options.get("options") is not None:
        given = options["options"].accept
    in_collision = checker.in_collision
    if given is None:

        def accept(q: np.ndarray) -> bool:
            return not in_collision(q)

    else:
        caller = given

        def accept(q: np.ndarray) -> bool:
            return bool(caller(q)) and not in_collision(q)

    return {**options, "accept": accept}


def numeric_verdict(result: IKResult, checker: CollisionChecker) -> IKResult:
    """A numeric result of :func:`with_acceptance`'s options, its refused configurations as
    :attr:`IKResult.colliding`; with no solution but refused ones, the reason is
    :attr:`IKReason.IN_COLLISION` with the closest pair, ``best`` the refused configuration
    that collides least (the largest minimum distance)."""
    refused = result.details.get("refused")
    if not refused:
        return result
    details = {k: v for k, v in result.details.items() if k != "refused"}
    dropped = tuple(CollidingSolution(q, checker) for q in refused)
    if result.solutions:
        return replace(result, details=details, colliding=dropped)
    least = max(dropped, key=lambda d: d.contacts[0].distance if d.contacts else math.inf)
    n = len(dropped)
    found = (
        "the only converged solution collides"
        if n == 1
        else (f"all {n} distinct converged solutions collide")
    )
    closest = f"; the least colliding: {least.contacts[0]}" if least.contacts else ""
    return replace(
        result,
        reason=IKReason.IN_COLLISION,
        detail=f"{found} (after {result.restarts} restarts){closest}",
        position_error=math.inf,  # as a closed form's: no solution, no error to report
        orientation_error=math.inf,
        best=least.q,
        details=details,
        colliding=dropped,
    )
