"""Lower proofs where no Farkas certificate exists: a performance output wholly in the cross term.

When the performance output of a one-mode problem lies in the range of its control weight,
``z = C x + D u`` with ``C = D M`` (for example ``z = D (M x + u)``), the change of variables
``u = v - M x`` leaves ``z = D v``: no state is weighted,
``C~ = (I - D R^-1 D^T) C = 0`` with ``R = D^T D``. The optimum then depends only on the
unstable modes of ``A0 = A - B R^-1 D^T C``: the stable modes need no control and cost nothing.
The (Y, W) LMIs become degenerate. Every Farkas certificate must vanish on the stable invariant
subspace of ``A0``, a subspace whose basis is irrational in general, so no certificate in
rational numbers exists, at any level, however accurate the solver (the kernel of ``Z^11`` would
have to be exactly ``A0``-invariant).

The proof here projects the LMI onto the unstable modes instead. Let the rows of ``P`` be left
eigenvectors of ``A0`` for its unstable eigenvalues (``P A0 = Lambda P``). If ``Y > 0, W`` satisfy
the LMI at ``gamma``, then ``Y' = P Y P^H > 0`` satisfies
``Lambda Y' + Y' Lambda^H < H(gamma)``, with ``H(gamma) = P B R^-1 B^T P^H - P G G^T P^H / gamma^2``
(congruence by ``P``, then the square in ``W P^H`` completed). ``-Lambda`` is Hurwitz, so
``Y' < Y_gamma``, where ``Y_gamma`` solves ``Lambda Y + Y Lambda^H = H(gamma)``
(``(Y_gamma)_kl = H_kl / (lambda_k + conj(lambda_l))``). Hence a vector ``u`` with
``u^H Y_gamma u < 0`` proves that no level ``<= gamma`` is achievable. The eigenvalues, the left
eigenvectors and every product are enclosed in ball arithmetic (Arb, through python-flint, at
:data:`PRECISION` bits), so the sign is proven, not estimated; the data are taken exactly as
stored. The optimum is ``gamma*^2 = lambda_max(Y_B^-1 Y_G)`` (:func:`antistable_level`), with
``Y_B`` and ``Y_G`` the two Lyapunov terms of ``Y_gamma = Y_B - Y_G / gamma^2``.

Example
-------
>>> import numpy as np
>>> A, B, G = np.array([[1.0, 0.0], [0.0, -1.0]]), np.array([[1.0], [1.0]]), np.array([[1.0], [0.0]])
>>> C, D = np.zeros((1, 2)), np.array([[1.0]])
>>> round(antistable_level((A, B, G, C, D)), 9)  # x' = x + u + w, z = u: the infimum of k / (k - 1)
1.0
>>> antistable_lower_proof((A, B, G, C, D), 0.999) is not None, antistable_lower_proof((A, B, G, C, D), 1.001)
(True, None)
"""

from __future__ import annotations

from typing import NamedTuple

import flint
import numpy as np

from .exact import exact

__all__ = [
    "PRECISION",
    "ANTISTABLE_PROOF",
    "FREQUENCY_PROOF",
    "cross_term_only",
    "exact_a0",
    "antistable_level",
    "antistable_lower_proof",
    "antistable_gains",
    "peak_frequencies",
    "frequency_lower_proof",
]

PRECISION = 212
"""Bits of the ball arithmetic (Arb) of :func:`antistable_lower_proof` (about 64 decimal digits)."""

ANTISTABLE_PROOF = (
    "projection of the (Y, W) synthesis LMIs onto the unstable left eigenvectors of A - B R^-1 D^T C "
    "(the output lies wholly in the cross term): the Lyapunov solution of the projected inequality is not positive "
    "definite, checked in ball arithmetic (Arb) on the exact data"
)


def cross_term_only(mode) -> bool:
    """Whether the performance output lies wholly in the range of ``D``: ``(I - D R^-1 D^T) C = 0`` exactly, and no feedthrough.

    Parameters
    ----------
    mode : tuple
        ``(A, B, G, C, D[, F])`` numpy arrays (floats taken exactly).

    Returns
    -------
    bool
        ``True`` when ``C~ = C - D R^-1 D^T C`` vanishes in exact rational arithmetic and ``F`` is
        absent or zero.

    Example
    -------
    >>> import numpy as np
    >>> D = np.array([[1.0], [0.0]])
    >>> cross_term_only((np.eye(2), np.ones((2, 1)), np.ones((2, 1)), D @ np.array([[1.0, 2.0]]), D))
    True
    """
    if len(mode) > 5 and mode[5] is not None and np.any(mode[5]):
        return False
    C, D = exact(mode[3]), exact(mode[4])
    R = D.T @ D
    if R.m.det() == 0:
        return False
    return (C - D @ (R.inv() @ (D.T @ C))).is_zero()


def exact_a0(mode):
    """``A0 = A - B R^-1 D^T C`` and ``R^-1`` exactly (:class:`~replication.numerics.exact.Exact`)."""
    A, B, C, D = (exact(mode[k]) for k in (0, 1, 3, 4))
    Ri = (D.T @ D).inv()
    return A - B @ (Ri @ (D.T @ C)), Ri


def _acb(M) -> flint.acb_mat:
    m = M.m
    return flint.acb_mat([[flint.acb(flint.arb(m[i, j])) for j in range(m.ncols())] for i in range(m.nrows())])


class _Projection(NamedTuple):
    """A cross-term-only mode projected onto the unstable modes of ``A0``, in floating point (a guide for the proofs)."""

    Ri: np.ndarray  # R^-1
    M: np.ndarray  # R^-1 D^T C
    P: np.ndarray  # left eigenvectors of the unstable eigenvalues of A0, as rows
    YB: np.ndarray  # Y_gamma = YB - YG / gamma^2, Hermitian, in the unstable eigen-coordinates
    YG: np.ndarray
    level: float | None  # sqrt(lambda_max(YB^-1 YG)); 0.0 if A0 is Hurwitz, None if undefined


def _projection(mode) -> _Projection:
    """:class:`_Projection` of ``mode``: the eigen-decomposition of ``A0`` and the two Lyapunov terms, computed once."""
    A0, Ri = exact_a0(mode)
    A0, Ri = A0.to_float(), Ri.to_float()
    B, G, C, D = (np.asarray(mode[k], dtype=float) for k in (1, 2, 3, 4))
    lam, V = np.linalg.eig(A0)
    up = lam.real > 0
    lam_u, P = lam[up], np.linalg.inv(V)[up]
    den = lam_u[:, None] + lam_u.conj()[None, :]
    PB, PG = P @ B, P @ G
    YB, YG = (PB @ Ri @ PB.conj().T) / den, (PG @ PG.conj().T) / den
    level = None
    if not np.any(np.abs(lam.real) <= 1e-12 * max(1.0, np.max(np.abs(lam)))):
        level = 0.0
        if lam_u.size:
            try:
                top = float(np.max(np.linalg.eigvals(np.linalg.solve(YB, YG)).real))
                level = float(np.sqrt(top)) if top > 0 else 0.0
            except np.linalg.LinAlgError:
                level = None
    return _Projection(Ri, Ri @ D.T @ C, P, YB, YG, level)


def antistable_gains(mode, gamma: float):
    """Candidate gains achieving ``gamma`` above the optimum of a cross-term-only one-mode problem, with their Lyapunov matrices.

    The projected Riccati solution at a level ``gamma_1`` between the optimum and ``gamma``,
    ``X = P^H Y_gamma1^-1 P`` (zero on the stable modes), gives the gain ``K = -R^-1 (B^T X + D^T C)``;
    with it the bounded real lemma at ``gamma`` holds with ``X + delta X_s``, where ``X_s`` solves
    ``A~^T X_s + X_s A~ = -I`` for the closed loop under the worst disturbance,
    ``A~ = A + B K + G G^T X / gamma^2``, and ``delta`` is small. Candidates only: the caller checks
    each exactly (:func:`~replication.numerics.certificates.upper_proof`). Close to the optimum the
    gain grows like ``1 / (gamma / gamma* - 1)`` (the optimum is not attained) and the window of
    ``delta`` closes: measured, about ``5e-5`` above the optimum on a lightly damped example.

    Parameters
    ----------
    mode : tuple
        ``(A, B, G, C, D)`` with :func:`cross_term_only` true.
    gamma : float
        The level to achieve.

    Returns
    -------
    list of (K, X)
        ``K`` (m, n) and ``X`` (n, n) arrays, for ``delta`` from ``1e-2`` down to ``1e-14`` (relative to
        ``|X| / |X_s|``, in half decades); empty when ``gamma`` is not above the estimated optimum.

    Example
    -------
    >>> import numpy as np
    >>> A, B, G = np.array([[1.0, 0.0], [0.0, -1.0]]), np.array([[1.0], [1.0]]), np.array([[1.0], [0.0]])
    >>> K, X = antistable_gains((A, B, G, np.zeros((1, 2)), np.array([[1.0]])), 1.5)[0]
    >>> bool(np.all(np.linalg.eigvals(A + B @ K).real < 0))
    True
    """
    from scipy.linalg import solve_continuous_lyapunov

    p = _projection(mode)
    if p.level is None or not gamma > p.level > 0:
        return []
    A = np.asarray(mode[0], dtype=float)
    B, G = np.asarray(mode[1], dtype=float), np.asarray(mode[2], dtype=float)
    g1 = float(np.sqrt(p.level * gamma))
    Xu = np.linalg.inv(p.YB - p.YG / g1**2)
    X = (p.P.conj().T @ Xu @ p.P).real
    X = (X + X.T) / 2
    K = -(p.M + p.Ri @ B.T @ X)
    At = A + B @ K + G @ G.T @ X / gamma**2
    try:
        Xs = solve_continuous_lyapunov(At.T, -np.eye(A.shape[0]))
    except (np.linalg.LinAlgError, ValueError):
        return []
    scale = max(np.linalg.norm(X, 2), 1e-300) / max(np.linalg.norm(Xs, 2), 1e-300)
    return [(K, X + 10.0**-e * scale * (Xs + Xs.T) / 2) for e in np.arange(2.0, 14.5, 0.5)]


def antistable_level(mode) -> float | None:
    """The optimal level of a cross-term-only one-mode problem, in floating point: ``sqrt(lambda_max(Y_B^-1 Y_G))``.

    Parameters
    ----------
    mode : tuple
        ``(A, B, G, C, D)`` with :func:`cross_term_only` true.

    Returns
    -------
    float or None
        The estimate (an estimate only: it guides where :func:`antistable_lower_proof` is tried);
        ``0.0`` when ``A0`` is Hurwitz, ``None`` when ``A0`` has an eigenvalue on the imaginary axis
        or ``Y_B`` is singular (an unstable mode that the input cannot reach).
    """
    return _projection(mode).level


def antistable_lower_proof(mode, gamma: float) -> tuple[float, str] | None:
    """Prove that the (Y, W) synthesis LMIs of a cross-term-only one-mode problem are infeasible at ``gamma``.

    Parameters
    ----------
    mode : tuple
        ``(A, B, G, C, D)`` numpy arrays with :func:`cross_term_only` true (not checked here).
    gamma : float
        The level (taken exactly).

    Returns
    -------
    (float, str) or None
        ``(margin, method)``: ``margin = -u^H Y_gamma u / |u|^2`` (the midpoint of its enclosure,
        positive) and a description; ``None`` if the enclosure does not prove the sign (no claim
        either way), if ``A0`` has no unstable eigenvalue or one that the enclosures cannot
        separate from the imaginary axis.
    """
    A0, Ri = exact_a0(mode)
    B, G = exact(mode[1]), exact(mode[2])
    old = flint.ctx.prec
    flint.ctx.prec = PRECISION
    try:
        try:
            lam, L = _acb(A0).eig(left=True)
        except ValueError:  # eigenvalues not isolated at this precision
            return None
        unstable = [k for k, z in enumerate(lam) if z.real > 0]
        if not unstable or any(not (z.real > 0 or z.real < 0) for z in lam):
            return None
        r, n = len(unstable), A0.shape[0]
        P = flint.acb_mat([[L[k, j] for j in range(n)] for k in unstable])
        PB, PG = P * _acb(B), P * _acb(G)
        g2 = flint.arb(exact(np.array([[gamma]])).m[0, 0]) ** 2
        H = PB * _acb(Ri) * PB.conjugate().transpose() - PG * PG.conjugate().transpose() / g2
        Y = flint.acb_mat([[H[k, m] / (lam[unstable[k]] + lam[unstable[m]].conjugate()) for m in range(r)] for k in range(r)])
        Yf = np.array([[complex(Y[k, m].mid()) for m in range(r)] for k in range(r)])
        w, U = np.linalg.eigh((Yf + Yf.conj().T) / 2)
        if w[0] >= 0:
            return None
        u = flint.acb_mat([[flint.acb(float(v.real), float(v.imag))] for v in U[:, 0]])
        q = (u.conjugate().transpose() * Y * u)[0, 0].real
        if not q < 0:
            return None
        size = float(np.sum(np.abs(U[:, 0]) ** 2))
        return float(-q.mid()) / size, f"projection onto the {r} unstable mode{'s' if r > 1 else ''} of A0 (ball arithmetic, {PRECISION} bits)"
    finally:
        flint.ctx.prec = old


FREQUENCY_PROOF = (
    "the frequency response exceeds the level at one frequency, ||C (j w I - A)^-1 G + F|| > gamma, "
    "checked in ball arithmetic (Arb) on the exact closed loop (no X > 0 satisfies the strict bounded real lemma there)"
)


def peak_frequencies(A, G, C, F, gamma: float) -> list[float]:
    """Frequencies (rad/s) where the closed loop's gain is near its peak, to try :func:`frequency_lower_proof` at.

    The imaginary eigenvalues of the Hamiltonian at ``gamma`` are the frequencies where a singular
    value of ``T(j w)`` equals ``gamma`` (Bruinsma and Steinbuch); the midpoints between them, and
    the frequencies of the lightly damped poles, are where it exceeds it. A guide only.

    Parameters
    ----------
    A, G, C, F : arrays
        The closed loop ``(A + B K, G, C + D K, F)`` of one mode (``F`` may be ``None``).
    gamma : float

    Returns
    -------
    list of float
        Non-negative frequencies, the most promising first.
    """
    A, G, C = (np.asarray(M, dtype=float) for M in (A, G, C))
    F = np.zeros((C.shape[0], G.shape[1])) if F is None else np.asarray(F, dtype=float)
    n = A.shape[0]
    Rg = gamma**2 * np.eye(G.shape[1]) - F.T @ F
    out = [0.0] + sorted({abs(float(z.imag)) for z in np.linalg.eigvals(A)})
    try:
        Ri = np.linalg.inv(Rg)
        Ah = A + G @ Ri @ F.T @ C
        H = np.block([[Ah, G @ Ri @ G.T], [-C.T @ (np.eye(C.shape[0]) + F @ Ri @ F.T) @ C, -Ah.T]])
        lam = np.linalg.eigvals(H)
        scale = max(1.0, float(np.max(np.abs(lam)))) if n else 1.0
        w = sorted(abs(float(z.imag)) for z in lam if abs(z.real) <= 1e-8 * scale)
        mids = [(a + b) / 2 for a, b in zip(w, w[1:]) if b > a]
        out = mids + w + out
    except np.linalg.LinAlgError:
        pass
    seen, unique = set(), []
    for w in out:
        key = round(w, 12)
        if key not in seen:
            seen.add(key)
            unique.append(w)
    return unique


def frequency_lower_proof(mode, gain, gamma: float, omega: float) -> float | None:
    """Prove that the closed loop's gain at ``omega`` exceeds ``gamma``: then no level ``<= gamma`` satisfies Eq. (4).

    A strict bounded real lemma with ``X > 0`` implies ``||T(j w)|| < gamma`` at every frequency
    (the KYP lemma), so one frequency where ``||T(j w) v|| > gamma ||v||`` for one vector ``v``
    proves the level ``gamma`` infeasible. ``T(j w) = (C + D K) (j w I - A - B K)^-1 G + F`` is
    enclosed in ball arithmetic (Arb) on the exact data and gain; ``v`` is the top right singular
    vector in floating point (a guide: the inequality is checked on the enclosure).

    Parameters
    ----------
    mode : tuple
        ``(A, B, G, C, D[, F])`` numpy arrays of one mode (floats taken exactly).
    gain : (m, n) array
        ``K`` (``u = K x``).
    gamma : float
    omega : float
        rad/s.

    Returns
    -------
    float or None
        ``||T v|| / (gamma ||v||) - 1`` (rounded, positive) if proven, else ``None``.

    Example
    -------
    >>> import numpy as np
    >>> mode = (np.array([[-1.0]]), np.array([[1.0]]), np.array([[1.0]]), np.array([[2.0]]), np.array([[0.0]]))
    >>> frequency_lower_proof(mode, [[0.0]], 1.99, 0.0) is not None, frequency_lower_proof(mode, [[0.0]], 2.0, 0.0)
    (True, None)
    """
    A, B, G, C, D = (np.asarray(M, dtype=float) for M in mode[:5])
    F = mode[5] if len(mode) > 5 and mode[5] is not None and np.any(mode[5]) else None
    K = np.asarray(gain, dtype=float)
    n = A.shape[0]
    Tf = (C + D @ K) @ np.linalg.solve(1j * omega * np.eye(n) - (A + B @ K), G) + (0 if F is None else np.asarray(F, dtype=float))
    _, _, Vh = np.linalg.svd(np.atleast_2d(Tf))
    v = Vh[0].conj()
    Ke = exact(K)
    Acl, Ccl = exact(A) + exact(B) @ Ke, exact(C) + exact(D) @ Ke
    old = flint.ctx.prec
    flint.ctx.prec = PRECISION
    try:
        jw = flint.acb(0, flint.arb(exact(np.array([[omega]])).m[0, 0]))
        Ae = _acb(Acl)
        Mjw = flint.acb_mat([[(jw if i == j else 0) - Ae[i, j] for j in range(n)] for i in range(n)])
        try:
            X = Mjw.solve(_acb(exact(G)))
        except ZeroDivisionError:  # j w an eigenvalue, or not separated from one
            return None
        T = _acb(Ccl) * X
        if F is not None:
            T = T + _acb(exact(F))
        ve = flint.acb_mat([[flint.acb(float(x.real), float(x.imag))] for x in v])
        Tv = T * ve
        num = sum((Tv[i, 0].real ** 2 + Tv[i, 0].imag ** 2 for i in range(Tv.nrows())), flint.arb(0))
        den = sum((ve[i, 0].real ** 2 + ve[i, 0].imag ** 2 for i in range(ve.nrows())), flint.arb(0))
        g2 = flint.arb(exact(np.array([[gamma]])).m[0, 0]) ** 2
        if not num - g2 * den > 0:
            return None
        return float((num / den).sqrt().mid()) / gamma - 1
    finally:
        flint.ctx.prec = old
