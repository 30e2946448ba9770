"""Badly scaled data: every computation runs on the system balanced by a power-of-two similarity, exactly.

A state in the wrong units (``x = T x~`` with ``T`` spanning twelve decades) changes
nothing of the problem: the optimum, the level of a gain and every proof are
invariant under a similarity. The floating-point steps that find the proofs are
not. So :func:`~replication.mjls.synthesize`, :func:`~replication.mjls.optimal_level`
and :func:`~replication.mjls.attenuation_level` first balance the modes' ``A``
(:func:`canonical_scaling`: one diagonal ``T`` of powers of two for
every mode, the same for the system in any units, so ``T^-1 A T``, ``T^-1 B``, ``T^-1 G`` and ``C T`` are exact in
floating point, barring overflow), compute on the balanced system, and map the
results back exactly: ``K = K_b T^-1``, ``X = T^-T X_b T^-1``, and the coordinates
of every proof composed with ``T``. A proof about the balanced data is a proof
about the data as given: the two are exactly similar.
"""

from __future__ import annotations

from contextlib import contextmanager

import numpy as np

from ..numerics import certificates as cert
from ..numerics.stabilization import Unstabilizable, in_coordinates
from .system import JumpSystem

__all__ = ["balanced", "canonical_scaling", "unscaled_gains", "unscaled_X", "unscaled_upper", "unscaled_lower", "unscaled_level", "unscaled_errors"]


def balanced(system: JumpSystem) -> tuple[JumpSystem, np.ndarray | None]:
    """``(system_b, T)``: the system in the balanced coordinates ``x = T x_b``, or ``(system, None)`` if it is balanced already.

    ``T`` is diagonal with powers of two; ``system_b`` is exactly similar to ``system`` (the scaling
    of a float by a power of two is exact). ``None`` also where the scaling would overflow or
    underflow (then nothing is scaled).

    Example
    -------
    >>> sys = JumpSystem(A=[[-1.0, 1e6], [1e-6, -2.0]], B=[[1.0], [1.0]], G=[[1.0], [0.0]], C=[[1.0, 0.0], [0.0, 0.0]], D=[[0.0], [1.0]], Q=[[0.0]])
    >>> sys_b, T = balanced(sys)
    >>> float(abs(sys_b.A[0][0, 1])) < 1e3
    True
    """
    T = canonical_scaling([m.A for m in system.modes], [np.hstack([m.B, m.G]) for m in system.modes], [m.C for m in system.modes])
    d = np.diag(T)
    if np.all(d == 1.0):
        return system, None
    di = 1.0 / d
    with np.errstate(all="ignore"):
        A = [di[:, None] * M * d[None, :] for M in system.A]
        B = [di[:, None] * M for M in system.B]
        G = [di[:, None] * M for M in system.G]
        C = [M * d[None, :] for M in system.C]
    if not all(np.all(np.isfinite(M)) for M in A + B + G + C):
        return system, None
    for M0, M in zip(system.A + system.B + system.G, A + B + G):  # exact: no entry lost to underflow
        if np.count_nonzero(M0) != np.count_nonzero(M):
            return system, None
    return JumpSystem(A, B, G, C, list(system.D), system.Q, F=list(system.F)), T


OSBORNE_TOL = 1e-12
"""Largest ``|log2|`` of a rescaling at which Osborne's iteration has converged (:func:`canonical_scaling`)."""


def canonical_scaling(matrices, inputs=(), outputs=()) -> np.ndarray:
    """A diagonal scaling of powers of two, common to all modes, that is the same for every diagonal similarity of the data.

    Osborne's iteration balances ``M = sum_i |A_i|`` (off its diagonal) to equal row and column
    sums, ``D^-1 M D``, in real arithmetic; for an irreducible ``M`` the balanced ``D`` is unique up
    to a factor (Osborne, J. ACM 7, 1960). Its exponents relative to the first state's,
    ``round(log2 d_i - log2 d_1)``, are then shifted by exactly the integers of any power-of-two
    similarity of the data. The common factor is the power of two nearest to balancing the
    ``inputs`` (``[B_i, G_i]``, scaled by ``D^-1``) against the ``outputs`` (``C_i``, scaled by
    ``D``) in Frobenius norm, which shifts the same way. So a system and the same system in other
    units (powers of two) balance to the same matrices, bit for bit, and every computation after
    that is the same. (LAPACK's balancing, :func:`scipy.linalg.matrix_balance`, stops within a
    factor of two of balance, so it does not have this property.) ``x = T x_b``.

    Parameters
    ----------
    matrices : sequence of (n, n) arrays
        The modes' ``A``.
    inputs, outputs : sequences of (n, k) and (p, n) arrays, optional
        The modes' input and output matrices, for the common factor (1 without them).

    Returns
    -------
    numpy.ndarray, shape (n, n)

    Example
    -------
    >>> A = np.array([[-1.0, 1e6], [1e-6, -2.0]])
    >>> T = canonical_scaling([A])
    >>> t = np.diag([2.0**-30, 2.0**12])  # the same system in other units
    >>> T2 = canonical_scaling([np.linalg.inv(t) @ A @ t])
    >>> bool(np.array_equal(np.linalg.inv(T) @ A @ T, np.linalg.inv(T2) @ np.linalg.inv(t) @ A @ t @ T2))
    True
    """
    M = sum(np.abs(np.asarray(A, dtype=float)) for A in matrices)
    n = M.shape[0]
    M = M * (1.0 - np.eye(n))
    with np.errstate(all="ignore"):
        if not np.all(np.isfinite(M)):
            return np.eye(n)
        logd = np.zeros(n)
        for _ in range(500):
            worst = 0.0
            for i in range(n):
                row = float(M[i] @ np.exp2(logd - logd[i]))
                col = float(M[:, i] @ np.exp2(logd[i] - logd))
                if row > 0 and col > 0 and np.isfinite(row) and np.isfinite(col):
                    step = 0.5 * np.log2(row / col)
                    logd[i] += step
                    worst = max(worst, abs(step))
            if worst <= OSBORNE_TOL:
                break
    e = np.round(logd - logd[0])
    if not np.all(np.isfinite(e)) or np.abs(e).max() > 1000:
        return np.eye(n)
    d = np.exp2(e)
    with np.errstate(all="ignore"):
        size_in = float(np.sqrt(sum(np.sum((np.asarray(B, dtype=float) / d[:, None]) ** 2) for B in inputs))) if len(inputs) else 0.0
        size_out = float(np.sqrt(sum(np.sum((np.asarray(C, dtype=float) * d[None, :]) ** 2) for C in outputs))) if len(outputs) else 0.0
    if size_in > 0 and size_out > 0 and np.isfinite(size_in) and np.isfinite(size_out):
        d = d * np.exp2(np.round(0.5 * np.log2(size_in / size_out)))
    return np.diag(d)


def unscaled_gains(gains, T: np.ndarray) -> list[np.ndarray]:
    """Gains of the balanced system as gains of the original: ``K = K_b T^-1`` (exact: ``T`` is powers of two)."""
    di = 1.0 / np.diag(T)
    return [np.asarray(k, dtype=float) * di[None, :] for k in gains]


def unscaled_X(X, T: np.ndarray) -> list[np.ndarray]:
    """Lyapunov variables of the balanced system in the original coordinates: ``T^-T X_b T^-1``."""
    di = 1.0 / np.diag(T)
    return [di[:, None] * np.asarray(x, dtype=float) * di[None, :] for x in X]


def _compose(T: np.ndarray, T_proof: np.ndarray | None) -> np.ndarray:
    return T.copy() if T_proof is None else T @ T_proof


def unscaled_upper(proof: cert.UpperProof | None, T: np.ndarray) -> cert.UpperProof | None:
    """An upper proof about the balanced system, stated for the original: its gains, ``X`` and coordinates mapped back."""
    if proof is None:
        return None
    return proof._replace(gains=unscaled_gains(proof.gains, T), X=unscaled_X(proof.X, T) if proof.X else proof.X, T=_compose(T, proof.T))


def unscaled_lower(proof: cert.LowerProof | None, T: np.ndarray) -> cert.LowerProof | None:
    """A lower proof about the balanced system, stated for the original: its coordinates composed with ``T``."""
    if proof is None or proof.T is None and proof.level == 0.0:
        return proof  # the bound 0 of every level has no coordinates
    return proof._replace(T=_compose(T, proof.T))


def unscaled_level(level, T: np.ndarray):
    """A :class:`~replication.mjls.Level` of the balanced system stated for the original (its proofs mapped back)."""
    return level._replace(upper_proof=unscaled_upper(level.upper_proof, T), lower_proof=unscaled_lower(level.lower_proof, T))


@contextmanager
def unscaled_errors(T: np.ndarray | None):
    """Map the proofs an exception of the balanced computation carries back to the original system (a no-op if ``T`` is ``None``)."""
    try:
        yield
    except Exception as exc:
        if T is not None:
            proof = getattr(exc, "proof", None)
            if isinstance(proof, cert.LowerProof):
                exc.proof = unscaled_lower(proof, T)
            elif isinstance(proof, Unstabilizable):
                exc.proof = in_coordinates(proof, T)
            bracket = getattr(exc, "bracket", None)
            if bracket is not None:
                exc.bracket = bracket._replace(upper=unscaled_upper(bracket.upper, T), lower=unscaled_lower(bracket.lower, T))
                exc.upper, exc.lower = exc.bracket.upper, exc.bracket.lower
            elif isinstance(getattr(exc, "lower", None), cert.LowerProof):
                exc.lower = unscaled_lower(exc.lower, T)
        raise
