"""The maximum-manipulability off-line IK model of a finger, and the postural Jacobian.

Chapter section 3.6.3, Figures 3.1 and 3.12 (the Utah/MIT finger's three distal joints,
``urdf/utah_mit_finger.urdf``; phalanges 43/33/26 mm, our choice).

* Figure 3.1: for each 2 mm cell of the fingertip plane, the sampled finger configuration with
  the largest p = √det(J Jᵀ), joint limits ignored as in the chapter. The model is an IK
  answer by table look-up.
* The same model within the joint limits answers a query, which the numeric solver then
  polishes so the fingertip is exactly at the point and p is maximal there; the model is saved
  as ``.npz`` and read back.
* The postural Jacobian dM/dθ_arm = (∂M/∂x) fR_arm (∂X/∂θ_arm): a 3R arm carrying the finger
  (``urdf/finger_on_arm.urdf``) moves so the finger climbs the manipulability field while the
  fingertip stays put, Δθ_arm = K_m dM/dθ_arm (one trajectory of Figure 3.12).

A PNG of the field with the postural trajectory is written to ``--out``.

Run: python examples/08_offline_model_and_postural.py [--out DIR]
"""

import numpy as np
from _common import new_figure, output_folder, save_figure

import kinframe
from kinframe.metrics import manipulability
from kinframe.offline import build_manipulability_model, load_model
from kinframe.postural import PosturalController

SAMPLES = 300_000  # sampled finger configurations (the figures of kinframe plot use 4e6)


def main(argv: list[str] | None = None) -> None:
    out = output_folder(__doc__, argv, "the outputs")
    finger = kinframe.load_robot("utah_mit_finger")

    # -- Figure 3.1: the chapter's model (joint limits ignored) -----------------------------------
    field = build_manipulability_model(
        finger, cell_size=0.002, n_samples=SAMPLES, seed=0, respect_limits=False
    )
    centre, p_best, q_best = field.best()
    print(
        f"Figure 3.1 model: {field.shape[0]}×{field.shape[1]} cells of 2 mm, "
        f"{field.covered.sum()} reached by {SAMPLES} samples"
    )
    print(
        f"most manipulable cell at {centre} m (r = {1e3 * np.linalg.norm(centre):.1f} mm): "
        f"p = {p_best * 1e3:.4f}e-3 m², θ = {q_best} rad"
    )

    # -- Look-up and refinement within the joint limits --------------------------------------------
    model = build_manipulability_model(
        finger, cell_size=0.002, n_samples=SAMPLES, seed=0, respect_limits=True
    )
    x, y = 0.05, 0.06
    q_table = model.query(x, y)  # a table look-up: the best sample of the cell
    tip = finger.position(q_table)[:2]
    print(
        f"\nquery ({x}, {y}) m: θ = {q_table} rad, fingertip {tip} m "
        f"(cell error {1e3 * np.linalg.norm(tip - [x, y]):.2f} mm), p = "
        f"{manipulability(finger.planar_jacobian(q_table)) * 1e3:.4f}e-3 m²"
    )
    # Numeric IK from the table's answer, then the p ascent along the self-motion: the fingertip
    # is now exactly at (x, y), where p may differ from that of the sample, which sat up to a
    # cell away.
    refined = model.refine(finger, x, y)
    print(
        f"refined: θ = {refined.q} rad, fingertip error {refined.position_error:.1e} m, p = "
        f"{manipulability(finger.planar_jacobian(refined.q)) * 1e3:.4f}e-3 m², within limits: "
        f"{finger.within_limits(refined.q)}"
    )
    path = model.save(out / "utah_mit_finger_model.npz")
    same = np.array_equal(load_model(path).q, model.q, equal_nan=True)
    print(f"saved to {path}; read back identical: {same}")

    # -- The postural Jacobian (Figure 3.12) ------------------------------------------------------
    robot = kinframe.load_robot("finger_on_arm")
    controller = PosturalController(robot, finger_frame="palm", gain=0.5, max_step=0.005)
    q0 = np.array([-0.5, 1.8, 0.9, 1.2, 0.2, 0.1])  # arm joints, then finger joints [rad]
    start = controller.optimize_finger(q0)  # the finger at its best posture for this tip
    factors = controller.jacobian(start)
    print(f"\npostural Jacobian at the start (fingertip at {factors.x_finger} m in the palm):")
    print(f"  ∂M/∂x = {factors.dM_dx} m, fR_arm =\n{factors.R_finger_arm}")
    print(f"  ∂X/∂θ_arm =\n{factors.dX_dtheta_arm}")
    print(f"  dM/dθ_arm = {factors.dM_dtheta_arm} m²/rad")
    run = controller.run(q0, max_steps=300)
    print(
        f"ascent: M {run.manipulability[0] * 1e3:.4f}e-3 -> "
        f"{run.manipulability[-1] * 1e3:.4f}e-3 m² "
        f"in {run.steps} steps (converged: {run.converged}), fingertip drift {run.tip_drift:.1e} m"
    )
    print(
        f"fingertip in the finger frame: {run.x_finger[0]} -> {run.x_finger[-1]} m "
        f"(r = {1e3 * np.linalg.norm(run.x_finger[-1]):.1f} mm)"
    )

    # -- The plot -----------------------------------------------------------------------------
    fig = new_figure(6.5, 5.5)
    if fig is None:
        return
    ax = fig.subplots()
    image = ax.imshow(
        field.manipulability.T * 1e3, origin="lower", extent=field.extent(), cmap="magma"
    )
    fig.colorbar(image, ax=ax, label="max manipulability p [10⁻³ m²]")
    ax.plot(*run.x_finger.T, "-", color="tab:cyan", lw=2, label="postural ascent (fingertip)")
    ax.plot(*run.x_finger[0], "o", color="tab:cyan", label="start")
    ax.plot(*run.x_finger[-1], "*", ms=12, color="white", mec="k", label="end")
    ax.set_xlabel("x [m] (finger frame)")
    ax.set_ylabel("y [m]")
    ax.legend(loc="lower left", fontsize=8)
    ax.set_title("Figures 3.1 and 3.12: Utah/MIT finger manipulability")
    save_figure(fig, out / "finger_manipulability.png")


if __name__ == "__main__":
    main()
