"""Monte Carlo of the Markov-jump closed loop (3): sample paths, exact moments, energy gain.

The wing state ``theta(t)`` is the Markov chain of Sec. III (rates ``Q``,
1/s; mode 0 = folded = the Note's mode 1, mode 1 = open); the closed loop is
Eq. (3), ``x' = (A_i + B K_i) x + G w``, ``z = (L + D K_i) x``, with
``x = [V_w (ft/s), q (rad/s), delta_e (rad), xi (ft/s)]`` and
``w = [a_zc (ft/s^2), Vw_dist_dot (ft/s^2), q_dist_dot (rad/s^2)]``.

The simulated system
--------------------
Time is a uniform grid ``t_k = k h``. The mode is the chain observed at the
grid, held between grid points: ``theta_k = theta(t_k)`` has exactly the law
of the continuous chain at ``t_k`` (transition matrix ``P = expm(Q h)``,
:func:`sample_modes`), and the plant is in mode ``theta_k`` on
``[t_k, t_k+1)``. Jumps are thus delayed to the next grid point; the exact
continuous-time answer is computed alongside (:func:`continuous_moments`)
to measure what that costs. The disturbance is held constant on each step
(zero-order hold), or it is the continuous linear feedback
``w(t) = F_theta(t) x(t) + v_k`` (:class:`LinearFeedback`). On each step the
state map ``x -> Phi_i x + Gamma_i u`` and the energies ``int |z|^2 dt``,
``int |w|^2 dt`` over the step are exact (matrix exponentials,
:func:`zoh_maps`): no quadrature error, whatever the stiffness (the RC
closed loop has a pole near -3e5 1/s).

What is computed
----------------
* :func:`simulate_paths`: the sample paths, vectorised across paths.
* :func:`exact_second_moments`: ``E|z(t_k)|^2`` and the expected energies of
  the same discretised system, from the mode-conditioned moments
  ``m_i = E[x 1{theta=i}]``, ``M_i = E[x x^T 1{theta=i}]`` (the validation).
* :func:`energy_gain`: the energy gain of the mode-adapted worst-case
  disturbance against the stochastic bounded-real-lemma level of Sec. IV.A
  (:func:`bound_level`: :func:`replication.mjls.attenuation_level`,
  bracketed by two exact proofs), with the exact value of the same ratio
  beside the estimate.
* :func:`random_deployment`: the scenario of Sec. IV.B with the deployment
  instant drawn from the chain.
* :func:`montecarlo`: all of it, JSON-ready, deterministic for a seed.
"""

from __future__ import annotations

import argparse
import math
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import NamedTuple

import numpy as np
from scipy.linalg import expm

from .augmentation import DEG, AugmentedPlant, augmented_plant, augmented_plants
from .budget import check_size
from .deterministic import closed_loop_norm
from .errors import ConfigError, VerificationError, report
from .files import write_json
from .markov import validate_rate_matrix
from .mjls import JumpSystem, attenuation_level
from .mjls.analysis import brl_riccati
from .parameters import MODES, Parameters, load_config
from .progress import ProgressBar
from .simulation import STEP as SIMULATION_STEP
from .simulation import WINDOW_SUBSTEPS, deployment_fraction, exogenous_input, initial_state
from .theorem import as_gain, closed_loop

__all__ = [
    "DEFAULT_HORIZON",
    "DEFAULT_STEP",
    "EPS_LADDER",
    "FOURTH_MOMENT_MARGIN",
    "PULSE_DURATIONS",
    "LinearFeedback",
    "PathResult",
    "Moments",
    "GainEstimate",
    "ProgressBar",
    "zoh_maps",
    "transition_matrix",
    "sample_modes",
    "simulate_paths",
    "exact_second_moments",
    "continuous_moments",
    "coupled_lyapunov",
    "worst_case_feedback",
    "bound_level",
    "moment_rate",
    "choose_eps",
    "pulse_forms",
    "best_pulse",
    "ratio_estimate",
    "deterministic_signals",
    "energy_gain",
    "validate_moments",
    "random_deployment",
    "montecarlo",
    "estimated_bytes",
    "estimated_seconds",
    "add_parser",
    "main",
]

DEFAULT_HORIZON = 300.0
"""Horizon of the energy-gain runs, s: three open-wing dwell times (``1/q21 = 100 s``)."""

DEFAULT_STEP = 0.01
"""Grid step, s."""

PATH_FLOATS = 32
"""Floats held per sample path besides its switch steps (state, the two step buffers, energies): measured,
378 B per path at the defaults (peak resident memory, 2,000 against 20,000 paths), switch steps included."""

SECONDS_PER_PATH_STEP = 1.5e-7
"""Computing time per path and grid step of the whole study: measured 4.1 ms per path at the default
30,000 steps (2,000 against 20,000 paths, one core of a 2-core machine)."""

EPS_LADDER = (0.003, 0.01, 0.03, 0.1, 0.3, 1.0)
"""Candidate margins: the worst-case feedback is designed at ``gamma = level (1 + eps)`` (:func:`choose_eps`)."""

FOURTH_MOMENT_MARGIN = 0.5
"""``eps`` is the smallest of :data:`EPS_LADDER` whose worst-case loop has ``E|x|^4`` decaying at least this fast, 1/s."""

PULSE_DURATIONS = (0.3, 0.5, 1.0, 1.5, 2.0, 3.0)
"""Candidate durations of the unit pulse ``v`` that starts the worst-case disturbance, s (:func:`best_pulse`)."""

VALIDATION_HORIZON = 20.0
"""Horizon of the moment validation, s."""

VALIDATION_TIMES = (0.25, 0.5, 1.0, 2.0, 5.0, 10.0, 20.0)
"""Times at which Monte Carlo and exact ``E|z(t)|^2`` are compared, s."""

SIGNAL_PATHS_DIVISOR = 10
"""The deterministic test signals (lower bounds, small spread) use ``paths // 10`` paths."""

FLUSH_EVERY = 64
"""Steps between two flushes of negligible state entries (see :func:`_flush_tiny`)."""

FLUSH_RELATIVE = 1e-120
"""State entries below this fraction of the largest one seen are set to zero."""

QUANTILES = (0.05, 0.5, 0.95)
"""Quantiles of the random-deployment scenario."""

# --------------------------------------------------------------------------------------------
# input checks


def _count(value, name: str) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 1:
        raise ConfigError(f"{name}: must be an integer >= 1, got {value!r}")
    return int(value)


def _positive(value, name: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)) or not math.isfinite(value) or value <= 0:
        raise ConfigError(f"{name}: must be a positive finite number, got {value!r}")
    return float(value)


def _n_steps(horizon, step) -> int:
    """Number of grid steps ``horizon / step``; the horizon must be a multiple of the step."""
    horizon, step = _positive(horizon, "horizon"), _positive(step, "step")
    ratio = horizon / step
    n = int(round(ratio))
    if n < 1 or abs(ratio - n) > 1e-9 * max(ratio, 1.0):
        raise ConfigError(f"horizon: {horizon} s is not a positive multiple of the step {step} s")
    return n


def _theta0(theta0) -> int:
    if isinstance(theta0, bool) or not isinstance(theta0, (int, np.integer)) or theta0 not in (0, 1):
        raise ConfigError(f"theta0: the initial mode must be 0 (folded) or 1 (open), got {theta0!r}")
    return int(theta0)


def _rng(rng) -> np.random.Generator:
    if not isinstance(rng, np.random.Generator):
        raise ConfigError(f"rng: must be a numpy.random.Generator (e.g. numpy.random.Generator(numpy.random.PCG64(seed))), got {type(rng).__name__}")
    return rng


def _gains(gains, plants) -> list[np.ndarray]:
    """``[K_folded, K_open]`` from a sequence or a ``{mode: K}`` mapping, each (1, n)."""
    if isinstance(gains, dict):
        missing = [m for m in MODES if m not in gains]
        if missing:
            raise ConfigError(f"gains: missing the gain of mode {missing[0]!r}")
        gains = [gains[m] for m in MODES]
    if len(gains) != len(plants):
        raise ConfigError(f"gains: one gain per mode is needed ({len(plants)}), got {len(gains)}")
    return [as_gain(k, p) for k, p in zip(gains, plants)]


def _plants(plants) -> list[AugmentedPlant]:
    plants = list(plants)
    if len(plants) != 2:
        raise ConfigError(f"plants: the wing has two states, so two plants are needed, got {len(plants)}")
    return plants


# --------------------------------------------------------------------------------------------
# exact one-step maps


def zoh_maps(A, G, H, step: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Exact one-step data of ``x' = A x + G u`` with ``u`` held constant over ``[0, h]``.

    With ``M = [[A, G], [0, 0]]`` and ``E(s) = expm(M s)``::

        Phi = e^{A h},   Gamma = int_0^h e^{A s} ds G,   W = int_0^h E(s)^T H^T H E(s) ds,

    so that ``int_0^h |H [x(s); u]|^2 ds = [x_0; u]^T W [x_0; u]`` exactly.
    ``W`` is computed by Van Loan's block exponential on a step
    ``h / 2^k`` short enough that the anti-stable block ``e^{-M^T h/2^k}``
    cannot overflow, then by the exact doubling
    ``W(2s) = W(s) + E(s)^T W(s) E(s)`` (a sum of positive semidefinite
    terms; stable for the stiff RC loop, whose fastest pole is near -3e5 1/s).

    Parameters
    ----------
    A : (n, n) array
        State matrix, 1/s.
    G : (n, m) array
        Input matrix.
    H : (p, n + m) array
        Output ``y = H [x; u]`` whose energy is wanted.
    step : float
        ``h``, s.

    Returns
    -------
    Phi : (n, n) array
    Gamma : (n, m) array
    W : (n + m, n + m) array, symmetric positive semidefinite
    """
    A, G, H = (np.asarray(a, dtype=float) for a in (A, G, H))
    n, m = A.shape[0], G.shape[1]
    N = n + m
    M = np.zeros((N, N))
    M[:n, :n] = A
    M[:n, n:] = G
    E = expm(M * step)
    size = np.linalg.norm(M, 1) * step
    k = max(0, int(np.ceil(np.log2(size))) + 1) if size > 0.5 else 0
    h0 = step / 2.0**k
    big = np.zeros((2 * N, 2 * N))
    big[:N, :N] = -M.T
    big[:N, N:] = H.T @ H
    big[N:, N:] = M
    F = expm(big * h0)
    E0 = F[N:, N:]
    W = E0.T @ F[:N, N:]
    for _ in range(k):
        W = W + E0.T @ W @ E0
        E0 = E0 @ E0
    return E[:n, :n], E[:n, n:], (W + W.T) / 2


def _factor(W: np.ndarray) -> np.ndarray:
    """``R`` with ``R^T R = W`` (rows for the non-negligible eigenvalues only)."""
    lam, V = np.linalg.eigh(W)
    keep = lam > 1e-14 * max(lam.max(), 0.0)
    return np.sqrt(lam[keep])[:, None] * V[:, keep].T


def transition_matrix(Q, step: float) -> np.ndarray:
    """``P = expm(Q h)``: the law of ``theta(t_k+1)`` given ``theta(t_k)`` (Sec. III, Fig. 1a)."""
    return expm(validate_rate_matrix(Q) * _positive(step, "step"))


class LinearFeedback(NamedTuple):
    """A disturbance in continuous-time linear feedback of the state, ``w(t) = F_theta(t) x(t) + v(t)``.

    Attributes
    ----------
    F : sequence of (m, n) arrays
        ``F_i`` per mode, in ``w`` units per state unit.
    v : (n_steps, m) array
        The open-loop part, held on each grid step (``v_k`` on ``[t_k, t_k+1)``).
    """

    F: Sequence
    v: np.ndarray


class _Maps(NamedTuple):
    """Per-mode one-step data of a closed loop (see :func:`_mode_maps`)."""

    Phi: np.ndarray  # (2, n, n)
    Gamma: np.ndarray  # (2, n, m)
    Wz: np.ndarray  # (2, n + m, n + m)
    Ww: np.ndarray  # (2, n + m, n + m)
    C: np.ndarray  # (2, p, n): z = C_i x
    A: np.ndarray  # (2, n, n) the continuous-time state matrices
    G: np.ndarray  # (n, m)
    F: np.ndarray  # (2, m, n): w = F_i x + u
    feedback: bool


def _mode_maps(plants, K, step: float, F=None) -> _Maps:
    """Exact one-step data of each mode's closed loop, Eq. (3), with ``w = F_i x + u`` (``F = 0``: ``w = u``)."""
    n, m = plants[0].A.shape[0], plants[0].G.shape[1]
    feedback = F is not None
    F = [np.zeros((m, n)) for _ in plants] if F is None else [np.asarray(f, dtype=float).reshape(m, n) for f in F]
    out = {k: [] for k in ("Phi", "Gamma", "Wz", "Ww", "C", "A")}
    for p, k, f in zip(plants, K, F):
        if not np.allclose(p.G, plants[0].G):
            raise ConfigError("plants: G must be the same in both modes (it is, for the Note's plant)")
        A = p.A + p.B @ k + p.G @ f
        C = p.L + p.D @ k
        Phi, Gam, Wz = zoh_maps(A, p.G, np.hstack([C, np.zeros((C.shape[0], m))]), step)
        _, _, Ww = zoh_maps(A, p.G, np.hstack([f, np.eye(m)]), step)
        for key, val in zip(out, (Phi, Gam, Wz, Ww, C, A)):
            out[key].append(val)
    return _Maps(*(np.array(out[k]) for k in out), G=plants[0].G, F=np.array(F), feedback=feedback)


# --------------------------------------------------------------------------------------------
# the mode process


def _switch_steps(P: np.ndarray, n_paths: int, n_steps: int, rng: np.random.Generator, theta0: int) -> np.ndarray:
    """Grid indices of the mode switches of each path, shape (rounds, n_paths).

    With two modes the grid chain leaves mode ``i`` for the other one, and
    its sojourn in ``i`` is geometric with success probability
    ``P[i, 1 - i]`` (steps until the first switch, counted from 1): the
    switches are cumulative sums of geometric draws, alternating the
    probability. Row ``r`` holds the step at which the ``r``-th switch takes
    effect; the last row exceeds ``n_steps`` for every path.
    """
    rows = []
    current = np.zeros(n_paths, dtype=np.int64)
    mode = theta0
    active = np.arange(n_paths)
    while active.size:
        nxt = np.full(n_paths, n_steps + 1, dtype=np.int64)
        nxt[active] = current[active] + rng.geometric(P[mode, 1 - mode], size=active.size)
        rows.append(nxt)
        current = nxt
        active = np.flatnonzero(nxt <= n_steps)
        mode = 1 - mode
    return np.array(rows)


def sample_modes(Q, n_paths: int, n_steps: int, step: float, rng: np.random.Generator, theta0: int = 0) -> np.ndarray:
    """Mode paths of the chain of Sec. III observed on the grid ``t_k = k h``.

    Exact at the grid: ``theta[k]`` has the law of ``theta(t_k)`` of the
    continuous chain, consecutive values follow ``P = expm(Q h)``. Sampled by
    geometric sojourns (two modes: the chain can only switch to the other
    mode), vectorised across paths; a few draws per path instead of one per
    step.

    Parameters
    ----------
    Q : array_like, (2, 2)
        Rate matrix, 1/s (``q_ij`` the rate from mode i to j).
    n_paths, n_steps : int
        Paths, and grid steps after ``t_0 = 0``.
    step : float
        ``h``, s.
    rng : numpy.random.Generator
    theta0 : int
        ``theta(0)``: 0 = folded (the Note's mode 1), 1 = open.

    Returns
    -------
    (n_steps + 1, n_paths) int8 array
        ``theta[k, p]`` in {0, 1}.
    """
    n_paths, n_steps = _count(n_paths, "n_paths"), _count(n_steps, "n_steps")
    theta0, rng = _theta0(theta0), _rng(rng)
    S = _switch_steps(transition_matrix(Q, step), n_paths, n_steps, rng, theta0)
    flips = np.zeros((n_steps + 1, n_paths), dtype=np.int8)
    cols = np.arange(n_paths)
    for row in S:
        ok = row <= n_steps
        flips[row[ok], cols[ok]] = 1
    flips[0] = theta0
    return np.bitwise_xor.accumulate(flips, axis=0)


# --------------------------------------------------------------------------------------------
# sample paths


class PathResult(NamedTuple):
    """Sample paths of the closed loop (3).

    Attributes
    ----------
    z_energy : (n_paths,) array
        ``int_0^T |z|^2 dt`` per path (``z = [beta xi, rho delta_ec]``; units of z squared times s).
    w_energy : (n_paths,) array
        ``int_0^T |w|^2 dt`` per path (the exogenous input's units squared times s).
    z_sq : (len(z_at), n_paths) array
        ``|z(t_k)|^2`` at the requested steps (the mode ``theta_k`` applies at ``t_k``).
    z_at : (len(z_at),) int array
        The steps ``k`` of ``z_sq``.
    x : (n_steps + 1, record_paths, n) array
        State trajectories of the first ``record_paths`` paths (empty if none).
    theta : (n_steps + 1, record_paths) int8 array
        Their modes.
    t : (n_steps + 1,) array
        The grid, s.
    """

    z_energy: np.ndarray
    w_energy: np.ndarray
    z_sq: np.ndarray
    z_at: np.ndarray
    x: np.ndarray
    theta: np.ndarray
    t: np.ndarray


class _Kernel(NamedTuple):
    """Row layout of the per-mode step matrices of :func:`simulate_paths`."""

    n: int
    z_rows: slice
    z_lin: int | None
    w_rows: slice | None
    w_lin: int | None
    height: int


def _affine_layout(maps: _Maps, per_path_w: bool):
    """Per-mode factors for a disturbance common to all paths (or a feedback with common ``v``).

    The state is carried as ``[x; 1]``; with ``u`` common, the step energy
    ``[x; u]^T W [x; u] = |R_xx x|^2 + 2 u^T W_ux x + u^T W_uu u`` needs the
    ``n`` rows of ``R_xx`` (``R_xx^T R_xx = W_xx``) and one affine row.
    """
    n = maps.Phi.shape[1]
    Rz = [_factor(W[:n, :n]) for W in maps.Wz]
    Rw = [_factor(W[:n, :n]) for W in maps.Ww] if per_path_w else None
    rz = max(r.shape[0] for r in Rz)
    z_rows = slice(n + 1, n + 1 + rz)
    z_lin = n + 1 + rz
    if per_path_w:
        rw = max(r.shape[0] for r in Rw)
        w_rows, w_lin = slice(z_lin + 1, z_lin + 1 + rw), z_lin + 1 + rw
        height = w_lin + 1
    else:
        w_rows = w_lin = None
        height = z_lin + 1
    return _Kernel(n, z_rows, z_lin, w_rows, w_lin, height), Rz, Rw


def _affine_matrices(maps: _Maps, layout: _Kernel, Rz, Rw, u: np.ndarray) -> list[np.ndarray]:
    """``T_i(u)`` with ``T_i(u) [x; 1] = [x_k+1; 1; R_xx^z x; z affine; R_xx^w x; w affine]`` for each mode."""
    n = layout.n
    out = []
    for i in range(2):
        T = np.zeros((layout.height, n + 1))
        T[:n, :n] = maps.Phi[i]
        T[:n, n] = maps.Gamma[i] @ u
        T[n, n] = 1.0
        T[layout.z_rows.start : layout.z_rows.start + Rz[i].shape[0], :n] = Rz[i]
        T[layout.z_lin, :n] = 2 * u @ maps.Wz[i][n:, :n]
        T[layout.z_lin, n] = u @ maps.Wz[i][n:, n:] @ u
        if Rw is not None:
            T[layout.w_rows.start : layout.w_rows.start + Rw[i].shape[0], :n] = Rw[i]
            T[layout.w_lin, :n] = 2 * u @ maps.Ww[i][n:, :n]
            T[layout.w_lin, n] = u @ maps.Ww[i][n:, n:] @ u
        out.append(T)
    return out


def _policy_matrices(maps: _Maps) -> tuple[_Kernel, list[np.ndarray]]:
    """``T_i`` with ``T_i [x; u] = [x_k+1; R^z [x; u]; R^w [x; u]]`` for a per-path ``u`` (a policy)."""
    n = maps.Phi.shape[1]
    Rz = [_factor(W) for W in maps.Wz]
    Rw = [_factor(W) for W in maps.Ww]
    rz, rw = max(r.shape[0] for r in Rz), max(r.shape[0] for r in Rw)
    N = maps.Wz.shape[1]
    layout = _Kernel(n, slice(n, n + rz), None, slice(n + rz, n + rz + rw), None, n + rz + rw)
    out = []
    for i in range(2):
        T = np.zeros((layout.height, N))
        T[:n] = np.hstack([maps.Phi[i], maps.Gamma[i]])
        T[n : n + Rz[i].shape[0]] = Rz[i]
        T[n + rz : n + rz + Rw[i].shape[0]] = Rw[i]
        out.append(T)
    return layout, out


def _input_source(w, n_steps: int, m: int, n: int):
    """Classify ``w``: returns ``(F, inputs, policy)``.

    ``F`` the feedback matrices (or ``None``), ``inputs`` the (n_steps, m)
    array held on the grid (``v`` for a feedback), ``policy`` a callable or ``None``.
    """
    if isinstance(w, LinearFeedback):
        F = list(w.F)
        if len(F) != 2:
            raise ConfigError(f"w: LinearFeedback.F needs one matrix per mode, got {len(F)}")
        for f in F:
            f = np.asarray(f, dtype=float)
            if f.size != m * n or not np.all(np.isfinite(f)):
                raise ConfigError(f"w: each LinearFeedback.F_i must be a finite ({m}, {n}) matrix, got shape {f.shape}")
        return F, _signal(w.v, n_steps, m), None
    if callable(w):
        return None, None, w
    return None, _signal(w, n_steps, m), None


def _signal(w, n_steps: int, m: int) -> np.ndarray:
    try:
        a = np.asarray(w, dtype=float)
    except (TypeError, ValueError):
        raise ConfigError(f"w: must be an (n_steps, {m}) array, a LinearFeedback or a callable policy(k, theta, x)") from None
    if a.shape != (n_steps, m):
        raise ConfigError(f"w: a deterministic disturbance must have shape (n_steps, m) = ({n_steps}, {m}), got {a.shape}")
    if not np.all(np.isfinite(a)):
        raise ConfigError("w: entries must be finite")
    return a


class _Columns:
    """Per-path arrays kept in column order, folded paths first: ``[0, nf)`` folded, ``[nf, P)`` open.

    Each mode's block is then one matrix product (the paths "grouped by
    mode"); a mode switch swaps the few misplaced columns between the blocks.
    """

    def __init__(self, state: np.ndarray, theta0: int, S: np.ndarray):
        P = state.shape[1]
        self.state = state
        self.ids = np.arange(P)
        self.theta = np.full(P, theta0, dtype=np.int8)
        self.nf = P if theta0 == 0 else 0
        self.ptr = np.zeros(P, dtype=np.int64)
        self.nxt = S[0].copy()
        self.S = S
        self.ez = np.zeros(P)
        self.ew = np.zeros(P)

    def switch(self, k: int) -> None:
        """Apply the switches taking effect at step ``k`` and regroup the columns."""
        hit = np.flatnonzero(self.nxt == k)
        if not hit.size:
            return
        self.theta[hit] ^= 1
        self.ptr[hit] += 1
        self.nxt[hit] = self.S[self.ptr[hit], self.ids[hit]]
        nf = self.nf - int(np.count_nonzero(hit < self.nf)) + int(np.count_nonzero(hit >= self.nf))
        a = np.flatnonzero(self.theta[:nf] == 1)
        b = nf + np.flatnonzero(self.theta[nf:] == 0)
        self.nf = nf
        if a.size:
            for arr in (self.ids, self.theta, self.ptr, self.nxt, self.ez, self.ew):
                arr[a], arr[b] = arr[b], arr[a]
            self.state[:, a], self.state[:, b] = self.state[:, b], self.state[:, a]

    def in_path_order(self, values: np.ndarray) -> np.ndarray:
        """Column-ordered ``values`` (last axis) back in path order."""
        out = np.empty_like(values)
        out[..., self.ids] = values
        return out


def _flush_tiny(x: np.ndarray, peak: float) -> float:
    """Set to zero the entries of ``x`` below ``FLUSH_RELATIVE`` times the largest seen so far; return that peak.

    A decaying state would otherwise reach subnormal numbers (``e^-800`` after
    100 s at 8 1/s), which slow the arithmetic tenfold; their energy is below
    ``1e-240`` of the peak's.
    """
    peak = max(peak, float(np.max(np.abs(x), initial=0.0)))
    np.putmask(x, np.abs(x) < FLUSH_RELATIVE * peak, 0.0)
    return peak


def simulate_paths(
    plants,
    gains,
    Q,
    w,
    n_paths: int,
    horizon: float,
    step: float,
    rng: np.random.Generator,
    x0=None,
    theta0: int = 0,
    z_at: Sequence[int] = (),
    record_paths: int = 0,
    progress: Callable[[float], None] | None = None,
) -> PathResult:
    """Sample paths of the jump closed loop (3) on the grid, vectorised across paths.

    On step ``k`` every path in mode ``i = theta_k`` moves by the exact
    zero-order-hold map ``x_k+1 = Phi_i x_k + Gamma_i u_k`` and gains the
    exact step energies (:func:`zoh_maps`); then the mode moves on by the
    grid chain (:func:`sample_modes`, whose random draws it shares: the same
    generator state gives the same mode paths). The paths are kept grouped
    by mode, so that each step is one small matrix product per mode; every
    64 steps state entries below ``1e-120`` of the largest are set to zero
    (:func:`_flush_tiny`: subnormal numbers would slow a decaying run tenfold).

    Parameters
    ----------
    plants : sequence of two AugmentedPlant
        Sec. II.C, folded then open.
    gains : sequence of two gains, or ``{"folded": K_1, "open": K_2}``
        ``u = K_i x`` (each (1, 4)); the same gain twice for RC.
    Q : array_like, (2, 2)
        Rate matrix of the chain, 1/s.
    w : (n_steps, m) array, LinearFeedback, or callable
        The disturbance ``w = [a_zc, Vw_dist_dot, q_dist_dot]``: an array is
        the same deterministic signal for every path, held on each step; a
        :class:`LinearFeedback` is ``w(t) = F_theta(t) x(t) + v_k`` in
        continuous time; a callable ``policy(k, theta_k, x_k)`` (``theta_k``
        the (n_paths,) modes, ``x_k`` the (n_paths, n) states at ``t_k``)
        returns the (n_paths, m) value held on ``[t_k, t_k+1)``: a causal,
        mode-adapted (sample-and-hold) disturbance.
    n_paths : int
    horizon, step : float
        ``T`` and ``h``, s; ``T`` a multiple of ``h``.
    rng : numpy.random.Generator
    x0 : (n,) or (n_paths, n) array, optional
        Initial state (default 0, as in Eq. (1)).
    theta0 : int
        Initial mode (0 = folded).
    z_at : sequence of int
        Steps ``k`` at which to keep ``|z(t_k)|^2`` of every path.
    record_paths : int
        Keep the whole trajectory of the first ``record_paths`` paths.
    progress : callable, optional
        Called with the fraction done, about a hundred times.

    Returns
    -------
    PathResult
    """
    plants = _plants(plants)
    K = _gains(gains, plants)
    Qa = validate_rate_matrix(Q)
    n_paths = _count(n_paths, "n_paths")
    n_steps = _n_steps(horizon, step)
    theta0, rng = _theta0(theta0), _rng(rng)
    n, m = plants[0].A.shape[0], plants[0].G.shape[1]
    F, inputs, policy = _input_source(w, n_steps, m, n)
    z_at = np.asarray(sorted(set(int(k) for k in z_at)), dtype=np.int64)
    if z_at.size and (z_at[0] < 0 or z_at[-1] > n_steps):
        raise ConfigError(f"z_at: steps must lie in 0..{n_steps}, got {z_at[0]}..{z_at[-1]}")
    if isinstance(record_paths, bool) or not isinstance(record_paths, (int, np.integer)) or not 0 <= record_paths <= n_paths:
        raise ConfigError(f"record_paths: must be an integer in 0..n_paths, got {record_paths!r}")
    state = np.zeros((n + 1, n_paths))
    state[n] = 1.0
    if x0 is not None:
        x0 = np.asarray(x0, dtype=float)
        if x0.shape not in ((n,), (n_paths, n)) or not np.all(np.isfinite(x0)):
            raise ConfigError(f"x0: must be a finite ({n},) or ({n_paths}, {n}) array, got shape {x0.shape}")
        state[:n] = x0.T if x0.ndim == 2 else x0[:, None]
    S = _switch_steps(transition_matrix(Qa, step), n_paths, n_steps, rng, theta0)
    maps = _mode_maps(plants, K, step, F)
    per_path_w = policy is not None or maps.feedback
    if policy is None:
        layout, Rz, Rw = _affine_layout(maps, per_path_w)
        T_of = {}
    else:
        layout, T_pol = _policy_matrices(maps)
    if policy is None:  # two buffers of the step's rows: the state [x; 1] is the top of the current one
        buffers = [np.empty((layout.height, n_paths)), np.empty((layout.height, n_paths))]
        buffers[0][: n + 1] = state
        state = buffers[0][: n + 1]
    else:
        buffers = [np.empty((layout.height, n_paths))]
    current = 0
    cols = _Columns(state, theta0, S)
    common_w = 0.0
    z_sq = np.zeros((z_at.size, n_paths))
    z_pos = {int(k): j for j, k in enumerate(z_at)}
    xr = np.zeros((n_steps + 1, record_paths, n))
    thr = np.zeros((n_steps + 1, record_paths), dtype=np.int8)
    tick = max(1, n_steps // 100)
    peak = 0.0
    for k in range(n_steps + 1):
        if record_paths or k in z_pos:
            x_paths = cols.in_path_order(cols.state[:n])
            th_paths = cols.in_path_order(cols.theta)
            if record_paths:
                xr[k], thr[k] = x_paths[:, :record_paths].T, th_paths[:record_paths]
            if k in z_pos:
                z = np.where(th_paths.astype(bool), maps.C[1] @ x_paths, maps.C[0] @ x_paths)
                z_sq[z_pos[k]] = np.einsum("ip,ip->p", z, z)
        if k == n_steps:
            break
        nf = cols.nf
        if policy is not None:
            u = np.asarray(policy(k, cols.in_path_order(cols.theta), cols.in_path_order(cols.state[:n]).T), dtype=float)
            if u.shape != (n_paths, m):
                raise ConfigError(f"w: the policy must return an ({n_paths}, {m}) array, got {u.shape} at step {k}")
            inp = np.vstack([cols.state[:n], u[cols.ids].T])
            T0, T1 = T_pol
            out = buffers[0]
        else:
            uk = inputs[k]
            key = uk.tobytes()
            if key not in T_of:
                if len(T_of) > 64:
                    T_of.clear()
                T_of[key] = _affine_matrices(maps, layout, Rz, Rw, uk)
            T0, T1 = T_of[key]
            inp = cols.state
            out = buffers[1 - current]
            if not per_path_w:
                common_w += step * float(uk @ uk)
        np.matmul(T0, inp[:, :nf], out=out[:, :nf])
        np.matmul(T1, inp[:, nf:], out=out[:, nf:])
        zr = out[layout.z_rows]
        cols.ez += np.einsum("ip,ip->p", zr, zr)
        if layout.z_lin is not None:
            cols.ez += out[layout.z_lin]
        if per_path_w:
            wr = out[layout.w_rows]
            cols.ew += np.einsum("ip,ip->p", wr, wr)
            if layout.w_lin is not None:
                cols.ew += out[layout.w_lin]
        if policy is None:
            current = 1 - current
            cols.state = out[: n + 1]
        else:
            cols.state[:n] = out[:n]
        cols.switch(k + 1)
        if (k + 1) % FLUSH_EVERY == 0:
            peak = _flush_tiny(cols.state[:n], peak)
        if progress is not None and (k + 1) % tick == 0:
            progress((k + 1) / n_steps)
    ez, ew = cols.in_path_order(cols.ez), cols.in_path_order(cols.ew)
    if not per_path_w:
        ew[:] = common_w
    if not (np.all(np.isfinite(ez)) and np.all(np.isfinite(ew))):
        raise VerificationError("simulate_paths: non-finite energies (an unstable closed loop or a diverging policy)")
    return PathResult(ez, ew, z_sq, z_at, xr, thr, np.arange(n_steps + 1) * step)


# --------------------------------------------------------------------------------------------
# exact moments


class Moments(NamedTuple):
    """Exact mode-conditioned moments and expected energies on the grid.

    Attributes
    ----------
    t : (K + 1,) array
        ``t_k``, s.
    p : (K + 1, 2) array
        ``P(theta(t_k) = i)``.
    z_sq : (K + 1,) array
        ``E|z(t_k)|^2``.
    z_energy, w_energy : (K + 1,) arrays
        ``E int_0^t_k |z|^2 dt``, ``E int_0^t_k |w|^2 dt``.
    m : (K + 1, 2, n) array
        ``E[x(t_k) 1{theta(t_k) = i}]``.
    M : (K + 1, 2, n, n) array
        ``E[x(t_k) x(t_k)^T 1{theta(t_k) = i}]``.
    """

    t: np.ndarray
    p: np.ndarray
    z_sq: np.ndarray
    z_energy: np.ndarray
    w_energy: np.ndarray
    m: np.ndarray
    M: np.ndarray


def _unpack(S: np.ndarray, n: int, t: np.ndarray, C: np.ndarray) -> Moments:
    """Split stacked moment vectors ``[p, m, vec M, Ez, Ew]`` (rows) into :class:`Moments`."""
    K = S.shape[0]
    p = S[:, :2]
    m = S[:, 2 : 2 + 2 * n].reshape(K, 2, n)
    M = S[:, 2 + 2 * n : 2 + 2 * n + 2 * n * n].reshape(K, 2, n, n)
    z_sq = np.einsum("ipa,kiab,ipb->k", C, M, C)
    return Moments(t, p, z_sq, S[:, -2], S[:, -1], m, M)


def _initial_moments(n: int, x0, theta0: int) -> np.ndarray:
    s = np.zeros(2 + 2 * n + 2 * n * n + 2)
    x = np.zeros(n) if x0 is None else np.asarray(x0, dtype=float).reshape(n)
    s[theta0] = 1.0
    s[2 + theta0 * n : 2 + (theta0 + 1) * n] = x
    s[2 + 2 * n + theta0 * n * n : 2 + 2 * n + (theta0 + 1) * n * n] = np.outer(x, x).ravel()
    return s


def _grid_step(s: np.ndarray, u: np.ndarray, maps: _Maps, P: np.ndarray) -> np.ndarray:
    """One step of the moment recursion of the discretised jump system, for columns ``s`` (D, c).

    The mode ``i`` holds on ``[t_k, t_k+1)``, then ``theta_k+1`` is drawn from
    ``P[i, :]`` independently of ``x`` (the chain is exogenous)::

        p_j'  = sum_i P_ij p_i
        m_j'  = sum_i P_ij (Phi_i m_i + Gamma_i u p_i)
        M_j'  = sum_i P_ij (Phi_i M_i Phi_i^T + Phi_i m_i u^T Gamma_i^T + Gamma_i u m_i^T Phi_i^T + p_i Gamma_i u u^T Gamma_i^T)
        Ez'   = Ez + sum_i tr(W^z_i Xi_i),   Ew' likewise,   Xi_i = [[M_i, m_i u^T], [u m_i^T, p_i u u^T]]
    """
    n = maps.Phi.shape[1]
    c = s.shape[1]
    p = s[:2]  # (2, c)
    m = s[2 : 2 + 2 * n].reshape(2, n, c)
    M = s[2 + 2 * n : 2 + 2 * n + 2 * n * n].reshape(2, n, n, c)
    Phi, Gam = maps.Phi, maps.Gamma
    Gu = Gam @ u  # (2, n)
    a = np.einsum("iab,ibc->iac", Phi, m) + Gu[:, :, None] * p[:, None, :]
    PM = np.einsum("iab,ibdc,ied->iaec", Phi, M, Phi)
    Pm = np.einsum("iab,ibc->iac", Phi, m)
    cross = np.einsum("iac,ie->iaec", Pm, Gu)
    B = PM + cross + cross.transpose(0, 2, 1, 3) + np.einsum("ia,ie,ic->iaec", Gu, Gu, p)
    N = n + u.size
    Xi = np.zeros((2, N, N, c))
    Xi[:, :n, :n] = M
    Xi[:, :n, n:] = m[:, :, None, :] * u[None, None, :, None]
    Xi[:, n:, :n] = Xi[:, :n, n:].transpose(0, 2, 1, 3)
    Xi[:, n:, n:] = np.einsum("a,b,ic->iabc", u, u, p)
    out = np.empty_like(s)
    out[:2] = P.T @ p
    out[2 : 2 + 2 * n] = np.einsum("ij,iac->jac", P, a).reshape(2 * n, c)
    out[2 + 2 * n : 2 + 2 * n + 2 * n * n] = np.einsum("ij,iaec->jaec", P, B).reshape(2 * n * n, c)
    out[-2] = s[-2] + np.einsum("iab,iabc->c", maps.Wz, Xi)
    out[-1] = s[-1] + np.einsum("iab,iabc->c", maps.Ww, Xi)
    return out


def _propagate(s0: np.ndarray, inputs: np.ndarray, operator: Callable[[np.ndarray], np.ndarray], step_fn) -> np.ndarray:
    """Moment vectors at every grid point: a cached linear operator for repeated input rows, else ``step_fn``."""
    n_steps = inputs.shape[0]
    out = np.empty((n_steps + 1, s0.size))
    out[0] = s0
    rows, inverse = np.unique(inputs, axis=0, return_inverse=True)
    inverse = np.ravel(inverse)
    cached = rows.shape[0] <= 16
    ops = [operator(r) for r in rows] if cached else None
    s = s0
    for k in range(n_steps):
        s = ops[inverse[k]] @ s if cached else step_fn(s, inputs[k])
        out[k + 1] = s
    return out


def _moment_inputs(plants, gains, w, horizon, step):
    plants = _plants(plants)
    K = _gains(gains, plants)
    n_steps = _n_steps(horizon, step)
    m = plants[0].G.shape[1]
    if callable(w) and not isinstance(w, LinearFeedback):
        raise ConfigError("w: exact moments need a deterministic disturbance or a LinearFeedback, not a general policy")
    F, inputs, _ = _input_source(w, n_steps, m, plants[0].A.shape[0])
    return plants, K, n_steps, F, inputs


def exact_second_moments(plants, gains, Q, w, horizon: float, step: float, x0=None, theta0: int = 0) -> Moments:
    """Exact ``E|z(t_k)|^2`` and expected energies of the discretised jump system that :func:`simulate_paths` samples.

    The discrete-time jump system: transition matrix ``P = expm(Q h)``, the
    zero-order-hold maps of each mode (:func:`zoh_maps`), and a
    deterministic ``w`` (or a :class:`LinearFeedback` with deterministic
    ``v``). With ``p_i = P(theta_k = i)``, ``m_i = E[x_k 1{theta_k = i}]``,
    ``M_i = E[x_k x_k^T 1{theta_k = i}]`` the recursion is that of
    :func:`_grid_step` (``theta_k+1`` is drawn after the state update,
    independently of ``x``); ``E|z(t_k)|^2 = sum_i tr(C_i M_i C_i^T)``,
    ``C_i = L + D K_i``.

    Parameters
    ----------
    plants, gains, Q, horizon, step, x0, theta0
        As :func:`simulate_paths` (``x0`` common to all paths).
    w : (n_steps, m) array or LinearFeedback

    Returns
    -------
    Moments
    """
    plants, K, n_steps, F, inputs = _moment_inputs(plants, gains, w, horizon, step)
    P = transition_matrix(Q, step)
    maps = _mode_maps(plants, K, step, F)
    n = plants[0].A.shape[0]
    s0 = _initial_moments(n, x0, _theta0(theta0))

    def step_fn(s, u):
        return _grid_step(s[:, None], u, maps, P)[:, 0]

    def operator(u):
        return _grid_step(np.eye(s0.size), u, maps, P)

    S = _propagate(s0, inputs, operator, step_fn)
    return _unpack(S, n, np.arange(n_steps + 1) * step, maps.C)


def _generator(maps: _Maps, Q: np.ndarray, u: np.ndarray) -> np.ndarray:
    """Generator of the moment vector ``[p, m, vec M, Ez, Ew]`` of the continuous-time jump system, input ``u``.

    For ``x' = A_i x + G u`` (``A_i`` the closed loop of mode ``i``, with the
    feedback if any) and the continuous chain::

        p_i' = sum_j q_ji p_j
        m_i' = A_i m_i + G u p_i + sum_j q_ji m_j
        M_i' = A_i M_i + M_i A_i^T + G u m_i^T + m_i u^T G^T + sum_j q_ji M_j
        Ez'  = sum_i tr(C_i^T C_i M_i)
        Ew'  = sum_i tr(F_i^T F_i M_i) + 2 u^T F_i m_i + |u|^2 p_i
    """
    n = maps.A.shape[1]
    D = 2 + 2 * n + 2 * n * n + 2
    out = np.zeros((D, D))
    I = np.eye(n)
    b = maps.G @ u
    sp, sm, sM = slice(0, 2), lambda i: slice(2 + i * n, 2 + (i + 1) * n), lambda i: slice(2 + 2 * n + i * n * n, 2 + 2 * n + (i + 1) * n * n)
    out[sp, sp] = Q.T
    for i in range(2):
        A = maps.A[i]
        for j in range(2):
            out[sm(i), sm(j)] += Q[j, i] * I
            out[sM(i), sM(j)] += Q[j, i] * np.eye(n * n)
        out[sm(i), sm(i)] += A
        out[sm(i), i] += b
        out[sM(i), sM(i)] += np.kron(A, I) + np.kron(I, A)
        out[sM(i), sm(i)] += np.kron(b[:, None], I) + np.kron(I, b[:, None])
        out[-2, sM(i)] = (maps.C[i].T @ maps.C[i]).ravel()
        F = maps.F[i]
        out[-1, sM(i)] = (F.T @ F).ravel()
        out[-1, sm(i)] = 2 * F.T @ u
        out[-1, i] = u @ u
    return out


def continuous_moments(plants, gains, Q, w, horizon: float, step: float, x0=None, theta0: int = 0) -> Moments:
    """Exact moments and expected energies of the continuous-time jump system (3), reported on the grid.

    Unlike :func:`exact_second_moments` the chain jumps at any instant (the
    system of the Note); only ``w`` (or ``v``) is held on the grid. The
    moments obey the linear ODE of :func:`_generator`, integrated exactly
    step by step (``expm`` of the generator, one per distinct input row:
    meant for piecewise-constant signals with few levels, such as a pulse).

    Parameters
    ----------
    As :func:`exact_second_moments`.
    """
    plants, K, n_steps, F, inputs = _moment_inputs(plants, gains, w, horizon, step)
    Qa = validate_rate_matrix(Q)
    maps = _mode_maps(plants, K, step, F)
    n = plants[0].A.shape[0]
    s0 = _initial_moments(n, x0, _theta0(theta0))

    def operator(u):
        return expm(_generator(maps, Qa, u) * step)

    def step_fn(s, u):
        return operator(u) @ s

    S = _propagate(s0, inputs, operator, step_fn)
    return _unpack(S, n, np.arange(n_steps + 1) * step, maps.C)


def coupled_lyapunov(A_modes, Q, R_modes) -> list[np.ndarray]:
    """Solve ``A_i^T Y_i + Y_i A_i + sum_j q_ij Y_j + R_i = 0`` for both modes (cost-to-go of a jump system).

    ``x^T Y_i x = E[int_0^inf x^T R_theta x dt | x(0) = x, theta(0) = i]``
    for the mean-square stable ``dx = A_theta x dt`` (the adjoint of
    :func:`replication.markov.mean_square_stability_matrix`).

    Raises
    ------
    VerificationError
        If the system is not mean-square stable (no finite cost-to-go).
    """
    Qa = np.asarray(Q, dtype=float)
    n = A_modes[0].shape[0]
    N = len(A_modes)
    L = np.zeros((N * n * n, N * n * n))
    I = np.eye(n)
    for i, A in enumerate(A_modes):
        for j in range(N):
            L[i * n * n : (i + 1) * n * n, j * n * n : (j + 1) * n * n] += Qa[i, j] * np.eye(n * n)
        L[i * n * n : (i + 1) * n * n, i * n * n : (i + 1) * n * n] += np.kron(A.T, I) + np.kron(I, A.T)
    if np.max(np.linalg.eigvals(L).real) >= 0:
        raise VerificationError("coupled_lyapunov: the jump system is not mean-square stable")
    Y = np.linalg.solve(L, -np.concatenate([np.asarray(R, dtype=float).ravel() for R in R_modes]))
    return [(y.reshape(n, n) + y.reshape(n, n).T) / 2 for y in np.split(Y, N)]


# --------------------------------------------------------------------------------------------
# the energy gain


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
    plants = _plants(plants)
    X = brl_riccati(JumpSystem.from_plants(plants, validate_rate_matrix(Q)), _gains(gains, plants), gamma)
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
    plants = _plants(plants)
    lev = attenuation_level(JumpSystem.from_plants(plants, validate_rate_matrix(Q)), _gains(gains, plants), strict=False)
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
    plants = _plants(plants)
    K = _gains(gains, plants)
    for eps in sorted(ladder):
        F, X = worst_case_feedback(plants, K, Q, level * (1 + _positive(eps, "eps")))
        A = [p.A + p.B @ k + p.G @ f for p, k, f in zip(plants, K, F)]
        rate = moment_rate(A, Q, 4)
        if rate < -margin:
            return float(eps), F, X, rate
    raise VerificationError(f"choose_eps: no margin of {tuple(ladder)} gives a worst-case loop stable in the fourth moment")


def pulse_forms(plants, gains, Q, F, duration: float, theta0: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """Exact ``E int_0^inf |z|^2`` and ``E int_0^inf |w|^2`` as quadratic forms in the pulse direction ``e``.

    The disturbance is ``w = F_theta x + v``, ``v = e`` on ``[0, duration)``
    and 0 after, ``x_0 = 0``, on the continuous-time chain. Over the pulse the
    moments follow the generator of :func:`_generator` (one matrix
    exponential over the whole pulse, ``v`` being constant); after it, the
    cost-to-go matrices of :func:`coupled_lyapunov` give the tails. All
    moments are quadratic in ``e``: the forms follow by polarisation from
    ``m (m + 1) / 2`` directions.

    Returns
    -------
    Z, W : (m, m) arrays
        ``E int |z|^2 = e^T Z e`` and ``E int |w|^2 = e^T W e``.
    """
    plants = _plants(plants)
    K = _gains(gains, plants)
    Qa = validate_rate_matrix(Q)
    duration = _positive(duration, "duration")
    n, m = plants[0].A.shape[0], plants[0].G.shape[1]
    maps = _mode_maps(plants, K, duration, F)
    Yz, Yw = _tail_costs(plants, K, Qa, maps.F)
    s0 = _initial_moments(n, None, _theta0(theta0))

    def energies(u):
        s = expm(_generator(maps, Qa, u) * duration) @ s0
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
        T = max(1, int(round(_positive(T, "durations") / step))) * step
        Z, W = pulse_forms(plants, gains, Q, F, T, theta0)
        lam, V = eigh(Z, W)
        e = V[:, -1] / np.linalg.norm(V[:, -1])
        e = e * np.sign(e[np.argmax(np.abs(e))])
        if best is None or lam[-1] > best[2]:
            best = (T, e, float(lam[-1]))
    return best[0], best[1], float(np.sqrt(best[2]))


def _pulse(direction: np.ndarray, n_steps: int, step: float, duration: float) -> np.ndarray:
    """``v_k = e`` for ``t_k < duration``, else 0: a unit pulse, (n_steps, m)."""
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
    K = _gains(gains, plants)
    t = np.arange(n_steps) * step
    norm = closed_loop_norm(plants[1], K[1])
    wpk = norm.peak_frequency if np.isfinite(norm.peak_frequency) else 0.0
    sys_open = closed_loop(plants[1], K[1])
    H = sys_open.C @ np.linalg.solve(1j * wpk * np.eye(sys_open.nstates) - sys_open.A, sys_open.B)
    u = np.linalg.svd(H)[2][0].conj()
    sine = np.real(u[None, :] * np.exp(1j * wpk * t)[:, None])
    signals = {
        "pulse": _pulse(direction, n_steps, step, duration),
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
    plants = _plants(plants)
    K = _gains(gains, plants)
    Qa = validate_rate_matrix(Q)
    n_steps = _n_steps(horizon, step)
    if level is None:
        level = bound_level(plants, K, Qa)["value"]
    if not math.isfinite(level):
        raise VerificationError("energy_gain: the jump closed loop is not mean-square stable (infinite level)")
    if eps is None:
        eps, F, X, rate4 = choose_eps(plants, K, Qa, level)
    else:
        eps = _positive(eps, "eps")
        F, X = worst_case_feedback(plants, K, Qa, level * (1 + eps))
    gamma = level * (1 + eps)
    A_wc = [p.A + p.B @ k + p.G @ f for p, k, f in zip(plants, K, F)]
    rate2, rate4 = moment_rate(A_wc, Qa, 2), moment_rate(A_wc, Qa, 4)
    duration, e, inf_ratio = best_pulse(plants, K, Qa, F, step, pulse_durations)
    v = _pulse(e, n_steps, step, duration)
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


# --------------------------------------------------------------------------------------------
# validation


def validate_moments(plants, gains, Q, w, n_paths: int, horizon: float, step: float, rng: np.random.Generator, times: Sequence[float] = VALIDATION_TIMES) -> dict:
    """Monte Carlo mean of ``|z(t)|^2`` against :func:`exact_second_moments`: z-scores at ``times``.

    The z-scores need a few thousand paths. Once the loop has settled in the
    open mode, ``|z(t)|^2`` is nearly the same on every path except the
    few whose wings refolded in the last seconds (probability about
    ``q21 = 0.01`` 1/s times the settling time): a small sample that holds
    none of them has a tiny spread and misses their share of the mean
    (measured for SDH at 10 s: z = -5.6 with 200 paths, |z| < 1 with 5000).

    Returns
    -------
    dict
        ``times_s``, ``exact``, ``monte_carlo``, ``standard_error``,
        ``z_scores`` (``(mean - exact) / se``), ``max_abs_z_score``; also the
        energy ``E int_0^T |z|^2`` both ways with its z-score.
    """
    _n_steps(horizon, step)
    ks = sorted({int(round(t / step)) for t in times if 0 < t <= horizon + 1e-12})
    if not ks:
        raise ConfigError(f"times: none lies in (0, {horizon}] s")
    exact = exact_second_moments(plants, gains, Q, w, horizon, step)
    paths = simulate_paths(plants, gains, Q, w, n_paths, horizon, step, rng, z_at=ks)
    mean = paths.z_sq.mean(axis=1)
    se = paths.z_sq.std(axis=1, ddof=1) / np.sqrt(n_paths) if n_paths > 1 else np.full(len(ks), np.nan)
    ex = exact.z_sq[ks]
    z = np.where(se > 0, (mean - ex) / np.where(se > 0, se, 1.0), 0.0)
    e_mean, e_se = paths.z_energy.mean(), paths.z_energy.std(ddof=1) / np.sqrt(n_paths) if n_paths > 1 else np.nan
    return {
        "times_s": [k * step for k in ks],
        "exact": ex,
        "monte_carlo": mean,
        "standard_error": se,
        "z_scores": z,
        "max_abs_z_score": float(np.max(np.abs(z))),
        "z_energy_exact": float(exact.z_energy[-1]),
        "z_energy_monte_carlo": float(e_mean),
        "z_energy_z_score": float((e_mean - exact.z_energy[-1]) / e_se) if e_se > 0 else 0.0,
    }


# --------------------------------------------------------------------------------------------
# Sec. IV.B with a random deployment instant


def _deployment_maps(params: Parameters, f: AugmentedPlant, o: AugmentedPlant, K1, K2, duration: float, window: float) -> np.ndarray:
    """Transition matrices ``Psi_k`` of ``[x; 1]`` from the deployment instant to ``s_k = k STEP`` (local time).

    The Sec. IV.B deployment: plant, gains, disturbance steps and command
    interpolated linearly over ``duration`` s, then frozen open. The same
    integrator as :func:`replication.simulation.simulate` (exact frozen
    phases, midpoint substeps inside the window), on the same grid, so that
    a deployment at 5 s reproduces it.
    """
    STEP = SIMULATION_STEP  # noqa: N806 (the grid of replication.simulation)

    def generator(s):
        A = (1 - s) * f.A + s * o.A + f.B @ ((1 - s) * K1 + s * K2)
        g = ((1 - s) * f.G + s * o.G) @ exogenous_input(params, s)
        M = np.zeros((5, 5))
        M[:4, :4], M[:4, 4] = A, g
        return M

    n = int(round(window / STEP))
    s_mid = deployment_fraction((np.arange(n) + 0.5) * STEP, 0.0, duration)
    frozen = expm(generator(1.0) * STEP)
    h = STEP / WINDOW_SUBSTEPS
    Psi = np.empty((n + 1, 5, 5))
    Psi[0] = np.eye(5)
    for k in range(n):
        if s_mid[k] >= 1.0:
            step_map = frozen
        else:
            step_map = np.eye(5)
            for j in range(WINDOW_SUBSTEPS):
                s = float(deployment_fraction(k * STEP + (j + 0.5) * h, 0.0, duration))
                step_map = expm(generator(s) * h) @ step_map
        Psi[k + 1] = step_map @ Psi[k]
    return Psi


def _deployment_metrics(params: Parameters, Psi: np.ndarray, xi: np.ndarray, duration: float, chunk: int = 2000) -> dict:
    """The metrics of :func:`replication.simulation.metrics` for the paths ``[x(t_d); 1]`` (rows of ``xi``)."""
    STEP = SIMULATION_STEP  # noqa: N806
    n = Psi.shape[0]
    s = deployment_fraction(np.arange(n) * STEP, 0.0, duration)
    r = params.reading
    if r.first_state == "alpha":
        a_rows = Psi[:, 0, :] * DEG
    else:
        U0 = (1 - s) * params.mode("folded").U0 + s * params.mode("open").U0
        a_rows = Psi[:, 0, :] / U0[:, None] * DEG
    a_rows = a_rows - a_rows[0]
    e_scale = 1.0 if r.elevon_unit == "deg" else DEG  # elevon in degrees
    e_rows = Psi[:, 2, :] * e_scale
    wts = np.full(n, STEP)
    wts[0] = wts[-1] = STEP / 2
    d_rows = np.radians(e_rows)
    W = np.einsum("k,ka,kb->ab", wts, d_rows, d_rows)
    excursion = np.empty(xi.shape[0])
    peak = np.empty(xi.shape[0])
    for lo in range(0, xi.shape[0], chunk):
        part = xi[lo : lo + chunk]
        excursion[lo : lo + chunk] = np.max(np.abs(part @ a_rows.T), axis=1)
        peak[lo : lo + chunk] = np.max(np.abs(part @ e_rows.T), axis=1)
    energy = np.einsum("pa,ab,pb->p", xi, W, xi)
    return {"alpha_peak_excursion_deg": excursion, "elevon_peak_deg": peak, "elevon_energy": energy}


def _states_at(A: np.ndarray, x0: np.ndarray, times: np.ndarray, chunk: int = 4096) -> np.ndarray:
    """``expm(A t) x0`` for every ``t`` of ``times`` (batched matrix exponentials), (len(times), n)."""
    out = np.empty((times.size, x0.size))
    for lo in range(0, times.size, chunk):
        out[lo : lo + chunk] = expm(A[None] * times[lo : lo + chunk, None, None]) @ x0
    return out


def random_deployment(params: Parameters, gains: dict, n_paths: int, rng: np.random.Generator, durations=None) -> dict:
    """The Sec. IV.B scenario with the deployment instant drawn from the chain, per design.

    Each path starts folded at ``x_0 = [V_w0, 0, 0, 0]`` with a zero command
    (as in :func:`replication.simulation.simulate`); the wings start to
    deploy at ``t_d ~ Exp(q12)`` (the first jump time of the chain from
    folded, mean ``1/q12`` = 1 s, in continuous time) instead of 5 s, and
    deploy over each duration of Sec. IV.B (0.05-0.3 s). After ``t_d`` the
    closed loop is the same in local time ``t - t_d`` for every path, so the
    response is affine in ``x(t_d) = expm((A_1 + B K_1) t_d) x_0``: one set of
    transition matrices per design and duration serves all the paths
    (vectorised). The window after ``t_d`` is as long as the Note's
    (``plot_window[1] - t_deploy`` = 2 s).

    Returns
    -------
    dict
        ``deploy_time_s`` quantiles, and per design and duration (``f"{T:g}"``)
        the quantiles ``q05, q50, q95`` of ``alpha_peak_excursion_deg`` (deg),
        ``elevon_peak_deg`` (deg) and ``elevon_energy`` (rad^2 s), with the
        fixed ``t_d = 5 s`` value of the Note's scenario (``t_deploy_5s``).
    """
    n_paths, rng = _count(n_paths, "paths"), _rng(rng)
    Qa = params.Q_matrix
    q12 = Qa[0, 1]
    durations = tuple(params.durations if durations is None else durations)
    for T in durations:
        _positive(T, "durations")
    window = params.plot_window[1] - params.t_deploy
    if window <= 0:
        raise ConfigError(f"plot_window: must end after t_deploy, got {params.plot_window} and {params.t_deploy}")
    td = rng.exponential(1.0 / q12, size=n_paths)
    f, o = (augmented_plant(params, mode, full_exogenous=True) for mode in MODES)
    x0 = initial_state(params)
    out = {
        "paths": n_paths,
        "deployment_rate_per_s": float(q12),
        "window_after_deployment_s": float(window),
        "deploy_time_s": _quantiles(td),
        "designs": {},
    }
    fixed = np.array([params.t_deploy])
    for name, g in gains.items():
        K1, K2 = (np.asarray(g[m], dtype=float).reshape(1, -1) for m in MODES)
        A1 = f.A + f.B @ K1
        xs = np.hstack([_states_at(A1, x0, td), np.ones((n_paths, 1))])
        x5 = np.hstack([_states_at(A1, x0, fixed), np.ones((1, 1))])
        per = {}
        for T in durations:
            Psi = _deployment_maps(params, f, o, K1, K2, float(T), window)
            metrics = _deployment_metrics(params, Psi, xs, float(T))
            ref = _deployment_metrics(params, Psi, x5, float(T))
            per[f"{T:g}"] = {key: {**_quantiles(vals), "t_deploy_5s": float(ref[key][0])} for key, vals in metrics.items()}
        out["designs"][name] = per
    return out


def _quantiles(values) -> dict:
    q = np.quantile(np.asarray(values, dtype=float), QUANTILES)
    return {f"q{round(100 * p):02d}": float(v) for p, v in zip(QUANTILES, q)}


# --------------------------------------------------------------------------------------------
# everything


def _generator_for(seed_seq: np.random.SeedSequence) -> np.random.Generator:
    return np.random.Generator(np.random.PCG64(seed_seq))


def montecarlo(
    params: Parameters | None = None,
    paths: int = 10000,
    seed: int = 0,
    horizon: float = DEFAULT_HORIZON,
    step: float = DEFAULT_STEP,
    progress: Callable[[str, float], None] | None = None,
    eps: float | None = None,
    designs: dict | None = None,
    scenario_paths: int | None = None,
) -> dict:
    """The Monte Carlo study: energy gains against the stochastic levels, validation, random deployment.

    Parameters
    ----------
    params : Parameters, optional
        Default: the Note as printed. The chain and the level both use
        ``params.Q_matrix`` (the Monte Carlo simulates a chain, so the
        coupling readings of ``Q_effective`` do not apply).
    paths : int
        Paths of the energy-gain runs and of the validation; the
        deterministic test signals use ``max(paths // 10, 2)``; the scenario
        ``scenario_paths`` (default ``paths``).
    seed : int
        Seed of ``numpy.random.Generator(PCG64)``; one independent stream per
        part (``SeedSequence(seed).spawn``), so each part is reproducible alone.
    horizon, step : float
        Horizon and grid step of the energy-gain runs, s.
    progress : callable, optional
        ``progress(label, fraction)``, e.g. a :class:`replication.progress.ProgressBar`.
    eps : float, optional
        Margin of the worst-case feedback; default per design, :func:`choose_eps`.
    designs : dict, optional
        ``{name: {"folded": K_1, "open": K_2}}``; default
        :func:`replication.design.all_designs`.

    Returns
    -------
    dict
        JSON-ready (``jsonable``): ``designs.{RC,SDH,MJC}`` with ``estimate``,
        ``standard_error``, ``bound``, ``ratio`` and the exact checks of
        :func:`energy_gain`, plus ``deterministic`` lower bounds;
        ``validation`` (:func:`validate_moments` per design, with
        ``max_abs_z_score``); ``scenario`` (:func:`random_deployment`, and
        under ``initial_vw_U0_alpha0_rad`` the same with ``V_w0 = U_0 alpha_0
        pi/180``: as printed the release transient is 0.003 deg and the
        deployment instant hardly matters); ``paths``, ``seed``,
        ``horizon_s``, ``step_s``. No timings: the result depends on the seed only.
    """
    from .pipeline import jsonable

    params = Parameters() if params is None else params
    paths = _count(paths, "paths")
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ConfigError(f"seed: must be a non-negative integer, got {seed!r}")
    n_steps = _n_steps(horizon, step)
    eps = None if eps is None else _positive(eps, "eps")
    scenario_paths = paths if scenario_paths is None else _count(scenario_paths, "scenario_paths")
    report = progress if progress is not None else (lambda label, fraction: None)
    plants = augmented_plants(params)
    Q = params.Q_matrix
    if designs is None:
        from .design import all_designs

        report("designs (RC, SDH, MJC)", 0.0)
        designs = {name: {m: np.ravel(d.K[m]) for m in MODES} for name, d in all_designs(params).items()}
        report("designs (RC, SDH, MJC)", 1.0)
    streams = np.random.SeedSequence(int(seed)).spawn(3 + 2 * len(designs))
    signal_paths = max(paths // SIGNAL_PATHS_DIVISOR, 2)
    out_designs = {}
    for d, (name, g) in enumerate(designs.items()):
        K = _gains(g, plants)
        bound = bound_level(plants, K, Q)
        level = bound["value"]
        res = energy_gain(plants, K, Q, paths, horizon, step, _generator_for(streams[3 + 2 * d]), eps=eps, level=level, progress=lambda f, name=name: report(f"energy gain {name}", f))
        signals, info = deterministic_signals(params, plants, K, n_steps, step, res["pulse_direction"], res["pulse_duration_s"])
        det = {}
        rng = _generator_for(streams[4 + 2 * d])
        for j, (sig, w) in enumerate(signals.items()):
            label = f"test signals {name}"
            r = simulate_paths(plants, K, Q, w, signal_paths, horizon, step, rng, progress=lambda f, j=j, label=label, count=len(signals): report(label, (j + f) / count))
            est = ratio_estimate(r.z_energy, r.w_energy)
            det[sig] = {"estimate": est.estimate, "standard_error": est.standard_error, "ratio": est.estimate / level}
        res["deterministic"] = {"paths": signal_paths, **info, "signals": det}
        res["bound_method"], res["bound_riccati_bracket"] = bound["method"], bound["bracket"]
        out_designs[name] = res
    # validation: the Note's deployment command and disturbances as a fixed w, 20 s
    vn = max(1, int(min(VALIDATION_HORIZON, horizon) / step + 1e-9))
    vh = vn * step
    w_val = np.tile(exogenous_input(params, 1.0), (vn, 1))
    validation = {
        "signal": "note_step: w = [-1 g, 18 ft/s^2, 0.56 rad/s^2] from t = 0, x0 = 0, folded",
        "paths": paths,
        "horizon_s": vh,
        "note": "z-scores need a few thousand paths: late values are dominated by rare recently refolded paths (validate_moments)",
        "designs": {},
    }
    rng = _generator_for(streams[0])
    for name, g in designs.items():
        report(f"validation {name}", 0.0)
        validation["designs"][name] = validate_moments(plants, g, Q, w_val, paths, vh, step, rng)
        report(f"validation {name}", 1.0)
    validation["max_abs_z_score"] = max(v["max_abs_z_score"] for v in validation["designs"].values())
    report("random deployment (IV.B)", 0.0)
    scenario = random_deployment(params, designs, scenario_paths, _generator_for(streams[1]))
    if params.reading.initial_vw == "alpha0_rad":
        # as printed V_w0 = alpha_0 pi/180 = 0.035 ft/s (alpha = 0.003 deg): the release transient is then
        # negligible and so is the deployment instant; with V_w0 = U_0 alpha_0 pi/180 (2 deg) it is not
        alt = params.with_reading(initial_vw="U0_alpha0_rad")
        scenario["initial_vw_U0_alpha0_rad"] = random_deployment(alt, designs, scenario_paths, _generator_for(streams[2]))
    report("random deployment (IV.B)", 1.0)
    result = {
        "paths": paths,
        "seed": int(seed),
        "horizon_s": float(horizon),
        "step_s": float(step),
        "designs": out_designs,
        "validation": validation,
        "scenario": scenario,
        "method": {
            "modes": "chain of Sec. III observed on the grid (P = expm(Q h)), held between grid points; geometric sojourns",
            "dynamics": "exact zero-order-hold maps and exact step energies per mode (matrix exponentials)",
            "disturbance": "w = gamma^-2 G^T X_theta x + v, X from the analysis coupled AREs at gamma = level (1 + eps), v a unit pulse",
            "estimate": "sqrt(mean int|z|^2 / mean int|w|^2) over paths; standard error by the delta method",
            "exact_grid": "the same ratio from the exact moment recursion of the simulated (grid) system",
            "exact_continuous": "the same ratio for the continuous-time chain (moment ODE), same horizon",
        },
    }
    return jsonable(result)


# --------------------------------------------------------------------------------------------
# command line


def estimated_bytes(paths: int, horizon: float, step: float, Q) -> float:
    """Memory the sample paths of :func:`montecarlo` need, bytes: ``8 paths (PATH_FLOATS + switches)``.

    ``switches`` bounds the switch steps a path keeps (:func:`_switch_steps`):
    twice the mean number of switches over the horizon (a cycle of the chain
    lasts ``1/q12 + 1/q21``) plus 10, at most one per grid step.
    """
    Qa = np.asarray(Q, dtype=float)
    cycle = 1.0 / Qa[0, 1] + 1.0 / Qa[1, 0]
    switches = min(horizon / step + 1.0, 4.0 * horizon / cycle + 10.0)
    return 8.0 * paths * (PATH_FLOATS + switches)


def estimated_seconds(paths: int, horizon: float, step: float) -> float:
    """Computing time of :func:`montecarlo`, s: ``paths (horizon / step) SECONDS_PER_PATH_STEP``."""
    return paths * (horizon / step) * SECONDS_PER_PATH_STEP


def add_parser(subparsers) -> argparse.ArgumentParser:
    """Add ``montecarlo [--paths N] [--seed S] [--out DIR]`` to an argparse ``subparsers``."""
    p = subparsers.add_parser("montecarlo", help="Monte Carlo of the jump closed loop: energy gains vs the stochastic levels, random deployment; writes montecarlo.json")
    p.add_argument("--paths", type=int, default=10000, help="sample paths (default: 10000)")
    p.add_argument("--seed", type=int, default=0, help="random seed (default: 0)")
    p.add_argument("--out", default="figures", help="output directory (default: figures)")
    p.add_argument("--horizon", type=float, default=DEFAULT_HORIZON, help=f"horizon of the energy-gain runs, s (default: {DEFAULT_HORIZON:g})")
    p.add_argument("--step", type=float, default=DEFAULT_STEP, help=f"grid step, s (default: {DEFAULT_STEP:g})")
    p.add_argument("--config", default=None, help="TOML file overriding the Note's parameters")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    return p


def main(args) -> int:
    """Run :func:`montecarlo` for parsed ``args`` and write ``DIR/montecarlo.json`` as one step (:func:`replication.files.write_json`).

    Exit status: 0 success, 2 bad input (one line on stderr naming the
    parameter), 3 a verification failed.
    """
    return report(_main, args)


def _main(args) -> int:
    params = load_config(getattr(args, "config", None))
    out = Path(args.out)
    if out.exists() and not out.is_dir():
        raise ConfigError(f"--out: {out} exists and is not a directory")
    horizon, step = _positive(getattr(args, "horizon", DEFAULT_HORIZON), "horizon"), _positive(getattr(args, "step", DEFAULT_STEP), "step")
    if isinstance(args.paths, int) and args.paths >= 1:
        asked = f"{args.paths} paths of {horizon / step:.4g} steps (--horizon / --step)"
        check_size("--paths", asked, estimated_bytes(args.paths, horizon, step, params.Q_matrix), estimated_seconds(args.paths, horizon, step))
    bar = None if getattr(args, "quiet", False) else ProgressBar()
    start = time.perf_counter()
    result = montecarlo(params, paths=args.paths, seed=args.seed, horizon=getattr(args, "horizon", DEFAULT_HORIZON), step=getattr(args, "step", DEFAULT_STEP), progress=bar)
    out.mkdir(parents=True, exist_ok=True)
    write_json(out / "montecarlo.json", result)
    import matplotlib

    matplotlib.use("Agg")
    from .figures import montecarlo_figure, save

    save(montecarlo_figure(result), out / "montecarlo")
    d = result["designs"]
    summary = ", ".join(f"{k} {v['estimate']:.4g} +- {v['standard_error']:.2g} (bound {v['bound']:.4g})" for k, v in d.items())
    print(f"wrote {out / 'montecarlo.json'} in {time.perf_counter() - start:.1f} s: {summary}; validation max |z| {result['validation']['max_abs_z_score']:.2f}")
    return 0
