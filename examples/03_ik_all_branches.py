"""Closed-form inverse kinematics: every branch, and why a target has none.

Chapter section 3.5.1 (Figures 3.8 and 3.9, Eqs. 3.13-3.18), section 3.4 (workspace
boundaries), homework 9 (the Rhino XR) and section 3.5's multiple solutions (a UR5's eight).

* The 2R arm (Figure 3.9): the algorithm's intermediate quantities, both elbow branches inside
  the workspace, one on the boundary r = l1 + l2, none out of reach, and infinitely many at the
  base (l1 = l2).
* The Rhino XR: a tool position with gripper pitch and roll has up to four branches (front/back
  waist × elbow up/down); a pose whose approach axis leaves the arm's vertical plane has none.
* The UR5: the eight closed-form solutions of one pose by subproblem decomposition (the
  ``fast-ik`` extra); without it ``solve_ik`` falls back to one numeric solution.

Every solution is checked by Pinocchio forward kinematics.

Run: python examples/03_ik_all_branches.py
"""

import numpy as np

import kinframe
from kinframe.ik import closed_form_solver, solve_ik
from kinframe.ik.analytic import gripper_pitch_roll, rhino_target, two_link_ik
from kinframe.transforms import rotx


def show(result: kinframe.IKResult, robot: kinframe.Robot, goal: np.ndarray) -> None:
    """Print each solution with its branch label and its FK error."""
    # The chapter's closed forms label their branches ("elbow up", …); other solvers do not.
    labels = result.details.get("branches") or [
        f"solution {k + 1}" for k in range(len(result.solutions))
    ]
    for q, label in zip(result.solutions, labels, strict=True):
        T = robot.fk(q)
        # A 4×4 goal is checked as a pose; a position goal by the position only.
        error = np.abs(T - goal).max() if goal.shape == (4, 4) else np.abs(T[:3, 3] - goal).max()
        print(f"    {label:18s} q = {q}   FK error {error:.1e}")


def main() -> None:
    np.set_printoptions(precision=4, suppress=True)

    # -- The 2R arm, Figure 3.9 -----------------------------------------------------------------
    arm = kinframe.load_robot("planar_2r")
    x, y = 1.2, 0.8
    steps = two_link_ik(x, y, 1.0, 1.0)  # the algorithm with its intermediate quantities
    print(f"2R arm, goal ({x}, {y}) m (Figure 3.9):")
    print(f"  c2 = (x² + y² − l1² − l2²) / (2 l1 l2) = {steps.c2:.4f}")
    print(f"  s2± = ±√(1 − c2²) = {np.array(steps.s2)},  θ2 = {np.array(steps.theta2)} rad")
    print(f"  k1 = l1 + l2 c2 = {steps.k1:.4f} m (Eq. 3.13)")
    print(f"  k2 = l2 s2 = {np.array(steps.k2)} m (Eq. 3.14)")
    print(f"  θ1 = atan2(y, x) − atan2(k2, k1) = {np.array(steps.theta1)} rad (Eqs. 3.15-3.18)")
    goals = {
        "inside the workspace": np.array([x, y, 0.0]),
        "on the outer boundary r = 2 m": np.array([np.sqrt(2.0), np.sqrt(2.0), 0.0]),
        "out of reach": np.array([2.5, 0.0, 0.0]),
        "at the base (l1 = l2)": np.array([0.0, 0.0, 0.0]),
    }
    for what, goal in goals.items():
        result = solve_ik(arm, goal, method="analytic")
        print(
            f"  {what}: {len(result.solutions)} solution(s)"
            + (f" — {result.message}" if result.reason else "")
        )
        show(result, arm, goal)
        if result.family:
            print(
                f"    a sample of {len(result.family)} configurations of the family (result.family)"
            )

    # -- The Rhino XR (homework 9) ----------------------------------------------------------------
    rhino = kinframe.load_robot("rhino_xr")
    q_demo = np.array([0.6, -1.7, 0.9, -1.7, 1.1, 0.0])  # waist … wrist roll [rad], gripper [m]
    position = rhino.position(q_demo)
    pitch, roll = gripper_pitch_roll(rhino, q_demo)
    result = solve_ik(rhino, rhino_target(position, pitch, roll))
    print(
        f"\nRhino XR, tool at {position} m, pitch {pitch:.4f} rad, roll {roll:.4f} rad: "
        f"{len(result.solutions)} branches ({result.method})"
    )
    show(result, rhino, rhino.fk(q_demo))
    # Five joints cannot reach every orientation: tilt the approach axis out of the arm's plane.
    tilted = rhino.fk(q_demo) @ rotx(0.2)
    result = solve_ik(rhino, tilted)
    print(f"  tilted pose: {result.message}")
    print(
        f"  {len(result.details['nearest'])} solutions reach the nearest orientation "
        "(details['nearest'])"
    )

    # -- The UR5: up to eight solutions -------------------------------------------------------
    ur5 = kinframe.load_robot("ur5")
    q_ur5 = np.array([0.3, -1.2, 1.5, -0.8, 1.1, 0.4])
    goal = ur5.fk(q_ur5).copy()
    if closed_form_solver(ur5) is None:
        print(
            "\nUR5: the closed form needs the fast-ik extra (pip install 'kinframe[fast-ik]');"
            " solving numerically instead"
        )
    result = solve_ik(ur5, goal, q0=q_ur5)
    print(
        f"\nUR5, pose of tool0 at {goal[:3, 3]} m: {len(result.solutions)} solutions "
        f"({result.method}), nearest to q0 first"
    )
    show(result, ur5, goal)


if __name__ == "__main__":
    main()
