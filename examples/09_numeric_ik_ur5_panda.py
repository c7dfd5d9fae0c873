"""Numeric inverse kinematics for any URDF: a UR5 and a 7-DOF Panda from example-robot-data.

Chapter sections 3.6-3.7: Jacobian iterations Δθ = J⁺ e with J⁺ the pseudoinverse J#
(section 3.7.1), the SR-inverse (Eq. 3.26) or damped least squares, and the null-space
objective of Eqs. 3.23-3.24 for a redundant arm.

* UR5, a pose goal: the three step rules from the middle of the joint ranges, each solution
  checked by Pinocchio FK; several distinct solutions by restarts, compared with the closed
  form's eight (the ``fast-ik`` extra); a goal out of reach.
* Panda (fingers locked, 7 joints), a position goal from a stretched posture: 4 redundant
  joints; ascending the manipulability in the null space gives a better-conditioned answer for
  the same endpoint.

Runs are deterministic: a fixed seed for the random restarts and no wall-clock budget.

Run: python examples/09_numeric_ik_ur5_panda.py
"""

import numpy as np

import kinframe
from kinframe.ik import Target, closed_form_solver, solve_ik
from kinframe.metrics import manipulability, manipulability_gradient

DETERMINISTIC = {"seed": 0, "time_budget": None}  # same answer on every machine


def main() -> None:
    np.set_printoptions(precision=4, suppress=True)

    # -- UR5: one pose, three step rules --------------------------------------------------------
    ur5 = kinframe.load_robot("ur5")
    goal = ur5.fk(np.array([0.3, -1.2, 1.5, -0.8, 1.1, 0.4])).copy()  # a reachable pose
    print(f"UR5 {ur5.default_frame} goal: position {goal[:3, 3]} m")
    for method in ("dls", "sr", "pinv"):
        result = solve_ik(ur5, goal, method=method, **DETERMINISTIC)
        check = np.abs(ur5.fk(result.q) - goal).max()
        print(
            f"  {method:4s}: {result.iterations:3d} iterations, {result.restarts} "
            f"restarts, errors {result.position_error:.1e} m / {result.orientation_error:.1e} "
            f"rad, FK check {check:.1e}, q = {result.q}"
        )

    # Several distinct solutions by restarts, against the closed form where it is installed.
    several = solve_ik(ur5, goal, method="dls", n_solutions=8, restarts=60, **DETERMINISTIC)
    print(
        f"  restarts found {len(several.solutions)} distinct solutions in "
        f"{several.restarts} restarts ({several.iterations} iterations)"
    )
    if closed_form_solver(ur5) is not None:
        exact = solve_ik(ur5, goal, method="analytic").solutions
        # Nearest closed-form solution to each numeric one, angles compared modulo 2π.
        gaps = [
            min(np.abs(np.angle(np.exp(1j * (q - qe)))).max() for qe in exact)
            for q in several.solutions
        ]
        print(
            f"  each matches one of the {len(exact)} closed-form solutions to {max(gaps):.1e} rad"
        )
    far = solve_ik(ur5, Target([2.0, 0.0, 0.3]), method="dls", **DETERMINISTIC)
    print(f"  goal (2, 0, 0.3) m: {far.message}")

    # -- Panda: a redundant arm and its null space ------------------------------------------------
    panda = kinframe.load_robot(
        "panda", locked_joints=("panda_finger_joint1", "panda_finger_joint2")
    )
    target = Target([0.5, 0.0, 0.4])  # hand position only: 3 task rows for 7 joints
    q0 = np.array([0.0, 0.0, 0.0, -0.3, 0.0, 0.5, 0.0])  # nearly stretched: poorly conditioned
    print(
        f"\nPanda ({panda.nv} joints) {panda.default_frame} to {target.position} m from q0 = {q0}"
    )

    def p(q: np.ndarray) -> float:
        return manipulability(panda.task_jacobian(q, task="position"))

    plain = solve_ik(panda, target, q0=q0, **DETERMINISTIC)
    print(
        f"  J⁺ only:          p = {p(plain.q):.4f} m³, error {plain.position_error:.1e} m, "
        f"q = {plain.q}"
    )
    climbed = solve_ik(
        panda,
        target,
        q0=q0,
        # κ = K ∂p/∂θ (Eq. 3.24), projected into the null space (Eq. 3.23) once the goal is met
        nullspace_gradient=lambda q: manipulability_gradient(panda, q, task="position"),
        nullspace_gain=5.0,
        **DETERMINISTIC,
    )
    print(
        f"  + null-space ∂p:  p = {p(climbed.q):.4f} m³, error {climbed.position_error:.1e} m, "
        f"q = {climbed.q}"
    )
    print(
        f"  both within the joint limits: {panda.within_limits(plain.q)}, "
        f"{panda.within_limits(climbed.q)}"
    )


if __name__ == "__main__":
    main()
