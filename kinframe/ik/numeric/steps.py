"""The step rules: Δθ from the task error e and its Jacobian J (sections 3.7.1, Eq. 3.26).

* ``"pinv"``: the pseudoinverse step Δθ = J# e (:func:`pinv_step`).
* ``"sr"``: the SR-inverse step Δθ = Jᵀ(J Jᵀ + kI)⁻¹ e with a fixed weight k
  (:func:`damped_step`).
* ``"dls"``: the Levenberg–Marquardt step (:func:`lm_step`): the same damped step with an
  adaptive λ = μ‖e‖², its ∞-norm capped at 1 rad, where μ shrinks after a kept step and grows
  after a rejected one (:func:`adapt_damping`), so the iteration is a cautious gradient
  descent far from the goal and a Gauss–Newton iteration (quadratic convergence) near it.

:func:`lm_step`, :func:`damped_step`, :func:`capped` and :func:`adapt_damping` take one task
(J m×n, e m, scalars) or a stack of tasks (J k×m×n, e k×m, arrays of k): the single solve and
the batch call the same functions.
"""

from __future__ import annotations

from typing import overload

import eigenpy
import numpy as np

from kinframe.ik.numeric.limits import StepRule

__all__ = [
    "DLS_MAX_STEP",
    "MU_MAX",
    "Cholesky",
    "adapt_damping",
    "capped",
    "damped_step",
    "fixed_rule",
    "lm_step",
    "pinv_step",
]

# Relative singular-value cut-off of the pseudoinverse step: directions below it are treated
# as lost (Moore–Penrose), so a singular Jacobian gives a finite step.
PINV_RCOND = 1e-10
# Levenberg–Marquardt bookkeeping: μ is divided or multiplied by these after a kept or a
# rejected step, and kept within [MU_MIN, MU_MAX] (at MU_MAX no step lowers the error: a local
# minimum); the floor on λ keeps the normal equations solvable for a singular Jacobian at a
# zero error.
MU_DOWN, MU_UP = 3.0, 8.0
MU_MIN, MU_MAX = 1e-8, 1e8
LAMBDA_FLOOR = 1e-12
# Largest joint move of a "dls" step [rad or m, ∞-norm]: a trust region on top of the
# damping; far from the goal the linearisation is poor and long steps mostly throw joints
# against their limits (measured: fewer iterations and fewer failures on UR5 and Panda).
DLS_MAX_STEP = 1.0

_LLT = eigenpy.LLT
_LLT_OK = eigenpy.ComputationInfo.Success


class Cholesky:
    """The damped step of one task by a Cholesky factorisation, with workspaces reused per
    system size.

    A solver owns one, like its Pinocchio data: not to be shared by two threads at once.
    """

    __slots__ = ("_work",)

    def __init__(self) -> None:
        self._work: dict[int, tuple[np.ndarray, eigenpy.LLT]] = {}

    def damped(self, J: np.ndarray, e: np.ndarray, lam: float, checked: bool) -> np.ndarray:
        """Δθ = Jᵀ(J Jᵀ + λI)⁻¹e; ``checked``: by the SVD when the factorisation fails."""
        A = J.dot(J.T)
        m = len(A)
        work = self._work.get(m)
        if work is None:
            work = self._work[m] = (np.eye(m), _LLT(m))
        eye, llt = work
        A += eye * lam
        llt.compute(A)
        if checked and llt.info() != _LLT_OK:
            return _damped_svd(J, e, lam)
        return llt.solve(e).dot(J)


def lm_step(
    J: np.ndarray,
    e: np.ndarray,
    mu: float | np.ndarray,
    cost: float | np.ndarray,
    cholesky: Cholesky | None = None,
) -> np.ndarray:
    """The Levenberg–Marquardt step: the damped step with λ = μ‖e‖² (+ a floor), capped at
    :data:`DLS_MAX_STEP` (∞-norm). ``cost`` is ‖e‖².

    Its factorisation is not checked: with λ ≥ LAMBDA_FLOOR it fails only by rounding (a
    singular J at a near-zero error), and then gives a step that is kept only if it lowers
    ‖e‖, like any other.
    """
    lam = mu * cost + LAMBDA_FLOOR
    return capped(damped_step(J, e, lam, cholesky, checked=False), DLS_MAX_STEP)


def damped_step(
    J: np.ndarray,
    e: np.ndarray,
    lam: float | np.ndarray,
    cholesky: Cholesky | None = None,
    checked: bool = True,
) -> np.ndarray:
    """Δθ = Jᵀ(J Jᵀ + λI)⁻¹e, from the m×m system of the m task rows.

    By Cholesky (one task; ``cholesky`` reuses its workspaces) or one stacked solve (a stack);
    by the SVD when the factorisation fails (λ at its floor and a singular J), which is safe
    for any J and λ > 0 (one task: unless ``checked`` is False).
    """
    if J.ndim == 3:
        return _damped_rows(J, e, np.asarray(lam))
    return (cholesky or Cholesky()).damped(J, e, float(lam), checked)


def _damped_rows(J: np.ndarray, e: np.ndarray, lam: np.ndarray) -> np.ndarray:
    A = J @ J.transpose(0, 2, 1)
    A += lam[:, None, None] * np.eye(J.shape[1])
    try:
        y = np.linalg.solve(A, e[:, :, None])[:, :, 0]
        return np.einsum("ki,kij->kj", y, J)
    except np.linalg.LinAlgError:  # an exactly singular row: each by the SVD
        return np.array([_damped_svd(Jk, ek, lk) for Jk, ek, lk in zip(J, e, lam, strict=True)])


def _damped_svd(J: np.ndarray, e: np.ndarray, lam: float) -> np.ndarray:
    """The damped step from the SVD, σ/(σ² + λ) per direction: safe for any J and λ > 0."""
    U, s, Vt = np.linalg.svd(J, full_matrices=False)
    return Vt.T @ ((s / (s * s + lam)) * (U.T @ e))


def pinv_step(J: np.ndarray, e: np.ndarray) -> np.ndarray:
    """Δθ = J# e, the pseudoinverse step (section 3.7.1)."""
    return np.linalg.pinv(J, rcond=PINV_RCOND) @ e


def capped(dq: np.ndarray, cap: float) -> np.ndarray:
    """``dq`` scaled down (in place) so that no joint moves more than ``cap`` (∞-norm)."""
    if dq.ndim == 2:
        big = np.abs(dq).max(axis=1)
        dq *= np.minimum(1.0, cap / np.maximum(big, 1e-300))[:, None]
        return dq
    if dq.dot(dq) > cap * cap:  # ‖Δθ‖∞ ≤ ‖Δθ‖₂: most steps need no closer look
        big = max(dq.max(), -dq.min())
        if big > cap:
            dq *= cap / big
    return dq


@overload
def adapt_damping(mu: float, kept: bool) -> float: ...
@overload
def adapt_damping(mu: np.ndarray, kept: np.ndarray) -> np.ndarray: ...
def adapt_damping(mu: float | np.ndarray, kept: bool | np.ndarray) -> float | np.ndarray:
    """μ after a step: divided by MU_DOWN (not below MU_MIN) when the step was kept, else
    multiplied by MU_UP."""
    if isinstance(kept, np.ndarray):
        return np.where(kept, np.maximum(mu / MU_DOWN, MU_MIN), mu * MU_UP)
    if kept:
        mu = mu / MU_DOWN
        return mu if mu > MU_MIN else MU_MIN
    return mu * MU_UP


def fixed_rule(
    method: str, weight: float, max_step: float, cholesky: Cholesky | None = None
) -> StepRule:
    """The step of ``"pinv"`` (J#) or ``"sr"`` (damped with the fixed ``weight``; J# when it is
    0), capped at ``max_step``: rules that take every step."""
    if method == "pinv" or weight == 0.0:
        return lambda J, e: capped(pinv_step(J, e), max_step)
    return lambda J, e: capped(damped_step(J, e, weight, cholesky), max_step)
