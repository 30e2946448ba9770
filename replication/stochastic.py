"""Sec. IV.A, second comparison: the stochastic (Markov-jump) attenuation level of given gains.

The level is the smallest ``gamma`` for which the bounded real lemma (4)
holds for the closed loop (3) with the given ``K_1, K_2`` (RC: ``K_1 = K_2``):
there are ``X_i > 0`` with::

    [[A_i^T X_i + X_i A_i + sum_j q_ij X_j,  X_i G,   C_i^T],
     [G^T X_i,                               -t I,    0    ],
     [C_i,                                    0,      -I   ]] < 0,     t = gamma^2,

``A_i = A_i + B K_i``, ``C_i = L + D K_i`` (the Schur complement of Eq. (4)
in ``C_i^T C_i``). The SDP is built once with cvxpy parameters and reused for
every pair of gains; its certificate is re-checked in numpy, and the level is
bracketed independently by the coupled Riccati equations.
"""

from __future__ import annotations

from collections.abc import Sequence
from functools import cache
from typing import NamedTuple

import cvxpy as cp
import numpy as np

from .augmentation import AugmentedPlant
from .markov import is_mean_square_stable
from .sdp import MARGIN, solve, state_scaling
from .theorem import _gain, brl4_matrix

__all__ = ["StochasticLevel", "stochastic_level"]


CERT_RTOL = 1e-4
"""A certificate of Eq. (4) is found and checked at ``level (1 + CERT_RTOL)``."""

CERT_MARGIN = 1e-6
"""Margin of the certificate SDP (preconditioned data, certificate near identity),
a hundred times the solvers' feasibility tolerance so that it survives the re-check."""


class StochasticLevel(NamedTuple):
    """The Markov-jump bounded-real-lemma level of a pair of gains.

    Attributes
    ----------
    value : float
        The level, minimised by the SDP (``inf`` if the jump closed loop is
        not mean-square stable).
    mean_square_stable : bool
    certified_level : float
        ``value (1 + CERT_RTOL)``: a level at which a certificate ``X_i > 0``
        of Eq. (4) was found and checked in numpy.
    certificate_max_eig : float
        Largest eigenvalue of Eq. (4) (both modes, numpy) at ``certified_level``
        with the certificate's ``X_i``: negative.
    solver : str
    """

    value: float
    mean_square_stable: bool
    certified_level: float
    certificate_max_eig: float
    solver: str


@cache
def _brl_problem(n: int, m: int, p: int, N: int, margin_form: bool):
    """The BRL SDP for ``N`` modes, compiled once (DPP) and reused.

    ``margin_form=False``: minimise ``t = gamma^2``. ``margin_form=True``:
    at a fixed ``gamma^2`` (a parameter) find the certificate of least
    ``sum trace(X_i)`` (an interior point, unlike the minimiser of ``t``,
    which sits on the boundary).
    """
    Acl = [cp.Parameter((n, n), name=f"Acl_{i + 1}") for i in range(N)]
    Ccl = [cp.Parameter((p, n), name=f"Ccl_{i + 1}") for i in range(N)]
    G = [cp.Parameter((n, m), name=f"G_{i + 1}") for i in range(N)]
    Qp = cp.Parameter((N, N), name="Q")
    X = [cp.Variable((n, n), symmetric=True, name=f"X_{i + 1}") for i in range(N)]
    if margin_form:
        t = cp.Parameter(nonneg=True, name="gamma2")
    else:
        t = cp.Variable(name="t")
    constraints = [Xi >> MARGIN * np.eye(n) for Xi in X]
    for i in range(N):
        coupling = sum(Qp[i, j] * X[j] for j in range(N))
        top = Acl[i].T @ X[i] + X[i] @ Acl[i] + coupling
        M = cp.bmat(
            [
                [top, X[i] @ G[i], Ccl[i].T],
                [G[i].T @ X[i], -t * np.eye(m), np.zeros((m, p))],
                [Ccl[i], np.zeros((p, m)), -np.eye(p)],
            ]
        )
        constraints.append((M + M.T) / 2 << -(CERT_MARGIN if margin_form else MARGIN) * np.eye(n + m + p))
    objective = sum(cp.trace(Xi) for Xi in X) if margin_form else t
    problem = cp.Problem(cp.Minimize(objective), constraints)
    return problem, Acl, Ccl, G, Qp, X, t


def _preconditioner(closed: Sequence[AugmentedPlant], Qa: np.ndarray) -> np.ndarray:
    """A state transformation ``x = T x_t`` making the certificate near identity.

    From the coupled Riccati solution at a comfortably achievable level (the
    iteration converges in a few steps there): ``T = chol(mean X_i)^-T``.
    Only coordinates: the SDP finds its own certificate. Falls back to
    diagonal balancing if no level below ``2^40`` is achievable.
    """
    from .riccati import coupled_riccati

    zero = [np.zeros((1, c.A.shape[0])) for c in closed]
    level = 1.0
    for _ in range(40):
        X = coupled_riccati(closed, Qa, level, zero, max_iter=200)
        if X is not None:
            try:
                return np.linalg.inv(np.linalg.cholesky(sum(X) / len(X)).T)
            except np.linalg.LinAlgError:
                break
        level *= 2.0
    return state_scaling([c.A for c in closed])


def _transform(c: AugmentedPlant, T: np.ndarray) -> AugmentedPlant:
    Ti = np.linalg.inv(T)
    return AugmentedPlant(Ti @ c.A @ T, Ti @ c.B, Ti @ c.G, c.L @ T, c.D)


def _load(problem_parts, closed, Qa):
    _, Ap, Cp, Gp, Qp, *_ = problem_parts
    for i, c in enumerate(closed):
        Ap[i].value = c.A
        Cp[i].value = c.L
        Gp[i].value = c.G
    Qp.value = Qa


def _certificate_eig(closed, Qa, Xs, level) -> float:
    n = closed[0].A.shape[0]
    return max(float(np.max(np.linalg.eigvalsh(brl4_matrix(c, np.zeros((1, n)), Xs[i], [(Qa[i, j], Xs[j]) for j in range(len(closed)) if j != i], level, Qa[i, i])))) for i, c in enumerate(closed))


def stochastic_level(plants: Sequence[AugmentedPlant], gains: Sequence, Q) -> StochasticLevel:
    """Markov-jump bounded-real-lemma level of the gains ``gains[i]`` in mode ``i``.

    Minimises ``gamma^2`` subject to Eq. (4); then certifies the result: a
    second SDP at the fixed level ``gamma (1 + CERT_RTOL)`` must return
    ``X_i > 0`` whose Eq. (4) is negative definite in numpy.

    Parameters
    ----------
    plants : sequence of AugmentedPlant
    gains : sequence of array_like, each (1, n)
        ``K_i``; pass the same gain twice for RC.
    Q : array_like
        Rate matrix.

    Raises
    ------
    VerificationError
        If the certificate fails.
    """
    from .errors import VerificationError

    Qa = np.asarray(Q, dtype=float)
    K = [_gain(k, p) for k, p in zip(gains, plants)]
    Acl = [p.A + p.B @ k for p, k in zip(plants, K)]
    if not is_mean_square_stable(Acl, Qa):
        inf = float("inf")
        return StochasticLevel(inf, False, inf, float("nan"), "")
    closed = [AugmentedPlant(a, p.B, p.G, p.L + p.D @ k, p.D) for a, p, k in zip(Acl, plants, K)]
    T = _preconditioner(closed, Qa)
    closed = [_transform(c, T) for c in closed]
    n, m = plants[0].G.shape
    pdim = plants[0].L.shape[0]
    N = len(plants)
    minimise = _brl_problem(n, m, pdim, N, False)
    _load(minimise, closed, Qa)
    solver = solve(minimise[0], "stochastic bounded real lemma (4)")
    level = float(np.sqrt(minimise[6].value))
    margin = _brl_problem(n, m, pdim, N, True)
    _load(margin, closed, Qa)
    margin[6].value = (level * (1 + CERT_RTOL)) ** 2
    solve(margin[0], "stochastic bounded real lemma (4), certificate")
    Xs = [np.asarray((Xi.value + Xi.value.T) / 2) for Xi in margin[5]]
    cert = _certificate_eig(closed, Qa, Xs, level * (1 + CERT_RTOL))
    if cert >= 0 or min(np.min(np.linalg.eigvalsh(Xi)) for Xi in Xs) <= 0:
        raise VerificationError(f"stochastic level {level:.6g}: no certificate at {level * (1 + CERT_RTOL):.6g} (max eig {cert:.3g})")
    return StochasticLevel(level, True, level * (1 + CERT_RTOL), cert, solver)
