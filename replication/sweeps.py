"""Certified design-space sweeps: RC, SDH and MJC optima as a parameter of the model moves.

:func:`sweep` computes, at each value of one parameter, the optimal levels
``gamma_opt`` of the three designs of Sec. IV (RC; SDH per wing state; MJC),
each certified twice:

* the LMI's own certificate, re-checked in numpy: the largest eigenvalue of
  every mode's LMI (6) (:func:`replication.theorem.lmi6_blocks` on the point's
  own augmented plant) is negative and ``S_i > 0``;
* a second method: SDH against the Riccati/Hamiltonian bisection
  (:func:`replication.riccati.sdh_riccati_gamma`) to ``1e-4``; MJC inside the
  bracket of two exact proofs of :func:`replication.mjls.optimal_level`
  (to ``1e-4``); RC
  (no independent optimum exists) the bound ``RC >= max(SDH)`` that a common
  ``S`` implies.

A point is ``certified`` only if every one of these holds.

Parameters swept (:data:`RANGES`, logarithmic grids):

* ``q12`` in ``[1e-2, 1e2]`` 1/s, ``q11 = -q12`` (deployment rate; ``q21`` as in the base);
* ``q21`` in ``[1e-4, 1]`` 1/s, ``q22 = -q21`` (refolding rate; ``q12`` as in the base);
* ``beta`` in ``[2, 200]`` (tracking-error weight, printed 20);
* ``rho`` in ``[10, 1000]`` (control weight, printed 100).

Compile once, reuse
-------------------
Three routes solve the LMIs (``route=``); all share the checks above.

``"compiled"`` (default): :class:`CompiledLMI6`. LMI (6) is linear in
``(S_1, ..., S_N, eta)``: mode ``i``'s block is ``M_i = mat(Phi_i x + phi_i)``
with ``x = [vec S_1; ...; eta]``. The coefficients ``Phi_i, phi_i`` are cvxpy
Parameters (DPP: a parameter times an affine expression of the variables),
filled in numpy by evaluating :func:`~replication.theorem.lmi6_blocks` (the
package's own assembly) on unit matrices, in the coordinates of the pass.
``q_ii`` and ``sqrt(q_ij)`` (and ``beta``, which enters ``L`` linearly, and
``rho``, which moves the null-space basis ``[W1; W2]`` of ``[B^T D^T]``) are
data of ``Phi_i``: one problem per shape (RC, SDH, MJC) is compiled once per
process and serves every parameter, every point and both passes of
:func:`~replication.theorem.solve_lmi6` (balanced coordinates, then the
coordinates of the first solution), so the numbers are those of the package's
own route, without its rebuilds. No rebuild for ``rho`` either.

``"structured"``: :class:`StructuredLMI6`, the parametrisation by the physical
quantities: cvxpy Parameters for ``q_ii`` (the term ``q_ii W1^T S_i W1`` of
``W1^T (A~ S + S A~^T) W1``, ``A~ = A + q_ii/2 I``), ``sqrt(q_ij)`` (the blocks
``sqrt(q_ij) W1^T S_i``) and ``beta/beta_ref`` (``L = beta L_1``), constant
plant data, built once per sweep; ``rho`` moves the null-space basis
nonlinearly, so there every point rebuilds. It can only solve in the balanced
coordinates it was built in: a change of coordinates per point is a product
``C S C^T`` of parameters and variables (not DPP), and fixed reference
coordinates are worse than balanced ones away from the base (measured: 3 %
error at ``beta = 200``). Measured, the single balanced pass loses accuracy
where ``S`` spans many decades: SDH folded off the Riccati optimum by 6e-6 at
the printed data, 6e-4 at ``beta = 200`` (not certified), against 5e-7 and 1e-6
for the two passes.

``"rebuild"``: :func:`~replication.theorem.solve_lmi6` at every point (the
baseline of ``benchmarks/bench_sweeps.py``).

Numerical practice as in :mod:`replication.sdp`: balanced state, explicit
margins with the package's margin ladder, any status other than ``optimal`` a
failure, solver results accepted only through the numpy certificate. A
compiled solve that fails falls back to :func:`~replication.theorem.solve_lmi6`
(the point's ``route`` says so). Every solve is a cold start
(``warm_start=False``) of a problem compiled before its first use: a point's
numbers do not depend on which points its worker solved before, so the result
is identical, number for number, whichever backend and chunking ran it.

Theory limits (:func:`limits`), from the coupled Riccati equations
``A~_i^T X_i + X_i A~_i + X_i (gamma^-2 G G^T - B R^-1 B^T) X_i + L^T L + q_ij X_j = 0``:

* ``q12 -> infinity`` (instant deployment): mode 1's equation divided by
  ``q12`` gives ``X_1 -> X_2``; in mode 2's the terms ``-q21 X_2 + q21 X_1``
  cancel, leaving the open wing's own ARE: ``MJC -> SDH_open``, whatever ``q21``.
* ``q12 -> 0`` (the wings never open): mode 1 decouples into the folded ARE,
  ``MJC -> gamma_MJC(q12 = 0) >= SDH_folded`` (the open mode still refolds at
  rate ``q21`` and carries ``q21 X_1``).
* ``q21 -> 0`` (the open wing absorbing): ``X_2`` solves the open ARE, mode 1
  sees ``q12 X_2``: ``MJC -> gamma_MJC(q21 = 0) >= SDH_open``. (Symmetrically,
  ``q21 -> infinity`` gives ``SDH_folded``: outside the range and not checked by
  :func:`limits`; measured separately, MJC = 28.60, 22.23, 21.45, 21.39 at
  ``q21`` = 10, 1e2, 1e3, 1e4, each bracketed by the coupled Riccati equations to 1e-3.)
* For every ``Q``: ``MJC <= RC`` (the RC pair ``X, K`` satisfies the jump BRL (4)
  with ``X_1 = X_2 = X``, because the rows of ``Q`` sum to zero), and
  ``MJC >= max_i gamma_opt(A_i + q_ii/2 I)`` (``q_ij X_j >= 0`` only adds to
  the output of mode ``i``). ``MJC >= max(SDH)`` is *not* a theorem: it fails
  when the folded wing is left quickly; :func:`limits` reports where.

Measured (printed parameters otherwise, 9-point grids, every point certified):
MJC is not monotone in ``q12``: 21.45 at 0.01 (limit 21.3855, gap ~ q12^0.7),
a peak of 23.58 near ``q12 = 3``, 13.374 at 100 (limit ``SDH_open`` = 13.366);
in ``q21`` it rises from 22.77 at 1e-4 (limit 22.724, gap ~ q21^0.5) to 27.45 at
1. ``MJC >= max(SDH)`` fails for ``q12 >= 10``, ``beta >= 36``, ``rho <= 56``;
``MJC >= min(SDH)`` held at every point (observed, not proven: ``X_1 >= X_2``,
which would prove ``MJC >= SDH_open``, does not hold). The levels are
homogeneous of degree one in ``(beta, rho)``: the ``beta`` and ``rho`` sweeps
agree under ``gamma(beta / c, rho) = gamma(beta, c rho) / c`` to 4e-6.
"""

from __future__ import annotations

import argparse
import math
import os
import time
from collections.abc import Callable, Sequence
from dataclasses import replace
from functools import lru_cache
from pathlib import Path

import cvxpy as cp
import numpy as np
import scipy.sparse as sp

from .augmentation import AugmentedPlant, augmented_plants, control_weight
from .budget import check_size, check_workers
from .errors import ConfigError, InfeasibleError, SolverFailure
from .files import write_json
from .mjls import JumpSystem, optimal_level
from .parameters import MODES, Parameters, default_parameters
from .progress import CountBar
from .riccati import sdh_riccati_gamma
from .sdp import MARGIN, MARGIN_LADDER, check_symmetric, scale_plant, solve_with_margins, state_scaling, strictly_negative
from .theorem import TheoremSolution, coupling_pairs, lmi6_blocks, null_space_bases, solution_from_values, solve_lmi6

__all__ = ["PARAMS", "RANGES", "BACKENDS", "ROUTES", "GAMMA_RTOL", "grid", "variant", "CompiledLMI6", "StructuredLMI6", "sweep", "limits", "estimated_seconds", "add_parser", "main"]

PARAMS = ("q12", "q21", "beta", "rho")
"""The parameters :func:`sweep` can move."""

RANGES = {"q12": (1e-2, 1e2), "q21": (1e-4, 1.0), "beta": (2.0, 200.0), "rho": (10.0, 1000.0)}
"""Default range of each parameter (logarithmic grid between the two ends)."""

BACKENDS = ("loky", "dask", "sequential")
"""``loky``: joblib's process pool; ``dask``: joblib's Dask backend on a ``dask.distributed`` cluster; ``sequential``: this process."""

ROUTES = ("compiled", "structured", "rebuild")
"""How the LMIs are solved (see the module docstring)."""

GAMMA_RTOL = 1e-4
"""Agreement of the two methods (SDH), half-width of the coupled-Riccati bracket (MJC), slack of the bounds."""

FIRST_LADDER = MARGIN_LADDER + (100.0, 1000.0)
"""Margin multiples of a first pass (as in :func:`replication.theorem.solve_lmi6`)."""

CHUNKS_PER_JOB = 4
"""Chunks per job: each worker still compiles once (a per-process cache); more chunks, finer progress and balance."""

DESIGNS = ("RC", "SDH_folded", "SDH_open", "MJC")


# --------------------------------------------------------------------------------------------
# the grid and the model at one point


def grid(param: str, points: int) -> list[float]:
    """``points`` values of ``param`` spaced logarithmically over :data:`RANGES` ``[param]``."""
    _check_param(param)
    if isinstance(points, bool) or not isinstance(points, (int, np.integer)) or points < 2:
        raise ConfigError(f"points: a sweep needs at least 2 points, got {points!r}")
    lo, hi = RANGES[param]
    return [float(v) for v in np.geomspace(lo, hi, int(points))]


def _check_param(param) -> None:
    if param not in PARAMS:
        raise ConfigError(f"param: {param!r} is not one of {', '.join(PARAMS)}")


def variant(base: Parameters, param: str, value: float) -> Parameters:
    """``base`` with ``param`` set to ``value`` (``q12``: ``Q = [[-v, v], [q21, -q21]]``; ``q21``: ``Q = [[-q12, q12], [v, -v]]``)."""
    _check_param(param)
    Q = base.Q
    if param == "q12":
        return replace(base, Q=((-value, value), (Q[1][0], Q[1][1])))
    if param == "q21":
        return replace(base, Q=((Q[0][0], Q[0][1]), (value, -value)))
    return replace(base, **{param: value})


def _as_plants(plants) -> list[AugmentedPlant]:
    return [AugmentedPlant(*(np.asarray(m, dtype=float) for m in p)) for p in plants]


def _rates(Q, coupled: bool) -> np.ndarray | None:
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


# --------------------------------------------------------------------------------------------
# LMI (6), compiled once


class _ColdProblem(cp.Problem):
    """A cvxpy problem solved without warm start: the solver is set up afresh at every solve.

    cvxpy's default re-uses the Clarabel object of the previous solve (``update``);
    a cold start makes every point's numbers independent of the points solved before
    it (and so of the backend and the chunking). The compiled (DPP) parameter program
    is re-used either way.
    """

    def solve(self, *args, **kwargs):
        kwargs["warm_start"] = False
        return super().solve(*args, **kwargs)

    def compile_now(self) -> None:
        """Compile the parameter program before the first real solve (every solve then takes the same path)."""
        self.get_problem_data(cp.CLARABEL)


def _solution(coords, S_vals, Qa, level: float, solver: str, used: float, Tc: np.ndarray) -> TheoremSolution:
    """A :class:`~replication.theorem.TheoremSolution` from the values of one pass (coordinates ``x = Tc x_s``)."""
    return solution_from_values(coords, S_vals, Qa, level, solver, used, Tc)


def _certified(coords, S_vals, Qa, level: float) -> bool:
    if not (np.isfinite(level) and level > 0):
        return False
    eigs = [float(np.max(np.linalg.eigvalsh(np.block(lmi6_blocks(p, S_vals[i], coupling_pairs(Qa, i, S_vals), 1.0 / level**2, 0.0 if Qa is None else Qa[i, i]))))) for i, p in enumerate(coords)]
    return max(eigs) < 0 and min(float(np.min(np.linalg.eigvalsh(S))) for S in S_vals) > 0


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
        constraints = [strictly_negative(M, self.margin) for M in self.M]
        constraints += [S >> self.margin * np.eye(n) for S in unique]
        constraints.append(self.eta >= 0)
        self.problem = _ColdProblem(cp.Maximize(self.eta), constraints)
        if not self.problem.is_dpp():
            raise AssertionError(f"{what}: the parametrised problem is not DPP; it would be recompiled at every solve")
        self.problem.compile_now()
        COMPILES["compiled"] += 1

    def set(self, Phis, phis) -> None:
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
        """One solve in the coordinates ``x = Tc x_s`` (as :func:`replication.theorem._solve_lmi6_in`)."""
        coords = [scale_plant(p, Tc) for p in plants]
        Phis, phis = self.maps(coords, Qa)
        prob = self._problem_for(Phis, sparse)
        prob.set(Phis, phis)

        def values():
            level = float(1.0 / np.sqrt(prob.eta.value))
            return level, [np.asarray((S.value + S.value.T) / 2) for S in prob.S]

        def accept() -> bool:
            if prob.eta.value is None or not prob.eta.value > 0:
                return False
            level, S_vals = values()
            return _certified(coords, S_vals, Qa, level)

        solver, used = solve_with_margins(prob.problem, prob.margin, margin, self.what, None, ladder, accept=accept)
        self.solves += 1
        for i, M in enumerate(prob.M):
            check_symmetric(M.value, f"{self.what}, mode {i + 1}")
        level, S_vals = values()
        return _solution(coords, S_vals, Qa, level, solver, used, Tc)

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
        plants = _as_plants(plants)
        n, m = plants[0].B.shape
        if (len(plants), n, m, plants[0].L.shape[0]) != self.shape:
            raise ConfigError(f"plants: shape {(len(plants), n, m, plants[0].L.shape[0])} does not match the compiled problem's {self.shape}")
        for p in plants:
            control_weight(p)
        Qa = _rates(Q, self.coupled)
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


class StructuredLMI6:
    """LMI (6) with cvxpy Parameters for the physical quantities a sweep moves; built once in balanced coordinates.

    Mode ``i``'s blocks (``A, G, L`` of the balanced reference plant, ``W1, W2`` its
    null-space basis, ``ell = beta / beta_ref``)::

        [[W1^T (A S_i + S_i A^T) W1 + q_ii W1^T S_i W1 + eta W1^T G G^T W1 - W2^T W2,  ell W1^T S_i L^T,  sqrt(q_ij) W1^T S_i],
         [ell L S_i W1,                                                                  -I,               0                 ],
         [sqrt(q_ij) S_i W1,                                                             0,                -S_j              ]]

    ``q_ii``, ``sqrt(q_ij)`` and ``ell`` Parameters (DPP: a parameter times an affine
    expression of the variables with constant data). One balanced pass with the margin
    ladder (the data cannot change coordinates per point; see the module docstring).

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
        self.plants = _as_plants(plants)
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
        constraints = [strictly_negative(M, self.margin) for M in self.blocks]
        constraints += [S >> self.margin * np.eye(n) for S in dict.fromkeys(self.S)]
        constraints.append(self.eta >= 0)
        self.problem = _ColdProblem(cp.Maximize(self.eta), constraints)
        if not self.problem.is_dpp():
            raise AssertionError(f"{what}: the parametrised problem is not DPP; it would be recompiled at every solve")
        self.problem.compile_now()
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
        plants = _as_plants(plants)
        ratio = self._ratio(plants)
        if self.ell is not None:
            self.ell.value = ratio
        Qa = _rates(Q, self.coupled)
        if Qa is not None:
            for i, q in enumerate(self.q_diag):
                q.value = float(Qa[i, i])
            for (i, j), r in self.q_root.items():
                r.value = float(np.sqrt(Qa[i, j]))
        coords = [scale_plant(p, self.T) for p in plants]

        def values():
            return float(1.0 / np.sqrt(self.eta.value)), [np.asarray((S.value + S.value.T) / 2) for S in self.S]

        def accept() -> bool:
            if self.eta.value is None or not self.eta.value > 0:
                return False
            return _certified(coords, values()[1], Qa, values()[0])

        solver, used = solve_with_margins(self.problem, self.margin, margin, self.what, None, FIRST_LADDER, accept=accept)
        for i, M in enumerate(self.blocks):
            check_symmetric(M.value, f"{self.what}, mode {i + 1}")
        level, S_vals = values()
        return _solution(coords, S_vals, Qa, level, solver, used, self.T)


# --------------------------------------------------------------------------------------------
# which problem solves a design at a point


COMPILES = {"compiled": 0, "structured": 0}
"""cvxpy problems built and compiled in this process, by route."""

LAST_STATS: dict = {}
"""Of the last :func:`sweep` in this process: per worker process, chunks, points and problems compiled (not part of the result)."""


def _select(name: str, plants) -> list:
    return list(plants) if name in ("RC", "MJC") else [plants[MODES.index(name.split("_", 1)[1])]]


@lru_cache(maxsize=16)
def _compiled_problem(shape: tuple, kind: str) -> CompiledLMI6:
    """The compiled problem of a shape and kind (``RC``, ``SDH``, ``MJC``), built once per process.

    All sweeps, points, passes and (for SDH) both wing states share it.
    """
    n_modes, n, m, p = shape
    return CompiledLMI6(n_modes, n, m, p, coupled=kind == "MJC", common=kind == "RC", what=f"{kind} LMI (compiled)")


def _structured_problems(plants, beta: bool) -> dict:
    ref = None
    if beta:
        k = np.flatnonzero(plants[0].L)
        ref = float(plants[0].L.flat[k[0]])
    return {name: StructuredLMI6(_select(name, plants), coupled=name == "MJC", common=name == "RC", beta_ref=ref, what=f"{name} LMI (structured)") for name in DESIGNS}


@lru_cache(maxsize=4)
def _structured_cached(param: str, base: Parameters) -> dict:
    return _structured_problems(augmented_plants(base), beta=param == "beta")


def _solve_design(route: str, name: str, plants, Q, structured: dict | None) -> tuple[TheoremSolution | None, str, str | None]:
    """Solve one design at a point by ``route``, falling back to :func:`solve_lmi6`; ``(solution, route used, error)``."""
    sel = _select(name, plants)
    Qd = Q if name == "MJC" else None
    first = None
    if route != "rebuild":
        try:
            if route == "compiled":
                n, m = sel[0].B.shape
                return _compiled_problem((len(sel), n, m, sel[0].L.shape[0]), name.split("_")[0]).solve(sel, Q=Qd), route, None
            return structured[name].solve(sel, Q=Qd), route, None
        except (SolverFailure, InfeasibleError, np.linalg.LinAlgError) as exc:
            first = f"{route}: {type(exc).__name__}: {exc}"
    try:
        sol = solve_lmi6(sel, Q=Qd, common=name == "RC", what=f"{name} LMI")
        return sol, "solve_lmi6" if route == "rebuild" else "solve_lmi6 (fallback)", None
    except (SolverFailure, InfeasibleError) as exc:
        return None, "failed", "; ".join(e for e in (first, f"solve_lmi6: {type(exc).__name__}: {exc}") if e)


# --------------------------------------------------------------------------------------------
# one point, certified


def _certificate(sol: TheoremSolution) -> dict:
    eig = float(max(sol.lmi_max_eig))
    return {"lmi_max_eig": eig, "S_min_eig": float(sol.S_min_eig), "margin": float(sol.margin), "passed": bool(eig < 0 and sol.S_min_eig > 0)}


def _deterministic_designs(route: str, plants, structured: dict | None) -> dict:
    """RC and SDH (both modes) at a point, certified: ``{name: (gamma or None, checks)}``."""
    out = {}
    for mode, plant in zip(MODES, plants):
        name = f"SDH_{mode}"
        sol, used, err = _solve_design(route, name, plants, None, structured)
        ric = float(sdh_riccati_gamma(plant))
        checks: dict = {"route": used}
        if sol is None:
            checks.update(error=err, certificate={"passed": False}, riccati={"riccati": ric, "passed": False})
            out[name] = (None, checks)
            continue
        rel = abs(sol.gamma - ric) / ric
        checks["certificate"] = _certificate(sol)
        checks["riccati"] = {"method": "Riccati/Hamiltonian bisection", "riccati": ric, "rel_diff": float(rel), "tolerance": GAMMA_RTOL, "passed": bool(rel <= GAMMA_RTOL)}
        out[name] = (float(sol.gamma), checks)
    sol, used, err = _solve_design(route, "RC", plants, None, structured)
    checks = {"route": used}
    sdh = max(out[f"SDH_{m}"][1]["riccati"]["riccati"] for m in MODES)
    if sol is None:
        checks.update(error=err, certificate={"passed": False}, bound={"passed": False})
        out["RC"] = (None, checks)
        return out
    checks["certificate"] = _certificate(sol)
    checks["bound"] = {"statement": "RC >= max(SDH): a common S satisfies each vertex's LMI", "max_SDH": sdh, "tolerance": GAMMA_RTOL, "passed": bool(sol.gamma >= sdh * (1 - GAMMA_RTOL))}
    out["RC"] = (float(sol.gamma), checks)
    return out


def _shifted_bound(plants, Q) -> float:
    """``max_i gamma_opt(A_i + q_ii/2 I)``: a lower bound of MJC for every ``Q`` (Riccati bisection)."""
    Qa = np.asarray(Q, dtype=float)
    n = plants[0].A.shape[0]
    return float(max(sdh_riccati_gamma(AugmentedPlant(p.A + (Qa[i, i] / 2.0) * np.eye(n), p.B, p.G, p.L, p.D), rtol=1e-7) for i, p in enumerate(plants)))


def _mjc(route: str, plants, Q, structured: dict | None) -> tuple[float | None, dict]:
    sol, used, err = _solve_design(route, "MJC", plants, Q, structured)
    checks: dict = {"route": used}
    if sol is None:
        checks.update(error=err, certificate={"passed": False}, bracket={"passed": False})
        return None, checks
    g = sol.gamma
    checks["certificate"] = _certificate(sol)
    try:
        opt = optimal_level(JumpSystem.from_plants(plants, Q), lmi6=False)
        lo, hi = opt.gamma_lower, opt.gamma
    except (SolverFailure, InfeasibleError) as exc:
        lo, hi, checks["bracket_error"] = float("nan"), float("nan"), str(exc)
    checks["bracket"] = {
        "method": "the optimum bracketed by two exact proofs (replication.mjls.optimal_level); the SDP's value must lie in it",
        "lower": float(lo),
        "upper": float(hi),
        "tolerance": GAMMA_RTOL,
        "passed": bool(lo * (1 - GAMMA_RTOL) <= g <= hi * (1 + GAMMA_RTOL)),
    }
    return float(g), checks


def _point(param: str, value: float, base: Parameters, static: dict | None, route: str, structured: dict | None) -> dict:
    """All four optima at ``param = value``, certified (``static``: the ``Q``-independent RC and SDH, solved once)."""
    params = variant(base, param, value)
    plants = augmented_plants(params)
    Q = params.Q_effective
    det = static if static is not None else _deterministic_designs(route, plants, structured)
    mjc, mjc_checks = _mjc(route, plants, Q, structured)
    point = {"value": float(value), **{name: det[name][0] for name in DESIGNS[:3]}, "MJC": mjc}
    checks = {name: det[name][1] for name in DESIGNS[:3]}
    checks["MJC"] = mjc_checks
    passed = [c["passed"] for design in checks.values() for c in design.values() if isinstance(c, dict)]
    point["certified"] = bool(passed and all(passed) and all(point[k] is not None for k in DESIGNS))
    if mjc is not None:  # the theorems of limits(), not part of the certification
        shifted = _shifted_bound(plants, Q)
        theory = {"shifted_lower_bound": shifted, "MJC >= max_i gamma_opt(A_i + q_ii/2 I)": bool(mjc >= shifted * (1 - GAMMA_RTOL))}
        if point["RC"] is not None:
            theory["MJC <= RC"] = bool(mjc <= point["RC"] * (1 + GAMMA_RTOL))
        checks["theory"] = theory
    point["checks"] = checks
    return point


def _evaluate_chunk(param: str, values: Sequence[float], base: Parameters, static: dict | None, route: str) -> dict:
    """The points of one chunk (runs in a worker). Compiled problems come from the per-process cache.

    Returns ``{"points": [...], "pid": ..., "compiles": ...}`` (problems compiled during the chunk).
    """
    before = dict(COMPILES)
    out = []
    for v in values:
        structured = None
        if route == "structured":
            # rho moves the null-space basis (nonlinearly): the structured problems are rebuilt there
            structured = _structured_problems(augmented_plants(variant(base, param, v)), beta=False) if param == "rho" else _structured_cached(param, base)
        out.append(_point(param, v, base, static, route, structured))
    return {"points": out, "pid": os.getpid(), "compiles": sum(COMPILES.values()) - sum(before.values())}


def _static(param: str, base: Parameters, route: str) -> dict | None:
    """RC and SDH for a sweep of ``Q`` (they do not depend on it): solved once, before the points."""
    if param not in ("q12", "q21"):
        return None
    plants = augmented_plants(base)
    return _deterministic_designs(route, plants, _structured_cached(param, base) if route == "structured" else None)


# --------------------------------------------------------------------------------------------
# the sweep


def _chunks(values: list, n: int) -> list[list]:
    k = max(1, min(len(values), n))
    return [list(map(float, c)) for c in np.array_split(np.asarray(values, dtype=float), k) if len(c)]


def sweep(
    param: str,
    values: Sequence[float],
    base: Parameters | None = None,
    backend: str = "loky",
    scheduler=None,
    n_jobs: int = 2,
    progress: Callable[[int, int], None] | None = None,
    *,
    route: str = "compiled",
) -> dict:
    """Certified optima of RC, SDH (folded, open) and MJC at each value of ``param``.

    Parameters
    ----------
    param : str
        ``"q12"``, ``"q21"``, ``"beta"`` or ``"rho"`` (see :func:`variant`).
    values : sequence of float
        Values of ``param`` (positive, finite); the points come back sorted by value.
    base : Parameters, optional
        The other parameters (default: as printed).
    backend : str
        ``"loky"`` (``joblib.Parallel(n_jobs, backend="loky")``), ``"dask"``
        (the same ``joblib.Parallel`` under ``joblib.parallel_config(backend="dask")``
        on a ``dask.distributed.Client``) or ``"sequential"`` (this process).
    scheduler : str or dask.distributed.Client, optional
        Dask scheduler address (or a client). ``None`` with ``backend="dask"``
        starts a ``LocalCluster`` of ``n_jobs`` single-threaded worker processes
        (and closes it). Remote workers need this package installed.
    n_jobs : int
        Workers (loky, local cluster) and number of chunks per :data:`CHUNKS_PER_JOB`.
    progress : callable, optional
        ``progress(done, total)`` after each chunk (points done, points in all).
    route : str
        ``"compiled"`` (default: :class:`CompiledLMI6`, compiled once per process),
        ``"structured"`` (:class:`StructuredLMI6`) or ``"rebuild"``
        (:func:`~replication.theorem.solve_lmi6` at every point); the same checks.

    Returns
    -------
    dict
        ``param``, ``values``, ``base`` (``beta``, ``rho``, ``Q``, reading changes),
        ``route``, ``solved_once`` (designs solved once for the whole sweep), ``points`` (a list of
        ``{value, RC, SDH_folded, SDH_open, MJC, certified, checks}`` sorted by value),
        ``certified`` (all points) and ``limits`` (:func:`limits`). Identical, number for
        number, whichever backend ran it.

    Raises
    ------
    ConfigError
        Named ``param``, ``values``, ``route``, ``backend``, ``n_jobs`` or ``scheduler``.
    """
    _check_param(param)
    if route not in ROUTES:
        raise ConfigError(f"route: {route!r} is not one of {', '.join(ROUTES)}")
    if backend not in BACKENDS:
        raise ConfigError(f"backend: {backend!r} is not one of {', '.join(BACKENDS)}")
    if isinstance(n_jobs, bool) or not isinstance(n_jobs, (int, np.integer)) or n_jobs < 1:
        raise ConfigError(f"n_jobs: must be a positive integer, got {n_jobs!r}")
    if scheduler is not None and backend != "dask":
        raise ConfigError(f"scheduler: only the dask backend uses a scheduler (backend is {backend!r})")
    try:
        vals = sorted(float(v) for v in values)
    except (TypeError, ValueError):
        raise ConfigError(f"values: must be numbers, got {values!r}") from None
    if not vals or any(not (math.isfinite(v) and v > 0) for v in vals):
        raise ConfigError(f"values: {param} needs positive finite values, got {list(values)!r}")
    if len(set(vals)) != len(vals):
        raise ConfigError(f"values: {param} has repeated values")
    base = default_parameters() if base is None else base
    for v in vals:
        variant(base, param, v)  # every point's Parameters validate before any work
    static = _static(param, base, route)
    chunks = _chunks(vals, n_jobs * CHUNKS_PER_JOB)
    total, done = len(vals), 0
    if progress:
        progress(0, total)
    results: list[dict] = []
    if backend == "sequential":
        for c in chunks:
            results.append(_evaluate_chunk(param, c, base, static, route))
            done += len(results[-1]["points"])
            if progress:
                progress(done, total)
    else:
        import joblib

        tasks = [joblib.delayed(_evaluate_chunk)(param, c, base, static, route) for c in chunks]

        def collect(parallel):
            nonlocal done
            for res in parallel(tasks):
                results.append(res)
                done += len(res["points"])
                if progress:
                    progress(done, total)

        if backend == "loky":
            collect(joblib.Parallel(n_jobs=int(n_jobs), backend="loky", return_as="generator"))
        else:
            from dask.distributed import Client, LocalCluster

            owned = []
            try:
                if scheduler is None:
                    cluster = LocalCluster(n_workers=int(n_jobs), threads_per_worker=1, processes=True, dashboard_address=None)
                    owned.append(cluster)
                    client = Client(cluster)
                    owned.insert(0, client)
                elif isinstance(scheduler, Client):
                    client = scheduler
                else:
                    try:
                        client = Client(scheduler, timeout=30)
                    except (OSError, TimeoutError, ValueError, TypeError) as exc:
                        raise ConfigError(f"scheduler: cannot connect to {scheduler!r} ({exc})") from None
                    owned.append(client)
                with joblib.parallel_config(backend="dask", client=client, wait_for_workers_timeout=60):
                    collect(joblib.Parallel(n_jobs=int(n_jobs), return_as="generator"))
            finally:
                for obj in owned:
                    obj.close()
    points = [p for chunk in results for p in chunk["points"]]
    LAST_STATS.clear()
    for chunk in results:
        w = LAST_STATS.setdefault(chunk["pid"], {"chunks": 0, "points": 0, "compiles": 0})
        w["chunks"] += 1
        w["points"] += len(chunk["points"])
        w["compiles"] += chunk["compiles"]
    result = {
        "param": param,
        "values": vals,
        "base": {"beta": base.beta, "rho": base.rho, "Q": [list(r) for r in base.Q], "reading": base.reading.changes()},
        "route": route,
        "solved_once": "RC, SDH (they do not depend on Q)" if param in ("q12", "q21") else "",
        "points": points,
        "certified": bool(all(p["certified"] for p in points)),
    }
    result["limits"] = limits(result, base)
    return result


# --------------------------------------------------------------------------------------------
# theory limits


def _approach(points, limit: float, end: str) -> dict:
    """How the sweep's MJC approaches ``limit`` at its ``end`` (``"low"`` or ``"high"``).

    Uses the end point and the points within a decade of it (at least its neighbour):
    the limit holds if the end lies above it within ``1e-4``, no more than 1 % away, and
    the gap shrinks towards the end. ``rate`` is the observed ``d log(gap) / d log(value)``
    between the end and its neighbour.
    """
    pts = [p for p in points if p["MJC"] is not None]
    if len(pts) < 2:
        return {"checked": False, "holds": False, "reason": "fewer than two MJC values"}
    inward = pts if end == "low" else pts[::-1]
    v0 = inward[0]["value"]
    tail = [p for p in inward if max(p["value"], v0) / min(p["value"], v0) <= 10.0]
    tail = tail if len(tail) >= 2 else inward[:2]
    gaps = [(p["MJC"] - limit) / limit for p in tail]
    monotone = all(a <= b * (1 + 1e-9) + 1e-12 for a, b in zip(gaps, gaps[1:]))
    rate = None
    if gaps[0] > 0 and gaps[1] > 0:
        rate = float(math.log(gaps[1] / gaps[0]) / math.log(tail[1]["value"] / tail[0]["value"]))
    return {
        "end_value": float(v0),
        "end_MJC": float(tail[0]["MJC"]),
        "rel_gap_at_end": float(gaps[0]),
        "rel_gaps_inwards": [float(g) for g in gaps],
        "observed_rate": rate,
        "from_above": bool(gaps[0] >= -GAMMA_RTOL),
        "gap_shrinks_towards_end": bool(monotone),
        "holds": bool(gaps[0] >= -GAMMA_RTOL and monotone and gaps[0] <= 1e-2),
    }


def limits(result: dict, base: Parameters | None = None) -> dict:
    """The theory limits and bounds of MJC for the sweep ``result``, computed and checked against its points.

    Limit values come from the Riccati equations (no SDP): ``SDH_open`` for
    ``q12 -> infinity``; the coupled-Riccati optimum with ``q12 = 0`` (folded
    absorbing) for ``q12 -> 0``; with ``q21 = 0`` (open absorbing) for
    ``q21 -> 0``. A limit ``holds`` if the sweep's end point lies above it within
    ``1e-4``, no more than 1 % away, and the gap shrinks towards that end over the
    points within a decade of it (see ``_approach``). The limits are computed for the
    as-printed coupling reading (``sum_j q_ij X_j``) only. The bounds ``MJC <= RC`` and
    ``MJC >= max_i gamma_opt(A_i + q_ii/2 I)`` are theorems (checked at every
    point); ``MJC >= max(SDH)`` and ``MJC >= min(SDH)`` are not, and are reported.
    """
    base = default_parameters() if base is None else base
    param, points = result["param"], result["points"]
    plants = augmented_plants(base)
    out: dict = {}
    if param in ("q12", "q21") and base.reading.coupling != "sum_j q_ij X_j":
        out[f"{param} limits"] = {"checked": False, "holds": False, "reason": f"coupling reading {base.reading.coupling!r}: the limits are derived for sum_j q_ij X_j"}
    elif param in ("q12", "q21"):
        sdh = {m: sdh_riccati_gamma(p) for m, p in zip(MODES, plants)}
        q12, q21 = base.Q[0][1], base.Q[1][0]
        if param == "q12":
            Q0 = np.array([[0.0, 0.0], [q21, -q21]])
            lim0 = optimal_level(JumpSystem.from_plants(plants, Q0), lmi6=False).gamma
            out["q12 -> infinity"] = {
                "statement": "instant deployment: X_1 -> X_2 and the q21 terms cancel, so MJC -> SDH_open (any q21)",
                "limit": float(sdh["open"]),
                **_approach(points, sdh["open"], "high"),
            }
            out["q12 -> 0"] = {
                "statement": "wings never open: mode 1 decouples into the folded ARE; MJC -> gamma_MJC(q12 = 0) >= SDH_folded",
                "limit": float(lim0),
                "SDH_folded": float(sdh["folded"]),
                "limit_above_SDH_folded": bool(lim0 >= sdh["folded"] * (1 - 1e-8)),
                **_approach(points, lim0, "low"),
            }
        else:
            Q0 = np.array([[-q12, q12], [0.0, 0.0]])
            lim0 = optimal_level(JumpSystem.from_plants(plants, Q0), lmi6=False).gamma
            out["q21 -> 0"] = {
                "statement": "open wing absorbing: X_2 solves the open ARE, mode 1 sees q12 X_2; MJC -> gamma_MJC(q21 = 0) >= SDH_open",
                "limit": float(lim0),
                "SDH_open": float(sdh["open"]),
                "limit_above_SDH_open": bool(lim0 >= sdh["open"] * (1 - 1e-8)),
                **_approach(points, lim0, "low"),
            }
            out["q21 -> infinity"] = {
                "statement": "(outside the range, not checked here) X_2 -> X_1 and MJC -> SDH_folded, slowly: measured 28.60, 22.23, 21.45, 21.39 at q21 = 10, 1e2, 1e3, 1e4",
                "limit": float(sdh["folded"]),
                "checked": False,
            }
    have = [p for p in points if p["MJC"] is not None and p["RC"] is not None and p["SDH_folded"] is not None and p["SDH_open"] is not None]

    def where(pred):
        return [p["value"] for p in have if not pred(p)]

    out["MJC <= RC"] = {"kind": "theorem (the RC pair satisfies the jump BRL with X_1 = X_2)", "fails_at": where(lambda p: p["MJC"] <= p["RC"] * (1 + GAMMA_RTOL))}
    out["MJC >= max_i gamma_opt(A_i + q_ii/2 I)"] = {
        "kind": "theorem (q_ij X_j >= 0 only adds to the output)",
        "fails_at": where(lambda p: p["checks"]["theory"]["MJC >= max_i gamma_opt(A_i + q_ii/2 I)"]),
    }
    out["MJC >= max(SDH)"] = {"kind": "not a theorem", "fails_at": where(lambda p: p["MJC"] >= max(p["SDH_folded"], p["SDH_open"]) * (1 - GAMMA_RTOL))}
    out["MJC >= min(SDH)"] = {"kind": "not a theorem (observed)", "fails_at": where(lambda p: p["MJC"] >= min(p["SDH_folded"], p["SDH_open"]) * (1 - GAMMA_RTOL))}
    for key in ("MJC <= RC", "MJC >= max_i gamma_opt(A_i + q_ii/2 I)", "MJC >= max(SDH)", "MJC >= min(SDH)"):
        out[key]["holds"] = not out[key]["fails_at"] and bool(have)
    return out


# --------------------------------------------------------------------------------------------
# command line


def add_parser(subparsers) -> argparse.ArgumentParser:
    """Add ``sweep`` to an argparse ``subparsers`` (``python -m replication sweep``)."""
    p = subparsers.add_parser("sweep", help="certified sweep of the RC, SDH and MJC optima over one parameter; writes sweep-<param>.json/.png/.svg")
    p.add_argument("--param", default="q12", help=f"parameter to sweep: {', '.join(PARAMS)} (default: q12)")
    p.add_argument("--points", default="9", help="number of points, at least 2 (default: 9)")
    p.add_argument("--backend", default="loky", help=f"{', '.join(BACKENDS)} (default: loky)")
    p.add_argument("--scheduler", default=None, help="Dask scheduler address (backend dask; default: a local cluster)")
    p.add_argument("--jobs", default="2", help="workers (default: 2)")
    p.add_argument("--out", default="figures", help="output directory (default: figures)")
    p.add_argument("--config", default=None, help="TOML file overriding the Note's parameters")
    p.set_defaults(func=main)
    return p


SECONDS_PER_POINT = 0.5
"""Computing time of one point of a sweep (all three designs, certified): measured, 2.7-4.9 s for 9 points
sequentially (``benchmarks/results/sweeps.json``, ``whole_sweep``)."""


def estimated_seconds(points: int, jobs: int) -> float:
    """Computing time of a sweep of ``points`` points on ``jobs`` workers, s (no more workers than cores count)."""
    return points * SECONDS_PER_POINT / max(1, min(jobs, os.cpu_count() or 1))


def _int_arg(name: str, text, least: int) -> int:
    try:
        value = int(str(text))
    except ValueError:
        raise ConfigError(f"{name}: must be an integer, got {text!r}") from None
    if value < least:
        raise ConfigError(f"{name}: must be at least {least}, got {value}")
    return value


def main(args) -> int:
    """``python -m replication sweep``: run a sweep, write ``DIR/sweep-<param>.json``, ``.png`` and ``.svg``.

    ``args`` is the namespace of :func:`add_parser` (or a list of command-line words).
    Exit status 0 if every point is certified, 1 otherwise.

    Raises
    ------
    ConfigError
        Named ``--param``, ``--points``, ``--backend``, ``--jobs``, ``--scheduler`` or ``--out``.
    """
    if not isinstance(args, argparse.Namespace):
        from .cli import CommandLineParser

        parser = CommandLineParser(prog="replicate")
        add_parser(parser.add_subparsers(dest="command", required=True))
        args = parser.parse_args(["sweep", *list(args)])
    if args.param not in PARAMS:
        raise ConfigError(f"--param: {args.param!r} is not one of {', '.join(PARAMS)}")
    points = _int_arg("--points", args.points, 2)
    jobs = check_workers("--jobs", _int_arg("--jobs", getattr(args, "jobs", 2), 1))
    check_size("--points", points, needed_seconds=estimated_seconds(points, jobs))
    if args.backend not in BACKENDS:
        raise ConfigError(f"--backend: {args.backend!r} is not one of {', '.join(BACKENDS)}")
    if args.scheduler is not None and args.backend != "dask":
        raise ConfigError(f"--scheduler: needs --backend dask (got {args.backend!r})")
    out = Path(args.out)
    if out.exists() and not out.is_dir():
        raise ConfigError(f"--out: {out} exists and is not a directory")
    from .parameters import load_config

    base = load_config(getattr(args, "config", None))
    import matplotlib

    matplotlib.use("Agg")
    start = time.perf_counter()
    result = sweep(args.param, grid(args.param, points), base=base, backend=args.backend, scheduler=args.scheduler, n_jobs=jobs, progress=CountBar(f"sweep {args.param}"))
    elapsed = time.perf_counter() - start
    out.mkdir(parents=True, exist_ok=True)
    stem = out / f"sweep-{args.param}"
    write_json(stem.with_suffix(".json"), result)
    from .figures import save, sweep_figure

    save(sweep_figure(result), stem)
    n_ok = sum(p["certified"] for p in result["points"])
    print(f"wrote {stem}.json/.png/.svg in {elapsed:.1f} s ({args.backend}): {n_ok} of {len(result['points'])} points certified")
    for key, lim in result["limits"].items():
        print(f"  {key}: {'holds' if lim.get('holds') else ('not checked' if lim.get('checked') is False else 'does NOT hold')}" + (f" (fails at {lim['fails_at']})" if lim.get("fails_at") else ""))
    return 0 if result["certified"] else 1
