"""Resolved-rate control near a singularity, and null-space posture control of a redundant arm.

Chapter sections 3.6.2 (back projection), 3.7.1 (J#, Eqs. 3.23-3.24) and 3.7.2 (SR-inverse,
Eq. 3.26).

* The 2R arm follows a straight line y = 0.6 m from x = 1.0 m out to x = 2.0 m and back; past
  x ≈ 1.9 m the line leaves the workspace (r > l1 + l2 = 2 m), so the arm must stretch through
  the boundary singularity θ2 = 0. With position feedback (K_p = 5 /s):

  - J# (section 3.7.1) tracks exactly while it can, at the price of huge joint speeds;
  - the SR-inverse J* = Jᵀ(J Jᵀ + kI)⁻¹ (Eq. 3.26) bounds the speed and gives up some accuracy;
  - back projection (section 3.6.2) drops the components along singular directions with
    σ_i < σ_t, so ‖θ̇‖ ≤ ‖ẋ_c‖ / σ_t. The rule as written (``escape=False``) lingers at the
    boundary after the path has come back inside, because the only way out is along the dropped
    direction; the default also executes the components that lead out of the singular region.

* The planar 3R arm (redundant for x, y) follows a circle from a poorly conditioned posture:
  θ̇ = J#ẋ alone lets the manipulability sag, θ̇ = J#ẋ + (I − J#J) K ∂p/∂θ (Eqs. 3.23-3.24)
  climbs p = √det(J Jᵀ) along the self-motion without disturbing the endpoint.

Every run is :func:`kinframe.controllers.track` (simulation, fixed step dt = 10 ms). A PNG of
joint speed, tracking error and manipulability over time is written to ``--out``.

Run: python examples/06_resolved_rate_controllers.py [--out DIR]
"""

import numpy as np
from _common import new_figure, output_folder, save_figure

import kinframe
from kinframe.controllers import (
    BackProjectionController,
    NullspaceController,
    PseudoinverseController,
    SRInverseController,
    track,
)
from kinframe.ik import solve_ik
from kinframe.redundancy import project_onto_task

DT = 0.01  # control period [s]


def out_and_back(t: float) -> tuple[np.ndarray, np.ndarray]:
    """x_des(t), ẋ_des(t): from (1.0, 0.6) m to (2.0, 0.6) m and back in 2 s (cosine profile)."""
    start, end, period = np.array([1.0, 0.6]), np.array([2.0, 0.6]), 2.0
    s = 0.5 * (1.0 - np.cos(2 * np.pi * t / period))
    s_dot = np.pi / period * np.sin(2 * np.pi * t / period)
    return start + s * (end - start), s_dot * (end - start)


def circle(t: float) -> tuple[np.ndarray, np.ndarray]:
    """x_des(t), ẋ_des(t): a circle of radius 0.4 m about (1.2, 0.6) m, once in 4 s."""
    centre, radius, omega = np.array([1.2, 0.6]), 0.4, 2 * np.pi / 4.0
    c, s = np.cos(omega * t), np.sin(omega * t)
    return centre + radius * np.array([c, s]), radius * omega * np.array([-s, c])


def main(argv: list[str] | None = None) -> None:
    out = output_folder(__doc__, argv, "the PNG")

    # -- 2R: through the boundary singularity ----------------------------------------------------
    arm = kinframe.load_robot("planar_2r")
    q0 = solve_ik(arm, out_and_back(0.0)[0]).q  # start on the path (elbow-down branch)
    controllers = {
        "J# (pseudoinverse)": PseudoinverseController(feedback_gain=5.0),
        "SR-inverse, k = 0.01": SRInverseController(k=1e-2, feedback_gain=5.0),
        "back projection, σ_t = 0.05": BackProjectionController(sigma_threshold=0.05),
        "back projection, escape=False": BackProjectionController(0.05, escape=False),
    }
    runs = {}
    print("2R arm, y = 0.6 m, x: 1.0 -> 2.0 -> 1.0 m in 2 s (out of reach past x = 1.908 m)")
    print(
        f"{'controller':32s} {'max ‖θ̇‖ [rad/s]':>17s} {'max error [m]':>14s} "
        f"{'final error [m]':>16s} {'min σ':>7s} {'time σ < 0.05 [s]':>18s}"
    )
    for name, controller in controllers.items():
        run = track(arm, controller, out_and_back, q0=q0, dt=DT, duration=2.0)
        runs[name] = run
        m = run.metrics
        print(
            f"{name:32s} {m['joint_speed'].max():17.2f} {m['tracking_error'].max():14.4f} "
            f"{m['tracking_error'][-1]:16.2e} {m['sigma_min'].min():7.4f} "
            f"{DT * np.count_nonzero(m['sigma_min'] < 0.05):18.2f}"
        )

    # -- 3R: null-space manipulability (Eqs. 3.23-3.24) -------------------------------------------
    arm3 = kinframe.load_robot("planar_3r")
    # A folded start posture with the endpoint on the circle: Gauss-Newton onto x_des(0).
    goal = arm3.fk(arm3.neutral()).copy()
    goal[:2, 3] = circle(0.0)[0]
    q0_3r, _ = project_onto_task(arm3, np.array([0.9, 0.1, -2.4]), goal, task="planar")
    print(f"\n3R arm, circle r = 0.4 m about (1.2, 0.6) m in 4 s, from q0 = {q0_3r} rad")
    print(
        f"{'controller':32s} {'p(0)':>7s} {'min p':>7s} {'mean p':>7s} {'p(end)':>7s} "
        f"{'max error [m]':>14s}"
    )
    posture_runs = {}
    for name, controller in {
        "J# only": PseudoinverseController(feedback_gain=5.0),
        "J# + null-space ∂p/∂θ, K = 5": NullspaceController(
            "manipulability", gain=5.0, feedback_gain=5.0
        ),
    }.items():
        run = track(arm3, controller, circle, q0=q0_3r, dt=DT, duration=4.0)
        posture_runs[name] = run
        p = run.metrics["manipulability"]
        print(
            f"{name:32s} {p[0]:7.3f} {p.min():7.3f} {p.mean():7.3f} {p[-1]:7.3f} "
            f"{run.metrics['tracking_error'].max():14.2e}"
        )

    # -- The plot ---------------------------------------------------------------------------------
    fig = new_figure(8, 9)
    if fig is None:
        return
    speed_ax, error_ax, p_ax = fig.subplots(3, 1)
    for name, run in runs.items():
        speed_ax.semilogy(run.t, run.metrics["joint_speed"], label=name)
        error_ax.plot(run.t, run.metrics["tracking_error"], label=name)
    for name, run in posture_runs.items():
        p_ax.plot(run.t, run.metrics["manipulability"], label=name)
    speed_ax.set_ylim(1e-3, None)  # the arm starts at rest: θ̇(0) = 0
    speed_ax.set_ylabel("‖θ̇‖ [rad/s]")
    error_ax.set_ylabel("tracking error [m]")
    p_ax.set_ylabel("3R manipulability p [m²]")
    for ax in (speed_ax, error_ax, p_ax):
        ax.set_xlabel("t [s]")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    speed_ax.set_title("2R through the boundary singularity (sections 3.6.2, 3.7.1, 3.7.2)")
    p_ax.set_title("3R null-space manipulability ascent (Eqs. 3.23-3.24)")
    save_figure(fig, out / "resolved_rate_controllers.png")


if __name__ == "__main__":
    main()
