"""The optional compiled accelerator, or its NumPy twin.

``kinframe._native`` (built from ``_native.c`` when a compiler is available at install time)
speeds up a few array kernels; every one has a NumPy twin here with the same results. Setting
the environment variable ``KINFRAME_PURE_PYTHON=1`` forces the twins even when the compiled
module is installed.
"""

from __future__ import annotations

import os

import numpy as np

__all__ = ["NATIVE", "finite_vector"]

try:
    if os.environ.get("KINFRAME_PURE_PYTHON", "").strip() not in ("", "0"):
        raise ImportError("KINFRAME_PURE_PYTHON is set")
    from kinframe import _native
except ImportError:
    _native = None

#: True when the compiled accelerator is in use.
NATIVE = _native is not None


def _finite_vector(x: object) -> bool:
    """True when ``x`` is a 1-D, C-contiguous float64 array of finite numbers (no NaN, no ±inf);
    False for anything else, so that a caller can fall back to its full validation."""
    return (
        isinstance(x, np.ndarray)
        and x.dtype == np.float64
        and x.ndim == 1
        and x.flags.c_contiguous
        and bool(np.isfinite(x).all())
    )


finite_vector = _native.finite_vector if NATIVE else _finite_vector
