"""LMI (6) compiled once: :class:`CompiledLMI6`, the route by which a sweep solves its optima.

LMI (6) is linear in ``(S_1, ..., S_N, eta)``: mode ``i``'s block is
``M_i = mat(Phi_i x + phi_i)`` with ``x = [vec S_1; ...; eta]``. The
coefficients are cvxpy Parameters (DPP), filled in numpy from
:func:`~replication.theorem.lmi6_blocks` for each point, so that one problem
per shape is compiled once per process and serves every point (the package
docstring, :mod:`replication.sweeps`). :class:`ColdProblem`,
:func:`lmi6_problem` and :func:`certified_solution` are shared with the other
parametrisations measured against this one (``benchmarks/sweep_routes.py``).
"""

from __future__ import annotations

from collections.abc import Sequence

import cvxpy as cp
import numpy as np
import scipy.sparse as sp

from ..augmentation import AugmentedPlant, control_weight
from ..errors import ConfigError, InfeasibleError, SolverFailure
from ..sdp import MARGIN, MARGIN_LADDER, check_symmetric, scale_plant, solve_with_margins, state_scaling, strictly_negative
from ..theorem import TheoremSolution, coupling_pairs, lmi6_blocks, solution_from_values

__all__ = ["FIRST_LADDER", "COMPILES", "as_plants", "coupling_rates", "ColdProblem", "lmi6_problem", "lmi6_certified", "certified_solution", "CompiledLMI6"]

FIRST_LADDER = MARGIN_LADDER + (100.0, 1000.0)
"""Margin multiples of a first pass (as in :func:`replication.theorem.solve_lmi6`)."""

COMPILES = {"compiled": 0}
"""cvxpy problems of :class:`CompiledLMI6` built and compiled in this process."""


def as_plants(plants) -> list[AugmentedPlant]:
    """``plants`` as :class:`~replication.augmentation.AugmentedPlant` of float arrays."""
    return [AugmentedPlant(*(np.asarray(m, dtype=float) for m in p)) for p in plants]


def coupling_rates(Q, coupled: bool) -> np.ndarray | None:
    """The rate matrix of a coupled problem (``None`` for an uncoupled one, which takes no ``Q``).

    Raises
    ------
    ConfigError
        Named ``Q``: given to an uncoupled problem, missing for a coupled one, or a negative rate.
    """
    if not coupled:
        if Q is not None:
            raise ConfigError("Q: this problem has no Markov coupling; pass Q=None")
        return None
    if Q is None:
        raise ConfigError("Q: the problem is coupled; pass the rate matrix")
    Qa = np.asarray(Q, dtype=float)
    if np.any(Qa - np.diag(np.diag(Qa)) < 0):
        raise ConfigError("Q: off-diagonal rates must be non-negative")
    return Qa


class ColdProblem(cp.Problem):
    """A cvxpy problem solved without warm start: the solver is set up afresh at every solve.

    cvxpy's default re-uses the Clarabel object of the previous solve (``update``);
    a cold start makes every point's numbers independent of the points solved before
    it (and so of the backend and the chunking). The compiled (DPP) parameter program
    is re-used either way.
    """

    def solve(self, *args, **kwargs):
        """:meth:`cvxpy.Problem.solve` with ``warm_start=False``."""
        kwargs["warm_start"] = False
        return super().solve(*args, **kwargs)

    def compile_now(self) -> None:
        """Compile the parameter program before the first real solve (every solve then takes the same path)."""
        self.get_problem_data(cp.CLARABEL)


def lmi6_problem(blocks, S, eta, margin, what: str) -> ColdProblem:
    """``maximise eta`` subject to ``(M_i + M_i^T)/2 <= -margin I``, ``S_i >= margin I``, ``eta >= 0``, compiled now.

    Parameters
    ----------
    blocks : list of cvxpy expressions
        Each mode's block ``M_i`` of LMI (6).
    S : list of cvxpy Variables
        ``S_i`` (the same object repeated for a common ``S``).
    eta : cvxpy Variable
        ``gamma^-2``.
    margin : cvxpy Parameter
        The strictness margin (:func:`replication.sdp.strictly_negative`).
    what : str
        Name in messages.

    Raises
    ------
    AssertionError
        If the problem is not DPP (it would be recompiled at every solve).
    """
    constraints = [strictly_negative(M, margin) for M in blocks]
    constraints += [Si >> margin * np.eye(Si.shape[0]) for Si in dict.fromkeys(S)]
    constraints.append(eta >= 0)
    problem = ColdProblem(cp.Maximize(eta), constraints)
    if not problem.is_dpp():
        raise AssertionError(f"{what}: the parametrised problem is not DPP; it would be recompiled at every solve")
    problem.compile_now()
    return problem


def lmi6_certified(coords, S_vals, Qa, level: float) -> bool:
    """The numpy certificate of a solution: every mode's LMI (6) at ``level`` negative definite, every ``S_i`` positive definite.

    Parameters
    ----------
    coords : list of AugmentedPlant
        The plants in the coordinates of ``S_vals``.
    S_vals : list of (n, n) arrays
    Qa : (N, N) array or None
        The rate matrix (``None``: uncoupled).
    level : float
        ``gamma``.
    """
    if not (np.isfinite(level) and level > 0):
        return False
    eigs = [float(np.max(np.linalg.eigvalsh(np.block(lmi6_blocks(p, S_vals[i], coupling_pairs(Qa, i, S_vals), 1.0 / level**2, 0.0 if Qa is None else Qa[i, i]))))) for i, p in enumerate(coords)]
    return max(eigs) < 0 and min(float(np.min(np.linalg.eigvalsh(S))) for S in S_vals) > 0


def certified_solution(problem: ColdProblem, eta, S, blocks, margin_param, margin: float, what: str, ladder, coords, Qa, Tc: np.ndarray) -> TheoremSolution:
    """Solve a compiled LMI (6) problem with the margin ladder, accepting a result only through :func:`lmi6_certified`.

    Parameters
    ----------
    problem : ColdProblem
        Of :func:`lmi6_problem`, its Parameters set for the point.
    eta, S, blocks, margin_param
        Its variables, blocks and margin Parameter.
    margin : float
        The first margin (:func:`replication.sdp.solve_with_margins`).
    what : str
        Name in messages.
    ladder : tuple of float
        Margin multiples.
    coords : list of AugmentedPlant
        The point's plants in the problem's coordinates ``x = Tc x_s``.
    Qa : array or None
        The rate matrix.
    Tc : (n, n) array

    Returns
    -------
    TheoremSolution
        In the original coordinates (:func:`replication.theorem.solution_from_values`).

    Raises
    ------
    SolverFailure
        If no margin gives an ``optimal`` solution that passes the certificate.
    """

    def values():
        level = float(1.0 / np.sqrt(eta.value))
        return level, [np.asarray((Si.value + Si.value.T) / 2) for Si in S]

    def accept() -> bool:
        if eta.value is None or not eta.value > 0:
            return False
        level, S_vals = values()
        return lmi6_certified(coords, S_vals, Qa, level)

    solver, used = solve_with_margins(problem, margin_param, margin, what, None, ladder, accept=accept)
    for i, M in enumerate(blocks):
        check_symmetric(M.value, f"{what}, mode {i + 1}")
    level, S_vals = values()
    return solution_from_values(coords, S_vals, Qa, level, solver, used, Tc)


class _MapProblem:
    """LMI (6) as ``M_i = mat(Phi_i x + phi_i)`` with Parameters; dense ``Phi_i``, or restricted to a sparsity pattern.

    The pattern matters: a dense Parameter puts explicit zeros into the solver's data (and so
    into the structure of its KKT factorisation); measured on the balanced MJC problem at
    ``q12 = 10``: ``optimal_inaccurate`` at every margin with 2793 stored entries, ``optimal``
    with the 223 of the pattern (what cvxpy builds from constant data).
    """

    def __init__(self, n_modes: int, n: int, d: int, common: bool, pattern=None, what: str = "LMI (6)"):
        self.pattern, self.what = pattern, what
        if common:
            self.S = [cp.Variable((n, n), symmetric=True, name="S")] * n_modes
        else:
            self.S = [cp.Variable((n, n), symmetric=True, name=f"S_{i + 1}") for i in range(n_modes)]
        unique = list(dict.fromkeys(self.S))
        self.eta = cp.Variable(name="eta")
        x = cp.hstack([cp.vec(S, order="F") for S in unique] + [cp.reshape(self.eta, (1,), order="F")])
        nx = x.shape[0]
        self.coef, self.phi, self.M = [], [], []
        for i in range(n_modes):
            phi = cp.Parameter(d * d, name=f"phi_{i + 1}", value=np.zeros(d * d))
            if pattern is None:
                coef = cp.Parameter((d * d, nx), name=f"Phi_{i + 1}", value=np.zeros((d * d, nx)))
                linear = coef @ x
            else:
                rows, cols = pattern[i]
                coef = cp.Parameter(len(rows), name=f"Phi_{i + 1}_pattern", value=np.zeros(len(rows)))
                scatter = sp.csc_array((np.ones(len(rows)), (rows, np.arange(len(rows)))), shape=(d * d, len(rows)))
                linear = scatter @ cp.multiply(coef, x[cols])
            self.coef.append(coef)
            self.phi.append(phi)
            self.M.append(cp.reshape(linear + phi, (d, d), order="F"))
        self.margin = cp.Parameter(nonneg=True, name="margin", value=MARGIN)
        self.problem = lmi6_problem(self.M, self.S, self.eta, self.margin, what)
        COMPILES["compiled"] += 1

    def set(self, Phis, phis) -> None:
        """Fill the coefficients ``Phi_i, phi_i`` of a point."""
        for i, (Phi, phi) in enumerate(zip(Phis, phis)):
            self.coef[i].value = Phi if self.pattern is None else Phi[self.pattern[i]]
            self.phi[i].value = phi


class CompiledLMI6:
    """LMI (6) maximising ``eta = gamma^-2`` as a parametrised linear map, compiled once per shape.

    Mode ``i``'s block is ``M_i = mat(Phi_i x + phi_i)``, ``x = [vec S_1; ...; vec S_N; eta]``
    (one ``S`` if ``common``), with ``Phi_i, phi_i`` cvxpy Parameters; constraints
    ``(M_i + M_i^T)/2 <= -margin I``, ``S_i >= margin I``, ``eta >= 0``
    (:func:`replication.sdp.strictly_negative`). :meth:`solve` fills ``Phi_i, phi_i``
    by evaluating :func:`replication.theorem.lmi6_blocks` on unit matrices for the
    point's plants in the coordinates of each pass: the two passes of
    :func:`replication.theorem.solve_lmi6` (``gamma=None``). The balanced pass has
    sparse maps and uses a problem compiled for their sparsity pattern (one per
    pattern met; a sweep meets one); the second pass, in the dense coordinates of
    the first solution, a dense one.

    Parameters
    ----------
    n_modes, n, m, p : int
        Modes, states, control inputs, performance outputs.
    coupled : bool
        Markov coupling: every mode's block has the coupling rows of all other modes
        (a zero rate gives zero blocks).
    common : bool
        One ``S`` for all modes (RC); excludes ``coupled``.
    """

    def __init__(self, n_modes: int, n: int, m: int, p: int, coupled: bool = False, common: bool = False, what: str = "LMI (6)"):
        if common and coupled:
            raise ConfigError("Q: a common S (RC) is a deterministic design; it has no Markov coupling")
        self.shape = (n_modes, n, m, p)
        self.N, self.n, self.coupled, self.common, self.what = n_modes, n, coupled, common, what
        self.d = (n + p - m) + p + ((n_modes - 1) * n if coupled else 0)
        self.nx = (1 if common else n_modes) * n * n + 1
        self.dense = _MapProblem(n_modes, n, self.d, common, None, what)
        self.sparse: dict = {}
        self.solves = 0

    @classmethod
    def for_plants(cls, plants, coupled: bool = False, common: bool = False, what: str = "LMI (6)") -> CompiledLMI6:
        """A problem of the shape of ``plants``."""
        n, m = plants[0].B.shape
        return cls(len(plants), n, m, plants[0].L.shape[0], coupled=coupled, common=common, what=what)

    def maps(self, coords, Qa) -> tuple[list, list]:
        """``(Phi_i, phi_i)`` of LMI (6) for ``coords`` (the plants in the pass's coordinates).

        One batched call of :func:`replication.theorem.lmi6_blocks` per mode: batch entry 0 is
        ``S = 0, eta = 0`` (``phi_i``), then a unit matrix in each entry of each ``S_j``, then
        ``eta = 1`` (the columns of ``Phi_i``, by linearity).
        """
        n, N, d = self.n, self.N, self.d
        nS = 1 if self.common else N
        B = nS * n * n + 2
        units = np.zeros((nS, B, n, n))
        for v in range(nS):
            for c in range(n * n):
                units[v, 1 + v * n * n + c, c % n, c // n] = 1.0  # column-major: entry (a, b) at c = a + n b
        S_batch = [units[0]] * N if self.common else [units[j] for j in range(N)]
        eta = np.zeros((B, 1, 1))
        eta[-1] = 1.0
        Phis, phis = [], []
        for i, p in enumerate(coords):
            q_ii = 0.0 if Qa is None else float(Qa[i, i])
            couplings = [(float(Qa[i, j]), S_batch[j]) for j in range(N) if j != i] if self.coupled else []
            rows = lmi6_blocks(p, S_batch[i], couplings, eta, q_ii)
            M = np.concatenate([np.concatenate([np.broadcast_to(blk, (B,) + np.shape(blk)[-2:]) for blk in row], axis=2) for row in rows], axis=1)
            if M.shape != (B, d, d):
                raise AssertionError(f"{self.what}: LMI (6) of mode {i + 1} has shape {M.shape[1:]}, the compiled problem {(d, d)}")
            flat = M.transpose(0, 2, 1).reshape(B, d * d)  # vec in column-major order, one row per batch entry
            phis.append(flat[0].copy())
            Phis.append((flat[1:] - flat[0]).T.copy())
        return Phis, phis

    def _problem_for(self, Phis, sparse: bool) -> _MapProblem:
        if not sparse:
            return self.dense
        pattern = tuple(np.nonzero(Phi) for Phi in Phis)
        key = b"".join(np.packbits(Phi != 0).tobytes() for Phi in Phis)
        if key not in self.sparse:
            self.sparse[key] = _MapProblem(self.N, self.n, self.d, self.common, pattern, self.what)
        return self.sparse[key]

    def _pass(self, plants, Tc: np.ndarray, Qa, margin: float, ladder, sparse: bool) -> TheoremSolution:
        """One solve in the coordinates ``x = Tc x_s`` (as a pass of :func:`replication.theorem.solve_lmi6`)."""
        coords = [scale_plant(p, Tc) for p in plants]
        Phis, phis = self.maps(coords, Qa)
        prob = self._problem_for(Phis, sparse)
        prob.set(Phis, phis)
        sol = certified_solution(prob.problem, prob.eta, prob.S, prob.M, prob.margin, margin, self.what, ladder, coords, Qa, Tc)
        self.solves += 1
        return sol

    def solve(self, plants: Sequence[AugmentedPlant], Q=None, margin: float = MARGIN) -> TheoremSolution:
        """The optimum of LMI (6) for ``plants`` (and rate matrix ``Q`` if coupled): :func:`~replication.theorem.solve_lmi6` without rebuilding.

        First pass in balanced coordinates (the original ones if every margin fails
        there), second in the coordinates of the first solution, kept if certified and
        not above the first.

        Raises
        ------
        SolverFailure
            If no margin gives, in the first pass, an ``optimal`` solution that passes the certificate.
        """
        plants = as_plants(plants)
        n, m = plants[0].B.shape
        if (len(plants), n, m, plants[0].L.shape[0]) != self.shape:
            raise ConfigError(f"plants: shape {(len(plants), n, m, plants[0].L.shape[0])} does not match the compiled problem's {self.shape}")
        for p in plants:
            control_weight(p)
        Qa = coupling_rates(Q, self.coupled)
        T = state_scaling([p.A for p in plants])
        try:
            first = self._pass(plants, T, Qa, margin, FIRST_LADDER, sparse=True)
        except SolverFailure:
            first = self._pass(plants, np.eye(n), Qa, margin, FIRST_LADDER, sparse=True)
        S_mean = sum(first.S) / len(first.S)
        try:
            second = self._pass(plants, np.linalg.cholesky((S_mean + S_mean.T) / 2), Qa, margin, MARGIN_LADDER, sparse=False)
        except (SolverFailure, InfeasibleError, np.linalg.LinAlgError):
            return first
        certified = max(second.lmi_max_eig) < 0 and second.S_min_eig > 0
        return second if certified and second.gamma <= first.gamma else first
