"""Closed-form IK of 6R arms by subproblem decomposition: every solution.

Pieper's class of 6-DOF arms (section 3.5: three joints, then a wrist whose three axes meet at a
point) and the Universal Robots family (three parallel axes, then two intersecting ones) have
inverse kinematics in closed form: the pose equations split into Paden–Kahan subproblems
(rotate a point onto another about one or two axes) that each have at most two solutions, so
these arms have at most 8 (the chapter's "multiple solutions", section 3.5 footnote 1). The compiled
library ``eaik`` (Ostermeier et al., "Automatic geometric decomposition for analytical inverse
kinematics") finds the decomposition and solves it; this module feeds it the robot's geometry
read from the Pinocchio model, so nothing here is written per robot.

The geometry (product of exponentials, world frame, base and tool transforms folded in) is read
by :mod:`kinframe.ik.subproblem_geometry`; flagged branches are screened, and finished by
Newton steps at a wrist singularity, by :mod:`kinframe.ik.subproblem_screen`.

Conventions of the results:
    * one solution per branch of the closed form: each revolute angle is wrapped to the
      2π-equivalent copy nearest the middle of its joint range (other copies that also fit the
      limits are the same posture and are not listed separately);
    * branches the backend flags as least-squares (approximate: the target is out of reach
      for that branch) are dropped, except those that reach the target position, which it
      returns at a wrist singularity with the wrist angles approximated: Newton steps finish
      them (see :class:`SubproblemSolver`); coinciding branches are merged;
    * only solutions within the joint limits are returned, nearest to ``q_ref`` first.

A solve is one backend call, the branch selection of :mod:`kinframe._accel` (wrap, limits,
merge, order: compiled when ``kinframe._native`` is built, else its NumPy twin, with the same
results) and Pinocchio FK of the best solution; flagged branches are screened by Pinocchio FK
first. ``benchmarks/analytic_ik.py`` and ``benchmarks/ik_peers.py`` measure it.
"""

from __future__ import annotations

import importlib.util
import math
from collections.abc import Callable

import numpy as np

from kinframe import _accel
from kinframe.exceptions import KinframeError, MissingExtraError
from kinframe.ik.analytic.base import NoClosedFormError
from kinframe.ik.base import IKReason, IKResult, Target
from kinframe.ik.inputs import IKInput
from kinframe.ik.subproblem_geometry import (
    ChainGeometry,
    backend_disagreement,
    chain_geometry,
    check_configurations,
)
from kinframe.ik.subproblem_screen import (
    TOL_ACCEPT,
    TOL_NEAR,
    TOL_REFINE,
    BranchScreen,
    check_pose,
)
from kinframe.robot import Robot

__all__ = [
    "TOL_ACCEPT",
    "TOL_DEDUP",
    "TOL_NEAR",
    "TOL_REFINE",
    "ChainGeometry",
    "SubproblemSolver",
    "backend_available",
    "chain_geometry",
]

#: Name of the optional dependency group that installs the compiled backend.
EXTRA = "fast-ik"
#: The ``method`` of the results.
METHOD = "subproblem"
#: Two branches whose angles differ by less than this [rad] (modulo 2π) are one solution.
TOL_DEDUP = 1e-6
#: Joint values this far [rad] outside a limit are clipped onto it, not rejected.
TOL_LIMIT = 1e-9
#: The backend's FK must agree with Pinocchio's to this [m and rad] at construction.
TOL_CONSISTENT = 1e-9
#: What a target within the arm's reach that no exact branch reaches may be.
MAYBE_SINGULAR = (
    "no exact branch found; at a singular pose (e.g. elbow straight and wrist axes aligned) "
    "try a numeric solver"
)

_F8 = np.dtype(np.float64)


def backend_available() -> bool:
    """True when the compiled ``eaik`` backend is installed (``kinframe[fast-ik]``)."""
    return importlib.util.find_spec("eaik") is not None


def _eaik_robot_class():
    """The compiled ``eaik.Robot`` class, imported on first use."""
    try:
        from eaik.pybindings import EAIK
    except ImportError as exc:
        raise MissingExtraError("eaik", EXTRA) from exc
    return EAIK.Robot


class SubproblemSolver:
    """All closed-form IK solutions of one frame of a 6R arm, by subproblem decomposition.

    The geometry is detected from the model (see :func:`chain_geometry`) and handed to the
    compiled ``eaik`` backend once; :meth:`solve` then costs one backend call plus the branch
    selection (see the module docstring). The backend's forward kinematics are checked against
    Pinocchio's when the solver is built, so a wrongly read geometry fails there, not in a
    solve.

    Verification. By default (``verify_all=False``) the branches the backend does not flag as
    least-squares are trusted: they are exact to rounding, which grows like ε / sin q5 near a
    wrist singularity (measured: ≤ 3.2e-10 m and rad on UR5 poses with |q5| in [1e-6, 1e-5],
    ≤ 3e-12 elsewhere; closer to the singularity the backend flags them). Every flagged
    branch, and with ``verify_all=True`` every branch, is screened by Pinocchio FK and
    finished by Newton steps where it may be (:mod:`kinframe.ik.subproblem_screen`). In both
    modes the best solution is measured by Pinocchio FK (the errors of the result); when it
    misses the target by more than :data:`TOL_REFINE`, the solve is redone with every branch
    checked.

    A 4×4 target is used as it is (its bottom row is not read): the FK check of the best
    solution proves it is a rigid transform, and only when that check fails, or when no
    solution is found, is it validated (finite, orthonormal rotation with determinant +1).

    A solver owns a :class:`pinocchio.Data` and buffers: use one per thread.

    Args:
        robot: the robot; joints outside the chain hold their ``q_ref`` (or neutral) value.
        frame: the frame to place (the robot's default frame if ``None``).
        verify_all: check (and refine) every branch with Pinocchio FK, not only the flagged
            ones and the best.

    Raises:
        MissingExtraError: ``eaik`` is not installed (``pip install 'kinframe[fast-ik]'``).
        FrameNotFoundError: ``frame`` is not a frame of the model.
        NoClosedFormError: the chain is not 6R, or no subproblem decomposition solves it.
    """

    #: :meth:`solve` takes a 4×4 pose array as well as a :class:`Target`, so
    #: :func:`~kinframe.ik.solve_ik` hands such targets over unconverted.
    accepts_pose_matrix = True

    def __init__(self, robot: Robot, frame: str | None = None, *, verify_all: bool = False) -> None:
        backend_class = _eaik_robot_class()
        self.robot = robot
        self.chain = robot.chain(frame)
        self.frame = self.chain.frame
        self.verify_all = verify_all
        self.geometry = g = chain_geometry(robot, self.frame)
        # eaik.Robot(H 3×n, P 3×(n+1), R6T, fixed joints, double precision): P[0], P[6] and R_6T
        # hold the fixed base and tool transforms, so it solves for world-frame poses directly
        self._backend = backend_class(g.H.T, g.P.T, g.R_6T, [], True)
        if not self._backend.has_known_decomposition():
            raise NoClosedFormError(
                robot.name,
                self.frame,
                f"no known subproblem decomposition for this geometry (eaik: "
                f"{self._backend.get_kinematic_family()})",
            )
        self.family: str = self._backend.get_kinematic_family()
        model = robot.model
        self._model = model
        self._idx_q = g.idx_q
        self._screen = BranchScreen(model, self.chain.frame_id, g.idx_q, g.idx_v)
        self._neutral = robot.neutral()  # off-chain joints at neutral, within their limits
        self._q_shape = (model.nq,)
        # A robot that is only the chain takes the backend's rows as configurations as they are.
        self._chain_only = model.nq == 6 and bool(np.all(g.idx_q == np.arange(6)))
        chain_neutral = self._neutral[g.idx_q]
        # The chain angles solutions are ordered by without a q_ref (None: all zero).
        self._neutral_ref = chain_neutral.copy() if np.any(chain_neutral) else None
        self._T = np.eye(4)  # the pose of a Target, handed to the backend (reused per call)
        self._consistency_check()
        self._select = self._selection()

    def _selection(self) -> Callable[..., tuple[list[np.ndarray], int, int]]:
        """The selection of the backend's branches (wrap, limits, merge, order):
        ``select(Q, base, ref) -> (solutions, rejected, dropped)`` of a BranchSelector."""
        lo = self._model.lowerPositionLimit[self._idx_q].copy()
        hi = self._model.upperPositionLimit[self._idx_q].copy()
        bounded = np.isfinite(lo) & np.isfinite(hi)
        centre = np.where(bounded, 0.5 * (lo + hi), 0.0)
        # The backend's angles come from atan2 (the UR family's q4, a sum, is mapped back too):
        # they lie in [−π, π], the window of a range centred at 0, and need no wrapping there
        # (checked at construction). Otherwise each angle is wrapped into [centre − π,
        # centre + π): the copy nearest the middle of its range.
        wrap = bool(np.any(np.abs(centre) > TOL_LIMIT)) or not self._angles_within_pi()
        low = centre - math.pi if wrap else np.full(6, -math.pi)
        # Only joints whose range does not hold that window need a limit check per solve.
        limited = np.flatnonzero((low < lo - TOL_LIMIT) | (low + math.tau > hi + TOL_LIMIT))
        selector = _accel.BranchSelector(
            self._model.nq,
            self._idx_q,
            low if wrap else None,
            limited,
            lo[limited],
            hi[limited],
            tol_limit=TOL_LIMIT,
            tol_dedup=TOL_DEDUP,
        )
        return selector.select

    @classmethod
    def supports(cls, robot: Robot, frame: str | None = None) -> bool:
        """True when ``frame`` of ``robot`` is moved by a 6R chain that eaik decomposes.

        Also False when the ``eaik`` backend is not installed (then no solver can be built).

        Raises:
            FrameNotFoundError: ``frame`` is not a frame of the model.
        """
        try:
            cls(robot, frame)
        except (NoClosedFormError, MissingExtraError):
            return False
        return True

    # -- solving --------------------------------------------------------------------------------
    def solve(self, target: Target | np.ndarray, q_ref: np.ndarray | None = None) -> IKResult:
        """Every IK solution of the frame for a world-frame pose ``target``.

        Args:
            target: a full pose goal: a :class:`Target` with a rotation (a 6R arm has finitely
                many solutions only for a pose), or a 4×4 homogeneous transform (world frame,
                metres; the bottom row is not read).
            q_ref: reference configuration (``nq``): solutions are sorted nearest to it first
                (Euclidean distance over the chain's joints), and joints outside the chain take
                its values. The neutral configuration if ``None``.

        Returns:
            An :class:`~kinframe.ik.base.IKResult` with up to 8 solutions (each ``nq``), best
            first, and the position [m] and orientation [rad] errors of the best one by
            Pinocchio FK. Without a solution, ``reason`` is :attr:`IKReason.OUT_OF_REACH`
            when no branch reaches the target (with a :attr:`~IKResult.detail` when the
            target lies within the arm's reach, where the backend may have failed at a
            singular pose; then the result is not :attr:`~IKResult.conclusive`), or
            :attr:`IKReason.OUTSIDE_LIMITS` when every exact branch violates a limit.
            ``details`` holds ``decomposition`` (eaik's
            kinematic class), ``backend_branches`` (branches the backend returned),
            ``refined`` and ``dropped`` (branches that got Newton steps / were not exact) and
            ``rejected`` (exact branches outside the joint limits). The solutions of one
            result may share one buffer: copy one before changing it in place if the others
            matter.

        Raises:
            NoClosedFormError: the target has no rotation.
            KinframeError: the target is not a 4×4 rigid transform (shape, finiteness,
                orthonormal rotation).
            ConfigurationError: ``q_ref`` is not a configuration of the robot.
        """
        if type(target) is np.ndarray and target.shape == (4, 4) and target.dtype == _F8:
            T = target  # validated by the FK check of the best solution
        else:
            T = self._pose(target)
        base, ref = self._start(q_ref)
        return self._finish(T, self._backend.calculate_IK(T), base, ref, self.verify_all)

    def solve_batch(
        self, poses: np.ndarray, q_ref: np.ndarray | None = None, *, workers: int = 1
    ) -> list[IKResult]:
        """:meth:`solve` for many 4×4 targets, on ``workers`` threads.

        With one worker this is :meth:`solve` per target (the backend's batched call costs
        more per target on one thread). With more, one backend call spreads the targets over
        that many threads and each answer is finished as :meth:`solve` finishes it.

        Args:
            poses: world-frame target poses, shape (N, 4, 4) [m].
            q_ref: one reference configuration (``nq``) for every target, one per target
                (N × ``nq``), or ``None`` for the neutral configuration.
            workers: threads the backend spreads the targets over (1: none).

        Returns:
            One :class:`~kinframe.ik.base.IKResult` per target, equal to :meth:`solve`'s.

        Raises:
            KinframeError: ``poses`` is not N × 4 × 4, ``q_ref`` has the wrong shape, or
                ``workers`` is not a positive integer; a target is not a rigid transform.
            ConfigurationError: a reference is not a configuration of the robot.
        """
        T = np.asarray(poses, dtype=float)
        if T.ndim != 3 or T.shape[1:] != (4, 4):
            raise KinframeError(f"solve_batch takes N×4×4 target poses, got shape {T.shape}")
        if not isinstance(workers, int) or isinstance(workers, bool) or workers < 1:
            raise KinframeError(f"workers is a positive number of threads, got {workers!r}")
        refs = self._batch_references(q_ref, len(T))
        if workers == 1:
            return [self.solve(pose, q) for pose, q in zip(T, refs, strict=True)]
        raws = self._backend.calculate_IK_batched(list(T), workers) if len(T) else []
        results = []
        for pose, raw, q in zip(T, raws, refs, strict=True):
            base, ref = self._start(q)
            results.append(self._finish(pose, raw, base, ref, self.verify_all))
        return results

    def _batch_references(self, q_ref: object, n: int) -> list[np.ndarray | None]:
        """One checked reference configuration (or ``None``) per target of a batch."""
        if q_ref is None:
            return [None] * n
        Q_ref = np.asarray(q_ref, dtype=float)
        if Q_ref.ndim != 2:
            return [self._reference(Q_ref)] * n
        if Q_ref.shape[0] != n:
            raise KinframeError(
                f"solve_batch takes one q_ref or one per target ({n}), got {Q_ref.shape[0]}"
            )
        return [self._reference(q) for q in Q_ref]

    # -- the work of one target -----------------------------------------------------------------
    def _start(self, q_ref: object) -> tuple[np.ndarray, np.ndarray | None]:
        """The configuration solutions start from, and the chain angles they are ordered by
        (``None``: all zero)."""
        if q_ref is None:
            return self._neutral, self._neutral_ref
        q = self._reference(q_ref)
        return q, (q if self._chain_only else q[self._idx_q])

    def _finish(
        self, T: np.ndarray, raw, base: np.ndarray, ref: np.ndarray | None, verify_all: bool
    ) -> IKResult:
        """The result for target ``T`` from the backend's answer ``raw``, solutions built on
        ``base`` and ordered nearest the chain angles ``ref``."""
        # eaik's answer: the branch angles (a read-only buffer: the selector copies the
        # solutions out) and one least-squares flag per branch
        Q, flagged = raw.Q, raw.is_LS.tolist()
        refined = screened_out = 0
        if verify_all or True in flagged:
            Q, refined, screened_out = self._screen.screen(Q, flagged, verify_all, base, T)
        # Wrapped into the joint windows, within the limits, merged, nearest q_ref first.
        solutions, rejected, dropped = self._select(Q, base, ref)
        details = {
            "decomposition": self.family,
            "backend_branches": len(flagged),
            "refined": refined,
            "dropped": screened_out + dropped,
            "rejected": rejected,
        }
        if not solutions:
            return self._no_solution(T, details)
        # The final check: Pinocchio FK of the best solution against the target.
        position_error, orientation_error = self._screen.fk_error(solutions[0], T)
        if not (position_error <= TOL_REFINE and orientation_error <= TOL_REFINE):
            # A trusted branch is off (rounding near a singularity) or T is no rigid transform
            # (NaN included): validate T, then check every branch.
            check_pose(T)
            if not verify_all:
                return self._finish(T, raw, base, ref, True)
        return IKResult(
            solutions,
            position_error=position_error,
            orientation_error=orientation_error,
            method=METHOD,
            details=details,
        )

    # -- inputs and failures --------------------------------------------------------------------
    def _pose(self, target: object) -> np.ndarray:
        """The 4×4 pose of a :class:`Target` or of an array-like (not yet validated)."""
        if isinstance(target, Target):
            if target.rotation is None:
                raise NoClosedFormError(
                    self.robot.name,
                    self.frame,
                    "a position-only target has infinitely many 6R solutions",
                    needs=IKInput.ROTATION,
                )
            T = self._T
            T[:3, :3] = target.rotation
            T[:3, 3] = target.position
            return T
        try:
            T = np.asarray(target, dtype=float)
        except (TypeError, ValueError) as exc:
            raise KinframeError(
                f"a pose target is a Target or a 4×4 homogeneous transform, got {target!r}"
            ) from exc
        if T.shape != (4, 4):
            raise KinframeError(
                f"a pose target is a Target or a 4×4 homogeneous transform (world frame, "
                f"metres), got shape {T.shape}"
            )
        return T

    def _reference(self, q_ref: object) -> np.ndarray:
        """``q_ref`` as a configuration: itself when it is a finite float array of size nq."""
        if _accel.finite_vector(q_ref) and q_ref.shape == self._q_shape:  # type: ignore[attr-defined]
            return q_ref  # type: ignore[return-value]
        return self.robot.check_q(q_ref)  # type: ignore[arg-type]

    def _no_solution(self, T: np.ndarray, details: dict) -> IKResult:
        """No branch survived: every exact one outside the limits, or none reaches ``T``."""
        check_pose(T)  # an invalid target is an error, not an unreachable one
        if details["rejected"]:
            return IKResult([], IKReason.OUTSIDE_LIMITS, method=METHOD, details=details)
        # Beyond the arm's reach no branch can exist; within it the backend may just have
        # missed a singular pose, where a numeric solver is worth a try (not conclusive).
        offset = T[:3, 3] - self.chain.origin
        reach = self.chain.reach
        beyond = reach is not None and math.sqrt(offset @ offset) > reach
        detail = "" if beyond else MAYBE_SINGULAR
        return IKResult(
            [], IKReason.OUT_OF_REACH, detail, method=METHOD, details=details, conclusive=beyond
        )

    # -- construction checks --------------------------------------------------------------------
    def _consistency_check(self) -> None:
        """The backend's FK must reproduce Pinocchio's: a wrong geometry fails loudly here."""
        configurations = check_configurations(self._neutral, self._idx_q)
        worst = backend_disagreement(self._backend, self.robot, self.frame, configurations)
        if worst > TOL_CONSISTENT:
            raise NoClosedFormError(
                self.robot.name,
                self.frame,
                f"the subproblem backend's forward kinematics disagree with Pinocchio's by "
                f"{worst:.3g} (report this geometry as a kinframe bug)",
            )

    def _angles_within_pi(self) -> bool:
        """True when the backend returns its angles in [−π, π] (so they need no wrapping)."""
        bound = math.pi + 1e-12
        for q in check_configurations(self._neutral, self._idx_q):
            Q = self._backend.calculate_IK(self.robot.fk(q, self.frame)).Q
            if len(Q) and float(np.max(np.abs(Q))) > bound:
                return False
        return True

    def __repr__(self) -> str:
        return f"SubproblemSolver({self.robot.name!r}, frame={self.frame!r}, {self.family})"
