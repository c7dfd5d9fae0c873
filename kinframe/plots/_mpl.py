"""Lazy matplotlib access and drawing helpers shared by the figure modules.

matplotlib is an optional dependency (the ``plot`` extra). Figures are built as
:class:`matplotlib.figure.Figure` objects, without pyplot's global state, and written with the Agg
renderer, so no display is needed.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin

from kinframe.exceptions import MissingExtraError
from kinframe.robot import Robot


def new_figure(width: float, height: float):
    """A blank :class:`matplotlib.figure.Figure` of ``width`` × ``height`` inches."""
    try:
        from matplotlib.figure import Figure
    except ImportError:
        raise MissingExtraError("matplotlib", "plot") from None
    return Figure(figsize=(width, height), layout="constrained")


@dataclass(frozen=True)
class Plot:
    """A drawn figure and the data behind it.

    Attributes:
        name: the figure's name (``"fig3.7"`` …).
        figure: the :class:`matplotlib.figure.Figure`.
        data: the computed results drawn in it, by name (workspaces, traces, models …).
    """

    name: str
    figure: Any
    data: dict = field(default_factory=dict)

    def save(self, path: str | Path, dpi: int = 130) -> Path:
        """Write the figure as a PNG (Agg renderer); creates the parent folder."""
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        self.figure.savefig(path, dpi=dpi, format="png")
        return path


def chain_points(robot: Robot, q: np.ndarray, frame: str | None = None) -> np.ndarray:
    """World positions (k + 1, 3) [m] of the joints of ``frame``'s chain and of the frame.

    Read from Pinocchio's joint placements (``data.oMi``), for drawing an arm as a polyline.
    """
    model, data = robot.model, robot.data
    chain = robot.chain(frame)
    pin.framesForwardKinematics(model, data, robot.check_q(q))
    points = [data.oMi[j].translation.copy() for j in chain.joint_ids]
    points.append(data.oMf[chain.frame_id].translation.copy())
    return np.array(points)


@dataclass(frozen=True)
class ArmStyle:
    """How :func:`draw_arm` draws an arm.

    Attributes:
        label: legend label of the links (none if ``None``).
        lw: link line width [pt] (the joint circles scale with it).
        alpha: opacity.
        joints: draw the joints as circles.
        zorder: drawing order of the links (the joints sit one above).
    """

    label: str | None = None
    lw: float = 3.0
    alpha: float = 1.0
    joints: bool = True
    zorder: int = 3


def draw_arm(ax, points: np.ndarray, color, **style: Any) -> None:
    """Draw a planar arm: links as thick lines, joints as circles, the end point as a dot.

    ``style``: the fields of :class:`ArmStyle` (``label``, ``lw``, ``alpha``, ``joints``,
    ``zorder``).
    """
    look = ArmStyle(**style)
    lw, alpha, zorder = look.lw, look.alpha, look.zorder
    xy = np.asarray(points)[:, :2]
    ax.plot(
        xy[:, 0],
        xy[:, 1],
        "-",
        color=color,
        lw=lw,
        alpha=alpha,
        label=look.label,
        solid_capstyle="round",
        zorder=zorder,
    )
    if look.joints:
        ax.plot(
            xy[:-1, 0],
            xy[:-1, 1],
            "o",
            ms=lw + 2,
            mfc="white",
            mec=color,
            mew=1.5,
            alpha=alpha,
            zorder=zorder + 1,
        )
    ax.plot(xy[-1:, 0], xy[-1:, 1], "o", ms=lw + 1, color=color, alpha=alpha, zorder=zorder + 1)


def circle(radius: float, centre: Sequence[float] = (0.0, 0.0), n: int = 361) -> np.ndarray:
    """Points (n, 2) of a circle [m], for reference curves."""
    t = np.linspace(0.0, math.tau, n)
    return np.column_stack([centre[0] + radius * np.cos(t), centre[1] + radius * np.sin(t)])
