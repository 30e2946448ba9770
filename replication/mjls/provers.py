"""Provers: a candidate found in well-conditioned coordinates, checked exactly.

Each prover returns a checked proof or ``None``; ``None`` proves nothing either way
(a solver that fails, a candidate that does not pass the exact check). The Riccati
route solves Newton's method in coordinates where the solution is near the identity
(:class:`Frame`), which is also where its certificate is checked, exactly.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any, NamedTuple

import numpy as np

from ..errors import InfeasibleError, SolverFailure
from ..numerics import bounded_real
from ..numerics import certificates as cert
from ..numerics.adjoint import adjoint_farkas
from ..numerics.candidates import CENTER_MIN_MARGIN, centered_farkas, farkas_candidate, farkas_dual, preconditioner, yw_candidate
from ..numerics.newton import NewtonResult, continuation, coupled_lyapunov
from ..numerics.quotient import LIFT_DELTAS, QUOTIENT_PROOF, lift
from ..sdp import MULTIPRECISION, multiprecision_available, state_scaling

__all__ = [
    "coordinates",
    "prove_upper_by_lmi",
    "skipping_failures",
    "prove_lower_by_adjoint",
    "prove_lower_by_sdp",
    "prove_lower_by_brl",
    "BRL_OUTCOMES",
    "prove_upper_by_newton",
    "prove_lower",
    "prove_lower_on_quotient",
    "lifted_prover",
    "Lifted",
    "Frame",
    "walk",
    "lyapunov_frame",
    "EPSILONS",
]

EPSILONS = (1e-9, 1e-7, 1e-5)
"""Strictness of a Riccati certificate, tried in turn: the equation is solved with ``C^T C + eps X_0``
(``X_0`` the start, near the solution, so the term is relative in every direction); Eq. (4) is
then negative definite by about ``-eps X_0`` at the same level. The larger values are for stiff
closed loops, where the rounding of Eq. (4) is larger than ``1e-9 X_0``."""


def coordinates(modes, *X) -> list[np.ndarray]:
    """Coordinate systems ``x = T x_s`` to try an SDP in: where each ``X`` is the identity, then balanced.

    Parameters
    ----------
    modes : sequence of ``(A, ...)`` tuples
    *X : lists of (n, n) arrays or ``(T, X_s)`` pairs, or None
        A list of per-mode matrices gives :func:`~replication.numerics.candidates.preconditioner`;
        a pair ``(T, X_s)`` of a solution in coordinates ``T`` gives ``T`` composed with the
        preconditioner of ``X_s``, then ``T`` itself.
    """
    out = []
    for item in X:
        if item is None:
            continue
        try:
            if isinstance(item, tuple):
                T, Xs = item
                out += [T @ preconditioner(Xs), T]
            else:
                out.append(preconditioner(item))
        except np.linalg.LinAlgError:
            pass
    out.append(state_scaling([m[0] for m in modes]))
    return out


def prove_upper_by_lmi(raw, family, g: float, coords, lmi_modes=None, gains=None) -> cert.UpperProof | None:
    """An upper proof at ``g`` from the (Y, W) LMIs, trying each coordinate system in turn.

    ``lmi_modes`` and ``gains`` as in :func:`prove_lower` (analysis of given gains).
    """
    for T in coords:
        try:
            found = yw_candidate(raw if lmi_modes is None else lmi_modes, family, g, T)
        except (SolverFailure, np.linalg.LinAlgError):
            continue
        if found is not None:
            proof = cert.yw_proof(raw, family, g, *found, "(Y, W) LMIs at the largest margin (SDP, Clarabel)", T, gains)
            if proof is not None:
                return proof
    return None


def skipping_failures(prove: Callable[..., Any], below: bool) -> Callable[..., Any]:
    """``prove(g, *args)``, an SDP prover, not run again beyond a level where it found nothing: at or below it (``below``, an upper prover) or at or above it (a lower one).

    The (Y, W) LMIs' feasible set shrinks as the level falls, so an SDP that found no upper
    certificate at ``g`` (infeasible, or too thin for the exact check) finds none below it; the
    Farkas SDP's margin shrinks as the level rises, so one that found no lower certificate at ``g``
    finds none above it. This guides the search only: a level skipped is not claimed either way.
    Measured on the corpus: the analysis of given gains tried the (Y, W) LMIs 22 times, all near
    the gains' level and none with success (7.4 s; seed 163: 16 times, 6.2 s of its 9.8 s).
    """
    failed = -math.inf if below else math.inf

    def run(g: float, *args):
        nonlocal failed
        if (g <= failed) if below else (g >= failed):
            return None
        found = prove(g, *args)
        if found is None:
            failed = max(failed, g) if below else min(failed, g)
        return found

    return run


ADJOINT_METHOD = "trajectories of the adjoint system (Riccati and Lyapunov equations)"
"""The method of a lower proof from :func:`~replication.numerics.adjoint.adjoint_farkas`."""

MULTIPRECISION_SIZE = 40
"""Largest total size of the dual variables (sum over the modes) for which the multiprecision
solver is tried: its time grows fast (measured: about 1.5 s at 26, the Note's MJC analysis, and 60 s
at 75, three modes of six states)."""


def _dual_size(modes, family) -> int:
    n = modes[0][0].shape[0]
    return sum(n + m[2].shape[1] + m[3].shape[0] + n * len(family.couplings[i]) for i, m in enumerate(modes))


NEAR_FORMS = ("direct",)
"""The forms of the Farkas SDP (:data:`~replication.numerics.candidates.FARKAS_FORMS`) that :func:`prove_lower` tries by
default, near an optimum: the direct one alone. The Lagrangian form is faster, but near an optimum Clarabel often
returns it only ``AlmostSolved`` (measured on corpus seeds 163 and 274: 48 of 54 and 57 of 60 solves), so trying it
first there cost more than it saved; far above the optimum, where the engine asks whether any level is in reach
(:mod:`replication.mjls.synthesis`), both forms are tried, the Lagrangian first (corpus seed 122: 2.3 s against 5.2 s)."""


def prove_lower(raw, family, g: float, coords, lmi_modes=None, gains=None, solutions=(), forms=NEAR_FORMS) -> cert.LowerProof | None:
    """A lower proof at ``g``: the dual SDP's candidate checked exactly, trying each coordinate system.

    ``lmi_modes`` are the modes as the LMIs see them (the closed loop for an analysis family,
    with ``gains``); by default ``raw``. If Clarabel's candidates suggest infeasibility but none
    passes the exact check (its accuracy, about 1e-9, is not enough for stiff problems), and its
    dual optimum exceeds the solver's accuracy
    (:data:`~replication.numerics.candidates.CENTER_MIN_MARGIN`), the SDP is solved in its other
    form if ``forms`` has another (:data:`NEAR_FORMS` by default), and the last such candidate is
    moved to the center of the dual set in double precision, in its own coordinates
    (:func:`~replication.numerics.candidates.centered_farkas`); then, only if asked for
    (:func:`replication.sdp.multiprecision_available`), the multiprecision solver
    (:data:`replication.sdp.MULTIPRECISION`) is tried once,
    in the first coordinates that gave a candidate, for problems up to :data:`MULTIPRECISION_SIZE`.
    """
    return prove_lower_by_adjoint(raw, family, g, coords, lmi_modes, gains, solutions) or prove_lower_by_sdp(raw, family, g, coords, lmi_modes, gains, forms)


def prove_lower_by_adjoint(raw, family, g: float, coords, lmi_modes=None, gains=None, solutions=()) -> cert.LowerProof | None:
    """The first part of :func:`prove_lower`: the closed-form candidates of :func:`~replication.numerics.adjoint.adjoint_farkas` (no SDP), checked exactly."""
    modes = raw if lmi_modes is None else lmi_modes
    if family.w is None or len(set(family.w)) == family.N:  # not for a W shared by several modes
        for T in coords:
            for Z in adjoint_farkas(modes, family, g, T, solutions):
                proof = cert.lower_proof(raw, family, g, Z, ADJOINT_METHOD, T, gains)
                if proof is not None:
                    return proof
    return None


def prove_lower_by_sdp(raw, family, g: float, coords, lmi_modes=None, gains=None, forms=NEAR_FORMS) -> cert.LowerProof | None:
    """The second part of :func:`prove_lower`: the dual SDP's candidates (its forms, centered, multiprecision if asked for), checked exactly."""
    modes = raw if lmi_modes is None else lmi_modes
    sdp = "dual SDP" if gains is None else "dual SDP in Y_i = X_i^-1"  # given gains: the (Y, W) LMIs with the gains fixed
    suggested = None
    for T in coords:
        beyond = None  # the last candidate that suggests infeasibility beyond the solver's accuracy
        for form in forms:
            try:
                Z, margin = farkas_dual(modes, family, g, T, form)
            except (SolverFailure, np.linalg.LinAlgError):
                continue  # the other form
            if Z is None:
                break  # the SDP's optimum says g is in reach (the forms share it)
            proof = cert.lower_proof(raw, family, g, Z, f"{sdp} (Clarabel)", T, gains)
            if proof is not None:
                return proof
            suggested = T if suggested is None else suggested
            if margin < CENTER_MIN_MARGIN:
                break  # nothing beyond the solver's accuracy: no other form, no centering
            beyond = Z
        centered = None if beyond is None else centered_farkas(modes, family, g, beyond, T)  # the point moved to the center of the dual set
        if centered is not None:
            proof = cert.lower_proof(raw, family, g, centered, f"{sdp} (Clarabel), centered by Newton's method on the barrier", T, gains)
            if proof is not None:
                return proof
    if suggested is not None and multiprecision_available() and _dual_size(modes, family) <= MULTIPRECISION_SIZE:
        try:
            Z = farkas_candidate(modes, family, g, suggested, solvers=(MULTIPRECISION,))
        except (SolverFailure, np.linalg.LinAlgError):
            return None
        if Z is not None:
            return cert.lower_proof(raw, family, g, Z, f"{sdp} ({MULTIPRECISION}, multiprecision)", suggested, gains)
    return None


BRL_METHOD = "dual SDP in X_i (Clarabel)"
"""The method of a lower proof from :func:`prove_lower_by_brl`."""


BRL_OUTCOMES = ("proven", "in reach", "not solved", "not proven")
"""What :func:`prove_lower_by_brl` found: a proof; the SDP's optimum not positive (``g`` is in reach, as far as it can
tell); Clarabel solved it in no coordinate system; or candidates that did not pass the exact check."""


def prove_lower_by_brl(raw, Q, gains, g: float, coords, closed) -> tuple[cert.LowerProof | None, str]:
    """A lower proof at ``g`` for given gains from the Farkas SDP of the bounded real lemma (4) (:mod:`replication.numerics.bounded_real`), trying each coordinate system.

    ``raw`` the system as given, ``closed`` its closed loop under ``gains`` (floats, for the SDP).
    The SDP is smaller than :func:`prove_lower_by_sdp`'s with the gains fixed: its dual variables
    have no output and no coupling blocks.

    Returns
    -------
    (LowerProof or None, str)
        The proof, and the outcome (:data:`BRL_OUTCOMES`), which guides what the analysis of given
        gains tries next (:func:`replication.mjls.analysis.attenuation_level`).
    """
    solved = False
    for T in coords:
        try:
            Z, _ = bounded_real.farkas_candidate(closed, Q, g, T)
        except (SolverFailure, np.linalg.LinAlgError):
            continue
        if Z is None:
            return None, "in reach"  # the SDP's optimum says g is in reach
        proof = bounded_real.lower_proof(raw, Q, gains, g, Z, BRL_METHOD, T)
        if proof is not None:
            return proof, "proven"
        solved = True
    return None, "not proven" if solved else "not solved"


def prove_lower_on_quotient(quotient, family, g: float, solutions=(), near=None) -> cert.LowerProof | None:
    """A lower proof at ``g`` from the exact quotient by the stable unobservable modes (:func:`~replication.numerics.quotient.stable_unobservable_quotient`).

    The quotient's LMIs hold for any solution of the full ones after a congruence, so a Farkas
    certificate of the quotient (:func:`prove_lower`, checked exactly on the quotient's exact data)
    proves ``g`` out of reach for the full problem; the proof is recorded as such
    (:data:`~replication.numerics.quotient.QUOTIENT_PROOF`, no coordinates of the full problem).
    """
    proof = prove_lower([quotient.exact], family, g, coordinates([quotient.floats], near), [quotient.floats], solutions=solutions)
    if proof is None:
        return None
    removed = f"{quotient.removed} stable unobservable mode{'s' if quotient.removed > 1 else ''}"
    return proof._replace(method=f"{proof.method}, on the quotient by {removed}", proof=QUOTIENT_PROOF, T=None)


def prove_upper_by_newton(frame, g: float, certify) -> cert.UpperProof | None:
    """An upper proof at ``g`` from Newton's method in ``frame``: each strictness of :data:`EPSILONS` in turn.

    ``certify(X, eps)`` turns a solution (coordinates ``frame.T``) into a checked proof or ``None``.
    Every solution found is kept in ``frame.solutions`` (warm starts for later levels).
    """
    if frame is None:
        return None
    for eps in EPSILONS:
        r = frame.solve(g, frame.nearest(g), eps)
        if r.X is not None:
            frame.solutions.append((g, r.X))
            found = certify(r.X, eps)
            if found is not None:
                return found
    return None


class Lifted(NamedTuple):
    """The provers of :func:`lifted_prover`: ``upper(g)``, and the quotient frame's ``above(g)`` and ``near(g)``."""

    upper: Callable[[float], cert.UpperProof | None]
    above: Callable[[float], list]
    near: Callable[[float], tuple | None]


def lifted_prover(raw, Q, quotient, build: Callable[[], tuple], what: str) -> Lifted:
    """``upper(g)``: upper proofs of a one-mode problem from its quotient by the stable unobservable modes.

    ``build()`` returns ``(frame, gains)`` for the quotient: its :class:`Frame` (walked on the first
    call only) and ``gains(T, X_s, g)``, the full problem's gains for a quotient solution (``X_s`` a list of one matrix). Each
    solution of Newton's method on the quotient is lifted
    (:func:`~replication.numerics.quotient.lift`, ``delta`` each of
    :data:`~replication.numerics.quotient.LIFT_DELTAS` times the strictness) and checked exactly
    on the full data ``raw`` (:func:`~replication.numerics.certificates.upper_proof`). A failure to
    build the quotient's frame (its data are rounded: nothing is claimed from it) gives no proofs.
    ``above(g)`` is the quotient frame's :meth:`Frame.above` and ``near(g)`` its solution nearest
    ``g`` with its coordinates, for the lower proofs of the quotient (:func:`prove_lower_on_quotient`).
    """
    built: list = []

    def walked() -> tuple:
        if not built:
            try:
                built.append(build())
            except (SolverFailure, InfeasibleError, np.linalg.LinAlgError):
                built.append((None, None))
        return built[0]

    def above(g: float) -> list:
        frame = walked()[0]
        return [] if frame is None else frame.above(g)

    def near(g: float) -> tuple | None:
        frame = walked()[0]
        return None if frame is None else (frame.T, frame.nearest(g))

    def upper(g: float) -> cert.UpperProof | None:
        frame, gains = walked()

        def certify(X, eps):
            K = gains(frame.T, X, g)
            A_cl = raw[0][0] + raw[0][1] @ K[0]
            for d in LIFT_DELTAS:
                T, X_lifted = lift(quotient, A_cl, frame.T, X[0], d * eps)
                method = f"{what} (C^T C + {eps:.0e} X) of the quotient by the stable unobservable modes, lifted (X = P^T X_r P + delta Z)"
                proof = cert.upper_proof(raw, Q, K, [X_lifted], g, method, T)
                if proof is not None:
                    return proof
            return None

        return prove_upper_by_newton(frame, g, certify)

    return Lifted(upper, above, near)


class Frame(NamedTuple):
    """Newton's method in the coordinates ``x = T x_s`` where its solutions are near the identity.

    Attributes
    ----------
    T : (n, n) array
    solve : callable
        ``solve(gamma, X0, eps) -> NewtonResult`` in those coordinates.
    solutions : list of (gamma, X_s)
        Every solution found, for warm starts (mutable, appended to).
    boundary : float
        Where Newton's method, warm-started, stopped converging (an estimate of the level).
    """

    T: np.ndarray
    solve: Callable[..., NewtonResult]
    solutions: list
    boundary: float

    def nearest(self, g: float) -> np.ndarray:
        """The solution at the level closest to ``g``."""
        return min(self.solutions, key=lambda s: abs(np.log(s[0] / g)) if np.isfinite(s[0]) else np.inf)[1]

    def above(self, g: float, k: int = 2) -> list[tuple[np.ndarray, list]]:
        """Solutions at the ``k`` lowest levels above ``g`` as ``(T, X_s)`` pairs, for :func:`~replication.numerics.adjoint.adjoint_farkas`.

        The adjoint candidate at ``g`` is the stronger the closer its solution's level is to the
        optimum; where the Hamiltonian reaches the imaginary axis there, it must be within about
        the square of ``g``'s relative distance. So the levels where Newton's method converges
        are bisected (geometrically) between ``g`` and the lowest solution known above it, until
        the interval is below that square (the distance of its lower end to ``g`` standing for
        ``g``'s), :data:`BISECTION_RTOL`, or :data:`BISECTIONS` solves. Every solution found is kept.
        """
        known = sorted((s for s in self.solutions if s[0] > g), key=lambda s: s[0])
        if not known:
            return []
        lo, hi = g, known[0][0]
        for _ in range(BISECTIONS):
            if hi / lo - 1.0 <= max(BISECTION_RTOL, (lo / g - 1.0) ** 2):  # close enough for the distance of g below the boundary
                break
            mid = float(np.sqrt(lo * hi))
            r = self.solve(mid, self.nearest(mid), 0.0)
            if r.X is None:
                lo = mid
            else:
                hi = mid
                self.solutions.append((mid, r.X))
                known.insert(0, (mid, r.X))
        return [(self.T, X) for _, X in known[:k]]


BISECTIONS = 24
"""Most Newton solves of one :meth:`Frame.above` (each halves the logarithmic distance to the boundary)."""

BISECTION_RTOL = 1e-11
"""Relative width at which :meth:`Frame.above` stops bisecting (near the floor of Newton's method's rounding)."""


def walk(make_solver: Callable[[np.ndarray], Callable[..., NewtonResult]], X_inf: list, gamma0: float, n: int, T0: np.ndarray | None = None) -> Frame | None:
    """Continuation twice: coarsely in the coordinates ``T0``, then finely where the solution is ``I``.

    Parameters
    ----------
    make_solver : callable
        ``make_solver(T)`` returns ``solve(gamma, X0, eps)`` for the problem in coordinates ``T``.
    X_inf : list of arrays
        The solution of the limit ``gamma = inf``, original coordinates.
    gamma0 : float
        First level of the coarse walk.
    n : int
        States.
    T0 : (n, n) array, optional
        Coordinates of the coarse walk (default the original ones): for a stiff or badly scaled
        problem, where ``X_inf`` is near the identity (:func:`~replication.numerics.candidates.preconditioner`),
        so that Newton's steps and its floating-point stability test are well conditioned.

    Returns
    -------
    Frame or None
        ``None`` if no level could be solved.
    """
    T0 = np.eye(n) if T0 is None else T0
    start0 = [T0.T @ x @ T0 for x in X_inf]
    coarse = continuation(lambda g, X0: make_solver(T0)(g, X0), start0, gamma0, rtol=1e-3)
    if coarse is None:
        return None
    try:
        T = T0 @ preconditioner(coarse.X)
    except np.linalg.LinAlgError:
        T = T0
    solve = make_solver(T)
    R = np.linalg.solve(T0, T)  # x_s0 = R x_s: a solution X0 in T0's coordinates is R^T X0 R in T's
    start = [R.T @ x @ R for x in coarse.X]
    fine = continuation(lambda g, X0: solve(g, X0), start, coarse.gamma, step=2e-3)
    solutions = [(np.inf, [T.T @ x @ T for x in X_inf])]
    if fine is None:
        return Frame(T, solve, solutions + [(coarse.gamma, start)], coarse.gamma)
    return Frame(T, solve, solutions + [(fine.gamma, fine.X)], fine.gamma)


def lyapunov_frame(A: list, Q) -> np.ndarray | None:
    """Coordinates ``x = T x_s`` in which the solution of the coupled Lyapunov equations ``L_i(X) = -I`` is the identity.

    In these coordinates a mean-square stable but stiff or badly scaled closed loop becomes
    contractive (``F_s^T + F_s`` is negative on average), so the floating-point steps that follow
    are well conditioned; ``None`` if the equations cannot be solved to a positive definite ``X``.
    """
    n = A[0].shape[0]
    try:
        with np.errstate(all="ignore"):
            X = coupled_lyapunov(A, Q, [-np.eye(n)] * len(A))
        if not all(np.all(np.isfinite(x)) for x in X):
            return None
        return preconditioner(X)
    except np.linalg.LinAlgError:
        return None
