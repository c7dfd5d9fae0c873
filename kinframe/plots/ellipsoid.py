"""Figure 3.11: the velocity ellipsoid of the 2R arm from the eigen-decomposition of J Jᵀ."""

from __future__ import annotations

import math

import numpy as np

from kinframe.metrics import force_ellipsoid, jjt_eigen, velocity_ellipsoid
from kinframe.plots._mpl import Plot, chain_points, draw_arm, new_figure
from kinframe.robot import load_robot

__all__ = ["figure_3_11"]


def figure_3_11(
    *, samples: int | None = None, seed: int = 0, q: tuple[float, float] = (np.pi / 4, np.pi / 2)
) -> Plot:
    """Figure 3.11 / homework 2(c): the 2R arm (l1 = l2 = 1 m) at θ1 = π/4, θ2 = π/2 with the
    conditioning ellipses of its 2×2 Jacobian (Eq. 3.21) drawn at the endpoint.

    J Jᵀ = Σ e_i ê_i ê_iᵀ (section 3.6.1). The velocity ellipse {J θ̇ : ‖θ̇‖ ≤ 1} has semi-axes
    √e_i ê_i [m/s per rad/s]; the force ellipse {f : ‖Jᵀ f‖ ≤ 1} has semi-axes ê_i / √e_i
    [N per N·m] — the chapter's "(1/√e_i) ê_i". ``samples`` and ``seed`` are unused.

    Data: ``q``, ``J``, ``eigenvalues`` (decreasing), ``eigenvectors`` (columns), ``velocity``
    and ``force`` (:class:`~kinframe.metrics.Ellipsoid`).
    """
    del samples, seed  # a single posture: nothing is sampled
    robot = load_robot("planar_2r")
    theta = np.asarray(q, dtype=float)
    J = robot.planar_jacobian(theta)
    e, E = jjt_eigen(J)
    vel, force = velocity_ellipsoid(J), force_ellipsoid(J)
    points = chain_points(robot, theta)
    tip = points[-1, :2]
    fig = new_figure(7.5, 6.6)
    ax = fig.subplots()
    draw_arm(ax, points, "0.2", lw=4, label="2R arm, θ = (π/4, π/2)")
    t = np.linspace(0.0, math.tau, 361)
    colours = ("tab:blue", "tab:red")
    for ell, style, name in ((vel, "-", "velocity"), (force, "--", "force")):
        curve = tip + (ell.axes @ (ell.radii[:, None] * np.vstack([np.cos(t), np.sin(t)]))).T
        axes_text = "√e_i ê_i" if name == "velocity" else "ê_i / √e_i"
        colour = "tab:green" if name == "velocity" else "tab:purple"
        label = f"{name} ellipse, semi-axes {axes_text}"
        ax.plot(curve[:, 0], curve[:, 1], style, color=colour, lw=2, label=label)
    for i in range(2):
        axis = vel.axes[:, i] * vel.radii[i]
        arrow = {"arrowstyle": "->", "color": colours[i], "lw": 2}
        ax.annotate("", xy=tip + axis, xytext=tip, arrowprops=arrow)
        label = f"√e{i + 1} ê{i + 1}\ne{i + 1} = {e[i]:.3f}"
        ax.text(*(tip + 1.2 * axis), label, color=colours[i], fontsize=9, ha="center", va="center")
    text = (
        f"J = [[{J[0, 0]:.3f}, {J[0, 1]:.3f}], [{J[1, 0]:.3f}, {J[1, 1]:.3f}]]\n"
        f"J Jᵀ eigenvalues e = {e[0]:.4f}, {e[1]:.4f}  ((3 ± √5)/2)\n"
        f"ê1 = ({E[0, 0]:.3f}, {E[1, 0]:.3f}),  ê2 = ({E[0, 1]:.3f}, {E[1, 1]:.3f})"
    )
    box = {"fc": "white", "ec": "0.7"}
    ax.text(0.02, 0.02, text, transform=ax.transAxes, fontsize=9, family="monospace", bbox=box)
    ax.set_aspect("equal")
    ax.set_xlim(-2.0, 2.0)
    ax.set_ylim(-0.6, 3.2)
    ax.grid(alpha=0.3)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.legend(loc="upper left", fontsize=9)
    ax.set_title("Figure 3.11 — velocity ellipse of the 2R arm from J Jᵀ (l1 = l2 = 1 m)")
    data = {
        "q": theta,
        "J": J,
        "eigenvalues": e,
        "eigenvectors": E,
        "velocity": vel,
        "force": force,
    }
    return Plot("fig3.11", fig, data)
