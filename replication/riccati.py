"""The one-mode Riccati and Hamiltonian test: an independent route for a deterministic optimum.

* :func:`hinf_riccati` solves the state-feedback H-infinity ARE of one mode,
  ``A^T X + X A + X (gamma^-2 G G^T - B R^-1 B^T) X + Q_x = 0``, and says
  whether ``gamma`` is achievable (stabilizing ``X >= 0`` exists). With
  ``B = None`` it is the bounded-real ARE of a closed loop.
* :func:`bisect_level` bisects that yes/no test; for one mode the test is
  decisive (imaginary-axis Hamiltonian eigenvalues, no stabilizing solution or
  an indefinite ``X`` mean that ``gamma`` is not achievable).
* :func:`sdh_riccati_gamma`: the SDH optimum by that bisection.

No SDP solver is involved. The coupled (Markov-jump) equations are solved by
Newton's method in :mod:`replication.numerics.newton`.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from scipy.linalg import solve_continuous_are

from .augmentation import AugmentedPlant, control_weight

__all__ = ["hinf_riccati", "bisect_level", "sdh_riccati_gamma", "riccati_gain"]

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
