"""Kinematic conditioning: singular values, κ, manipulability and the ellipsoids of J Jᵀ.

Chapter sections 3.6.1 and 3.6.3 (Eq. 3.22), Figure 3.11, homework 2(c).

* Homework 2(c): the 2R arm (l1 = l2 = 1 m) at θ = (π/4, π/2): the eigenvalues of J Jᵀ are
  (3 ± √5)/2, σ_i = √e_i, the velocity ellipse has semi-axes √e_i ê_i and the force ellipse
  ê_i / √e_i. The figure (Figure 3.11) is written as a PNG.
* The scalar metrics along θ2 → 0: σ_min, κ = σ_max/σ_min, 1/κ (Eq. 3.22) and
  p = √det(J Jᵀ) all signal the boundary singularity.
* Beyond the plane: the Rhino XR's 3-D position task, and a UR5 at a wrist singularity.

Run: python examples/05_conditioning_metrics.py [--out DIR]
"""

import numpy as np
from _common import output_folder

import kinframe
from kinframe.exceptions import MissingExtraError
from kinframe.metrics import conditioning, jjt_eigen


def main(argv: list[str] | None = None) -> None:
    out = output_folder(__doc__, argv, "the PNG")

    # -- Homework 2(c) ------------------------------------------------------------------------
    arm = kinframe.load_robot("planar_2r")
    q = np.array([np.pi / 4, np.pi / 2])
    J = arm.planar_jacobian(q)
    e, E = jjt_eigen(J)  # eigenpairs of J Jᵀ, largest first (section 3.6.1)
    print("Homework 2(c): θ = (π/4, π/2), J =")
    print(J)
    print(
        f"eigenvalues of J Jᵀ: e = {e}   chapter (3 ± √5)/2 = "
        f"{np.array([(3 + np.sqrt(5)) / 2, (3 - np.sqrt(5)) / 2])}"
    )
    print(f"eigenvectors ê1 = {E[:, 0]}, ê2 = {E[:, 1]}")
    c = conditioning(arm, q)
    print(
        f"σ = √e = {c.singular_values};  κ = {c.condition_number:.4f};  "
        f"1/κ = {c.inverse_condition_number:.4f} (Eq. 3.22);  p = √det(J Jᵀ) = "
        f"{c.manipulability:.4f} (= |det J| = l1 l2 |s2| = 1)"
    )
    print(f"velocity ellipse semi-axes √e_i = {c.velocity.radii} m/s per rad/s")
    print(f"force ellipse semi-axes 1/√e_i = {c.force.radii} N per N·m")

    # -- Approaching the boundary singularity θ2 = 0 -------------------------------------------
    print("\nθ2     σ_min     κ          1/κ      p")
    for theta2 in (np.pi / 2, 1.0, 0.3, 0.1, 0.01, 0.0):
        ck = conditioning(arm, [q[0], theta2])
        print(
            f"{theta2:5.3f}  {ck.min_singular_value:.6f}  {ck.condition_number:9.3f}  "
            f"{ck.inverse_condition_number:.6f} {ck.manipulability:.6f}"
        )

    # -- Other task spaces ----------------------------------------------------------------------
    rhino = kinframe.load_robot("rhino_xr")
    q_rhino = np.array([0.6, -1.7, 0.9, -1.7, 1.1, 0.0])
    cr = conditioning(rhino, q_rhino)  # the Rhino's default task: 3-D tool position
    print(
        f"\nRhino XR, position task: σ = {cr.singular_values} m/rad, κ = "
        f"{cr.condition_number:.3f}, p = {cr.manipulability:.5f}"
    )
    ur5 = kinframe.load_robot("ur5")
    # The full 6×6 task mixes m/rad (linear rows) and rad/rad (angular rows): κ depends on units.
    for q_ur5, what in (
        ([0.3, -1.2, 1.5, -0.8, 1.1, 0.4], "regular"),
        ([0.3, -1.2, 1.5, -0.8, 0.0, 0.4], "wrist singularity q5 = 0"),
    ):
        cu = conditioning(ur5, np.array(q_ur5))
        print(
            f"UR5 {what}: σ = {cu.singular_values}, κ = {cu.condition_number:.3f}, "
            f"p = {cu.manipulability:.5f}"
        )

    # -- Figure 3.11 ------------------------------------------------------------------------------
    try:
        from kinframe.plots import render

        path = out / "fig3_11_velocity_ellipse.png"
        render("fig3.11", path)
        print(f"\nFigure 3.11 written to {path}")
    except MissingExtraError as exc:
        print(f"\nFigure 3.11 skipped: {exc}")


if __name__ == "__main__":
    main()
