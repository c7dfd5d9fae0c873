"""kinframe: model-driven robot kinematics on Pinocchio.

Load a robot (a chapter robot by name, any URDF, or example-robot-data), then ask for poses,
Jacobians, inverse kinematics and conditioning metrics::

    import kinframe
    robot = kinframe.load_robot("planar_2r")
    T = robot.fk([0.3, 1.2])                 # 4×4 pose of the default frame in the world
    J = robot.planar_jacobian([0.3, 1.2])    # the chapter's 2×2 Jacobian (Eq. 3.21)
    result = kinframe.solve_ik(robot, [1.2, 0.8])   # both elbow branches (Figure 3.9)
"""

from kinframe.chain import Chain
from kinframe.exceptions import (
    ConfigurationError,
    FrameNotFoundError,
    JointNotFoundError,
    KinframeError,
    MissingExtraError,
    NotConnectedError,
    RobotNotFoundError,
    TransformError,
    UnreachableTargetError,
    URDFError,
)
from kinframe.frame_graph import FrameGraph
from kinframe.ik import IKReason, IKResult, StopCause, Target, solve_ik
from kinframe.loading import available_robot_names, load_robot
from kinframe.registry import BUNDLED, RobotSpec, bundled_names, example_robot_data_names
from kinframe.robot import Robot
from kinframe.trajectory import Trajectory
from kinframe.transforms import (
    complete_transform,
    compose,
    from_se3,
    inverse,
    rot,
    rotx,
    roty,
    rotz,
    to_se3,
    trans,
    transform_point,
)

__version__ = "0.1.0"

__all__ = [
    "BUNDLED",
    "Chain",
    "ConfigurationError",
    "FrameGraph",
    "FrameNotFoundError",
    "IKReason",
    "IKResult",
    "JointNotFoundError",
    "KinframeError",
    "MissingExtraError",
    "NotConnectedError",
    "Robot",
    "RobotNotFoundError",
    "RobotSpec",
    "StopCause",
    "Target",
    "Trajectory",
    "TransformError",
    "URDFError",
    "UnreachableTargetError",
    "available_robot_names",
    "bundled_names",
    "complete_transform",
    "compose",
    "example_robot_data_names",
    "from_se3",
    "inverse",
    "load_robot",
    "rot",
    "rotx",
    "roty",
    "rotz",
    "solve_ik",
    "to_se3",
    "trans",
    "transform_point",
]
