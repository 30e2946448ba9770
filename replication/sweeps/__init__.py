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
A sweep solves its LMIs by the compiled route (``route="compiled"``,
:class:`~replication.sweeps.points.CompiledRoute`): :class:`CompiledLMI6`. LMI (6) is linear in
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

Two other routes are kept with the benchmark that measures them against this
one (``benchmarks/sweep_routes.py``, used by ``benchmarks/bench_sweeps.py``; a
route object is passed as ``route=`` and shares the checks above).
``structured``: ``StructuredLMI6``, the parametrisation by the physical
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

``rebuild``: :func:`~replication.theorem.solve_lmi6` at every point (the
baseline of the benchmark).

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

Layout
------
========================  ============================================================
module                    what
========================  ============================================================
``sweeps.lmi``            LMI (6) compiled once (:class:`CompiledLMI6`), the shared solve
``sweeps.points``         the model at a point, the route, the four certified optima
``sweeps.limits``         the theory limits and bounds (:func:`limits`)
``sweeps.study``          the sweep over a grid, on loky or Dask (:func:`sweep`)
========================  ============================================================

The command line is :mod:`replication.cli` (``replicate sweep``), the figure
:func:`replication.figures.sweep_figure`, the progress bar
:class:`replication.progress.CountBar`.
"""

from ..lazy import exports

__getattr__, __dir__, __all__ = exports(
    __name__,
    {
        ".choices": ("PARAMS", "RANGES", "BACKENDS", "STORED_POINTS", "STORED_READING_POINTS"),
        ".limits": ("limits",),
        ".lmi": (
            "FIRST_LADDER",
            "COMPILES",
            "CompiledLMI6",
        ),
        ".points": (
            "GAMMA_RTOL",
            "DESIGNS",
            "COMPILED",
            "grid",
            "variant",
            "design_plants",
            "CompiledRoute",
            "compiled_problem",
            "solve_compiled",
            "solve_design",
        ),
        ".study": (
            "ROUTES",
            "CHUNKS_PER_JOB",
            "LAST_STATS",
            "SECONDS_PER_POINT",
            "sweep",
            "study_inputs",
            "load_or_sweep",
            "estimated_seconds",
        ),
    },
)
