"""Closed-form IK of 6R arms by subproblem decomposition: every solution, in microseconds.

Pieper's class of 6-DOF arms (section 3.5: three joints, then a wrist whose three axes meet at a
point) and the Universal Robots family (three parallel axes, then two intersecting ones) have
inverse kinematics in closed form: the pose equations split into Paden–Kahan subproblems
(rotate a point onto another about one or two axes) that each have at most two solutions, so
these arms have at most 8 (the chapter's "multiple solutions", section 3.5 footnote 1). The compiled
library ``eaik`` (Ostermeier et al., "Automatic geometric decomposition for analytical inverse
kinematics") finds the decomposition and solves it; this module feeds it the robot's geometry
read from the Pinocchio model, so nothing here is written per robot.

Geometry (product of exponentials, all vectors in the world frame at q = 0):
    h_i   the axis of joint i (unit vector),
    p_0   world origin → a point on axis 1 (the fixed transform base → first joint),
    p_i   point on axis i → point on axis i+1 (i = 1..5),
    p_6   point on axis 6 → the target frame's origin (last joint → tool frame),
    R_6T  the target frame's orientation at q = 0,
so that T(q) = [R(h_1,q_1)…R(h_6,q_6) R_6T, p_0 + R(h_1,q_1) p_1 + … + R(h_1,q_1)…R(h_6,q_6) p_6].
The fixed base and tool transforms are folded into p_0, p_6 and R_6T once, so the backend takes
the world-frame target pose as it is.

Conventions of the results:
    * one solution per branch of the closed form: each revolute angle is wrapped to the
      2π-equivalent copy nearest the middle of its joint range (other copies that also fit the
      limits are the same posture and are not listed separately);
    * branches the backend flags as least-squares (approximate: the target is out of reach
      for that branch) are dropped, except those that reach the target position, which it
      returns at a wrist singularity with the wrist angles approximated: Newton steps finish
      them (see :class:`SubproblemSolver`); coinciding branches are merged;
    * only solutions within the joint limits are returned, nearest to ``q_ref`` first.

Speed: the usual solve (a 4×4 target, no branch that needs Newton steps) is one compiled
call, :class:`kinframe._native.ClosedFormPath`: the backend (about 4 µs for a UR5), Pinocchio
FK of each flagged branch, the selection of the solutions (wrap, limits, merge, order) and
Pinocchio FK of the best one, about 7 µs in all. Every other case (``verify_all``, a
:class:`Target` or list, Newton steps, no solution, a best branch that misses) takes the general
path, :meth:`SubproblemSolver._finish`, which gives the same results (tested).
``benchmarks/ik_peers.py`` measures it against the compiled peers (benchmarks/README.md).
"""

from __future__ import annotations

import importlib.util
import math
from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from kinframe._native import BranchSelector, ClosedFormPath, pose_error
from kinframe._native import finite_vector as _finite_vector
from kinframe.exceptions import KinframeError, MissingExtraError
from kinframe.ik.analytic.base import NoClosedFormError
from kinframe.ik.base import IKResult, Target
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
#: A solution whose pose error exceeds this [m and rad] gets Newton steps.
TOL_REFINE = 1e-10
#: After refinement, a solution whose pose error still exceeds this [m and rad] is dropped.
TOL_ACCEPT = 1e-9
#: A least-squares branch within this position error [m] is refined (the backend flags exact
#: solutions at singular poses, and approximates the wrist angles at a wrist singularity);
#: farther ones are dropped.
TOL_NEAR = 1e-6
#: Two branches whose angles differ by less than this [rad] (modulo 2π) are one solution.
TOL_DEDUP = 1e-6
#: Joint values this far [rad] outside a limit are clipped onto it, not rejected.
TOL_LIMIT = 1e-9
#: Newton steps at most per solution that needs refinement.
NEWTON_STEPS = 6
#: The backend's FK must agree with Pinocchio's to this [m and rad] at construction.
TOL_CONSISTENT = 1e-9
#: A target rotation R must satisfy |RᵀR − I| ≤ this (the tolerance of :class:`Target`).
TOL_ORTHONORMAL = 1e-6

_TWO_PI = 2.0 * math.pi
_forward_kinematics = pin.forwardKinematics
_update_frame_placement = pin.updateFramePlacement
# Joint models that turn about one fixed axis with one configuration entry. Continuous joints
# (nq = 2, cos/sin) and helical or prismatic joints are outside the 6R closed forms.
_REVOLUTE = ("JointModelRX", "JointModelRY", "JointModelRZ", "JointModelRevoluteUnaligned")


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


@dataclass(frozen=True)
class ChainGeometry:
    """The product-of-exponentials geometry of a 6R chain at q = 0, in the world frame.

    Attributes:
        joints: Pinocchio joint ids of the chain, base to tip.
        idx_q: configuration indices of those joints.
        idx_v: velocity indices (Jacobian columns) of those joints.
        H: joint axes (6×3, unit vectors).
        P: offsets (7×3) [m]: world origin → axis 1, axis i → axis i+1, axis 6 → frame.
        R_6T: orientation of the target frame at q = 0 (3×3).
    """

    joints: tuple[int, ...]
    idx_q: np.ndarray
    idx_v: np.ndarray
    H: np.ndarray
    P: np.ndarray
    R_6T: np.ndarray


def chain_geometry(robot: Robot, frame: str | None = None) -> ChainGeometry:
    """Read the joint axes and offsets of the chain that moves ``frame``, at q = 0.

    The axes are the angular parts of the joints' world Jacobian columns and the points on
    them are the joint origins (``oMi`` at the neutral configuration); the world → first joint
    and last joint → ``frame`` transforms are folded into ``P[0]``, ``P[6]`` and ``R_6T``.

    Raises:
        FrameNotFoundError: ``frame`` is not a frame of the model.
        NoClosedFormError: the chain is not six 1-DOF revolute joints.
    """
    frame = robot.default_frame if frame is None else frame
    fid = robot.frame_id(frame)
    model = robot.model
    parent = model.frames[fid].parentJoint
    joints = tuple(j for j in model.supports[parent] if j != 0)
    if len(joints) != 6:
        raise NoClosedFormError(
            robot.name,
            frame,
            f"subproblem decomposition needs a chain of 6 revolute joints, this chain has "
            f"{len(joints)}",
        )
    for j in joints:
        kind = model.joints[j].shortname()
        if kind not in _REVOLUTE:
            raise NoClosedFormError(
                robot.name,
                frame,
                f"joint {model.names[j]!r} is {kind.removeprefix('JointModel')}, "
                f"subproblem decomposition needs 1-DOF revolute joints",
            )
    data = model.createData()
    q0 = pin.neutral(model)
    pin.computeJointJacobians(model, data, q0)
    M = pin.updateFramePlacement(model, data, fid)
    J = data.J  # world-frame spatial columns [v; ω]; ω is the joint axis in the world
    idx_q = np.array([model.joints[j].idx_q for j in joints])
    idx_v = np.array([model.joints[j].idx_v for j in joints])
    H = np.array([J[3:, v] / np.linalg.norm(J[3:, v]) for v in idx_v])
    points = np.array([data.oMi[j].translation for j in joints])
    P = np.vstack([points[0], np.diff(points, axis=0), M.translation - points[-1]])
    return ChainGeometry(joints, idx_q, idx_v, H, P, M.rotation.copy())


class SubproblemSolver:
    """All closed-form IK solutions of one frame of a 6R arm, by subproblem decomposition.

    The geometry is detected from the model (see :func:`chain_geometry`) and handed to the
    compiled ``eaik`` backend once; :meth:`solve` then costs one backend call plus a compiled
    post-processing (``kinframe._native``, see the module docstring). The backend's forward
    kinematics are checked against Pinocchio's when the solver is built, so a wrongly read
    geometry fails there, not in a solve.

    Verification. The backend flags a branch as least-squares when one of its subproblems had
    no exact solution. By default (``verify_all=False``) the branches it does not flag are
    trusted: they are exact to rounding, which grows like ε / sin q5 near a wrist singularity
    (measured: ≤ 3.2e-10 m and rad on UR5 poses with |q5| in [1e-6, 1e-5], ≤ 3e-12 elsewhere;
    closer to the singularity the backend flags them). Every flagged branch, and with
    ``verify_all=True`` every branch, is checked by Pinocchio FK: an exact one (pose error
    ≤ :data:`TOL_REFINE` in m and rad) is kept, even if flagged (the backend flags exact
    solutions at singular poses, e.g. a straight elbow); an inexact one within
    :data:`TOL_NEAR` of the target position (the backend's answer at a wrist singularity,
    wrist angles approximated), or an inexact unflagged one, gets up to :data:`NEWTON_STEPS`
    Gauss–Newton steps Δq = J⁺ log6(T(q)⁻¹ T_target) and is kept if it then reaches
    :data:`TOL_ACCEPT`; other flagged branches are dropped. In both modes the best solution is
    measured by Pinocchio FK (the errors of the result); when it misses the target by more
    than :data:`TOL_REFINE`, the solve is redone with every branch checked.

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
        self.frame = robot.default_frame if frame is None else frame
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
        self._data = model.createData()
        self._fid = robot.frame_id(self.frame)
        self._idx_q = g.idx_q
        self._idx_v = g.idx_v
        self._neutral = robot.neutral()  # off-chain joints at neutral, within their limits
        self._q_shape = (model.nq,)
        # A robot that is only the chain takes the backend's rows as configurations as they are.
        self._chain_only = model.nq == 6 and bool(np.all(g.idx_q == np.arange(6)))
        self._chain_neutral = self._neutral[g.idx_q].copy()
        self._neutral_is_zero = not np.any(self._chain_neutral)
        self._T = np.eye(4)  # the pose of a Target, handed to the backend (reused per call)
        # |p − p_axis1| ≤ Σ|p_i| (i = 1..6) bounds the reach of the frame origin.
        self._first_axis_point = g.P[0].copy()
        self._span = float(np.sum(np.linalg.norm(g.P[1:], axis=1)))
        self._consistency_check()
        lo = model.lowerPositionLimit[g.idx_q].copy()
        hi = model.upperPositionLimit[g.idx_q].copy()
        bounded = np.isfinite(lo) & np.isfinite(hi)
        centre = np.where(bounded, 0.5 * (lo + hi), 0.0)
        # The backend's angles come from atan2 (the UR family's q4, a sum, is mapped back too):
        # they lie in [−π, π], the window of a range centred at 0, and need no wrapping there
        # (checked at construction). Otherwise each angle is wrapped into [centre − π,
        # centre + π): the copy nearest the middle of its range.
        self._wrap = bool(np.any(np.abs(centre) > TOL_LIMIT)) or not self._angles_within_pi()
        window_low = centre - math.pi
        low = window_low if self._wrap else np.full(6, -math.pi)
        # Only joints whose range does not hold that window need a limit check per solve.
        limited = np.flatnonzero((low < lo - TOL_LIMIT) | (low + _TWO_PI > hi + TOL_LIMIT))
        # The compiled post-processing of the backend's branches (wrap, limits, merge, order).
        selector = BranchSelector(
            model.nq,
            g.idx_q,
            window_low if self._wrap else None,
            limited,
            lo[limited],
            hi[limited],
            tol_limit=TOL_LIMIT,
            tol_dedup=TOL_DEDUP,
        )
        self._select = selector.select
        # None: the reference is all zero (the selector's fast case).
        self._chain_neutral_ref = None if self._neutral_is_zero else self._chain_neutral
        # The usual case of a solve (nothing flagged, the best branch exact) in one compiled
        # call: backend, selection, Pinocchio FK check, result. It hands every other case to
        # _solve_general, so verify_all solvers go there directly.
        self._fast_finish = self._fast_solve = None
        if not verify_all:
            path = ClosedFormPath(
                selector,
                check=(
                    _forward_kinematics,
                    _update_frame_placement,
                    model,
                    self._data,
                    self._fid,
                    TOL_REFINE,
                    TOL_NEAR,
                ),
                result=(IKResult, "subproblem", self._details_template()),
                backend=self._backend.calculate_IK,
                fallback=self._solve_general,
                neutral=self._neutral,
                neutral_ref=self._chain_neutral_ref,
            )
            self._fast_finish, self._fast_solve = path.finish, path.solve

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
            Pinocchio FK; ``reason`` ``"out of reach"`` when no branch reaches the target
            (with a detail after a colon when the target lies within the arm's span, where
            the backend may have failed at a singular pose; then ``details["retry_numeric"]``
            is True), ``"outside joint limits"`` when every exact branch violates a limit.
            ``details`` holds ``decomposition`` (eaik's kinematic class), ``branches``
            (branches the backend returned), ``refined`` and ``dropped`` (branches that got
            Newton steps / were not exact) and ``rejected`` (exact branches outside the joint
            limits). The solutions of one result may share one buffer: copy one before
            changing it in place if the others matter.

        Raises:
            NoClosedFormError: the target has no rotation.
            KinframeError: the target is not a 4×4 rigid transform (shape, finiteness,
                orthonormal rotation).
            ConfigurationError: ``q_ref`` is not a configuration of the robot.
        """
        if self._fast_solve is not None:
            return self._fast_solve(target, q_ref)
        return self._solve_general(target, q_ref, None)

    def _solve_general(self, target: Target | np.ndarray, q_ref: object, raw: object) -> IKResult:
        """:meth:`solve` for every case: ``raw`` is the backend's answer when the compiled
        path already has it (it hands over whatever needs this path), else ``None``."""
        if type(target) is np.ndarray and target.shape == (4, 4) and target.dtype == np.float64:
            T = target  # validated by the FK check of the best solution
        else:
            T = self._pose(target)
        base, chain_ref = self._bases(None if q_ref is None else self._reference(q_ref))
        if raw is None:
            return self._answer(T, self._backend.calculate_IK(T), base, chain_ref)
        return self._finish(T, raw, base, chain_ref, self.verify_all)  # the compiled path declined

    def solve_batch(
        self, poses: np.ndarray, q_ref: np.ndarray | None = None, *, workers: int = 1
    ) -> list[IKResult]:
        """:meth:`solve` for many 4×4 targets, on ``workers`` threads.

        With one worker this is :meth:`solve` per target (the compiled path; the backend's
        batched call costs more per target on one thread). With more, one backend call
        spreads the targets over that many threads and each answer is finished as
        :meth:`solve` finishes it.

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
        n = len(T)
        if q_ref is None:
            rows = None
        else:
            Q_ref = np.asarray(q_ref, dtype=float)
            if Q_ref.ndim == 2 and Q_ref.shape[0] != n:
                raise KinframeError(
                    f"solve_batch takes one q_ref or one per target ({n}), got {Q_ref.shape[0]}"
                )
            if Q_ref.ndim == 2:
                rows = [self._reference(q) for q in Q_ref]
            else:
                rows = [self._reference(Q_ref)] * n
        if workers == 1:
            solve = self.solve
            if rows is None:
                return [solve(pose) for pose in T]
            return [solve(pose, q) for pose, q in zip(T, rows, strict=True)]
        refs = [self._bases(None)] * n if rows is None else [self._bases(q) for q in rows]
        raws = self._backend.calculate_IK_batched(list(T), workers) if n else []
        return [
            self._answer(pose, raw, base, chain_ref)
            for pose, raw, (base, chain_ref) in zip(T, raws, refs, strict=True)
        ]

    # -- the work of one target -----------------------------------------------------------------
    def _bases(self, q: np.ndarray | None) -> tuple[np.ndarray, np.ndarray | None]:
        """The configuration solutions start from and its chain angles (``None``: neutral)."""
        if q is None:
            return self._neutral, None
        return q, (q if self._chain_only else q[self._idx_q])

    def _answer(
        self, T: np.ndarray, raw, base: np.ndarray, chain_ref: np.ndarray | None
    ) -> IKResult:
        """The result for one backend answer: the compiled finish when it takes the case,
        else :meth:`_finish`."""
        if self._fast_finish is not None:
            ref = self._chain_neutral_ref if chain_ref is None else chain_ref
            result = self._fast_finish(raw.Q, raw.is_LS, T, base, ref)
            if result is not None:
                return result
        return self._finish(T, raw, base, chain_ref, self.verify_all)

    def _details_template(self) -> dict:
        return {
            "decomposition": self.family,
            "backend_branches": 0,
            "refined": 0,
            "dropped": 0,
            "rejected": 0,
        }

    def _finish(
        self, T: np.ndarray, raw, base: np.ndarray, chain_ref: np.ndarray | None, verify_all: bool
    ) -> IKResult:
        """The result for target ``T`` from the backend's branches ``raw``: the general path.

        ``chain_ref`` is the reference over the chain's joints (``None``: the neutral one).
        The usual case (no branch flagged, the best one exact) is done in one compiled call,
        ``ClosedFormPath``, before this is reached, and gives the same result (tested).
        """
        Q = raw.Q  # the backend's read-only buffer: the selector copies the solutions out
        flags = raw.is_LS.tolist()
        details = self._details_template()
        details["backend_branches"] = len(flags)
        if verify_all:
            Q = self._screen(Q, range(len(flags)), flags, base, T, details)
        elif True in flags:
            Q = self._screen(Q, [k for k in range(len(flags)) if flags[k]], flags, base, T, details)
        # Wrapped into the joint windows, within the limits, merged, nearest q_ref first.
        solutions, rejected, dropped = self._select(
            Q, base, self._chain_neutral_ref if chain_ref is None else chain_ref
        )
        if not solutions:
            if rejected:
                details["rejected"] = rejected
                return self._no_solution(T, "outside joint limits", details)
            return self._no_solution(T, self._unreached(T), details)
        if rejected or dropped:
            details["rejected"] = rejected
            details["dropped"] += dropped
        # The final check: Pinocchio FK of the best solution against the target.
        _forward_kinematics(self._model, self._data, solutions[0])
        M = _update_frame_placement(self._model, self._data, self._fid)
        position_error, orientation_error = pose_error(M.homogeneous, T)
        if not (position_error <= TOL_REFINE and orientation_error <= TOL_REFINE):
            # A trusted branch is off (rounding near a singularity) or T is no rigid transform
            # (NaN included): validate T, then check every branch.
            self._check_pose(T)
            if not verify_all:
                return self._finish(T, raw, base, chain_ref, True)
        return IKResult(
            solutions, None, position_error, orientation_error, 0, "subproblem", details
        )

    def _screen(
        self,
        Q: np.ndarray,
        rows: Iterable[int],
        flags: list[bool],
        base: np.ndarray,
        T: np.ndarray,
        details: dict,
    ) -> np.ndarray:
        """``Q`` without the listed rows that miss ``T`` by Pinocchio FK; Newton steps first
        for those that may be finished (see the class docstring). ``Q`` itself is not changed
        (it may be the backend's read-only buffer)."""
        model, data, fid, idx_q = self._model, self._data, self._fid, self._idx_q
        chain_only = self._chain_only
        q = base.copy()
        drop = []
        refined = {}
        M_target = None
        for k in rows:
            if chain_only:
                q = Q[k]
            else:
                q[idx_q] = Q[k]
            _forward_kinematics(model, data, q)
            position_error, orientation_error = pose_error(
                _update_frame_placement(model, data, fid).homogeneous, T
            )
            if position_error <= TOL_REFINE and orientation_error <= TOL_REFINE:
                continue  # exact (NaN is not)
            # A least-squares branch is dropped (the target is out of that branch's reach)
            # unless it reaches the target position: then it is the backend's answer at a
            # wrist singularity (aligned wrist axes, a continuum of wrist angles), which
            # Newton steps finish in orientation.
            if flags[k] and not position_error <= TOL_NEAR:
                drop.append(k)
                continue
            if M_target is None:
                self._check_pose(T)  # Newton steps need a rigid target
                M_target = pin.SE3(T[:3, :3].copy(), T[:3, 3].copy())
            values, error = self._newton(Q[k], base, M_target)
            details["refined"] += 1
            if error <= TOL_ACCEPT:
                refined[k] = values
            else:
                drop.append(k)
        if not drop and not refined:
            return Q
        details["dropped"] += len(drop)
        Q = np.array(Q)  # a writable copy
        for k, values in refined.items():
            Q[k] = values
        return Q[[k for k in range(len(Q)) if k not in drop]] if drop else Q

    def _newton(
        self, values: np.ndarray, base: np.ndarray, M_target: pin.SE3
    ) -> tuple[np.ndarray, float]:
        """Gauss–Newton on e = log6(T(q)⁻¹ T_target): Δq = J⁺ e, J = Jlog6 · J_local.

        Returns the refined chain angles and the larger of the final position [m] and
        rotation [rad] errors.
        """
        model, data, fid, idx_q = self._model, self._data, self._fid, self._idx_q
        q = base.copy()
        q[idx_q] = values
        error = math.inf
        for step in range(NEWTON_STEPS + 1):
            pin.computeJointJacobians(model, data, q)
            iMd = pin.updateFramePlacement(model, data, fid).actInv(M_target)
            e = pin.log6(iMd).vector
            error = max(float(np.linalg.norm(e[:3])), float(np.linalg.norm(e[3:])))
            if error <= TOL_REFINE or step == NEWTON_STEPS:
                break
            J = pin.Jlog6(iMd.inverse()) @ pin.getFrameJacobian(model, data, fid, pin.LOCAL)
            q[idx_q] += np.linalg.lstsq(J[:, self._idx_v], e, rcond=None)[0]
        return q[idx_q], error

    # -- inputs and failures --------------------------------------------------------------------
    def _pose(self, target: object) -> np.ndarray:
        """The 4×4 pose of a :class:`Target` or of an array-like (not yet validated)."""
        if isinstance(target, Target):
            if target.rotation is None:
                raise NoClosedFormError(
                    self.robot.name,
                    self.frame,
                    "a position-only target has infinitely many 6R solutions; give a rotation",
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
        if (
            _finite_vector(q_ref)  # a float64 vector, no NaN, no ±inf
            and q_ref.shape == self._q_shape
        ):
            return q_ref
        return self.robot.check_q(q_ref)

    @staticmethod
    def _check_pose(T: np.ndarray) -> None:
        """Raise :class:`KinframeError` unless ``T`` is finite with a proper rotation."""
        top = T[:3]
        if not np.all(np.isfinite(top)):
            raise KinframeError(f"a target pose must be finite, got {top.tolist()}")
        R = top[:, :3]
        if np.max(np.abs(R.T @ R - np.eye(3))) > TOL_ORTHONORMAL or np.linalg.det(R) < 0.0:
            raise KinframeError(
                "a target rotation must be a 3×3 orthonormal matrix with determinant +1, got "
                f"{R.tolist()}"
            )

    def _no_solution(self, T: np.ndarray, reason: str, details: dict) -> IKResult:
        self._check_pose(T)  # an invalid target is an error, not an unreachable one
        if reason.startswith("out of reach"):
            # Within the arm's span the backend may just have missed a singular pose: tell
            # solve_ik that a numeric solver is worth a try.
            details["retry_numeric"] = reason != "out of reach"
        return IKResult([], reason, method="subproblem", details=details)

    def _unreached(self, T: np.ndarray) -> str:
        """The reason for a target no exact branch reaches: beyond the arm's span, or maybe
        a singular pose at which the backend returns only approximate branches."""
        d = T[:3, 3] - self._first_axis_point
        if math.sqrt(d @ d) > self._span:
            return "out of reach"
        return (
            "out of reach: no exact branch found; at a singular pose (e.g. elbow straight "
            "and wrist axes aligned) try a numeric solver"
        )

    # -- construction checks --------------------------------------------------------------------
    def _consistency_check(self) -> None:
        """The backend's FK must reproduce Pinocchio's: a wrong geometry fails loudly here."""
        worst = 0.0
        for q in self._check_configurations():
            T_pin = self.robot.fk(q, self.frame)
            T_backend = np.asarray(self._backend.fwdkin(q[self._idx_q]))
            worst = max(worst, float(np.max(np.abs(T_pin - T_backend))))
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
        for q in self._check_configurations():
            Q = self._backend.calculate_IK(self.robot.fk(q, self.frame)).Q
            if len(Q) and float(np.max(np.abs(Q))) > bound:
                return False
        return True

    def _check_configurations(self) -> list[np.ndarray]:
        """Fixed random configurations (construction stays deterministic)."""
        rng = np.random.default_rng(0)
        out = []
        for _ in range(8):
            q = self._neutral.copy()
            q[self._idx_q] = rng.uniform(-math.pi, math.pi, 6)
            out.append(q)
        return out

    def __repr__(self) -> str:
        return f"SubproblemSolver({self.robot.name!r}, frame={self.frame!r}, {self.family})"
