"""Inverse kinematics: analytic solvers for the chapter's robots, numeric solvers for any URDF.

``solve_ik(robot, target)`` picks a closed form when one applies to the robot and frame and a
numeric solver otherwise; every solver returns an :class:`IKResult`.
"""

from kinframe.ik.base import REASONS, IKReason, IKResult, StopCause, Target
from kinframe.ik.family import solution_family
from kinframe.ik.inputs import IKInput, IKInputError
from kinframe.ik.numeric import solve_numeric, solve_numeric_batch
from kinframe.ik.solve import METHODS, as_target, closed_form_solver, solve_ik

__all__ = [
    "METHODS",
    "REASONS",
    "IKInput",
    "IKInputError",
    "IKReason",
    "IKResult",
    "StopCause",
    "Target",
    "as_target",
    "closed_form_solver",
    "solution_family",
    "solve_ik",
    "solve_numeric",
    "solve_numeric_batch",
]
