"""Where the attempts of a search start: the caller's guess, seeds near the goal, restarts.

After the caller's guess (if any) come the three configurations of a seed library (256
configurations drawn once per solver, with their frame poses) whose poses are nearest to the
goal, then the middle of the joint ranges, then random configurations drawn alternately from
the whole ranges and from their central half, until the restarts (or the time budget) run out.
The first attempt from a caller's guess gets only two iterations to halve its error (a good
warm start does, a guess in another basin is dropped at once); later attempts get longer and
longer windows, so slow but sure descents are not cut off for ever (:func:`patience`).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
import pinocchio as pin

from kinframe._accel import finite_vector
from kinframe.ik.numeric.descent import STALL_WINDOW
from kinframe.ik.numeric.limits import Limits
from kinframe.ik.numeric.options import Seed
from kinframe.ik.numeric.task import FrameKinematics, Goal
from kinframe.robot import Robot

__all__ = ["Held", "Seeding", "Starts", "child_seeds", "patience"]

# Restarts drawn from the middle of the ranges: this fraction of every range, centred.
_CENTRAL_FRACTION = 0.5
# The seed library: _SEEDS configurations drawn once from a fixed seed; the _SEED_RESTARTS
# nearest to a goal start the attempts after the guess. Rotation weight in m² (3 − tr(RᵀR)
# is 1 − cos θ of the angle θ between the orientations, times 2).
_SEEDS = 256
_SEED_RESTARTS = 3
_SEED_ROTATION_WEIGHT = 0.1
_SEED_LIBRARY_SEED = 0
# The window doubles every _PATIENCE_EVERY attempts; the first attempt from a caller's guess
# has a window of _FIRST_WINDOW.
_PATIENCE_EVERY = 4
_FIRST_WINDOW = 2


class Held(NamedTuple):
    """Joints a search holds at their value in the guess: ``q`` and ``v`` indices, and
    whether the caller chose some (then the seed library, drawn with every joint free, is
    not used)."""

    q: np.ndarray
    v: np.ndarray
    by_caller: bool


def patience(attempt: int, warm: bool) -> int:
    """Stall window of an attempt: short at first, doubled every few attempts.

    The first attempt, from the caller's guess, must halve ‖e‖² within _FIRST_WINDOW
    iterations: a warm start near a solution converges quadratically and passes easily, while
    a guess in another basin is dropped at once for the seed nearest to the goal, from where
    most descents converge (on a Panda about four in five, against one in two from a random
    guess). Most descents that converge do so fast, so later attempts are cut short too; a
    target whose descents are slow (near a singularity, sliding along a limit) still gets
    attempts long enough for it.
    """
    if attempt == 0 and warm:
        return _FIRST_WINDOW
    return STALL_WINDOW << min(attempt // _PATIENCE_EVERY, 8)


def child_seeds(seed: Seed, n: int) -> list[np.random.SeedSequence]:
    """One independent seed per goal of a batch: the children of ``SeedSequence(seed)``."""
    if isinstance(seed, np.random.SeedSequence):
        return seed.spawn(n)
    if isinstance(seed, np.random.Generator):
        seed = int(seed.integers(2**63))
    return np.random.SeedSequence(seed).spawn(n)


class Seeding:
    """The starting configurations of one solver: the middle of the ranges, random starts
    within the limits, and the seed library (built on first use).

    Args:
        robot: the model.
        limits: its joint limits.
        kinematics: the frame's kinematics (the library's poses).
    """

    def __init__(self, robot: Robot, limits: Limits, kinematics: FrameKinematics) -> None:
        self._robot = robot
        self._limits = limits
        self._kinematics = kinematics
        self._shape = (robot.model.nq,)
        lo, hi, bounded = limits.lower, limits.upper, limits.bounded
        q = robot.neutral()
        q[bounded] = 0.5 * (lo[bounded] + hi[bounded])
        self.centre = limits.into_limits(pin.normalize(robot.model, q))
        half = np.zeros(robot.model.nq)
        half[bounded] = 0.5 * (hi[bounded] - lo[bounded])
        self._central_low = np.where(bounded, self.centre - _CENTRAL_FRACTION * half, 0.0)
        self._central_span = 2.0 * _CENTRAL_FRACTION * half
        self._library: tuple[np.ndarray, ...] | None = None

    def initial_guess(self, q0: np.ndarray | None) -> np.ndarray:
        """``q0`` within the limits (the middle of the ranges without one)."""
        if q0 is None:
            return self.centre.copy()
        if not (
            finite_vector(q0)  # a float64 vector, no NaN, no ±inf
            and q0.shape == self._shape
            and self._limits.vector_space  # else unit pairs and quaternions need checking too
        ):
            q0 = self._robot.check_q(q0)
        return self._limits.into_limits(q0.copy())

    def random_start(self, rng: np.random.Generator, central: bool) -> np.ndarray:
        """A random configuration within the limits; ``central``: bounded joints from the
        central half of their range (far from the limits, where most descents converge)."""
        q = self._robot.random_configuration(rng)
        if central:
            b = self._limits.bounded
            q[b] = self._central_low[b] + self._central_span[b] * rng.random(int(b.sum()))
        return q

    def library(self, pose: bool) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Seed configurations, and the terms of their distance to a goal (see
        :meth:`Starts.nearest`).

        _SEEDS configurations, alternately central and over the whole ranges, from a fixed
        seed: the nearest to a goal is a far better start than an arbitrary one (same side of
        the workspace, similar orientation), at the price of one FK per seed, once.
        """
        if self._library is None:
            rng = np.random.default_rng(_SEED_LIBRARY_SEED)
            configurations = np.array(
                [self.random_start(rng, central=i % 2 == 0) for i in range(_SEEDS)]
            )
            positions = np.empty((_SEEDS, 3))
            rotations = np.empty((_SEEDS, 3, 3))
            for i, q in enumerate(configurations):
                M = self._kinematics.placement(q)
                positions[i], rotations[i] = M.translation, M.rotation
            offsets = np.einsum("ki,ki->k", positions, positions)
            w = _SEED_ROTATION_WEIGHT
            self._library = (
                configurations,
                offsets,
                2.0 * positions,
                np.hstack((2.0 * positions, w * rotations.reshape(_SEEDS, 9))),
            )
        configurations, offsets, position_features, pose_features = self._library
        return configurations, offsets, pose_features if pose else position_features


class _LazyRandom:
    """``np.random.default_rng(seed)``, built on first use (most solves never restart)."""

    __slots__ = ("_generator", "_seed")

    def __init__(self, seed: Seed) -> None:
        self._seed = seed
        self._generator: np.random.Generator | None = None

    def get(self) -> np.random.Generator:
        if self._generator is None:
            self._generator = np.random.default_rng(self._seed)
        return self._generator


class Starts:
    """The configurations the successive attempts of one search start from.

    First the caller's guess (if any); then, unless the caller holds joints, the
    _SEED_RESTARTS seeds of the library nearest to the goal (pose distance ‖Δp‖² +
    _SEED_ROTATION_WEIGHT·(3 − tr(RᵀR_goal)), position only for a position goal); then the
    middle of the ranges; then random configurations, alternately over the whole ranges and
    from the central half of every range (central starts converge more often, but a goal
    whose solutions all lie near a limit needs the whole ranges). Held joints keep their
    value in the guess.

    Raises:
        ConfigurationError: ``q0`` is not a configuration of the robot.
    """

    __slots__ = ("_fixed", "_goal", "_guess", "_held", "_random", "_scores", "_seeding", "warm")

    def __init__(
        self, seeding: Seeding, q0: np.ndarray | None, goal: Goal, seed: Seed, held: Held
    ) -> None:
        self._seeding = seeding
        self._guess = seeding.initial_guess(q0)
        #: Whether the first attempt starts from the caller's guess.
        self.warm = q0 is not None
        self._goal = goal
        self._held = held.q
        self._random = _LazyRandom(seed)
        self._scores: np.ndarray | None = None  # distance to the goal, per seed, up to a constant
        # The library's poses assume every joint free: unusable when the caller holds some (a
        # joint off the frame's chain changes no pose, so holding those keeps it valid).
        seeds = 0 if held.by_caller else _SEED_RESTARTS
        # Attempts before the random ones: guess, seeds, middle.
        self._fixed = self.warm + seeds + 1

    def __call__(self, attempt: int) -> np.ndarray:
        k = attempt - self.warm
        if k < 0:
            return self._guess
        seeds = self._fixed - 1 - self.warm
        if k < seeds:
            q = self.nearest(k)
        elif k == seeds:
            q = self._seeding.centre.copy()
        else:
            restart = attempt - self._fixed
            q = self._seeding.random_start(self._random.get(), central=restart % 2 == 1)
        if self._held.size:
            q[self._held] = self._guess[self._held]
        return q

    def nearest(self, k: int) -> np.ndarray:
        """The k-th nearest seed to the goal (k = 0 the nearest)."""
        configurations, offsets, features = self._seeding.library(self._goal.pose)
        if self._scores is None:
            # ‖p_i − p‖² + w(3 − tr(R_iᵀR)) = c_i − G_i·[p, vec R] + (the same for every i),
            # with c_i = ‖p_i‖² and G_i = [2p_i, w·vec R_i]: one matrix-vector product.
            M = self._goal.placement
            if self._goal.pose:
                goal = np.concatenate((M.translation, M.rotation.ravel()))
            else:
                goal = M.translation
            self._scores = offsets - features.dot(goal)
        scores = self._scores
        if k == 0:
            return configurations[int(scores.argmin())].copy()
        return configurations[int(np.argsort(scores)[k])].copy()
