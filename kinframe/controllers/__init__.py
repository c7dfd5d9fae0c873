"""Resolved-rate controllers (sections 3.6–3.7): desired endpoint velocity ẋ and q ↦ θ̇.

Controllers compute only; :func:`~kinframe.controllers.loop.track` integrates one along a
path in simulation, optionally through a
:class:`~kinframe.controllers.collision.CollisionAvoidance` distance damper.
"""

from kinframe.controllers.back_projection import BackProjectionController
from kinframe.controllers.base import (
    Controller,
    ControllerError,
    ControlState,
    SingularityError,
    task_coordinates,
    task_error,
)
from kinframe.controllers.collision import CollisionAvoidance, DistanceConstraints, project_onto
from kinframe.controllers.inverse_jacobian import InverseJacobianController
from kinframe.controllers.loop import Tracking, track
from kinframe.controllers.nullspace import (
    CustomObjective,
    JointLimitDistance,
    Manipulability,
    NullspaceController,
    Objective,
)
from kinframe.controllers.pseudoinverse import PseudoinverseController, pseudoinverse
from kinframe.controllers.sr_inverse import SRInverseController, sr_inverse

__all__ = [
    "BackProjectionController",
    "CollisionAvoidance",
    "ControlState",
    "Controller",
    "ControllerError",
    "CustomObjective",
    "DistanceConstraints",
    "InverseJacobianController",
    "JointLimitDistance",
    "Manipulability",
    "NullspaceController",
    "Objective",
    "PseudoinverseController",
    "SRInverseController",
    "SingularityError",
    "Tracking",
    "project_onto",
    "pseudoinverse",
    "sr_inverse",
    "task_coordinates",
    "task_error",
    "track",
]
