"""A recorded joint and endpoint path: what :func:`kinframe.controllers.loop.track` returns."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from kinframe.exceptions import KinframeError

__all__ = ["Trajectory", "TrajectoryError"]

_ARRAYS = ("t", "q", "x", "x_des")
_METRIC_PREFIX = "metric__"


class TrajectoryError(KinframeError):
    """A trajectory has inconsistent arrays, or a file is not a saved trajectory."""


def _frozen(a: np.ndarray, name: str, ndim: int) -> np.ndarray:
    arr = np.array(a, dtype=float)  # a private copy, so freezing it cannot affect the caller
    if arr.ndim != ndim:
        raise TrajectoryError(f"trajectory {name} must be {ndim}-D, got shape {arr.shape}")
    arr.setflags(write=False)
    return arr


@dataclass(frozen=True)
class Trajectory:
    """Samples of a tracked path, one row per time step (arrays are read-only copies).

    Attributes:
        t: sample times (N,) [s].
        q: configurations (N, nq) [rad, m].
        x: endpoint task coordinates (N, d) (see :mod:`kinframe.controllers.base`).
        x_des: desired task coordinates (N, d).
        metrics: per-step scalars, each (N,): e.g. ``"tracking_error"`` [m or mixed],
            ``"manipulability"``, ``"sigma_min"``, ``"joint_speed"`` ‖θ̇‖ [rad/s].
        robot_name: the robot's name.
        frame: the tracked frame.
        task: the task space (``"full"``, ``"position"``, ``"planar"``, ``"planar_pose"``).
    """

    t: np.ndarray
    q: np.ndarray
    x: np.ndarray
    x_des: np.ndarray
    metrics: dict[str, np.ndarray] = field(default_factory=dict)
    robot_name: str = ""
    frame: str = ""
    task: str = ""

    def __post_init__(self) -> None:
        t = _frozen(self.t, "t", 1)
        q = _frozen(self.q, "q", 2)
        x = _frozen(self.x, "x", 2)
        x_des = _frozen(self.x_des, "x_des", 2)
        n = t.shape[0]
        for name, arr in (("q", q), ("x", x), ("x_des", x_des)):
            if arr.shape[0] != n:
                raise TrajectoryError(f"trajectory {name} has {arr.shape[0]} rows, t has {n}")
        if x.shape != x_des.shape:
            raise TrajectoryError(f"x {x.shape} and x_des {x_des.shape} must have equal shapes")
        metrics = {}
        for key, values in dict(self.metrics).items():
            arr = _frozen(values, f"metric {key!r}", 1)
            if arr.shape[0] != n:
                raise TrajectoryError(f"metric {key!r} has {arr.shape[0]} samples, t has {n}")
            metrics[str(key)] = arr
        for name, arr in (("t", t), ("q", q), ("x", x), ("x_des", x_des)):
            object.__setattr__(self, name, arr)
        object.__setattr__(self, "metrics", metrics)

    def __len__(self) -> int:
        return int(self.t.shape[0])

    @property
    def error(self) -> np.ndarray:
        """x_des − x per step (N, d) (plain differences; angles are not wrapped)."""
        return self.x_des - self.x

    def save(self, path: str | Path) -> Path:
        """Write the trajectory to an ``.npz`` file (the suffix is added if missing)."""
        path = Path(path)
        if path.suffix != ".npz":
            path = path.with_name(path.name + ".npz")
        arrays = {name: getattr(self, name) for name in _ARRAYS}
        arrays.update({_METRIC_PREFIX + k: v for k, v in self.metrics.items()})
        np.savez(
            path,
            robot_name=np.array(self.robot_name),
            frame=np.array(self.frame),
            task=np.array(self.task),
            **arrays,
        )
        return path

    @classmethod
    def load(cls, path: str | Path) -> Trajectory:
        """Read a trajectory written by :meth:`save`."""
        path = Path(path)
        try:
            with np.load(path, allow_pickle=False) as data:
                missing = [k for k in (*_ARRAYS, "robot_name", "frame", "task") if k not in data]
                if missing:
                    raise TrajectoryError(
                        f"{path} is not a saved trajectory (missing {', '.join(missing)})"
                    )
                metrics = {
                    k[len(_METRIC_PREFIX) :]: data[k]
                    for k in data.files
                    if k.startswith(_METRIC_PREFIX)
                }
                return cls(
                    t=data["t"],
                    q=data["q"],
                    x=data["x"],
                    x_des=data["x_des"],
                    metrics=metrics,
                    robot_name=str(data["robot_name"]),
                    frame=str(data["frame"]),
                    task=str(data["task"]),
                )
        except (OSError, ValueError) as exc:
            raise TrajectoryError(f"cannot read trajectory {path}: {exc}") from None
