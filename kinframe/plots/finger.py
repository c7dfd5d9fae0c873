"""Figures 3.1 and 3.12: the Utah/MIT finger's manipulability field and postural control."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from kinframe.offline import ManipulabilityModel, build_manipulability_model
from kinframe.plots._mpl import Plot, chain_points, circle, draw_arm, new_figure
from kinframe.postural import PosturalController
from kinframe.robot import load_robot

__all__ = ["FIG_3_12_STARTS", "figure_3_1", "figure_3_12", "finger_model"]

#: Start postures of Figure 3.12: finger_on_arm configurations (arm joints, finger joints) [rad].
FIG_3_12_STARTS: tuple[tuple[float, ...], ...] = tuple(
    (-0.5, 1.8, 0.9, *finger)
    for finger in (
        (0.1, 0.15, 0.1),
        (1.2, 0.2, 0.1),
        (-1.0, 0.2, 0.2),
        (2.6, 0.3, 0.2),
        (0.3, 2.3, 2.0),
        (2.0, 2.2, 1.9),
        (-1.5, 2.3, 2.1),
        (0.8, 1.3, 0.9),
        (-0.6, 1.1, 1.0),
    )
)


def finger_model(samples: int | None = None, seed: int = 0, cell: float = 0.001):
    """The finger and its maximum-manipulability model (joint limits ignored, Figure 3.1)."""
    finger = load_robot("utah_mit_finger")
    model = build_manipulability_model(
        finger, cell_size=cell, n_samples=samples or 4_000_000, seed=seed, respect_limits=False
    )
    return finger, model


def _field(ax, model: ManipulabilityModel, cmap: str = "magma", alpha: float = 1.0):
    image = ax.imshow(
        model.manipulability.T * 1e3,
        origin="lower",
        extent=model.extent(),
        cmap=cmap,
        interpolation="nearest",
        alpha=alpha,
    )
    return image


def figure_3_1(*, samples: int | None = None, seed: int = 0) -> Plot:
    """Figure 3.1: the maximum-manipulability model of the Utah/MIT finger (three distal joints,
    joint limits ignored): for each fingertip cell, p = √det(J Jᵀ) of the most manipulable
    sampled configuration.

    Data: ``model`` (:class:`~kinframe.offline.ManipulabilityModel`), ``best`` (centre [m],
    manipulability, configuration of the most manipulable cell).
    """
    finger, model = finger_model(samples, seed)
    fig = new_figure(7.4, 6.4)
    ax = fig.subplots()
    image = _field(ax, model)
    centre, best, q_best = model.best()
    r_best = float(np.hypot(*centre))
    ax.plot(*circle(r_best).T, "--", color="tab:cyan", lw=1, label=f"r = {r_best * 1e3:.1f} mm")
    draw_arm(ax, chain_points(finger, q_best), "white", lw=2.5, label="best configuration")
    ax.set_aspect("equal")
    ax.set_xlabel("x [m] (finger base frame)")
    ax.set_ylabel("y [m]")
    ax.legend(loc="lower left", fontsize=8, facecolor="0.85")
    fig.colorbar(image, ax=ax, shrink=0.85, label="max manipulability √det(J Jᵀ) [10⁻³ m²]")
    ax.set_title(
        "Figure 3.1 — maximum manipulability model of the Utah/MIT finger\n"
        f"(l = 43, 33, 26 mm; {model.n_samples:,} samples, {model.cell_size * 1e3:g} mm cells, "
        "limits ignored)",
        fontsize=10,
    )
    return Plot("fig3.1", fig, {"model": model, "best": (centre, best, q_best)})


def figure_3_12(
    *,
    samples: int | None = None,
    seed: int = 0,
    starts: Sequence[Sequence[float]] = FIG_3_12_STARTS,
    max_steps: int = 400,
) -> Plot:
    """Figure 3.12: relative fingertip trajectories under the manipulability-based postural
    Jacobian, in the finger (palm) frame, over the finger's reachable workspace.

    The finger sits on ``finger_on_arm``; from each start posture the arm ascends
    dM/dθ_arm while the finger holds the fingertip fixed in the world, so the fingertip moves
    *relative to the finger* toward the most manipulable radius.

    Data: ``trajectories`` (:class:`~kinframe.postural.PosturalTrajectory` per start),
    ``model`` (the finger's field, for the background), ``optimum_radius`` [m].
    """
    finger, model = finger_model(samples, seed)
    controller = PosturalController(load_robot("finger_on_arm"))
    runs = [controller.run(np.asarray(q, float), max_steps=max_steps) for q in starts]
    centre, _, _ = model.best()
    r_best = float(np.hypot(*centre))
    fig = new_figure(11.0, 6.4)
    ax = fig.subplots()
    image = _field(ax, model, cmap="YlGnBu", alpha=0.7)
    ax.plot(*circle(r_best).T, "--", color="k", lw=1, label=f"optimum r* = {r_best * 1e3:.1f} mm")
    from matplotlib import colormaps

    colours = colormaps["tab10"](np.arange(len(runs)))
    for k, (run, colour) in enumerate(zip(runs, colours, strict=True)):
        x = run.x_finger
        m0, m1 = run.manipulability[0] * 1e3, run.manipulability[-1] * 1e3
        label = f"start {k + 1}: M {m0:.2f} → {m1:.2f} ×10⁻³ m² ({run.steps} steps)"
        ax.plot(x[:, 0], x[:, 1], "-", color=colour, lw=2, label=label)
        ax.plot(*x[0], "o", color=colour, ms=6)
        ax.plot(*x[-1], "*", color=colour, ms=12, mec="k", mew=0.5)
        qf = controller.finger_configuration(run.q[-1])
        draw_arm(ax, chain_points(finger, qf), colour, lw=1.0, alpha=0.45, joints=False)
    ax.set_aspect("equal")
    ax.set_xlabel("x [m] (finger frame)")
    ax.set_ylabel("y [m]")
    handles, labels = ax.get_legend_handles_labels()
    fig.legend(handles, labels, loc="outside right center", fontsize=8)
    fig.colorbar(image, ax=ax, shrink=0.7, label="finger manipulability field M [10⁻³ m²]")
    drift = max(run.tip_drift for run in runs)
    ax.set_title(
        "Figure 3.12 — relative fingertip trajectories under the postural Jacobian\n"
        f"(o start, ★ end, thin lines: final finger postures; fingertip drift ≤ {drift:.1e} m)",
        fontsize=10,
    )
    return Plot("fig3.12", fig, {"trajectories": runs, "model": model, "optimum_radius": r_best})
