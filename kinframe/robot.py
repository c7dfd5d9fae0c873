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

from kinframe import loading
from kinframe._accel import finite_vector as _finite_vector
from kinframe.chain import Chain
from kinframe.exceptions import ConfigurationError, FrameNotFoundError, KinframeError
from kinframe.joints import Joint, JointSpace

# Loading by name lives in kinframe.loading; callers import these two from here too.
from kinframe.loading import available_robot_names, load_robot
from kinframe.registry import RobotSpec
from kinframe.structure import end_effector_frame

__all__ = ["REFERENCES", "TASKS", "Robot", "available_robot_names", "load_robot"]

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
    """

    def __init__(
        self,
        model: pin.Model,
        *,
        name: str | None = None,
        spec: RobotSpec | None = None,
        urdf_path: str | Path | None = None,
        package_dirs: Sequence[str | Path] = (),
    ) -> None:
        self.model = model
        self.data = model.createData()
        self.name = name or (spec.name if spec else model.name)
        self.urdf_path = Path(urdf_path) if urdf_path is not None else None
        self.package_dirs = [str(p) for p in package_dirs]
        self._visual_model: pin.GeometryModel | None = None  # loaded on first use
        self._collision_model: pin.GeometryModel | None = None  # loaded on first use
        #: The SRDF whose pairs the collision model leaves out (``None``: found beside the URDF).
        self.srdf_path: Path | None = None
        #: Joint kinds, value names and the conversions to and from ``q`` (the one home of
        #: these facts).
        self.joint_space = JointSpace(model, self.name)
        self._frame_ids = _frame_ids(model)
        # q is the joint values (no unit pairs or quaternions to check): the hot path of fk
        # and jacobian needs only the finite check.
        self._plain_q = self.joint_space.identity
        if spec is None:
            spec = RobotSpec(self.name, end_effector_frame(model))
        if spec.default_frame not in self._frame_ids:
            raise FrameNotFoundError(spec.default_frame, self.frame_names, where=self.name)
        self.spec = spec
        self._default_fid = self._frame_ids[spec.default_frame]
        # Frame lookups of the hot path: None is the default frame.
        self._fids: dict[str | None, int] = {None: self._default_fid}
        self._fids.update(self._frame_ids)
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
        floating_base: bool = False,
    ) -> Robot:
        """Load a URDF file; the arguments are :func:`kinframe.loading.robot_from_urdf`'s.
        Raises :class:`URDFError` naming the file and the problem."""
        return loading.robot_from_urdf(
            path,
            default_frame=default_frame,
            planar=planar,
            package_dirs=package_dirs,
            floating_base=floating_base,
        )

    @classmethod
    def from_example_robot_data(
        cls, name: str, *, floating_base: bool = False, package_dirs: Sequence[str | Path] = ()
    ) -> Robot:
        """Load a robot of example-robot-data (``"ur5"``, ``"panda"``, …) from its URDF
        (:func:`kinframe.loading.robot_from_example_robot_data`)."""
        return loading.robot_from_example_robot_data(
            name, floating_base=floating_base, package_dirs=package_dirs
        )

    def copy(self) -> Robot:
        """An independent robot sharing nothing mutable (own Pinocchio data)."""
        robot = Robot(
            self.model.copy(),
            spec=self.spec,
            urdf_path=self.urdf_path,
            package_dirs=self.package_dirs,
        )
        robot.visual_model = self._visual_model
        robot.srdf_path = self.srdf_path
        return robot

    def locked(self, joints: Sequence[str], q_reference: np.ndarray | None = None) -> Robot:
        """A reduced robot with ``joints`` held at their value in ``q_reference`` (neutral).

        Mimic joints of a held joint are held with it. The default frame stays the same.
        """
        return loading.locked_robot(self, joints, q_reference, self._visual_model)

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
        return list(self.joint_space.q_names)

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
        return self.joint_space.neutral()

    def random_configuration(self, rng: np.random.Generator | int | None = None) -> np.ndarray:
        """A uniformly random configuration within the joint limits.

        Infinite bounds (free-flyer translations, continuous joints) are sampled in [−1, 1] m or
        over the full turn.
        """
        return self.joint_space.random_q(np.random.default_rng(rng))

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
                size = len(q)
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
        names = self.joint_space.q_names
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
    def placement(self, q: np.ndarray, frame: str | None = None) -> pin.SE3:
        """Pose of ``frame`` in the world frame as :class:`pinocchio.SE3` (a copy)."""
        self.fk(q, frame)
        return self.data.oMf[self.frame_id(frame)].copy()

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

    def task_jacobian(
        self, q: np.ndarray, frame: str | None = None, task: str = "full"
    ) -> np.ndarray:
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

    @visual_model.setter
    def visual_model(self, visual: pin.GeometryModel | None) -> None:
        """Geometry already built for this model (``None``: load it from the URDF on first
        use)."""
        self._visual_model = visual

    @property
    def collision_model(self) -> pin.GeometryModel:
        """Collision geometry with the pairs worth checking (loaded on first use; see
        :func:`kinframe.collision.load_collision_model`)."""
        if self._collision_model is None:
            from kinframe.collision.geometry import load_collision_model

            self._collision_model = load_collision_model(self)
        return self._collision_model

    def __repr__(self) -> str:
        return (
            f"Robot({self.name!r}, nq={self.nq}, nv={self.nv}, "
            f"default_frame={self.default_frame!r})"
        )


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
