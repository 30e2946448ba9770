"""Whether parameters make physical sense: the documented ranges and the controllability of each wing state.

:func:`validate_physical` refuses parameters where the model stops making
physical sense, before anything is solved (the command line runs it on every
``--config``); :data:`PHYSICAL_RANGES` are the ranges (the README's table of
input limits, :func:`replication.budget.input_limits`). Re-exported by
:mod:`replication.parameters`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .errors import ConfigError
from .parameters import MODES, PLANT_KEYS, Parameters, finite_number

__all__ = ["Range", "PHYSICAL_RANGES", "CONTROLLABILITY_RTOL", "uncontrollable_modes", "validate_physical"]


@dataclass(frozen=True)
class Range:
    """A documented physical range ``low <= x <= high`` (``<`` where open).

    Attributes
    ----------
    low, high : float
        Bounds, in ``unit``.
    unit : str
        Unit of the parameter ("" for dimensionless).
    meaning : str
        What the parameter is and why the bounds.
    low_open, high_open : bool
        Strict inequality at that end.
    """

    low: float
    high: float
    unit: str
    meaning: str
    low_open: bool = False
    high_open: bool = False

    def holds(self, x: float) -> bool:
        """``x`` lies in the range."""
        above = x > self.low if self.low_open else x >= self.low
        below = x < self.high if self.high_open else x <= self.high
        return above and below

    def text(self, name: str) -> str:
        """The range as an inequality on ``name``, e.g. ``1e-04 <= tau <= 10 s``."""
        lo, hi = ("<" if self.low_open else "<="), ("<" if self.high_open else "<=")
        return f"{self.low:g} {lo} {name} {hi} {self.high:g}" + (f" {self.unit}" if self.unit else "")


PHYSICAL_RANGES: dict[str, Range] = {
    "Table 1 entry": Range(-1e6, 1e6, "", "every entry of Table 1 (in its unit), in both wing states"),
    "Zw": Range(-1e6, 0.0, "1/s", "heave damping: lift grows with the angle of attack", high_open=True),
    "Mq": Range(-1e6, 0.0, "1/s", "pitch damping", high_open=True),
    "U0": Range(0.0, 1e4, "ft/s", "air speed U_0 = (Z_q + U_0) - Z_q: forward flight", low_open=True),
    "lx": Range(-100.0, 100.0, "ft", "accelerometer location: within the airframe"),
    "tau": Range(1e-4, 10.0, "s", "elevon servo time constant"),
    "beta": Range(1e-3, 1e4, "", "weight on the integrated tracking error"),
    "rho": Range(1e-3, 1e5, "", "weight on the elevon command"),
    "q_ij": Range(0.0, 1e3, "1/s", "transition rate between the wing states (i != j)", low_open=True),
    "lift_step": Range(-1e6, 1e6, "ft/s^2", "lift disturbance at wing opening"),
    "pitch_step": Range(-1e6, 1e6, "rad/s^2", "pitch disturbance at wing opening"),
    "t_deploy": Range(0.0, 1e3, "s", "deployment instant"),
    "alpha0_deg": Range(-90.0, 90.0, "deg", "initial angle of attack"),
    "g": Range(0.0, 1e3, "ft/s^2", "one g", low_open=True),
    "duration": Range(0.0, 10.0, "s", "deployment duration (each of the duration study too)", low_open=True),
    "plot_window": Range(0.0, 1e3, "s", "window of Figs. 1b-1c (start before end)"),
}
"""Where the model makes physical sense; :func:`validate_physical` refuses parameters outside."""

CONTROLLABILITY_RTOL = 1e-10
"""Rank tolerance of the controllability test: ``sigma_min([A - sI, B]) <= rtol ||[A, B]||`` (balanced state).

The Note's plant has ratios above 1e-2 in both wing states, and every reading of the forensics
registry but one above 1e-6; the exception, the q-entry ``Z_q + U_0 - l_x M_q`` of ``C_a``, gives 2e-18."""


def _check_range(name: str, value: float, key: str | None = None) -> None:
    r = PHYSICAL_RANGES[key or name]
    if not r.holds(value):
        raise ConfigError(f"{name}: {value:g}{' ' + r.unit if r.unit else ''} is outside the physical range {r.text(name)} ({r.meaning})")


def uncontrollable_modes(A, B, rtol: float = CONTROLLABILITY_RTOL) -> list[complex]:
    """Eigenvalues ``s`` of ``A`` at which ``rank [A - s I, B] < n`` (the Popov-Belevitch-Hautus test).

    Parameters
    ----------
    A : array_like, (n, n)
    B : array_like, (n, m)
    rtol : float
        ``[A - s I, B]`` is rank deficient when its smallest singular value is at most
        ``rtol`` times the 2-norm of ``[A, B]``, on the state balanced by
        :func:`scipy.linalg.matrix_balance` (the plant's entries span 1e-2 to 1e3).

    Returns
    -------
    list of complex
        The uncontrollable modes; empty when ``(A, B)`` is controllable.
    """
    from scipy.linalg import matrix_balance

    A, B = np.asarray(A, dtype=float), np.asarray(B, dtype=float)
    _, (scale, _) = matrix_balance(np.abs(A), permute=False, separate=True)
    As, Bs = A / scale[:, None] * scale[None, :], B / scale[:, None]
    n = A.shape[0]
    size = np.linalg.norm(np.hstack([As, Bs]), 2)
    return [complex(s) for s in np.linalg.eigvals(As) if np.linalg.svd(np.hstack([As - s * np.eye(n), Bs]), compute_uv=False)[-1] <= rtol * size]


def _elevon(params: Parameters) -> None:
    """Each wing state: ``(A_i + q_ii/2 I, B_i)`` stabilizable, then ``(A_i, B_i)`` controllable from the elevon."""
    from .augmentation import augmented_plant

    for mode, qii in zip(MODES, np.diag(params.Q_effective)):
        plant = augmented_plant(params, mode)
        stuck = uncontrollable_modes(plant.A, plant.B)
        if not stuck:
            continue
        names = f"{mode}.Zde, {mode}.Mde" + (f" (under the reading {', '.join(f'{k} = {v!r}' for k, v in params.reading.changes().items())})" if params.reading.changes() else "")
        unstable = [s for s in stuck if s.real + qii / 2 >= 0]
        s = (unstable or stuck)[0]
        at = f"s = {s.real:.4g}{s.imag:+.4g}j"
        if unstable:
            raise ConfigError(
                f"{names}: the pair (A + q_ii/2 I, B) of the wing state {mode} is not stabilizable: the elevon cannot move its mode at {at}, "
                f"unstable even with the shift q_ii/2 = {qii / 2:g} 1/s, so LMI (6) has no solution"
            )
        n = plant.A.shape[0]
        raise ConfigError(f"{names}: the augmented plant of the wing state {mode} is not controllable from the elevon (rank [A - sI, B] < {n} at {at}): the elevon must act in every wing state")


def validate_physical(params: Parameters) -> Parameters:
    """Refuse parameters where the model stops making physical sense, before anything is solved.

    Checks, in order: every Table 1 entry finite and within
    :data:`PHYSICAL_RANGES` ``["Table 1 entry"]``; the signs of ``Z_w`` and
    ``M_q`` (damping) and the air speed ``U_0``; ``l_x``, ``tau``, ``beta``,
    ``rho``, the transition rates and the Sec. IV.B scenario within their
    ranges; then, in each wing state and under the parameters' reading, the
    pair ``(A_i + q_ii/2 I, B_i)`` of LMI (6) stabilizable and the augmented
    plant controllable from the elevon (:func:`uncontrollable_modes`).

    Returns
    -------
    Parameters
        ``params``, unchanged.

    Raises
    ------
    ConfigError
        Naming the parameter (``tau``, ``folded.Zw``, ``folded.Zde, folded.Mde``, ...) and the range.
    """
    for mode in MODES:
        sp = getattr(params, mode)
        for entry in PLANT_KEYS:
            _check_range(f"{mode}.{entry}", finite_number(getattr(sp, entry), f"{mode}.{entry}"), "Table 1 entry")
        _check_range(f"{mode}.Zw", sp.Zw, "Zw")
        _check_range(f"{mode}.Mq", sp.Mq, "Mq")
        _check_range(f"{mode}.ZqU0 - {mode}.Zq", sp.U0, "U0")
    for name in ("lx", "tau", "beta", "rho", "lift_step", "pitch_step", "t_deploy", "alpha0_deg", "g", "duration"):
        _check_range(name, getattr(params, name))
    Q = params.Q_matrix
    for i, j in ((0, 1), (1, 0)):
        _check_range(f"Q.{i + 1}{j + 1}", float(Q[i, j]), "q_ij")
    for k, d in enumerate(params.durations):
        _check_range(f"durations[{k}]", finite_number(d, f"durations[{k}]"), "duration")
    window = [finite_number(t, f"plot_window[{k}]") for k, t in enumerate(params.plot_window)]
    for k, t in enumerate(window):
        _check_range(f"plot_window[{k}]", t, "plot_window")
    if len(window) != 2 or window[0] >= window[1]:
        raise ConfigError(f"plot_window: must be (start, end) with start < end, got {tuple(params.plot_window)!r}")
    _elevon(params)
    return params
