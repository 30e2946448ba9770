"""Proofs on both sides of a level: certificates checked in exact arithmetic.

Every level the package reports is bracketed by two proofs about the data as
given (each float taken exactly), checked by :mod:`replication.numerics.exact`
without trusting the solver that found them.

**Upper bound** (:func:`upper_proof`): gains ``K_i`` and ``X_i`` with
``X_i > 0`` and the bounded real lemma (4) negative definite in every mode, at
level ``gamma``. By the stochastic bounded real lemma the jump closed loop (3)
is then mean-square stable with H-infinity level below ``gamma``: the level is
achieved. With one ``X`` and one ``K`` for every mode and no coupling it is the
quadratic (robust) certificate.

**Lower bound** (:func:`lower_proof`): a Farkas certificate that the convex
synthesis LMIs in ``(Y_i, W_i)`` (``Y_i = X_i^-1``, ``W_i = K_i Y_i``)

.. math::

    F_i = \\begin{bmatrix}
    \\operatorname{He}(A_i Y_i + B_i W_i) + q_{ii} Y_i & G_i & (C_i Y_i + D_i W_i)^T & Y_i & \\cdots \\\\
    G_i^T & -\\gamma^2 I & 0 & 0 & \\\\
    C_i Y_i + D_i W_i & 0 & -I & 0 & \\\\
    Y_i & 0 & 0 & -Y_j / q_{ij} & \\\\
    \\vdots & & & & \\ddots
    \\end{bmatrix} < 0, \\qquad Y_i > 0

(one coupling block for each ``j != i`` with ``q_ij > 0``) have no solution.
These LMIs hold for some ``Y_i, W_i`` exactly when some mode-dependent state
feedback achieves level ``gamma`` (the bounded real lemma (4) under the
congruence ``diag(Y_i, I)`` and two Schur complements): they are the Theorem's
condition before the elimination of the gains that gives LMI (6). With fixed
gains (no ``W``: ``A_i, C_i`` the closed loop) they are the bounded real lemma
itself; with one ``Y`` and one ``W`` for every mode and no coupling, the
quadratic design.

The certificate is ``Z_i = V_i V_i^T >= 0`` with, for every ``Y`` variable,
``M_Y = sum of the adjoints >= 0`` (here: positive definite), for every ``W``
variable ``M_W = sum_i (B_i^T Z_i^{11} + D_i^T Z_i^{31}) = 0`` exactly, and
``c = sum_i (2 tr(Z_i^{21} G_i) - gamma^2 tr Z_i^{22} - tr Z_i^{33}) > 0``.
For any solution, ``sum_i <Z_i, F_i> < 0`` (``Z != 0``, ``F < 0``), while the
same sum equals ``c + sum <M_Y, Y> >= c > 0``: a contradiction, so no
solution exists. The candidate comes from the dual SDP
(:func:`replication.numerics.candidates.farkas_candidate`); its ``M_W = 0`` is
made exact by a correction of the ``V_i`` rows of the output block
(``D_i^T D_i`` invertible), and the rest is checked exactly.

**Coordinates.** A candidate is found, and checked, in coordinates
``x = T x_s`` where it is well conditioned (the Note's data span eight
decades): the data are transformed *exactly* (``T^-1 A T``, ... in rational
arithmetic, ``T`` a float matrix taken exactly), so a proof in those
coordinates is a proof about the original data (the LMIs transform by an exact
congruence).

:func:`lmi_terms` (the dual) and :func:`yw_blocks` (the primal) hold the
formulas once; they are evaluated on cvxpy expressions (the SDPs), numpy arrays
and exact matrices (the proofs).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import NamedTuple

import flint
import numpy as np

from ..theorem import brl4_blocks
from .exact import Exact, block, exact, identity, positive_definite, scalar, trace, zeros
from .stability import exact_generator

__all__ = [
    "Family",
    "mode_dependent",
    "common",
    "analysis",
    "Blocks",
    "feedthrough",
    "offsets",
    "dual_blocks",
    "blocks_of",
    "lmi_terms",
    "yw_blocks",
    "reduced",
    "w_free_basis",
    "UpperProof",
    "LowerProof",
    "upper_proof",
    "scale_modes",
    "per_level",
    "scale_back",
    "exact_modes",
    "yw_proof",
    "lower_proof",
    "psd_factor",
    "UPPER_PROOF",
    "YW_PROOF",
    "LOWER_PROOF",
    "BRL_LOWER_PROOF",
    "ZERO_PROOF",
    "zero_level_proof",
]

UPPER_PROOF = "bounded real lemma (4): X_i > 0 and (4) < 0 with the gains, checked in exact rational arithmetic"
YW_PROOF = "(Y, W) synthesis LMIs strictly feasible (Y_i > 0, gains K_i = W_i Y_i^-1), checked in exact rational arithmetic"
LOWER_PROOF = "Farkas certificate of infeasibility of the (Y, W) synthesis LMIs, checked in exact rational arithmetic"
BRL_LOWER_PROOF = "Farkas certificate of infeasibility of the bounded real lemma (4) with the gains, checked in exact rational arithmetic"
"""The kind of every lower proof about given gains: of the lemma in ``X_i`` (:mod:`.bounded_real`) or in ``Y_i = X_i^-1`` (the
(Y, W) LMIs with the gains fixed, :func:`lower_proof` with an analysis family), which the methods tell apart."""
ZERO_PROOF = (
    "level 0: the closed loop's output is identically zero (C_i + D_i K_i = 0 in every mode, or G_i = 0 in every mode, and no feedthrough, exactly) "
    "and the loop is mean-square stable (its second-moment generator Hurwitz, exact)"
)


class Family(NamedTuple):
    """Which variables each mode's LMI uses, and its Markov couplings.

    Attributes
    ----------
    y : tuple of int
        The ``Y`` variable of each mode.
    w : tuple of int or None
        The ``W`` variable of each mode; ``None`` for the analysis of given gains.
    couplings : tuple of tuples of (int, float)
        Per mode ``i``: the pairs ``(j, q_ij)`` with ``j != i`` and ``q_ij > 0``.
    q_diag : tuple of float
        ``q_ii`` per mode (1/s), as floats (for the solvers).
    q_exact : tuple of fmpq
        ``q_ii = -sum_j q_ij`` exactly, per mode (for the proofs: the rows of the rate matrix sum to
        zero in their arithmetic, :func:`~replication.numerics.stability.exact_generator`).
    """

    y: tuple
    w: tuple | None
    couplings: tuple
    q_diag: tuple
    q_exact: tuple = ()

    @property
    def N(self) -> int:
        return len(self.y)

    def exact(self) -> Family:
        """The family with its ``q_ii`` exact, for the formulas evaluated in exact arithmetic."""
        return self._replace(q_diag=self.q_exact) if self.q_exact else self


def _coupled(Q) -> tuple[tuple, tuple, tuple]:
    Qa = np.asarray(Q, dtype=float)
    N = Qa.shape[0]
    exact_q = exact_generator(Qa)
    return (
        tuple(tuple((j, float(Qa[i, j])) for j in range(N) if j != i and Qa[i, j] > 0) for i in range(N)),
        tuple(float(Qa[i, i]) for i in range(N)),
        tuple(exact_q[i][i] for i in range(N)),
    )


def mode_dependent(Q) -> Family:
    """Mode-dependent ``Y_i, W_i`` coupled by the rate matrix ``Q`` (the Theorem)."""
    cpl, diag, exact_diag = _coupled(Q)
    N = len(diag)
    return Family(tuple(range(N)), tuple(range(N)), cpl, diag, exact_diag)


def common(N: int) -> Family:
    """One ``Y`` and one ``W`` for all ``N`` modes, no coupling (quadratic design, RC)."""
    return Family((0,) * N, (0,) * N, ((),) * N, (0.0,) * N)


def analysis(Q) -> Family:
    """Mode-dependent ``Y_i`` and no ``W``: the bounded real lemma of given gains."""
    cpl, diag, exact_diag = _coupled(Q)
    return Family(tuple(range(len(diag))), None, cpl, diag, exact_diag)


class Blocks(NamedTuple):
    """The blocks of one mode's dual variable ``Z_i`` that the adjoint uses (rows: x, w, z, couplings)."""

    Z11: object
    Z21: object
    Z22: object
    Z31: object
    Z33: object
    Zc1: list
    Zcc: list
    Z32: object = None
    """The (z, w) block: it meets the feedthrough ``F`` (``None`` where there is none)."""


def dual_blocks(block, o) -> Blocks:
    """The :class:`Blocks` of one mode's dual variable, ``block(r, c)`` its ``(r, c)`` block between the offsets ``o`` (rows x, w, z, couplings)."""
    k = len(o) - 4
    return Blocks(block(0, 0), block(1, 0), block(1, 1), block(2, 0), block(2, 2), [block(3 + c, 0) for c in range(k)], [block(3 + c, 3 + c) for c in range(k)], block(2, 1))


def blocks_of(Z, o) -> Blocks:
    """The :class:`Blocks` of one mode's dual variable ``Z`` (a numpy array or a cvxpy expression) at the offsets ``o`` (:func:`offsets`)."""
    return dual_blocks(lambda r, c: Z[o[r] : o[r + 1], o[c] : o[c + 1]], o)


def offsets(n: int, q: int, p: int, k: int) -> list[int]:
    """Row offsets of the blocks ``x (n), w (q), z (p)`` and ``k`` coupling blocks ``(n)``."""
    return list(np.cumsum([0, n, q, p] + [n] * k))


def reduced(family: Family, i: int) -> bool:
    """Whether mode ``i``'s dual variable is parametrized on the null space of its ``W`` (:func:`w_free_basis`).

    True for a ``W`` of mode ``i`` alone: then ``Z_i = N_i Z~_i N_i^T`` satisfies ``M_W = 0``
    exactly by construction. A ``W`` shared by several modes (the quadratic design) couples the
    modes' dual variables; it is handled by an exact correction instead.
    """
    return family.w is not None and family.w.count(family.w[i]) == 1


def w_free_basis(mode, k: int):
    """An exact basis ``N`` of the null space of ``[B^T, 0, D^T, 0]`` (the ``W`` columns of an LMI).

    Rows: ``x (n), w (q), z (p)`` and ``k`` coupling blocks ``(n)``; columns ``x (n), w (q),
    z' (p - m)``, couplings. ``N = [[I, 0, 0, 0], [0, I, 0, 0], [-D R^-1 B^T, 0, Pi, 0], [0, 0, 0, I]]``
    with ``R = D^T D`` and ``Pi`` an exact basis of the null space of ``D^T``, so
    ``B^T N_x + D^T N_z = 0`` exactly; then recombined (exactly) into nearly orthonormal columns.
    ``mode`` holds exact matrices (:mod:`.exact`).
    """
    from .exact import null_space

    A, B, G, C, D = mode[:5]
    n, q, p = A.shape[0], G.shape[1], C.shape[0]
    Pi = null_space(D.T)
    kn = k * n
    rows = [
        [identity(n), zeros(n, q), zeros(n, Pi.shape[1])] + ([zeros(n, kn)] if kn else []),
        [zeros(q, n), identity(q), zeros(q, Pi.shape[1])] + ([zeros(q, kn)] if kn else []),
        [-(D @ ((D.T @ D).inv() @ B.T)), zeros(p, q), Pi] + ([zeros(p, kn)] if kn else []),
    ]
    if kn:
        rows.append([zeros(kn, n), zeros(kn, q), zeros(kn, Pi.shape[1]), identity(kn)])
    N = block(rows)
    # The same null space with nearly orthonormal columns: N R^-1 with N = Q R in floating point,
    # the product exact (so the columns stay exactly in the null space). A badly scaled basis
    # (|B| >> |D|) would amplify the rounding of a candidate.
    _, Rf = np.linalg.qr(N.to_float())
    return N @ exact(np.linalg.inv(Rf))


def lmi_terms(modes, family: Family, gamma2, Z: Sequence[Blocks], tr):
    """The adjoint of the (Y, W) LMIs at dual blocks ``Z``: ``(M_Y, M_W, c)``.

    ``M_Y[k] = sum over the modes i of Y_k: A_i^T Z11 + Z11 A_i + q_ii Z11 + Z31^T C_i + C_i^T Z31
    + sum_c (Zc1 + Zc1^T)``, minus ``Zcc / q_ij`` for each coupling block of ``Y_k``;
    ``M_W[w] = sum over the modes of W_w: B_i^T Z11 + D_i^T Z31``;
    ``c = sum_i 2 tr(Z21 G_i) + 2 tr(Z32 F_i^T) - gamma^2 tr Z22 - tr Z33``. Callers pass
    ``G_i / gamma``, ``F_i / gamma`` and ``gamma2 = 1`` (the disturbance scaled by the level, an
    exact congruence), which keeps the terms of ``c`` of one size.

    ``modes[i] = (A, B, G, C, D, F)`` (``B, D`` unused when ``family.w`` is ``None``; ``F`` may
    be ``None`` or zero); numpy, cvxpy or exact matrices alike, with the matching trace ``tr``.
    """
    MY: dict[int, list] = {}
    MW: dict[int, list] = {}
    c_terms = []
    for i, mode in enumerate(modes):
        A, B, G, C, D = mode[:5]
        F = feedthrough(mode)
        z = Z[i]
        t = A.T @ z.Z11 + z.Z11 @ A + z.Z31.T @ C + C.T @ z.Z31
        if family.q_diag[i] != 0:
            t = t + family.q_diag[i] * z.Z11
        for c, (j, qij) in enumerate(family.couplings[i]):
            t = t + z.Zc1[c] + z.Zc1[c].T
            MY.setdefault(family.y[j], []).append(-(z.Zcc[c] / qij))
        MY.setdefault(family.y[i], []).append(t)
        if family.w is not None:
            MW.setdefault(family.w[i], []).append(B.T @ z.Z11 + D.T @ z.Z31)
        term = 2 * tr(z.Z21 @ G) - gamma2 * tr(z.Z22) - tr(z.Z33)
        if F is not None:
            term = term + 2 * tr(z.Z32 @ F.T)
        c_terms.append(term)
    total = c_terms[0]
    for t in c_terms[1:]:
        total = total + t
    return [_sum(MY[k]) for k in sorted(MY)], [_sum(MW[k]) for k in sorted(MW)], total


def _sum(terms):
    out = terms[0]
    for t in terms[1:]:
        out = out + t
    return out


def yw_blocks(mode, family: Family, i: int, Y: Sequence, W: Sequence | None, gamma2, eye=None, zeros=None) -> list[list]:
    """The blocks of mode ``i``'s (Y, W) LMI (the primal of :func:`lmi_terms`).

    ``Y[k]``, ``W[w]`` are the variables (``family.y[i]``, ``family.w[i]`` select them);
    ``W = None`` for an analysis family. Numpy or cvxpy by default; pass ``eye(n, value)``
    and ``zeros(r, c)`` of :mod:`.exact` for exact matrices.
    """
    eye = eye or (lambda k, v=1.0: v * np.eye(k))
    zeros = zeros or (lambda r, c: np.zeros((r, c)))
    A, B, G, C, D = mode[:5]
    F = feedthrough(mode)
    n, q, p = A.shape[0], G.shape[1], C.shape[0]
    Yi = Y[family.y[i]]
    AY = A @ Yi
    CY = C @ Yi
    if family.w is not None:
        AY = AY + B @ W[family.w[i]]
        CY = CY + D @ W[family.w[i]]
    top = AY + AY.T
    if family.q_diag[i] != 0:
        top = top + family.q_diag[i] * Yi
    k = len(family.couplings[i])
    Fz = zeros(p, q) if F is None else F
    rows = [[top, G, CY.T] + [Yi] * k, [G.T, -eye(q, gamma2), Fz.T] + [zeros(q, n)] * k, [CY, Fz, -eye(p)] + [zeros(p, n)] * k]
    for c, (j, qij) in enumerate(family.couplings[i]):
        rows.append([Yi, zeros(n, q), zeros(n, p)] + [-(Y[family.y[j]] / qij) if d == c else zeros(n, n) for d in range(k)])
    return rows


class UpperProof(NamedTuple):
    """A checked certificate that the level ``level`` is achieved.

    Attributes
    ----------
    level : float
    gains : list of (m, n) arrays
        The gains certified (:data:`UPPER_PROOF`: exactly these; :data:`YW_PROOF`: ``W_i Y_i^-1``,
        rounded to floats here).
    X : list of (n, n) arrays
        The Lyapunov variables of Eq. (4), original coordinates (informative, rounded).
    method : str
        How the certificate was found.
    max_eig : float
        Largest eigenvalue of the inequality over the modes, in the coordinates of the check,
        in units of ``1e-12`` of the largest entry (numpy; below 1, usually negative).
        Informative: the proof is the exact check.
    proof : str
        :data:`UPPER_PROOF` or :data:`YW_PROOF`.
    T : (n, n) array or None
        The coordinates ``x = T x_s`` of the check (``None``: the original ones).
    """

    level: float
    gains: list
    X: list
    method: str
    max_eig: float
    proof: str = UPPER_PROOF
    T: np.ndarray | None = None


class LowerProof(NamedTuple):
    """A checked certificate that no level at or below ``level`` is achievable.

    Attributes
    ----------
    level : float
    margin : float
        ``c`` of the Farkas certificate (exact value, rounded) over ``tr Z``, coordinates of the check.
    min_eig : float
        Smallest eigenvalue of the ``M_Y`` over ``tr Z`` (positive), coordinates of the check.
    method : str
    proof : str
        :data:`LOWER_PROOF`, or :data:`BRL_LOWER_PROOF` for given gains.
    T : (n, n) array or None
        The coordinates ``x = T x_s`` of the check.
    """

    level: float
    margin: float
    min_eig: float
    method: str
    proof: str = LOWER_PROOF
    T: np.ndarray | None = None


def feedthrough(mode):
    """The feedthrough ``F`` of a mode tuple ``(A, B, G, C, D[, F])``, or ``None`` where it is absent or zero."""
    if len(mode) < 6 or mode[5] is None:
        return None
    F = mode[5]
    if isinstance(F, Exact):
        return None if F.is_zero() else F
    if isinstance(F, np.ndarray):
        return F if np.any(F) else None
    return F  # a cvxpy expression or constant: kept


def _six(mode) -> tuple:
    """``(A, B, G, C, D, F)`` with ``F`` ``None`` where absent or zero."""
    return (*mode[:5], feedthrough(mode))


def per_level(modes, gamma):
    """The modes with the disturbance scaled by the level, ``G_i / gamma`` and ``F_i / gamma`` (floats or exact).

    With ``w = gamma w~`` the (Y, W) LMIs at level ``gamma`` become those at level 1 of
    ``(A, B, G / gamma, C, D, F / gamma)``: an exact congruence that keeps every block of one size.
    """
    return [(A, B, G / gamma, C, D, None if F is None else F / gamma) for A, B, G, C, D, F in map(_six, modes)]


def scale_modes(modes, T: np.ndarray | None):
    """The modes in the coordinates ``x = T x_s``, in floating point: ``(T^-1 A T, T^-1 B, T^-1 G, C T, D, F)``."""
    if T is None:
        return [tuple(None if M is None else np.asarray(M, dtype=float) for M in _six(m)) for m in modes]
    Ti = np.linalg.inv(T)
    return [(Ti @ A @ T, Ti @ B, Ti @ G, C @ T, D, F) for A, B, G, C, D, F in map(_six, modes)]


def exact_modes(modes, T: np.ndarray | None = None, gains=None):
    """The modes in the coordinates ``x = T x_s``, exactly (``T`` taken exactly as given).

    With ``gains`` (original coordinates), the closed loop ``(A + B K, -, G, C + D K, -, F)``
    of Eq. (3), formed exactly.
    """
    data = [tuple(None if M is None else exact(M) for M in _six(m)) for m in modes]
    if gains is not None:
        data = [(A + B @ exact(K), None, G, C + D @ exact(K), None, F) for (A, B, G, C, D, F), K in zip(data, gains)]
    if T is None:
        return data
    Te = exact(T)
    Ti = Te.inv()
    return [(Ti @ A @ Te, None if B is None else Ti @ B, Ti @ G, C @ Te, D, F) for A, B, G, C, D, F in data]


def upper_proof(modes, Q, gains, X, gamma: float, method: str, T: np.ndarray | None = None) -> UpperProof | None:
    """Check in exact arithmetic that ``gains`` achieve level ``gamma``: Eq. (4) with ``X``.

    Parameters
    ----------
    modes : sequence of ``(A, B, G, C, D)`` numpy arrays
        The system as given.
    Q : (N, N) array or None
        Rate matrix; ``None`` for a deterministic (per-vertex) check, which with one ``X`` for
        every mode is the quadratic certificate.
    gains : sequence of (m, n) arrays
        ``K_i``, original coordinates (``u = K_i x``): the proof is about exactly these.
    X : sequence of (n, n) arrays
        ``X_i`` in the coordinates ``x = T x_s`` (symmetrised here).
    gamma : float
    method : str
        Recorded in the proof.
    T : (n, n) array, optional
        The coordinates of ``X`` and of the check.

    Returns
    -------
    UpperProof or None
        ``None`` if the certificate fails (exactly).
    """
    N = len(modes)
    if not (np.isfinite(gamma) and gamma > 0):
        return None
    Xs = [(np.asarray(x, dtype=float) + np.asarray(x, dtype=float).T) / 2 for x in X]
    Ks = [np.asarray(k, dtype=float) for k in gains]
    if not all(np.all(np.isfinite(a)) for a in Xs + Ks):
        return None
    Qa = np.zeros((N, N)) if Q is None else np.asarray(Q, dtype=float)
    KT = Ks if T is None else [k @ T for k in Ks]
    num = []
    for i, m in enumerate(scale_modes(modes, T)):
        cpl = [(Qa[i, j], Xs[j]) for j in range(N) if j != i and Qa[i, j] != 0]
        F = np.block(brl4_blocks(m, KT[i], Xs[i], cpl, gamma**2 * np.eye(m[2].shape[1]), Qa[i, i]))
        num.append(float(np.max(np.linalg.eigvalsh(F))) / _rounding_scale(F))
    if not max(num) < 1:
        return None  # clearly positive even allowing for rounding: no need for the exact check
    Xe = [exact(x) for x in Xs]
    if not all(positive_definite(x) for x in Xe):
        return None
    Te = None if T is None else exact(T)
    g2 = scalar(gamma) ** 2
    Qe = exact_generator(Qa)  # q_ii = -sum_j q_ij exactly
    for i, m in enumerate(exact_modes(modes, T)):
        cpl = [(Qa[i, j], Xe[j]) for j in range(N) if j != i and Qa[i, j] != 0]
        K = exact(Ks[i]) if Te is None else exact(Ks[i]) @ Te
        F = block(brl4_blocks(m, K, Xe[i], cpl, identity(m[2].shape[1], g2), Qe[i][i]))
        if not positive_definite(-F):
            return None
    return UpperProof(float(gamma), Ks, scale_back(Xs, T), method, max(num), UPPER_PROOF, T)


def zero_level_proof(modes, Q, gains) -> UpperProof | None:
    """Check exactly that ``gains`` achieve the level 0: the closed loop's output is identically zero and the loop is stable.

    From ``x_0 = 0`` the output ``z = (C_i + D_i K_i) x`` vanishes for every disturbance when every
    ``C_i + D_i K_i`` is exactly zero, or when every ``G_i`` is (the state never leaves 0), and no
    mode has a feedthrough; the level is then 0 if the loop is also mean-square stable
    (:func:`~replication.numerics.stability.mean_square_stable`). ``None`` otherwise.
    """
    from .stability import mean_square_stable

    data = exact_modes(modes, None, gains)
    if any(m[5] is not None for m in data):
        return None
    if not (all(m[3].is_zero() for m in data) or all(m[2].is_zero() for m in data)):
        return None
    if not mean_square_stable([m[0] for m in data], exact_generator(Q)):
        return None
    Ks = [np.asarray(k, dtype=float) for k in gains]
    return UpperProof(0.0, Ks, [], "the exact closed loop", 0.0, ZERO_PROOF, None)


def _rounding_scale(F: np.ndarray) -> float:
    """A generous size of the rounding error of a floating-point evaluation of ``F`` (``1e-12 max |F|``).

    An eigenvalue below this in floating point may still be negative exactly: only a clearly
    positive one skips the exact check.
    """
    return 1e-12 * max(float(np.abs(F).max()), 1e-300)


def scale_back(X, T):
    """``T^-T X T^-1`` (floats): a Lyapunov variable back in the original coordinates."""
    if T is None:
        return X
    Ti = np.linalg.inv(T)
    return [Ti.T @ x @ Ti for x in X]


def yw_proof(modes, family: Family, gamma: float, Y, W, method: str, T: np.ndarray | None = None, gains=None) -> UpperProof | None:
    """Check in exact arithmetic that ``Y_k > 0`` and every (Y, W) LMI is negative definite at ``gamma``.

    ``Y``, ``W`` are in the coordinates ``x = T x_s``. Then the gains ``K_i = W_i Y_i^-1``
    (exactly, in those coordinates) achieve ``gamma``: the congruence ``diag(Y_i^-1, I)``
    turns the LMI into Eq. (4) with ``X_i = Y_i^-1``. The proof's ``gains`` and ``X`` are
    those quotients rounded to floats, in the original coordinates: the level of the
    rounded gains is a separate question (:func:`replication.mjls.attenuation_level`).
    For an analysis family (no ``W``) pass the ``gains`` (original coordinates): the closed
    loop is formed exactly and the proof is about exactly those gains.

    Returns
    -------
    UpperProof or None
    """
    if not (np.isfinite(gamma) and gamma > 0):
        return None
    Ys = [(np.asarray(y, dtype=float) + np.asarray(y, dtype=float).T) / 2 for y in Y]
    Ws = None if W is None else [np.asarray(w, dtype=float) for w in W]
    if not all(np.all(np.isfinite(a)) for a in Ys + (Ws or [])):
        return None
    analysed = family.w is None and gains is not None
    lmi_modes = [(A + B @ k, B, G, C + D @ k, D, F) for (A, B, G, C, D, F), k in zip(map(_six, modes), gains)] if analysed else modes
    blocks_f = [np.block(yw_blocks(m, family, i, Ys, Ws, 1.0)) for i, m in enumerate(per_level(scale_modes(lmi_modes, T), float(gamma)))]
    num = [float(np.max(np.linalg.eigvalsh(F))) / _rounding_scale(F) for F in blocks_f]
    if not max(num) < 1:
        return None
    Ye = [exact(y) for y in Ys]
    if not all(positive_definite(y) for y in Ye):
        return None
    We = None if Ws is None else [exact(w) for w in Ws]
    efamily = family.exact()
    for i, m in enumerate(per_level(exact_modes(modes, T, gains if analysed else None), scalar(gamma))):
        F = block(yw_blocks(m, efamily, i, Ye, We, 1, identity, zeros))
        if not positive_definite(-F):
            return None
    X = [np.linalg.inv(Ys[family.y[i]]) for i in range(family.N)]
    Ti = np.eye(X[0].shape[0]) if T is None else np.linalg.inv(T)
    certified = [np.asarray(k, dtype=float) for k in gains] if analysed else [] if Ws is None else [Ws[family.w[i]] @ X[i] @ Ti for i in range(family.N)]
    return UpperProof(float(gamma), certified, scale_back(X, T), method, max(num), YW_PROOF, T)


def lower_proof(modes, family: Family, gamma: float, Z: Sequence[np.ndarray], method: str, T: np.ndarray | None = None, gains=None) -> LowerProof | None:
    """Check a Farkas certificate exactly; ``None`` if it does not prove infeasibility at ``gamma``.

    ``Z_i`` (coordinates ``x = T x_s``) is factored as ``V_i V_i^T`` (its positive
    eigenvalues, so ``Z_i >= 0`` holds by construction); the output rows ``V_i^3`` are
    corrected exactly so that ``M_W = 0``; then ``c > 0`` and every ``M_Y > 0`` are checked in
    exact rational arithmetic on the exactly transformed data.

    Parameters
    ----------
    modes : sequence of ``(A, B, G, C, D)`` numpy arrays
        The system as given.
    family : Family
    gamma : float
    Z : sequence of arrays
        The candidate (:func:`replication.numerics.candidates.farkas_candidate`), coordinates ``T``.
    method : str
    T : (n, n) array, optional
    gains : sequence of (m, n) arrays, optional
        For an analysis family: the gains (original coordinates); the closed loop is formed
        exactly.
    """
    n = modes[0][0].shape[0]
    data = exact_modes(modes, T, gains if family.w is None else None)
    V = []
    for i, Zi in enumerate(Z):
        factor = psd_factor(Zi)
        if factor is None:
            return None
        Vi = exact(factor)
        if reduced(family, i):
            Vi = w_free_basis(data[i], len(family.couplings[i])) @ Vi  # Z_i = N Z~ N^T: M_W = 0 exactly
        G, C = modes[i][2], modes[i][3]
        o = offsets(n, G.shape[1], C.shape[0], len(family.couplings[i]))
        Vf = Vi.m.tolist()
        V.append([Exact(flint_rows(Vf[o[a] : o[a + 1]], Vi.shape[1])) for a in range(len(o) - 1)])
    if family.w is not None and not _absorb_w_residual(data, family, V):
        return None
    blocks = []
    for Vi in V:
        V1, V2, V3, Vc = Vi[0], Vi[1], Vi[2], Vi[3:]
        blocks.append(Blocks(V1 @ V1.T, V2 @ V1.T, V2 @ V2.T, V3 @ V1.T, V3 @ V3.T, [v @ V1.T for v in Vc], [v @ v.T for v in Vc], V3 @ V2.T))
    MY, MW, c = lmi_terms(per_level(data, scalar(gamma)), family.exact(), 1, blocks, trace)
    if not all(M.is_zero() for M in MW):
        raise AssertionError("lower_proof: the exact correction left M_W != 0")  # a bug, not a numerical event
    if not c > 0:
        return None
    if not all(positive_definite(M) for M in MY):
        return None
    norm = sum(trace(b.Z11) + trace(b.Z22) + trace(b.Z33) + sum((trace(z) for z in b.Zcc), scalar(0)) for b in blocks)
    kind = BRL_LOWER_PROOF if family.w is None else LOWER_PROOF  # with the gains fixed the LMIs are the lemma (4) in Y_i = X_i^-1
    return LowerProof(float(gamma), float(c / norm), min(float(np.min(np.linalg.eigvalsh(M.to_float()))) for M in MY) / float(norm), method, kind, T)


def psd_factor(Z: np.ndarray) -> np.ndarray | None:
    """``V`` with ``V V^T`` the positive part of the symmetrized candidate ``Z`` (its positive eigenvalues), or ``None`` if it has none.

    Taken exactly, ``V V^T >= 0`` holds by construction: how every Farkas candidate enters its exact check.

    Example
    -------
    >>> psd_factor(np.diag([4.0, -1.0])).round(6).tolist(), psd_factor(-np.eye(2))
    ([[2.0], [0.0]], None)
    """
    Z = np.asarray(Z, dtype=float)
    w, U = np.linalg.eigh((Z + Z.T) / 2)
    keep = w > 0
    return U[:, keep] * np.sqrt(w[keep]) if np.any(keep) else None


def flint_rows(rows: list, cols: int) -> flint.fmpq_mat:
    """An exact matrix from a list of rows of rationals."""
    return flint.fmpq_mat(len(rows), cols, [v for r in rows for v in r])


def _absorb_w_residual(data, family: Family, V) -> bool:
    """Correct the output rows ``V_i^3`` so that every ``M_W`` vanishes exactly.

    With ``E_i = B_i^T V_i^1 + D_i^T V_i^3`` the residual of a ``W`` is ``T = sum_i E_i V_i^1T`` over
    the modes that share it. One mode ``i0`` whose ``Z^11 = V^1 V^1T`` is invertible absorbs it:
    ``V^3 <- V^3 - D R^-1 T (Z^11)^-1 V^1`` (only the part of ``E`` seen by ``V^1`` changes, so the
    correction is as small as the residual). A ``W`` of one mode with a singular ``Z^11`` gets
    ``V^3 <- V^3 - D R^-1 E`` (then ``E = 0``). ``False`` if a shared ``W`` has no such mode.
    """
    groups: dict[int, list[int]] = {}
    for i, w in enumerate(family.w):
        if not reduced(family, i):
            groups.setdefault(w, []).append(i)
    for members in groups.values():
        residual = _sum([(data[i][1].T @ V[i][0] + data[i][4].T @ V[i][2]) @ V[i][0].T for i in members])
        if residual.is_zero():
            continue
        for i in members:
            Z11 = V[i][0] @ V[i][0].T
            if Z11.m.det() == 0:
                continue
            D = data[i][4]
            V[i][2] = V[i][2] - D @ ((D.T @ D).inv() @ (residual @ (Z11.inv() @ V[i][0])))
            break
        else:
            if len(members) > 1:
                return False
            i = members[0]  # Z^11 singular: remove E entirely (a larger correction, still exact)
            _, B, _, _, D = data[i]
            V[i][2] = V[i][2] - D @ ((D.T @ D).inv() @ (B.T @ V[i][0] + D.T @ V[i][2]))
    return True
