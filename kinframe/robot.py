"""A robot model: a URDF loaded into Pinocchio, with named frames, limits and Jacobians.

Pinocchio computes every pose and Jacobian; :class:`Robot` adds names, validation with clear
errors, the chapter's planar task Jacobians, and loading by bundled name, URDF path or
example-robot-data name (:func:`load_robot`).

Conventions:
    * ``q`` is Pinocchio's configuration vector (``nq`` entries, radians for revolute joints,
      metres for prismatic ones, (cos θ, sin θ) for continuous joints, position + unit quaternion
      for a floating base). **Joint values** are what a person gives instead: one value per
      degree of freedom of each independent joint, named by :attr:`Robot.value_names`, in the
      joint's own units (see :mod:`kinframe.joints`). :meth:`Robot.q_from_values` and
      :meth:`Robot.values_from_q` convert; where the two sizes differ, every method that takes
      ``q`` also accepts joint values.
    * Mimic joints follow their leader (Pinocchio builds them as mimic joints); they have no
      value and no Jacobian column of their own.
    * The base is fixed unless the robot is loaded with ``floating_base=True`` (by name and by
      path alike).
    * Poses are 4×4 homogeneous transforms of a frame in the world frame (``T_world_frame``).
    * 6×nv Jacobians have linear rows first, then angular. ``reference`` is ``"world_aligned"``
      (default: velocity of the frame origin, axes of the world), ``"local"`` (frame axes) or
      ``"world"`` (spatial velocity at the world origin).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pinocchio as pin

from kinframe._accel import finite_vector as _finite_vector
from kinframe.chain import Chain
from kinframe.exceptions import (
    ConfigurationError,
    FrameNotFoundError,
    KinframeError,
    RobotNotFoundError,
)
from kinframe.joints import Joint, JointSpace
from kinframe.registry import (
    BUNDLED,
    EXAMPLE_ROBOT_DATA_FRAMES,
    EXAMPLE_ROBOT_DATA_KEEP,
    RobotSpec,
    bundled_names,
    example_robot_data_names,
    example_robot_data_unloadable,
    example_robot_data_urdf,
    urdf_dir,
)
from kinframe.urdf import build_model

__all__ = ["REFERENCES", "TASKS", "Robot", "load_robot"]

REFERENCES = {
    "world_aligned": pin.LOCAL_WORLD_ALIGNED,
    "local": pin.LOCAL,
    "world": pin.WORLD,
}

#: Task spaces for :meth:`Robot.task_jacobian`: the rows of the world-aligned 6×nv Jacobian.
TASKS: dict[str, tuple[int, ...]] = {
    "full": (0, 1, 2, 3, 4, 5),
    "position": (0, 1, 2),
    "planar": (0, 1),  # ẋ, ẏ — the chapter's 2×n Jacobian (Eq. 3.21)
    "planar_pose": (0, 1, 5),  # ẋ, ẏ, φ̇ — the 3×n Jacobian of homework 6
}

_WORLD_ALIGNED = pin.LOCAL_WORLD_ALIGNED
# Module-level names of the hot-path calls: one lookup each instead of two.
_forward_kinematics = pin.forwardKinematics
_update_frame_placement = pin.updateFramePlacement
_frame_jacobian = pin.computeFrameJacobian


class Robot:
    """A kinematic model backed by :class:`pinocchio.Model`.

    The object owns one :class:`pinocchio.Data` used by its convenience methods, so one
    ``Robot`` should not be shared between threads; use :meth:`copy` for another one.

    Args:
        model: the Pinocchio model.
        name: a name for messages.
        spec: registry data (default frame, planar flag); derived from the model if omitted.
        urdf_path: the URDF the model came from, if any (used to load visual geometry).
        package_dirs: folders used to resolve ``package://`` mesh URIs.
        visual_model: a ready visual :class:`pinocchio.GeometryModel`, if already loaded.
    """

    def __init__(
        self,
        model: pin.Model,
        *,
        name: str | None = None,
        spec: RobotSpec | None = None,
        urdf_path: str | Path | None = None,
        package_dirs: Sequence[str | Path] = (),
        visual_model: pin.GeometryModel | None = None,
    ) -> None:
        self.model = model
        self.data = model.createData()
        self.name = name or (spec.name if spec else model.name)
        self.urdf_path = Path(urdf_path) if urdf_path is not None else None
        self.package_dirs = [str(p) for p in package_dirs]
        self._visual_model = visual_model
        #: Joint kinds, value names and the conversions to and from ``q`` (the one home of
        #: these facts).
        self.joint_space = JointSpace(model, self.name)
        self._frame_ids = _frame_ids(model)
        # q is the joint values (no unit pairs or quaternions to check): the hot path of fk
        # and jacobian needs only the finite check.
        self._plain_q = self.joint_space.identity
        self._scalar_q = np.array(
            [j.idx_q for j in self.joint_space.joints if j.kind in ("revolute", "prismatic")],
            dtype=int,
        )
        if spec is None:
            spec = RobotSpec(self.name, _end_effector(model))
        if spec.default_frame not in self._frame_ids:
            raise FrameNotFoundError(spec.default_frame, self.frame_names, where=self.name)
        self.spec = spec
        self._default_fid = self._frame_ids[spec.default_frame]
        self._fids: dict[str | None, int] = {**self._frame_ids, None: self._default_fid}
        self._qshape = (model.nq,)
        #: Solvers that precompute per robot (closed-form IK, …) keep themselves here, keyed by
        #: (kind, frame), so they live and die with the robot.
        self.solver_cache: dict[tuple[str, str], object] = {}
        #: Joints of the URDF that :meth:`locked` holds fixed in this model.
        self.held_joints: tuple[str, ...] = ()
        #: What the model could not honour of its URDF, one sentence each (for ``info``).
        self.notes: tuple[str, ...] = ()
        self._flat_jacobian = model.nv <= 1
        self._chains: dict[int, Chain] = {}

    # -- construction ---------------------------------------------------------------------------
    @classmethod
    def from_urdf(
        cls,
        path: str | Path,
        *,
        default_frame: str | None = None,
        planar: bool = False,
        package_dirs: Sequence[str | Path] = (),
        name: str | None = None,
        floating_base: bool = False,
        source: str = "",
    ) -> Robot:
        """Load a URDF file. Raises :class:`URDFError` naming the file and the problem.

        Args:
            path: the URDF file.
            default_frame: the end-effector frame (default: chosen from the model's structure,
                see :func:`kinframe.structure.end_effector_frame`).
            planar: the robot moves in the world x–y plane.
            package_dirs: folders searched for ``package://`` meshes (besides the usual ones).
            name: a name for messages (default: the URDF's robot name).
            floating_base: put a free-flyer joint under the root link (legged and mobile
                robots); the base is fixed otherwise.
            source: a description of where the URDF came from, for ``kinframe info``.
        """
        path = Path(path)
        notes: list[str] = []
        model = build_model(path, floating_base=floating_base, notes=notes)
        spec = RobotSpec(
            name or model.name or path.stem,
            default_frame or _end_effector(model),
            planar,
            source,
        )
        robot = cls(model, spec=spec, urdf_path=path, package_dirs=package_dirs)
        robot.notes = tuple(notes)
        return robot

    @classmethod
    def from_example_robot_data(
        cls, name: str, *, floating_base: bool = False, package_dirs: Sequence[str | Path] = ()
    ) -> Robot:
        """Load a robot of example-robot-data (``"ur5"``, ``"panda"``, …) from its URDF.

        The model is built from the same URDF file as :meth:`from_urdf` would (fixed base
        unless ``floating_base``; mimic joints followed); visual geometry is loaded only when
        something asks for it.
        """
        path = example_robot_data_urdf(name)
        # Its meshes are package://example-robot-data/robots/…: the package folder's parent.
        top = next((p for p in path.parents if p.name == "example-robot-data"), None)
        dirs = [*package_dirs, *([str(top.parent)] if top is not None else [])]
        robot = cls.from_urdf(
            path,
            default_frame=EXAMPLE_ROBOT_DATA_FRAMES.get(name),
            name=name,
            package_dirs=dirs,
            floating_base=floating_base,
            source=f"example-robot-data: {name}",
        )
        keep = EXAMPLE_ROBOT_DATA_KEEP.get(name)
        if keep:
            held = [j.name for j in robot.joints if j.kind != "floating"]
            robot = robot.locked([n for n in held if not n.startswith(keep)])
            robot.retarget(_end_effector(robot.model))
        return robot

    def copy(self) -> Robot:
        """An independent robot sharing nothing mutable (own Pinocchio data)."""
        return Robot(
            self.model.copy() if hasattr(self.model, "copy") else pin.Model(self.model),
            spec=self.spec,
            urdf_path=self.urdf_path,
            package_dirs=self.package_dirs,
            visual_model=self._visual_model,
        )

    def locked(self, joints: Sequence[str], q_reference: np.ndarray | None = None) -> Robot:
        """A reduced robot with ``joints`` held at their value in ``q_reference`` (neutral).

        Mimic joints of a held joint are held with it. The default frame stays the same.
        """
        names = list(dict.fromkeys(joints))
        for name in names:
            self.joint_space.joint(name)  # JointNotFoundError with close matches
        held = set(names)
        names += [
            j.name for j in self.joint_space.joints if j.leader in held and j.name not in held
        ]
        ids = [self.model.getJointId(j) for j in names]
        q_ref = self.neutral() if q_reference is None else self.check_q(q_reference)
        visual = self._visual_model
        model = None
        if visual is not None:
            try:
                model, (visual,) = pin.buildReducedModel(self.model, [visual], ids, q_ref)
            except ValueError:
                # Pinocchio cannot reduce geometry whose link shares its name with a joint
                # (so100's "gripper"): the reduced robot loads its visuals from the URDF.
                visual = None
        if model is None:
            try:
                model = pin.buildReducedModel(self.model, ids, q_ref)
            except ValueError as exc:
                raise ConfigurationError(
                    f"{self.name}: cannot hold {', '.join(names)}: Pinocchio cannot reduce this "
                    f"model ({str(exc).strip()}); leave the joints free"
                ) from None
        robot = Robot(
            model,
            spec=self.spec,
            urdf_path=self.urdf_path,
            package_dirs=self.package_dirs,
            visual_model=visual,
        )
        robot.held_joints = (*self.held_joints, *names)
        robot.notes = self.notes
        return robot

    def retarget(self, default_frame: str) -> None:
        """Make ``default_frame`` the end-effector frame used when none is given."""
        fid = self.frame_id(default_frame)
        self.spec = dataclasses.replace(self.spec, default_frame=default_frame)
        self._default_fid = fid
        self._fids[None] = fid

    # -- description ----------------------------------------------------------------------------
    @property
    def nq(self) -> int:
        """Size of the configuration vector."""
        return self.model.nq

    @property
    def nv(self) -> int:
        """Number of degrees of freedom (columns of a Jacobian)."""
        return self.model.nv

    @property
    def default_frame(self) -> str:
        """The end-effector frame used when none is given."""
        return self.spec.default_frame

    @property
    def planar(self) -> bool:
        """True for robots that move in the world x–y plane."""
        return self.spec.planar

    @property
    def joint_names(self) -> list[str]:
        """Names of the independent moving joints, in configuration order (mimic joints,
        which follow their leader, are left out; see :attr:`joints` for every joint)."""
        return [j.name for j in self.joint_space.independent]

    @property
    def joints(self) -> tuple[Joint, ...]:
        """Every joint of the model (mimic joints included) with its kind and indices."""
        return self.joint_space.joints

    @property
    def value_names(self) -> list[str]:
        """One name per joint value: the joint's name, or ``BASE.x`` … ``BASE.yaw`` for the
        values of a floating base (see :mod:`kinframe.joints`)."""
        return list(self.joint_space.value_names)

    @property
    def velocity_names(self) -> list[str]:
        """One name per Jacobian column (``nv``): the joint values' names, except for a floating
        base, whose columns are its twist in the base frame (``BASE.vx`` … ``BASE.wz``)."""
        return list(self.joint_space.velocity_names)

    @property
    def n_values(self) -> int:
        """Number of joint values (``nv``: one per degree of freedom)."""
        return self.joint_space.n_values

    @property
    def base_joint(self) -> str | None:
        """The floating-base joint's name, or ``None`` when the base is fixed."""
        return next((j.name for j in self.joints if j.kind == "floating"), None)

    def q_from_values(self, values: Sequence[float] | np.ndarray) -> np.ndarray:
        """Pinocchio's ``q`` for joint values (one per :attr:`value_names`, in [rad] or [m])."""
        return self.joint_space.to_q(values)

    def values_from_q(self, q: Sequence[float] | np.ndarray) -> np.ndarray:
        """The joint values (one per :attr:`value_names`) of a configuration ``q``."""
        return self.joint_space.to_values(self.check_q(q))

    def values_from_mapping(
        self, values: dict[str, float], base: Sequence[float] | np.ndarray | None = None
    ) -> np.ndarray:
        """Joint values with the entries named in ``values`` set, the rest from ``base``
        (joint values; default: the neutral configuration)."""
        if base is None:
            base = self.values_from_q(self.neutral())
        return self.joint_space.from_mapping(values, base)

    @property
    def frame_names(self) -> list[str]:
        """Names of every frame of the model (links, joints, fixed frames)."""
        return [f.name for f in self.model.frames]

    @property
    def lower(self) -> np.ndarray:
        """Lower position limits (``nq``) [rad or m]."""
        return self.model.lowerPositionLimit.copy()

    @property
    def upper(self) -> np.ndarray:
        """Upper position limits (``nq``) [rad or m]."""
        return self.model.upperPositionLimit.copy()

    @property
    def velocity_limit(self) -> np.ndarray:
        """Joint velocity limits (``nv``) [rad/s or m/s]."""
        return self.model.velocityLimit.copy()

    @property
    def q_names(self) -> list[str]:
        """A label per configuration entry: the joint name (with ``[k]`` for multi-entry joints)."""
        return _q_names(self.model)

    def joint_types(self) -> list[str]:
        """Per joint of the model (mimic joints included, in model order): its kind, one of
        :data:`kinframe.joints.JOINT_KINDS` (``"revolute"``, ``"continuous"``, …)."""
        return [j.kind for j in self.joint_space.joints]

    def frame_id(self, frame: str | None = None) -> int:
        """Pinocchio index of ``frame`` (the default frame if ``None``)."""
        if frame is None:
            return self._default_fid
        try:
            return self._frame_ids[frame]
        except (KeyError, TypeError):
            raise FrameNotFoundError(str(frame), self.frame_names, where=self.name) from None

    def chain(self, frame: str | None = None) -> Chain:
        """The joints that move ``frame`` (the default frame if ``None``) and what follows from
        them: indices in ``q`` and in a Jacobian, kinds, reach (see :class:`~kinframe.Chain`).
        Built once per frame."""
        fid = self.frame_id(frame)
        chain = self._chains.get(fid)
        if chain is None:
            name = self.model.frames[fid].name
            chain = self._chains[fid] = Chain.of(self.joint_space, name, fid)
        return chain

    def joint_id(self, joint: str) -> int:
        """Pinocchio index of a joint by name (mimic joints included)."""
        return self.joint_space.joint(joint).index

    # -- configurations -------------------------------------------------------------------------
    def neutral(self) -> np.ndarray:
        """The neutral configuration: zero for revolute and prismatic joints, clipped into
        their limits (a leg whose knee range excludes 0 starts at its nearest limit); zero
        angle for continuous joints; the identity pose for a floating base."""
        q = pin.neutral(self.model)
        if self._scalar_q.size:
            i = self._scalar_q
            q[i] = np.clip(q[i], self.model.lowerPositionLimit[i], self.model.upperPositionLimit[i])
        return q

    def random_configuration(self, rng: np.random.Generator | int | None = None) -> np.ndarray:
        """A uniformly random configuration within the joint limits.

        Infinite bounds (free-flyer translations, continuous joints) are sampled in [−1, 1] m or
        over the full turn.
        """
        rng = np.random.default_rng(rng)
        lo = np.where(np.isfinite(self.model.lowerPositionLimit), self.model.lowerPositionLimit, -1)
        hi = np.where(np.isfinite(self.model.upperPositionLimit), self.model.upperPositionLimit, 1)
        if self.nq == self.nv:
            return rng.uniform(lo, hi)
        # Joint values, then Pinocchio's q: unit pairs and quaternions stay on the manifold.
        values = np.empty(self.n_values)
        lower, upper = self.joint_space.value_bounds()
        k = 0
        for joint in self.joint_space.independent:
            n = len(joint.value_names)
            if joint.kind in ("floating", "spherical"):
                quat = rng.normal(size=4)  # a uniform rotation
                rotation = pin.Quaternion(quat / np.linalg.norm(quat)).matrix()
                rpy = pin.rpy.matrixToRpy(rotation)
                values[k : k + n] = rpy if n == 3 else np.r_[rng.uniform(-1, 1, 3), rpy]
            elif joint.kind == "continuous":
                values[k] = rng.uniform(-np.pi, np.pi)
            elif joint.kind == "planar":
                values[k : k + n] = np.r_[rng.uniform(-1, 1, 2), rng.uniform(-np.pi, np.pi)]
            else:  # within the limits; [−1, 1] where the URDF gives none
                low, high = lower[k : k + n], upper[k : k + n]
                bounded = np.isfinite(low) & np.isfinite(high)
                values[k : k + n] = rng.uniform(
                    np.where(bounded, low, -1), np.where(bounded, high, 1)
                )
            k += n
        return self.joint_space.to_q(values)

    def check_q(self, q: Sequence[float] | np.ndarray) -> np.ndarray:
        """Validate a configuration and return it as a float array of size ``nq``.

        Accepts Pinocchio's ``q`` (``nq`` entries), or joint values (one per
        :attr:`value_names`) where the two sizes differ (continuous joints, a floating base).
        Raises :class:`ConfigurationError` on a wrong size, NaN or infinity, and on a
        continuous pair or quaternion that is not of unit length (never used silently).
        """
        space = self.joint_space
        if not space.identity:
            try:
                size = len(q)  # type: ignore[arg-type]
            except TypeError:
                size = -1
            if size == space.n_values:
                return space.to_q(q)
            if size != self.nq:
                joints = ", ".join(space.value_names) or "no joints"
                raise ConfigurationError(
                    f"{self.name} expects {space.n_values} joint values ({joints}) or "
                    f"{self.nq} configuration entries, got {size if size >= 0 else repr(q)}",
                    expected=space.n_values,
                    got=size,
                )
        return space.check_q(q)

    def _q(self, q: np.ndarray) -> np.ndarray:
        """``q`` itself when it is an array of finite numbers, else :meth:`check_q` of it.

        This is the hot path of :meth:`fk` and :meth:`jacobian` (one compiled check); a wrong
        size is left to Pinocchio, whose size error the callers turn into :meth:`check_q`'s
        clear message. Models with unit pairs or quaternions always go through
        :meth:`check_q`.
        """
        return q if self._plain_q and _finite_vector(q) else self.check_q(q)

    def within_limits(self, q: np.ndarray, tol: float = 1e-9) -> bool:
        """True if ``q`` lies within the position limits (with tolerance ``tol``)."""
        q = self.check_q(q)
        return bool(
            np.all(q >= self.model.lowerPositionLimit - tol)
            and np.all(q <= self.model.upperPositionLimit + tol)
        )

    def limit_violations(self, q: np.ndarray, tol: float = 1e-9) -> list[str]:
        """Human-readable list of the joints of ``q`` outside their limits."""
        q = self.check_q(q)
        lo, hi = self.model.lowerPositionLimit, self.model.upperPositionLimit
        names = _q_names(self.model)
        return [
            f"{names[i]}={q[i]:.6g} not in [{lo[i]:.6g}, {hi[i]:.6g}]"
            for i in range(self.nq)
            if q[i] < lo[i] - tol or q[i] > hi[i] + tol
        ]

    def clip(self, q: np.ndarray) -> np.ndarray:
        """``q`` clipped into the position limits."""
        q = self.check_q(q)
        return np.clip(q, self.model.lowerPositionLimit, self.model.upperPositionLimit)

    # -- kinematics -----------------------------------------------------------------------------
    def _fid(self, frame: str | None) -> int:
        if frame is None:
            return self._default_fid
        fid = self._frame_ids.get(frame)
        return self.frame_id(frame) if fid is None else fid

    def placement(self, q: np.ndarray, frame: str | None = None) -> pin.SE3:
        """Pose of ``frame`` in the world frame as :class:`pinocchio.SE3` (a copy)."""
        self.fk(q, frame)
        return self.data.oMf[self._fid(frame)].copy()

    def fk(self, q: np.ndarray, frame: str | None = None) -> np.ndarray:
        """Forward kinematics: ``T_world_frame`` (4×4) of ``frame`` at configuration ``q``."""
        try:  # one lookup: None maps to the default frame
            fid = self._fids[frame]
        except (KeyError, TypeError):
            fid = self.frame_id(frame)
        if not (self._plain_q and _finite_vector(q)):  # inlined _q: this is the hot path
            q = self.check_q(q)
        model, data = self.model, self.data
        try:
            _forward_kinematics(model, data, q)
        except (TypeError, ValueError):  # ArgumentError is a TypeError; a size error a ValueError
            _forward_kinematics(model, data, self.check_q(q))
        return _update_frame_placement(model, data, fid).homogeneous

    def position(self, q: np.ndarray, frame: str | None = None) -> np.ndarray:
        """World position [m] of the origin of ``frame``."""
        return self.fk(q, frame)[:3, 3].copy()

    def frame_placements(self, q: np.ndarray) -> dict[str, np.ndarray]:
        """``T_world_frame`` of every frame at ``q``."""
        q = self.check_q(q)
        pin.framesForwardKinematics(self.model, self.data, q)
        return {f.name: self.data.oMf[i].homogeneous for i, f in enumerate(self.model.frames)}

    def jacobian(
        self, q: np.ndarray, frame: str | None = None, reference: str = "world_aligned"
    ) -> np.ndarray:
        """6×nv frame Jacobian (linear rows, then angular) in the given ``reference``."""
        try:  # one lookup: None maps to the default frame
            fid = self._fids[frame]
        except (KeyError, TypeError):
            fid = self.frame_id(frame)
        ref = _WORLD_ALIGNED if reference == "world_aligned" else REFERENCES.get(reference)
        if ref is None:
            raise KinframeError(
                f"unknown Jacobian reference {reference!r}; use one of {', '.join(REFERENCES)}"
            )
        if not (self._plain_q and _finite_vector(q)):  # inlined _q: this is the hot path
            q = self.check_q(q)
        try:
            J = _frame_jacobian(self.model, self.data, q, fid, ref)
        except (TypeError, ValueError):
            J = _frame_jacobian(self.model, self.data, self.check_q(q), fid, ref)
        if self._flat_jacobian:
            # eigenpy hands back a 6×1 (or 6×0) matrix as a flat vector: keep it 2-D.
            J = J.reshape(6, self.model.nv)
        return J

    def task_jacobian(self, q: np.ndarray, frame: str | None = None, task: str = "full"):
        """Rows of the world-aligned Jacobian for a task space (see :data:`TASKS`).

        ``"planar"`` is the chapter's 2×n Jacobian [ẋ, ẏ] (Eq. 3.21), ``"planar_pose"`` the 3×n
        [ẋ, ẏ, φ̇] of homework 6, ``"position"`` 3×n and ``"full"`` 6×n.
        """
        try:
            rows = TASKS[task]
        except KeyError:
            raise KinframeError(f"unknown task {task!r}; use one of {', '.join(TASKS)}") from None
        return self.jacobian(q, frame)[rows, :]

    def planar_jacobian(
        self, q: np.ndarray, frame: str | None = None, orientation: bool = False
    ) -> np.ndarray:
        """The chapter's planar Jacobian: 2×n [ẋ, ẏ], or 3×n [ẋ, ẏ, φ̇] with ``orientation``."""
        return self.task_jacobian(q, frame, "planar_pose" if orientation else "planar")

    def default_task(self) -> str:
        """The spec's task, else ``"planar"`` for planar robots and ``"full"`` otherwise."""
        if self.spec.task is not None:
            return self.spec.task
        return "planar" if self.planar else "full"

    # -- geometry -------------------------------------------------------------------------------
    @property
    def visual_model(self) -> pin.GeometryModel:
        """Visual geometry (loaded from the URDF on first use).

        Raises:
            MeshNotFoundError: a mesh cannot be found (see :mod:`kinframe.packages`).
        """
        if self._visual_model is None:
            if self.urdf_path is None:
                self._visual_model = pin.GeometryModel()
            else:
                from kinframe.packages import load_visual_model

                self._visual_model = load_visual_model(
                    self.model, self.urdf_path, self.package_dirs
                )
        return self._visual_model

    def __repr__(self) -> str:
        return (
            f"Robot({self.name!r}, nq={self.nq}, nv={self.nv}, "
            f"default_frame={self.default_frame!r})"
        )


def _q_names(model: pin.Model) -> list[str]:
    """A label per configuration entry (joint name, with an index for multi-entry joints)."""
    names = []
    for joint, jname in zip(list(model.joints)[1:], list(model.names)[1:], strict=True):
        if joint.nq == 1:
            names.append(jname)
        else:
            names.extend(f"{jname}[{k}]" for k in range(joint.nq))
    return names


#: Which frame a name means when several share it: a link's frame before a joint's.
_FRAME_PRIORITY = {pin.FrameType.BODY: 3, pin.FrameType.OP_FRAME: 2, pin.FrameType.FIXED_JOINT: 1}


def _frame_ids(model: pin.Model) -> dict[str, int]:
    """Frame name → index; where a link and a joint share a name, the link's frame."""
    ids: dict[str, int] = {}
    for i, frame in enumerate(model.frames):
        known = ids.get(frame.name)
        rank = _FRAME_PRIORITY.get(frame.type, 0)
        if known is None or rank >= _FRAME_PRIORITY.get(model.frames[known].type, 0):
            ids[frame.name] = i
    return ids


def _end_effector(model: pin.Model) -> str:
    """The end-effector frame chosen from the model's structure."""
    from kinframe.structure import end_effector_frame

    return end_effector_frame(model)


def available_robot_names() -> list[str]:
    """Bundled names followed by example-robot-data names."""
    return bundled_names() + list(example_robot_data_names())


def load_robot(
    name: str | Path,
    *,
    locked_joints: Sequence[str] | None = None,
    floating_base: bool = False,
    package_dirs: Sequence[str | Path] = (),
) -> Robot:
    """Load a robot by bundled name, URDF path, or example-robot-data name.

    The same URDF gives the same model whichever way it is named: the base is fixed unless
    ``floating_base`` is set, and mimic joints follow their leader.

    Args:
        name: ``"planar_2r"`` (a bundled chapter robot), ``"path/to/robot.urdf"``, or an
            example-robot-data name such as ``"ur5"`` or ``"panda"``.
        locked_joints: joints to hold at their neutral value (``None``: the spec's, e.g. none
            for the chapter robots; ``()``: none).
        floating_base: a free-flyer joint under the root link (6 joint values
            ``root_joint.x`` … ``root_joint.yaw``).
        package_dirs: extra folders searched for ``package://`` meshes.

    Raises:
        RobotNotFoundError: the name is none of the above (the message lists the names).
        URDFError: the URDF file is missing or malformed.
    """
    text = str(name)
    if text in BUNDLED:
        spec = BUNDLED[text]
        path = urdf_dir() / f"{text}.urdf"
        robot = Robot(
            build_model(path, floating_base=floating_base),
            spec=spec,
            urdf_path=path,
            package_dirs=package_dirs,
        )
    elif text.endswith((".urdf", ".xml")) or Path(text).is_file() or "/" in text:
        robot = Robot.from_urdf(text, floating_base=floating_base, package_dirs=package_dirs)
    elif text in example_robot_data_names() or text in example_robot_data_unloadable():
        robot = Robot.from_example_robot_data(
            text, floating_base=floating_base, package_dirs=package_dirs
        )
    else:
        raise RobotNotFoundError(text, available_robot_names())
    locks = robot.spec.locked_joints if locked_joints is None else tuple(locked_joints)
    return robot.locked(locks) if locks else robot
