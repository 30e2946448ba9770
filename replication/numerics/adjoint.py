r"""Farkas candidates without an SDP: second moments of trajectories of the adjoint system.

The dual of the (Y, W) LMIs of :mod:`.certificates` has a closed-form family of points. For
one mode (no jumps, no feedthrough): take any gain ``L`` of the adjoint system
``p' = A~^T p + C~^T v`` (``A~ = A - B R^-1 D^T C``, ``C~ = Pi^T C`` with ``Pi`` an
orthonormal basis of the null space of ``D^T``, ``R = D^T D``) that makes
``A_cl = A~^T + C~^T L`` anti-stable, and any ``P_0 > 0``. The second moments of its
trajectories on ``(-inf, 0]`` ending in ``P_0``,

.. math::

    A_{cl} Z_{11} + Z_{11} A_{cl}^T = P_0, \qquad
    Z = R_\gamma Z_{11} R_\gamma^T, \quad
    R_\gamma = \begin{bmatrix} I \\ G^T/\gamma \\ -D R^{-1} B^T + \Pi L \end{bmatrix},

are a dual point with ``M_W = 0``, ``M_Y = P_0 > 0`` and ``c = tr(P_0 M)``, where
``A_cl^T M + M A_cl = G G^T / gamma^2 - B R^-1 B^T - L^T L``. So ``Z`` is a Farkas certificate
at ``gamma`` exactly when ``M`` has a positive eigenvalue and ``P_0`` weights it enough
(:func:`weights`).

The gain comes from a Riccati solution ``Y = X^-1`` near the level: ``L = C~ Y``, so that the
rows of ``z`` are ``(C + D K) Y`` with ``K = -R^-1 (B^T X + D^T C)`` the central gain; these are
the directions in which the LMI is singular at the Riccati solution. At the level itself
(:func:`riccati_y`) ``M = -Y``, indefinite below an optimum where ``Y`` stops being positive
definite; the solution of a level above an optimum where the Hamiltonian reaches the imaginary
axis gives an ``M`` that grows as that level approaches the optimum.

**Jumps** (:func:`dual_point`). With the coupling rows ``q_ij X_j Y_i`` (again the directions in
which the coupling blocks are singular at the solution), ``M_Y`` is the coupled operator

.. math::

    \mathcal L(Z)_i = \bar A_i Z_i + Z_i \bar A_i^T - \sum_k q_{ki} H_{ik} Z_k H_{ik}^T,
    \quad \bar A_i = A_i^T + C_i^T (C_i + D_i K_i) Y_i + \tfrac{q_{ii}}{2} I + \sum_j q_{ij} X_j Y_i,
    \quad H_{ik} = X_i Y_k,

applied to the blocks ``Z_i^{11}``, and ``c = sum_i tr(Z_i^{11} S_i)``. So ``Z^{11} = L^-1(P_0)`` and
``c = sum_i tr(P_{0,i} M_i)`` with ``L^*(M) = S``. For the analysis of given gains the modes
are the closed loop, no ``W`` is eliminated, and the rows of ``z`` are ``C_i Y_i``.

Each candidate costs one Riccati solution and two (coupled) Lyapunov solves; it proves nothing
until :func:`~replication.numerics.certificates.lower_proof` has checked it exactly.
"""

from __future__ import annotations

import warnings

import numpy as np
import scipy.linalg as sla

from .certificates import blocks_of, exact_modes, feedthrough, lmi_terms, offsets, per_level, scale_modes, w_free_basis

__all__ = ["ABOVE", "CANDIDATES", "riccati_y", "dual_point", "adjoint_farkas", "weights"]

ABOVE = (0.0,) + tuple(1e-7 * 10 ** (k / 2) for k in range(15))
"""Relative distances above the level at which the gain ``L`` is taken, in turn (0: at the level itself; then
1e-7 to 1 in half decades)."""

CANDIDATES = 2
"""Number of candidates yielded (the first levels of :data:`ABOVE` whose gain gives an ``M`` with a positive eigenvalue)."""

WEIGHT = 0.5
"""Share of ``tr(P_0 M)`` on the positive eigenvalues of ``M`` that its negative ones may take (:func:`weights`)."""


def _change_of_variables(mode):
    """``(A~, C~, B R^-1 B^T)`` of Eq. (6)'s change of variables: ``A~ = A - B R^-1 D^T C``, ``C~ = Pi^T C`` (one zero row if ``D`` is square)."""
    A, B, _, C, D = mode[:5]
    R = D.T @ D
    At = A - B @ np.linalg.solve(R, D.T @ C)
    Pi = sla.null_space(D.T)
    Ct = Pi.T @ C if Pi.shape[1] else np.zeros((1, A.shape[0]))
    return At, Ct, B @ np.linalg.solve(R, B.T)


def riccati_y(mode, gamma: float) -> np.ndarray | None:
    """The solution ``Y`` of the Riccati equation in ``Y`` at ``gamma`` with ``A~^T + C~^T C~ Y`` anti-stable (module docstring).

    Parameters
    ----------
    mode : tuple ``(A, B, G, C, D)`` of float arrays
        One mode, ``D^T D`` invertible.
    gamma : float
        The level (the disturbance enters as ``G / gamma``).

    Returns
    -------
    numpy.ndarray of shape (n, n), or None
        ``None`` if the Hamiltonian has eigenvalues on the imaginary axis (scipy's solver fails)
        or the solution does not make the adjoint closed loop anti-stable in floating point.

    Example
    -------
    >>> mode = (np.array([[1.0]]), np.eye(1), np.eye(1), np.array([[1.0], [0.0]]), np.array([[0.0], [1.0]]))
    >>> Y = riccati_y(mode, 0.9)  # the optimum is 1: below it Y is not positive
    >>> float(Y[0, 0]) < 0
    True
    """
    At, Ct, S = _change_of_variables(mode)
    G = mode[2]
    Qs = G @ G.T / gamma**2 - S
    try:  # scipy: a^T Y + Y a - Y b b^T Y + q = 0 with a = -A~^T, b = C~^T, q = -Qs: the Riccati equation in Y, negated
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            Y = sla.solve_continuous_are(-At.T, Ct.T, -Qs, np.eye(Ct.shape[0]))
    except (np.linalg.LinAlgError, ValueError):
        return None
    Y = (Y + Y.T) / 2
    if not np.all(np.linalg.eigvals(At.T + Ct.T @ (Ct @ Y)).real > 0):
        return None
    return Y


def weights(mu: np.ndarray) -> np.ndarray | None:
    """The eigenvalues of ``P_0`` in the eigenbasis of ``M`` (eigenvalues ``mu``): ``c = sum(pi * mu) > 0``.

    1 on the positive ``mu``; on the others, as large as :data:`WEIGHT` of the positive part
    allows, shared equally, at most 1. ``None`` if no ``mu`` is positive.

    Example
    -------
    >>> weights(np.array([-4.0, 1.0]))
    array([0.125, 1.   ])
    """
    pos = mu > 0
    if not np.any(pos):
        return None
    budget = WEIGHT * float(np.sum(mu[pos]))
    neg = ~pos
    pi = np.ones_like(mu)
    if np.any(neg):
        pi[neg] = np.minimum(1.0, budget / (np.count_nonzero(neg) * np.maximum(-mu[neg], 1e-300)))
    return pi


KRONECKER_SIZE = 2000
"""Largest number of unknowns ``N n^2`` of the coupled equations of a jump system solved densely (about 1 s at 2,000)."""


class _Operator:
    """The dual's coupled Lyapunov operator ``L(Z)_i = Abar_i Z_i + Z_i Abar_i^T - sum_k q_ki H_ik Z_k H_ik^T`` (module docstring).

    One mode: Bartels-Stewart (scipy); several: one dense LU of the Kronecker form, used for
    ``L`` and its adjoint ``L^*`` (``<L(Z), M> = <Z, L^*(M)>``).
    """

    def __init__(self, Abar, H, n):
        self.Abar, self.n = Abar, n
        self.lu = None
        if len(Abar) > 1:
            nn, N = n * n, len(Abar)
            big = np.zeros((N * nn, N * nn))
            eye = np.eye(n)
            for i, Ab in enumerate(Abar):
                big[i * nn : (i + 1) * nn, i * nn : (i + 1) * nn] = np.kron(eye, Ab) + np.kron(Ab, eye)
            for (i, k), (q, Hik) in H.items():
                big[i * nn : (i + 1) * nn, k * nn : (k + 1) * nn] -= q * np.kron(Hik, Hik)
            self.lu = sla.lu_factor(big, check_finite=True)

    def _solve(self, rhs, trans: int):
        if self.lu is None:
            A = self.Abar[0] if trans == 0 else self.Abar[0].T
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", RuntimeWarning)
                out = [sla.solve_continuous_lyapunov(A, rhs[0])]
        else:
            x = sla.lu_solve(self.lu, np.concatenate([r.reshape(-1, order="F") for r in rhs]), trans=trans)
            nn = self.n * self.n
            out = [x[i * nn : (i + 1) * nn].reshape(self.n, self.n, order="F") for i in range(len(rhs))]
        return [(X + X.T) / 2 for X in out]

    def inverse(self, P):
        """``Z`` with ``L(Z) = P``."""
        return self._solve(P, 0)

    def adjoint_inverse(self, S):
        """``M`` with ``L^*(M) = S``."""
        return self._solve(S, 1)


def dual_point(modes, family, gamma: float, Y) -> list[np.ndarray] | None:
    """The dual point of the adjoint gains of ``Y_i`` at ``gamma``: the full blocks ``Z_i`` (rows x, w, z, couplings), or ``None``.

    Parameters
    ----------
    modes : sequence of ``(A, B, G, C, D)`` float arrays
        In the coordinates of the candidate.
    family : Family
        The mode-dependent family of the rate matrix (:func:`~replication.numerics.certificates.mode_dependent`).
    gamma : float
    Y : sequence of (n, n) arrays
        ``Y_i`` (the Riccati solutions at a level near ``gamma``, inverted; any symmetric
        matrices, invertible where a coupling needs ``X_j = Y_j^-1``).

    Returns
    -------
    list of numpy.ndarray or None
        ``None`` if no ``M_i`` has a positive eigenvalue, the operator is singular or too large
        (:data:`KRONECKER_SIZE`), or a ``Z_i`` is not positive semidefinite in floating point.
    """
    N, n = len(modes), modes[0][0].shape[0]
    if N > 1 and N * n * n > KRONECKER_SIZE:
        return None
    X = [np.linalg.inv(y) for y in Y] if N > 1 else None
    Kh, Abar, S, H, E = [], [], [], {}, []
    for i, (A, B, G, C, D) in enumerate(m[:5] for m in modes):
        k = C @ Y[i]  # the z rows: (C + D K) Y, with K the central gain in a synthesis (then M_W = 0)
        if family.w is not None:
            k = k - D @ np.linalg.solve(D.T @ D, B.T + D.T @ k)
        Ab = A.T + C.T @ k + (family.q_diag[i] / 2) * np.eye(n)
        Ei = []
        for j, q in family.couplings[i]:
            Ei.append(q * (X[j] @ Y[i]))  # the coupling rows: q_ij X_j Y_i
            Ab = Ab + Ei[-1]
            H[(j, i)] = (q, X[j] @ Y[i])
        Gs = G / gamma
        Kh.append(k)
        Abar.append(Ab)
        E.append(Ei)
        S.append(Gs @ Gs.T - k.T @ k)
    try:
        op = _Operator(Abar, H, n)
        M = op.adjoint_inverse(S)
        mu, U = zip(*(np.linalg.eigh(m) for m in M))
    except (np.linalg.LinAlgError, ValueError):
        return None
    pi = weights(np.concatenate(mu))
    if pi is None:
        return None
    P0 = [(u * p) @ u.T for u, p in zip(U, np.split(pi, N))]
    try:
        Z11 = op.inverse(P0)
    except (np.linalg.LinAlgError, ValueError):
        return None
    if not all(np.all(np.isfinite(z)) and np.linalg.eigvalsh(z)[0] > 0 for z in Z11):
        return None
    out = []
    for i, (_, _, G, _, _) in enumerate(m[:5] for m in modes):
        R = np.vstack([np.eye(n), G.T / gamma, Kh[i]] + E[i])
        out.append(R @ Z11[i] @ R.T)
    return out


def _plausible(modes, family, gamma: float, Z) -> bool:
    """Whether every ``M_Y > 0`` and ``c > 0`` hold in floating point: a guide, so that the exact check is not tried in vain.

    A bound on the rounding of the margins was measured to reject candidates that pass the exact
    check (corpus seed 247: a margin of 2.5e-15 of the candidate's size, proven), so only the signs
    are asked for; the exact check (:func:`~replication.numerics.certificates.lower_proof`) decides.
    """
    n = modes[0][0].shape[0]
    blocks = [blocks_of(Zi, offsets(n, m[2].shape[1], m[3].shape[0], len(family.couplings[i]))) for i, (Zi, m) in enumerate(zip(Z, modes))]
    MY, _, c = lmi_terms(per_level(modes, gamma), family, 1.0, blocks, np.trace)
    return float(c) > 0 and all(float(np.linalg.eigvalsh((m + m.T) / 2)[0]) > 0 for m in MY)


def adjoint_farkas(modes, family, gamma: float, T: np.ndarray | None = None, solutions=(), above=ABOVE):
    """Farkas candidates at ``gamma`` from gains of the adjoint system, in the order tried.

    Parameters
    ----------
    modes : sequence of ``(A, B, G, C, D)`` or ``(A, B, G, C, D, F)`` float arrays
        The modes as the LMIs see them (original coordinates): the system as given for a
        synthesis, the closed loop for the analysis of given gains; a nonzero feedthrough ``F``
        gives no candidate.
    family : Family
        Mode-dependent (:func:`~replication.numerics.certificates.mode_dependent`), or the
        analysis of given gains (:func:`~replication.numerics.certificates.analysis`).
    gamma : float
        The level to prove out of reach.
    T : (n, n) array, optional
        Coordinates ``x = T x_s`` of the candidate (those of the exact check).
    solutions : sequence of ``(T_s, X_s)``
        Riccati solutions (a list of ``X_i`` per level) in coordinates ``T_s``, at levels near
        ``gamma``: each gives the gains of ``Y_i = X_i^-1``.
    above : sequence of float
        For one mode, then: the solution of :func:`riccati_y` at ``gamma * (1 + d)`` for each ``d``.

    Yields
    ------
    list of numpy.ndarray
        At most :data:`CANDIDATES` candidates in the representation of
        :func:`~replication.numerics.candidates.farkas_candidate` (each mode's dual variable on
        the null space of its ``W`` columns), for
        :func:`~replication.numerics.certificates.lower_proof`.

    Example
    -------
    >>> from replication.numerics.certificates import mode_dependent
    >>> mode = (np.array([[1.0]]), np.eye(1), np.eye(1), np.array([[1.0], [0.0]]), np.array([[0.0], [1.0]]))
    >>> next(adjoint_farkas([mode], mode_dependent(np.zeros((1, 1))), 0.9))[0].shape  # the optimum is 1; rows x, w and the z row D does not see
    (3, 3)
    """
    if any(F is not None and np.any(F) for F in map(feedthrough, modes)):
        return
    s = scale_modes(modes, T)
    inverses = None  # the pseudo-inverses of the W-free bases (exact data: formed only once a candidate is found)

    def candidates():
        Ti = np.eye(s[0][0].shape[0]) if T is None else np.linalg.inv(T)
        for Ts, Xs in solutions:
            P = Ti @ Ts  # x_s = P x_(T_s): X in the coordinates T is P^T X_s P
            try:
                yield [np.linalg.inv(P.T @ x @ P) for x in Xs]
            except np.linalg.LinAlgError:
                continue
        if len(modes) == 1 and family.w is not None:
            for d in above:
                Y = riccati_y(s[0], gamma * (1.0 + d))
                if Y is not None:
                    yield [Y]

    found = 0
    for Y in candidates():
        Z = dual_point(s, family, gamma, [(y + y.T) / 2 for y in Y])
        if Z is None or not _plausible(s, family, gamma, Z):
            continue
        if family.w is None:  # the analysis of given gains: the modes are the closed loop, and Z is the full dual variable
            yield Z
        else:
            if inverses is None:
                exact_data = exact_modes(modes, T)
                inverses = [np.linalg.pinv(w_free_basis(exact_data[i], len(family.couplings[i])).to_float()) for i in range(len(modes))]
            reduced = [P @ z @ P.T for P, z in zip(inverses, Z)]
            yield [(z + z.T) / 2 for z in reduced]
        found += 1
        if found == CANDIDATES:
            return
