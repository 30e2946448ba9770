"""Sec. III: the Markov chain of the wing state.

``theta(t)`` is a homogeneous Markov chain on {1 = folded, 2 = open} with
rate matrix ``Q = [q_ij]`` (``q_ij >= 0`` for ``i != j``, rows summing to
zero) and transition matrix ``P(t) = expm(Q t)`` (Fig. 1a).
"""

from __future__ import annotations

import numpy as np
from scipy.linalg import block_diag, expm

from .errors import ConfigError

__all__ = ["validate_rate_matrix", "transition_probabilities", "mean_square_stability_matrix", "is_mean_square_stable"]

ROW_SUM_TOL = 1e-12


def validate_rate_matrix(Q) -> np.ndarray:
    """Check a transition rate matrix and return it as a float array.

    Parameters
    ----------
    Q : array_like, shape (N, N)
        Rates, 1/s: ``q_ij`` (i != j) is the rate of a jump from mode i to
        mode j; ``q_ii = -sum_{j != i} q_ij``.

    Returns
    -------
    numpy.ndarray
        ``Q`` as a float array.

    Raises
    ------
    ConfigError
        Named ``Q``: wrong shape, non-finite entry, negative off-diagonal
        rate, ``q_ii >= 0`` (the Note requires ``q_ii < 0``) or a row whose
        sum is not zero.
    """
    try:
        Qa = np.asarray(Q, dtype=float)
    except (TypeError, ValueError):
        raise ConfigError(f"Q: must be a square matrix of numbers, got {Q!r}") from None
    if Qa.ndim != 2 or Qa.shape[0] != Qa.shape[1] or Qa.shape[0] < 2:
        raise ConfigError(f"Q: must be a square matrix of at least 2 modes, got shape {Qa.shape}")
    if Qa.shape[0] != 2:
        raise ConfigError(f"Q: the wing has two states, so Q must be 2 x 2, got shape {Qa.shape}")
    if not np.all(np.isfinite(Qa)):
        raise ConfigError("Q: entries must be finite")
    off = Qa - np.diag(np.diag(Qa))
    if np.any(off < 0):
        i, j = np.argwhere(off < 0)[0]
        raise ConfigError(f"Q: off-diagonal rate q_{i + 1}{j + 1} = {Qa[i, j]} is negative")
    if np.any(np.diag(Qa) >= 0):
        i = int(np.argmax(np.diag(Qa) >= 0))
        raise ConfigError(f"Q: q_{i + 1}{i + 1} = {Qa[i, i]} must be negative (Sec. III requires q_ii < 0)")
    sums = Qa.sum(axis=1)
    scale = np.abs(Qa).max(axis=1)
    if np.any(np.abs(sums) > ROW_SUM_TOL * np.maximum(scale, 1.0)):
        i = int(np.argmax(np.abs(sums)))
        raise ConfigError(f"Q: row {i + 1} sums to {sums[i]:.6g}, not zero")
    return Qa


def transition_probabilities(Q, t) -> np.ndarray:
    """Transition matrix ``P(t) = expm(Q t)`` of Sec. III (Fig. 1a).

    Parameters
    ----------
    Q : array_like, shape (N, N)
        Rate matrix, 1/s.
    t : float or array_like
        Time(s), s.

    Returns
    -------
    numpy.ndarray
        Shape (N, N) for scalar ``t``, (len(t), N, N) otherwise;
        ``P[k, i, j]`` is the probability of mode j at ``t[k]`` given mode i
        at 0.
    """
    Qa = validate_rate_matrix(Q)
    ts = np.asarray(t, dtype=float)
    P = np.array([expm(Qa * tk) for tk in np.atleast_1d(ts)])
    return P[0] if ts.ndim == 0 else P


def mean_square_stability_matrix(A_modes, Q) -> np.ndarray:
    """Generator of the second moments of ``dx = A_theta x dt``.

    ``blkdiag(kron(I, A_i) + kron(A_i, I)) + kron(Q^T, I)``; the jump system
    is mean-square stable iff this matrix is Hurwitz. ``Q`` is used as given
    (the coupling readings of :attr:`Parameters.Q_effective` are not all rate
    matrices); validate user input with :func:`validate_rate_matrix`.
    """
    Qa = np.asarray(Q, dtype=float)
    n = A_modes[0].shape[0]
    blocks = [np.kron(np.eye(n), A) + np.kron(A, np.eye(n)) for A in A_modes]
    return block_diag(*blocks) + np.kron(Qa.T, np.eye(n * n))


def is_mean_square_stable(A_modes, Q) -> bool:
    """True if the jump system ``dx = A_theta x dt`` is mean-square stable."""
    return bool(np.max(np.linalg.eigvals(mean_square_stability_matrix(A_modes, Q)).real) < 0)
