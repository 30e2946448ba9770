"""Candidates for the certificates: the SDPs that find them (cvxpy, Clarabel).

A candidate proves nothing; :mod:`replication.numerics.certificates` checks it
exactly. Each SDP is posed in coordinates ``x = T x_s`` in which the solution
is well conditioned (:func:`preconditioner`), and returns its variables in
those coordinates, where the exact check is done too.
"""

from __future__ import annotations

import functools
from collections.abc import Sequence
from typing import NamedTuple

import cvxpy as cp
import numpy as np

from .. import interrupt
from ..errors import InfeasibleError, SolverFailure
from ..sdp import SOLVER_OPTIONS, solve
from .certificates import Family, blocks_of, dual_blocks, exact_modes, lmi_terms, offsets, per_level, reduced, scale_modes, w_free_basis

__all__ = [
    "preconditioner",
    "farkas_candidate",
    "yw_candidate",
    "centered_farkas",
    "farkas_dual",
    "FARKAS_FORMS",
    "CENTER_MIN_MARGIN",
    "dual_maps",
    "DualMaps",
    "farkas_direct",
    "svec",
    "smat",
    "svec_basis",
    "svec_pairs",
]


def preconditioner(X: Sequence[np.ndarray]) -> np.ndarray:
    """Coordinates ``x = T x_s`` in which ``mean(X_i)`` is the identity: ``T = L^-T``, ``mean X = L L^T``.

    Parameters
    ----------
    X : sequence of (n, n) symmetric positive semidefinite arrays
        For instance the Riccati solutions near the level. A ridge of ``1e-12`` of the largest
        entry keeps a semidefinite mean factorable.

    Returns
    -------
    numpy.ndarray, shape (n, n)

    Raises
    ------
    numpy.linalg.LinAlgError
        If the mean is not positive definite even with the ridge.
    """
    Xm = sum(X) / len(X)
    Xm = (Xm + Xm.T) / 2
    Xm = Xm + 1e-12 * max(np.abs(Xm).max(), 1e-300) * np.eye(Xm.shape[0])
    return np.linalg.inv(np.linalg.cholesky(Xm).T)


def _layout(modes, family: Family, gamma: float, T: np.ndarray | None):
    """The modes at the level in coordinates ``T`` (:func:`per_level`), and per mode the row offsets of its dual variable and the basis of its ``W`` null space (``None`` unless :func:`reduced`)."""
    n = modes[0][0].shape[0]
    data = per_level(scale_modes(modes, T), float(gamma))
    exact_data = exact_modes(modes, T) if family.w is not None else None
    offs, bases = [], []
    for i, (_, _, G, C, *_) in enumerate(data):
        k = len(family.couplings[i])
        offs.append(offsets(n, G.shape[1], C.shape[0], k))
        bases.append(w_free_basis(exact_data[i], k).to_float() if reduced(family, i) else None)
    return data, offs, bases


def _farkas_cvxpy(modes, family: Family, gamma: float, T: np.ndarray | None = None, solvers=None) -> list[np.ndarray] | None:
    """:func:`farkas_candidate` posed through cvxpy, for a solver other than Clarabel (the opt-in multiprecision one): same arguments and result."""
    n = modes[0][0].shape[0]
    data, offs, bases = _layout(modes, family, gamma, T)
    Zs, blocks = [], []
    for i, (o, N) in enumerate(zip(offs, bases)):
        if N is not None:  # Z_i = N Z~_i N^T on the null space of the W columns: M_W = 0 by construction
            Zt = cp.Variable((N.shape[1], N.shape[1]), symmetric=True, name=f"Z_{i + 1}")
            Z = N @ Zt @ N.T
        else:
            Zt = Z = cp.Variable((o[-1], o[-1]), symmetric=True, name=f"Z_{i + 1}")
        Zs.append(Zt)
        blocks.append(blocks_of(Z, o))
    MY, MW, c = lmi_terms(data, family, 1.0, blocks, cp.trace)
    t = cp.Variable(name="t")
    constraints = [Z >> 0 for Z in Zs] + [sum(cp.trace(Z) for Z in Zs) == 1, c >= t]
    constraints += [(M + M.T) / 2 >> t * np.eye(n) for M in MY]
    shared = [w for w in sorted(set(family.w or ())) if family.w.count(w) > 1]
    constraints += [MW[k] == 0 for k, w in enumerate(sorted(set(family.w or ()))) if w in shared]
    problem = cp.Problem(cp.Maximize(t), constraints)
    try:
        solve(problem, f"Farkas certificate at gamma = {gamma:.8g}", solvers)
    except InfeasibleError as exc:  # Z with only its w block is always feasible: a solver fault
        raise SolverFailure(str(exc)) from None
    if t.value is None or not t.value > 0:
        return None
    return [(Z.value + Z.value.T) / 2 for Z in Zs]


def yw_candidate(modes, family: Family, gamma: float, T: np.ndarray | None = None) -> tuple[list, list | None] | None:
    """A point of the (Y, W) LMIs at level ``gamma`` with the largest margin: ``(Y, W)``, or ``None``.

    Maximises ``t <= 1`` with ``F_i <= -t I`` and ``Y_k >= t I`` in the coordinates
    ``x = T x_s`` (:func:`~replication.numerics.certificates.yw_blocks`), posed directly in
    Clarabel's conic form (:func:`~replication.numerics.center.yw_affine`); returns the variables
    in those coordinates if ``t > 0``. Nothing is proven until
    :func:`~replication.numerics.certificates.yw_proof` has checked them.

    Raises
    ------
    SolverFailure
        If the solver does not return an optimal solution.
    """
    import clarabel
    from scipy import sparse

    from .center import yw_affine

    n, m = modes[0][0].shape[0], modes[0][1].shape[1]
    data = per_level(scale_modes(modes, T), float(gamma))
    F0, Fk, _, unpack = yw_affine(data, family, n, m)
    K = len(Fk)
    rows, b, cones = [np.append(np.zeros(K), 1.0)], [1.0], [clarabel.NonnegativeConeT(1)]  # 1 - t >= 0
    for j, F0_j in enumerate(F0):  # F0_j + sum_k x_k Fk_kj - t I >= 0
        d = F0_j.shape[0]
        coeff = np.array([svec((Fk[k][j] + Fk[k][j].T) / 2) for k in range(K)])  # (K, d(d+1)/2)
        rows += list(np.hstack([-coeff.T, svec(np.eye(d))[:, None]]))
        b += list(svec((F0_j + F0_j.T) / 2))
        cones.append(clarabel.PSDTriangleConeT(d))
    q = np.zeros(K + 1)
    q[-1] = -1.0
    with interrupt.deferred():
        solution = _clarabel_solve(sparse.csc_matrix((K + 1, K + 1)), q, sparse.csc_matrix(np.array(rows)), np.array(b), cones, f"(Y, W) LMIs at gamma = {gamma:.8g}")
    x = np.array(solution.x)
    if not x[-1] > 0:
        return None
    Y, W = unpack(x[:-1])
    return [(y + y.T) / 2 for y in Y], W


CENTER_MIN_MARGIN = 1e-8
"""Smallest dual optimum ``t`` (:func:`farkas_dual`) of a candidate that is centered when it fails its exact
check: Clarabel's own accuracy (its default ``tol_gap_rel`` and ``tol_feas``). Below it the SDP does not
suggest infeasibility beyond its accuracy, and no centered candidate was found to pass (measured on the
corpus's hardest problems: 0 of 32, each 0.3-1 s); the Note's centered proof has ``t = 1.4e-6``. A guide
for the search only: every candidate is checked exactly."""

CENTER_MAX_VARIABLES = 300
"""Largest number of free entries of the dual blocks for which a candidate is centered: Newton's method forms a dense
Hessian of that size (measured: about 0.3 s at 210, the Note's stiff levels; over a minute at 2,000)."""


def centered_farkas(modes, family: Family, gamma: float, Z: Sequence[np.ndarray], T: np.ndarray | None = None) -> list[np.ndarray] | None:
    """A Farkas candidate moved from the boundary of the dual set to its center (:mod:`replication.numerics.center`).

    An SDP's dual point satisfies ``M_Y >= t I`` and ``c >= t`` to the solver's accuracy (about
    1e-8), which a lower bound close below an optimum does not exceed: its exact check then fails.
    In the eigenbasis of the point (``Z_i = U_i S_i U_i^T``) the analytic center of
    ``{S_i > 0, M_Y > 0, c > 0, sum tr Z_i = 1}`` (and ``M_W = 0`` for a ``W`` shared by several
    modes) is found by a phase I and Newton's method in double precision, where every constraint
    has a margin of its own size. Same representation as :func:`farkas_candidate` (coordinates
    ``T``); ``None`` if no strictly feasible point is found, or the blocks have more than
    :data:`CENTER_MAX_VARIABLES` free entries. Nothing is proven until
    :func:`~replication.numerics.certificates.lower_proof` has checked it.
    """
    from ..errors import SolverFailure
    from .center import barrier_center, feasible_point

    if sum(z.shape[0] * (z.shape[0] + 1) // 2 for z in Z) > CENTER_MAX_VARIABLES:
        return None
    maps = dual_maps(modes, family, gamma, T)
    # per mode, the coordinates y in the eigenbasis of Z_i: svec coordinates = Phi_i y
    Phi, U = [], []
    for Zi in Z:
        _, Ui = np.linalg.eigh((Zi + Zi.T) / 2)
        E = svec_basis(Zi.shape[0])
        Phi.append(svec(Ui @ E @ Ui.T).T)  # (K_i, K_i): column k is svec(U E_k U^T)
        U.append(Ui)
    K = sum(f.shape[1] for f in Phi)
    Big = np.zeros((maps.c.shape[0], K))  # svec coordinates of all modes = Big @ y
    r = c = 0
    for f in Phi:
        Big[r : r + f.shape[0], c : c + f.shape[1]] = f
        r, c = r + f.shape[0], c + f.shape[1]
    Fk = [[] for _ in range(K)]
    col = 0
    for i, Zi in enumerate(Z):  # S_i > 0 in its own coordinates: the eigenbasis is orthonormal, so S_i's coordinates are y
        Ei = svec_basis(Zi.shape[0])
        for k in range(Ei.shape[0]):
            for j, Zj in enumerate(Z):
                Fk[col + k].append(Ei[k] if j == i else np.zeros((Zj.shape[0],) * 2))
        col += Ei.shape[0]
    for M in maps.MY:
        coeff = np.tensordot(Big.T, M, axes=1)  # (K, n, n)
        for k in range(K):
            Fk[k].append(coeff[k])
    cc = Big.T @ maps.c
    for k in range(K):
        Fk[k].append(np.array([[cc[k]]]))
    E = np.vstack([maps.trace @ Big] + [(np.moveaxis(M, 0, -1).reshape(-1, M.shape[0]) @ Big) for M in maps.MW])
    F0 = [np.zeros_like(f) for f in Fk[0]]
    x0 = np.concatenate([svec(Ui.T @ Zi @ Ui) for Ui, Zi in zip(U, Z)])  # the point in its eigenbasis (diagonal)
    try:
        y = feasible_point(F0, Fk, x0, E)
        if y is None:
            return None
        y = barrier_center(F0, Fk, y, E)
    except (SolverFailure, np.linalg.LinAlgError):
        return None
    out, start = [], 0
    for Ui, Zi in zip(U, Z):
        k = Zi.shape[0] * (Zi.shape[0] + 1) // 2
        out.append(Ui @ smat(y[start : start + k], Zi.shape[0]) @ Ui.T)
        start += k
    return out


class _Stack(np.ndarray):
    """A stack of matrices (first axis) whose ``.T`` transposes each matrix: lets :func:`lmi_terms` evaluate all basis directions at once."""

    @property
    def T(self):
        return np.swapaxes(np.asarray(self), -1, -2).view(_Stack)


def _trace(M):
    return np.einsum("...ii->...", np.asarray(M))


def svec_pairs(d: int) -> list[tuple[int, int]]:
    """The entries of a symmetric ``d x d`` matrix in the order of Clarabel's PSD triangle cone (column-major upper triangle)."""
    return [(i, j) for j in range(d) for i in range(j + 1)]


def svec(M: np.ndarray) -> np.ndarray:
    """``M`` as Clarabel's PSD triangle cone holds it: the upper triangle by columns, off-diagonal entries times sqrt 2.

    Example
    -------
    >>> svec(np.array([[1.0, 2.0], [2.0, 3.0]])).round(6).tolist()
    [1.0, 2.828427, 3.0]
    """
    rows, cols, weights = _svec_index(M.shape[-1])
    return M[..., rows, cols] * weights


@functools.lru_cache(maxsize=64)
def _svec_index(d: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The rows, columns and weights (1 on the diagonal, sqrt 2 off it) of :func:`svec_pairs` as arrays (read-only)."""
    pairs = svec_pairs(d)
    out = (np.array([i for i, _ in pairs], dtype=np.intp), np.array([j for _, j in pairs], dtype=np.intp), np.array([1.0 if i == j else np.sqrt(2.0) for i, j in pairs]))
    for a in out:
        a.setflags(write=False)
    return out


def smat(v: np.ndarray, d: int) -> np.ndarray:
    """The inverse of :func:`svec`."""
    M = np.zeros((d, d))
    for value, (i, j) in zip(v, svec_pairs(d)):
        M[i, j] = M[j, i] = value if i == j else value / np.sqrt(2.0)
    return M


def svec_basis(d: int) -> np.ndarray:
    """``(d(d+1)/2, d, d)``: the symmetric matrices whose :func:`svec` are the unit vectors (orthonormal)."""
    pairs = svec_pairs(d)
    E = np.zeros((len(pairs), d, d))
    for k, (i, j) in enumerate(pairs):
        if i == j:
            E[k, i, i] = 1.0
        else:
            E[k, i, j] = E[k, j, i] = 2.0**-0.5
    return E


class DualMaps(NamedTuple):
    """The linear maps of the Farkas dual over the :func:`svec` coordinates of every mode's ``Z~_i`` (concatenated).

    Attributes
    ----------
    dims : list of int
        The size of each mode's ``Z~_i``.
    MY : list of (K, n, n) arrays
        The coefficients of each ``Y`` variable's ``M_Y`` (symmetrized).
    MW : list of (K, m, n) arrays
        The coefficients of each ``W`` shared by several modes (whose ``M_W = 0`` is a constraint).
    c : (K,) array
    trace : (K,) array
        The coefficients of ``sum_i tr Z~_i``.
    bases : list
        The null-space bases of the reduced modes (``None`` elsewhere).
    """

    dims: list
    MY: list
    MW: list
    c: np.ndarray
    trace: np.ndarray
    bases: list


def dual_maps(modes, family: Family, gamma: float, T: np.ndarray | None = None) -> DualMaps:
    """The Farkas dual's linear maps (:class:`DualMaps`), :func:`lmi_terms` evaluated on every basis direction at once."""
    data, offs, bases = _layout(modes, family, gamma, T)
    dims = [o[-1] if N is None else N.shape[1] for o, N in zip(offs, bases)]
    shared = [w for w in sorted(set(family.w or ())) if family.w.count(w) > 1]
    parts = {"MY": [], "MW": [], "c": [], "trace": []}
    for i in range(len(data)):
        E = svec_basis(dims[i])
        K = E.shape[0]
        full = E if bases[i] is None else bases[i] @ E @ bases[i].T
        blocks = []
        for j, o in enumerate(offs):
            Z = (full if j == i else np.zeros((K, o[-1], o[-1]))).view(_Stack)
            blocks.append(dual_blocks(lambda r, c, Z=Z, o=o: Z[:, o[r] : o[r + 1], o[c] : o[c + 1]], o))
        MY, MW, c = lmi_terms(data, family, 1.0, blocks, _trace)
        parts["MY"].append([np.asarray((M + np.swapaxes(M, -1, -2)) / 2) for M in MY])
        parts["MW"].append([np.asarray(MW[k]) for k, w in enumerate(sorted(set(family.w or ()))) if w in shared])
        parts["c"].append(np.asarray(c))
        parts["trace"].append(_trace(E))
    MY = [np.concatenate([p[k] for p in parts["MY"]]) for k in range(len(parts["MY"][0]))]
    MW = [np.concatenate([p[k] for p in parts["MW"]]) for k in range(len(parts["MW"][0]))]
    return DualMaps(dims, MY, MW, np.concatenate(parts["c"]), np.concatenate(parts["trace"]), bases)


RETRY_ITERATIONS = 25
"""Most iterations of the second attempt of :data:`CANDIDATE_SETTINGS` (Clarabel's default is 200). Measured: on the stiff
and similarity families of the validation every candidate of a second attempt that passed its exact check was found in
12-21 iterations (7 of them: without the second attempt stiff problem 11 is bracketed wider than rtol); on the corpus
none passed, and the 33 second attempts of more than 25 iterations (26-182) took 2.8 s of its 73 s (seed 274: more than
a second), and ended ``AlmostSolved`` or gave candidates that failed. A limit guides the search only: a solve stopped by it
is a failure, as any status but ``Solved``."""

CANDIDATE_SETTINGS = (*SOLVER_OPTIONS["CLARABEL"][:-1], {**SOLVER_OPTIONS["CLARABEL"][-1], "max_iter": RETRY_ITERATIONS})
"""Clarabel's settings tried in turn by the candidate SDPs of this module (each a dict of ``DefaultSettings`` attributes):
:mod:`replication.sdp`'s for Clarabel (its defaults, then the stronger regularisation), the last for at most :data:`RETRY_ITERATIONS`."""


def _clarabel_solve(P, q, A, b, cones, what: str):
    """Clarabel on a problem in its own form (each of :data:`CANDIDATE_SETTINGS`); the solution, or :class:`SolverFailure` unless its status is ``Solved``."""
    import clarabel

    outcomes = []
    for options in CANDIDATE_SETTINGS:
        settings = clarabel.DefaultSettings()
        settings.verbose = False
        for key, value in options.items():
            setattr(settings, key, value)
        try:
            solution = clarabel.DefaultSolver(P, q, A, b, cones, settings).solve()
        except BaseException as exc:  # Clarabel's Rust panics arrive as pyo3 PanicException (a BaseException)
            if isinstance(exc, (KeyboardInterrupt, SystemExit)) or type(exc).__name__ != "PanicException":
                raise
            outcomes.append(f"solver panic ({exc})")
            continue
        if solution.status == clarabel.SolverStatus.Solved:
            return solution
        outcomes.append(str(solution.status))
    raise SolverFailure(f"{what}: Clarabel returned no optimal solution ({'; '.join(outcomes)})")


def farkas_candidate(modes, family: Family, gamma: float, T: np.ndarray | None = None, solvers=None) -> list[np.ndarray] | None:
    """A candidate Farkas certificate of the (Y, W) LMIs at level ``gamma``: the dual SDP.

    Maximises ``t`` subject to ``Z_i >= 0``, ``sum tr Z_i = 1``, ``M_W = 0``, ``M_Y >= t I``
    and ``c >= t`` (:func:`~replication.numerics.certificates.lmi_terms`) in the coordinates
    ``x = T x_s``. ``t > 0`` suggests that ``gamma`` is not achievable; nothing is proven until
    :func:`~replication.numerics.certificates.lower_proof` has checked the candidate.

    Posed directly in Clarabel's conic form (:func:`dual_maps`: the maps evaluated on every basis
    direction at once), without cvxpy's canonicalization, which cost most of the time of a
    lower proof (measured: about 0.1-0.3 s of 0.15-0.4 s). ``solvers`` naming another solver
    (the opt-in multiprecision one) goes through cvxpy.

    Parameters
    ----------
    modes : sequence of ``(A, B, G, C, D[, F])`` arrays
        As the LMIs see them (for an analysis family, the closed loop).
    family : Family
    gamma : float
    T : (n, n) array, optional
    solvers : sequence of str, optional
        Default Clarabel.

    Returns
    -------
    list of arrays or None
        ``Z_i`` in the coordinates ``T`` (``Z~_i`` on the null space of its ``W`` columns where
        :func:`~replication.numerics.certificates.reduced`), or ``None`` if the optimal ``t`` is
        not positive.

    Raises
    ------
    SolverFailure
        If the solver does not return an optimal solution.
    """
    if solvers is not None and tuple(solvers) != ("CLARABEL",):
        return _farkas_cvxpy(modes, family, gamma, T, solvers)
    return farkas_dual(modes, family, gamma, T)[0]


def farkas_dual(modes, family: Family, gamma: float, T: np.ndarray | None = None, form: str = "direct") -> tuple[list[np.ndarray] | None, float]:
    """:func:`farkas_candidate`'s dual SDP in Clarabel: the candidate ``Z_i`` (or ``None``) and the dual optimum ``t``.

    ``form`` is how the SDP is given to Clarabel (:data:`FARKAS_FORMS`; by default the direct one, as
    :func:`farkas_candidate` states it):

    * ``"lagrangian"``: its Lagrange dual, whose variables are the LMIs' own: minimize ``lambda``
      subject to ``lambda I - (L_Y(Y) + L_W(W) + mu C0) >= 0`` on each mode's ``Z~_i``
      coordinates, ``Y_k >= 0``, ``mu >= 0`` and ``sum tr Y_k + mu = 1`` (``C0`` the constant
      terms of the LMIs). The candidate is the multiplier of its mode cones, which Clarabel
      returns with the solution, and ``t = lambda*`` by strong duality. The same cones with a
      tenth as many variables: about a fifth of the time (measured on corpus seed 122: 0.25 s
      against 1.3 s).
    * ``"direct"``: the SDP itself, its variables the ``svec`` of the ``Z~_i``. Slower, but its
      candidate is sometimes the one that passes where the other's is not (corpus seed 86: the
      Lagrangian form is only ``AlmostSolved`` at the two largest levels and its candidate fails
      at the third, where this one's passes).

    Raises
    ------
    SolverFailure
        Clarabel returned no optimal solution.
    ValueError
        ``form`` is not one of :data:`FARKAS_FORMS`.

    ``t`` measures how far the candidate is from the boundary of the dual set, relative to its
    normalization ``sum tr Z_i = 1``: :func:`~replication.mjls.provers.prove_lower` centers a
    candidate that fails its exact check only if ``t`` exceeds :data:`CENTER_MIN_MARGIN`.

    Example
    -------
    >>> import numpy as np
    >>> from replication.numerics.certificates import mode_dependent
    >>> mode = (np.array([[-1.0]]), np.array([[0.0]]), np.array([[1.0]]), np.array([[1.0], [0.0]]), np.array([[0.0], [1.0]]))
    >>> Z, t = farkas_dual([mode], mode_dependent(np.zeros((1, 1))), 0.5)   # |1/(s+1)| peaks at 1 > 0.5
    >>> Z is not None and t > 0
    True
    """
    if form not in FARKAS_FORMS:
        raise ValueError(f"form: {form!r} is not one of {FARKAS_FORMS}")
    maps = dual_maps(modes, family, gamma, T)
    return (_farkas_lagrangian if form == "lagrangian" else farkas_direct)(maps, modes[0][0].shape[0], gamma)


FARKAS_FORMS = ("lagrangian", "direct")
"""The two ways :func:`farkas_dual` poses the Farkas SDP to Clarabel, the faster first: the order in which the search
for any reachable level of an unstabilized system tries them (:func:`~replication.mjls.provers.prove_lower` near an
optimum tries :data:`~replication.mjls.provers.NEAR_FORMS`)."""


def _farkas_lagrangian(maps: DualMaps, n: int, gamma: float) -> tuple[list[np.ndarray] | None, float]:
    """:func:`farkas_dual` through the Lagrange dual of the Farkas SDP (``form="lagrangian"``)."""
    import clarabel
    from scipy import sparse

    K = maps.c.shape[0]
    ny, NY = n * (n + 1) // 2, len(maps.MY)
    wsizes = [M.shape[1] * M.shape[2] for M in maps.MW]
    ncol = NY * ny + sum(wsizes) + 2  # svec(Y_k), the shared W, mu, lambda
    mu, lam = ncol - 2, ncol - 1
    A = np.zeros((2 + K + NY * ny, ncol))  # rows: sum tr Y_k + mu = 1; mu >= 0; each mode's cone; each Y_k >= 0
    b = np.zeros(A.shape[0])
    A[0, : NY * ny] = np.tile(svec(np.eye(n)), NY)
    A[0, mu], b[0] = 1.0, 1.0
    A[1, mu] = -1.0
    for k, M in enumerate(maps.MY):  # lambda I - (L_Y(Y) + L_W(W) + mu C0) >= 0 in the svec coordinates of Z~
        A[2 : 2 + K, k * ny : (k + 1) * ny] = svec(M)
    col = NY * ny
    for M, size in zip(maps.MW, wsizes):
        A[2 : 2 + K, col : col + size] = M.reshape(K, -1)
        col += size
    A[2 : 2 + K, mu] = maps.c
    A[2 : 2 + K, lam] = -maps.trace
    A[2 + K :, : NY * ny] = -np.eye(NY * ny)
    cones = [clarabel.ZeroConeT(1), clarabel.NonnegativeConeT(1)] + [clarabel.PSDTriangleConeT(d) for d in maps.dims] + [clarabel.PSDTriangleConeT(n)] * NY
    q = np.zeros(ncol)
    q[lam] = 1.0
    with interrupt.deferred():
        solution = _clarabel_solve(sparse.csc_matrix((ncol, ncol)), q, sparse.csc_matrix(A), b, cones, f"Farkas certificate at gamma = {gamma:.8g}")
    z = np.array(solution.z)
    t = -float(z[0])  # the multiplier of the normalization: M_Y >= t I and c >= t
    return (_dual_blocks_of(z[2:], maps.dims) if t > 0 else None), t


def _dual_blocks_of(v: np.ndarray, dims) -> list[np.ndarray]:
    """The matrices ``Z~_i`` of sizes ``dims`` whose :func:`svec` are the consecutive parts of ``v``."""
    out, start = [], 0
    for d in dims:
        k = d * (d + 1) // 2
        out.append(smat(v[start : start + k], d))
        start += k
    return out


def farkas_direct(maps: DualMaps, n: int, gamma: float) -> tuple[list[np.ndarray] | None, float]:
    """A Farkas SDP posed as it is (:func:`farkas_dual`'s ``form="direct"``), for any dual maps: the blocks ``Z_i`` (or ``None``) and the optimum ``t``.

    Maximizes ``t`` subject to ``Z_i >= 0`` (their :func:`svec` the variables), ``sum tr Z_i = 1``,
    ``M_W = 0``, every ``M_Y - t I >= 0`` and ``c - t >= 0``, the maps given by ``maps`` (:class:`DualMaps`: of
    the (Y, W) LMIs, :func:`dual_maps`, or of the bounded real lemma, :func:`replication.numerics.bounded_real.dual_maps`).
    ``n`` is the size of each ``M_Y``; ``gamma`` is named in the error. Raises :class:`SolverFailure`
    unless Clarabel's status is ``Solved``.
    """
    import clarabel
    from scipy import sparse

    K = maps.c.shape[0]
    rows, b, cones = [], [], []
    zero = [np.append(maps.trace, 0.0)] + [np.append(M[:, r, s], 0.0) for M in maps.MW for r in range(M.shape[1]) for s in range(M.shape[2])]
    rows += zero
    b += [1.0] + [0.0] * (len(zero) - 1)
    cones.append(clarabel.ZeroConeT(len(zero)))
    rows.append(np.append(-maps.c, 1.0))  # c - t >= 0
    b.append(0.0)
    cones.append(clarabel.NonnegativeConeT(1))
    start = 0
    for d in maps.dims:  # Z~_i >= 0: its svec is the variables
        k = d * (d + 1) // 2
        block = np.zeros((k, K + 1))
        block[:, start : start + k] = -np.eye(k)
        rows += list(block)
        b += [0.0] * k
        cones.append(clarabel.PSDTriangleConeT(d))
        start += k
    eye = svec(np.eye(n))
    for M in maps.MY:  # M_Y - t I >= 0
        coeff = svec(M)  # (K, n(n+1)/2)
        block = np.hstack([-coeff.T, eye[:, None]])
        rows += list(block)
        b += [0.0] * block.shape[0]
        cones.append(clarabel.PSDTriangleConeT(n))
    A = sparse.csc_matrix(np.array(rows))
    q = np.zeros(K + 1)
    q[-1] = -1.0
    P = sparse.csc_matrix((K + 1, K + 1))
    with interrupt.deferred():
        solution = _clarabel_solve(P, q, A, np.array(b), cones, f"Farkas certificate at gamma = {gamma:.8g}")
    x = np.array(solution.x)
    return (_dual_blocks_of(x, maps.dims) if x[-1] > 0 else None), float(x[-1])
