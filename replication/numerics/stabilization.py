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
``Z_i = N_i G_i N_i^T``, ``N_i`` an exact basis of the null space of ``B_i^T``
(so ``Z_i B_i = 0`` holds exactly) and ``G_i`` from an SDP that maximizes the
smallest eigenvalue of every ``G_i`` and every ``L_i(Z)``; rounded to
rationals, ``G_i > 0`` and ``L_i(Z) > 0`` are checked exactly, on the data as
given (:mod:`replication.numerics.exact`) and the rate matrix that the proofs
use (:func:`~replication.numerics.stability.exact_generator`). A certificate
with a positive definite ``L_i(Z)`` exists when the obstruction is robust (it
persists when every ``A_i`` is shifted a little to the left); on the boundary
the certificate is degenerate and none is claimed.
"""

from __future__ import annotations

from typing import NamedTuple

import cvxpy as cp
import numpy as np

from ..errors import InfeasibleError, SolverFailure
from .exact import Exact, exact, null_space, positive_definite
from .stability import exact_generator

__all__ = ["Unstabilizable", "STABILIZATION_PROOF", "supports", "stabilization_candidate", "unstabilizable", "verify", "in_coordinates"]

STABILIZATION_PROOF = "Farkas certificate of the stabilization LMIs: Z_i = N_i G_i N_i^T with B_i^T N_i = 0, G_i > 0 and A_i^T Z_i + Z_i A_i + sum_j q_ij Z_j > 0, checked in exact rational arithmetic"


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


def _bases(B) -> list[Exact]:
    return [null_space(exact(np.asarray(b, dtype=float)).T) for b in B]


def supports(Q, bases: list[Exact]) -> list[tuple[int, ...]]:
    """The sets of modes on which a certificate is sought, largest first: all modes, then each mode's reachable set.

    A certificate may vanish outside a set ``S`` (``Z_i = 0`` for ``i`` not in ``S``): there
    ``L_i(Z) = sum_{j in S} q_ij Z_j >= 0`` holds exactly (rates ``q_ij >= 0``). The modes where
    ``B_i`` has full row rank are left out (``Z_i B_i = 0`` forces ``Z_i = 0``). The reachable set of
    a mode (itself and every mode the chain can jump to from it, in any number of jumps) is closed:
    starting there, the chain never leaves it, so a set with no exits is certified on its own.
    """
    Qf = np.asarray(Q, dtype=float)
    N = Qf.shape[0]
    usable = {i for i in range(N) if bases[i].shape[1] > 0}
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


def _adjoint(A, Z, Q) -> list:
    """``L_i(Z) = A_i^T Z_i + Z_i A_i + sum_j q_ij Z_j`` on numpy, cvxpy or exact matrices (``None``: zero)."""
    N = len(A)
    out = []
    for i in range(N):
        terms = [] if Z[i] is None else [A[i].T @ Z[i], Z[i] @ A[i]]
        terms += [Z[j] * Q[i][j] for j in range(N) if Z[j] is not None and Q[i][j] != 0]
        L = terms[0] if terms else None
        for term in terms[1:]:
            L = L + term
        out.append(L)
    return out


def stabilization_candidate(A, B, Q, support: tuple[int, ...] | None = None, bases: list[Exact] | None = None) -> tuple[list, float] | None:
    """The SDP candidate ``G_i`` of the certificate on the modes ``support``, with its margin, or ``None`` if it has none.

    Maximizes ``t`` subject to ``G_i >= t I`` and ``L_i(N G N^T) >= t I`` for ``i`` in ``support``
    and ``sum_i tr G_i = 1`` (Clarabel; any status other than optimal is a
    :class:`~replication.errors.SolverFailure`).

    Parameters
    ----------
    A, B : sequences of arrays
        ``(n, n)`` state matrices (1/s) and ``(n, m_i)`` input matrices of the ``N`` modes.
    Q : (N, N) array_like
        The rate matrix, 1/s.
    support : tuple of int, optional
        The modes where ``Z_i`` may be nonzero (0-based; default all). ``B_i`` must not have full row rank there.
    bases : list of Exact, optional
        Exact bases of the null spaces of ``B_i^T`` (computed if not given).

    Returns
    -------
    (list, float) or None
        The ``G_i`` (``None`` outside ``support``) and the optimal ``t``; ``None`` if ``t <= 0``
        (no strict certificate on this support).

    Example
    -------
    >>> import numpy as np
    >>> A = [np.array([[2.0, 0.0], [2.0, 1.0]]), np.array([[2.0, 1.0], [0.0, 1.0]])]
    >>> B = [np.array([[1.0], [1.0]]), np.array([[0.0], [1.0]])]
    >>> G, t = stabilization_candidate(A, B, np.array([[-1.0, 1.0], [1.0, -1.0]]))
    >>> t > 0
    True
    """
    from ..sdp import solve

    bases = bases if bases is not None else _bases(B)
    N = len(bases)
    support = tuple(range(N)) if support is None else tuple(support)
    if any(bases[i].shape[1] == 0 for i in support):
        raise ValueError("support: a mode whose B_i has full row rank (its Z_i is zero)")
    n = bases[0].shape[0]
    G: list = [None] * N
    Z: list = [None] * N
    for i in support:
        basis = np.array([[float(v) for v in row] for row in bases[i].m.tolist()])
        G[i] = cp.Variable((basis.shape[1], basis.shape[1]), symmetric=True, name=f"G_{i + 1}")
        Z[i] = basis @ G[i] @ basis.T
    t = cp.Variable(name="t")
    L = _adjoint([np.asarray(a, dtype=float) for a in A], Z, np.asarray(Q, dtype=float).tolist())
    constraints = [sum(cp.trace(G[i]) for i in support) == 1]
    constraints += [G[i] >> t * np.eye(G[i].shape[0]) for i in support]
    constraints += [(L[i] + L[i].T) / 2 >> t * np.eye(n) for i in support]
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

    Checks, in rational arithmetic on the data as given: ``Z_i B_i = 0``; ``Z_i = N_i G_i N_i^T``
    with ``N_i`` the exact null-space basis of ``B_i^T`` and ``G_i`` positive definite (so
    ``Z_i >= 0``, and ``Z != 0``); ``L_i(Z)`` positive definite wherever ``Z_i != 0`` (elsewhere
    ``L_i(Z) = sum_j q_ij Z_j``, positive semidefinite because the off-diagonal rates are checked
    nonnegative).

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
    if len(Z) != N or all(z is None for z in Z) or any(Qe[i][j] < 0 for i in range(N) for j in range(N) if i != j):
        return False
    for z, b, basis in zip(Z, B, _bases(B)):
        if z is None:
            continue
        if not (z @ exact(np.asarray(b, dtype=float))).is_zero() or basis.shape[1] == 0:
            return False
        gram = (basis.T @ basis).inv()
        G = gram @ basis.T @ z @ basis @ gram
        if not (basis @ G @ basis.T - z).is_zero() or not positive_definite(G):
            return False
    L = _adjoint([exact(np.asarray(a, dtype=float)) for a in A], Z, Qe)
    return all(z is None or positive_definite(m) for z, m in zip(Z, L))


def in_coordinates(proof: Unstabilizable, T) -> Unstabilizable:
    """The certificate about the system in the coordinates ``x = T x_s`` stated for the original: ``Z_i -> T^-T Z_i T^-1``, exactly.

    For ``A_s = T^-1 A T`` and ``B_s = T^-1 B``, ``Z_i B_i = T^-T Z_s,i B_s,i`` and
    ``L_i(Z) = T^-T L_s,i(Z_s) T^-1``: a congruence, so the certificate carries over.
    """
    Ti = exact(np.asarray(T, dtype=float)).inv()
    return proof._replace(Z=[None if z is None else Ti.T @ z @ Ti for z in proof.Z])


def unstabilizable(A, B, Q) -> Unstabilizable | None:
    """A proof that no mode-dependent linear state feedback ``u = K_i x`` stabilizes the jump system in the mean square, or ``None``.

    The certificate is sought on each set of :func:`supports` in turn. ``None`` proves nothing
    either way (the obstruction may be on the boundary, where no strict certificate exists, or absent).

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
    >>> # one mode, x1 unstable and out of reach: Z = e1 e1^T has L(Z) = 2 Z, singular, so no strict
    >>> # certificate (the exact test of replication.numerics.stability.uncontrollable_obstruction decides)
    >>> unstabilizable([np.diag([1.0, -1.0])], [np.array([[0.0], [1.0]])], np.zeros((1, 1))) is None
    True
    """
    bases = _bases(B)
    for support in supports(Q, bases):
        found = stabilization_candidate(A, B, Q, support, bases)
        if found is None:
            continue
        G, margin = found
        Ge = [None if g is None else exact((g + g.T) / 2) for g in G]
        if not all(g is None or positive_definite(g) for g in Ge):
            continue
        Z = [None if g is None else b @ g @ b.T for b, g in zip(bases, Ge)]
        if verify(A, B, Q, Z):
            return Unstabilizable(Z, support, margin, STABILIZATION_PROOF)
    return None
