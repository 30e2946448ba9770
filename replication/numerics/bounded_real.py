"""The Farkas certificate of the bounded real lemma (4) itself: a lower bound on the level of given gains.

For given gains the bounded real lemma (4) is linear in the ``X_i``: with the closed loop
``(A_i, G_i, C_i, F_i)`` of Eq. (3) (``A_i = A + B K_i``, ``C_i = L + D K_i``) and the level scaled
out (``G_i / gamma``, ``F_i / gamma``, :func:`~replication.numerics.certificates.per_level`),

.. math::

    M_i(X) = \\begin{bmatrix}
    A_i^T X_i + X_i A_i + \\sum_j q_{ij} X_j + C_i^T C_i & X_i G_i + C_i^T F_i \\\\
    G_i^T X_i + F_i^T C_i & F_i^T F_i - I
    \\end{bmatrix} < 0, \\qquad X_i > 0 .

Its theorem of alternatives: if ``Z_i = V_i V_i^T >= 0`` (rows ``x`` then ``w``), not all zero, make

.. math::

    S_k = A_k Z_k^{11} + Z_k^{11} A_k^T + G_k Z_k^{21} + (G_k Z_k^{21})^T + \\sum_i q_{ik} Z_i^{11} \\ge 0,
    \\qquad c = \\sum_i \\lVert C_i V_i^1 + F_i V_i^2 \\rVert_F^2 - \\lVert V_i^2 \\rVert_F^2 \\ge 0,

then ``sum_i <Z_i, M_i(X)> = c + sum_k <S_k, X_k> >= 0`` for every ``X_k > 0``, while it is negative
for any solution: no ``X`` exists, and by the stochastic bounded real lemma the gains do not reach
the level (or do not stabilize the loop at all). Here ``c > 0`` and every ``S_k`` positive definite
are checked in exact rational arithmetic on the exactly formed closed loop.

The dual variables are of size ``n + q`` per mode. Those of the (Y, W) LMIs with the gains fixed
(:func:`~replication.numerics.certificates.lower_proof` with an analysis family), which prove the
same thing, are of size ``n + q + p`` plus ``n`` for every Markov coupling of the mode: for corpus
seed 55 (four modes of six states, three couplings each) 405 against 45 entries per mode, and the
SDP 1.1 s against 0.15 s (measured).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from .candidates import DualMaps, farkas_direct, svec_basis
from .certificates import BRL_LOWER_PROOF, LowerProof, exact_modes, per_level, psd_factor, scale_modes
from .exact import exact, positive_definite, scalar, trace
from .stability import coupled_adjoint, exact_generator

__all__ = ["BRL_LOWER_PROOF", "dual_maps", "farkas_candidate", "lower_proof"]


def _moments(A: list, Z11: list, GZ: list, Qt) -> list:
    """``S_k = A_k Z_k^xx + Z_k^xx A_k^T + G_k Z_k^wx + (G_k Z_k^wx)^T + sum_i q_ik Z_i^xx``: the coupled Lyapunov operator of
    :func:`~replication.numerics.stability.coupled_adjoint` with ``A_k^T`` and ``Q^T`` (``Qt``), plus the disturbance terms.

    On numpy stacks (the dual maps) or exact matrices (the check); ``None`` blocks are zero, and ``S_k`` is ``None`` where every
    term vanishes.
    """
    L = coupled_adjoint([a.T for a in A], Z11, Qt)
    return [s if g is None else s + g + (np.swapaxes(g, -1, -2) if isinstance(g, np.ndarray) else g.T) for s, g in zip(L, GZ)]


def dual_maps(closed, Q, gamma: float, T: np.ndarray | None = None) -> DualMaps:
    """The maps ``S_k`` and ``c`` of the module's certificate, on every :func:`~replication.numerics.candidates.svec` basis direction of each ``Z_i``.

    Parameters
    ----------
    closed : sequence of ``(A, B, G, C, D[, F])`` arrays
        The closed loop (``B``, ``D`` unused), original coordinates.
    Q : (N, N) array
        Rate matrix, 1/s.
    gamma : float
    T : (n, n) array, optional
        Coordinates ``x = T x_s`` of the dual variables.

    Returns
    -------
    DualMaps
        ``MY[k]`` the coefficients of ``S_k``; no ``W``; no bases.
    """
    modes = per_level(scale_modes(closed, T), float(gamma))
    Qa = np.asarray(Q, dtype=float)
    N, n = len(modes), modes[0][0].shape[0]
    S: list[list] = [[] for _ in range(N)]
    c, tr, dims = [], [], []
    A = [m[0] for m in modes]
    for i, (_, _, G, C, _, F) in enumerate(modes):
        d = n + G.shape[1]
        E = svec_basis(d)
        Z11, Z21, Z22 = E[:, :n, :n], E[:, n:, :n], E[:, n:, n:]
        only = [Z11 if k == i else None for k in range(N)]  # the directions of mode i's block, the others zero
        for k, Sk in enumerate(_moments(A, only, [G @ Z21 if k == i else None for k in range(N)], Qa.T.tolist())):
            S[k].append(np.zeros_like(Z11) if Sk is None else Sk)
        P, R, U = C.T @ C, np.zeros((n, G.shape[1])), np.zeros((G.shape[1],) * 2)  # the constant blocks of M_i
        if F is not None:
            R, U = C.T @ F, F.T @ F
        c.append(np.einsum("kab,ab->k", Z11, P) + 2 * np.einsum("kab,ba->k", Z21, R) + np.einsum("kab,ab->k", Z22, U - np.eye(G.shape[1])))
        tr.append(np.einsum("kaa->k", E))
        dims.append(d)
    return DualMaps(dims, [np.concatenate(s) for s in S], [], np.concatenate(c), np.concatenate(tr), [None] * N)


def farkas_candidate(closed, Q, gamma: float, T: np.ndarray | None = None) -> tuple[list[np.ndarray] | None, float]:
    """A candidate certificate at ``gamma``: the SDP ``max t`` with ``S_k >= t I``, ``c >= t``, ``Z_i >= 0``, ``sum tr Z_i = 1``.

    Parameters
    ----------
    closed, Q, gamma, T
        As :func:`dual_maps`.

    Returns
    -------
    (list of arrays or None, float)
        The ``Z_i`` (coordinates ``T``; ``None`` if the optimum is not positive) and the optimum ``t``.

    Raises
    ------
    SolverFailure
        Clarabel's status is not ``Solved``.

    Example
    -------
    >>> mode = (np.array([[-1.0]]), np.zeros((1, 0)), np.array([[1.0]]), np.array([[1.0]]), np.zeros((1, 0)))
    >>> Z, t = farkas_candidate([mode], [[0.0]], 0.5)   # |1/(s+1)| peaks at 1 > 0.5
    >>> Z is not None and t > 0
    True
    """
    return farkas_direct(dual_maps(closed, Q, gamma, T), closed[0][0].shape[0], gamma)


def lower_proof(modes, Q, gains, gamma: float, Z: Sequence[np.ndarray], method: str, T: np.ndarray | None = None) -> LowerProof | None:
    """Check a candidate exactly: ``LowerProof`` if it proves that the ``gains`` do not reach ``gamma``, else ``None``.

    Each ``Z_i`` is factored as ``V_i V_i^T`` (its positive eigenvalues, so ``Z_i >= 0`` holds by
    construction); ``c > 0`` and every ``S_k > 0`` are then checked exactly on the closed loop formed
    exactly from the data and the gains in the coordinates ``T`` (an exact congruence of Eq. (4)).

    Parameters
    ----------
    modes : sequence of ``(A, B, G, C, D[, F])`` arrays
        The system as given.
    Q : (N, N) array
        Rate matrix (its diagonal taken as minus the row sums, exactly).
    gains : sequence of (m, n) arrays
        ``K_i``, original coordinates.
    gamma : float
    Z : sequence of (n + q, n + q) arrays
        The candidate, coordinates ``T``.
    method : str
        Recorded in the proof.
    T : (n, n) array, optional

    Returns
    -------
    LowerProof or None
        ``margin`` is ``c / sum tr Z_i`` and ``min_eig`` the smallest eigenvalue of the ``S_k`` over the same.

    Raises
    ------
    ValueError
        ``Z`` has not one block per mode.
    """
    if len(Z) != len(modes):
        raise ValueError(f"Z: {len(Z)} blocks for {len(modes)} modes")
    if not (np.isfinite(gamma) and gamma > 0):
        return None
    data = per_level(exact_modes(modes, T, gains), scalar(gamma))
    Qe = exact_generator(np.asarray(Q, dtype=float))
    N, n = len(data), data[0][0].shape[0]
    Z11: list = [None] * N
    GZ: list = [None] * N
    c = norm = scalar(0)
    for i, ((_, _, G, C, _, F), Zi) in enumerate(zip(data, Z)):
        V = psd_factor(Zi)
        if V is None:
            continue  # a zero block
        V1, V2 = exact(V[:n]), exact(V[n:])
        Z11[i] = V1 @ V1.T
        GZ[i] = G @ (V2 @ V1.T)
        out = C @ V1 if F is None else C @ V1 + F @ V2
        c = c + trace(out.T @ out) - trace(V2.T @ V2)
        norm = norm + trace(Z11[i]) + trace(V2.T @ V2)
    S = _moments([m[0] for m in data], Z11, GZ, [[Qe[j][i] for j in range(N)] for i in range(N)])
    if any(s is None for s in S) or not c > 0:
        return None
    if not all(positive_definite(s) for s in S):
        return None
    min_eig = min(float(np.min(np.linalg.eigvalsh(s.to_float()))) for s in S)
    return LowerProof(float(gamma), float(c / norm), min_eig / float(norm), method, BRL_LOWER_PROOF, T)
