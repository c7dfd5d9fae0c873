"""Closed-form IK of planar serial chains (section 3.5.1, Figure 3.9; homework 5 and 6).

One robot-agnostic solver, :class:`PlanarSolver`, for the chains the chapter solves by geometry,
all moving in the world x–y plane (see :mod:`kinframe.ik.analytic.chain`):

* ``R`` — one revolute joint (homework 5): the reachable set is a circle;
* ``RP`` — revolute then prismatic (homework 6): θ from atan2, the slide d from the radius;
  the slide's travel bounds the reach (an annulus);
* ``RR`` — the 2R arm of Figure 3.6, solved by the Figure 3.9 algorithm (both elbow branches);
* ``RRR`` — a 2R arm plus a wrist (Figures 3.13, 3.14; the Utah/MIT finger): with the end
  orientation φ, the wrist point is the target minus the last link, then the 2R step.

Link lengths and joint offsets come from the Pinocchio model. :func:`two_link_ik` is the Figure
3.9 algorithm with its intermediate quantities; :func:`planar_2r_ik_batch` is its vectorised form.
A goal with an end orientation φ is built by :func:`planar_target`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from kinframe.exceptions import KinframeError
from kinframe.ik.analytic.base import (
    FAMILY_SIZE,
    TOL_POSITION,
    AnalyticSolver,
    Branch,
    ClosedForm,
    FreeAngle,
    NoClosedFormError,
    wrap_angle,
)
from kinframe.ik.analytic.chain import PlanarChain, PlanarPlacement, planar_chain
from kinframe.ik.analytic.gripper import RhinoTarget
from kinframe.ik.base import IKReason, Target
from kinframe.ik.inputs import IKInput, IKInputError
from kinframe.robot import Robot
from kinframe.transforms import rotation_matrix

__all__ = [
    "FAMILY_SIZE",
    "REL_TOL_BOUNDARY",
    "STRUCTURES",
    "TOL_ORIENTATION",
    "PlanarSolver",
    "TwoLinkIK",
    "planar_2r_ik_batch",
    "planar_target",
    "two_link_ik",
]

#: Planar chains with a closed form here, as joint kinds from the base outward.
STRUCTURES = ("R", "RP", "RR", "RRR")
#: A goal inside a 2R workspace boundary by at most this fraction of l1 + l2 is on it: the
#: rounding noise of r, far below TOL_POSITION so that the two elbow branches stay apart (by
#: more than about 1e-6 rad) everywhere else.
REL_TOL_BOUNDARY = 1e-13
#: An end orientation within this angle [rad] of the goal is reached.
TOL_ORIENTATION = 1e-6

_FREE_PHI = FreeAngle(
    "phi",
    sampled="end orientations φ",
    redundancy="a 3R chain is redundant for a position goal",
    needs=IKInput.PHI,
)


def planar_target(position: Sequence[float] | np.ndarray, phi: float) -> Target:
    """A goal for a planar chain: the frame at ``position`` [m] with end orientation ``phi``.

    Args:
        position: world (x, y) or (x, y, z) [m]; z must be the chain's plane height.
        phi: the world angle [rad] of the frame's x axis about the world z axis.

    Returns:
        A :class:`~kinframe.ik.Target` with ``rotation = Rz(phi)``, which every solver takes
        (:meth:`PlanarSolver.end_angle` reads φ back).

    Raises:
        KinframeError: ``phi`` is not a finite number, or ``position`` is not a finite 2- or
            3-vector.
    """
    try:
        angle = float(phi)
    except (TypeError, ValueError):
        raise KinframeError(f"planar_target: phi is an angle [rad], got {phi!r}") from None
    if not math.isfinite(angle):
        raise KinframeError(f"planar_target: phi must be finite [rad], got {angle}")
    return Target(np.asarray(position, dtype=float), rotation=rotation_matrix("z", angle))


@dataclass(frozen=True)
class TwoLinkIK:
    """The quantities of the Figure 3.9 algorithm for one target of a 2R arm.

    The arm is ``x = l1 c1 + l2 c12``, ``y = l1 s1 + l2 s12`` (section 3.3). Branch tuples hold
    the chapter's (+, −) branches in that order: s2⁺ = +√(1 − c2²) is **elbow-down** (θ2 > 0,
    the elbow clockwise of the base–target line), s2⁻ is **elbow-up** (θ2 < 0). On a workspace
    boundary (r = l1 + l2 or r = |l1 − l2|) the branches are one (s2 = 0, c2 = ±1): beyond it
    by at most ``tol`` [m], or inside it by at most :data:`REL_TOL_BOUNDARY` (l1 + l2), the
    rounding noise of r. Out of reach, or at the base when l1 = l2, the tuples are empty and
    :attr:`reason` and :attr:`detail` say why.

    Attributes:
        x, y: the target [m] in the arm's base frame.
        l1, l2: link lengths [m].
        r2: x² + y² [m²].
        c2: (r² − l1² − l2²) / (2 l1 l2), the cosine of θ2 (outside [−1, 1]: out of reach).
        s2: sine of θ2 per branch.
        theta2: atan2(s2, c2) per branch [rad].
        k1: l1 + l2 c2 [m] (Eq. 3.13).
        k2: l2 s2 per branch [m] (Eq. 3.14).
        alpha: atan2(k2, k1) per branch [rad].
        theta1: atan2(y, x) − α per branch [rad] (not wrapped).
        labels: the branch names (``"elbow-down"``, ``"elbow-up"``, or the boundary's name).
        reason: ``None``, :attr:`IKReason.OUT_OF_REACH`, or :attr:`IKReason.SINGULAR` (no
            isolated solution).
        detail: a sentence for a person about ``reason`` ("" when none).
    """

    x: float
    y: float
    l1: float
    l2: float
    r2: float
    c2: float
    s2: tuple[float, ...] = ()
    theta2: tuple[float, ...] = ()
    k1: float = math.nan
    k2: tuple[float, ...] = ()
    alpha: tuple[float, ...] = ()
    theta1: tuple[float, ...] = ()
    labels: tuple[str, ...] = ()
    reason: IKReason | None = None
    detail: str = ""

    @property
    def branches(self) -> list[tuple[float, float, str]]:
        """``(theta1, theta2, label)`` per branch [rad]."""
        return list(zip(self.theta1, self.theta2, self.labels, strict=True))


def two_link_ik(x: float, y: float, l1: float, l2: float, tol: float = TOL_POSITION) -> TwoLinkIK:
    """The Figure 3.9 IK algorithm of the 2R planar arm, with every intermediate quantity.

    Args:
        x, y: endpoint goal [m] in the frame of the first joint (θ measured from its x axis).
        l1, l2: link lengths [m], positive.
        tol: distance [m] beyond a workspace boundary that still counts as on it.

    Returns:
        The :class:`TwoLinkIK` record: two branches strictly inside the annulus
        |l1 − l2| < r < l1 + l2, one on either boundary, none outside (out of reach) or at
        the base when l1 = l2 (singular).
    """
    if not (l1 > 0 and l2 > 0):
        raise KinframeError(f"2R link lengths must be positive, got l1={l1}, l2={l2}")
    r2 = x * x + y * y
    r = math.sqrt(r2)
    c2 = (r2 - l1 * l1 - l2 * l2) / (2.0 * l1 * l2)
    outer, inner = l1 + l2, abs(l1 - l2)
    if r <= tol and inner <= tol:
        reason = IKReason.SINGULAR
        detail = "the goal is at the base and l1 = l2, so every θ1 works with θ2 = π"
        return TwoLinkIK(x, y, l1, l2, r2, c2, reason=reason, detail=detail)
    if r > outer + tol or r < inner - tol:
        detail = f"r = {r:.6g} m is outside the annulus [{inner:.6g}, {outer:.6g}] m"
        return TwoLinkIK(x, y, l1, l2, r2, c2, reason=IKReason.OUT_OF_REACH, detail=detail)
    band = REL_TOL_BOUNDARY * (l1 + l2)
    signs: tuple[float, ...]
    labels: tuple[str, ...]
    if r >= outer - band:
        c2, signs, labels = 1.0, (1.0,), ("outer boundary",)
    elif r <= inner + band:
        c2, signs, labels = -1.0, (1.0,), ("inner boundary",)
    else:
        signs, labels = (1.0, -1.0), ("elbow-down", "elbow-up")
    c2 = min(1.0, max(-1.0, c2))
    root = math.sqrt(1.0 - c2 * c2)
    s2 = tuple(sign * root for sign in signs)  # s2 = ±(1 − c2²)^½
    theta2 = tuple(math.atan2(s, c2) for s in s2)
    k1 = l1 + l2 * c2  # Eq. 3.13
    k2 = tuple(l2 * s for s in s2)  # Eq. 3.14
    alpha = tuple(math.atan2(k, k1) for k in k2)
    theta1 = tuple(math.atan2(y, x) - a for a in alpha)
    return TwoLinkIK(x, y, l1, l2, r2, c2, s2, theta2, k1, k2, alpha, theta1, labels)


def planar_2r_ik_batch(
    xy: np.ndarray, l1: float, l2: float, tol: float = TOL_POSITION
) -> tuple[np.ndarray, np.ndarray]:
    """Figure 3.9 for many targets at once (vectorised, no Python loop; no joint limits).

    Args:
        xy: goals [m], shape (N, 2), in the frame of the first joint.
        l1, l2: link lengths [m].
        tol: tolerance [m] beyond a boundary, as in :func:`two_link_ik`.

    Returns:
        ``(angles, valid)``: ``angles`` of shape (N, 2, 2) holds ``[θ1, θ2]`` [rad, in [−π, π]]
        for the branches ``[elbow-up, elbow-down]`` (θ2 ≤ 0, then θ2 ≥ 0); ``valid`` of shape
        (N, 2) is False (and the angles NaN) out of reach or at the singular base point. On a
        boundary both branches hold the same solution.
    """
    xy = np.asarray(xy, dtype=float)
    if xy.ndim != 2 or xy.shape[1] != 2:
        raise KinframeError(f"planar_2r_ik_batch takes goals of shape (N, 2), got {xy.shape}")
    if not (l1 > 0 and l2 > 0):
        raise KinframeError(f"2R link lengths must be positive, got l1={l1}, l2={l2}")
    # Fewer temporaries, in-place updates: 10^6 goals make every pass over memory count.
    x, y = np.ascontiguousarray(xy[:, 0]), np.ascontiguousarray(xy[:, 1])
    r2 = x * x
    r2 += y * y
    r = np.sqrt(r2)
    outer, inner = l1 + l2, abs(l1 - l2)
    ok = (r <= outer + tol) & (r >= inner - tol)
    if inner <= tol:
        ok &= r > tol  # the base point of an l1 = l2 arm: infinitely many solutions
    c2 = r2  # c2 = (r² − l1² − l2²) / (2 l1 l2), in the buffer of r²
    c2 -= l1 * l1 + l2 * l2
    c2 *= 1.0 / (2.0 * l1 * l2)
    band = REL_TOL_BOUNDARY * (l1 + l2)
    c2[r >= outer - band] = 1.0
    c2[r <= inner + band] = -1.0
    np.clip(c2, -1.0, 1.0, out=c2)
    s2 = 1.0 - c2 * c2
    np.sqrt(s2, out=s2)
    k1 = l1 + l2 * c2
    theta2 = np.arctan2(s2, c2)
    s2 *= l2  # k2⁺
    alpha = np.arctan2(s2, k1, out=k1)  # α⁺; α⁻ = −α⁺
    base = np.arctan2(y, x, out=r)
    angles = np.empty((xy.shape[0], 2, 2))
    up, down = angles[:, 0, 0], angles[:, 1, 0]
    np.add(base, alpha, out=up)
    np.subtract(base, alpha, out=down)
    np.negative(theta2, out=angles[:, 0, 1])
    angles[:, 1, 1] = theta2
    for theta1 in (up, down):  # base ± α lies in [−2π, 2π]: one turn at most
        np.subtract(theta1, math.tau, out=theta1, where=theta1 > np.pi)
        np.add(theta1, math.tau, out=theta1, where=theta1 < -np.pi)
    angles[~ok] = np.nan
    return angles, np.repeat(ok[:, None], 2, axis=1)


def _rot2(angle: float, v: np.ndarray) -> np.ndarray:
    c, s = math.cos(angle), math.sin(angle)
    return np.array([c * v[0] - s * v[1], s * v[0] + c * v[1]])


class PlanarSolver(AnalyticSolver):
    """Every closed-form solution of a planar ``R``, ``RP``, ``RR`` or ``RRR`` chain.

    The structure is detected from the Pinocchio model (joint types, axes, placements), so any
    URDF of such a chain works, with any link lengths and joint offsets.

    Targets: ``target.position`` [m] (its z must be the chain's plane height), and for the end
    orientation φ [rad] (the world angle of the frame's x axis about z) a ``target.rotation``
    about z (:func:`planar_target` builds one); a rotation that tilts the z axis is not
    reachable. ``R``, ``RP`` and ``RR`` chains cannot choose φ: with one, the position solutions
    whose φ differs by more than :data:`TOL_ORIENTATION` are dropped (orientation not reachable
    if none is left). An ``RRR`` chain needs φ: without it the target has infinitely many
    solutions (:attr:`IKReason.SINGULAR`, ``needs`` :attr:`IKInput.PHI`), and
    :data:`FAMILY_SIZE` samples of the self-motion family (φ evenly spaced over the circle) are
    returned in ``family``.

    Args:
        robot: the robot.
        frame: the end-effector frame (default frame if ``None``).

    Raises:
        NoClosedFormError: the chain is not planar, not one of :data:`STRUCTURES`, or has a
            zero-length link that makes the closed form degenerate.
    """

    def __init__(self, robot: Robot, frame: str | None = None) -> None:
        super().__init__(robot, frame)
        chain = planar_chain(robot, self.frame)
        if chain.structure not in STRUCTURES:
            raise NoClosedFormError(
                robot.name,
                self.frame,
                f"its planar chain is {chain.structure or 'empty'!r}; closed forms exist for "
                f"{', '.join(STRUCTURES)}",
            )
        # The links whose length enters a closed form (the RRR's last link may be zero).
        links = (*chain.placements[1:], chain.tool)
        lengths = {"R": links, "RP": (), "RR": links, "RRR": links[:2]}[chain.structure]
        if any(p.length <= TOL_POSITION for p in lengths):
            raise NoClosedFormError(
                robot.name, self.frame, "a link of the chain has zero length (degenerate)"
            )
        self.chain: PlanarChain = chain
        self._indices = chain.q_indices

    @property
    def q_indices(self) -> np.ndarray:
        return self._indices

    @property
    def structure(self) -> str:
        """The chain's joint kinds, e.g. ``"RR"``."""
        return self.chain.structure

    def end_angle(self, q: np.ndarray) -> float:
        """The frame's end orientation φ [rad] about world z: the sum of the joint angles and
        the constant placement angles (not wrapped)."""
        chain = self.chain
        phi = sum(p.angle for p in chain.placements) + chain.tool.angle
        return phi + sum(j.sign * q[j.q_index] for j in chain.joints if j.kind == "R")

    # -- the closed forms -----------------------------------------------------------------------
    def closed_form(self, target: Target, q_ref: np.ndarray) -> ClosedForm:
        phi, refused = self._goal_angle(target)
        if refused is not None:
            return refused
        height = self.chain.height
        if abs(target.position[2] - height) > TOL_POSITION:
            return ClosedForm(
                reason=IKReason.OUT_OF_REACH,
                detail=f"target z = {target.position[2]:.6g} m, but the chain moves in the "
                f"plane z = {height:.6g} m",
            )
        p = target.position[:2]
        if self.structure == "RRR":
            return self._rrr(p, phi, q_ref) if phi is not None else self._rrr_family(p, q_ref)
        solve = {"R": self._r, "RP": self._rp, "RR": self._rr}[self.structure]
        found = solve(p, q_ref)
        if phi is None or not found.branches:
            return found
        # R, RP, RR: φ is not a free variable; keep the position solutions that happen to have it.
        matching = tuple(
            b
            for b in found.branches
            if abs(wrap_angle(self.end_angle(b.q) - phi)) <= TOL_ORIENTATION
        )
        if not matching:
            reached = ", ".join(f"{wrap_angle(self.end_angle(b.q)):.6g}" for b in found.branches)
            return ClosedForm(
                reason=IKReason.ORIENTATION_UNREACHABLE,
                detail=f"φ = {phi:.6g} rad was asked; at this position the {self.structure} "
                f"chain ends at φ = {reached} rad",
            )
        return ClosedForm(matching, details=found.details)

    def _goal_angle(self, target: Target) -> tuple[float | None, ClosedForm | None]:
        """The goal φ [rad] read from the rotation (or None without one), or the answer to a
        rotation that tilts the z axis."""
        if isinstance(target, RhinoTarget):
            raise IKInputError(
                f"{self.robot.name}: pitch and roll describe the Rhino XR gripper; a planar "
                "chain takes ",
                IKInput.PHI,
                " [rad] or a rotation about z",
            )
        R = target.rotation
        if R is None:
            return None, None
        tilt = math.atan2(math.hypot(R[0, 2], R[1, 2]), R[2, 2])
        if tilt > TOL_ORIENTATION:
            return None, ClosedForm(
                reason=IKReason.ORIENTATION_UNREACHABLE,
                detail=f"the goal tilts the z axis by {tilt:.6g} rad; a planar chain only turns "
                f"about z",
            )
        return math.atan2(R[1, 0], R[0, 0]), None

    def _q(self, q_ref: np.ndarray, values: tuple[float, ...]) -> np.ndarray:
        q = q_ref.copy()
        q[self._indices] = values
        return q

    def _r(self, p: np.ndarray, q_ref: np.ndarray) -> ClosedForm:
        # Homework 5: p = t0 + Rz(γ0 + sθ) t_tool, a circle of radius |t_tool| about the joint.
        (joint,), (base,), tool = self.chain.joints, self.chain.placements, self.chain.tool
        d = p - base.xy
        r = math.hypot(d[0], d[1])
        if abs(r - tool.length) > TOL_POSITION:
            return ClosedForm(
                reason=IKReason.OUT_OF_REACH,
                detail=f"r = {r:.6g} m from the joint; the reachable set is the circle "
                f"r = {tool.length:.6g} m",
            )
        theta = joint.sign * (math.atan2(d[1], d[0]) - tool.direction - base.angle)
        return ClosedForm((Branch(self._q(q_ref, (theta,)), "circle"),))

    def _rp(self, p: np.ndarray, q_ref: np.ndarray) -> ClosedForm:
        # Homework 6: p = t0 + Rz(γ0 + sθ) (c + d w); |c + d w| = r fixes the slide d, then θ is
        # the angle that turns c + d w onto the target direction.
        (rev, slide), (base, mount), tool = (
            self.chain.joints,
            self.chain.placements,
            self.chain.tool,
        )
        c = mount.xy + _rot2(mount.angle, tool.xy)
        w = _rot2(mount.angle, slide.axis)
        d = p - base.xy
        r = math.hypot(d[0], d[1])
        b = float(c @ w)
        disc = b * b - float(c @ c) + r * r  # d² + 2 b d + |c|² − r² = 0
        roots = []
        if disc >= -(TOL_POSITION**2):
            root = math.sqrt(max(disc, 0.0))
            roots = [-b + root] if root <= TOL_POSITION else [-b + root, -b - root]
        lo, hi = slide.lower, slide.upper
        # The slide's travel bounds the reach: a length outside it is out of reach.
        travel = [min(hi, max(lo, s)) for s in roots if lo - TOL_POSITION <= s <= hi + TOL_POSITION]
        if not travel:
            reach = [float(np.linalg.norm(c + s * w)) for s in (lo, hi) if math.isfinite(s)]
            closest = min(hi, max(lo, -b))
            inner = float(np.linalg.norm(c + closest * w)) if math.isfinite(closest) else 0.0
            outer = max(reach) if len(reach) == 2 else math.inf
            return ClosedForm(
                reason=IKReason.OUT_OF_REACH,
                detail=f"r = {r:.6g} m is outside the reachable annulus [{inner:.6g}, "
                f"{outer:.6g}] m ({slide.name} travels [{lo:.6g}, {hi:.6g}] m)",
            )
        branches = []
        for k, s in enumerate(travel):
            v = c + s * w
            if math.hypot(v[0], v[1]) <= TOL_POSITION:
                return ClosedForm(
                    reason=IKReason.SINGULAR, detail="the goal is on the revolute axis"
                )
            theta = rev.sign * (math.atan2(d[1], d[0]) - math.atan2(v[1], v[0]) - base.angle)
            label = "slide" if len(travel) == 1 else ("slide+", "slide-")[k]
            branches.append(Branch(self._q(q_ref, (theta, s)), label))
        return ClosedForm(tuple(branches))

    def _two_link(
        self, w: np.ndarray, tip: PlanarPlacement
    ) -> tuple[TwoLinkIK, list[tuple[float, float, str]]]:
        """Figure 3.9 for the first two joints reaching ``w`` with the point ``tip`` (in the
        second joint's frame); joint offsets map the chapter's angles onto joint values."""
        (j1, j2), (base, mount) = self.chain.joints[:2], self.chain.placements[:2]
        d = w - base.xy
        sol = two_link_ik(float(d[0]), float(d[1]), mount.length, tip.length)
        beta1, beta2 = mount.direction, tip.direction
        # Chapter angles: Θ1 = γ0 + s1 θ1 + β1 and Θ2 = γ1 + s2 θ2 + β2 − β1.
        angles = [
            (
                j1.sign * (t1 - base.angle - beta1),
                j2.sign * (t2 - mount.angle - beta2 + beta1),
                label,
            )
            for t1, t2, label in sol.branches
        ]
        return sol, angles

    def _rr(self, p: np.ndarray, q_ref: np.ndarray) -> ClosedForm:
        sol, angles = self._two_link(p, self.chain.tool)
        details = {"two_link": sol}
        if sol.reason is IKReason.SINGULAR:
            family = self._origin_family(self.chain.tool, q_ref, ())
            return ClosedForm(reason=sol.reason, detail=sol.detail, family=family, details=details)
        branches = tuple(Branch(self._q(q_ref, (a, b)), label) for a, b, label in angles)
        return ClosedForm(branches, reason=sol.reason, detail=sol.detail, details=details)

    def _origin_family(
        self, tip: PlanarPlacement, q_ref: np.ndarray, rest: tuple[float, ...]
    ) -> tuple[Branch, ...]:
        """Samples of θ1 (with Θ2 = π) when the 2R goal is the base point of an l1 = l2 arm."""
        j2, mount = self.chain.joints[1], self.chain.placements[1]
        theta2 = j2.sign * (math.pi - mount.angle - tip.direction + mount.direction)
        return tuple(
            Branch(self._q(q_ref, (t1, theta2, *rest)), "base point")
            for t1 in np.linspace(-math.pi, math.pi, FAMILY_SIZE, endpoint=False)
        )

    def _rrr(self, p: np.ndarray, phi: float, q_ref: np.ndarray) -> ClosedForm:
        chain = self.chain
        # The wrist point: the target minus the last link along φ (the link turns by φ − γ_tool).
        wrist = p - _rot2(phi - chain.tool.angle, chain.tool.xy)
        sol, angles = self._two_link(wrist, chain.placements[2])
        details = {"two_link": sol, "wrist": wrist}
        if sol.reason is not None:
            return ClosedForm(
                reason=sol.reason, detail=f"{sol.detail} (wrist point)", details=details
            )
        j1, j2, j3 = chain.joints
        offsets = sum(pl.angle for pl in chain.placements) + chain.tool.angle
        branches = tuple(
            Branch(
                self._q(q_ref, (a, b, j3.sign * (phi - offsets - j1.sign * a - j2.sign * b))),
                label,
            )
            for a, b, label in angles
        )
        return ClosedForm(branches, details=details)

    def _rrr_family(self, p: np.ndarray, q_ref: np.ndarray) -> ClosedForm:
        chain = self.chain
        lengths = [chain.placements[1].length, chain.placements[2].length, chain.tool.length]
        d = p - chain.placements[0].xy
        r = math.hypot(d[0], d[1])
        outer, inner = sum(lengths), max(0.0, 2.0 * max(lengths) - sum(lengths))
        if r > outer + TOL_POSITION or r < inner - TOL_POSITION:
            return ClosedForm(
                reason=IKReason.OUT_OF_REACH,
                detail=f"r = {r:.6g} m is outside the annulus [{inner:.6g}, {outer:.6g}] m",
            )
        return self._free_angle_family(lambda phi: self._rrr(p, phi, q_ref), _FREE_PHI)
