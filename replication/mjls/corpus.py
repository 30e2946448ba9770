"""A seeded corpus of random jump systems, and the record of the engine on each.

The engine is validated beyond the Note on random but well-posed problems:
``N`` 1-4 modes, ``n`` 2-6 states, ``m`` 1-3 inputs, ``q`` 1-3 disturbances,
control weight ``rho`` 0.1-10, rates 0.1-5 (some pairs of modes not
connected), ``B`` shared by the modes in about a third of them, and a cross
term ``D^T C != 0`` in about a fifth. Each problem is a pure function of its
seed (:func:`random_system`), so the corpus is the same on every machine.

:func:`evaluate` runs :func:`~replication.mjls.synthesize` and classifies the
outcome: ``solved`` (optimum bracketed to ``rtol``, gains designed, their
level certified and consistent with the bracket), ``bracketed`` (the same, but
the proven bracket, returned as proven, is wider than ``rtol``),
``infeasible`` (a proof that no mode-dependent linear state feedback stabilizes the
system, or only that none reaches a stated, very large level: :data:`CLAIMS`), ``failed`` (the
engine raised: no number reported) or ``wrong`` (a bracket that the designed
gains contradict: their certified level below the proven lower bound, or above
the level they were designed for).

A family of stiff and badly scaled problems, each with a truth known independently:

* :func:`similarity_system`: a corpus problem in the coordinates ``x = T x~``, ``T`` a permuted
  diagonal of powers of two from ``2^-20`` to ``2^20`` (about ``1e-6 .. 1e6``). Scaling by powers
  of two is exact in floating point, so the transformed problem is *exactly* similar to the
  untransformed one, whose optimum it has: the untransformed problem's proven bracket is the truth.
* :func:`stiff_system`: modes with poles from ``-1e4`` to ``-1e-3`` and a slow unstable one
  (``+1e-3 .. +1e-1``), made of identical modes (any ``Q``; the truth is the one-mode optimum) or
  of decoupled ones (``Q = 0``: the truth is the largest one-mode optimum) or, for ``N = 1``, one
  mode; one-mode optima from the independent Riccati bisection
  (:mod:`replication.validation.reference`).
* :func:`special_problems`: a zero optimum (``z = x + u``), a performance output wholly in the
  cross term (``z = D (M x + u)``, so ``C - D (D^T D)^-1 D^T C = 0``), and
  :func:`feedthrough_problem` (``z = C x + D u + F w`` with ``D^T F = 0``, for the planned
  ``JumpSystem(..., F=...)``).
"""

from __future__ import annotations

import time
import warnings

import numpy as np

from ..errors import InfeasibleError, SolverFailure
from ..numerics.certificates import LowerProof
from .bracket import WideBracketWarning
from .synthesis import lmi6_estimate, synthesize
from .system import JumpSystem

__all__ = [
    "OUTCOMES",
    "CLAIMS",
    "infeasibility_claim",
    "RATE_QUANTUM",
    "generator",
    "random_system",
    "evaluate",
    "similarity",
    "similarity_system",
    "stiff_modes",
    "stiff_system",
    "special_problems",
    "feedthrough_problem",
]

OUTCOMES = ("solved", "bracketed", "infeasible", "failed", "wrong")
"""The outcomes of a problem (:func:`evaluate`), in the order they are counted."""


def random_system(seed: int) -> JumpSystem:
    """The corpus problem of ``seed`` (deterministic: numpy's PCG64 seeded by ``seed``).

    Example
    -------
    >>> random_system(3)
    JumpSystem(N=4, n=2, m=1, q=1, p=2)
    """
    rng = np.random.default_rng(seed)
    N = int(rng.integers(1, 5))
    n = int(rng.integers(2, 7))
    m = int(rng.integers(1, 4))
    q = int(rng.integers(1, 4))
    px = int(rng.integers(1, n + 1))
    rho = float(10 ** rng.uniform(-1, 1))
    shared_B = rng.random() < 0.3
    cross = rng.random() < 0.2
    A = [rng.normal(size=(n, n)) for _ in range(N)]
    B0 = rng.normal(size=(n, m))
    B = [B0] * N if shared_B else [rng.normal(size=(n, m)) for _ in range(N)]
    G = [rng.normal(size=(n, q)) for _ in range(N)]
    C = [np.vstack([rng.normal(size=(px, n)), np.zeros((m, n))]) for _ in range(N)]
    if cross:
        C = [c + np.vstack([np.zeros((px, n)), rng.normal(size=(m, n))]) for c in C]
    D = [np.vstack([np.zeros((px, m)), rho * np.eye(m)])] * N
    if N == 1:
        Q = np.zeros((1, 1))
    else:
        Q = generator(rng.uniform(0.1, 5.0, size=(N, N)) * (rng.random((N, N)) < 0.7))
    return JumpSystem(A, B, G, C, D, Q)


RATE_QUANTUM = 2.0**-40
"""The corpus's rates are multiples of this (1/s): a row of rates up to 2^12 then sums exactly in
floating point, so ``q_ii = -sum_j q_ij`` is exact and no :class:`~replication.mjls.system.RateCorrection` is needed."""


def generator(rates: np.ndarray) -> np.ndarray:
    """A rate matrix from the off-diagonal ``rates`` (the diagonal ignored), each rounded to a multiple of :data:`RATE_QUANTUM`, whose rows sum to zero exactly.

    Parameters
    ----------
    rates : (N, N) array
        Nonnegative rates, 1/s, below 2^12.

    Returns
    -------
    numpy.ndarray, shape (N, N)

    Example
    -------
    >>> Q = generator(np.array([[0.0, 0.1], [0.2, 0.0]]))
    >>> bool(Q[0].sum() == 0 and Q[1].sum() == 0)
    True
    """
    Q = np.round(np.asarray(rates, dtype=float) / RATE_QUANTUM) * RATE_QUANTUM
    np.fill_diagonal(Q, 0.0)
    np.fill_diagonal(Q, -Q.sum(axis=1))
    return Q


def evaluate(seed: int, rtol: float = 1e-4) -> dict:
    """Run :func:`~replication.mjls.synthesize` on corpus problem ``seed``; a JSON-ready record.

    Returns
    -------
    dict
        ``seed``, the sizes ``N, n, m, q``, ``outcome`` (``solved``, ``bracketed``, ``infeasible``,
        ``failed``, ``wrong``), ``seconds``; for a result also ``gamma``, ``gamma_lower``, ``width``,
        ``gains_level`` and its ``gains_width``, ``lmi6`` (the Theorem's SDP estimate relative to
        ``gamma``, or why it failed), ``upper`` and ``lower`` (how the proofs were found); for a
        failure the ``error``, and for ``infeasible`` the ``claim`` (:func:`infeasibility_claim`).
    """
    system = random_system(seed)
    record = {"seed": seed, "N": system.N, "n": system.n, "m": system.m, "q": system.q}
    start = time.perf_counter()
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", WideBracketWarning)  # the width is recorded
            s = synthesize(system, rtol=rtol)
    except InfeasibleError as exc:
        record.update(outcome="infeasible", claim=infeasibility_claim(exc), error=str(exc)[:300])
    except SolverFailure as exc:
        record.update(outcome="failed", error=str(exc)[:300])
    else:
        lev = s.gains_level
        wrong = lev.value < s.gamma_lower or lev.lower > s.gamma_design
        record.update(
            outcome="wrong" if wrong else ("solved" if s.width <= rtol else "bracketed"),
            gamma=s.gamma,
            gamma_lower=s.gamma_lower,
            width=s.width,
            gains_level=lev.value,
            gains_width=lev.width,
            upper=s.upper_proof.method,
            lower=s.lower_proof.method,
        )
    record["seconds"] = time.perf_counter() - start
    if record["outcome"] in ("solved", "bracketed", "wrong"):  # the Theorem's SDP, timed apart: an estimate held against the bracket
        start = time.perf_counter()
        lmi6 = lmi6_estimate(system)
        record.update(lmi6=lmi6 / record["gamma"] - 1 if isinstance(lmi6, float) else lmi6, lmi6_seconds=time.perf_counter() - start)
    return record


CLAIMS = ("not stabilizable", "no level in reach")
"""What an ``infeasible`` outcome proves (:func:`infeasibility_claim`)."""


def infeasibility_claim(exc: InfeasibleError) -> str:
    """``"not stabilizable"`` (no mode-dependent linear state feedback stabilizes the system: an exact
    obstruction or the Farkas certificate of the stabilization LMIs) or ``"no level in reach"`` (a
    Farkas certificate at a stated, very large level only), from the proof the error carries."""
    return CLAIMS[1] if isinstance(getattr(exc, "proof", None), LowerProof) else CLAIMS[0]


SIMILARITY_EXPONENTS = (-20, 20)
"""``T``'s diagonal: powers of two from ``2^-20`` (9.5e-7) to ``2^20`` (1.05e6)."""


def similarity(seed: int, n: int) -> np.ndarray:
    """The diagonal of ``T`` for problem ``seed``: ``2^k`` with ``k`` from -20 to 20 evenly (rounded), permuted by the seed."""
    rng = np.random.default_rng(10_000 + seed)
    k = np.round(np.linspace(*SIMILARITY_EXPONENTS, n)).astype(int)
    return np.ldexp(1.0, rng.permutation(k))


def similarity_system(seed: int) -> tuple[JumpSystem, JumpSystem]:
    """``(untransformed, transformed)``: corpus problem ``seed`` and the same in ``x = T x~`` (exact, see the module docstring).

    ``A~ = T^-1 A T``, ``B~ = T^-1 B``, ``G~ = T^-1 G``, ``C~ = C T``; ``D`` and ``Q`` unchanged.

    Example
    -------
    >>> base, scaled = similarity_system(3)
    >>> bool(np.abs(scaled.A[0]).max() > 1e10 * np.abs(base.A[0]).max())
    True
    """
    base = random_system(seed)
    t = similarity(seed, base.n)
    return base, JumpSystem([A * t[None, :] / t[:, None] for A in base.A], [B / t[:, None] for B in base.B], [G / t[:, None] for G in base.G], [C * t[None, :] for C in base.C], list(base.D), base.Q)


STIFF_KINDS = ("one mode", "identical modes", "decoupled modes")


def stiff_modes(seed: int) -> tuple[list[tuple], np.ndarray, str]:
    """``(modes, Q, kind)`` of stiff problem ``seed``: ``modes`` a list of ``(A, B, G, C, D)``.

    ``A = V diag(poles) V^-1`` with ``V`` a random matrix of condition at most 10 and poles
    ``-10^u`` (``u`` uniform in [-3, 4]) except one slow unstable pole ``+10^u`` (``u`` in [-3, -1]);
    ``B, G, C`` normal, ``D = [0; rho I]``. ``kind`` (``seed % 3``) picks one mode, identical modes
    (``N`` 2-3, a random ``Q``) or two decoupled modes (``Q = 0``).
    """
    rng = np.random.default_rng(20_000 + seed)
    kind = STIFF_KINDS[seed % 3]
    n = int(rng.integers(3, 7))
    m = int(rng.integers(1, 3))
    q = int(rng.integers(1, 3))

    def one():
        while True:
            V = rng.normal(size=(n, n))
            if np.linalg.cond(V) <= 10:
                break
        poles = -(10.0 ** rng.uniform(-3, 4, size=n))
        poles[0] = 10.0 ** rng.uniform(-3, -1)
        A = V @ np.diag(poles) @ np.linalg.inv(V)
        px = int(rng.integers(1, n + 1))
        rho = float(10 ** rng.uniform(-1, 1))
        C = np.vstack([rng.normal(size=(px, n)), np.zeros((m, n))])
        D = np.vstack([np.zeros((px, m)), rho * np.eye(m)])
        return (A, rng.normal(size=(n, m)), rng.normal(size=(n, q)), C, D)

    if kind == "one mode":
        return [one()], np.zeros((1, 1)), kind
    if kind == "identical modes":
        N = int(rng.integers(2, 4))
        Q = generator(rng.uniform(0.1, 5.0, size=(N, N)))  # drawn before the mode, as it always was
        return [one()] * N, Q, kind
    first = one()
    second = one()
    # the second with the first's sizes of C and D (both are drawn from the same n, m; px may differ)
    if second[3].shape != first[3].shape:
        second = (second[0], second[1], second[2], first[3], first[4])
    return [first, second], np.zeros((2, 2)), kind


def stiff_system(seed: int) -> JumpSystem:
    """The stiff problem ``seed`` (:func:`stiff_modes`) as a :class:`JumpSystem`."""
    modes, Q, _ = stiff_modes(seed)
    return JumpSystem(*[[m[k] for m in modes] for k in range(5)], Q)


def special_problems() -> list[tuple[str, JumpSystem, tuple[float, float] | None]]:
    """``(name, system, truth)`` of the special weightings; ``truth`` an interval holding the optimum, or ``None`` (computed by the reference).

    * ``zero optimum``: ``z = x + u`` (``C = D = I``, ``B = I``) and ``A - I`` Hurwitz: ``u = -x`` gives ``z = 0``.
    * ``cross term only``: ``z = D (M x + u)``, ``A - B M`` with an unstable pole: a positive optimum (the reference's).
    * ``cross term only, zero optimum``: the same with ``A - B M`` Hurwitz: ``u = -M x`` gives ``z = 0``.
    """
    rng = np.random.default_rng(30_000)
    n = 3
    A0 = rng.normal(size=(n, n))
    A = A0 - (np.linalg.eigvals(A0).real.max() + 0.5) * np.eye(n) + 0.9 * np.eye(n)  # A - I Hurwitz (abscissa -0.6 + ...)
    out = [("zero optimum z = x + u", JumpSystem(A, np.eye(n), rng.normal(size=(n, 2)), np.eye(n), np.eye(n), [[0.0]]), (0.0, 0.0))]
    B = rng.normal(size=(n, 2))
    D = np.vstack([np.diag([1.0, 0.5]), np.zeros((1, 2))])
    M = rng.normal(size=(2, n))
    Au = rng.normal(size=(n, n))
    out.append(("cross term only", JumpSystem(Au, B, rng.normal(size=(n, 1)), D @ M, D, [[0.0]]), None))
    # A - B M Hurwitz: shift A by B M
    As = A - np.eye(n) + B @ M - 0.5 * np.eye(n)
    out.append(("cross term only, zero optimum", JumpSystem(As, B, rng.normal(size=(n, 1)), D @ M, D, [[0.0]]), (0.0, 0.0)))
    return out


def feedthrough_problem(seed: int) -> dict:
    """The matrices of a feedthrough problem ``z = C x + D u + F w`` with ``D^T F = 0`` (``JumpSystem(..., F=F)``, planned).

    ``z = [C1 x + F1 w; rho u]``: the feedthrough ``F1`` (norm 0.5) in the state rows only, so the
    one-mode optimum is the independent reference's (:mod:`replication.validation.reference`).
    """
    rng = np.random.default_rng(40_000 + seed)
    n, m, q, px = 3, 1, 2, 2
    F1 = rng.normal(size=(px, q))
    F1 *= 0.5 / np.linalg.norm(F1, 2)
    return {
        "A": rng.normal(size=(n, n)),
        "B": rng.normal(size=(n, m)),
        "G": rng.normal(size=(n, q)),
        "C": np.vstack([rng.normal(size=(px, n)), np.zeros((m, n))]),
        "D": np.vstack([np.zeros((px, m)), np.eye(m)]),
        "F": np.vstack([F1, np.zeros((m, q))]),
        "Q": [[0.0]],
    }
