"""A proof that no mode-dependent linear state feedback stabilizes a jump system in the mean square.

The closed loop ``dx = (A_i + B_i K_i) x dt`` is mean-square stable iff the
generator of its second moments is Hurwitz, that is (the generator is
resolvent-positive) iff some ``Y_i > 0`` satisfy

.. math::

    A_i Y_i + Y_i A_i^T + B_i W_i + W_i^T B_i^T + \\sum_j q_{ji} Y_j < 0
    \\qquad (W_i = K_i Y_i),

the stabilization LMIs: Eq. (4)'s (1,1) block under the congruence
``Y_i = X_i^{-1}``, without the disturbance and output terms. They are
homogeneous and strict, so the theorem of alternatives is exact: they have no
solution iff some ``Z_i >= 0``, not all zero, satisfy

.. math::

    Z_i B_i = 0, \\qquad
    \\mathcal{L}_i(Z) = A_i^T Z_i + Z_i A_i + \\sum_j q_{ij} Z_j \\succeq 0 .

(For any solution, ``sum_i <Z_i, LMI_i> < 0``, while the same sum is
``sum_i <L_i(Z), Y_i> >= 0``.) The certificate is sought with
``Z_i = N_i G_i N_i^T``, ``N_i`` an exact basis of the subspace that ``Z_i`` may
occupy (so ``Z_i B_i = 0`` holds exactly) and ``G_i`` from an SDP that maximizes
the smallest eigenvalue of every ``G_i`` and of every ``L_i(Z)`` off its forced
kernel; rounded to rationals, ``Z_i >= 0`` and ``L_i(Z) >= 0`` are checked
exactly (:func:`~replication.numerics.exact.positive_semidefinite`: the kernel
exactly, then definiteness on its complement), on the data as given and the rate
matrix that the proofs use (:func:`~replication.numerics.stability.exact_generator`).

**Faces** (:func:`faces`). Some directions are forced: ``Z_i`` vanishes on the range
of ``B_i``; where a vector ``u`` is annihilated by ``Z_i`` and by every ``Z_j`` with
``q_ij > 0``, ``u^T L_i(Z) u = 0``, so ``L_i(Z) u = Z_i A_i u`` must vanish too, and
``Z_i`` vanishes on ``A_i u`` (a shared ``B``, for one: ``Z_i A_i B = 0``). The
subspaces are computed exactly, to their fixed point, so ``L_i(Z)`` vanishes on
its forced kernel exactly and the SDP can be strict on the rest. A strict
certificate on these faces exists when the obstruction is robust (it persists
when every ``A_i`` is shifted a little to the left); where it does not, none is
claimed.
"""

from __future__ import annotations

from typing import NamedTuple

import cvxpy as cp
import flint
import numpy as np

from ..errors import InfeasibleError, SolverFailure
from ..sdp import solve
from .exact import Exact, block, exact, positive_semidefinite
from .stability import coupled_adjoint, exact_generator

__all__ = ["Unstabilizable", "STABILIZATION_PROOF", "faces", "supports", "stabilization_candidate", "unstabilizable", "verify", "in_coordinates"]

STABILIZATION_PROOF = "Farkas certificate of the stabilization LMIs: Z_i >= 0, not all zero, with Z_i B_i = 0 and A_i^T Z_i + Z_i A_i + sum_j q_ij Z_j >= 0, checked in exact rational arithmetic"


class Unstabilizable(NamedTuple):
    """A proof that no mode-dependent linear state feedback makes the jump system mean-square stable.

    Attributes
    ----------
    Z : list of Exact or None
        The certificate ``Z_i >= 0`` (``Z_i B_i = 0`` exactly; ``None``: zero).
    support : tuple of int
        The modes where ``Z_i`` is nonzero (0-based): from them no feedback stabilizes the system.
    margin : float
        The smallest eigenvalue of the SDP's ``G_i`` and ``L_i(Z)`` (normalized ``sum tr G_i = 1``):
        how far the candidate was from the boundary. Not part of the proof.
    proof : str
    """

    Z: list
    support: tuple
    margin: float
    proof: str


def _span(M: Exact) -> Exact:
    """An exact basis of the column space of ``M``: the rows of the reduced row echelon form of ``M^T`` (entries stay short)."""
    R, r = M.m.transpose().rref()
    n = M.shape[0]
    return Exact(flint.fmpq_mat(n, r, [R[k, i] for i in range(n) for k in range(r)]))


def _annihilator(K: Exact) -> Exact:
    """An exact basis of the vectors orthogonal to the columns of ``K``, from the reduced row echelon form of ``K^T``."""
    n = K.shape[0]
    R, r = K.m.transpose().rref()
    pivots = []
    for k in range(r):
        pivots.append(next(c for c in range(n) if R[k, c] != 0))
    free = [c for c in range(n) if c not in pivots]
    cols = []
    for f in free:  # x_f = 1, the other free variables 0, each pivot variable from its row
        col = [flint.fmpq(0)] * n
        col[f] = flint.fmpq(1)
        for k, p in enumerate(pivots):
            col[p] = -R[k, f]
        cols.append(col)
    return Exact(flint.fmpq_mat(n, len(cols), [cols[j][i] for i in range(n) for j in range(len(cols))]))


def _intersection(spaces: list[Exact]) -> Exact:
    """An exact basis of the intersection of the column spaces (the annihilator of the sum of their annihilators)."""
    return _annihilator(block([[_annihilator(K) for K in spaces]]))


class Faces(NamedTuple):
    """The subspaces a certificate lives on (:func:`faces`), exact, per mode (``None`` outside the support).

    Attributes
    ----------
    bases : list of Exact or None
        ``N_i``: ``Z_i = N_i G_i N_i^T`` (no columns: ``Z_i`` is forced to zero).
    kernels : list of Exact or None
        ``U_i``: ``L_i(Z)`` vanishes on them exactly, for any ``G``.
    """

    bases: list
    kernels: list


def faces(A, B, Q, support: tuple[int, ...]) -> Faces:
    """The exact subspaces on which ``Z_i`` must vanish, and the forced kernels of ``L_i(Z)`` (module docstring).

    ``K_i`` starts as the range of ``B_i``; while some ``u`` lies in ``K_i`` and in every ``K_j``
    with ``q_ij > 0`` (``j`` in ``support``), ``A_i u`` joins ``K_i``. At the fixed point ``Z_i``
    lives on the annihilator of ``K_i`` and ``L_i(Z)`` vanishes on ``U_i = K_i cap K_j ...``.

    Parameters
    ----------
    A, B : sequences of arrays
        ``(n, n)`` and ``(n, m_i)``, taken exactly.
    Q : (N, N) array_like
        The rate matrix, 1/s.
    support : tuple of int
        The modes where ``Z_i`` may be nonzero (0-based).

    Returns
    -------
    Faces

    Example
    -------
    >>> import numpy as np
    >>> A = [np.diag([1.0, 2.0, 3.0]), np.diag([3.0, 1.0, 2.0])]
    >>> B = [np.array([[1.0], [1.0], [1.0]])] * 2     # one B shared: Z_i A_i B = 0 is forced
    >>> f = faces(A, B, np.array([[-1.0, 1.0], [1.0, -1.0]]), (0, 1))
    >>> [b.shape[1] for b in f.bases], [k.shape[1] for k in f.kernels]   # Z_i on 1 of 3 directions; L_i(Z) B = 0
    ([1, 1], [1, 1])
    """
    Qf = np.asarray(Q, dtype=float)
    N = Qf.shape[0]
    Ae = [exact(np.asarray(a, dtype=float)) for a in A]
    K: list = [None] * N
    for i in support:
        K[i] = _span(exact(np.asarray(B[i], dtype=float)))
    n = Ae[0].shape[0]

    def forced(i: int) -> Exact:
        return _intersection([K[i]] + [K[j] for j in support if j != i and Qf[i, j] > 0])

    changed = True
    while changed:
        changed = False
        for i in support:
            if K[i].shape[1] == n:
                continue
            U = forced(i)
            if U.shape[1] == 0:
                continue
            grown = _span(block([[K[i], Ae[i] @ U]]))
            if grown.shape[1] > K[i].shape[1]:
                K[i], changed = grown, True
    bases: list = [None] * N
    kernels: list = [None] * N
    for i in support:
        bases[i] = _annihilator(K[i])
        kernels[i] = forced(i)
    return Faces(bases, kernels)


def supports(Q, B) -> list[tuple[int, ...]]:
    """The sets of modes on which a certificate is sought, largest first: all modes, then each mode's reachable set.

    A certificate may vanish outside a set ``S`` (``Z_i = 0`` for ``i`` not in ``S``): there
    ``L_i(Z) = sum_{j in S} q_ij Z_j >= 0`` holds exactly (rates ``q_ij >= 0``). The modes where
    ``B_i`` has full row rank are left out (``Z_i B_i = 0`` forces ``Z_i = 0``). The reachable set of
    a mode (itself and every mode the chain can jump to from it, in any number of jumps) is closed:
    starting there, the chain never leaves it, so a set with no exits is certified on its own.
    """
    Qf = np.asarray(Q, dtype=float)
    N = Qf.shape[0]
    usable = {i for i in range(N) if _span(exact(np.asarray(B[i], dtype=float))).shape[1] < B[i].shape[0]}  # rank of B_i below n, exactly
    sets = [tuple(range(N))]
    for i in range(N):
        reach, frontier = {i}, [i]
        while frontier:
            k = frontier.pop()
            for j in range(N):
                if j not in reach and Qf[k, j] > 0:
                    reach.add(j)
                    frontier.append(j)
        sets.append(tuple(sorted(reach)))
    out = []
    for S in sorted(set(sets), key=lambda S: (-len(S), S)):
        S = tuple(i for i in S if i in usable)
        if S and S not in out:
            out.append(S)
    return out


def stabilization_candidate(A, B, Q, support: tuple[int, ...] | None = None, face: Faces | None = None) -> tuple[list, float] | None:
    """The SDP candidate ``G_i`` of the certificate on the modes ``support``, with its margin, or ``None`` if it has none.

    Maximizes ``t`` subject to ``G_i >= t I`` and ``P_i^T L_i(N G N^T) P_i >= t I`` for ``i`` in
    ``support`` (``N_i`` and the complement ``P_i`` of the forced kernel from :func:`faces`) and
    ``sum_i tr G_i = 1`` (Clarabel; any status other than optimal is a
    :class:`~replication.errors.SolverFailure`).

    Parameters
    ----------
    A, B : sequences of arrays
        ``(n, n)`` state matrices (1/s) and ``(n, m_i)`` input matrices of the ``N`` modes.
    Q : (N, N) array_like
        The rate matrix, 1/s.
    support : tuple of int, optional
        The modes where ``Z_i`` may be nonzero (0-based; default all).
    face : Faces, optional
        :func:`faces` of ``support`` (computed if not given).

    Returns
    -------
    (list, float) or None
        The ``G_i`` (``None`` where ``Z_i`` is zero) and the optimal ``t``; ``None`` if ``t <= 0``
        (no strict certificate on this support) or every ``Z_i`` is forced to zero.

    Example
    -------
    >>> import numpy as np
    >>> A = [np.array([[2.0, 0.0], [2.0, 1.0]]), np.array([[2.0, 1.0], [0.0, 1.0]])]
    >>> B = [np.array([[1.0], [1.0]]), np.array([[0.0], [1.0]])]
    >>> G, t = stabilization_candidate(A, B, np.array([[-1.0, 1.0], [1.0, -1.0]]))
    >>> t > 0
    True
    """
    N = len(A)
    support = tuple(range(N)) if support is None else tuple(support)
    face = face if face is not None else faces(A, B, Q, support)
    live = [i for i in support if face.bases[i].shape[1] > 0]
    if not live:
        return None
    n = np.asarray(A[0]).shape[0]
    G: list = [None] * N
    Z: list = [None] * N
    for i in live:
        basis = face.bases[i].to_float()
        G[i] = cp.Variable((basis.shape[1], basis.shape[1]), symmetric=True, name=f"G_{i + 1}")
        Z[i] = basis @ G[i] @ basis.T
    t = cp.Variable(name="t")
    L = coupled_adjoint([np.asarray(a, dtype=float) for a in A], Z, np.asarray(Q, dtype=float).tolist())
    constraints = [sum(cp.trace(G[i]) for i in live) == 1]
    constraints += [G[i] >> t * np.eye(G[i].shape[0]) for i in live]
    for i in live:
        P = _annihilator(face.kernels[i]).to_float() if face.kernels[i].shape[1] else np.eye(n)
        if P.shape[1]:
            M = P.T @ L[i] @ P
            constraints.append((M + M.T) / 2 >> t * np.eye(P.shape[1]))
    problem = cp.Problem(cp.Maximize(t), constraints)
    try:
        solve(problem, "Farkas certificate of the stabilization LMIs", ["CLARABEL"])
    except InfeasibleError as exc:  # G = I / tr, t very negative, is always feasible: a solver fault
        raise SolverFailure(str(exc)) from None
    if t.value is None or not t.value > 0:
        return None
    return [None if g is None else (g.value + g.value.T) / 2 for g in G], float(t.value)


def verify(A, B, Q, Z) -> bool:
    """Whether ``Z`` proves, exactly, that no mode-dependent linear state feedback stabilizes the jump system.

    Checks, in rational arithmetic on the data as given: ``Z_i B_i = 0``, ``Z_i >= 0`` and not all
    zero, and ``L_i(Z) >= 0`` wherever ``Z_i != 0`` (elsewhere ``L_i(Z) = sum_j q_ij Z_j``, positive
    semidefinite because the off-diagonal rates are checked nonnegative). Semidefiniteness is
    decided exactly (:func:`~replication.numerics.exact.positive_semidefinite`).

    Parameters
    ----------
    A, B : sequences of arrays
        ``(n, n)`` state matrices (1/s) and ``(n, m_i)`` input matrices of the ``N`` modes.
    Q : (N, N) array_like
        The rate matrix, 1/s (:func:`~replication.numerics.stability.exact_generator`).
    Z : list of Exact or None
        The certificate (``None``: zero); at least one nonzero.

    Returns
    -------
    bool

    Example
    -------
    >>> import numpy as np
    >>> from replication.numerics.exact import exact
    >>> A = [np.array([[2.0, 0.0], [2.0, 1.0]]), np.array([[2.0, 1.0], [0.0, 1.0]])]
    >>> B = [np.array([[1.0], [1.0]]), np.array([[0.0], [1.0]])]
    >>> Q = np.array([[-1.0, 1.0], [1.0, -1.0]])
    >>> Z = unstabilizable(A, B, Q).Z
    >>> verify(A, B, Q, Z), verify(A, B, Q, [exact(-z.to_float()) for z in Z])
    (True, False)
    """
    Qe = exact_generator(Q)
    N = len(Qe)
    if len(Z) != N or all(z is None or z.is_zero() for z in Z) or any(Qe[i][j] < 0 for i in range(N) for j in range(N) if i != j):
        return False
    for z, b in zip(Z, B):
        if z is not None and (not (z @ exact(np.asarray(b, dtype=float))).is_zero() or not positive_semidefinite(z)):
            return False
    L = coupled_adjoint([exact(np.asarray(a, dtype=float)) for a in A], Z, Qe)
    return all(z is None or positive_semidefinite(m) for z, m in zip(Z, L))


def in_coordinates(proof: Unstabilizable, T) -> Unstabilizable:
    """The certificate about the system in the coordinates ``x = T x_s`` stated for the original: ``Z_i -> T^-T Z_i T^-1``, exactly.

    For ``A_s = T^-1 A T`` and ``B_s = T^-1 B``, ``Z_i B_i = T^-T Z_s,i B_s,i`` and
    ``L_i(Z) = T^-T L_s,i(Z_s) T^-1``: a congruence, so the certificate carries over.
    """
    Ti = exact(np.asarray(T, dtype=float)).inv()
    return proof._replace(Z=[None if z is None else Ti.T @ z @ Ti for z in proof.Z])


def unstabilizable(A, B, Q) -> Unstabilizable | None:
    """A proof that no mode-dependent linear state feedback ``u = K_i x`` stabilizes the jump system in the mean square, or ``None``.

    The certificate is sought on each set of :func:`supports` in turn, on its :func:`faces`; an SDP
    that Clarabel does not solve to optimality gives no candidate. ``None`` proves nothing either
    way (the obstruction may be on the boundary, where no strict certificate exists, or absent).

    Parameters
    ----------
    A, B : sequences of arrays
        ``(n, n)`` state matrices (1/s) and ``(n, m_i)`` input matrices of the ``N`` modes, taken exactly.
    Q : (N, N) array_like
        The rate matrix, 1/s (its diagonal taken as ``-sum_j q_ij`` exactly).

    Returns
    -------
    Unstabilizable or None

    Example
    -------
    >>> import numpy as np
    >>> A = [np.array([[2.0, 0.0], [2.0, 1.0]]), np.array([[2.0, 1.0], [0.0, 1.0]])]
    >>> B = [np.array([[1.0], [1.0]]), np.array([[0.0], [1.0]])]
    >>> Q = np.array([[-1.0, 1.0], [1.0, -1.0]])
    >>> proof = unstabilizable(A, B, Q)     # each mode is controllable: only the jumps defeat every gain
    >>> proof.support, proof.margin > 0
    ((0, 1), True)
    >>> unstabilizable(A, [np.eye(2)] * 2, Q) is None
    True
    >>> # one mode, x1 unstable and out of reach: Z = e1 e1^T, L(Z) = 2 Z, definite off its forced kernel B
    >>> unstabilizable([np.diag([1.0, -1.0])], [np.array([[0.0], [1.0]])], np.zeros((1, 1))).support
    (0,)
    """
    for support in supports(Q, B):
        face = faces(A, B, Q, support)
        try:
            found = stabilization_candidate(A, B, Q, support, face)
        except SolverFailure:
            continue  # no candidate on this support: the next one, or no claim
        if found is None:
            continue
        G, margin = found
        Z = [None if g is None else basis @ exact((g + g.T) / 2) @ basis.T for basis, g in zip(face.bases, G)]
        if verify(A, B, Q, Z):
            return Unstabilizable(Z, tuple(i for i, z in enumerate(Z) if z is not None), margin, STABILIZATION_PROOF)
    return None
