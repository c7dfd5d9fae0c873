"""Numeric inverse kinematics for any URDF: Jacobian iterations with restarts (sections 3.6–3.7).

:func:`solve_numeric` drives one frame of a :class:`~kinframe.Robot` to a
:class:`~kinframe.ik.base.Target` by repeated linearisation, dx = J dθ;
:func:`solve_numeric_batch` solves many goals at once. The work is done by a
:class:`NumericSolver`, which holds everything that depends only on the robot and the frame
(its own Pinocchio data, limits, the chain, the seed library) and is cached per (robot, frame)
in ``robot.solver_cache`` by :func:`numeric_solver`. How it searches is one
:class:`NumericOptions`, validated once when built; the defaults are deterministic (a fixed
seed, no time budget).

One module per concept:

* :mod:`~kinframe.ik.numeric.options`: the options and their checks.
* :mod:`~kinframe.ik.numeric.task`: the goal, its error e and Jacobian, the FK check.
* :mod:`~kinframe.ik.numeric.limits`: joint limits (wrap, clip, joints held on a limit).
* :mod:`~kinframe.ik.numeric.steps`: the step rules (pinv, sr, the Levenberg–Marquardt step
  that the single and the batch solves share).
* :mod:`~kinframe.ik.numeric.descent`: one attempt from one start, and the null-space ascent.
* :mod:`~kinframe.ik.numeric.starts`: the caller's guess, the seed library, the restarts.
* :mod:`~kinframe.ik.numeric.search`: attempts until enough solutions or no restarts left.
* :mod:`~kinframe.ik.numeric.results`: the :class:`~kinframe.ik.base.IKResult` of each end.
* :mod:`~kinframe.ik.numeric.solver`: :class:`NumericSolver`, its cache, :func:`solve_numeric`.
* :mod:`~kinframe.ik.numeric.batch`: :func:`solve_numeric_batch`, the goals in lockstep.

Joints held: ``locked_joints`` keeps some joints at their value in ``q0`` (their Jacobian
columns are zeroed), the other joints solve the goal. Joints that cannot move the frame (off
its chain, and not the leader of a mimic joint on it) are always held.
"""

from kinframe.ik.numeric.batch import solve_numeric_batch
from kinframe.ik.numeric.options import METHODS, NumericIKError, NumericOptions
from kinframe.ik.numeric.solver import NumericSolver, numeric_solver, solve_numeric

__all__ = [
    "METHODS",
    "NumericIKError",
    "NumericOptions",
    "NumericSolver",
    "numeric_solver",
    "solve_numeric",
    "solve_numeric_batch",
]
