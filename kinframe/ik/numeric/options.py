"""The options of a numeric IK solve: one frozen object, validated once when it is built.

:class:`NumericOptions` is the single home of every option of
:func:`~kinframe.ik.numeric.solve_numeric` (and of the batch): build one and pass it as
``options=`` to every call, or pass the same names as keyword arguments, which build one per
call. The defaults are deterministic: ``seed`` is a fixed integer and there is no time budget,
so the same call gives the same answer on every machine and under any load.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, fields, replace
from typing import Any

import numpy as np

from kinframe.exceptions import KinframeError

__all__ = ["DEFAULT_OPTIONS", "METHODS", "NumericIKError", "NumericOptions", "numeric_options"]

#: Step rules of :func:`~kinframe.ik.numeric.solve_numeric`.
METHODS = ("dls", "pinv", "sr")

#: The step weight each rule uses when ``damping`` is ``None``.
DEFAULT_DAMPING = {"dls": 0.03, "sr": 1e-3, "pinv": 0.0}

Seed = int | np.integer | np.random.Generator | np.random.SeedSequence | None
Gradient = Callable[[np.ndarray], np.ndarray]
Acceptance = Callable[[np.ndarray], bool]


class NumericIKError(KinframeError):
    """Invalid arguments to :func:`~kinframe.ik.numeric.solve_numeric` (the message says which
    and what is valid)."""


def _is_int(value: object) -> bool:
    """An integer, Python's or NumPy's."""
    return isinstance(value, (int, np.integer))


@dataclass(frozen=True)
class NumericOptions:
    """How :func:`~kinframe.ik.numeric.solve_numeric` searches; checked once, when built.

    Attributes:
        method: step rule, ``"dls"`` (adaptive damped least squares, Levenberg–Marquardt),
            ``"pinv"`` (J#) or ``"sr"`` (SR-inverse, Eq. 3.26).
        max_iterations: iterations per attempt (each restart gets as many).
        tol_position: success tolerance on the position error [m].
        tol_orientation: success tolerance on the orientation error [rad] (pose goals).
        damping: ``"sr"``: the fixed weight k ≥ 0 of Eq. 3.26 (default 1e-3); ``"dls"``: the
            initial scale μ > 0 of λ = μ‖e‖² (default 0.03); unused by ``"pinv"``.
        max_step: largest joint step [rad or m, ∞-norm] of the ``"pinv"`` and ``"sr"`` rules,
            which accept every step (``"dls"`` rejects the steps that do not help, and caps
            its own at 1 rad).
        restarts: how many times to start again (from the seeds nearest to the goal, the
            middle of the joint ranges, then random configurations within the limits).
        time_budget: wall-clock limit [s] over all attempts, or ``None`` (the default): then
            the answer depends only on the arguments, never on the machine or its load. Opt
            in for a bounded latency.
        seed: seed of the random restarts: an integer (default 0, so the defaults are
            reproducible), a :class:`numpy.random.Generator` (its stream continues from call
            to call), a :class:`numpy.random.SeedSequence`, or ``None`` for fresh entropy.
        nullspace_gradient: ∂p/∂θ (``nv``) of a secondary objective p(q) to MAXIMISE over the
            solutions, e.g. ``lambda q: manipulability_gradient(robot, q)``.
        nullspace_gain: the gain K of Eq. 3.24 [rad per unit of ∂p/∂θ].
        nullspace_tol: stop the secondary ascent when ‖(I − J#J) ∂p/∂θ‖ is below this.
        n_solutions: how many distinct solutions to look for; restarts go on after the first
            until this many are found (or ``restarts``/``time_budget`` run out).
        distinct_tol: two solutions are distinct when some joint differs by more than this
            [rad or m].
        locked_joints: names of 1-DOF joints held at their value in ``q0`` (at the middle of
            their range without ``q0``); the other joints solve the goal (the seed library
            is not used then: its poses assume the held joints free).
        accept: a test every converged configuration must pass to be a solution (e.g. "does
            not collide", which ``solve_ik(..., scene=)`` sets); one it refuses counts as a
            failed attempt and the search goes on from the next start, within ``restarts``.
            The distinct configurations refused are in ``IKResult.details["refused"]``.
            ``None``: every converged configuration is a solution.

    Raises:
        NumericIKError: any option out of its range (the message names it and what is valid).
    """

    method: str = "dls"
    max_iterations: int = 100
    tol_position: float = 1e-9
    tol_orientation: float = 1e-9
    damping: float | None = None
    max_step: float = 0.5
    restarts: int = 20
    time_budget: float | None = None
    seed: Seed = 0
    nullspace_gradient: Gradient | None = None
    nullspace_gain: float = 0.5
    nullspace_tol: float = 1e-6
    n_solutions: int = 1
    distinct_tol: float = 1e-3
    locked_joints: tuple[str, ...] = ()
    accept: Acceptance | None = None

    def __post_init__(self) -> None:
        if isinstance(self.locked_joints, str):
            object.__setattr__(self, "locked_joints", (self.locked_joints,))
        else:
            object.__setattr__(self, "locked_joints", tuple(self.locked_joints))
        self._check_method()
        self._check_counts()
        self._check_tolerances()
        self._check_search()

    @property
    def step_damping(self) -> float:
        """``damping``, or the rule's default when it is ``None``."""
        return DEFAULT_DAMPING[self.method] if self.damping is None else self.damping

    # -- validation -----------------------------------------------------------------------------
    def _check_method(self) -> None:
        method, damping = self.method, self.damping
        if method not in METHODS:
            raise NumericIKError(f"unknown IK method {method!r}; use one of {', '.join(METHODS)}")
        if damping is not None:
            low_ok = damping > 0 if method == "dls" else damping >= 0
            if not (low_ok and math.isfinite(damping)):
                need = "> 0" if method == "dls" else "≥ 0"
                raise NumericIKError(
                    f"damping for method {method!r} must be finite and {need}, got {damping}"
                )
        if not self.max_step > 0:
            raise NumericIKError(
                f"max_step must be a positive step [rad or m], got {self.max_step}"
            )

    def _check_counts(self) -> None:
        if not _is_int(self.max_iterations) or self.max_iterations < 1:
            raise NumericIKError(
                f"max_iterations must be a positive integer, got {self.max_iterations!r}"
            )
        if not _is_int(self.restarts) or self.restarts < 0:
            raise NumericIKError(f"restarts must be an integer ≥ 0, got {self.restarts!r}")
        if not _is_int(self.n_solutions) or self.n_solutions < 1:
            raise NumericIKError(
                f"n_solutions must be a positive integer, got {self.n_solutions!r}"
            )

    def _check_tolerances(self) -> None:
        if not self.tol_position > 0 or not self.tol_orientation > 0:
            raise NumericIKError(
                f"tolerances must be positive, got tol_position={self.tol_position} m, "
                f"tol_orientation={self.tol_orientation} rad"
            )
        if not self.distinct_tol > 0:
            raise NumericIKError(
                f"distinct_tol must be a positive joint distance [rad or m], got "
                f"{self.distinct_tol}"
            )
        gain, tol = self.nullspace_gain, self.nullspace_tol
        if not (0 <= gain < math.inf and 0 < tol < math.inf):
            raise NumericIKError(
                f"nullspace_gain must be ≥ 0 and nullspace_tol > 0 (finite numbers), got {gain} "
                f"and {tol}"
            )

    def _check_search(self) -> None:
        budget = self.time_budget
        if budget is not None and not budget > 0:
            raise NumericIKError(
                f"time_budget must be a positive number of seconds or None, got {budget}"
            )
        seed = self.seed
        random = (np.random.Generator, np.random.SeedSequence)
        if not (seed is None or isinstance(seed, random) or (_is_int(seed) and seed >= 0)):
            raise NumericIKError(
                f"seed must be an integer ≥ 0, a numpy Generator or SeedSequence, or None, "
                f"got {seed!r}"
            )
        if self.nullspace_gradient is not None and not callable(self.nullspace_gradient):
            raise NumericIKError(
                "nullspace_gradient must be a function of q returning ∂p/∂θ (nv numbers), got "
                f"{type(self.nullspace_gradient).__name__}"
            )
        if self.accept is not None and not callable(self.accept):
            raise NumericIKError(
                "accept must be a function of q returning True for an acceptable solution, got "
                f"{type(self.accept).__name__}"
            )
        if not all(isinstance(name, str) for name in self.locked_joints):
            raise NumericIKError(
                f"locked_joints must be joint names, got {list(self.locked_joints)!r}"
            )


#: The options of a call that passes none (shared: the object is frozen).
DEFAULT_OPTIONS = NumericOptions()

_NAMES = frozenset(f.name for f in fields(NumericOptions))
# Options built from plain keyword values (never functions or generators, which may hold on to
# large objects); emptied when full.
_PLAIN = frozenset((str, int, float, bool, type(None)))
_BUILT: dict[tuple, NumericOptions] = {}
_BUILT_SIZE = 64


def numeric_options(options: NumericOptions | None, overrides: Mapping[str, Any]) -> NumericOptions:
    """``options`` (the defaults if ``None``) with the keyword ``overrides`` applied: the one
    place where keyword arguments become a validated :class:`NumericOptions`.

    Raises:
        NumericIKError: an unknown option name, or an invalid value.
    """
    if not overrides:
        return DEFAULT_OPTIONS if options is None else options
    if not _NAMES.issuperset(overrides):
        unknown = sorted(set(overrides) - _NAMES)
        raise NumericIKError(
            f"unknown numeric IK option {', '.join(map(repr, unknown))}; options: "
            f"{', '.join(f.name for f in fields(NumericOptions))}"
        )
    if options is not None:
        return replace(options, **overrides)
    # Calls in a loop pass the same few keyword sets: each is built and checked once. (1, 1.0
    # and True are equal keys of a dict: the types are part of the key.)
    values = tuple(overrides.values())
    types = tuple(map(type, values))
    if not _PLAIN.issuperset(types):
        return NumericOptions(**overrides)
    key = (tuple(overrides), values, types)
    built = _BUILT.get(key)
    if built is None:
        if len(_BUILT) >= _BUILT_SIZE:
            _BUILT.clear()
        built = _BUILT[key] = NumericOptions(**overrides)
    return built
