"""The optional compiled accelerator, or its NumPy twin: every kernel kinframe calls.

``kinframe._native`` (built from ``_native.c`` when a C compiler is available at install time)
speeds up a few pure array kernels. Each has a twin here with the same signature, the same
results (bit for bit: the same operations in the same order) and the same errors, so that
kinframe installs and runs without a compiler. Setting the environment variable
``KINFRAME_PURE_PYTHON=1`` forces the twins even when the compiled module is installed.

Kernels:
    BranchSelector  the solutions of a closed-form IK solver from its raw branches (wrap into
                    the joints' 2π windows, reject outside the limits, merge, order).
    pose_error      position [m] and rotation [rad] distance of two 4×4 poses.
    finite_vector   True for a 1-D float64 array of finite numbers (the hot-path q check).

``kinframe.ik.subproblem`` documents the conventions; ``tests/test_native.py`` checks that the
compiled kernels and the twins agree.
"""

from __future__ import annotations

import importlib
import math
import operator
import os
import warnings
from types import ModuleType, SimpleNamespace

import numpy as np

__all__ = [
    "KERNELS",
    "NATIVE",
    "TWINS",
    "BranchSelector",
    "compiled",
    "finite_vector",
    "native",
    "pose_error",
]

#: The names of the kernels (attributes of ``kinframe._native`` and of :data:`TWINS`).
KERNELS = ("BranchSelector", "finite_vector", "pose_error")
#: The ``API_VERSION`` of ``_native.c`` that this module expects; a stale build (another
#: version, e.g. an in-place build from an older checkout) is not used.
API_VERSION = 2

_F8 = np.dtype(np.float64)
_SQRT8 = math.sqrt(8.0)


# -- conversions, with the compiled module's rules and messages ---------------------------------
def _as_float64(obj: object) -> np.ndarray:
    """``obj`` as a float64 array by NumPy's safe casting (as ``PyArray_FROMANY`` converts);
    TypeError or ValueError otherwise."""
    a = np.asarray(obj)
    if a.dtype != _F8:
        if not np.can_cast(a.dtype, _F8):
            raise TypeError(f"cannot cast {a.dtype} safely to float64")
        a = a.astype(_F8)
    return a


def _converted(obj: object, ndim: int, message: str) -> np.ndarray:
    """``obj`` as an ``ndim``-D float64 array, or ValueError(message)."""
    try:
        a = _as_float64(obj)
    except (TypeError, ValueError):
        raise ValueError(message) from None
    if a.ndim != ndim:
        raise ValueError(message)
    return a


def _vector(obj: object, n: int, what: str) -> np.ndarray:
    """``obj`` as a 1-D float64 array of length ``n`` (any length if ``n < 0``)."""
    if type(obj) is np.ndarray and obj.dtype == _F8 and obj.ndim == 1:
        a = obj  # the usual case: taken as it is
    else:
        a = _converted(obj, 1, f"{what} must be a 1-D array of numbers")
    if n >= 0 and a.shape[0] != n:
        raise ValueError(f"{what} must have {n} entries, got {a.shape[0]}")
    return a


def _indices(obj: object, what: str) -> np.ndarray:
    """``obj`` as a 1-D intp array; only integer dtypes are taken (a float index would be
    truncated, a bool one is a mask), but an empty sequence of any dtype is no index at all."""
    try:
        a = np.asarray(obj)
    except (TypeError, ValueError):
        a = None
    if a is None or a.ndim != 1:
        raise ValueError(f"{what} must be a 1-D array of integers")
    if a.size and a.dtype.kind not in "iu":
        raise ValueError(
            f"{what} must hold integers, got dtype {a.dtype} (convert with "
            f"np.asarray({what}, dtype=int) if the values are whole)"
        )
    # Integers of any width and order to intp; values past intp wrap negative and fail the
    # callers' range checks, as in the compiled module.
    return a.astype(np.intp)


def _real(x: object, name: str) -> float:
    """``x`` as a float, as the compiled module's argument parser takes it (a number or an
    object with ``__float__`` or ``__index__``, not a string)."""
    if not isinstance(x, (str, bytes, bytearray)):
        try:
            return float(x)  # type: ignore[arg-type]
        except (TypeError, ValueError):
            pass
    raise TypeError(f"{name} must be a real number, not {type(x).__name__}")


def _pose(obj: object, what: str) -> np.ndarray:
    if type(obj) is np.ndarray and obj.dtype == _F8 and obj.shape == (4, 4):
        return obj
    message = f"{what} must be a 4×4 homogeneous transform"
    a = _converted(obj, 2, message)
    if a.shape != (4, 4):
        raise ValueError(message)
    return a


# -- the twins ------------------------------------------------------------------------------------
def _pose_error(A: object, B: object, /) -> tuple[float, float]:
    """Distance between two 4×4 poses: ‖p_A − p_B‖ [m] and the angle θ [rad] of R_Aᵀ R_B, from
    the chord ‖R_A − R_B‖_F = √8 sin(θ/2) (exact near θ = 0, unlike the arccos of a trace).
    Only the top three rows are read. NaN in either pose gives NaN."""
    a = _pose(A, "the first pose")[:3].ravel().tolist()
    b = _pose(B, "the second pose")[:3].ravel().tolist()
    # Python floats, in the compiled module's order of operations: the same bits.
    d = [x - y for x, y in zip(a, b, strict=True)]
    chord2 = 0.0
    for i in (0, 1, 2, 4, 5, 6, 8, 9, 10):  # R_A − R_B, row by row
        chord2 += d[i] * d[i]
    s = math.sqrt(chord2) / _SQRT8
    if s > 1.0:  # NaN stays NaN
        s = 1.0
    dx, dy, dz = d[3], d[7], d[11]
    return math.sqrt(dx * dx + dy * dy + dz * dz), 2.0 * math.asin(s)


def _finite_vector(x: object, /) -> bool:
    """True when ``x`` is a 1-D, C-contiguous, aligned float64 array in native byte order of
    finite numbers (no NaN, no ±inf); False for anything else, so that a caller can fall back
    to its full validation."""
    if not (
        isinstance(x, np.ndarray)
        and x.dtype == _F8
        and x.ndim == 1
        and x.flags.c_contiguous
        and x.flags.aligned
    ):
        return False
    return bool(np.isfinite(x).all())


class _BranchSelector:
    """BranchSelector(nq, idx_q, window_low=None, limited=None, lower=None, upper=None,
    tol_limit=0.0, tol_dedup=0.0)

    The solutions of a closed-form IK solver from its raw branches (see :meth:`select`).
    nq: configuration size; idx_q: configuration index of each chain joint; window_low: lower
    end of each chain joint's 2π window [rad] (None: angles are used as they are); limited:
    chain columns whose limits lower/upper [rad] are checked; tol_limit [rad]: values this far
    past a limit are clipped onto it; tol_dedup [rad]: rows this close in every angle merge.
    idx_q and limited hold integers (any integer dtype; floats and bools are refused), each in
    range. A selector is fixed once initialised (a second __init__ raises RuntimeError); one
    whose __init__ failed refuses every call until an __init__ succeeds.
    """

    _ready = False

    def __init__(  # noqa: PLR0913  the compiled BranchSelector's signature, which it twins
        self,
        nq: int,
        idx_q: object,
        window_low: object = None,
        limited: object = None,
        lower: object = None,
        upper: object = None,
        tol_limit: float = 0.0,
        tol_dedup: float = 0.0,
    ) -> None:
        nq = operator.index(nq)
        tol_limit, tol_dedup = _real(tol_limit, "tol_limit"), _real(tol_dedup, "tol_dedup")
        if self._ready:
            raise RuntimeError("BranchSelector is already initialised")
        if nq < 0:
            raise ValueError(f"nq must be >= 0, got {nq}")
        if not (tol_limit >= 0.0 and tol_dedup >= 0.0):
            raise ValueError("tol_limit and tol_dedup must be >= 0")
        idx = _chain_indices(idx_q, nq)
        k = len(idx)
        low = None if window_low is None else _vector(window_low, k, "window_low").copy()
        lim, lo, hi = _limits(limited, lower, upper, k)
        # Everything checked: the selector is fixed from here on.
        self.nq, self.k, self._idx_q, self._low = nq, k, idx, low
        self._limited, self._lower, self._upper = lim, lo, hi
        # the limit check's bounds, as the compiled module computes them per comparison
        self._lo_tol, self._hi_tol = lo - tol_limit, hi + tol_limit
        self._tol_dedup = tol_dedup
        # Where the chain angles go in a configuration: a repeated index takes its last
        # column (the compiled module writes the columns in order).
        last = {int(i): c for c, i in enumerate(idx)}
        self._targets = np.array(list(last), dtype=np.intp)
        self._sources = np.array(list(last.values()), dtype=np.intp)
        self._chain_only = k == nq and bool(np.all(idx == np.arange(nq)))
        self._ready = True

    def select(
        self, Q: object, base: object, ref: object = None, /
    ) -> tuple[list[np.ndarray], int, int]:
        """select(Q, base, ref=None, /) -> (solutions, rejected, dropped)

        Q: n×k branch angles [rad] (rows: branches, columns: the chain joints of idx_q).
        base: the configuration (nq) the solutions start from (joints outside the chain).
        ref: reference angles (k) of the chain joints; None: all zero.

        Each row is wrapped into the windows [window_low, window_low + 2π) (when given),
        dropped when an angle is not finite, rejected when a limited column lies more than
        tol_limit outside [lower, upper] (else clipped onto it), and merged into an earlier
        row whose angles all lie within tol_dedup. The rest come back as new configurations
        (base with the chain joints set; writable rows of one new block), in increasing
        squared distance to ref (stable: ties keep the row order).
        rejected counts rows outside the limits, dropped rows with non-finite angles.
        """
        if not self._ready:
            raise RuntimeError(
                "BranchSelector is not initialised: call __init__ with valid arguments first"
            )
        base_q = _vector(base, self.nq, "base")
        ref_q = None if ref is None else _vector(ref, self.k, "ref")
        rows = self._branches(Q)
        n = rows.shape[0]
        if n == 0:
            return [], 0, 0
        rows, rejected, dropped = self._within(rows)
        rows = self._distinct(rows)
        return self._configurations(rows[self._order(rows, ref_q)], base_q), rejected, dropped

    def _within(self, rows: np.ndarray) -> tuple[np.ndarray, int, int]:
        """The rows wrapped into the windows, without those with a non-finite angle (dropped)
        or outside the limits (rejected), clipped onto them; with those two counts."""
        fresh = self._low is not None  # rows is a new array, not the caller's
        if fresh:
            with np.errstate(invalid="ignore", over="ignore"):  # ±inf becomes NaN: dropped
                rows = np.mod(rows - self._low, math.tau) + self._low
        ok = finite = np.isfinite(rows).all(axis=1)
        if self._limited.size:
            cols = rows[:, self._limited]
            ok = finite & ((cols >= self._lo_tol) & (cols <= self._hi_tol)).all(axis=1)
        n = len(rows)
        n_finite = n_ok = n
        if not ok.all():
            n_finite, n_ok = int(np.count_nonzero(finite)), int(np.count_nonzero(ok))
            rows, fresh = rows[ok], True
        if self._limited.size and n_ok:  # round-off past a limit: onto it
            rows = rows if fresh else rows.copy()
            cols = rows[:, self._limited]
            lo, hi = self._lower, self._upper
            rows[:, self._limited] = np.where(cols < lo, lo, np.where(cols > hi, hi, cols))
        return rows, n_finite - n_ok, n - n_finite

    def _branches(self, Q: object) -> np.ndarray:
        a = _converted(Q, 2, "Q must be a 2-D array of joint angles (branches × chain joints)")
        if a.shape[0] > 0 and a.shape[1] != self.k:  # an empty answer may come as 0×0
            raise ValueError(
                f"Q must have {self.k} columns (one per chain joint), got {a.shape[1]}"
            )
        return a

    def _distinct(self, rows: np.ndarray) -> np.ndarray:
        """One row per posture: a row within tol_dedup of an earlier kept one is that one."""
        m = len(rows)
        if m < 2:
            return rows
        close = (np.abs(rows[:, None, :] - rows[None, :, :]) <= self._tol_dedup).all(axis=2)
        if np.count_nonzero(close) == m:  # each row close to itself only: all distinct
            return rows
        kept: list[int] = []
        for i, near in enumerate(close.tolist()):
            if not any(near[j] for j in kept):
                kept.append(i)
        return rows[kept]

    @staticmethod
    def _order(rows: np.ndarray, ref: np.ndarray | None) -> np.ndarray:
        """Row order by squared distance to ``ref`` (stable)."""
        m, k = rows.shape
        if m < 2 or k == 0:
            return np.arange(m)
        d = rows if ref is None else rows - ref
        squares = d * d
        # Column by column, as the compiled module sums (0 + x is x, so start at column 0):
        # the same bits, hence the same order where two distances nearly tie.
        dist = squares[:, 0].copy()
        for c in range(1, k):
            dist += squares[:, c]
        return np.argsort(dist, kind="stable")

    def _configurations(self, rows: np.ndarray, base: np.ndarray) -> list[np.ndarray]:
        """Rows of one new m×nq block: ``base`` with the chain joints set to ``rows``."""
        if self._chain_only:
            block = rows
        else:
            block = np.empty((len(rows), self.nq))
            block[:] = base
            block[:, self._targets] = rows[:, self._sources]
        return list(block)

    def __repr__(self) -> str:
        if not self._ready:
            return "BranchSelector(not initialised)"
        wrap = self._low is not None
        return (
            f"BranchSelector(nq={self.nq}, chain joints={self.k}, wrap={wrap}, "
            f"limited={self._limited.size})"
        )


def _chain_indices(idx_q: object, nq: int) -> np.ndarray:
    idx = _indices(idx_q, "idx_q")
    for c, i in enumerate(idx.tolist()):
        if not 0 <= i < nq:
            raise ValueError(f"idx_q[{c}] = {i} is not an index of a configuration of size {nq}")
    return idx


def _limits(
    limited: object, lower: object, upper: object, k: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The limited chain columns and their lower and upper limits, checked."""
    if limited is None:
        return np.empty(0, np.intp), np.empty(0), np.empty(0)
    lim = _indices(limited, "limited")
    for i, c in enumerate(lim.tolist()):
        if not 0 <= c < k:
            raise ValueError(f"limited[{i}] = {c} is not a chain column")
    if lower is None or upper is None:
        raise ValueError("limited columns need lower and upper limits")
    lo = _vector(lower, len(lim), "lower").copy()
    hi = _vector(upper, len(lim), "upper").copy()
    return lim, lo, hi


#: The NumPy twins, whether or not the compiled module is in use (the tests compare the two).
TWINS = SimpleNamespace(
    BranchSelector=_BranchSelector, finite_vector=_finite_vector, pose_error=_pose_error
)


def compiled() -> ModuleType | None:
    """The compiled module when it is built and current, whether or not it is in use
    (``KINFRAME_PURE_PYTHON`` does not apply: the tests and benchmarks compare the two)."""
    try:
        module = importlib.import_module("kinframe._native")
    except ImportError:
        return None  # not built (no compiler at install time): the twins
    version = getattr(module, "API_VERSION", None)
    if version != API_VERSION:
        warnings.warn(
            f"kinframe._native ({module.__file__}) is a build of another kinframe version "
            f"(API {version}, expected {API_VERSION}); using the NumPy path. Rebuild it with "
            f"`pip install .` from the kinframe checkout.",
            RuntimeWarning,
            stacklevel=2,
        )
        return None
    return module


def _forced_pure() -> bool:
    return os.environ.get("KINFRAME_PURE_PYTHON", "").strip() not in ("", "0")


#: The compiled module in use, or None (not built, or KINFRAME_PURE_PYTHON is set).
native = None if _forced_pure() else compiled()
#: True when the compiled accelerator is in use.
NATIVE = native is not None

_kernels = native if native is not None else TWINS
BranchSelector = _kernels.BranchSelector
finite_vector = _kernels.finite_vector
pose_error = _kernels.pose_error


def status() -> str:
    """Which path runs the kernels, for ``kinframe --version`` and bug reports."""
    if NATIVE:
        return "compiled accelerator in use"
    if _forced_pure():
        return "NumPy path: KINFRAME_PURE_PYTHON is set"
    return "NumPy path: the compiled accelerator is not built"
