"""Exact one-step maps of the jump closed loop (3) on the grid, and the disturbances it takes.

On each step ``[t_k, t_k+1)`` the mode holds and the input ``u`` is constant:
the state map ``x -> Phi_i x + Gamma_i u`` and the energies of ``z`` and ``w``
over the step are exact (matrix exponentials, :func:`zoh_maps`), whatever the
stiffness. A disturbance is a signal held on the grid, a continuous-time
:class:`LinearFeedback` of the state, or a causal policy (:func:`input_source`).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import NamedTuple

import numpy as np
from scipy.linalg import expm

from ..errors import ConfigError
from ..markov import validate_rate_matrix
from .inputs import check_positive

__all__ = ["zoh_maps", "transition_matrix", "LinearFeedback", "ModeMaps", "mode_maps", "input_source"]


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


def transition_matrix(Q, step: float) -> np.ndarray:
    """``P = expm(Q h)``: the law of ``theta(t_k+1)`` given ``theta(t_k)`` (Sec. III, Fig. 1a)."""
    return expm(validate_rate_matrix(Q) * check_positive(step, "step"))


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


class ModeMaps(NamedTuple):
    """Per-mode one-step data of a closed loop with two modes, ``w = F_i x + u`` (:func:`mode_maps`).

    Attributes
    ----------
    Phi, Gamma : (2, n, n), (2, n, m) arrays
        ``x_k+1 = Phi_i x_k + Gamma_i u_k`` (:func:`zoh_maps`).
    Wz, Ww : (2, n + m, n + m) arrays
        Step energies of ``z`` and ``w``: ``[x_k; u_k]^T W_i [x_k; u_k]``.
    C : (2, p, n) array
        ``z = C_i x``.
    A : (2, n, n) array
        The continuous-time state matrices (with the feedback ``F_i``).
    G : (n, m) array
    F : (2, m, n) array
        ``w = F_i x + u`` (zero without a feedback).
    feedback : bool
        Whether ``F`` was given.
    """

    Phi: np.ndarray  # (2, n, n)
    Gamma: np.ndarray  # (2, n, m)
    Wz: np.ndarray  # (2, n + m, n + m)
    Ww: np.ndarray  # (2, n + m, n + m)
    C: np.ndarray  # (2, p, n): z = C_i x
    A: np.ndarray  # (2, n, n) the continuous-time state matrices
    G: np.ndarray  # (n, m)
    F: np.ndarray  # (2, m, n): w = F_i x + u
    feedback: bool


def mode_maps(plants, K, step: float, F=None) -> ModeMaps:
    """Exact one-step data of each mode's closed loop, Eq. (3), with ``w = F_i x + u`` (``F = 0``: ``w = u``).

    Parameters
    ----------
    plants : sequence of two AugmentedPlant
        ``G`` must be the same in both.
    K : sequence of two (1, n) arrays
        The gains, checked (:func:`~replication.montecarlo.inputs.check_gains`).
    step : float
        ``h``, s.
    F : sequence of two (m, n) arrays, optional
        The disturbance feedback.

    Returns
    -------
    ModeMaps
    """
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
    return ModeMaps(*(np.array(out[k]) for k in out), G=plants[0].G, F=np.array(F), feedback=feedback)


def input_source(w, n_steps: int, m: int, n: int):
    """Classify the disturbance ``w`` of :func:`~replication.montecarlo.paths.simulate_paths` and check it.

    Parameters
    ----------
    w : (n_steps, m) array, LinearFeedback or callable
    n_steps, m, n : int
        Grid steps, disturbance inputs, states.

    Returns
    -------
    F : list of (m, n) arrays or None
        The feedback matrices of a :class:`LinearFeedback`.
    inputs : (n_steps, m) array or None
        The signal held on the grid (``v`` for a feedback); ``None`` for a policy.
    policy : callable or None

    Raises
    ------
    ConfigError
        Named ``w``.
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
