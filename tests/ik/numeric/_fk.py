"""What every numeric IK test checks a solution with: forward kinematics."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

POS_TOL, ROT_TOL = 1e-6, 1e-5  # what every reported solution must satisfy, checked by FK


def fk_errors(robot, q, frame, target):
    """Position [m] and rotation [rad] distance of ``frame`` at ``q`` from ``target``."""
    T = robot.fk(q, frame)
    position = np.linalg.norm(T[:3, 3] - target.position)
    if target.rotation is None:
        return position, 0.0
    return position, np.linalg.norm(pin.log3(T[:3, :3].T @ target.rotation))
