"""Motion: timed joint trajectories and Cartesian paths of the tool.

* :func:`joint_trajectory` / :class:`JointTrajectory` (:mod:`kinframe.motion.joint`): joint
  motion through waypoints within velocity, acceleration and jerk limits (toppra, ruckig).
* :func:`line`, :func:`arc`, :func:`arc_through` / :class:`CartesianPath` and
  :func:`plan_cartesian` (:mod:`kinframe.motion.cartesian`): straight lines and arcs of the tool
  tracked by the chapter's resolved-rate controllers, FK-checked, or refused (:class:`PathRefused`).
"""

from kinframe.motion.cartesian import (
    CONTROLLERS,
    CartesianPath,
    CartesianPlan,
    CartesianPlanError,
    PathRefused,
    arc,
    arc_through,
    line,
    plan_cartesian,
)
from kinframe.motion.joint import (
    JointLimits,
    JointTrajectory,
    JointTrajectoryError,
    joint_trajectory,
)

# --- Cartesian paths (kinframe.motion.cartesian): exports go here ------------------------------
# --- end of Cartesian paths -------------------------------------------------------------------

__all__ = [
    "CONTROLLERS",
    "CartesianPath",
    "CartesianPlan",
    "CartesianPlanError",
    "JointLimits",
    "JointTrajectory",
    "JointTrajectoryError",
    "PathRefused",
    "arc",
    "arc_through",
    "joint_trajectory",
    "line",
    "plan_cartesian",
]
