"""Mean-square stability and stabilizability, decided exactly.

A claim that a closed loop is not mean-square stable (so its level is
infinite), or that no state feedback stabilizes a system, is made here or not
at all, and only as a proof about the data as given (each float taken
exactly, :mod:`replication.numerics.exact`):

* **Mean-square stability** of ``dx = F_theta x dt`` holds iff the generator of
  the second moments, ``Y_i -> F_i Y_i + Y_i F_i^T + sum_j q_ji Y_j`` on
  symmetric matrices, is Hurwitz. Its characteristic polynomial is computed
  exactly (FLINT) and decided by :func:`hurwitz`: a common root of ``p(s)`` and
  ``p(-s)`` (a root on the imaginary axis, or a pair ``s, -s``) means not
  Hurwitz, exactly; otherwise the roots are isolated in rigorous balls (Arb)
  whose real parts have certain signs, and where they do not the Routh array is
  computed in rational arithmetic. :func:`lyapunov_certificate` is the fast
  route for the usual stable case: coupled Lyapunov equations solved in floating
  point, ``X_i > 0`` and ``L_i(X) < 0`` then checked exactly.
* **Stabilizability** by mode-dependent state feedback needs, in every mode,
  ``(A_i + q_ii/2 I, B_i)`` stabilizable (Eq. (4)'s (1,1) block). The
  controllable subspace of ``(A_i, B_i)`` is computed exactly (the rank of the
  Krylov matrix over the rationals), and the characteristic polynomial of the
  uncontrollable part, shifted by ``q_ii/2``, exactly by the quotient
  ``det(sI - A_i) / det(sI - A_i|controllable)``: if it is not Hurwitz, no
  state feedback of any kind stabilizes the system (:func:`uncontrollable_obstruction`).

The rate matrix the proofs use is :func:`exact_generator` of ``Q``: its
off-diagonal rates exactly as given and ``q_ii = -sum_j q_ij`` exactly, so that
its rows sum to zero in the arithmetic of the proofs.
"""

from __future__ import annotations

from typing import NamedTuple

import flint
import numpy as np

from .exact import Exact, exact, positive_definite, scalar

__all__ = [
    "exact_generator",
    "second_moment_generator",
    "hurwitz",
    "mean_square_stable",
    "lyapunov_certificate",
    "coupled_adjoint",
    "Obstruction",
    "uncontrollable_obstruction",
    "common_obstruction",
    "HURWITZ_PROOF",
    "LYAPUNOV_PROOF",
]

HURWITZ_PROOF = "the exact characteristic polynomial of the second-moment generator decided by the Routh-Hurwitz criterion (rigorous root isolation, exact gcd)"
LYAPUNOV_PROOF = "coupled Lyapunov inequalities X_i > 0, (A_i + B_i K_i)^T X_i + X_i (A_i + B_i K_i) + sum_j q_ij X_j < 0, checked in exact rational arithmetic"


def exact_generator(Q) -> list[list[flint.fmpq]]:
    """The rate matrix the proofs use: ``q_ij`` (``i != j``) exactly as given, ``q_ii = -sum_{j != i} q_ij`` exactly.

    Example
    -------
    >>> G = exact_generator([[-0.3, 0.1, 0.2], [0.0, 0.0, 0.0], [1.0, 0.0, -1.0]])
    >>> sum(G[0]) == 0, float(G[0][0]) == -0.3
    (True, False)
    """
    Qa = np.asarray(Q, dtype=float)
    N = Qa.shape[0]
    out = []
    for i in range(N):
        row = [scalar(Qa[i, j]) if j != i else flint.fmpq(0) for j in range(N)]
        row[i] = -sum(row, flint.fmpq(0))
        out.append(row)
    return out


def _symmetric_pairs(n: int) -> list[tuple[int, int]]:
    return [(a, b) for a in range(n) for b in range(a, n)]


def second_moment_generator(F: list[Exact], Qe: list[list[flint.fmpq]]) -> flint.fmpq_mat:
    """The exact matrix of ``Y_i -> F_i Y_i + Y_i F_i^T + sum_j q_ji Y_j`` on the upper triangles of symmetric ``Y_i``.

    Parameters
    ----------
    F : list of Exact
        ``(n, n)`` mode matrices.
    Qe : list of lists of fmpq
        The rate matrix (:func:`exact_generator`).

    Returns
    -------
    flint.fmpq_mat
        Of size ``N n (n + 1) / 2``; Hurwitz iff ``dx = F_theta x dt`` is mean-square stable.
    """
    N, n = len(F), F[0].shape[0]
    pairs = _symmetric_pairs(n)
    k = len(pairs)
    index = {p: i for i, p in enumerate(pairs)}
    M = flint.fmpq_mat(N * k, N * k)
    rows = [f.m for f in F]
    for j in range(N):  # column block: the basis element of mode j
        for c, (a, b) in enumerate(pairs):
            col = j * k + c
            # E = e_a e_b^T + e_b e_a^T (a != b) or e_a e_a^T; F E + E F^T has entries F[:, a] e_b^T + ...
            Fj = rows[j]
            image: dict[tuple[int, int], flint.fmpq] = {}
            for r in range(n):
                for s in range(r, n):
                    v = flint.fmpq(0)
                    if a == b:
                        # (F e_a e_a^T + e_a e_a^T F^T)[r, s] = F[r, a] d(s, a) + d(r, a) F[s, a]
                        if s == a:
                            v += Fj[r, a]
                        if r == a:
                            v += Fj[s, a]
                    else:
                        if s == b:
                            v += Fj[r, a]
                        if s == a:
                            v += Fj[r, b]
                        if r == b:
                            v += Fj[s, a]
                        if r == a:
                            v += Fj[s, b]
                    if v != 0:
                        image[(r, s)] = v
            for (r, s), v in image.items():
                M[j * k + index[(r, s)], col] += v
            for i in range(N):  # the jump term: Y_j enters mode i's equation with q_ji
                q = Qe[j][i]
                if q != 0:
                    M[i * k + c, col] += q
    return M


def _reflected(p: flint.fmpq_poly) -> flint.fmpq_poly:
    """``p(-s)``."""
    c = p.coeffs()
    return flint.fmpq_poly([v if k % 2 == 0 else -v for k, v in enumerate(c)])


def _routh(p: flint.fmpq_poly) -> bool:
    c = list(reversed(p.coeffs()))
    if c[0] < 0:
        c = [-v for v in c]
    if any(v <= 0 for v in c):
        return False
    r0, r1 = c[0::2], c[1::2]
    for _ in range(len(c) - 2):
        if not r1 or r1[0] <= 0:
            return False
        nxt = [(r1[0] * (r0[j + 1] if j + 1 < len(r0) else 0) - r0[0] * (r1[j + 1] if j + 1 < len(r1) else 0)) / r1[0] for j in range(max(len(r0) - 1, 1))]
        r0, r1 = r1, nxt
        while len(r1) > 1 and r1[-1] == 0:
            r1.pop()
    return bool(r1) and r1[0] > 0


def hurwitz(p: flint.fmpq_poly) -> bool:
    """Whether every root of the real polynomial ``p`` has a negative real part, decided exactly.

    A nonconstant ``gcd(p(s), p(-s))`` (a root on the imaginary axis, or roots ``s`` and ``-s``,
    one of them with a real part ``>= 0``) means no. Otherwise the roots are isolated in rigorous
    balls (Arb, :meth:`flint.fmpz_poly.complex_roots`); where the signs of all real parts are
    certain they decide, and where not, the Routh array in rational arithmetic does.

    Example
    -------
    >>> import flint
    >>> hurwitz(flint.fmpq_poly([2, 3, 1])), hurwitz(flint.fmpq_poly([1, 0, 1])), hurwitz(flint.fmpq_poly([-1, 1]))
    (True, False, False)
    """
    if p.degree() < 1:
        return True
    if p.gcd(_reflected(p)).degree() > 0:
        return False
    roots = p.numer().complex_roots()
    if all(r.real < 0 for r, _ in roots):
        return True
    if any(r.real > 0 for r, _ in roots):
        return False
    return _routh(p)


def mean_square_stable(F: list[Exact], Qe: list[list[flint.fmpq]]) -> bool:
    """Whether ``dx = F_theta x dt`` (exact modes, exact rates) is mean-square stable, decided exactly (:func:`hurwitz`)."""
    return hurwitz(second_moment_generator(F, Qe).charpoly())


def lyapunov_certificate(F: list[np.ndarray], Fe: list[Exact], Qe: list[list[flint.fmpq]], T: np.ndarray | None = None) -> bool:
    """The fast proof of mean-square stability: ``X_i > 0`` with ``F_i^T X_i + X_i F_i + sum_j q_ij X_j < 0``, checked exactly.

    ``X`` solves the coupled Lyapunov equations with right-hand side ``-I`` in floating point, in
    the coordinates ``x = T x_s`` of ``F`` (floats) and ``Fe`` (exact, the same coordinates);
    ``False`` proves nothing (the equations may be too ill-conditioned in these coordinates).
    """
    from .newton import coupled_lyapunov

    N, n = len(F), F[0].shape[0]
    Qf = np.array([[float(v) for v in row] for row in Qe])
    try:
        with np.errstate(all="ignore"):
            X = coupled_lyapunov(F, Qf, [-np.eye(n)] * N)
    except np.linalg.LinAlgError:
        return False
    if not all(np.all(np.isfinite(x)) for x in X):
        return False
    Xe = [exact((x + x.T) / 2) for x in X]
    if not all(positive_definite(x) for x in Xe):
        return False
    return all(positive_definite(-L) for L in coupled_adjoint(Fe, Xe, Qe))


def coupled_adjoint(F: list, X: list, Q) -> list:
    """``L_i(X) = F_i^T X_i + X_i F_i + sum_j q_ij X_j`` for every mode, on numpy, cvxpy or exact matrices.

    The coupled Lyapunov operator (the adjoint of the second-moment generator). A ``None`` in
    ``X`` is a zero block; ``L_i`` is ``None`` where every term vanishes.

    Parameters
    ----------
    F : list
        ``(n, n)`` mode matrices.
    X : list
        ``(n, n)`` symmetric matrices, or ``None``.
    Q : sequence of sequences
        The rate matrix (floats or :func:`exact_generator`).

    Returns
    -------
    list

    Example
    -------
    >>> import numpy as np
    >>> coupled_adjoint([np.array([[-1.0]]), np.array([[-2.0]])], [np.eye(1), None], [[-1.0, 1.0], [3.0, -3.0]])
    [array([[-3.]]), array([[3.]])]
    """
    N = len(F)
    out = []
    for i in range(N):
        terms = [] if X[i] is None else [F[i].T @ X[i], X[i] @ F[i]]
        terms += [X[j] * Q[i][j] for j in range(N) if X[j] is not None and Q[i][j] != 0]
        L = terms[0] if terms else None
        for term in terms[1:]:
            L = L + term
        out.append(L)
    return out


class Obstruction(NamedTuple):
    """A proof that no state feedback stabilizes mode ``mode`` (0-based) with its shift ``q_ii / 2``.

    Attributes
    ----------
    mode : int or None
        ``None``: the obstruction is in every mode (:func:`common_obstruction`).
    eigenvalues : list of complex
        Midpoints of the rigorous balls of the uncontrollable eigenvalues of ``A_i + q_ii/2 I``
        whose real part is not certainly negative (for the message).
    proof : str
    """

    mode: int
    eigenvalues: list
    proof: str


def _krylov_basis(A: flint.fmpq_mat | list, B: flint.fmpq_mat | list) -> list[list[flint.fmpq]]:
    """An exact basis (rows of the reduced row echelon form, as lists) of the smallest subspace that contains the columns of every ``B`` and is invariant under every ``A``.

    For one pair it is the controllable subspace ``span[B, AB, ..., A^{n-1} B]``.
    """
    As = A if isinstance(A, list) else [A]
    Bs = B if isinstance(B, list) else [B]
    n = As[0].nrows()
    cols = [[blk[i, j] for i in range(n)] for blk in Bs for j in range(blk.ncols())]
    rank = -1
    while True:
        K = flint.fmpq_mat(len(cols), n, [v for col in cols for v in col]) if cols else flint.fmpq_mat(0, n)
        R, r = K.rref()  # rows of R span the columns gathered so far
        basis = [[R[k, i] for i in range(n)] for k in range(r)]
        if r == rank or r == n:
            return basis
        rank = r
        cols = basis + [[sum((a[i, k] * v[k] for k in range(n)), flint.fmpq(0)) for i in range(n)] for a in As for v in basis]


def uncontrollable_obstruction(A: np.ndarray, B: np.ndarray, shift, mode: int = 0) -> Obstruction | None:
    """A proof that ``(A + shift I, B)`` is not stabilizable, or ``None`` (exact).

    ``shift`` is ``q_ii / 2`` (a float or an exact rational). The characteristic polynomial of
    the uncontrollable part is ``det(sI - A) / det(sI - A_c)`` with ``A_c`` the restriction of
    ``A`` to its controllable subspace (exactly invariant, so the division is exact); shifted by
    ``shift``, if it is not Hurwitz (:func:`hurwitz`) some uncontrollable eigenvalue has a real
    part ``>= 0`` and no gain moves it.

    Example
    -------
    >>> import numpy as np
    >>> uncontrollable_obstruction(np.diag([1.0, -1.0]), np.array([[0.0], [1.0]]), 0.0).eigenvalues
    [(1+0j)]
    >>> uncontrollable_obstruction(np.diag([1e6, -1.0]), np.array([[1e-5], [1.0]]), 0.0) is None
    True
    """
    n = A.shape[0]
    Ae = exact(A).m
    Be = exact(B).m
    shift = scalar(shift)
    basis = _krylov_basis(Ae, Be)
    r = len(basis)
    if r == n:
        return None
    s = flint.fmpq_poly([0, 1])
    if r == 0:
        char_u = Ae.charpoly()
    else:
        V = flint.fmpq_mat(n, r, [basis[j][i] for i in range(n) for j in range(r)])
        Ac = (V.transpose() * V).inv() * V.transpose() * Ae * V  # A V = V A_c exactly (invariant subspace)
        quotient, remainder = divmod(Ae.charpoly(), Ac.charpoly())
        if remainder != 0:
            raise AssertionError("uncontrollable_obstruction: the controllable subspace is not exactly invariant")  # a bug
        char_u = quotient
    # the polynomial of the eigenvalues shifted by `shift`: p(s - shift)
    shifted = char_u(s - flint.fmpq_poly([shift]))
    if hurwitz(shifted):
        return None
    bad = [complex(float(root.real.mid()), float(root.imag.mid())) for root, _ in shifted.numer().complex_roots() if not root.real < 0]
    proof = "the uncontrollable part of (A_i + q_ii/2 I, B_i), computed exactly (controllable subspace over the rationals), has a characteristic polynomial that is not Hurwitz (Routh-Hurwitz, exact)"
    return Obstruction(mode, bad, proof)


def common_obstruction(A: list, B: list, Q) -> Obstruction | None:
    """A proof that no state feedback stabilizes the jump system in the mean square because of a part that no mode's input reaches, or ``None`` (exact).

    ``V`` is the smallest subspace that contains the range of every ``B_i`` and is invariant under
    every ``A_i`` (exactly, over the rationals). The state modulo ``V`` obeys ``dx~ = A~_theta x~ dt``
    whatever the input; if that autonomous jump system is not mean-square stable
    (:func:`mean_square_stable`, exact), no feedback of any kind stabilizes the system. This
    covers an uncontrollable part that is unstable in every mode, where the single-mode test of
    :func:`uncontrollable_obstruction` (one sojourn) and the strict Farkas certificate of
    :mod:`replication.numerics.stabilization` (degenerate there) both fail.

    Parameters
    ----------
    A, B : lists of arrays
        ``(n, n)`` state matrices (1/s) and ``(n, m_i)`` input matrices of the modes, taken exactly.
    Q : (N, N) array_like
        The rate matrix, 1/s (:func:`exact_generator`).

    Returns
    -------
    Obstruction or None
        ``mode`` is ``None`` (every mode); ``eigenvalues`` those of the autonomous part in each
        mode (floating point, for the message).

    Example
    -------
    >>> import numpy as np
    >>> A = [np.diag([0.5, -1.0]), np.diag([0.5, 2.0])]
    >>> B = [np.array([[0.0], [1.0]])] * 2
    >>> common_obstruction(A, B, np.array([[-9.0, 9.0], [9.0, -9.0]])).eigenvalues
    [[0.5], [0.5]]
    """
    Ae = [exact(np.asarray(a, dtype=float)).m for a in A]
    Be = [exact(np.asarray(b, dtype=float)).m for b in B]
    n = Ae[0].nrows()
    basis = _krylov_basis(Ae, Be)
    r = len(basis)
    if r == n:
        return None
    pivots = [next(k for k in range(n) if row[k] != 0) for row in basis]
    others = [k for k in range(n) if k not in pivots]
    columns = basis + [[flint.fmpq(int(i == k)) for i in range(n)] for k in others]  # [V, U]: invertible
    T = flint.fmpq_mat(n, n, [columns[j][i] for i in range(n) for j in range(n)])
    Ti = T.inv()
    quotient = []
    for a in Ae:
        M = Ti * a * T  # block upper triangular: V is invariant
        quotient.append(Exact(flint.fmpq_mat(n - r, n - r, [M[r + i, r + j] for i in range(n - r) for j in range(n - r)])))
    if mean_square_stable(quotient, exact_generator(Q)):
        return None
    eigs = [sorted(np.linalg.eigvals(q.to_float()).tolist(), key=lambda z: (-z.real, z.imag)) for q in quotient]
    eigs = [[e.real if e.imag == 0 else e for e in row] for row in eigs]
    proof = (
        "the part of the state that no mode's input reaches (the quotient by the smallest subspace containing every B_i and invariant under every A_i, computed exactly) "
        "is an autonomous jump system that is not mean-square stable (its second-moment generator's characteristic polynomial decided by the Routh-Hurwitz criterion, exact)"
    )
    return Obstruction(None, eigs, proof)
