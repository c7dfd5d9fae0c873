"""The error of the off-line model."""

from __future__ import annotations

from kinframe.exceptions import KinframeError

__all__ = ["OfflineModelError"]


class OfflineModelError(KinframeError):
    """An off-line model cannot be built, read or used as asked."""
