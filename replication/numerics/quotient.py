"""The quotient of a one-mode problem by its stable unobservable modes, exactly, and certificates lifted back.

When ``(C~, A0)`` (``A0 = A - B R^-1 D^T C``, ``C~ = C - D R^-1 D^T C``) has an unobservable
subspace ``U`` on which ``A0`` is Hurwitz, those modes need no control and cost nothing, and the
problem's Riccati solution vanishes on ``U``. The full problem is then degenerate for both proofs:
every Farkas certificate must vanish on ``U`` and every Lyapunov certificate is nearly singular
there. Both are proven on the quotient instead (:func:`stable_unobservable_quotient`):

* below the optimum, a Farkas certificate of the quotient's LMIs (a congruence maps any solution
  of the full LMIs to one of the quotient's);
* above it, a certificate ``(K_r, X_r)`` of the quotient is lifted (:func:`lift`) to the gain
  ``K = K_r P - R^-1 D^T C`` and ``X = P^T X_r P + delta Z``, where ``Z`` solves the Lyapunov
  equation of the closed loop on ``U``: the closed loop is block triangular in the coordinates
  ``[P^+ T_r, U]``, ``P^T X_r P`` gives the quotient's bounded real inequality there, and the
  small ``delta Z`` makes it strict on ``U``. The lifted certificate is then checked exactly on
  the full problem's data like any other (:func:`~replication.numerics.certificates.upper_proof`).
"""

from __future__ import annotations

from typing import NamedTuple

import flint
import numpy as np
import scipy.linalg

from .deflation import exact_a0
from .exact import Exact, exact, null_space

__all__ = ["QUOTIENT_MAX_STATES", "QUOTIENT_GUIDED_STATES", "QUOTIENT_PROOF", "LIFTED_PROOF", "Quotient", "stable_unobservable_quotient", "lift", "LIFT_DELTAS"]

QUOTIENT_MAX_STATES = 12
"""Largest number of states for which the stable unobservable quotient is looked for (its exact
observability matrix holds powers of ``A0`` up to ``n - 1``, whose rationals grow with ``n``)."""

QUOTIENT_GUIDED_STATES = 64
"""Largest number of states for which the quotient is looked for when a floating-point test
(:func:`_looks_unobservable`) suggests an unobservable mode; above :data:`QUOTIENT_MAX_STATES` it is
not looked for otherwise (a guide of the search: the exact computation decides)."""

LIFTED_PROOF = "a certificate of the quotient by the stable unobservable modes, lifted (X = P^T X_r P + delta Z), checked exactly on the full data"
"""The method of an upper proof lifted from the quotient (:func:`lift`)."""

QUOTIENT_PROOF = (
    "projection of the (Y, W) synthesis LMIs onto the quotient by the stable unobservable modes of (A - B R^-1 D^T C, C~) "
    "(an exact rational subspace, Hurwitz exactly), and a Farkas certificate of the quotient's LMIs, checked in exact rational arithmetic"
)


class Quotient(NamedTuple):
    """A one-mode problem with its stable unobservable modes removed, exactly (:func:`stable_unobservable_quotient`).

    Attributes
    ----------
    exact : tuple of Exact
        ``(Lambda, P B, P G, C_r, D)``: ``P A0 = Lambda P``, ``C~ = C_r P``, exactly.
    floats : tuple of arrays
        The same, rounded (for the solvers that propose certificates).
    removed : int
        How many modes were removed (the dimension of the stable unobservable subspace).
    P, right, unobservable : arrays
        ``P`` (``r x n``), a right inverse ``P^+`` of it and a basis ``U`` of the subspace (``n x k``),
        rounded: the coordinates ``x = [P^+, U] [x_r; v]`` of :func:`lift`.
    """

    exact: tuple
    floats: tuple
    removed: int
    P: np.ndarray
    right: np.ndarray
    unobservable: np.ndarray


def stable_unobservable_quotient(mode, gain=None) -> Quotient | None:
    """The quotient of a one-mode problem by its unobservable subspace, when that subspace is stable: else ``None``.

    With ``A0 = A - B R^-1 D^T C`` and ``C~ = C - D R^-1 D^T C``, the unobservable subspace ``U`` of
    ``(C~, A0)`` is the null space of the observability matrix, computed exactly. If ``A0`` restricted
    to ``U`` is Hurwitz (decided exactly) and ``U`` is neither ``{0}`` nor everything, the rows of
    ``P`` (an exact basis of the annihilator of ``U``) give ``P A0 = Lambda P`` and ``C~ = C_r P``
    exactly. Congruence of the (Y, W) LMIs by ``P`` (with ``W P^T``) maps a solution at ``gamma``
    to one of the quotient's LMIs, for the system ``(Lambda, P B, P G, C_r, D)``: a Farkas
    certificate of the quotient, checked exactly, proves that ``gamma`` is not achievable. The full
    problem has none in rational numbers that the exact check accepts: its dual optimum lies on
    the face where ``M_Y`` is singular.

    With a ``gain`` ``K``, the same for the bounded real lemma of the closed loop
    ``(A + B K, G, C + D K)`` (whose unobservable modes are stable when the loop is): the quotient is
    ``(Lambda, -, P G, C_r, -)``, with empty ``B`` and ``D`` as in
    :meth:`replication.mjls.JumpSystem.closed_loop`.

    Parameters
    ----------
    mode : tuple
        ``(A, B, G, C, D[, F])`` numpy arrays; ``F`` must be absent or zero.
    gain : (m, n) array, optional
        For the analysis of given gains.

    Returns
    -------
    Quotient or None
        ``None`` also above :data:`QUOTIENT_MAX_STATES` states unless a floating-point test suggests
        an unobservable mode, and above :data:`QUOTIENT_GUIDED_STATES` (not looked for).

    Example
    -------
    >>> import numpy as np
    >>> A = np.array([[1.0, 0.0], [0.0, -1.0]])  # the second mode stable, unobserved and unreached
    >>> q = stable_unobservable_quotient((A, np.array([[1.0], [0.0]]), np.eye(2), np.array([[1.0, 0.0], [0.0, 0.0]]), np.array([[0.0], [1.0]])))
    >>> q.removed, q.floats[0]
    (1, array([[1.]]))
    """
    from .stability import hurwitz

    if len(mode) > 5 and mode[5] is not None and np.any(mode[5]):
        return None
    n_states = np.asarray(mode[0]).shape[0]
    if n_states > QUOTIENT_GUIDED_STATES or (n_states > QUOTIENT_MAX_STATES and not _looks_unobservable(mode, gain)):
        return None
    C, D = exact(mode[3]), exact(mode[4])
    if gain is None:
        A0, Ri = exact_a0(mode)
        Ct = C - D @ (Ri @ (D.T @ C))
    else:
        K = exact(gain)
        A0, Ct = exact(mode[0]) + exact(mode[1]) @ K, C + D @ K
    n = A0.shape[0]
    rows, power = [], Ct
    for _ in range(n):
        rows.append(power)
        power = power @ A0
    O = Exact(flint.fmpq_mat(sum(r.shape[0] for r in rows), n, [v for r in rows for v in r.m.entries()]))
    U = null_space(O)
    k = U.shape[1]
    if k == 0 or k == n:
        return None
    F = Exact((U.T @ U).m.solve((U.T @ (A0 @ U)).m))  # A0 U = U F exactly (U is A0-invariant)
    if not hurwitz(F.m.charpoly()):
        return None
    P = null_space(U.T).T  # r x n, P U = 0
    Pp = P.T @ Exact((P @ P.T).m.inv())  # a right inverse of P
    Lam = P @ (A0 @ Pp)
    Cr = Ct @ Pp
    r = P.shape[0]
    if gain is None:
        data = (Lam, P @ exact(mode[1]), P @ exact(mode[2]), Cr, D)
    else:
        data = (Lam, Exact(flint.fmpq_mat(r, 0)), P @ exact(mode[2]), Cr, Exact(flint.fmpq_mat(Cr.shape[0], 0)))
    return Quotient(data, tuple(M.to_float() for M in data), k, P.to_float(), Pp.to_float(), U.to_float())


PBH_RTOL = 1e-6
"""Relative smallest singular value of ``[A0 - lambda I; C~]`` below which :func:`_looks_unobservable` suggests a mode."""


def _looks_unobservable(mode, gain=None) -> bool:
    """Whether the floating-point PBH test suggests an unobservable mode of ``(C~, A0)`` (a guide only)."""
    A, B, C, D = (np.asarray(mode[k], dtype=float) for k in (0, 1, 3, 4))
    if gain is None:
        N = np.linalg.solve(D.T @ D, D.T @ C)
        A0, Ct = A - B @ N, C - D @ N
    else:
        A0, Ct = A + B @ gain, C + D @ gain
    scale = max(np.linalg.norm(A0, 2), np.linalg.norm(Ct, 2), 1e-300)
    n = A0.shape[0]
    for lam in np.linalg.eigvals(A0):
        s = np.linalg.svd(np.vstack([A0 - lam * np.eye(n), Ct]), compute_uv=False)
        if s[-1] <= PBH_RTOL * scale:
            return True
    return False


LIFT_DELTAS = (1e-3, 1e-6)
"""Sizes of ``delta`` relative to the quotient certificate's strictness tried by :func:`lift`'s callers."""


def lift(quotient: Quotient, A_cl: np.ndarray, T_r: np.ndarray, X_s: np.ndarray, delta: float) -> tuple[np.ndarray, np.ndarray]:
    """A Lyapunov certificate of the full closed loop from one of its quotient: ``(T, X~)`` with ``x = T x~``.

    Parameters
    ----------
    quotient : Quotient
    A_cl : (n, n) array
        The full closed loop (``A + B K`` with ``K = K_r P - R^-1 D^T C``, or the given gain's).
    T_r, X_s : arrays
        The quotient's certificate ``X_s`` in its coordinates ``x_r = T_r x_s``.
    delta : float
        The weight of the Lyapunov term on the unobservable modes.

    Returns
    -------
    T : (n, n) array
        ``[P^+ T_r, U]``: the closed loop is block lower triangular there, the unobservable block last.
    X : (n, n) array
        ``blkdiag(X_s, delta Z)``, ``Z`` solving ``F^T Z + Z F = -I`` for that block ``F``.

    Example
    -------
    >>> import numpy as np
    >>> A = np.diag([1.0, -1.0]); B = np.array([[1.0], [0.0]]); G = np.eye(2)
    >>> C = np.array([[1.0, 0.0], [0.0, 0.0]]); D = np.array([[0.0], [1.0]])
    >>> q = stable_unobservable_quotient((A, B, G, C, D))
    >>> T, X = lift(q, A + B @ np.array([[-2.0, 0.0]]), np.eye(1), np.eye(1), 1e-3)
    >>> np.round(X, 6)
    array([[1.    , 0.    ],
           [0.    , 0.0005]])
    """
    T = np.hstack([quotient.right @ T_r, quotient.unobservable])
    r = T_r.shape[1]
    F = np.linalg.solve(T, A_cl @ T)[r:, r:]
    Z = scipy.linalg.solve_continuous_lyapunov(F.T, -np.eye(F.shape[0]))
    X = scipy.linalg.block_diag((X_s + X_s.T) / 2, delta * (Z + Z.T) / 2)
    return T, X
