"""Newton's method on the coupled Riccati equations of a Markov-jump system.

For modes ``i = 1..N`` with rate matrix ``Q = [q_ij]`` the coupled algebraic
Riccati equations are

.. math::

    \\mathcal R_i(X) = A_i^T X_i + X_i A_i + \\sum_j q_{ij} X_j + P_i + X_i S_i X_i = 0,

with ``S_i`` symmetric and ``P_i >= 0``:

* H-infinity synthesis (state feedback, ``D_i^T C_i = 0``):
  ``S_i = gamma^-2 G_i G_i^T - B_i R_i^-1 B_i^T``, ``P_i = C_i^T C_i``;
* the bounded real lemma of a closed loop (Eq. (4) as an equation):
  ``S_i = gamma^-2 G_i G_i^T``, ``A_i`` the closed-loop matrices;
* the linear-quadratic regulator: ``S_i = -B_i R_i^-1 B_i^T``.

A solution is *stabilizing* when the jump system with ``F_i = A_i + S_i X_i``
is mean-square stable. Newton's method (Kleinman's form) solves at each step
the coupled Lyapunov equations

.. math::

    F_i^T X_i^+ + X_i^+ F_i + \\sum_j q_{ij} X_j^+ = X_i S_i X_i - P_i,

one dense linear system of ``N n^2`` unknowns (:func:`coupled_lyapunov`). It
converges quadratically from a stabilizing start; :func:`continuation` walks
the level ``gamma`` down from an achievable one with warm starts and adaptive
steps. Convergence is declared by the residual only, and a solution is
returned only if it is stabilizing and positive semidefinite. A step that does
not converge is a failure to compute, never a statement that a level is not
achievable: no function here proves a lower bound (see
:mod:`replication.numerics.certificates`).

No SDP solver is involved.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import NamedTuple

import numpy as np
from scipy.linalg import solve_continuous_are
from scipy.linalg.lapack import dgees, dtrsyl

from ..markov import mean_square_stability_matrix

__all__ = [
    "mean_square_abscissa",
    "coupled_lyapunov",
    "coupled_residual",
    "NewtonResult",
    "newton",
    "stabilizing_lqr",
    "Continuation",
    "continuation",
]

RTOL = 1e-11
"""Relative residual at which Newton's method has converged."""

MAX_STEPS = 60
"""Newton steps before giving up (quadratic convergence needs a handful)."""

STALL_RTOL = 1e-9
"""Relative residual below which an iteration that stalls (at the floor of rounding of an ill-conditioned
equation: measured 1e-11 to 4e-11 on jump systems with an absorbing mode) is taken as converged. Its
solution is a candidate like any other: every proof built on it is checked exactly."""

POLISH = 3
"""Extra steps after convergence while the residual still decreases (down to the rounding floor)."""

SWEEP_PROGRESS = (0.01, 20)
"""The Lyapunov-type iteration of :func:`stabilizing_lqr` gives up when its mean-square abscissa has
not fallen by this fraction (1 %) in this many sweeps: it converges to a limit, and on the corpus's
problems that are not stabilizable the limit is positive (measured: a plateau from the tenth sweep
on, then 100 to 200 sweeps of the same). Giving up proves nothing: the (Y, W) LMIs decide then."""

WARM_RESIDUAL = 1e-3
"""A run whose first step has a relative residual below this started near a solution (a warm start
from a neighbouring level): Newton's method then converges quadratically, and two steps in a row
(from the third on) that do not halve the best residual end it as stalled (:data:`STALL_RTOL`) or
failed. Other runs get :data:`PATIENCE` steps first: from afar, the residual may rise before it
falls. Measured on the Note's problems and the corpus: a failing warm start took 9 steps, most of
the steps of the walks near the optimum."""

PATIENCE = 8
"""Steps of a run that did not start warm before a stall ends it (:data:`WARM_RESIDUAL`)."""


def mean_square_abscissa(F: Sequence[np.ndarray], Q: np.ndarray) -> float:
    """Largest real part of the second-moment generator of ``dx = F_theta x dt``.

    ``blkdiag(kron(I, F_i) + kron(F_i, I)) + kron(Q^T, I)``: the jump system is
    mean-square stable iff this is negative.

    Parameters
    ----------
    F : sequence of (n, n) arrays
        Mode matrices.
    Q : (N, N) array
        Rate matrix, 1/s.

    Returns
    -------
    float
        1/s.

    Example
    -------
    >>> import numpy as np
    >>> mean_square_abscissa([-np.eye(2)], np.zeros((1, 1)))
    -2.0
    """
    if len(F) == 1:  # one mode: the eigenvalues of the generator are lambda_i + lambda_j + q_11
        return float(2.0 * np.max(np.linalg.eigvals(np.asarray(F[0], dtype=float)).real) + float(np.asarray(Q, dtype=float).reshape(-1)[0]))
    return float(np.max(np.linalg.eigvals(mean_square_stability_matrix(F, Q)).real))


def _ignore(*_):
    return None


def bartels_stewart(a: np.ndarray, q: np.ndarray) -> np.ndarray:
    """``X`` with ``a X + X a^T = q`` (real ``(n, n)`` arrays): scipy's ``solve_continuous_lyapunov``, without its overhead.

    The same LAPACK calls in the same order as scipy 1.17's: the real Schur form ``a = U R U^T``
    (``dgees``, after its own workspace query), ``dtrsyl`` on ``U^T q U``, and the back
    transformation, so the result is the same to the last bit (``tests/test_numerics.py`` checks
    it). Scipy's input validation, batching wrapper and warning (an eigenvalue pair summing to
    about zero: Newton's residual test decides anyway) are left out: on the small matrices of
    Newton's method they cost several times the solve.

    Example
    -------
    >>> import numpy as np
    >>> np.allclose(bartels_stewart(-np.eye(2), -2 * np.eye(2)), np.eye(2))
    True
    """
    lwork = dgees(_ignore, a, lwork=-1)[-2][0].real.astype(np.int_)
    r, _, _, _, u, _, info = dgees(_ignore, a, lwork=lwork, overwrite_a=0, sort_t=0)
    if info > 0:
        raise np.linalg.LinAlgError("Schur form not found")
    y, scale, info = dtrsyl(r, r, u.T.dot(q.dot(u)), tranb="T")
    y *= scale
    return u.dot(y).dot(u.T)


def coupled_lyapunov(F: Sequence[np.ndarray], Q: np.ndarray, rhs: Sequence[np.ndarray]) -> list[np.ndarray]:
    """Solve ``F_i^T X_i + X_i F_i + sum_j q_ij X_j = rhs_i`` for every mode, in one linear solve.

    Parameters
    ----------
    F : sequence of (n, n) arrays
    Q : (N, N) array
        Rate matrix (any real matrix: the equations are linear in ``X``).
    rhs : sequence of (n, n) symmetric arrays

    Returns
    -------
    list of (n, n) arrays
        Symmetrised solutions.

    Raises
    ------
    numpy.linalg.LinAlgError
        If the coupled Lyapunov operator is singular, or a coefficient is not finite.

    Example
    -------
    >>> import numpy as np
    >>> X = coupled_lyapunov([-np.eye(2)], np.zeros((1, 1)), [-2 * np.eye(2)])
    >>> np.allclose(X[0], np.eye(2))
    True
    """
    F, rhs = np.asarray(F, dtype=float), np.asarray(rhs, dtype=float)  # stacks (N, n, n)
    N, n = F.shape[0], F.shape[1]
    Qa = np.asarray(Q, dtype=float)
    if not (np.isfinite(F).all() and np.isfinite(rhs).all()):
        raise np.linalg.LinAlgError("coupled Lyapunov equations with a non-finite coefficient")
    if N == 1:  # one mode: Bartels-Stewart, (F + q/2 I)^T X + X (F + q/2 I) = rhs
        Ft = F[0] + (Qa[0, 0] / 2) * np.eye(n)
        X = bartels_stewart(Ft.T, rhs[0])
        if not np.isfinite(X).all():
            raise np.linalg.LinAlgError("singular Lyapunov operator")
        return [(X + X.T) / 2]
    M = mean_square_stability_matrix(F, Qa).T  # the coupled Lyapunov operator (column-major vec)
    x = np.linalg.solve(M, rhs.transpose(0, 2, 1).reshape(-1))
    X = x.reshape(N, n, n).transpose(0, 2, 1)
    return list((X + X.transpose(0, 2, 1)) / 2)


def coupled_residual(A, S, P, Q, X) -> tuple[list[np.ndarray], float]:
    """Residuals ``R_i(X)`` of the coupled Riccati equations and their relative size.

    The relative size is ``max_i |R_i|_max / max(|A_i^T X_i|, |P_i|, |X_i S_i X_i|, 1e-300)``.
    """
    A, S, P, X = (np.asarray(v, dtype=float) for v in (A, S, P, X))  # stacks (N, n, n)
    AX = A.transpose(0, 2, 1) @ X
    XSX = X @ S @ X
    res = AX + AX.transpose(0, 2, 1) + np.einsum("ij,jkl->ikl", np.asarray(Q, dtype=float), X) + P + XSX
    scale = max(float(np.abs(AX).max()), float(np.abs(P).max()), float(np.abs(XSX).max()), 1e-300)
    return list(res), float(np.abs(res).max()) / scale


class NewtonResult(NamedTuple):
    """Outcome of :func:`newton`.

    Attributes
    ----------
    X : list of (n, n) arrays or None
        The stabilizing, positive semidefinite solution; ``None`` if not found.
    steps : int
    residual : float
        Relative residual at the last step.
    abscissa : float
        Mean-square abscissa of ``A_i + S_i X_i`` at the solution (1/s), ``nan`` if none.
    reason : str
        Why no solution was returned (empty on success).
    """

    X: list | None
    steps: int
    residual: float
    abscissa: float
    reason: str


def newton(A, S, P, Q, X0, rtol: float = RTOL, max_steps: int = MAX_STEPS) -> NewtonResult:
    """Newton's method on the coupled Riccati equations from ``X0``.

    Parameters
    ----------
    A, S, P : sequences of (n, n) arrays
        Per mode: state matrix, quadratic term (symmetric), constant term (symmetric).
    Q : (N, N) array
        Rate matrix, 1/s.
    X0 : sequence of (n, n) arrays
        Start; convergence is guaranteed from a stabilizing start close enough to the solution
        (for the regulator equation, from any stabilizing one).
    rtol : float
        Relative residual (:func:`coupled_residual`) declaring convergence.
    max_steps : int

    Returns
    -------
    NewtonResult
        ``X`` is set only if the residual converged, the solution is stabilizing (mean-square
        abscissa of ``A_i + S_i X_i`` negative) and every ``X_i`` is positive semidefinite to
        rounding.

    Example
    -------
    >>> import numpy as np
    >>> r = newton([np.zeros((1, 1))], [-np.eye(1)], [np.eye(1)], np.zeros((1, 1)), [np.eye(1)])
    >>> round(float(r.X[0][0, 0]), 12)   # X^2 = 1
    1.0
    """
    Qa = np.asarray(Q, dtype=float)
    A, S, P = (np.asarray(v, dtype=float) for v in (A, S, P))  # stacks (N, n, n)
    X = [np.asarray(x, dtype=float) for x in X0]

    def step(X):
        Xs = np.asarray(X)
        with np.errstate(all="ignore"):
            Xn = coupled_lyapunov(A + S @ Xs, Qa, Xs @ S @ Xs - P)
        if not np.isfinite(Xn).all():
            raise FloatingPointError("non-finite iterate")
        return Xn, coupled_residual(A, S, P, Qa, Xn)[1]

    best, residual, X_best, warm, stalled = np.inf, np.inf, None, False, 0
    try:
        for steps in range(1, max_steps + 1):
            X, residual = step(X)
            if residual <= rtol:
                break
            warm = warm or (steps == 1 and residual < WARM_RESIDUAL)
            stalled = stalled + 1 if residual > 0.5 * best else 0  # steps in a row that did not halve the best residual
            if (stalled >= 2 and steps >= 3) if warm else (stalled and steps > PATIENCE):
                if best > max(rtol, STALL_RTOL):
                    return NewtonResult(None, steps, residual, float("nan"), f"no convergence (residual {residual:.1e})")
                X, residual = X_best, best  # stalled at the floor of rounding, below STALL_RTOL
                break
            if residual < best:
                best, X_best = residual, X
        else:
            return NewtonResult(None, max_steps, residual, float("nan"), f"no convergence in {max_steps} steps (residual {residual:.1e})")
        for _ in range(POLISH):  # quadratic convergence: polish down to the rounding floor
            Xp, rp = step(X)
            if not rp < residual:
                break
            X, residual, steps = Xp, rp, steps + 1
    except np.linalg.LinAlgError:
        return NewtonResult(None, steps, residual, float("nan"), "singular coupled Lyapunov operator")
    except FloatingPointError as exc:
        return NewtonResult(None, steps, residual, float("nan"), str(exc))
    abscissa = mean_square_abscissa([A[i] + S[i] @ X[i] for i in range(len(A))], Qa)
    if not abscissa < 0:
        return NewtonResult(None, steps, residual, abscissa, f"not stabilizing (mean-square abscissa {abscissa:.3g})")
    worst = min(float(np.min(np.linalg.eigvalsh(x))) / max(np.abs(x).max(), 1e-300) for x in X)
    if worst < -1e-9:
        return NewtonResult(None, steps, residual, abscissa, f"indefinite solution (relative eigenvalue {worst:.2g})")
    return NewtonResult(X, steps, residual, abscissa, "")


def stabilizing_lqr(A, B, R, P, Q, sweeps: int = 200, rtol: float = RTOL) -> NewtonResult:
    """Stabilizing solution of the coupled regulator equations (``S_i = -B_i R_i^-1 B_i^T``).

    A mean-square stabilizing start is found by the Lyapunov-type iteration of Gajic and
    Borno (each mode's own Riccati equation for ``A_i + q_ii/2 I`` with the other modes'
    ``q_ij X_j`` added to the cost; its gains are mean-square stabilizing once it is close),
    then Newton's method converges quadratically.

    Parameters
    ----------
    A, B, R, P : sequences of arrays
        Per mode: ``(n, n)``, ``(n, m)``, ``(m, m)`` positive definite, ``(n, n)`` cost.
    Q : (N, N) array
        Rate matrix, 1/s.
    sweeps : int
        Iterations of the Lyapunov-type iteration before giving up.
    rtol : float
        Residual declaring Newton's convergence (:func:`newton`).

    Returns
    -------
    NewtonResult
        ``X`` is ``None`` (with the reason) if no mean-square stabilizing gain was found.
    """
    Qa = np.asarray(Q, dtype=float)
    N, n = len(A), A[0].shape[0]
    S = [-B[i] @ np.linalg.solve(R[i], B[i].T) for i in range(N)]
    X = [np.zeros((n, n)) for _ in range(N)]
    best, since = np.inf, 0  # the lowest abscissa so far, and the sweeps since it last fell by SWEEP_PROGRESS
    for sweep in range(sweeps):
        new = []
        for i in range(N):
            cost = P[i] + sum(Qa[i, j] * X[j] for j in range(N) if j != i)
            cost = (cost + cost.T) / 2 + 1e-9 * max(np.abs(cost).max(), 1.0) * np.eye(n)  # detectable
            try:
                new.append(solve_continuous_are(A[i] + (Qa[i, i] / 2) * np.eye(n), B[i], cost, R[i]))
            except (np.linalg.LinAlgError, ValueError) as exc:
                return NewtonResult(None, sweep, float("nan"), float("nan"), f"mode {i + 1}: regulator Riccati equation has no stabilizing solution ({exc})")
        X = new
        abscissa = mean_square_abscissa([A[i] + S[i] @ X[i] for i in range(N)], Qa)
        if abscissa < 0:
            return newton(A, S, P, Qa, X, rtol=rtol)
        if not np.isfinite(best) or abscissa < best - SWEEP_PROGRESS[0] * abs(best):
            best, since = abscissa, 0
        else:
            since += 1
            if since >= SWEEP_PROGRESS[1]:
                return NewtonResult(None, sweep + 1, float("nan"), float("nan"), f"no mean-square stabilizing gain: the mean-square abscissa stopped falling at {best:.3g} after {sweep + 1} sweeps")
    return NewtonResult(None, sweeps, float("nan"), float("nan"), f"no mean-square stabilizing gain after {sweeps} sweeps")


class Continuation(NamedTuple):
    """Outcome of :func:`continuation`.

    Attributes
    ----------
    gamma : float
        The smallest level reached (a solution exists there).
    X : list of arrays
        The stabilizing solution at ``gamma``.
    start : float
        The first level at which a solution was found.
    solves : int
        Newton runs.
    """

    gamma: float
    X: list
    start: float
    solves: int


def continuation(solve: Callable[[float, list], NewtonResult], X_inf: list, gamma0: float, rtol: float = 1e-7, floor: float = 0.0, step: float = 0.5) -> Continuation | None:
    """Walk the level down from an achievable one while Newton's method converges.

    Parameters
    ----------
    solve : callable
        ``solve(gamma, X_start) -> NewtonResult`` at level ``gamma``.
    X_inf : list of arrays
        Solution of the limit ``gamma = inf`` (start of the first solve).
    gamma0 : float
        First level tried; doubled until a solve succeeds (at most 60 times).
    rtol : float
        The walk stops when a relative step of ``rtol`` fails from the last success.
    floor : float
        A known lower limit of the walk (0 if none).
    step : float
        The first relative step ``h`` (at most 1/2).

    Returns
    -------
    Continuation or None
        ``None`` if no level up to ``gamma0 * 2^60`` could be solved.

    Notes
    -----
    Steps are ratios ``gamma_next / gamma = 1 - h``; ``h`` doubles after a success (at most
    1/2) and halves after a failure, with the warm start always the last success. A failure is
    never taken to mean that the level is not achievable: the walk only ends where Newton's
    method, warm-started, stops converging. Where the level really ends is proven by a
    certificate, not here.
    """
    gamma, solves, X = float(gamma0), 0, None
    for _ in range(61):
        r = solve(gamma, X_inf)
        solves += 1
        if r.X is not None:
            X = r.X
            break
        gamma *= 2.0
    if X is None:
        return None
    start, h = gamma, min(step, 0.5)
    while h > rtol:
        trial = gamma * (1.0 - h)
        if trial <= floor:
            h /= 2.0
            continue
        r = solve(trial, X)
        solves += 1
        if r.X is not None:
            gamma, X = trial, r.X
            h = min(2.0 * h, 0.5)
        else:
            h /= 2.0
    return Continuation(gamma, X, start, solves)
