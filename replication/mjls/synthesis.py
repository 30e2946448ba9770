"""State-feedback H-infinity synthesis for a jump system: the Theorem, bracketed by two proofs.

The optimum is the infimum of the levels ``gamma`` that some state feedback
achieves: mode-dependent gains ``u = K_i x`` (the Theorem, LMI (6)), or with
``common=True`` one gain and one Lyapunov matrix for every mode (the
quadratic design RC, deterministic). It is bracketed by a certificate that
``gamma`` is achieved and a Farkas certificate that ``gamma_lower`` is not,
both checked in exact arithmetic (:mod:`replication.numerics.certificates`),
``gamma / gamma_lower - 1 <= rtol``. The search is guided by Newton's method
on the coupled Riccati equations (:mod:`replication.numerics.newton`), and the
Theorem's LMI (6), solved once as an SDP, is held against the bracket.
"""

from __future__ import annotations

import warnings
from typing import NamedTuple

import numpy as np

from ..augmentation import AugmentedPlant
from ..errors import ConfigError, InfeasibleError, SolverFailure
from ..numerics import certificates as cert
from ..numerics.candidates import preconditioner, yw_candidate
from ..numerics.center import analytic_center
from ..numerics.deflation import ANTISTABLE_PROOF, antistable_gains, antistable_level, antistable_lower_proof, cross_term_only
from ..numerics.newton import NewtonResult, continuation, newton, stabilizing_lqr
from ..numerics.quotient import stable_unobservable_quotient
from ..sdp import state_scaling
from ..theorem import solve_lmi6
from . import reduction
from .analysis import Level, attenuation_level
from .bracket import RTOL, Bracket, WideBracketWarning, bracket, level_up, nonnegative, relative_width
from .provers import coordinates, lifted_prover, prove_lower, prove_lower_by_adjoint, prove_lower_by_sdp, prove_lower_on_quotient, prove_upper_by_lmi, prove_upper_by_newton, skipping_failures, walk
from .regulator import LQR_RTOL, obstruction_error, regulator_solution, stabilizability
from .scaling import balanced, unscaled_gains, unscaled_level, unscaled_lower, unscaled_upper, unscaled_X
from .scaling import unscaled_errors as _unscaled_errors
from .system import JumpSystem

__all__ = ["Synthesis", "synthesize", "Optimum", "optimal_level", "lmi6_estimate", "FACTOR", "stabilizability"]

FACTOR = 1.01
"""Default ``gamma_design / gamma``: gains at the optimum blow up, so they are designed slightly above."""


class Synthesis(NamedTuple):
    """An optimal level between two proofs, and gains designed above it.

    Attributes
    ----------
    gamma : float
        The optimum, certified: the smallest level at which a certificate was found (gains and
        ``X_i`` satisfying Eq. (4), so ``S_i = X_i^-1`` satisfies LMI (6)), checked exactly.
    gamma_lower : float
        Proven not achievable by any state feedback of the kind designed (Farkas certificate,
        checked exactly); ``gamma / gamma_lower - 1 <= rtol``.
    gains : list of (m, n) arrays
        ``K_i``, designed at ``gamma_design`` (the same array in every mode if ``common``).
    gamma_design : float
        ``factor * gamma``, or the level asked for.
    gains_level : Level
        The certified Markov-jump level of ``gains`` (:func:`attenuation_level`; its ``width``
        may exceed ``rtol`` for very stiff closed loops, see there).
    upper_proof : UpperProof
    lower_proof : LowerProof
    common : bool
        One gain and one Lyapunov matrix for every mode (quadratic design).
    estimates : dict
        What guided the search: ``"newton"`` (where Newton's method on the coupled Riccati
        equations stopped converging), ``"lmi6"`` (the Theorem's LMI (6) solved as an SDP, or
        the reason it failed), each ``None`` if not computed.
    X : list of (n, n) arrays
        Riccati (or LMI) solution at ``gamma_design`` behind the gains.
    design_proof : UpperProof or None
        For ``common``: the quadratic certificate (one ``X``, Eq. (4) in every mode without
        coupling) that the gain achieves ``gamma_design``, checked exactly; ``None`` otherwise
        (``gains_level`` certifies mode-dependent gains).
    """

    gamma: float
    gamma_lower: float
    gains: list
    gamma_design: float
    gains_level: Level
    upper_proof: cert.UpperProof
    lower_proof: cert.LowerProof
    common: bool
    estimates: dict
    X: list
    design_proof: cert.UpperProof | None = None

    @property
    def width(self) -> float:
        """``gamma / gamma_lower - 1``: at most ``rtol``, unless a wider bracket was returned (``strict=False``)."""
        return relative_width(self.gamma, self.gamma_lower)

    @property
    def proofs(self) -> dict:
        """The names of the proofs behind ``gamma`` and ``gamma_lower`` (for ``results.json``)."""
        return {"upper": f"{self.upper_proof.proof}; found by {self.upper_proof.method}", "lower": f"{self.lower_proof.proof}; found by {self.lower_proof.method}"}


def hinf_solver(modes, L, Q):
    """``make(T)``: Newton on the coupled H-infinity Riccati equations, in coordinates ``T``.

    ``modes`` are normalized (``D_i^T C_i = 0``, :meth:`JumpSystem.normalized`) and ``L`` the
    feedback that normalized them. ``make(T)(gamma, X0, eps)`` solves, in ``x = T x_s``,
    ``A_i^T X_i + X_i A_i + sum_j q_ij X_j + C_i^T C_i + eps X0_i + X_i (gamma^-2 G_i G_i^T - B_i R_i^-1 B_i^T) X_i = 0``
    (``gamma = inf``: the regulator equation). With a feedthrough ``F_i`` it is the
    full-information equation with ``N_i = [D_i, F_i]``, ``R_i(gamma) = N_i^T N_i - diag(0, gamma^2 I)``
    and ``[B_i, G_i]``: ``A_i^T X_i + X_i A_i + sum_j q_ij X_j + C_i^T C_i - (X_i [B_i, G_i] + C_i^T N_i) R_i^-1 (...)^T = 0``,
    which needs ``gamma`` above the part of ``F_i`` that no input cancels (else no solution at
    ``gamma``). ``make.gains(T, X, gamma)`` are the central gains of LMI (5) (the first ``m`` rows of
    ``-R_i^-1 ([B_i, G_i]^T X_i + N_i^T C_i)``) minus ``L_i``, in the original coordinates.
    """

    def make(T):
        data = cert.scale_modes(modes, T)
        A = [m[0] for m in data]
        GG = [m[2] @ m[2].T for m in data]
        BRB = [m[1] @ np.linalg.solve(m[4].T @ m[4], m[1].T) for m in data]
        P = [m[3].T @ m[3] for m in data]
        through = any(m[5] is not None for m in data)

        def solve(gamma, X0, eps=0.0):
            if not np.isfinite(gamma):
                S, Ah, Ph = [-b for b in BRB], A, P
            elif not through:
                S, Ah, Ph = [g / gamma**2 - b for g, b in zip(GG, BRB)], A, P
            else:
                terms = [_full_information(m, gamma) for m in data]
                if any(t is None for t in terms):
                    return NewtonResult(None, 0, float("nan"), float("nan"), f"gamma = {gamma:.6g} is below the feedthrough's level")
                Ah, S, Ph = (list(x) for x in zip(*terms))
            return newton(Ah, S, [p + eps * x for p, x in zip(Ph, X0)] if eps else Ph, Q, X0)

        return solve

    def gains(T, X, gamma):
        Ti = np.linalg.inv(T)
        out = []
        for m, m_s, l, x in zip(modes, cert.scale_modes(modes, T), L, X):
            if m_s[5] is None or not np.isfinite(gamma):
                out.append(-np.linalg.solve(m.D.T @ m.D, m.B.T @ Ti.T @ x @ Ti) - l)
                continue
            _, B, G, C, D, F = m_s
            R = _full_R(D, F, gamma)
            K_s = -np.linalg.solve(R, np.hstack([B, G]).T @ x + np.hstack([D, F]).T @ C)[: B.shape[1]]
            out.append(K_s @ Ti - l)
        return out

    make.gains = gains
    return make


def _full_R(D: np.ndarray, F: np.ndarray, gamma: float) -> np.ndarray:
    """``[D, F]^T [D, F] - diag(0, gamma^2 I)``: the indefinite weight of the full-information Riccati equation."""
    N = np.hstack([D, F])
    R = N.T @ N
    q = F.shape[1]
    R[-q:, -q:] -= gamma**2 * np.eye(q)
    return R


def _full_information(mode, gamma: float):
    """``(A^, S^, P^)`` of the full-information Riccati equation of a mode with feedthrough, or ``None`` below the feedthrough's level.

    With ``N = [D, F]``, ``R = N^T N - diag(0, gamma^2 I)`` and ``[B, G]``:
    ``A^ = A - [B, G] R^-1 N^T C``, ``S^ = -[B, G] R^-1 [B, G]^T``, ``P^ = C^T (I - N R^-1 N^T) C``,
    so that Newton's form ``A^T X + X A^ + ... + P^ + X S^ X = 0`` is the equation. ``R`` must
    have as many negative eigenvalues as there are disturbances: ``gamma`` above the part of ``F``
    that the inputs cannot cancel.
    """
    A, B, G, C, D, F = mode
    R = _full_R(D, F, gamma)
    m = D.shape[1]
    Ru = R[:m, :m]
    schur = R[m:, m:] - R[m:, :m] @ np.linalg.solve(Ru, R[:m, m:])
    if not np.max(np.linalg.eigvalsh((schur + schur.T) / 2)) < 0:
        return None
    BG = np.hstack([B, G])
    N = np.hstack([D, F])
    RiN = np.linalg.solve(R, N.T @ C)
    Ah = A - BG @ RiN
    Sh = -BG @ np.linalg.solve(R, BG.T)
    Ph = C.T @ C - (N.T @ C).T @ RiN
    return Ah, (Sh + Sh.T) / 2, (Ph + Ph.T) / 2


def _check_level(value, name: str) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ConfigError(f"{name}: must be a number, got {value!r}") from None
    if not (np.isfinite(v) and v > 0):
        raise ConfigError(f"{name}: must be a positive finite number, got {value!r}")
    return v


def synthesize(system: JumpSystem, factor: float = FACTOR, gamma: float | None = None, common: bool = False, rtol: float = RTOL, lmi6: bool = False, strict: bool = False) -> Synthesis:
    """The optimal H-infinity level of state feedback for ``system``, bracketed, and gains above it.

    Parameters
    ----------
    system : JumpSystem
    factor : float
        Gains are designed at ``factor * gamma`` (``>= 1``; ignored if ``gamma`` is given).
    gamma : float, optional
        Design the gains at this level instead; raises :class:`InfeasibleError` if it is not
        achievable.
    common : bool
        One gain and one Lyapunov matrix for every mode, the modes treated as the vertices of a
        polytope (the quadratic design RC; ``Q`` is not used).
    rtol : float
        Required ``gamma / gamma_lower - 1``.
    lmi6 : bool
        Also solve the Theorem's LMI (6) as an SDP and record its optimum in ``estimates``
        (the Theorem's own route, held against the bracket; one more SDP, so off by default:
        :func:`lmi6_estimate` computes it alone).
    strict : bool
        ``False`` (default): a bracket that cannot be narrowed to ``rtol`` is returned as proven
        (``Synthesis.width``), with a :class:`~replication.mjls.bracket.WideBracketWarning`;
        ``True``: :class:`~replication.mjls.bracket.BracketError` is raised, the bracket on it.

    Returns
    -------
    Synthesis

    Raises
    ------
    ConfigError
        Bad ``factor``, ``gamma``, ``rtol``.
    InfeasibleError
        ``gamma`` below the proven lower bound (``exc.proof`` is the :class:`LowerProof`); no
        state feedback stabilizes the system (``exc.proof``: an
        :class:`~replication.numerics.stability.Obstruction` or an
        :class:`~replication.numerics.stabilization.Unstabilizable` certificate, in the
        coordinates of the system as given); or, where neither is found, no mode-dependent state
        feedback reaches a stated, very large level (a :class:`LowerProof`; higher levels are
        not decided). The message says which.
    BracketError
        If no level can be certified (what was proven is on the exception), or with ``strict``
        if the bracket cannot be narrowed to ``rtol`` (``exc.bracket``).
    SolverFailure
        If the gains cannot be designed at the level asked for (``exc.bracket``: the proven
        bracket). Where they cannot be designed at ``factor * gamma``, the gains of the upper
        proof, certified at ``gamma``, are returned instead, ``gamma_design = gamma`` and
        ``estimates["design"]`` says so.

    Example
    -------
    >>> sys = JumpSystem(A=[[0.0]], B=[[1.0]], G=[[1.0]], C=[[1.0], [0.0]], D=[[0.0], [1.0]], Q=[[0.0]])
    >>> s = synthesize(sys)
    >>> bool(s.gamma_lower < s.gamma <= s.gamma_lower * (1 + 1e-4))
    True
    """
    if not isinstance(system, JumpSystem):
        raise ConfigError(f"system: expected a JumpSystem, got {type(system).__name__}")
    sb, T = balanced(system)
    if T is None:
        return _synthesize(system, factor, gamma, common, rtol, lmi6, strict)
    with _unscaled_errors(T):
        s = _synthesize(sb, factor, gamma, common, rtol, lmi6, strict)
    return s._replace(
        gains=unscaled_gains(s.gains, T),
        gains_level=unscaled_level(s.gains_level, T),
        upper_proof=unscaled_upper(s.upper_proof, T),
        lower_proof=unscaled_lower(s.lower_proof, T),
        X=unscaled_X(s.X, T),
        design_proof=unscaled_upper(s.design_proof, T),
    )


def _synthesize(system: JumpSystem, factor, gamma, common, rtol, lmi6, strict) -> Synthesis:
    """:func:`synthesize` on a system as given (balanced already)."""
    factor = _check_level(factor, "factor")
    if factor < 1:
        raise ConfigError(f"factor: must be at least 1 (gains are designed at factor * gamma), got {factor!r}")
    asked = None if gamma is None else _check_level(gamma, "gamma")
    b, estimates, design = _route(system, common, rtol, lmi6, strict)
    g_design = factor * b.upper.level if asked is None else asked  # a product of two short decimals: the same on every machine
    if asked is not None and asked <= b.lower.level:
        kind = "no common gain with one Lyapunov matrix for every mode (the quadratic design)" if common else "no mode-dependent linear state feedback"
        optimum = "the optimal quadratic level" if common else "the optimum"
        err = InfeasibleError(f"gamma: {asked:.8g} is not achievable: {kind} reaches {b.lower.level:.8g} ({b.lower.proof}), and {optimum} is {b.upper.level:.8g}")
        err.proof = b.lower
        raise err
    try:
        gains, X, T = design(g_design)
    except SolverFailure as exc:
        if asked is not None or not b.upper.gains or common:  # no certified gains to fall back on
            exc.bracket, exc.upper, exc.lower = b, b.upper, b.lower  # the proven bracket reaches the caller
            raise
        # the gains of the upper proof achieve its level, certified: designed at that level instead
        gains, X, T, g_design = b.upper.gains, list(b.upper.X), None, b.upper.level
        estimates = {**estimates, "design": f"the gains of the upper proof, at the certified level (at factor * gamma: {exc})"}
    level = attenuation_level(system, gains, rtol, strict=False, known_lower=None if common else b.lower)  # no gains beat the optimum's lower proof
    design_proof = cert.upper_proof(system.modes, None, gains, X, g_design, "the design's common Lyapunov matrix at gamma_design", T) if common else None
    return Synthesis(b.upper.level, b.lower.level, gains, g_design, level, b.upper, b.lower, common, estimates, cert.scale_back(X, T), design_proof)


class Optimum(NamedTuple):
    """The optimal level alone, between two proofs (see :class:`Synthesis` for the fields)."""

    gamma: float
    gamma_lower: float
    upper_proof: cert.UpperProof
    lower_proof: cert.LowerProof
    common: bool
    estimates: dict

    @property
    def width(self) -> float:
        """``gamma / gamma_lower - 1`` (see :attr:`Synthesis.width`)."""
        return relative_width(self.gamma, self.gamma_lower)

    @property
    def proofs(self) -> dict:
        """The names of the proofs behind ``gamma`` and ``gamma_lower``."""
        return Synthesis.proofs.fget(self)


def optimal_level(system: JumpSystem, common: bool = False, rtol: float = RTOL, lmi6: bool = False, strict: bool = False) -> Optimum:
    """The optimal state-feedback level of ``system``, bracketed by two proofs, without designing gains.

    The same computation as :func:`synthesize` (whose parameters these are) up to the bracket.

    Example
    -------
    >>> sys = JumpSystem(A=[[0.0]], B=[[1.0]], G=[[1.0]], C=[[1.0], [0.0]], D=[[0.0], [1.0]], Q=[[0.0]])
    >>> o = optimal_level(sys)
    >>> bool(o.gamma / o.gamma_lower - 1 <= 1e-4)
    True
    """
    if not isinstance(system, JumpSystem):
        raise ConfigError(f"system: expected a JumpSystem, got {type(system).__name__}")
    b, estimates, _ = _balanced_route(system, common, rtol, lmi6, strict)
    return Optimum(b.upper.level, b.lower.level, b.upper, b.lower, common, estimates)


def _balanced_route(system: JumpSystem, common: bool, rtol, lmi6: bool, strict: bool):
    """:func:`_route` on the balanced system (:func:`~replication.mjls.scaling.balanced`), its bracket and its design mapped back to the system as given (``design(g) -> (gains, X, None)``)."""
    sb, T = balanced(system)
    if T is None:
        return _route(system, common, rtol, lmi6, strict)
    with _unscaled_errors(T):
        b, estimates, design = _route(sb, common, rtol, lmi6, strict)

    def design_as_given(g):
        with _unscaled_errors(T):
            gains, X, T_X = design(g)
        return unscaled_gains(gains, T), unscaled_X(cert.scale_back(X, T_X), T), None

    return b._replace(upper=unscaled_upper(b.upper, T), lower=unscaled_lower(b.lower, T)), estimates, design_as_given


def _route(system: JumpSystem, common: bool, rtol, lmi6: bool, strict: bool):
    """Validate, then bracket the optimum: ``(Bracket, estimates, design)`` with ``design(g) -> (gains, X, T)``."""
    if not isinstance(system, JumpSystem):
        raise ConfigError(f"system: expected a JumpSystem, got {type(system).__name__}")
    rtol = _check_level(rtol, "rtol")
    found = stabilizability(system, common)
    if found is not None:
        raise obstruction_error(found, common)
    reduced = _reduced_route(system, common, rtol, lmi6, strict)
    if reduced is not None:
        return reduced
    zero = _zero_route(system, common)
    if zero is not None:
        return zero
    cross = _cross_term_route(system, rtol, strict)
    if cross is not None:
        return cross
    return _common_route(system, rtol, lmi6, strict) if common else _mode_dependent_route(system, rtol, lmi6, strict)


def _reduced_route(system: JumpSystem, common: bool, rtol, lmi6: bool, strict: bool):
    """Identical modes, or modes that never jump: the one-mode problems solved, their proofs restated for the jump system (:mod:`.reduction`), else ``None``.

    ``common`` reduces only for identical modes (one gain and one ``X`` for identical vertices is
    the one-mode problem); the modes of ``Q = 0`` share one ``X`` there.
    """
    found = reduction.parts(system)
    if found is None or (common and found[0] != reduction.IDENTICAL_MODES):
        return None
    reason, indices = found
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", WideBracketWarning)  # a mode below the optimum needs no narrow bracket: the width is judged below
        solved = [_balanced_route(reduction.mode_system(system, i), False, rtol, lmi6, False) for i in indices]
    brackets = [s[0] for s in solved]
    b = reduction.lifted_bracket(reason, indices, system.N, [x.upper for x in brackets], [x.lower for x in brackets], rtol, "optimal level", strict, sum(x.attempts for x in brackets), stacklevel=7)
    top = max(range(len(indices)), key=lambda k: solved[k][0].upper.level)

    def design(g):
        designed = [s[2](g) for s in solved]
        if reason == reduction.IDENTICAL_MODES:
            return [designed[0][0][0]] * system.N, [designed[0][1][0]] * system.N, None
        return [d[0][0] for d in designed], [d[1][0] for d in designed], None

    return b, solved[top][1], design


def _zero_route(system: JumpSystem, common: bool):
    """The optimum 0, proven, when a gain makes the output identically zero (a cross-term-only ``C``, or no ``G``), else ``None``.

    The gain tried is ``K_i = -L_i`` of the change of variables (:meth:`JumpSystem.normalized`):
    it cancels a performance output that lies wholly in the cross term (``z = D_i (u + M_i x)``);
    the exact check (:func:`~replication.numerics.certificates.zero_level_proof`) decides.
    """
    if system.has_feedthrough or (common and system.N > 1):  # a common design also needs one Lyapunov matrix for all modes
        return None
    modes, L = system.normalized()
    candidates = [[-l for l in L]]
    if not any(np.any(m.G) for m in modes):  # no disturbance input: any stabilizing gain has the level 0
        n = system.n
        lqr = stabilizing_lqr([m.A for m in modes], [m.B for m in modes], [m.D.T @ m.D for m in modes], [m.C.T @ m.C + np.eye(n) for m in modes], system.Q, rtol=LQR_RTOL)
        if lqr.X is not None:
            candidates.append([-np.linalg.solve(m.D.T @ m.D, m.B.T @ x) - l for m, x, l in zip(modes, lqr.X, L)])
    for gains in candidates:
        proof = cert.zero_level_proof(system.modes, system.Q, gains)
        if proof is not None:
            break
    else:
        return None
    b = Bracket(proof, nonnegative(), 1)
    return b, {"newton": None, "lmi6": None}, lambda g: (gains, [np.zeros((system.n, system.n))] * system.N, None)


def _cross_term_route(system: JumpSystem, rtol: float, strict: bool):
    """One mode whose performance output lies wholly in the cross term (``z = D (M x + u)``): the projected route, else ``None``.

    No rational Farkas certificate exists there (:mod:`replication.numerics.deflation`): the lower
    proofs project the LMIs onto the unstable modes of ``A - B M`` (ball arithmetic), the upper
    proofs check the projected Riccati gains exactly (:func:`~replication.numerics.certificates.upper_proof`).
    One mode only: with several, the coupling terms do not project. ``common`` is the same problem for one mode.
    """
    if system.N != 1 or system.has_feedthrough or not cross_term_only(system.modes[0]):
        return None
    mode = system.modes[0]
    estimate = antistable_level(mode)
    if not estimate:  # an eigenvalue on the imaginary axis (or none unstable: the zero route's case)
        return None
    Q = system.Q

    def prove_upper(g):
        for K, X in antistable_gains(mode, g):
            proof = cert.upper_proof(system.modes, Q, [K], [X], g, "the projected Riccati solution (unstable modes of A - B M), its gain checked by Eq. (4)")
            if proof is not None:
                return proof
        return None

    def lower(g):
        found = antistable_lower_proof(mode, g)
        return None if found is None else cert.LowerProof(float(g), found[0], found[0], found[1], ANTISTABLE_PROOF, None)

    b = bracket(prove_upper, lower, estimate, None, rtol, what="optimal level (one mode, output in the cross term)", strict=strict)

    def design(g):
        proof = prove_upper(g)
        if proof is None:
            raise SolverFailure(f"gamma_design: no projected Riccati gain is certified at {g:.8g}")
        return proof.gains, list(proof.X), None

    return b, {"newton": estimate, "lmi6": None}, design


def _newton_frame(system: JumpSystem):
    """``(make, frame, G_X)``: Newton's method on the coupled H-infinity Riccati equations (:func:`hinf_solver`) and its :class:`~.provers.Frame`, walked down from the regulator solution."""
    modes, L = system.normalized()
    make = hinf_solver(modes, L, system.Q)
    lqr = regulator_solution(system, modes, L)
    G_X = max(float(np.max(np.linalg.eigvalsh(m.G.T @ x @ m.G))) for m, x in zip(modes, lqr.X))
    frame = walk(make, lqr.X, max(2.0 * np.sqrt(max(G_X, 0.0)), 1e-8), system.n, _frame_of(lqr.X))
    return make, frame, G_X


def _quotient_upper(system: JumpSystem, quotient):
    """Upper proofs from the quotient by the stable unobservable modes (:func:`~.provers.lifted_prover`): its gains ``K_r P - R^-1 D^T C``."""
    normal = system.normalized()[1][0]  # R^-1 D^T C

    def build():
        make, frame, _ = _newton_frame(JumpSystem(*[[M] for M in quotient.floats], [[0.0]]))
        return frame, lambda T, X, g: [make.gains(T, X, g)[0] @ quotient.P - normal]

    return lifted_prover(system.modes, system.Q, quotient, build, "Newton on the Riccati equation")


def _mode_dependent_route(system: JumpSystem, rtol: float, lmi6: bool, strict: bool):
    Q = system.Q
    raw = system.modes
    make, frame, G_X = _newton_frame(system)
    family = cert.mode_dependent(Q)
    quotient = stable_unobservable_quotient(raw[0]) if system.N == 1 else None
    lifted = None if quotient is None else _quotient_upper(system, quotient)

    def near(g):
        return None if frame is None else (frame.T, frame.nearest(g))

    def prove_upper(g):
        def certify(X, eps):
            return cert.upper_proof(raw, Q, make.gains(frame.T, X, g), X, g, f"Newton on the coupled Riccati equations (C^T C + {eps:.0e} X), central gains of LMI (5)", frame.T)

        return prove_upper_by_newton(frame, g, certify) or (lifted.upper(g) if lifted is not None else None) or by_lmi(g)

    by_lmi = skipping_failures(lambda g: prove_upper_by_lmi(raw, family, g, coordinates(raw, near(g))), below=True)
    by_sdp = skipping_failures(lambda g, coords: prove_lower_by_sdp(raw, family, g, coords), below=False)

    def lower(g):
        proof = None if quotient is None else prove_lower_on_quotient(quotient, family, g, lifted.above(g), lifted.near(g))  # stable unobservable modes: the full dual is degenerate
        if proof is not None:
            return proof
        coords = coordinates(raw, near(g))
        return prove_lower_by_adjoint(raw, family, g, coords, solutions=() if frame is None else frame.above(g)) or by_sdp(g, coords)

    start = prove_upper(level_up(frame.boundary * (1 + 1e-6), rtol)) if frame is not None else None
    estimate = frame.boundary if frame is not None else float(np.sqrt(max(G_X, 1e-300)))
    b = bracket(prove_upper, lower, estimate, start, rtol, what="optimal level (LMI (6))", strict=strict)
    estimates = {"newton": None if frame is None else frame.boundary, "lmi6": None}
    if lmi6:
        T6 = coordinates(raw, near(b.upper.level))[0]
        estimates["lmi6"] = _lmi6_estimate(system.normalized()[0], Q if system.N > 1 else None, False, T6)

    def design(g):
        if frame is not None:
            X = design_solution(frame, g)
            if X is not None:
                return make.gains(frame.T, X, g), X, frame.T
        raise SolverFailure(f"gamma_design: Newton's method does not converge at {g:.8g}, above the certified optimum {b.upper.level:.8g}")

    return b, estimates, design


def _frame_of(X: list) -> np.ndarray | None:
    """Coordinates where the regulator solution is the identity (the walk's start: well conditioned there), if it is definite."""
    try:
        return preconditioner(X)
    except np.linalg.LinAlgError:
        return None


def design_solution(frame, g: float) -> list | None:
    """The stabilizing Riccati solution at ``g`` (coordinates ``frame.T``), reached from above.

    Warm-started from the nearest solution at a higher level, else walked down from the
    regulator solution with a floor at ``g`` (near the optimum the solution blows up, so a start
    from below does not converge).
    """
    above = [s for s in frame.solutions if s[0] >= g]
    r = frame.solve(g, min(above, key=lambda s: s[0])[1])
    if r.X is not None:
        return r.X
    down = continuation(lambda h, X0: frame.solve(h, X0), frame.solutions[0][1], 2.0 * g, floor=g)
    if down is None:
        return None
    r = frame.solve(g, down.X)
    return r.X


def _common_route(system: JumpSystem, rtol: float, lmi6: bool, strict: bool):
    modes, L = system.normalized()
    raw = system.modes
    family = cert.common(system.N)
    shared = all(np.array_equal(m.B, modes[0].B) and np.array_equal(m.D, modes[0].D) for m in modes) and all(np.array_equal(f, L[0]) for f in L) and not system.has_feedthrough
    # estimate: LMI (6) with one S where it applies (B, D and the cross term shared), else the largest
    # per-mode optimum (a lower limit of the common one)
    estimate, lmi_value, X_lmi = None, None, None
    if shared:
        try:
            sol = solve_lmi6([AugmentedPlant(*m[:5]) for m in modes], common=True, what="LMI (6) with a common S")
            estimate, lmi_value, X_lmi = sol.gamma, sol.gamma, [np.linalg.inv(sol.S[0])]
        except (SolverFailure, InfeasibleError, np.linalg.LinAlgError) as exc:
            lmi_value = f"failed: {exc}"
    if estimate is None:
        estimate = max(synthesize(JumpSystem(*m[:5], [[0.0]], F=m.F), lmi6=False, rtol=max(rtol, 1e-3)).gamma for m in raw)
    coords = coordinates(raw)[::-1] + coordinates(raw, X_lmi)[:-1]  # balanced first: S is near singular here
    start = None
    if X_lmi is not None:  # LMI (6)'s own solution certifies its optimum (strict, by the SDP's margin)
        T = coords[0]
        gain, X = [sol.K[0] - L[0]] * system.N, [T.T @ X_lmi[0] @ T] * system.N
        start = cert.upper_proof(raw, None, gain, X, level_up(sol.gamma, rtol), "LMI (6) with a common S (SDP, Clarabel), central gain of LMI (5)", T)

    b = bracket(
        lambda g: prove_upper_by_lmi(raw, family, g, coords), lambda g: prove_lower(raw, family, g, coords), estimate, start, rtol, what="optimal quadratic level (one S, one gain)", strict=strict
    )
    estimates = {"newton": None, "lmi6": lmi_value if lmi6 else None}

    def design(g):
        # The gain of the analytic center of the (Y, W) LMIs at g: unique and coordinate-free
        # (numerics.center), so its digits are the data's; computed from the SDP's point of largest
        # margin, then once more where the center's Y is the identity (better conditioned there).
        for T in coords:
            try:
                found = yw_candidate(raw, family, g, T)
                if found is None:
                    continue
                Y, W = analytic_center(raw, family, g, *found, T)
                L = np.linalg.cholesky((Y[0] + Y[0].T) / 2)
                T = T @ L
                Y, W = analytic_center(raw, family, g, [np.eye(system.n)], [W[0] @ np.linalg.inv(L).T], T)
            except (SolverFailure, np.linalg.LinAlgError):
                continue
            X = np.linalg.inv((Y[0] + Y[0].T) / 2)
            return [W[0] @ X @ np.linalg.inv(T)] * system.N, [X] * system.N, T
        raise SolverFailure(f"gamma_design: no analytic center of the (Y, W) LMIs found at {g:.8g}, above the certified optimum {b.upper.level:.8g}")

    return b, estimates, design


def lmi6_estimate(system: JumpSystem, common: bool = False) -> float | str:
    """The Theorem's LMI (6), max gamma^-2, solved once as an SDP in balanced coordinates: its optimum, or why it failed.

    An estimate, not a result: the SDP's margins and its accuracy can put it outside the proven
    bracket (measured on the random corpus). ``common``: one ``S`` for every mode (needs ``B``,
    ``D`` and the cross term shared).

    Example
    -------
    >>> sys = JumpSystem(A=[[0.0]], B=[[1.0]], G=[[1.0]], C=[[1.0], [0.0]], D=[[0.0], [1.0]], Q=[[0.0]])
    >>> round(lmi6_estimate(sys), 4)
    1.0
    """
    modes, _ = system.normalized()
    return _lmi6_estimate(modes, system.Q if system.N > 1 and not common else None, common, state_scaling([m.A for m in modes]))


def _lmi6_estimate(modes, Q, common: bool, T):
    """The Theorem's LMI (6), max gamma^-2, in the coordinates ``T``: its optimum, or why it failed (or was not computed)."""
    if any(cert.feedthrough(m) is not None for m in modes):
        return "not computed: LMI (6) of the Note has no feedthrough term F"
    try:
        return solve_lmi6([AugmentedPlant(*m[:5]) for m in modes], Q=Q, common=common, coordinates=T).gamma
    except (SolverFailure, InfeasibleError, np.linalg.LinAlgError) as exc:
        return f"failed: {exc}"
