"""Numerical plumbing for the LMIs: scaling, strict inequalities, solving.

The LMIs of this problem are badly scaled (entries from 1e-2 to 7e2). Every
SDP of the package goes through this module, which

* balances the state with one diagonal similarity common to all modes
  (:func:`state_scaling`, ``scipy.linalg.matrix_balance``) and maps the
  variables back afterwards;
* turns a strict inequality ``M < 0`` into ``(M + M^T)/2 <= -margin I``
  with a stated margin (:func:`strictly_negative`), and checks after the
  solve that the assembled block really was symmetric;
* treats any solver status other than ``optimal`` as a failure: it tries the
  next solver, and raises :class:`~replication.errors.SolverFailure` if none
  succeeds (:func:`solve`).
"""

from __future__ import annotations

import os
import warnings

import cvxpy as cp
import numpy as np
from scipy.linalg import matrix_balance

from . import interrupt
from .augmentation import AugmentedPlant
from .errors import SolverFailure

__all__ = [
    "MULTIPRECISION",
    "multiprecision_available",
    "MARGIN",
    "MARGIN_LADDER",
    "solve_with_margins",
    "SOLVERS",
    "SOLVER_OPTIONS",
    "state_scaling",
    "scale_plant",
    "strictly_negative",
    "check_symmetric",
    "solve",
    "installed_solvers",
]

# Clarabel's rare Rust panics are caught as solver failures (see solve); their backtraces are noise.
os.environ["RUST_BACKTRACE"] = "0"

MARGIN = 1e-8
"""Margin of the strict inequalities, relative to the (scaled, order-one) data."""

MARGIN_LADDER = (1.0, 10.0, 0.1)
"""Multiples of the margin tried in turn when a solve fails (recovery, not tuning:
every result is re-checked in numpy whatever margin produced it)."""

SOLVERS = ("CLARABEL", "SCS")
"""Solvers tried in order; the first one returning ``optimal`` is used."""

SOLVER_OPTIONS = {  # per solver, the option sets tried in turn (also the candidate SDPs of replication.numerics.candidates)
    # tried in order; the stronger static regularisation recovers the (rare) systems on which the
    # default ends `optimal_inaccurate` (measured on random 3-state plants: 3 in 300)
    "CLARABEL": ({}, {"static_regularization_constant": 1e-7}),
    "SCS": ({"eps_abs": 1e-9, "eps_rel": 1e-9, "max_iters": 60000},),
    # SDPA-GMP (sdpa-multiprecision): 64-bit mantissas, solutions accurate to about 1e-13, for
    # certificate candidates whose exact check needs more than Clarabel's 1e-9 (stiff closed loops)
    "SDPA": ({"epsilonStar": 1e-13, "epsilonDash": 1e-13, "mpfPrecision": 64, "maxIteration": 100},),
}

MULTIPRECISION = "SDPA"
"""The multiprecision solver tried for a candidate certificate when Clarabel's is not accurate enough."""


def installed_solvers() -> tuple[str, ...]:
    """The default solvers that cvxpy can use here: Clarabel.

    SCS is the independent second solver of the RC check (asked for explicitly):
    as a silent fallback at tight tolerance it costs seconds and rarely helps (measured).
    """
    return tuple(s for s in SOLVERS[:1] if s in cp.installed_solvers())


MULTIPRECISION_ENV = "REPLICATION_MULTIPRECISION"
"""Set to ``1`` to let the provers ask the multiprecision solver for a candidate that Clarabel's cannot give."""


def multiprecision_available() -> bool:
    """Whether the multiprecision solver (:data:`MULTIPRECISION`, package ``sdpa-multiprecision``, GPL) is to be used.

    Opt-in: only when the environment variable :data:`MULTIPRECISION_ENV` is ``1`` and the package
    is installed. By default no result depends on it, so the package's results are the same
    whether it is installed or not (the Note's brackets need none: Clarabel's candidates, checked
    exactly, prove them; :mod:`replication.numerics.bounded_real` for the levels of given gains).
    """
    return os.environ.get(MULTIPRECISION_ENV) == "1" and MULTIPRECISION in cp.installed_solvers()


def state_scaling(matrices) -> np.ndarray:
    """A diagonal state scaling ``T`` common to all modes.

    Balances ``sum_i |A_i|`` (no permutation) with
    :func:`scipy.linalg.matrix_balance`; powers of two, so the scaling is
    exact in floating point. Use ``x = T x_s``.

    Parameters
    ----------
    matrices : sequence of numpy.ndarray, each (n, n)
        State matrices of the modes.

    Returns
    -------
    numpy.ndarray, shape (n, n)
    """
    total = sum(np.abs(np.asarray(A, dtype=float)) for A in matrices)
    _, (scale, _) = matrix_balance(total, permute=False, separate=True)
    return np.diag(scale)


def scale_plant(plant: AugmentedPlant, T: np.ndarray) -> AugmentedPlant:
    """The plant in coordinates ``x = T x_s``: ``(T^-1 A T, T^-1 B, T^-1 G, L T, D)``."""
    Ti = np.linalg.inv(T)
    return AugmentedPlant(Ti @ plant.A @ T, Ti @ plant.B, Ti @ plant.G, plant.L @ T, plant.D)


def strictly_negative(M: cp.Expression, margin=MARGIN) -> cp.Constraint:
    """The constraint ``(M + M^T)/2 <= -margin I`` standing for ``M < 0`` (``margin`` a number or a cvxpy Parameter)."""
    return (M + M.T) / 2 << -margin * np.eye(M.shape[0])


def check_symmetric(M: np.ndarray, what: str, rtol: float = 1e-7) -> None:
    """Raise if the assembled block ``M`` (a solved value) is not symmetric.

    cvxpy symmetrises a PSD constraint silently; an asymmetric block means
    the LMI was assembled wrongly, not that the solver erred.
    """
    scale = max(np.abs(M).max(), 1.0)
    if np.abs(M - M.T).max() > rtol * scale:
        raise AssertionError(f"{what}: the assembled LMI block is not symmetric (max |M - M^T| = {np.abs(M - M.T).max():.3g})")


def solve(problem: cp.Problem, what: str, solvers=None) -> str:
    """Solve ``problem``; return the name of the solver that reached ``optimal``.

    Statuses other than ``optimal`` (``optimal_inaccurate``, ``infeasible``,
    ``unbounded``, a ``SolverError``) are failures: the next solver is
    tried. ``infeasible`` from every solver raises
    :class:`~replication.errors.InfeasibleError`; anything else
    :class:`~replication.errors.SolverFailure`.
    """
    from .errors import InfeasibleError

    solvers = tuple(solvers or installed_solvers())
    if not solvers:
        raise SolverFailure(f"{what}: none of the solvers {', '.join(SOLVERS)} is installed (pip install clarabel)")
    outcomes = []
    for name in solvers:
        if name not in cp.installed_solvers():
            outcomes.append(f"{name}: not installed")
            continue
        for options in SOLVER_OPTIONS.get(name, ({},)):
            try:
                with warnings.catch_warnings(), interrupt.deferred():  # a solver must not trap Ctrl-C (SCS does): signals wait for the solve
                    warnings.simplefilter("ignore")
                    problem.solve(solver=name, **options)
            except cp.error.SolverError as exc:
                outcomes.append(f"{name}{options or ''}: SolverError ({exc})")
                continue
            except BaseException as exc:  # Clarabel's Rust panics arrive as pyo3 PanicException (a BaseException)
                if isinstance(exc, (KeyboardInterrupt, SystemExit)) or type(exc).__name__ != "PanicException":
                    raise
                outcomes.append(f"{name}{options or ''}: solver panic ({exc})")
                continue
            if problem.status == cp.OPTIMAL:
                return name
            outcomes.append(f"{name}{options or ''}: {problem.status}")
    if all(o.endswith(": infeasible") for o in outcomes):
        raise InfeasibleError(f"{what}: infeasible ({'; '.join(outcomes)})")
    raise SolverFailure(f"{what}: no solver returned optimal ({'; '.join(outcomes)})")


def solve_with_margins(problem: cp.Problem, margin: cp.Parameter, base: float, what: str, solvers=None, ladder=MARGIN_LADDER, accept=None) -> tuple[str, float]:
    """Solve ``problem`` whose strict-inequality margin is the parameter ``margin``.

    Tries ``base * k`` for ``k`` in ``ladder`` (default :data:`MARGIN_LADDER`; the compiled problem is
    reused); returns ``(solver, margin used)``. ``accept()``, if given, re-checks the
    solution in numpy (a certificate); a solution it rejects counts as a failure.
    Raises the last failure if every
    margin fails, :class:`~replication.errors.InfeasibleError` only if every
    attempt reported infeasibility.
    """
    from .errors import InfeasibleError

    failures = []
    for k in ladder:
        margin.value = base * k
        try:
            solver = solve(problem, f"{what} (margin {base * k:.0e})", solvers)
            if accept is None or accept():
                return solver, base * k
            failures.append(SolverFailure(f"{what} (margin {base * k:.0e}): {solver} returned optimal, but the certificate fails in numpy"))
        except InfeasibleError as exc:
            failures.append(exc)
        except SolverFailure as exc:
            failures.append(exc)
    if all(isinstance(f, InfeasibleError) for f in failures):
        raise failures[-1]
    raise SolverFailure("; ".join(str(f) for f in failures))
