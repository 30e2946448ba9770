"""The regulator solution that starts the Newton walk, or a proof that no level is achievable.

The search for the optimum (:mod:`.synthesis`) starts from the stabilizing solution
of the coupled regulator equations. Where the system has none, it says so only
with a proof (the Engine chapter, "No level at all"):

* :func:`stabilizability`: the exact obstructions of
  :mod:`replication.numerics.stability`, cheap enough for every call;
* :func:`raise_if_unstabilizable`: the Farkas certificate of the stabilization
  LMIs (:mod:`replication.numerics.stabilization`), tried once the regulator
  iteration has not stabilized the system in :data:`QUICK_SWEEPS` sweeps;
* :func:`regulator_solution`: the iteration, then the (Y, W) LMIs at a very
  large level for a stabilizing gain, and if none, a Farkas certificate that
  no level up to that one is achievable.
"""

from __future__ import annotations

import numpy as np

from ..errors import InfeasibleError, SolverFailure
from ..numerics import certificates as cert
from ..numerics.candidates import FARKAS_FORMS
from ..numerics.newton import NewtonResult, coupled_lyapunov, newton, stabilizing_lqr
from ..numerics.stability import Obstruction, common_obstruction, exact_generator, uncontrollable_obstruction
from ..numerics.stabilization import unstabilizable
from .provers import coordinates, prove_lower, prove_upper_by_lmi
from .system import JumpSystem

__all__ = ["LQR_RTOL", "QUICK_SWEEPS", "UPPER_TRIES", "stabilizability", "obstruction_error", "raise_if_unstabilizable", "lqr_from_lmi", "regulator_solution"]

LQR_RTOL = 1e-8
"""Residual to which the regulator solution is computed: it only starts the continuation in gamma,
whose every step converges by its own residual (measured: Kleinman's iteration from an LMI gain can
stall at 6e-11, above the default 1e-11)."""


def stabilizability(system: JumpSystem, common: bool = False) -> Obstruction | None:
    """A proof that no linear state feedback makes the system stable, or ``None`` (no such proof: not a claim either way).

    Two exact tests (:mod:`replication.numerics.stability`), cheap enough for every call:

    * in every mode, ``(A_i + q_ii/2 I, B_i)`` stabilizable (Eq. (4)'s (1,1) block contains
      ``(A_i + B_i K_i + q_ii/2 I)^T X_i + X_i (...)`` plus positive terms): the controllable
      subspace over the rationals, the uncontrollable part's characteristic polynomial by the
      Routh-Hurwitz criterion (:func:`~replication.numerics.stability.uncontrollable_obstruction`);
      for one common gain and no coupling (``common``), ``(A_i, B_i)`` stabilizable in every mode;
    * for mode-dependent gains, the part of the state that no mode's input reaches is
      mean-square stable (:func:`~replication.numerics.stability.common_obstruction`).

    ``None`` does not prove stabilizability; a certified level does. When the search finds no
    stabilizing gain, :func:`~replication.mjls.synthesize` also tries the Farkas certificate of the stabilization LMIs
    (:func:`~replication.numerics.stabilization.unstabilizable`).

    Example
    -------
    >>> sys = JumpSystem(A=[[1.0, 0.0], [0.0, -1.0]], B=[[0.0], [1.0]], G=[[1.0], [1.0]], C=[[1.0, 0.0], [0.0, 0.0]], D=[[0.0], [1.0]], Q=[[0.0]])
    >>> stabilizability(sys).mode, stabilizability(sys).eigenvalues
    (0, [(1+0j)])
    """
    Qe = exact_generator(system.Q)
    for i, m in enumerate(system.modes):
        shift = 0 if common else Qe[i][i] / 2
        found = uncontrollable_obstruction(m.A, m.B, shift, i)
        if found is not None:
            return found
    if common or system.N == 1:
        return None
    return common_obstruction([m.A for m in system.modes], [m.B for m in system.modes], system.Q)


def obstruction_error(found: Obstruction, common: bool) -> InfeasibleError:
    """The :class:`InfeasibleError` that states the exact obstruction ``found`` (:func:`stabilizability`), with it as ``exc.proof``."""
    if found.mode is None:
        eigs = "; ".join(f"mode {i + 1}: " + ", ".join(f"{complex(e):.6g}" for e in row) for i, row in enumerate(found.eigenvalues))
        err = InfeasibleError(
            "system: no state feedback makes the system mean-square stable, so no level is achievable: the part of the state that no mode's input reaches "
            f"(eigenvalues {eigs}) is not mean-square stable (proof: {found.proof})"
        )
        err.proof = found
        return err
    i = found.mode + 1
    what = f"A_{i}" if common else f"A_{i} + q_{i}{i}/2 I"
    eigs = ", ".join(f"{complex(e):.6g}" for e in found.eigenvalues)
    err = InfeasibleError(
        f"system: no linear state feedback makes the system {'stable in every mode' if common else 'mean-square stable'}, so no level is achievable: "
        f"in mode {i} the eigenvalue(s) {eigs} of {what} are not controllable from B_{i} and not in the open left half-plane (proof: {found.proof})"
    )
    err.proof = found
    return err


QUICK_SWEEPS = 20
"""Sweeps of the regulator iteration before the Farkas certificate of the stabilization LMIs is tried
(:func:`raise_if_unstabilizable`); the iteration then restarts with its full number. Measured on the
corpus: of the problems it stabilizes, all but 6 of 300 within 20 sweeps; the others within 11 Newton
steps after up to 200 sweeps. A problem that is not stabilizable spent up to 183 sweeps (3.3 s) before."""


def raise_if_unstabilizable(system: JumpSystem) -> None:
    """:class:`InfeasibleError` if the Farkas certificate of the stabilization LMIs proves that no mode-dependent gains stabilize the system.

    See :func:`~replication.numerics.stabilization.unstabilizable`.
    """
    raw = system.modes
    found = unstabilizable([m.A for m in raw], [m.B for m in raw], system.Q)
    if found is None:
        return
    where = "" if len(found.support) == system.N else f"; the certificate lives on mode{'s' if len(found.support) > 1 else ''} {', '.join(str(i + 1) for i in found.support)}"
    err = InfeasibleError(f"system: no mode-dependent linear state feedback makes the system mean-square stable, so no level is achievable ({found.proof}{where})")
    err.proof = found
    raise err


UPPER_TRIES = (1.0, 1e-1, 1e-2)
"""The levels, relative to ``1e6 |G| |C|``, at which the (Y, W) LMIs are tried for a stabilizing gain when the
regulator iteration finds none (measured: corpus seed 274 is certified at 1e-1 and not at 1)."""


def lqr_from_lmi(system: JumpSystem, modes, L, reason: str) -> NewtonResult:
    """The regulator solution from a stabilizing gain of the (Y, W) LMIs, or a proof that none is in reach.

    When the Lyapunov-type iteration finds no mean-square stabilizing gain (and the Farkas
    certificate of the stabilization LMIs proved nothing, :func:`raise_if_unstabilizable`), the
    (Y, W) LMIs at a very large level (they then ask for stabilization only; :data:`UPPER_TRIES`)
    are solved; their gain starts Kleinman's iteration. If they are infeasible there (the
    stabilization certificate is degenerate on the boundary of stabilizability), a Farkas
    certificate that no level up to that one is achievable: :class:`InfeasibleError` with the proof.
    """
    raw = system.modes
    family = cert.mode_dependent(system.Q)
    scale = max(np.linalg.norm(m.G, 2) * max(np.linalg.norm(m.C, 2), 1e-300) for m in raw)
    big = 1e6 * max(scale, 1e-300)
    coords = coordinates(raw)
    for level in UPPER_TRIES:  # the largest level can fail on its own rounding (a tiny disturbance term): then lower ones
        proof = prove_upper_by_lmi(raw, family, big * level, coords)
        if proof is not None:
            break
    if proof is None:
        for level in (big, big / 1e2, big / 1e4):
            lower = prove_lower(raw, family, level, coords, forms=FARKAS_FORMS)  # far above any optimum: both forms, the faster first
            if lower is not None:
                err = InfeasibleError(
                    f"system: no mode-dependent linear state feedback reaches the level {level:.3g} ({lower.proof}); whether one stabilizes the system at a higher level is not decided "
                    f"(no stabilizing gain was found: {reason})"
                )
                err.proof = lower
                raise err
        raise SolverFailure(f"system: no mean-square stabilizing state feedback was found ({reason}), and the (Y, W) LMIs decide neither way at {big:.3g}")
    K0 = [k + f for k, f in zip(proof.gains, L)]  # gains of the normalized system
    A = [m.A + m.B @ k for m, k in zip(modes, K0)]
    P = [m.C.T @ m.C + k.T @ (m.D.T @ m.D) @ k for m, k in zip(modes, K0)]
    X0 = coupled_lyapunov(A, system.Q, [-p for p in P])
    S = [-m.B @ np.linalg.solve(m.D.T @ m.D, m.B.T) for m in modes]
    r = newton([m.A for m in modes], S, [m.C.T @ m.C for m in modes], system.Q, X0, rtol=LQR_RTOL)
    if r.X is None:
        raise SolverFailure(f"system: Kleinman's iteration from the stabilizing gain of the (Y, W) LMIs does not converge ({r.reason})")
    return r


def regulator_solution(system: JumpSystem, modes, L) -> NewtonResult:
    """The stabilizing solution of the coupled regulator equations of the normalized ``modes``, or :class:`InfeasibleError` with a proof.

    Parameters
    ----------
    system : JumpSystem
        The system as the proofs see it.
    modes, L : list
        :meth:`JumpSystem.normalized` of ``system``: the modes with ``D_i^T C_i = 0`` and the
        feedback that normalized them.

    Returns
    -------
    NewtonResult
        With ``X`` set (converged, stabilizing).

    Raises
    ------
    InfeasibleError
        With the proof as ``exc.proof`` (:func:`raise_if_unstabilizable`, :func:`lqr_from_lmi`).
    SolverFailure
        If neither a stabilizing gain nor a proof is found.
    """
    regulator = ([m.A for m in modes], [m.B for m in modes], [m.D.T @ m.D for m in modes], [m.C.T @ m.C for m in modes], system.Q)
    lqr = stabilizing_lqr(*regulator, sweeps=QUICK_SWEEPS, rtol=LQR_RTOL)
    if lqr.X is None:
        raise_if_unstabilizable(system)
        if lqr.steps == QUICK_SWEEPS:  # out of sweeps, not a Riccati failure: the full iteration
            lqr = stabilizing_lqr(*regulator, rtol=LQR_RTOL)
    if lqr.X is None:
        lqr = lqr_from_lmi(system, modes, L, lqr.reason)
    return lqr
