"""The sweep routes measured against the package's compiled one (``bench_sweeps.py``), kept here for the benchmark.

A route (:class:`replication.sweeps.CompiledRoute`) has a ``name`` and
``solver(param, value, base)``, and is passed to :func:`replication.sweeps.sweep`
as ``route=``; the sweep's checks are the same whichever route solves.

* :class:`RebuildRoute` (``rebuild``): :func:`replication.theorem.solve_lmi6` at
  every point, the baseline.
* :class:`StructuredRoute` (``structured``): :class:`StructuredLMI6`, cvxpy
  Parameters for the physical quantities (``q_ii``, ``sqrt(q_ij)``, ``beta``),
  built once per sweep, rebuilt at every point of a ``rho`` sweep; why the package
  does not use it is in the docstring of :mod:`replication.sweeps`.

Imported by ``bench_sweeps.py`` (the script's folder is on ``sys.path``) and,
from its path, by ``tests/test_sweeps.py``.
"""

from __future__ import annotations

from functools import lru_cache

import cvxpy as cp
import numpy as np

from replication import sweeps
from replication.augmentation import augmented_plants, control_weight
from replication.errors import ConfigError
from replication.parameters import Parameters
from replication.sdp import MARGIN, scale_plant, state_scaling
from replication.sweeps.lmi import FIRST_LADDER, as_plants, certified_solution, coupling_rates, lmi6_problem
from replication.theorem import TheoremSolution, null_space_bases

COMPILES = {"structured": 0}
"""Problems of :class:`StructuredLMI6` built and compiled in this process."""


class StructuredLMI6:
    """LMI (6) with cvxpy Parameters for the physical quantities a sweep moves; built once in balanced coordinates.

    Mode ``i``'s blocks (``A, G, L`` of the balanced reference plant, ``W1, W2`` its
    null-space basis, ``ell = beta / beta_ref``)::

        [[W1^T (A S_i + S_i A^T) W1 + q_ii W1^T S_i W1 + eta W1^T G G^T W1 - W2^T W2,  ell W1^T S_i L^T,  sqrt(q_ij) W1^T S_i],
         [ell L S_i W1,                                                                  -I,               0                 ],
         [sqrt(q_ij) S_i W1,                                                             0,                -S_j              ]]

    ``q_ii``, ``sqrt(q_ij)`` and ``ell`` Parameters (DPP: a parameter times an affine
    expression of the variables with constant data). One balanced pass with the margin
    ladder (the data cannot change coordinates per point; see :mod:`replication.sweeps`).

    Parameters
    ----------
    plants : sequence of AugmentedPlant
        The reference plants (one: SDH).
    coupled, common : bool
        MJC (rates as Parameters), RC (one ``S``).
    beta_ref : float or None
        If given, ``L`` is parametrised as ``(beta / beta_ref) L_ref``.
    """

    def __init__(self, plants, coupled: bool = False, common: bool = False, beta_ref: float | None = None, what: str = "LMI (6)"):
        if common and coupled:
            raise ConfigError("Q: a common S (RC) is a deterministic design; it has no Markov coupling")
        self.plants = as_plants(plants)
        for p in self.plants:
            control_weight(p)
        self.coupled, self.common, self.what = coupled, common, what
        N, n = len(self.plants), self.plants[0].A.shape[0]
        self.T = state_scaling([p.A for p in self.plants])
        scaled = [scale_plant(p, self.T) for p in self.plants]
        self.S = [cp.Variable((n, n), symmetric=True, name="S")] * N if common else [cp.Variable((n, n), symmetric=True, name=f"S_{i + 1}") for i in range(N)]
        self.eta = cp.Variable(name="eta")
        self.margin = cp.Parameter(nonneg=True, name="margin", value=MARGIN)
        self.ell = cp.Parameter(name="beta_ratio", value=1.0) if beta_ref is not None else None
        self.q_diag = [cp.Parameter(name=f"q{i + 1}{i + 1}", value=0.0) for i in range(N)] if coupled else None
        self.q_root = {(i, j): cp.Parameter(nonneg=True, name=f"sqrt_q{i + 1}{j + 1}", value=0.0) for i in range(N) for j in range(N) if j != i} if coupled else None
        self.blocks = [cp.bmat(self._blocks(i, p, n)) for i, p in enumerate(scaled)]
        self.problem = lmi6_problem(self.blocks, self.S, self.eta, self.margin, what)
        COMPILES["structured"] += 1

    def _blocks(self, i, p, n):
        A, _, G, L, _ = p
        m = L.shape[0]
        W1, W2 = null_space_bases(p)
        S = self.S[i]
        first11 = W1.T @ (A @ S + S @ A.T) @ W1 + self.eta * (W1.T @ G @ G.T @ W1) - W2.T @ W2
        if self.coupled:
            first11 = first11 + self.q_diag[i] * (W1.T @ S @ W1)
        first12, second21 = W1.T @ S @ L.T, L @ S @ W1
        if self.ell is not None:
            first12, second21 = self.ell * first12, self.ell * second21
        rows = [[first11, first12], [second21, -np.eye(m)]]
        if self.coupled:
            others = [j for j in range(len(self.S)) if j != i]
            for c, j in enumerate(others):
                root = self.q_root[(i, j)]
                rows[0].append(root * (W1.T @ S))
                rows[1].append(np.zeros((m, n)))
                rows.append([root * (S @ W1), np.zeros((n, m))] + [-self.S[k] if d == c else np.zeros((n, n)) for d, k in enumerate(others)])
        return rows

    def _ratio(self, plants) -> float:
        """Check that ``plants`` differ from the reference only as parametrised; return ``beta / beta_ref``."""
        if len(plants) != len(self.plants):
            raise ConfigError(f"plants: the problem has {len(self.plants)} modes, got {len(plants)}")
        ratio = 1.0
        for p, ref in zip(plants, self.plants):
            for name in ("A", "B", "G", "D"):
                if not np.array_equal(getattr(p, name), getattr(ref, name)):
                    raise ConfigError(f"{name}: differs from the structured problem's data; rebuild (only L may move, through beta)")
            if self.ell is None:
                if not np.array_equal(p.L, ref.L):
                    raise ConfigError("L: differs from the structured problem's data; rebuild")
            else:
                k = np.flatnonzero(ref.L)
                ratio = float(p.L.flat[k[0]] / ref.L.flat[k[0]])
                if not np.allclose(p.L, ratio * ref.L, rtol=1e-13, atol=0.0):
                    raise ConfigError("L: is not a multiple of the reference L; rebuild")
        return ratio

    def solve(self, plants, Q=None, margin: float = MARGIN) -> TheoremSolution:
        """The optimum for ``plants`` (which may differ from the reference only in ``beta``) and ``Q``; certificate in numpy on ``plants``."""
        plants = as_plants(plants)
        ratio = self._ratio(plants)
        if self.ell is not None:
            self.ell.value = ratio
        Qa = coupling_rates(Q, self.coupled)
        if Qa is not None:
            for i, q in enumerate(self.q_diag):
                q.value = float(Qa[i, i])
            for (i, j), r in self.q_root.items():
                r.value = float(np.sqrt(Qa[i, j]))
        coords = [scale_plant(p, self.T) for p in plants]
        return certified_solution(self.problem, self.eta, self.S, self.blocks, self.margin, margin, self.what, FIRST_LADDER, coords, Qa, self.T)


def structured_problems(plants, beta: bool) -> dict:
    """A :class:`StructuredLMI6` per design of :data:`replication.sweeps.DESIGNS` for ``plants`` (``beta``: ``L`` parametrised)."""
    ref = None
    if beta:
        k = np.flatnonzero(plants[0].L)
        ref = float(plants[0].L.flat[k[0]])
    return {name: StructuredLMI6(sweeps.design_plants(name, plants), coupled=name == "MJC", common=name == "RC", beta_ref=ref, what=f"{name} LMI (structured)") for name in sweeps.DESIGNS}


@lru_cache(maxsize=4)
def structured_cached(param: str, base: Parameters) -> dict:
    """:func:`structured_problems` of the base plants of a sweep of ``param``, built once per process."""
    return structured_problems(augmented_plants(base), beta=param == "beta")


class StructuredRoute:
    """``structured``: :class:`StructuredLMI6` built once per sweep (at every point of a ``rho`` sweep: ``rho`` moves the null-space basis)."""

    name = "structured"

    def solver(self, param: str, value: float | None, base: Parameters):
        """``solve(design, plants, Q)`` at ``param = value`` (``None``: the designs a sweep solves once)."""
        if param == "rho" and value is not None:
            problems = structured_problems(augmented_plants(sweeps.variant(base, param, value)), beta=False)
        else:
            problems = structured_cached(param, base)
        return lambda design, plants, Q: problems[design].solve(plants, Q=Q)


class RebuildRoute:
    """``rebuild``: no compiled problem, :func:`replication.theorem.solve_lmi6` at every point."""

    name = "rebuild"

    def solver(self, param: str, value: float | None, base: Parameters):
        """``None``: :func:`replication.sweeps.solve_design` calls ``solve_lmi6`` itself."""
        return None


ROUTES = {"compiled": sweeps.COMPILED, "structured": StructuredRoute(), "rebuild": RebuildRoute()}
"""Every route, by name."""
