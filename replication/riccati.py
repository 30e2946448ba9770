"""Riccati and Hamiltonian tests: the independent second route for every gamma.

* :func:`hinf_riccati` solves the state-feedback H-infinity ARE of one mode,
  ``A^T X + X A + X (gamma^-2 G G^T - B R^-1 B^T) X + Q_x = 0``, and says
  whether ``gamma`` is achievable (stabilizing ``X >= 0`` exists). With
  ``B = None`` it is the bounded-real ARE of a closed loop.
* :func:`coupled_riccati` solves the coupled AREs of the Markov-jump problem
  (synthesis, or analysis of given gains) by the Lyapunov-type iteration
  ``X_i <- ARE(A_i + q_ii/2 I, Q_x = C_i^T C_i + sum_{j != i} q_ij X_j)``.
* :func:`bisect_level` bisects a yes/no test, telling "infeasible" (a proof:
  imaginary-axis Hamiltonian eigenvalues, no stabilizing solution, an
  indefinite ``X``, or a diverging iteration) from a failure (which raises).

No SDP solver is involved anywhere here.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np
from scipy.linalg import solve_continuous_are

from .augmentation import AugmentedPlant, control_weight
from .theorem import _gain

__all__ = ["hinf_riccati", "coupled_riccati", "bisect_level", "sdh_riccati_gamma", "coupled_riccati_gamma", "riccati_gain"]

IMAG_TOL = 1e-10
PSD_TOL = 1e-9


def hinf_riccati(A, G, Qx, gamma: float, B=None, R=None) -> np.ndarray | None:
    """Stabilizing solution of the H-infinity ARE, or ``None`` if ``gamma`` is not achievable.

    ``A^T X + X A + X (gamma^-2 G G^T - B R^-1 B^T) X + Qx = 0`` with
    ``A + (gamma^-2 G G^T - B R^-1 B^T) X`` Hurwitz and ``X >= 0``.
    ``B = None`` drops the control term (bounded real lemma of a closed loop).
    """
    n = A.shape[0]
    Bu = np.zeros((n, 0)) if B is None else B
    Ru = np.zeros((0, 0)) if B is None else R
    Rinv = np.linalg.inv(Ru) if Bu.shape[1] else np.zeros((0, 0))
    Sgain = G @ G.T / gamma**2 - Bu @ Rinv @ Bu.T
    H = np.block([[A, Sgain], [-Qx, -A.T]])
    ev = np.linalg.eigvals(H)
    if np.min(np.abs(ev.real)) <= IMAG_TOL * max(np.abs(ev).max(), 1.0):
        return None  # imaginary-axis eigenvalues: no stabilizing solution
    Bfull = np.hstack([Bu, G])
    Rfull = np.zeros((Bfull.shape[1],) * 2)
    Rfull[: Bu.shape[1], : Bu.shape[1]] = Ru
    Rfull[Bu.shape[1] :, Bu.shape[1] :] = -(gamma**2) * np.eye(G.shape[1])
    try:
        X = solve_continuous_are(A, Bfull, Qx, Rfull)
    except (np.linalg.LinAlgError, ValueError):
        return None  # stable invariant subspace not a graph: no stabilizing solution
    X = (X + X.T) / 2
    residual = A.T @ X + X @ A + X @ Sgain @ X + Qx
    scale = max(np.abs(A.T @ X).max(), np.abs(Qx).max(), 1.0)
    if np.abs(residual).max() > 1e-6 * scale:
        return None
    if np.max(np.linalg.eigvals(A + Sgain @ X).real) >= 0:
        return None
    if np.min(np.linalg.eigvalsh(X)) < -PSD_TOL * max(np.abs(X).max(), 1.0):
        return None  # indefinite: gamma below the optimum
    return X


def riccati_gain(plant: AugmentedPlant, X: np.ndarray) -> np.ndarray:
    """Central gain ``K = -R^-1 B^T X``, shape (1, n)."""
    return -np.linalg.solve(control_weight(plant), plant.B.T @ X)


def coupled_riccati(plants: Sequence[AugmentedPlant], Q, gamma: float, gains=None, max_iter: int = 2000, rtol: float = 1e-12) -> list | None:
    """Stabilizing solutions of the coupled Markov-jump AREs, or ``None`` if ``gamma`` is not achievable.

    Synthesis (``gains is None``), for each mode i::

        A~_i^T X_i + X_i A~_i + X_i (gamma^-2 G G^T - B R^-1 B^T) X_i + L^T L + sum_{j != i} q_ij X_j = 0

    Analysis (``gains`` given, ``A_i + B K_i``, ``L + D K_i``): the same
    without the ``B`` term. ``A~_i = A_i + q_ii/2 I``. The iteration starts
    from ``X = 0`` and is monotone; failure of a mode's ARE or divergence
    means ``gamma`` is not achievable.
    """
    Qa = np.asarray(Q, dtype=float)
    N = len(plants)
    n = plants[0].A.shape[0]
    mats = []
    for i, p in enumerate(plants):
        At = p.A + (Qa[i, i] / 2.0) * np.eye(n)
        if gains is None:
            mats.append((At, p.L.T @ p.L, p.B, control_weight(p), p.G))
        else:
            K = _gain(gains[i], p)
            C = p.L + p.D @ K
            mats.append((At + p.B @ K, C.T @ C, None, None, p.G))
    X = [np.zeros((n, n)) for _ in range(N)]
    for _ in range(max_iter):
        change = 0.0
        for i, (At, CC, B, R, G) in enumerate(mats):
            coupling = sum((Qa[i, j] * X[j] for j in range(N) if j != i), np.zeros((n, n)))
            Xi = hinf_riccati(At, G, CC + coupling, gamma, B=B, R=R)
            if Xi is None:
                return None
            change = max(change, np.abs(Xi - X[i]).max() / max(np.abs(Xi).max(), 1e-300))
            X[i] = Xi
            if np.abs(Xi).max() > 1e14:
                return None
        if change < rtol:
            return X
    return None


def bisect_level(feasible: Callable[[float], bool], lo: float, hi: float, rtol: float = 1e-9) -> float:
    """Smallest achievable level by bisection: ``feasible(hi)`` must hold, ``feasible(lo)`` not.

    Returns the upper end of the final bracket (an achievable level).
    """
    if not feasible(hi):
        raise ValueError(f"hi: level {hi} is not achievable; bracket the optimum first")
    while feasible(lo):
        lo /= 2.0
        if lo < 1e-12:
            return lo
    while hi - lo > rtol * hi:
        mid = 0.5 * (lo + hi)
        if feasible(mid):
            hi = mid
        else:
            lo = mid
    return hi


def _bracket(feasible: Callable[[float], bool], guess: float) -> float:
    hi = guess
    for _ in range(60):
        if feasible(hi):
            return hi
        hi *= 2.0
    raise ValueError("gamma: no achievable level found below 2^60 times the guess (not stabilizable?)")


def sdh_riccati_gamma(plant: AugmentedPlant, rtol: float = 1e-9) -> float:
    """Optimal state-feedback H-infinity level of one mode by Riccati bisection."""
    R = control_weight(plant)
    Qx = plant.L.T @ plant.L

    def ok(g):
        return hinf_riccati(plant.A, plant.G, Qx, g, B=plant.B, R=R) is not None

    hi = _bracket(ok, 1.0)
    return bisect_level(ok, hi / 2.0, hi, rtol)


def coupled_riccati_gamma(plants: Sequence[AugmentedPlant], Q, gains=None, rtol: float = 1e-9) -> float:
    """Optimal Markov-jump level (synthesis, or analysis of ``gains``) by coupled-Riccati bisection."""

    def ok(g):
        return coupled_riccati(plants, Q, g, gains) is not None

    hi = _bracket(ok, 1.0)
    return bisect_level(ok, hi / 2.0, hi, rtol)
