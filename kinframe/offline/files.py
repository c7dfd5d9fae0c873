"""The ``.npz`` file of an off-line model.

File format (``.npz``, :data:`FORMAT_VERSION` = 2), written by :meth:`ManipulabilityModel.save`
with NumPy only (no pickles):

=================  ============================  ===============================================
key                shape / type                  meaning
=================  ============================  ===============================================
format_version     int                           2
robot              str                           robot name
frame              str                           the modelled frame (e.g. ``fingertip``)
joint_names        str (nq,)                     order of the configuration entries
origin             float (2,)                    world x, y [m] of the lower corner of cell 0, 0
cell_size          float                         cell edge [m]
height             float                         z [m] of the plane of motion
q                  float (nx, ny, nq)            best configuration per cell [rad]; NaN if empty
manipulability     float (nx, ny)                its manipulability [m²]; NaN if empty
n_samples          int                           configurations sampled
seed               int                           random seed
respect_limits     bool                          whether samples respected the joint limits
lower, upper       float (nq,)                   the robot's joint limits [rad, m]
=================  ============================  ===============================================

Cell ``(ix, iy)`` covers x ∈ [origin_x + ix·h, origin_x + (ix + 1)·h) and likewise in y.
Version 1 files (no limits) are refused with a request to rebuild.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from kinframe.offline.errors import OfflineModelError

if TYPE_CHECKING:
    from kinframe.offline.model import ManipulabilityModel

__all__ = ["FORMAT_VERSION", "read_fields", "write_model"]

#: Version of the ``.npz`` layout written by :func:`write_model`.
FORMAT_VERSION = 2

_KEYS = (
    "format_version",
    "robot",
    "frame",
    "joint_names",
    "origin",
    "cell_size",
    "height",
    "q",
    "manipulability",
    "n_samples",
    "seed",
    "respect_limits",
    "lower",
    "upper",
)


def write_model(model: ManipulabilityModel, path: str | Path) -> Path:
    """Write ``model`` as a compressed ``.npz`` (the suffix is added when missing)."""
    path = Path(path)
    if path.suffix != ".npz":
        path = path.with_suffix(".npz")
    np.savez_compressed(
        path,
        format_version=np.int64(FORMAT_VERSION),
        robot=np.str_(model.robot),
        frame=np.str_(model.frame),
        joint_names=np.array(model.joint_names, dtype=str),
        origin=model.origin,
        cell_size=np.float64(model.cell_size),
        height=np.float64(model.height),
        q=model.q,
        manipulability=model.manipulability,
        n_samples=np.int64(model.n_samples),
        seed=np.int64(model.seed),
        respect_limits=np.bool_(model.respect_limits),
        lower=model.lower,
        upper=model.upper,
    )
    return path


def read_fields(path: str | Path) -> dict[str, Any]:
    """The fields of the model in a file written by :func:`write_model`, as keyword arguments
    of :class:`~kinframe.offline.ManipulabilityModel`.

    Raises:
        OfflineModelError: the file is missing, not a model, or of another format version.
    """
    data = _read(Path(path))
    return {
        "robot": str(data["robot"]),
        "frame": str(data["frame"]),
        "joint_names": tuple(str(n) for n in data["joint_names"]),
        "origin": data["origin"],
        "cell_size": float(data["cell_size"]),
        "height": float(data["height"]),
        "q": data["q"],
        "manipulability": data["manipulability"],
        "n_samples": int(data["n_samples"]),
        "seed": int(data["seed"]),
        "respect_limits": bool(data["respect_limits"]),
        "lower": data["lower"],
        "upper": data["upper"],
    }


def _read(path: Path) -> dict[str, np.ndarray]:
    """The arrays of a model file, after checking its format version and keys."""
    if not path.is_file():
        raise OfflineModelError(f"no model file {path}; build one with build_manipulability_model")
    try:
        with np.load(path, allow_pickle=False) as npz:
            data = {k: npz[k] for k in npz.files}
    except (OSError, ValueError):
        raise OfflineModelError(
            f"{path} is not a kinframe off-line model (.npz written by "
            "`kinframe offline build` or ManipulabilityModel.save)"
        ) from None
    if "format_version" not in data:
        raise OfflineModelError(
            f"{path} is not a kinframe off-line model: missing ['format_version']"
        )
    version = int(data["format_version"])
    if version != FORMAT_VERSION:
        raise OfflineModelError(
            f"{path} has format version {version}; this kinframe reads version "
            f"{FORMAT_VERSION}: rebuild the model (kinframe offline build)"
        )
    missing = [k for k in _KEYS if k not in data]
    if missing:
        raise OfflineModelError(f"{path} is not a kinframe off-line model: missing {missing}")
    return data
