"""Closed-form inverse kinematics for the chapter's robots (section 3.5, homework 5, 6, 8, 9).

:func:`analytic_solver` picks the solver for a robot and frame, or returns ``None`` when no closed
form applies (then use a numeric solver)::

    from kinframe import load_robot
    from kinframe.ik import Target
    from kinframe.ik.analytic import analytic_solver

    robot = load_robot("planar_2r")
    result = analytic_solver(robot).solve(Target([1.2, 0.5, 0.0]))
    result.solutions        # both elbow branches, nearest to q_ref first
"""

from __future__ import annotations

from kinframe.ik.analytic.base import AnalyticSolver, Branch, ClosedForm, NoClosedFormError
from kinframe.ik.analytic.chain import PlanarChain, planar_chain
from kinframe.ik.analytic.planar import (
    PlanarSolver,
    TwoLinkIK,
    planar_2r_ik_batch,
    planar_target,
    two_link_ik,
)
from kinframe.ik.analytic.rhino import (
    RhinoDH,
    RhinoTarget,
    RhinoXRSolver,
    gripper_pitch_roll,
    rhino_target,
)
from kinframe.ik.analytic.roger import (
    ARMS,
    EYE_FRAMES,
    RogerArmSolver,
    VergenceError,
    eyes_to_point,
    look_and_touch,
    point_to_eyes,
)
from kinframe.robot import Robot

__all__ = [
    "AnalyticSolver",
    "Branch",
    "ClosedForm",
    "NoClosedFormError",
    "PlanarChain",
    "PlanarSolver",
    "RhinoDH",
    "RhinoTarget",
    "RhinoXRSolver",
    "RogerArmSolver",
    "TwoLinkIK",
    "VergenceError",
    "analytic_solver",
    "eyes_to_point",
    "gripper_pitch_roll",
    "look_and_touch",
    "planar_2r_ik_batch",
    "planar_chain",
    "planar_target",
    "point_to_eyes",
    "rhino_target",
    "two_link_ik",
]


def analytic_solver(robot: Robot, frame: str | None = None) -> AnalyticSolver | None:
    """The closed-form solver for ``frame`` of ``robot``, or ``None`` when there is none.

    Every candidate reads the structure of the Pinocchio model (joint types, axes and
    placements) and declines a chain it does not solve; the first that accepts is used:

    * :class:`RogerArmSolver`: a hand of a robot with Roger's two verging eyes (the frames
      ``left_eye``/``right_eye`` and ``left_hand``/``right_hand``) on a planar 2R arm;
    * :class:`RhinoXRSolver`: a five-joint waist, shoulder, elbow, wrist-pitch, wrist-roll
      chain placed by DH rows (the Rhino XR's structure, whatever its lengths);
    * :class:`PlanarSolver`: a planar ``R``, ``RP``, ``RR`` or ``RRR`` chain.

    Args:
        robot: the robot.
        frame: the end-effector frame (default frame if ``None``).

    Raises:
        FrameNotFoundError: ``frame`` is not a frame of the model.
    """
    frame = robot.default_frame if frame is None else frame
    robot.frame_id(frame)
    for candidate in _CANDIDATES:
        try:
            return candidate(robot, frame)
        except NoClosedFormError:
            continue
    return None


def _roger_arm(robot: Robot, frame: str) -> RogerArmSolver:
    arm = next((side for side, hand in ARMS.items() if hand == frame), None)
    model = robot.model
    if arm is None or not all(model.existFrame(eye) for eye in EYE_FRAMES):
        raise NoClosedFormError(robot.name, frame, "not a hand of a robot with Roger's eyes")
    return RogerArmSolver(robot, arm)


_CANDIDATES = (_roger_arm, RhinoXRSolver, PlanarSolver)
