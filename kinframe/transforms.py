"""Homogeneous transforms (section 3.2 of the chapter).

A transform ``T_ab`` is a 4×4 NumPy array that maps homogeneous coordinates of a point written in
frame *b* into frame *a*: ``r_a = T_ab @ r_b``. Translations are in metres, angles in radians.
Compose with ``@`` (or :func:`compose`); invert with :func:`inverse`, the chapter's closed form.

Pinocchio's :class:`pinocchio.SE3` is the same object in another dress: :func:`to_se3` and
:func:`from_se3` convert both ways.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pinocchio as pin

from kinframe.exceptions import TransformError

__all__ = [
    "as_transform",
    "complete_transform",
    "compose",
    "from_se3",
    "inverse",
    "is_transform",
    "rot",
    "rotation_matrix",
    "rotx",
    "roty",
    "rotz",
    "to_se3",
    "trans",
    "transform",
    "transform_point",
]

_AXES = {"x": 0, "y": 1, "z": 2}


def _axis_vector(axis: str | Sequence[float]) -> np.ndarray:
    """Unit vector for ``"x" | "y" | "z"`` (optionally signed, ``"-z"``) or an explicit 3-vector."""
    if isinstance(axis, str):
        name = axis.strip().lower()
        sign = -1.0 if name.startswith("-") else 1.0
        name = name.lstrip("+-")
        if name not in _AXES:
            raise TransformError(f"unknown axis {axis!r}: use 'x', 'y', 'z' or a 3-vector")
        v = np.zeros(3)
        v[_AXES[name]] = sign
        return v
    v = np.asarray(axis, dtype=float).reshape(-1)
    if v.shape != (3,) or not np.all(np.isfinite(v)):
        raise TransformError(f"an axis must be 'x', 'y', 'z' or a finite 3-vector, got {axis!r}")
    norm = np.linalg.norm(v)
    if norm < 1e-12:
        raise TransformError("an axis vector must not be zero")
    return v / norm


def rotation_matrix(axis: str | Sequence[float], theta: float) -> np.ndarray:
    """3×3 rotation by ``theta`` [rad] about ``axis`` (Eqs. 3.2–3.4; Rodrigues for a vector)."""
    u = _axis_vector(axis)
    return pin.exp3(u * float(theta))


def rot(axis: str | Sequence[float], theta: float) -> np.ndarray:
    """Homogeneous pure rotation ``rot(axis, theta)`` [rad]: Eqs. 3.2–3.4 embedded in 4×4."""
    T = np.eye(4)
    T[:3, :3] = rotation_matrix(axis, theta)
    return T


def rotx(theta: float) -> np.ndarray:
    """``rot(x̂, theta)`` (Eq. 3.2) as a 4×4 transform."""
    return rot("x", theta)


def roty(theta: float) -> np.ndarray:
    """``rot(ŷ, theta)`` (Eq. 3.3) as a 4×4 transform."""
    return rot("y", theta)


def rotz(theta: float) -> np.ndarray:
    """``rot(ẑ, theta)`` (Eq. 3.4) as a 4×4 transform."""
    return rot("z", theta)


def trans(axis: str | Sequence[float], d: float | None = None) -> np.ndarray:
    """Homogeneous pure translation.

    ``trans("x", 1.0)`` translates 1 m along x̂; ``trans([x, y, z])`` translates by a vector [m].
    """
    T = np.eye(4)
    if d is None:
        v = np.asarray(axis, dtype=float).reshape(-1)
        if v.shape != (3,) or not np.all(np.isfinite(v)):
            raise TransformError(f"a translation vector must be 3 finite numbers, got {axis!r}")
        T[:3, 3] = v
    else:
        T[:3, 3] = _axis_vector(axis) * float(d)
    return T


def transform(
    rotation: np.ndarray | None = None, translation: Sequence[float] | None = None
) -> np.ndarray:
    """Build a 4×4 transform from a 3×3 rotation and a translation [m]."""
    T = np.eye(4)
    if rotation is not None:
        T[:3, :3] = np.asarray(rotation, dtype=float)
    if translation is not None:
        T[:3, 3] = np.asarray(translation, dtype=float).reshape(3)
    return as_transform(T)


def compose(*transforms: np.ndarray) -> np.ndarray:
    """Product ``T_01 @ T_12 @ …`` of any number of transforms (Figure 3.4's ``0T4``)."""
    T = np.eye(4)
    for Ti in transforms:
        T = T @ as_transform(Ti)
    return T


def is_transform(T: np.ndarray, tol: float = 1e-9) -> bool:
    """True if ``T`` is a rigid 4×4 transform: orthonormal rotation, det +1, last row 0 0 0 1."""
    T = np.asarray(T, dtype=float)
    if T.shape != (4, 4) or not np.all(np.isfinite(T)):
        return False
    R = T[:3, :3]
    return (
        np.allclose(T[3], [0.0, 0.0, 0.0, 1.0], atol=tol)
        and np.allclose(R.T @ R, np.eye(3), atol=tol)
        and abs(np.linalg.det(R) - 1.0) < tol
    )


def as_transform(T: np.ndarray | pin.SE3, tol: float = 1e-6) -> np.ndarray:
    """Validate and return ``T`` as a float 4×4 array (accepts :class:`pinocchio.SE3`)."""
    if isinstance(T, pin.SE3):
        return T.homogeneous.copy()
    T = np.asarray(T, dtype=float)
    if T.shape != (4, 4):
        raise TransformError(f"a homogeneous transform is 4×4, got shape {T.shape}")
    if not is_transform(T, tol=tol):
        raise TransformError(
            "not a rigid homogeneous transform: the rotation block must be orthonormal with "
            "det +1 and the last row must be [0, 0, 0, 1]"
        )
    return T


def inverse(T: np.ndarray) -> np.ndarray:
    """Closed-form inverse of a homogeneous transform (section 3.2.3, homework 1).

    ``B T A = [[x̂ᵀ, −t·x̂], [ŷᵀ, −t·ŷ], [ẑᵀ, −t·ẑ], [0 0 0 1]]`` where x̂, ŷ, ẑ are the columns of the
    rotation of ``A T B`` and t its translation: no general matrix inversion is needed.
    """
    T = as_transform(T)
    R = T[:3, :3]
    t = T[:3, 3]
    Ti = np.eye(4)
    Ti[:3, :3] = R.T
    Ti[:3, 3] = -R.T @ t  # rows are −t·x̂, −t·ŷ, −t·ẑ
    return Ti


def transform_point(T: np.ndarray, point: Sequence[float]) -> np.ndarray:
    """Map a point [m] (3-vector or homogeneous 4-vector) through ``T``; same length out."""
    T = as_transform(T)
    p = np.asarray(point, dtype=float).reshape(-1)
    if p.shape == (3,):
        return T[:3, :3] @ p + T[:3, 3]
    if p.shape == (4,):
        return T @ p
    raise TransformError(f"a point has 3 coordinates (or 4 homogeneous), got {p.shape[0]}")


def to_se3(T: np.ndarray) -> pin.SE3:
    """Convert a 4×4 transform to :class:`pinocchio.SE3`."""
    T = as_transform(T)
    return pin.SE3(T[:3, :3].copy(), T[:3, 3].copy())


def from_se3(M: pin.SE3) -> np.ndarray:
    """Convert a :class:`pinocchio.SE3` to a 4×4 transform."""
    return M.homogeneous.copy()


def complete_transform(T: np.ndarray, tol: float = 1e-6) -> np.ndarray:
    """Fill the unknown (NaN) entries of a homogeneous transform from orthonormality (homework 7).

    The bottom row is always ``[0, 0, 0, 1]``. In the rotation block, a missing column (row) is the
    cross product of the other two, which keeps the frame right-handed; a single missing entry of a
    column (row) follows from its unit length, its sign from orthogonality with a complete column
    (row). Translation entries carry no redundancy and cannot be recovered.

    Args:
        T: 4×4 array with ``np.nan`` where an entry is unknown.

    Returns:
        The completed 4×4 transform.

    Raises:
        TransformError: if a translation entry is missing, the known entries are inconsistent, or
            the missing entries are not determined uniquely.
    """
    T = np.array(T, dtype=float)
    if T.shape != (4, 4):
        raise TransformError(f"a homogeneous transform is 4×4, got shape {T.shape}")
    known_bottom = ~np.isnan(T[3])
    if not np.allclose(T[3][known_bottom], np.array([0.0, 0.0, 0.0, 1.0])[known_bottom], atol=tol):
        raise TransformError("the last row of a homogeneous transform must be [0, 0, 0, 1]")
    T[3] = [0.0, 0.0, 0.0, 1.0]
    if np.isnan(T[:3, 3]).any():
        raise TransformError(
            "translation entries cannot be recovered from orthonormality; give the translation"
        )
    R = T[:3, :3]
    for _ in range(9):
        missing = np.isnan(R)
        if not missing.any():
            break
        progressed = _complete_lines(R) or _complete_lines(R.T)
        if not progressed:
            raise TransformError(
                "the unknown rotation entries are not determined uniquely by orthonormality; "
                "give more entries"
            )
    if not is_transform(T, tol=max(tol, 1e-9)):
        raise TransformError("the known entries are inconsistent with a rigid transform")
    return T


def _complete_lines(R: np.ndarray) -> bool:
    """One completion pass over the columns of ``R`` (call on ``R.T`` for rows). In place."""
    missing = np.isnan(R)
    complete = [j for j in range(3) if not missing[:, j].any()]
    for j in range(3):
        n_missing = int(missing[:, j].sum())
        if n_missing == 0:
            continue
        if len(complete) == 2:
            # right-handed: x = y × z, y = z × x, z = x × y
            R[:, j] = np.cross(R[:, (j + 1) % 3], R[:, (j + 2) % 3])
            return True
        if n_missing == 1:
            i = int(np.flatnonzero(missing[:, j])[0])
            others = [k for k in range(3) if k != i]
            rest = 1.0 - float(np.sum(R[others, j] ** 2))
            if rest < -1e-9:
                raise TransformError("the known entries of a rotation column exceed unit length")
            mag = np.sqrt(max(rest, 0.0))
            if mag < 1e-12:
                R[i, j] = 0.0
                return True
            for k in complete:
                partial = float(R[others, j] @ R[others, k])
                coef = float(R[i, k])
                if abs(coef) > 1e-9:
                    # choose the sign that makes columns j and k orthogonal
                    R[i, j] = mag if abs(partial + coef * mag) < abs(partial - coef * mag) else -mag
                    return True
    return False
