"""The reachable workspace of a planar frame: its outer and inner boundary (Figure 3.7).

The boundary is the radial max / min per polar-angle bin around the first joint of the sampled
positions, kept with a sub-sample of the point cloud for plots.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from kinframe.robot import Robot
from kinframe.workspace.base import WorkspaceError, angle_bins
from kinframe.workspace.kinematics import planar_kinematics
from kinframe.workspace.sampling import PlanarSampler, Sampling, SamplingOptions, draw_chunk

if TYPE_CHECKING:
    from typing_extensions import Unpack

__all__ = ["PlanarWorkspace", "planar_workspace"]


@dataclass(frozen=True)
class PlanarWorkspace:
    """Reachable workspace of a planar frame, summarised around the first joint.

    Attributes:
        centre: world x–y of the first joint [m] (the polar origin).
        angles: polar angle of each bin centre [rad], shape (bins,), in [−π, π).
        outer: largest sampled distance from ``centre`` per bin [m] (NaN for an empty bin).
        inner: smallest sampled distance per bin [m] (NaN for an empty bin).
        points: a uniform sub-sample of the sampled positions (M, 2) [m], for plots.
        n_samples: how many configurations were sampled.
    """

    centre: np.ndarray
    angles: np.ndarray
    outer: np.ndarray
    inner: np.ndarray
    points: np.ndarray
    n_samples: int

    @property
    def outer_radius(self) -> float:
        """Largest sampled radius [m] over all bins."""
        return float(np.nanmax(self.outer))

    @property
    def inner_radius(self) -> float:
        """Smallest sampled radius [m] over all bins."""
        return float(np.nanmin(self.inner))

    def boundary(self, which: str = "outer") -> np.ndarray:
        """The ``"outer"`` or ``"inner"`` boundary curve as world x–y points (bins, 2) [m]."""
        if which not in ("outer", "inner"):
            raise WorkspaceError(f"boundary is 'outer' or 'inner', got {which!r}")
        r = self.outer if which == "outer" else self.inner
        return self.centre + r[:, None] * np.stack([np.cos(self.angles), np.sin(self.angles)], 1)


def planar_workspace(
    robot: Robot,
    frame: str | None = None,
    *,
    bins: int = 360,
    max_points: int = 50_000,
    **options: Unpack[SamplingOptions],
) -> PlanarWorkspace:
    """Sample the reachable workspace of a planar robot and extract its boundary radii.

    Args:
        robot: a planar robot (see :func:`~kinframe.workspace.planar_kinematics`).
        frame: the frame (the robot's default if ``None``).
        bins: polar-angle bins of the boundary curves.
        max_points: size of the kept point cloud.
        **options: :class:`~kinframe.workspace.SamplingOptions` (n_samples, default 10⁶; seed,
            respect_limits, chunk_size, where the chunks run).

    For the 2R arm the outer radius tends to l1 + l2 (θ2 = 0) and the inner to |l1 − l2|
    (θ2 = π), Figure 3.7.
    """
    if not (isinstance(bins, int) and bins >= 4):
        raise WorkspaceError(f"bins must be an integer ≥ 4, got {bins!r}")
    kin = planar_kinematics(robot, frame)
    sampling = Sampling.of(options, 1_000_000)
    n_samples = sampling.n_samples
    outer = np.full(bins, -np.inf)
    inner = np.full(bins, np.inf)
    keep = min(int(max_points), n_samples)
    stride = max(1, n_samples // max(keep, 1))
    kept: dict[int, np.ndarray] = {}
    centre = kin.base
    for i, (p, _) in sampling.map(draw_chunk, PlanarSampler.of(kin, sampling)):
        d = p - centre
        r = np.hypot(d[:, 0], d[:, 1])
        b = angle_bins(np.arctan2(d[:, 1], d[:, 0]), bins)
        np.maximum.at(outer, b, r)
        np.minimum.at(inner, b, r)
        kept[i] = p[::stride]
    points = np.concatenate([kept[i] for i in sorted(kept)])[:keep]
    outer[~np.isfinite(outer)] = np.nan
    inner[~np.isfinite(inner)] = np.nan
    angles = -math.pi + (np.arange(bins) + 0.5) * (math.tau / bins)
    return PlanarWorkspace(centre, angles, outer, inner, points, n_samples)
