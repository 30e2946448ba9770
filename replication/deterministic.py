"""Sec. IV.A, first comparison: per-mode closed-loop H-infinity norms from ``w`` to ``z``.

The norm is computed by SLICOT's ``ab13dd`` (through
:func:`control.norm`) after checking stability (``ab13dd`` returns the
L-infinity norm, finite for an unstable system), and cross-checked by a dense
frequency sweep refined around its peak.
"""

from __future__ import annotations

from typing import NamedTuple

import control
import numpy as np
from scipy.optimize import minimize_scalar

from .augmentation import AugmentedPlant
from .theorem import closed_loop

__all__ = ["HinfNorm", "hinf_norm", "frequency_sweep_norm", "closed_loop_norm", "SWEEP_RTOL"]

SWEEP_RTOL = 1e-6
"""Agreement required between ``ab13dd`` and the refined frequency sweep."""


class HinfNorm(NamedTuple):
    """An H-infinity norm with its cross-check.

    Attributes
    ----------
    value : float
        The norm (``inf`` for an unstable closed loop).
    sweep : float
        Peak of the refined frequency sweep.
    peak_frequency : float
        Frequency of the sweep's peak, rad/s.
    stable : bool
        All closed-loop poles in the open left half-plane.
    """

    value: float
    sweep: float
    peak_frequency: float
    stable: bool


def _sigma_max(sys: control.StateSpace, w) -> np.ndarray | float:
    """Largest singular value of ``H(jw)``, for one frequency or an array of them (rad/s)."""
    ws = np.atleast_1d(np.asarray(w, dtype=float))
    n = sys.nstates
    M = 1j * ws[:, None, None] * np.eye(n) - sys.A
    H = sys.C @ np.linalg.solve(M, np.broadcast_to(sys.B, (len(ws), *sys.B.shape))) + sys.D
    s = np.linalg.svd(H, compute_uv=False)[:, 0]
    return float(s[0]) if np.ndim(w) == 0 else s


def frequency_sweep_norm(sys: control.StateSpace, wmin: float = 1e-5, wmax: float = 1e5, points: int = 4000) -> tuple[float, float]:
    """Peak of ``sigma_max(H(jw))`` over a log grid, refined by a bounded scalar search.

    Returns
    -------
    peak : float
    frequency : float
        rad/s.
    """
    grid = np.logspace(np.log10(wmin), np.log10(wmax), points)
    values = _sigma_max(sys, grid)
    k = int(np.argmax(values))
    best, wbest = float(values[k]), float(grid[k])
    dc = _sigma_max(sys, 0.0)
    if dc >= best:
        return dc, 0.0
    lo, hi = np.log10(grid[max(k - 1, 0)]), np.log10(grid[min(k + 1, points - 1)])
    res = minimize_scalar(lambda u: -_sigma_max(sys, 10.0**u), bounds=(lo, hi), method="bounded", options={"xatol": 1e-10})
    if -res.fun > best:
        best, wbest = float(-res.fun), float(10.0**res.x)
    return best, wbest


def hinf_norm(sys: control.StateSpace) -> HinfNorm:
    """H-infinity norm of a stable system, cross-checked by a frequency sweep.

    Raises
    ------
    ArithmeticError
        If the two methods disagree by more than :data:`SWEEP_RTOL`.
    """
    stable = bool(np.max(np.linalg.eigvals(sys.A).real) < 0)
    if not stable:
        return HinfNorm(float("inf"), float("inf"), float("nan"), False)
    value = float(control.norm(sys, p="inf"))
    sweep, wpeak = frequency_sweep_norm(sys)
    if abs(value - sweep) > SWEEP_RTOL * value:
        raise ArithmeticError(f"H-infinity norm: ab13dd gives {value:.10g}, the frequency sweep {sweep:.10g}")
    return HinfNorm(value, sweep, wpeak, True)


def closed_loop_norm(plant: AugmentedPlant, K) -> HinfNorm:
    """H-infinity norm from ``w`` to ``z`` of one mode's closed loop, Eq. (3)."""
    return hinf_norm(closed_loop(plant, K))
