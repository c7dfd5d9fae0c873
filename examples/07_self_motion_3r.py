"""The self-motion manifold of the planar 3R arm (Figures 3.13 and 3.14).

Chapter section 3.7. The 3R arm (l = 1.0, 0.8, 0.6 m, ``urdf/planar_3r.urdf``) has three joints
for a two-dimensional task (x, y): its 2×3 Jacobian has a null space, and joint motions in it
move the arm without moving the endpoint.

* The chapter's null vector θ̇_null = [l2 l3 s3, −l2 l3 s3 − l1 l3 s23, l1 l2 s2 + l1 l3 s23]
  against the SVD null space of Pinocchio's Jacobian.
* The trace: follow θ̇_null from θ = (0, 1.2, 1.0) rad, re-projecting onto the endpoint by
  Gauss–Newton at each step; the manifold closes on itself, and the endpoint drift stays at
  round-off.
* Along the loop the manipulability p = √det(J Jᵀ) varies; an ascent along the self-motion
  (Eqs. 3.23-3.24 with ẋ = 0) finds its maximum.
* Figures 3.13 (arms on the self-motion) and 3.14 (the loop in joint space) as PNGs.

Run: python examples/07_self_motion_3r.py [--out DIR]
"""

import numpy as np
from _common import output_folder

import kinframe
from kinframe.exceptions import MissingExtraError
from kinframe.metrics import manipulability, manipulability_gradient
from kinframe.redundancy import (
    ascend_self_motion,
    null_space,
    planar_3r_null_vector,
    trace_self_motion,
)


def main(argv: list[str] | None = None) -> None:
    out = output_folder(__doc__, argv, "the PNGs")

    arm = kinframe.load_robot("planar_3r")
    lengths = (1.0, 0.8, 0.6)  # l1, l2, l3 of urdf/planar_3r.urdf [m]
    q0 = np.array([0.0, 1.2, 1.0])

    # -- The chapter's null vector (section 3.7) -------------------------------------------------
    J = arm.planar_jacobian(q0)
    v = planar_3r_null_vector(q0, lengths)
    print(f"θ = {q0} rad, endpoint {arm.position(q0)[:2]} m")
    print(f"chapter θ̇_null = {v}, J θ̇_null = {J @ v}")
    print(f"unit θ̇_null = {v / np.linalg.norm(v)}; SVD null space of J = {null_space(J)[:, 0]}")

    # -- Trace the self-motion manifold (Figure 3.14) -------------------------------------------
    trace = trace_self_motion(
        arm, q0, step=0.01, tangent=lambda q: planar_3r_null_vector(q, lengths)
    )
    print(
        f"\ntrace: {len(trace)} configurations, closed loop: {trace.closed}, "
        f"stopped by: {', '.join(trace.stops)}"
    )
    print(f"joint-space length {trace.length:.4f} rad, endpoint drift {trace.position_drift:.1e} m")
    svd_trace = trace_self_motion(arm, q0, step=0.02)  # the same manifold from the SVD null space
    print(f"with the SVD null space instead (step 0.02 rad): length {svd_trace.length:.4f} rad")
    print("configurations on the loop (Figure 3.13):")
    for k in np.linspace(0, len(trace) - 1, 6, endpoint=False).astype(int):
        q = trace.q[k]
        print(f"  s = {trace.arc_length[k]:6.3f} rad: θ = {q}  endpoint {arm.position(q)[:2]} m")

    # -- The most manipulable configuration of the manifold ------------------------------------
    p = np.array([manipulability(arm.planar_jacobian(q)) for q in trace.q])
    print(
        f"\nmanipulability along the loop: min {p.min():.4f}, max {p.max():.4f} m² "
        f"(at θ = {trace.q[p.argmax()]})"
    )
    q_best, iterations = ascend_self_motion(
        arm,
        q0,
        trace.goal,
        lambda q: manipulability(arm.planar_jacobian(q)),
        lambda q: manipulability_gradient(arm, q, task="planar"),  # from Pinocchio's Hessians
    )
    print(
        f"ascent along the self-motion: θ = {q_best} after {iterations} steps, "
        f"p = {manipulability(arm.planar_jacobian(q_best)):.6f} m², endpoint "
        f"{arm.position(q_best)[:2]} m"
    )

    # -- Figures 3.13 and 3.14 --------------------------------------------------------------------
    try:
        from kinframe.plots import render

        for name in ("fig3.13", "fig3.14"):
            path = out / f"{name.replace('.', '_')}.png"
            render(name, path)
            print(f"Figure {name[3:]} written to {path}")
    except MissingExtraError as exc:
        print(f"figures skipped: {exc}")


if __name__ == "__main__":
    main()
