"""A robot model: a URDF loaded into Pinocchio, with named frames, limits and Jacobians.

Pinocchio computes every pose and Jacobian; :class:`Robot` adds names, validation with clear
errors, the chapter's planar task Jacobians, and loading by bundled name, URDF path or
example-robot-data name (:func:`load_robot`).

Conventions:
    * ``q`` is Pinocchio's configuration vector (``nq`` entries, radians for revolute joints,
      metres for prismatic ones). For models whose continuous joints make ``nq != nv``, a vector
      of ``nv`` plain joint values is accepted too and converted.
    * Poses are 4×4 homogeneous transforms of a frame in the world frame (``T_world_frame``).
    * 6×nv Jacobians have linear rows first, then angular. ``reference`` is ``"world_aligned"``
      (default: velocity of the frame origin, axes of the world), ``"local"`` (frame axes) or
      ``"world"`` (spatial velocity at the world origin).
"""

from __future__ import annotations

import contextlib
import os
import sys
import tempfile
import xml.etree.ElementTree as ET
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pinocchio as pin

from kinframe._native import finite_vector as _finite_vector
from kinframe.exceptions import (
    ConfigurationError,
    FrameNotFoundError,
    JointNotFoundError,
    KinframeError,
    RobotNotFoundError,
    URDFError,
)
from kinframe.registry import (
    BUNDLED,
    EXAMPLE_ROBOT_DATA_FRAMES,
    RobotSpec,
    bundled_names,
    example_robot_data_names,
    urdf_dir,
)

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
        self._frame_ids = {f.name: i for i, f in enumerate(model.frames)}
        if spec is None:
            spec = RobotSpec(self.name, _last_frame(model))
        if spec.default_frame not in self._frame_ids:
            raise FrameNotFoundError(spec.default_frame, self.frame_names, where=self.name)
        self.spec = spec
        self._default_fid = self._frame_ids[spec.default_frame]
        self._fids: dict[str | None, int] = {**self._frame_ids, None: self._default_fid}
        self._qshape = (model.nq,)
        #: Solvers that precompute per robot (closed-form IK, …) keep themselves here, keyed by
        #: (kind, frame), so they live and die with the robot.
        self.solver_cache: dict[tuple[str, str], object] = {}
        self._flat_jacobian = model.nv <= 1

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
    ) -> Robot:
        """Load a URDF file. Raises :class:`URDFError` naming the file and the problem."""
        path = Path(path)
        model = _build_model(path)
        spec = RobotSpec(
            name or model.name or path.stem, default_frame or _last_frame(model), planar
        )
        return cls(model, spec=spec, urdf_path=path, package_dirs=package_dirs)

    @classmethod
    def from_example_robot_data(cls, name: str) -> Robot:
        """Load a robot of example-robot-data (``"ur5"``, ``"panda"``, …) with its meshes."""
        try:
            import example_robot_data
        except ImportError as exc:  # pragma: no cover - a dependency of kinframe
            raise KinframeError(
                "example_robot_data is not importable; pip install example-robot-data-loaders"
            ) from exc
        if name not in example_robot_data.ROBOTS:
            raise RobotNotFoundError(name, available_robot_names())
        wrapper = example_robot_data.load(name)
        model = wrapper.model
        frame = EXAMPLE_ROBOT_DATA_FRAMES.get(name, _last_frame(model))
        urdf = getattr(wrapper, "urdf", None)
        robot = cls(
            model,
            spec=RobotSpec(name, frame, False, f"example-robot-data: {name}"),
            urdf_path=urdf,
            visual_model=wrapper.visual_model,
        )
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
        """A reduced robot with ``joints`` held at their value in ``q_reference`` (neutral)."""
        ids = [self.joint_id(j) for j in joints]
        q_ref = self.neutral() if q_reference is None else self.check_q(q_reference)
        visual = self._visual_model
        if visual is not None:
            model, (visual,) = pin.buildReducedModel(self.model, [visual], ids, q_ref)
        else:
            model = pin.buildReducedModel(self.model, ids, q_ref)
        return Robot(
            model,
            spec=self.spec,
            urdf_path=self.urdf_path,
            package_dirs=self.package_dirs,
            visual_model=visual,
        )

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
        """Names of the moving joints, in configuration order."""
        return list(self.model.names)[1:]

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
        """Per joint: ``"revolute"``, ``"prismatic"``, ``"continuous"`` or Pinocchio's kind."""
        kinds = []
        for joint in list(self.model.joints)[1:]:
            short = joint.shortname()
            if short.startswith("JointModelRU"):
                kinds.append("continuous")
            elif short.startswith("JointModelR"):
                kinds.append("revolute")
            elif short.startswith("JointModelP"):
                kinds.append("prismatic")
            else:
                kinds.append(short.removeprefix("JointModel").lower())
        return kinds

    def frame_id(self, frame: str | None = None) -> int:
        """Pinocchio index of ``frame`` (the default frame if ``None``)."""
        if frame is None:
            return self._default_fid
        try:
            return self._frame_ids[frame]
        except (KeyError, TypeError):
            raise FrameNotFoundError(str(frame), self.frame_names, where=self.name) from None

    def joint_id(self, joint: str) -> int:
        """Pinocchio index of a joint by name."""
        if joint not in self.joint_names:
            raise JointNotFoundError(joint, self.joint_names, where=self.name)
        return self.model.getJointId(joint)

    # -- configurations -------------------------------------------------------------------------
    def neutral(self) -> np.ndarray:
        """The neutral configuration (zeros for revolute and prismatic joints)."""
        return pin.neutral(self.model)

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
        # Let Pinocchio place points on the configuration manifold (unit complex numbers,
        # quaternions) while keeping the draw reproducible.
        values = rng.uniform(-np.pi, np.pi, self.nv)
        q = pin.integrate(self.model, self.neutral(), values)
        bounded = np.isfinite(self.model.lowerPositionLimit) & np.isfinite(
            self.model.upperPositionLimit
        )
        bounded &= self.model.upperPositionLimit - self.model.lowerPositionLimit < 1e10
        q[bounded] = rng.uniform(lo[bounded], hi[bounded])
        return pin.normalize(self.model, q)

    def check_q(self, q: Sequence[float] | np.ndarray) -> np.ndarray:
        """Validate a configuration and return it as a float array of size ``nq``.

        Accepts ``nq`` values, or ``nv`` plain joint values when continuous joints make the two
        sizes differ. Raises :class:`ConfigurationError` on a wrong size, NaN or infinity.
        """
        try:
            arr = np.array(q, dtype=float).reshape(-1)
        except (TypeError, ValueError) as exc:
            raise ConfigurationError(
                f"{self.name}: a configuration must be {self.nq} numbers, got {q!r}",
                expected=self.nq,
                got=q,
            ) from exc
        if arr.shape[0] != self.nq:
            if self.nq != self.nv and arr.shape[0] == self.nv:
                arr = pin.integrate(self.model, self.neutral(), arr)
            else:
                joints = ", ".join(self.joint_names) or "no joints"
                raise ConfigurationError(
                    f"{self.name} expects {self.nq} joint values ({joints}), got {arr.shape[0]}",
                    expected=self.nq,
                    got=arr.shape[0],
                )
        bad = ~np.isfinite(arr)
        if bad.any():
            names = _q_names(self.model)
            which = ", ".join(f"{names[i]}={arr[i]}" for i in np.flatnonzero(bad))
            raise ConfigurationError(
                f"{self.name}: joint values must be finite numbers; got {which}",
                expected=self.nq,
                got=arr.tolist(),
            )
        return arr

    def _q(self, q: np.ndarray) -> np.ndarray:
        """``q`` itself when it is an array of finite numbers, else :meth:`check_q` of it.

        This is the hot path of :meth:`fk` and :meth:`jacobian` (one compiled check, about
        0.05 µs); a wrong size is left to Pinocchio, whose size error the callers turn into
        :meth:`check_q`'s clear message.
        """
        return q if _finite_vector(q) else self.check_q(q)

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
        if not _finite_vector(q):  # inlined _q: this is the hot path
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
        if not _finite_vector(q):  # inlined _q: this is the hot path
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
        """Visual geometry (loaded from the URDF on first use)."""
        if self._visual_model is None:
            if self.urdf_path is None:
                self._visual_model = pin.GeometryModel()
            else:
                dirs = [*self.package_dirs, str(self.urdf_path.parent)]
                self._visual_model = pin.buildGeomFromUrdf(
                    self.model, str(self.urdf_path), pin.GeometryType.VISUAL, package_dirs=dirs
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


def _last_frame(model: pin.Model) -> str:
    """The last frame of the model: a reasonable end-effector guess for a serial chain."""
    return model.frames[len(model.frames) - 1].name


def _build_model(path: Path) -> pin.Model:
    """Parse and build a URDF with errors that name the file and the problem."""
    if path.is_dir():
        raise URDFError(str(path), "it is a directory, not a URDF file")
    if not path.is_file():
        raise URDFError(str(path), "no such file")
    try:
        root = ET.parse(path).getroot()
    except ET.ParseError as exc:
        raise URDFError(str(path), f"not well-formed XML ({exc})") from None
    if root.tag != "robot":
        raise URDFError(str(path), f"the root element is <{root.tag}>, expected <robot>")
    if not root.findall("link"):
        raise URDFError(str(path), "it defines no <link>")
    with _captured_stderr() as messages:
        try:
            model = pin.buildModelFromUrdf(str(path))
            error = None
        except (ValueError, RuntimeError) as exc:
            model, error = None, str(exc).strip() or type(exc).__name__
    if model is None:
        # urdfdom explains the problem on the C stderr; Pinocchio's exception only says that
        # the file "does not contain a valid URDF model": name the real reason instead.
        reasons = [m for m in messages() if m and not m.startswith("at line")]
        raise URDFError(str(path), "; ".join(reasons[:3]) or error) from None
    inverted = [
        f"{name} [{lo:g}, {hi:g}]"
        for name, joint in zip(list(model.names)[1:], list(model.joints)[1:], strict=True)
        if joint.nq == 1
        for lo, hi in [
            (model.lowerPositionLimit[joint.idx_q], model.upperPositionLimit[joint.idx_q])
        ]
        if lo > hi
    ]
    if inverted:
        raise URDFError(
            str(path), f"joint limits with lower > upper: {', '.join(inverted)}; swap them"
        )
    return model


@contextlib.contextmanager
def _captured_stderr():
    """Capture what C++ code writes to file descriptor 2 (urdfdom's parse errors).

    Yields a function returning the captured lines once the block has ended.
    """
    lines: list[str] = []
    try:
        saved = os.dup(2)
    except OSError:  # no usable stderr: nothing to capture
        yield lambda: lines
        return
    with tempfile.TemporaryFile(mode="w+b") as sink:
        sys.stderr.flush()
        os.dup2(sink.fileno(), 2)
        try:
            yield lambda: lines
        finally:
            os.dup2(saved, 2)
            os.close(saved)
            sink.seek(0)
            text = sink.read().decode("utf-8", "replace")
            lines.extend(line.strip() for line in text.splitlines())
            lines[:] = [line.removeprefix("Error:").strip() for line in lines if line.strip()]


def available_robot_names() -> list[str]:
    """Bundled names followed by example-robot-data names."""
    return bundled_names() + list(example_robot_data_names())


def load_robot(name: str | Path, *, locked_joints: Sequence[str] = ()) -> Robot:
    """Load a robot by bundled name, URDF path, or example-robot-data name.

    Args:
        name: ``"planar_2r"`` (a bundled chapter robot), ``"path/to/robot.urdf"``, or an
            example-robot-data name such as ``"ur5"`` or ``"panda"``.
        locked_joints: joints to hold at their neutral value (e.g. Panda's fingers).

    Raises:
        RobotNotFoundError: the name is none of the above (the message lists the names).
        URDFError: the URDF file is missing or malformed.
    """
    text = str(name)
    if text in BUNDLED:
        spec = BUNDLED[text]
        path = urdf_dir() / f"{text}.urdf"
        robot = Robot(_build_model(path), spec=spec, urdf_path=path)
    elif text.endswith((".urdf", ".xml")) or Path(text).is_file() or "/" in text:
        robot = Robot.from_urdf(text)
    elif text in example_robot_data_names():
        robot = Robot.from_example_robot_data(text)
    else:
        raise RobotNotFoundError(text, available_robot_names())
    locks = tuple(locked_joints) or robot.spec.locked_joints
    return robot.locked(locks) if locks else robot
