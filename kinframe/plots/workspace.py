"""Workspace figures (section 3.4): Figure 3.7, the 2R region map and the dextrous workspace."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from kinframe.model_edits import with_link_lengths, with_planar_wrist
from kinframe.plots._mpl import Plot, chain_points, circle, draw_arm, new_figure
from kinframe.robot import load_robot
from kinframe.workspace import (
    INFINITE_SOLUTIONS,
    dextrous_workspace,
    planar_workspace,
    solution_count_map,
)

__all__ = ["dextrous_figure", "figure_3_7", "regions_figure"]


def figure_3_7(
    *, samples: int | None = None, seed: int = 0, ratios: Sequence[float] = (0.25, 0.5, 1.0, 1.5)
) -> Plot:
    """Figure 3.7: the reachable workspace of the 2R arm for several ratios l2 / l1 (l1 = 1 m).

    Each panel shows the sampled endpoints, the boundary radii extracted from them (radial max /
    min per polar bin) and the exact annulus r ∈ [|l1 − l2|, l1 + l2].

    Data: ``workspaces`` (ratio → :class:`~kinframe.workspace.PlanarWorkspace`) and ``radii``
    (ratio → exact (inner, outer) [m]).
    """
    n = samples or 400_000
    base = load_robot("planar_2r")
    fig = new_figure(4.0 * len(ratios), 4.4)
    axes = fig.subplots(1, len(ratios), sharex=True, sharey=True)
    axes = np.atleast_1d(axes)
    workspaces, radii = {}, {}
    reach = 1.0 + max(ratios)
    for ax, ratio in zip(axes, ratios, strict=True):
        l1, l2 = 1.0, float(ratio)
        robot = with_link_lengths(base, (l1, l2))
        ws = planar_workspace(robot, n_samples=n, seed=seed, bins=360)
        workspaces[ratio], radii[ratio] = ws, (abs(l1 - l2), l1 + l2)
        pts = ws.points
        ax.scatter(
            pts[:, 0],
            pts[:, 1],
            s=0.3,
            color="tab:blue",
            alpha=0.25,
            lw=0,
            rasterized=True,
            label="sampled endpoints",
        )
        outer, inner = ws.boundary("outer"), ws.boundary("inner")
        ax.plot(
            *np.vstack([outer, outer[:1]]).T,
            color="tab:red",
            lw=1.6,
            label="outer boundary (max r per bin)",
        )
        ax.plot(
            *np.vstack([inner, inner[:1]]).T,
            color="tab:orange",
            lw=1.6,
            label="inner boundary (min r per bin)",
        )
        for r in (l1 + l2, abs(l1 - l2)):
            if r > 0:
                ax.plot(*circle(r).T, "k:", lw=0.9)
        q = np.array([np.pi / 5, np.pi / 3])
        draw_arm(ax, chain_points(robot, q), "0.15", lw=2.2)
        ax.set_title(
            f"l2/l1 = {ratio:g}\nr ∈ [{abs(l1 - l2):.2f}, {l1 + l2:.2f}] m "
            f"(sampled [{ws.inner_radius:.3f}, {ws.outer_radius:.3f}])",
            fontsize=10,
        )
        ax.set_xlabel("x [m]")
        ax.set_aspect("equal")
        ax.set_xlim(-reach * 1.05, reach * 1.05)
        ax.set_ylim(-reach * 1.05, reach * 1.05)
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("y [m]")
    axes[0].plot([], [], "k:", lw=0.9, label="exact radii l1 + l2, |l1 − l2|")
    handles, labels = axes[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="outside lower center", ncol=4, markerscale=12, fontsize=9)
    fig.suptitle(
        f"Figure 3.7 — reachable workspace of the 2R planar arm vs relative link length "
        f"(l1 = 1 m, {n:,} samples each)"
    )
    return Plot("fig3.7", fig, {"workspaces": workspaces, "radii": radii})


def regions_figure(
    *, samples: int | None = None, seed: int = 0, ratios: Sequence[float] = (1.0, 0.5)
) -> Plot:
    """The number of IK solutions of the 2R arm per region: 0 outside, 1 on the boundary,
    2 inside, infinitely many at the base when l1 = l2 (section 3.4, Figure 3.9's closed form).

    Data: ``maps`` (ratio → :class:`~kinframe.workspace.SolutionCountMap`).
    """
    from matplotlib.colors import ListedColormap

    n = samples or 401
    base = load_robot("planar_2r")
    fig = new_figure(5.0 * len(ratios), 5.0)
    axes = np.atleast_1d(fig.subplots(1, len(ratios)))
    maps = {}
    colours = ListedColormap(["#c0392b", "white", "black", "#aed6f1"])  # ∞, 0, 1, 2
    grid = np.linspace(-2.1, 2.1, int(n))
    for ax, ratio in zip(axes, ratios, strict=True):
        robot = with_link_lengths(base, (1.0, float(ratio)))
        m = solution_count_map(robot, grid, grid)
        maps[ratio] = m
        image = np.where(m.counts == INFINITE_SOLUTIONS, -1, m.counts)
        h = grid[1] - grid[0]
        extent = (grid[0] - h / 2, grid[-1] + h / 2, grid[0] - h / 2, grid[-1] + h / 2)
        ax.imshow(
            image.T,
            origin="lower",
            extent=extent,
            cmap=colours,
            vmin=-1.5,
            vmax=2.5,
            interpolation="nearest",
        )
        if np.any(m.counts == INFINITE_SOLUTIONS):
            ax.plot(0, 0, "o", color="#c0392b", ms=7, zorder=5)
        ax.set_title(f"l1 = 1 m, l2 = {ratio:g} m", fontsize=10)
        ax.set_xlabel("x [m]")
        ax.set_ylabel("y [m]")
        ax.set_aspect("equal")
    for label, colour in (
        ("2 solutions (elbow up / down)", "#aed6f1"),
        ("1 solution (boundary, θ2 = 0 or π)", "black"),
        ("0 (out of reach)", "white"),
        ("∞ (base, l1 = l2)", "#c0392b"),
    ):
        axes[0].fill_between([], [], color=colour, ec="0.5", label=label)
    handles, labels = axes[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="outside lower center", ncol=4, fontsize=9)
    fig.suptitle("Number of inverse-kinematic solutions of the 2R arm (closed form, Fig. 3.9)")
    return Plot("regions", fig, {"maps": maps})


def dextrous_figure(
    *, samples: int | None = None, seed: int = 0, offset: float = 0.3, cell: float = 0.1
) -> Plot:
    """The dextrous workspace (section 3.4): the fraction of end orientations φ reachable per
    cell for the 2R arm (l1 = l2 = 1 m), the 2R arm with a wrist at its endpoint, and the same
    wrist with the tool ``offset`` [m] from its centre.

    Data: ``maps`` (label → :class:`~kinframe.workspace.DextrousMap`), ``offset``.
    """
    n = samples or 2_000_000
    bins = 24
    arm = load_robot("planar_2r")
    cases = {
        "2R arm (l1 = l2 = 1 m)": arm,
        "2R + wrist at the endpoint": with_planar_wrist(arm),
        f"2R + wrist, tool offset d = {offset:g} m": with_planar_wrist(arm, offset=offset),
    }
    fig = new_figure(15.0, 5.6)
    axes = fig.subplots(1, 3, sharex=True, sharey=True)
    maps = {}
    image = None
    for ax, (label, robot) in zip(axes, cases.items(), strict=True):
        dm = dextrous_workspace(robot, cell, n_orientations=bins, n_samples=n, seed=seed)
        maps[label] = dm
        image = ax.imshow(
            dm.fraction.T,
            origin="lower",
            extent=dm.grid.extent(),
            cmap="viridis",
            vmin=0,
            vmax=1,
            interpolation="nearest",
        )
        full = dm.dextrous()
        X, Y = np.meshgrid(dm.grid.axis(0), dm.grid.axis(1), indexing="ij")
        if full.any():
            ax.contour(X, Y, full.astype(float), levels=[0.5], colors="red", linewidths=1.2)
        ax.set_title(f"{label}\n{int(full.sum())} cell(s) reach all {bins} φ bins", fontsize=10)
        ax.set_xlabel("x [m]")
        ax.set_aspect("equal")
        ax.set_xlim(-2.5, 2.5)
        ax.set_ylim(-2.5, 2.5)
    axes[2].plot(*circle(2.0 - offset).T, "--", color="tab:orange", lw=1.2, label="r = l1 + l2 − d")
    axes[2].plot(*circle(2.0 + offset).T, ":", color="tab:orange", lw=1.5, label="r = l1 + l2 + d")
    axes[2].legend(loc="upper right", fontsize=8, framealpha=0.6)
    axes[0].plot([], [], "r-", label="fully dextrous cells")
    axes[0].legend(loc="upper right", fontsize=8, framealpha=0.6)
    axes[0].set_ylabel("y [m]")
    fig.colorbar(image, ax=axes, shrink=0.8, label="fraction of end orientations φ reached")
    fig.suptitle(
        f"Dextrous workspace: end orientations reachable per {cell * 100:g} cm cell "
        f"({n:,} samples per robot)"
    )
    return Plot("dextrous", fig, {"maps": maps, "offset": offset})
