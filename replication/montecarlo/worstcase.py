"""The energy gain of the jump closed loop (3) under its worst-case disturbance, against the stochastic level.

:func:`energy_gain` drives the closed loop with the mode-adapted worst-case
feedback of the analysis coupled Riccati equations (:func:`worst_case_feedback`,
margin :func:`choose_eps`) started by a unit pulse (:func:`best_pulse`), and
compares the Monte Carlo ratio ``sqrt(E int|z|^2 / E int|w|^2)``
(:func:`ratio_estimate`) with the lemma's level of Sec. IV.A
(:func:`bound_level`), with the exact value of the same ratio beside it;
:func:`deterministic_signals` are lower bounds.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import NamedTuple

import numpy as np
from scipy.linalg import expm

from ..deterministic import closed_loop_norm
from ..errors import ConfigError, VerificationError
from ..markov import validate_rate_matrix
from ..mjls import JumpSystem, attenuation_level
from ..mjls.analysis import brl_riccati
from ..parameters import Parameters
from ..simulation import exogenous_input
from ..theorem import closed_loop
from .inputs import check_gains, check_mode, check_plants, check_positive, grid_steps
from .maps import LinearFeedback, mode_maps
from .moments import continuous_moments, coupled_lyapunov, exact_second_moments, initial_moments, moment_generator
from .paths import simulate_paths

__all__ = [
    "EPS_LADDER",
    "FOURTH_MOMENT_MARGIN",
    "PULSE_DURATIONS",
    "GainEstimate",
    "ratio_estimate",
    "worst_case_feedback",
    "bound_level",
    "moment_rate",
    "choose_eps",
    "pulse_forms",
    "best_pulse",
    "unit_pulse",
    "deterministic_signals",
    "energy_gain",
]

EPS_LADDER = (0.003, 0.01, 0.03, 0.1, 0.3, 1.0)
"""Candidate margins: the worst-case feedback is designed at ``gamma = level (1 + eps)`` (:func:`choose_eps`)."""

FOURTH_MOMENT_MARGIN = 0.5
"""``eps`` is the smallest of :data:`EPS_LADDER` whose worst-case loop has ``E|x|^4`` decaying at least this fast, 1/s."""

PULSE_DURATIONS = (0.3, 0.5, 1.0, 1.5, 2.0, 3.0)
"""Candidate durations of the unit pulse ``v`` that starts the worst-case disturbance, s (:func:`best_pulse`)."""


class GainEstimate(NamedTuple):
    """Monte Carlo estimate of ``sqrt(E int|z|^2 / E int|w|^2)``.

    Attributes
    ----------
    estimate : float
        ``sqrt(mean(Ez) / mean(Ew))`` over the paths.
    standard_error : float
        Delta method on the ratio of means (see :func:`ratio_estimate`).
    """

    estimate: float
    standard_error: float


def ratio_estimate(z_energy, w_energy) -> GainEstimate:
    """``sqrt(E Ez / E Ew)`` from per-path energies, with its delta-method standard error.

    With ``R = mean(Ez) / mean(Ew)`` the first-order variance of ``R`` is
    ``(var Ez - 2 R cov(Ez, Ew) + R^2 var Ew) / (n mean(Ew)^2)``, and
    ``se(sqrt R) = se(R) / (2 sqrt R)``. Valid when the energies have finite
    variance (see :func:`energy_gain` on heavy tails).
    """
    ez, ew = np.asarray(z_energy, dtype=float), np.asarray(w_energy, dtype=float)
    n = ez.size
    mz, mw = ez.mean(), ew.mean()
    if mw <= 0:
        raise ConfigError("w: the disturbance has zero energy")
    R = mz / mw
    if n < 2:
        return GainEstimate(float(np.sqrt(R)), float("nan"))
    cz, cw = ez - mz, ew - mw
    var = (np.mean(cz * cz) - 2 * R * np.mean(cz * cw) + R * R * np.mean(cw * cw)) * n / (n - 1)
    se_R = np.sqrt(max(var, 0.0) / n) / mw
    return GainEstimate(float(np.sqrt(R)), float(se_R / (2 * np.sqrt(R))) if R > 0 else 0.0)


def worst_case_feedback(plants, gains, Q, gamma: float) -> tuple[list, list]:
    """``F_i = gamma^-2 G^T X_i`` from the stabilizing solution of the analysis coupled AREs at ``gamma``.

    ``X_i`` solves ``A_i^T X_i + X_i A_i + sum_j q_ij X_j + gamma^-2 X_i G G^T X_i + C_i^T C_i = 0``
    (:func:`replication.mjls.analysis.brl_riccati`: Newton's method, residual, ``X_i >= 0`` and
    the worst-case loop mean-square stable, all checked; ``A_i, C_i`` of Eq. (3)). Returns ``(F, X)``.

    Raises
    ------
    VerificationError
        If ``gamma`` is not above the level (no verified stabilizing solution).
    """
    plants = check_plants(plants)
    X = brl_riccati(JumpSystem.from_plants(plants, validate_rate_matrix(Q)), check_gains(gains, plants), gamma)
    if X is None:
        raise VerificationError(f"worst_case_feedback: the coupled Riccati equations have no verified stabilizing solution at gamma = {gamma:.8g} (at or below the level?)")
    return [p.G.T @ Xi / gamma**2 for p, Xi in zip(plants, X)], X


def bound_level(plants, gains, Q) -> dict:
    """The lemma's level of the gains, bracketed by two exact proofs.

    :func:`replication.mjls.attenuation_level`: ``value`` is certified (a certificate of Eq. (4)),
    ``lower`` proven (a Farkas certificate), both checked in exact arithmetic; ``bracket`` is
    ``[lower, value]`` and ``method`` names the proofs.

    Raises
    ------
    VerificationError
        If the jump closed loop is not mean-square stable (infinite level).
    """
    plants = check_plants(plants)
    lev = attenuation_level(JumpSystem.from_plants(plants, validate_rate_matrix(Q)), check_gains(gains, plants), strict=False)
    if not lev.mean_square_stable:
        raise VerificationError("bound_level: the jump closed loop is not mean-square stable (infinite level)")
    return {"value": float(lev.value), "lower": float(lev.lower), "method": f"{lev.proofs['upper']} / {lev.proofs['lower']}", "bracket": [float(lev.lower), float(lev.value)]}


def _tail_costs(plants, K, Qa, F) -> tuple[list, list]:
    """Cost-to-go matrices of ``int |z|^2`` and ``int |w*|^2`` for the worst-case loop ``A_i + B K_i + G F_i``."""
    A = [p.A + p.B @ k + p.G @ f for p, k, f in zip(plants, K, F)]
    C = [p.L + p.D @ k for p, k in zip(plants, K)]
    return coupled_lyapunov(A, Qa, [c.T @ c for c in C]), coupled_lyapunov(A, Qa, [f.T @ f for f in F])


def _kron_sum(A: np.ndarray, k: int) -> np.ndarray:
    """``A (+) A (+) ... (+) A`` (``k`` terms): the generator of ``x^{(x) k}`` for ``x' = A x``."""
    n = A.shape[0]
    out = np.zeros((n**k, n**k))
    for j in range(k):
        term = np.ones((1, 1))
        for i in range(k):
            term = np.kron(term, A if i == j else np.eye(n))
        out += term
    return out


def moment_rate(A_modes, Q, order: int) -> float:
    """Growth rate of ``E|x|^order`` of the jump system ``x' = A_theta x`` (``order`` 2 or 4), 1/s.

    The largest real part of the eigenvalues of
    ``blkdiag(A_i (+) ... (+) A_i) + kron(Q^T, I)``, the generator of
    ``E[x^{(x) order} 1{theta = i}]`` (for ``order = 2`` the mean-square
    matrix of :func:`replication.markov.mean_square_stability_matrix`).
    """
    from scipy.linalg import block_diag

    Qa = np.asarray(Q, dtype=float)
    n = A_modes[0].shape[0]
    L = block_diag(*[_kron_sum(np.asarray(A, dtype=float), order) for A in A_modes]) + np.kron(Qa.T, np.eye(n**order))
    return float(np.max(np.linalg.eigvals(L).real))


def choose_eps(plants, gains, Q, level: float, ladder: Sequence[float] = EPS_LADDER, margin: float = FOURTH_MOMENT_MARGIN) -> tuple[float, list, list, float]:
    """The margin ``eps`` of the worst-case feedback: as close to the level as the Monte Carlo can afford.

    The closer ``gamma = level (1 + eps)`` is to the level, the closer the
    energy gain of the worst-case disturbance comes to it (:func:`energy_gain`),
    but the heavier the tail of the per-path energies: near the level the
    worst case draws its gain from rare events (measured for MJC: paths whose
    wings refold within a second or two of opening carry about 50 times the
    median energy). Their variance is finite if the worst-case loop is
    stable in the fourth moment: by Minkowski's inequality
    ``(E (int |w|^2)^2)^1/2 <= int (E|w|^4)^1/2 dt``. Measured rates
    (1/s) of ``E|x|^4`` at ``eps`` = 0.003 / 0.01 / 0.03: RC +0.01 / -0.80 /
    -2.06, SDH -2.15 / -4.57 / -7.59, MJC +2.35 / +0.35 / -2.02: at
    ``eps = 0.01`` the MJC energies have infinite variance and a standard
    error would mean nothing. The smallest ``eps`` of ``ladder`` whose rate
    is below ``-margin`` is returned.

    Returns
    -------
    eps : float
    F, X : lists
        :func:`worst_case_feedback` at ``level (1 + eps)``.
    rate : float
        The fourth-moment rate of the worst-case loop, 1/s.

    Raises
    ------
    VerificationError
        If no candidate qualifies.
    """
    plants = check_plants(plants)
    K = check_gains(gains, plants)
    for eps in sorted(ladder):
        F, X = worst_case_feedback(plants, K, Q, level * (1 + check_positive(eps, "eps")))
        A = [p.A + p.B @ k + p.G @ f for p, k, f in zip(plants, K, F)]
        rate = moment_rate(A, Q, 4)
        if rate < -margin:
            return float(eps), F, X, rate
    raise VerificationError(f"choose_eps: no margin of {tuple(ladder)} gives a worst-case loop stable in the fourth moment")


def pulse_forms(plants, gains, Q, F, duration: float, theta0: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """Exact ``E int_0^inf |z|^2`` and ``E int_0^inf |w|^2`` as quadratic forms in the pulse direction ``e``.

    The disturbance is ``w = F_theta x + v``, ``v = e`` on ``[0, duration)``
    and 0 after, ``x_0 = 0``, on the continuous-time chain. Over the pulse the
    moments follow the generator of :func:`moment_generator` (one matrix
    exponential over the whole pulse, ``v`` being constant); after it, the
    cost-to-go matrices of :func:`coupled_lyapunov` give the tails. All
    moments are quadratic in ``e``: the forms follow by polarisation from
    ``m (m + 1) / 2`` directions.

    Returns
    -------
    Z, W : (m, m) arrays
        ``E int |z|^2 = e^T Z e`` and ``E int |w|^2 = e^T W e``.
    """
    plants = check_plants(plants)
    K = check_gains(gains, plants)
    Qa = validate_rate_matrix(Q)
    duration = check_positive(duration, "duration")
    n, m = plants[0].A.shape[0], plants[0].G.shape[1]
    maps = mode_maps(plants, K, duration, F)
    Yz, Yw = _tail_costs(plants, K, Qa, maps.F)
    s0 = initial_moments(n, None, check_mode(theta0))

    def energies(u):
        s = expm(moment_generator(maps, Qa, u) * duration) @ s0
        M = s[2 + 2 * n : 2 + 2 * n + 2 * n * n].reshape(2, n, n)
        return s[-2] + float(np.sum(Yz * M)), s[-1] + float(np.sum(Yw * M))

    I = np.eye(m)
    diag = [energies(I[a]) for a in range(m)]
    Z, W = np.zeros((m, m)), np.zeros((m, m))
    for a in range(m):
        Z[a, a], W[a, a] = diag[a]
        for b in range(a + 1, m):
            ez, ew = energies(I[a] + I[b])
            Z[a, b] = Z[b, a] = (ez - diag[a][0] - diag[b][0]) / 2
            W[a, b] = W[b, a] = (ew - diag[a][1] - diag[b][1]) / 2
    return Z, W


def best_pulse(plants, gains, Q, F, step: float, durations: Sequence[float] = PULSE_DURATIONS, theta0: int = 0) -> tuple[float, np.ndarray, float]:
    """The unit pulse ``v`` (duration and direction) that brings the worst-case ratio closest to the level.

    For each candidate duration (whole steps) the exact infinite-horizon
    ratio ``e^T Z e / e^T W e`` of :func:`pulse_forms` is maximised over the
    direction ``e`` (the top generalised eigenvector of ``(Z, W)``); the best
    duration is kept. Deterministic (no random numbers): the choice of ``v``
    cannot bias the Monte Carlo estimate.

    Returns
    -------
    duration : float
        s.
    direction : (m,) unit array
        Sign fixed by a positive largest entry.
    ratio : float
        Its exact infinite-horizon energy gain ``sqrt(e^T Z e / e^T W e)``
        on the continuous-time chain.
    """
    from scipy.linalg import eigh

    best = None
    for T in durations:
        T = max(1, int(round(check_positive(T, "durations") / step))) * step
        Z, W = pulse_forms(plants, gains, Q, F, T, theta0)
        lam, V = eigh(Z, W)
        e = V[:, -1] / np.linalg.norm(V[:, -1])
        e = e * np.sign(e[np.argmax(np.abs(e))])
        if best is None or lam[-1] > best[2]:
            best = (T, e, float(lam[-1]))
    return best[0], best[1], float(np.sqrt(best[2]))


def unit_pulse(direction: np.ndarray, n_steps: int, step: float, duration: float) -> np.ndarray:
    """``v_k = e`` for ``t_k < duration``, else 0: the pulse that starts the worst-case disturbance.

    Parameters
    ----------
    direction : (m,) array
        ``e`` (a unit vector for a unit pulse, :func:`best_pulse`).
    n_steps : int
        Grid steps.
    step, duration : float
        ``h`` and the pulse's duration (at least one step), s.

    Returns
    -------
    (n_steps, m) array
    """
    k = max(1, int(round(duration / step)))
    v = np.zeros((n_steps, direction.size))
    v[: min(k, n_steps)] = direction
    return v


def deterministic_signals(params: Parameters, plants, gains, n_steps: int, step: float, direction: np.ndarray, duration: float) -> tuple[dict, dict]:
    """Deterministic test disturbances ``(n_steps, m)`` held on the grid (each gives a lower bound of the level).

    * ``pulse``: the unit pulse of :func:`energy_gain`, without the feedback.
    * ``note_step``: the Sec. IV.B command and disturbance steps
      ``[-1 g, 18 ft/s^2, 0.56 rad/s^2]`` applied over the whole horizon.
    * ``sine_open``: ``Re(u e^{j omega t})`` at the peak frequency ``omega``
      (rad/s) of the open-wing closed loop in its worst input direction ``u``
      (the wings are open most of the time: this tends to the open-wing
      H-infinity norm of Sec. IV.A).

    Returns
    -------
    signals : dict
        ``{name: (n_steps, m) array}``.
    info : dict
        The sine's frequency (rad/s) and the open-wing H-infinity norm.
    """
    K = check_gains(gains, plants)
    t = np.arange(n_steps) * step
    norm = closed_loop_norm(plants[1], K[1])
    wpk = norm.peak_frequency if np.isfinite(norm.peak_frequency) else 0.0
    sys_open = closed_loop(plants[1], K[1])
    H = sys_open.C @ np.linalg.solve(1j * wpk * np.eye(sys_open.nstates) - sys_open.A, sys_open.B)
    u = np.linalg.svd(H)[2][0].conj()
    sine = np.real(u[None, :] * np.exp(1j * wpk * t)[:, None])
    signals = {
        "pulse": unit_pulse(direction, n_steps, step, duration),
        "note_step": np.tile(exogenous_input(params, 1.0), (n_steps, 1)),
        "sine_open": sine,
    }
    return signals, {"sine_open_frequency_rad_s": wpk, "open_hinf_norm": norm.value}


def energy_gain(
    plants,
    gains,
    Q,
    n_paths: int,
    horizon: float,
    step: float,
    rng: np.random.Generator,
    eps: float | None = None,
    pulse_durations: Sequence[float] = PULSE_DURATIONS,
    level: float | None = None,
    progress: Callable[[float], None] | None = None,
) -> dict:
    """Energy gain of the mode-adapted worst-case disturbance, against the stochastic level (Sec. IV.A).

    The disturbance is ``w(t) = gamma^-2 G^T X_theta(t) x(t) + v(t)`` from
    ``x_0 = 0``, ``theta(0) = folded``, with ``X_i`` the stabilizing solution of
    the analysis coupled AREs at ``gamma = level (1 + eps)``
    (:func:`worst_case_feedback`) and ``v`` a unit pulse at the start
    (:func:`best_pulse`). It is admissible: ``w(t)`` is a function of
    ``x(t)`` and ``theta(t)``, that is of the mode history up to ``t`` only
    (causal, adapted to the filtration of the chain; it never looks ahead),
    and of finite expected energy because the loop ``A_i + B K_i + G F_i``
    is mean-square stable (stabilizing solution).

    Why it approaches the level: with ``V = x^T X_theta x`` Dynkin's formula
    and the ARE give ``E V(x_T) + E int_0^T (|z|^2 - gamma^2 |w|^2) dt =
    -gamma^2 E int_0^T |w - w*|^2 dt = -gamma^2 int |v|^2``, so
    ``E int|z|^2 / E int|w|^2 = gamma^2 (1 - (int|v|^2 + E V(x_T)/gamma^2) / E int|w|^2)``:
    below ``gamma^2``, and close to it when the feedback makes ``E int|w|^2``
    large against the pulse, which it does more and more as ``eps -> 0``
    (the loop approaches mean-square instability). The identity is checked
    exactly on the continuous chain (``dynkin_residual``).

    The choice of ``eps`` (:func:`choose_eps`): near the level the per-path
    energies become heavy-tailed, and their variance infinite (the worst-case
    loop unstable in the fourth moment); ``eps`` is the smallest margin that
    keeps it finite, so that the standard error means something.

    The horizon: from a folded start the worst case spends its energy in the
    first seconds (folded, then the first open phase); the exact ratio is
    converged to 4 digits by 30 s (``exact_continuous_by_horizon``). The long
    horizon matters for the deterministic signals, which keep driving the
    loop through the rare refolds. The simulated grid system (jumps delayed
    to the next grid point) has a slightly larger ratio than the continuous
    chain: measured at ``h = 0.01 s`` +3e-4 (RC, MJC) and +5e-5 (SDH), relative.

    Parameters
    ----------
    plants, gains, Q, n_paths, horizon, step, rng
        As :func:`simulate_paths`.
    eps : float, optional
        Relative margin above the level; default :func:`choose_eps`.
    pulse_durations : sequence of float
        Candidate pulse durations, s (:func:`best_pulse`).
    level : float, optional
        The level; computed by :func:`bound_level` if not given.

    Returns
    -------
    dict
        ``estimate``, ``standard_error`` (Monte Carlo, on the scale of the
        level), ``bound`` (the level), ``ratio`` (estimate/bound),
        ``gamma_feedback``; exact values of the same ratio: ``exact_grid``
        (the simulated discretised system: what the estimate estimates),
        ``exact_continuous`` (continuous-time chain, same horizon),
        ``exact_continuous_by_horizon``, ``exact_infinite_horizon``;
        ``z_score_vs_exact_grid``; ``dynkin_residual`` (relative); the mean
        energies; the pulse; ``w_energy_top_percent_share`` (the share of
        the mean w-energy carried by the top 1 % of paths, a tail diagnostic).
    """
    plants = check_plants(plants)
    K = check_gains(gains, plants)
    Qa = validate_rate_matrix(Q)
    n_steps = grid_steps(horizon, step)
    if level is None:
        level = bound_level(plants, K, Qa)["value"]
    if not math.isfinite(level):
        raise VerificationError("energy_gain: the jump closed loop is not mean-square stable (infinite level)")
    if eps is None:
        eps, F, X, rate4 = choose_eps(plants, K, Qa, level)
    else:
        eps = check_positive(eps, "eps")
        F, X = worst_case_feedback(plants, K, Qa, level * (1 + eps))
    gamma = level * (1 + eps)
    A_wc = [p.A + p.B @ k + p.G @ f for p, k, f in zip(plants, K, F)]
    rate2, rate4 = moment_rate(A_wc, Qa, 2), moment_rate(A_wc, Qa, 4)
    duration, e, inf_ratio = best_pulse(plants, K, Qa, F, step, pulse_durations)
    v = unit_pulse(e, n_steps, step, duration)
    fb = LinearFeedback(F, v)
    paths = simulate_paths(plants, K, Qa, fb, n_paths, horizon, step, rng, progress=progress)
    mc = ratio_estimate(paths.z_energy, paths.w_energy)
    grid = exact_second_moments(plants, K, Qa, fb, horizon, step)
    cont = continuous_moments(plants, K, Qa, fb, horizon, step)
    # Dynkin's identity on the continuous chain: E V(x_T) + E int |z|^2 - gamma^2 E int |w|^2 = -gamma^2 int |v|^2
    EV = float(sum(np.sum(X[i] * cont.M[-1, i]) for i in range(2)))
    v_energy = float(step * np.sum(v * v))
    residual = (EV + cont.z_energy[-1] - gamma**2 * cont.w_energy[-1] + gamma**2 * v_energy) / (gamma**2 * cont.w_energy[-1])
    exact_grid = float(np.sqrt(grid.z_energy[-1] / grid.w_energy[-1]))
    by_horizon = {}
    for T in (10.0, 30.0, 100.0, 300.0, 600.0):
        k = int(round(T / step))
        if k <= n_steps and cont.w_energy[k] > 0:
            by_horizon[f"{T:g}"] = float(np.sqrt(cont.z_energy[k] / cont.w_energy[k]))
    ew = np.sort(paths.w_energy)[::-1]
    return {
        "estimate": mc.estimate,
        "standard_error": mc.standard_error,
        "bound": float(level),
        "ratio": mc.estimate / level,
        "gamma_feedback": gamma,
        "eps": eps,
        "second_moment_rate": rate2,
        "fourth_moment_rate": rate4,
        "exact_grid": exact_grid,
        "exact_continuous": float(np.sqrt(cont.z_energy[-1] / cont.w_energy[-1])),
        "exact_continuous_by_horizon": by_horizon,
        "exact_infinite_horizon": inf_ratio,
        "z_score_vs_exact_grid": (mc.estimate - exact_grid) / mc.standard_error if mc.standard_error > 0 else 0.0,
        "dynkin_residual": float(residual),
        "z_energy_mean": float(paths.z_energy.mean()),
        "w_energy_mean": float(paths.w_energy.mean()),
        "w_energy_exact_grid": float(grid.w_energy[-1]),
        "w_energy_top_percent_share": float(ew[: max(1, ew.size // 100)].sum() / ew.sum()),
        "pulse_direction": e,
        "pulse_duration_s": duration,
        "pulse_energy": v_energy,
    }
