"""Sec. III: the Markov chain of the wing state.

``theta(t)`` is a homogeneous Markov chain on {1 = folded, 2 = open} with
rate matrix ``Q = [q_ij]`` (``q_ij >= 0`` for ``i != j``, rows summing to
zero) and transition matrix ``P(t) = expm(Q t)`` (Fig. 1a).
"""

from __future__ import annotations

import functools

import numpy as np
from scipy.linalg import expm

from .errors import ConfigError

__all__ = ["validate_generator", "validate_rate_matrix", "transition_probabilities", "mean_square_stability_matrix", "is_mean_square_stable"]

ROW_SUM_RTOL = 1e-12
"""A row of ``Q`` sums to zero within this fraction of its largest entry."""


def validate_generator(Q, name: str = "Q") -> np.ndarray:
    """Check a rate (generator) matrix of a continuous-time Markov chain; return it as floats.

    Parameters
    ----------
    Q : array_like, shape (N, N)
        ``q_ij >= 0`` (i != j) the rate of a jump from mode i to mode j, 1/s; rows sum to
        zero. Absorbing modes (zero rows) are allowed; ``[[0]]`` is one mode.
    name : str
        The name used in error messages.

    Returns
    -------
    numpy.ndarray, shape (N, N)

    Raises
    ------
    ConfigError
        Naming ``name``: not a finite square matrix, a negative rate, or a row that does
        not sum to zero.

    Example
    -------
    >>> validate_generator([[-1.0, 1.0], [0.01, -0.01]]).shape
    (2, 2)
    """
    try:
        Qa = np.array(Q, dtype=float)
    except (TypeError, ValueError):
        raise ConfigError(f"{name}: must be a square matrix of numbers") from None
    if Qa.ndim != 2 or Qa.shape[0] != Qa.shape[1] or Qa.shape[0] < 1:
        raise ConfigError(f"{name}: must be a square (N, N) matrix, got shape {Qa.shape}")
    if not np.all(np.isfinite(Qa)):
        raise ConfigError(f"{name}: entries must be finite")
    off = Qa - np.diag(np.diag(Qa))
    if np.any(off < 0):
        i, j = np.argwhere(off < 0)[0]
        raise ConfigError(f"{name}: the rate q_{i + 1}{j + 1} = {Qa[i, j]:g} is negative (rates from one mode to another are >= 0)")
    sums = Qa.sum(axis=1)
    scale = np.maximum(np.abs(Qa).max(axis=1), 1e-300)
    bad = np.abs(sums) > ROW_SUM_RTOL * scale
    if np.any(bad):
        i = int(np.argmax(bad))
        raise ConfigError(f"{name}: row {i + 1} sums to {sums[i]:.6g}, not zero (q_ii = -sum of the other rates of the row)")
    Qa.setflags(write=False)
    return Qa


def validate_rate_matrix(Q) -> np.ndarray:
    """Check the wing's rate matrix (Sec. III) and return it as a float array.

    A rate matrix (:func:`validate_generator`) of the Note's two wing states with ``q_ii < 0``,
    as Sec. III requires.

    Parameters
    ----------
    Q : array_like, shape (2, 2)
        Rates, 1/s.

    Returns
    -------
    numpy.ndarray

    Raises
    ------
    ConfigError
        Named ``Q``.
    """
    Qa = validate_generator(Q)
    if Qa.shape[0] != 2:
        raise ConfigError(f"Q: the wing has two states, so Q must be 2 x 2, got shape {Qa.shape}")
    if np.any(np.diag(Qa) >= 0):
        i = int(np.argmax(np.diag(Qa) >= 0))
        raise ConfigError(f"Q: q_{i + 1}{i + 1} = {Qa[i, i]} must be negative (Sec. III requires q_ii < 0)")
    return np.array(Qa)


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
    matrices); validate user input with :func:`validate_rate_matrix`. Its transpose is the
    coupled Lyapunov operator ``X_i -> A_i^T X_i + X_i A_i + sum_j q_ij X_j`` (column-major ``vec``).

    Example
    -------
    >>> import numpy as np
    >>> mean_square_stability_matrix([-np.eye(1), -2 * np.eye(1)], [[-1.0, 1.0], [2.0, -2.0]]).tolist()
    [[-3.0, 2.0], [1.0, -6.0]]
    """
    A = np.asarray(A_modes, dtype=float)
    N, n = A.shape[0], A.shape[1]
    nn = n * n
    eye = np.eye(n)
    blocks = (np.einsum("ij,mkl->mikjl", eye, A) + np.einsum("mij,kl->mikjl", A, eye)).reshape(N, nn, nn)  # kron(I, A_i) + kron(A_i, I)
    M = _coupling(np.ascontiguousarray(np.asarray(Q, dtype=float).T).tobytes(), N, nn).copy()
    diagonal = np.arange(N)
    M.reshape(N, nn, N, nn)[diagonal, :, diagonal, :] += blocks
    return M


@functools.lru_cache(maxsize=32)
def _coupling(q: bytes, N: int, nn: int) -> np.ndarray:
    """``kron(Q^T, I_nn)`` for ``Q^T`` stored in ``q`` (its bytes): the coupling part of :func:`mean_square_stability_matrix`, formed once per rate matrix (read only)."""
    M = np.kron(np.frombuffer(q, dtype=float).reshape(N, N), np.eye(nn))
    M.flags.writeable = False
    return M


def is_mean_square_stable(A_modes, Q) -> bool:
    """True if the jump system ``dx = A_theta x dt`` is mean-square stable."""
    return bool(np.max(np.linalg.eigvals(mean_square_stability_matrix(A_modes, Q)).real) < 0)
