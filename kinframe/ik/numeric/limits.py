"""Joint limits as the numeric solver keeps them: every start, step and solution inside.

A revolute angle that leaves its range is wrapped by 2π when that brings it back in, then
everything is clipped into the limits, so a solution never violates a limit, not even by
round-off. The (cos θ, sin θ) pair of a continuous joint and the quaternion of a floating base
or a spherical joint are never clipped nor drawn entry by entry (their Pinocchio "limits" bound
the entries, not an angle): ``pin.integrate`` keeps them of unit length. A joint resting on a
limit that a step would push further out is taken out of the step (its Jacobian column
zeroed), so the other joints make up for it (projected Gauss–Newton).

Every method takes one configuration or a stack of them (rows), unless it says otherwise.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
import pinocchio as pin

from kinframe.robot import Robot

__all__ = ["Limits", "StepRule"]

#: A step rule with its weight and cap bound: ``rule(J, e) -> Δθ``.
StepRule = Callable[[np.ndarray, np.ndarray], np.ndarray]

# Limits at least this far apart [rad or m] are no range (URDF writes "unbounded" as ±1.8e308).
_UNBOUNDED_SPAN = 1e10
# Active-set passes per step of a fixed rule (each removes the joints a step still pushes into
# a limit).
_ACTIVE_SET_PASSES = 3
_count = np.count_nonzero  # the fastest "any" for a small boolean array


class Limits:
    """The joint limits of one model, and the moves that respect them.

    Attributes:
        lower, upper: per ``q`` entry; ±inf at the entries of unit pairs and quaternions.
        bounded: True where both limits are finite and form a real range.
        vector_space: every joint is a 1-DOF revolute or prismatic one: ``q + Δq`` integrates.
    """

    def __init__(self, robot: Robot) -> None:
        model, space = robot.model, robot.joint_space
        self._model = model
        manifold = space.manifold_q
        self.lower = np.where(manifold, -np.inf, model.lowerPositionLimit)
        self.upper = np.where(manifold, np.inf, model.upperPositionLimit)
        self.bounded = (
            np.isfinite(self.lower)
            & np.isfinite(self.upper)
            # upper < lower + span, never upper − lower: ±1.8e308 would overflow.
            & (self.upper < self.lower + _UNBOUNDED_SPAN)
        )
        angle = space.angle_q
        # Revolute angles that may come back into their range by a 2π turn.
        self._wrappable = angle & np.isfinite(self.lower) & np.isfinite(self.upper)
        self._any_wrappable = bool(self._wrappable.any())
        # The 1-DOF joints whose limits are hard walls: a revolute joint whose range spans a
        # full turn is not walled in (wrapping by 2π takes it past its limit).
        lo, hi = model.lowerPositionLimit, model.upperPositionLimit
        walled = [
            j
            for j in space.joints
            if j.nq == 1
            and j.nv == 1
            and math.isfinite(lo[j.idx_q])
            and math.isfinite(hi[j.idx_q])
            and not (angle[j.idx_q] and hi[j.idx_q] - lo[j.idx_q] >= math.tau)
        ]
        self._iq = np.array([j.idx_q for j in walled], dtype=int)
        self._iv = np.array([j.idx_v for j in walled], dtype=int)
        self._lower_hard, self._upper_hard = self.lower[self._iq], self.upper[self._iq]
        self._has_hard = self._iq.size > 0
        # Every joint walled in, q and v indices the same (the Panda): no index lists needed.
        self._all_hard = bool(
            model.nq == model.nv
            and self._iq.size == model.nq
            and np.array_equal(self._iq, np.arange(model.nq))
            and np.array_equal(self._iv, np.arange(model.nv))
        )
        self._nv = model.nv
        self.vector_space = space.vector_space

    # -- configurations -------------------------------------------------------------------------
    def into_limits(self, q: np.ndarray) -> np.ndarray:
        """Wrap revolute angles by 2π where that brings them in, then clip into the limits."""
        lo, hi = self.lower, self.upper
        outside = (q < lo) | (q > hi)
        if not _count(outside):
            return q
        if self._any_wrappable:
            wrap = outside & self._wrappable
            if _count(wrap):
                # Only at the wrappable entries: elsewhere a limit may be ±inf (q − lo = inf).
                low = np.broadcast_to(lo, q.shape)[wrap]
                wrapped = low + np.mod(q[wrap] - low, math.tau)
                q = q.copy()
                q[wrap] = np.where(wrapped <= np.broadcast_to(hi, q.shape)[wrap], wrapped, q[wrap])
        return np.minimum(np.maximum(q, lo), hi)

    def integrate(self, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        """``q`` moved by the velocity ``dq`` (one configuration for manifold joints)."""
        return q + dq if self.vector_space else pin.integrate(self._model, q, dq)

    def on_a_limit(self, q: np.ndarray) -> bool:
        """Whether some walled joint of ``q`` may sit on a limit (the free interior skips the
        limit bookkeeping)."""
        return self._has_hard and bool(_count(q <= self.lower) or _count(q >= self.upper))

    # -- steps ----------------------------------------------------------------------------------
    def free_columns(self, q: np.ndarray, e: np.ndarray, J: np.ndarray) -> np.ndarray:
        """``J`` with the columns zeroed of the joints resting on a limit whose steepest-descent
        direction Jᵀe points out of the range (``J`` itself when there are none)."""
        qb = q if self._all_hard else q[..., self._iq]
        at_low, at_high = qb <= self._lower_hard, qb >= self._upper_hard
        if not (_count(at_low) or _count(at_high)):
            return J
        g = e.dot(J) if J.ndim == 2 else np.einsum("ki,kij->kj", e, J)
        if not self._all_hard:
            g = g[..., self._iv]
        blocked = (at_low & (g < 0.0)) | (at_high & (g > 0.0))
        if not _count(blocked):
            return J
        if self._all_hard:
            keep = ~blocked
        else:
            keep = np.ones((*blocked.shape[:-1], self._nv))
            keep[..., self._iv] = ~blocked
        return J * keep[..., None, :]

    def take_step(self, q: np.ndarray, dq: np.ndarray, blocked: bool) -> tuple[np.ndarray, bool]:
        """A Levenberg–Marquardt move (one configuration): ``q`` moved by ``dq`` into the
        limits, and whether a joint may now sit on a limit (``blocked``: the step held some)."""
        q_new = q + dq if self.vector_space else pin.integrate(self._model, q, dq)
        # Blocked joints stay on their limit; others may have just been clipped onto one.
        on_limit = self._has_hard and blocked
        if _count(q_new < self.lower) or _count(q_new > self.upper):
            q_new = self.into_limits(q_new)
            on_limit = self._has_hard
        return q_new, on_limit

    def take_full_step(
        self, q: np.ndarray, dq: np.ndarray, J: np.ndarray, e: np.ndarray, rule: StepRule
    ) -> np.ndarray:
        """A move of a rule that takes every step (one configuration), with an active set for
        the joints held on a limit.

        Clipping alone would waste the step: the blocked joints' share of the motion is lost
        and the other joints do not make up for it. Removing their columns from J and solving
        again lets the free joints do the whole step.
        """
        q_new = self.integrate(q, dq)
        if not (_count(q_new < self.lower) or _count(q_new > self.upper)):
            return q_new
        iv = self._iv
        qb = q[self._iq]
        at_low, at_high = qb <= self._lower_hard, qb >= self._upper_hard
        if _count(at_low) or _count(at_high):
            blocked = np.zeros(self._nv, dtype=bool)
            for _ in range(_ACTIVE_SET_PASSES):
                dv = dq[iv]
                out = (at_low & (dv < 0.0)) | (at_high & (dv > 0.0))
                if not _count(out):
                    break
                blocked[iv[out]] = True
                dq = rule(J * ~blocked, e)  # zero columns: a zero step for those
                q_new = self.integrate(q, dq)
        return self.into_limits(q_new)
