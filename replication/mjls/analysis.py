"""The Markov-jump bounded-real level of given gains (Eq. (4)), bracketed by two proofs.

The level of mode-dependent gains ``K_i`` is the infimum of the ``gamma`` for
which the bounded real lemma (4) holds for the closed loop (3) with some
``X_i > 0``; by the stochastic bounded real lemma it is the H-infinity norm of
the jump closed loop from ``w`` to ``z`` (over every initial mode, ``x_0 = 0``),
finite iff the closed loop is mean-square stable.
"""

from __future__ import annotations

import math
import warnings
from typing import NamedTuple

import numpy as np

from ..numerics import certificates as cert
from ..numerics.deflation import FREQUENCY_PROOF, frequency_lower_proof, peak_frequencies
from ..numerics.newton import NewtonResult, continuation, coupled_lyapunov, mean_square_abscissa, newton
from ..numerics.quotient import stable_unobservable_quotient
from ..numerics.stability import HURWITZ_PROOF, exact_generator, mean_square_stable
from . import reduction
from .bracket import RTOL, BracketError, WideBracketWarning, bracket, level_up, nonnegative, relative_width
from .provers import (
    coordinates,
    lifted_prover,
    lyapunov_frame,
    prove_lower_by_adjoint,
    prove_lower_by_brl,
    prove_lower_by_sdp,
    prove_lower_on_quotient,
    prove_upper_by_lmi,
    prove_upper_by_newton,
    skipping_failures,
    walk,
)
from .scaling import balanced, unscaled_errors, unscaled_level
from .system import JumpSystem, Mode

__all__ = ["Level", "attenuation_level", "brl_solver", "brl_riccati"]

FREQUENCIES_TRIED = 8
"""How many of the candidate frequencies (:func:`~replication.numerics.deflation.peak_frequencies`) a
one-mode lower proof tries when the Farkas certificate fails (first, above :data:`FREQUENCY_FIRST_STATES` states)."""

FREQUENCY_FIRST_STATES = 12
"""Above this many states (one mode), the frequency proof is tried before the Farkas certificates: the
dual SDP's cost grows with the sixth power of the states, one frequency's with the third (the
order of the search only: each proof is checked exactly, and either proves the same claim)."""


class Level(NamedTuple):
    """The bounded-real level of gains, between two proofs.

    Attributes
    ----------
    value : float
        Certified upper bound: the gains achieve this level (``inf`` if the jump closed loop
        is not mean-square stable).
    lower : float
        Proven lower bound: the gains do not achieve this level. ``value / lower - 1 <= rtol``.
    mean_square_stable : bool
    upper_proof : UpperProof or None
        The certificate of ``value`` (``X_i`` of Eq. (4)); ``None`` if unstable.
    lower_proof : LowerProof or None
        The Farkas certificate of ``lower``; ``None`` if unstable (then ``instability`` is the proof).
    abscissa : float
        Mean-square abscissa of the closed loop in floating point, 1/s (informative: it guides the
        search and decides nothing).
    instability : str
        If not mean-square stable, the exact proof of it
        (:data:`~replication.numerics.stability.HURWITZ_PROOF`); empty otherwise.
    """

    value: float
    lower: float
    mean_square_stable: bool
    upper_proof: cert.UpperProof | None
    lower_proof: cert.LowerProof | None
    abscissa: float
    instability: str = ""

    @property
    def width(self) -> float:
        """``value / lower - 1`` (:func:`~replication.mjls.bracket.relative_width`; 0 if not mean-square stable: both infinite)."""
        return relative_width(self.value, self.lower) if self.mean_square_stable else 0.0

    @property
    def proofs(self) -> dict:
        """The names of the proofs behind ``value`` and ``lower`` (for ``results.json``)."""
        if not self.mean_square_stable:
            return {"upper": "none (not mean-square stable)", "lower": f"not mean-square stable: {self.instability}"}
        return {"upper": f"{self.upper_proof.proof}; found by {self.upper_proof.method}", "lower": f"{self.lower_proof.proof}; found by {self.lower_proof.method}"}


def brl_solver(closed, Q):
    """``make(T)``: Newton on the bounded-real Riccati equations of a closed loop, in coordinates ``T``.

    ``make(T)(gamma, X0, eps)`` solves, in ``x = T x_s``,
    ``A_i^T X_i + X_i A_i + sum_j q_ij X_j + C_i^T C_i + eps X0_i + gamma^-2 X_i G_i G_i^T X_i = 0``
    from ``X0``; ``closed`` as :meth:`JumpSystem.closed_loop`. With a feedthrough ``F_i``, the
    equation of ``z = C_i x + F_i w``: with ``R_i = gamma^2 I - F_i^T F_i`` (``gamma`` above
    ``|F_i|``, else no solution), ``A_i + G_i R_i^-1 F_i^T C_i``, ``C_i^T (I + F_i R_i^-1 F_i^T) C_i``
    and ``G_i R_i^-1 G_i^T`` in place of ``A_i``, ``C_i^T C_i`` and ``gamma^-2 G_i G_i^T``.
    """

    def make(T):
        data = cert.scale_modes(closed, T)
        A = [c[0] for c in data]
        GG = [c[2] @ c[2].T for c in data]
        P = [c[3].T @ c[3] for c in data]
        through = any(c[5] is not None for c in data)

        def terms(gamma):
            if not through:
                return A, [g / gamma**2 for g in GG], P
            out = []
            for (Ai, _, G, C, _, F), Pi, GGi in zip(data, P, GG):
                if F is None:
                    out.append((Ai, GGi / gamma**2, Pi))
                    continue
                R = gamma**2 * np.eye(F.shape[1]) - F.T @ F
                if not np.min(np.linalg.eigvalsh(R)) > 0:
                    return None
                RF = np.linalg.solve(R, F.T @ C)
                S = G @ np.linalg.solve(R, G.T)
                Ph = C.T @ C + (F.T @ C).T @ RF
                out.append((Ai + G @ RF, (S + S.T) / 2, (Ph + Ph.T) / 2))
            return tuple(list(x) for x in zip(*out))

        def solve(gamma, X0, eps=0.0):
            found = terms(gamma)
            if found is None:
                return NewtonResult(None, 0, float("nan"), float("nan"), f"gamma = {gamma:.6g} is not above the feedthrough's norm")
            Ah, S, Ph = found
            return newton(Ah, S, [p + eps * x for p, x in zip(Ph, X0)] if eps else Ph, Q, X0)

        return solve

    return make


def brl_riccati(system: JumpSystem, gains, gamma: float) -> list | None:
    """The stabilizing solution ``X_i`` of the bounded-real Riccati equations of the closed loop at ``gamma``.

    ``A_i^T X_i + X_i A_i + sum_j q_ij X_j + C_i^T C_i + gamma^-2 X_i G_i G_i^T X_i = 0`` with
    ``A_i, C_i`` of Eq. (3): by Newton's method, walked down from ``gamma = inf`` (the coupled
    Lyapunov solution) with a floor at ``gamma``; returned only with the residual converged, every
    ``X_i >= 0`` and ``A_i + gamma^-2 G_i G_i^T X_i`` mean-square stable (the worst-case
    disturbance ``w = gamma^-2 G_i^T X_i x`` then keeps the loop stable). ``None`` if ``gamma``
    is at or below the level, or if Newton's method, warm-started, does not get there: a
    ``None`` proves nothing (:func:`attenuation_level` does).

    Returns
    -------
    list of (n, n) arrays or None
    """
    K = system.gains(gains)
    closed = system.closed_loop(K)
    if not mean_square_abscissa([c.A for c in closed], system.Q) < 0:
        return None
    solve = brl_solver(closed, system.Q)(np.eye(system.n))
    X_inf = coupled_lyapunov([c.A for c in closed], system.Q, [-(c.C.T @ c.C) for c in closed])
    r = solve(gamma, X_inf)
    if r.X is not None:
        return r.X
    down = continuation(lambda g, X0: solve(g, X0), X_inf, 2.0 * gamma, floor=gamma)
    return None if down is None else solve(gamma, down.X).X


def _stable_exactly(system: JumpSystem, K) -> bool:
    """Mean-square stability of the closed loop under the gains ``K``, decided exactly (:func:`~replication.numerics.stability.mean_square_stable`)."""
    closed = cert.exact_modes(system.modes, None, K)
    return mean_square_stable([c[0] for c in closed], exact_generator(system.Q))


def attenuation_level(system: JumpSystem, gains, rtol: float = RTOL, strict: bool = False, known_lower: cert.LowerProof | None = None) -> Level:
    """The Markov-jump bounded-real level of the gains, Eq. (4): certified above, proven below.

    Parameters
    ----------
    system : JumpSystem
    gains : array_like
        ``K_i`` for every mode (a sequence of ``N`` arrays of shape ``(m, n)``), or one gain
        used in every mode.
    rtol : float
        Required relative width of the bracket.
    strict : bool
        ``False`` (default): if the bracket cannot be narrowed to ``rtol``, the narrowest one proven
        is returned (its ``width`` says how wide; a
        :class:`~replication.mjls.bracket.WideBracketWarning` is issued). ``True``: raise
        :class:`~replication.mjls.bracket.BracketError` instead, the bracket on the exception.
        Stiff closed loops (fast poles from high gains) need a dual accuracy of about ``rtol``
        over the stiffness ratio, which the solver may not reach.
    known_lower : LowerProof, optional
        A proof that no gains reach some level, about ``system`` as given: the lower proof of the
        optimum (:attr:`Synthesis.lower_proof`; not of a common design's). The bracket's search
        starts from it (:func:`~replication.mjls.bracket.bracket`), and it may be the lower end
        returned. Ignored where the system is balanced first or reduced (:mod:`.reduction`).

    Returns
    -------
    Level
        ``value`` (certificate ``X_i`` of Eq. (4) checked in exact arithmetic) and ``lower``
        (Farkas certificate checked in exact arithmetic), ``value / lower - 1 <= rtol`` (if
        ``strict``).

    Raises
    ------
    ConfigError
        Bad gains (named ``gains``).
    BracketError
        If the level cannot be bracketed to ``rtol`` (``strict``), or no level can be certified;
        what was proven is attached (``exc.bracket``, ``exc.lower``).

    Example
    -------
    >>> sys = JumpSystem(A=[[-1.0]], B=[[1.0]], G=[[1.0]], C=[[1.0], [0.0]], D=[[0.0], [1.0]], Q=[[0.0]])
    >>> lev = attenuation_level(sys, [[0.0]])
    >>> round(lev.value, 3)     # |1 / (s + 1)| peaks at 1
    1.0
    """
    K = system.gains(gains)
    sb, T = balanced(system)
    if T is None:
        return _attenuation_level(system, K, rtol, strict, known_lower)
    with unscaled_errors(T):
        level = _attenuation_level(sb, [k * np.diag(T)[None, :] for k in K], rtol, strict)  # K_b = K T, exactly
    return unscaled_level(level, T)


def _reduced_level(system: JumpSystem, K: list, rtol: float, strict: bool) -> Level | None:
    """One gain on identical modes, or modes that never jump: the modes' own levels restated for the jump system (:mod:`.reduction`), else ``None``.

    Not mean-square stable if a mode's closed loop is not (identical modes: the loop is time
    invariant; ``Q = 0``: the loop stays in that mode), with that mode's exact proof.
    """
    found = reduction.parts(system, K)
    if found is None:
        return None
    reason, indices = found
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", WideBracketWarning)  # the width is judged below
        levels = [attenuation_level(reduction.mode_system(system, i), [K[i]], rtol, strict=False) for i in indices]
    abscissa = max(lev.abscissa for lev in levels)
    for i, lev in zip(indices, levels):
        if not lev.mean_square_stable:
            inf = float("inf")
            return Level(inf, inf, False, None, None, abscissa, f"{reason}: mode {i + 1} alone: {lev.instability}")
    b = reduction.lifted_bracket(reason, indices, system.N, [lev.upper_proof for lev in levels], [lev.lower_proof for lev in levels], rtol, "bounded-real level of the gains", strict)
    return Level(b.upper.level, b.lower.level, True, b.upper, b.lower, abscissa)


def _attenuation_level(system: JumpSystem, gains, rtol: float, strict: bool, known_lower: cert.LowerProof | None = None) -> Level:
    """:func:`attenuation_level` on a system as given (balanced already)."""
    K = system.gains(gains)
    reduced = _reduced_level(system, K, rtol, strict)
    return reduced if reduced is not None else _general_level(system, K, rtol, strict, known_lower)


def _brl_frame(closed, Q):
    """``(make, frame, G_X)``: Newton's method on the bounded-real Riccati equations of a closed loop (:func:`brl_solver`) and its :class:`~.provers.Frame`, walked down from the Lyapunov solution."""
    make = brl_solver(closed, Q)
    X_inf = coupled_lyapunov([c.A for c in closed], Q, [-(c.C.T @ c.C) for c in closed])
    G_X = max(float(np.max(np.linalg.eigvalsh(c.G.T @ x @ c.G))) for c, x in zip(closed, X_inf))
    frame = walk(make, X_inf, max(2.0 * np.sqrt(max(G_X, 0.0)), 1e-8), closed[0].A.shape[0], lyapunov_frame([c.A for c in closed], Q))
    return make, frame, G_X


def _quotient_upper(raw, Q, K: list, quotient):
    """Upper proofs for the gains ``K`` from a quotient by stable unobservable modes (:func:`~.provers.lifted_prover`).

    ``quotient`` is the closed loop's, or the open loop's (:func:`~replication.numerics.quotient.stable_unobservable_quotient`
    without a gain) for gains designed on it: their rounding leaves its subspace invariant only
    up to the rounding, which the lifted certificate's ``delta Z`` absorbs (the exact check decides).
    The quotient's closed loop is formed in floating point, ``(P A_cl P^+, P G, C_cl P^+)``.
    """
    A, B, G, C, D = raw[0][:5]
    P, right = quotient.P, quotient.right
    r, p = P.shape[0], C.shape[0]
    closed = Mode(P @ (A + B @ K[0]) @ right, np.zeros((r, 0)), P @ G, (C + D @ K[0]) @ right, np.zeros((p, 0)), None)

    def build():
        _, frame, _ = _brl_frame([closed], Q)
        return frame, lambda T, X, g: K

    return lifted_prover(raw, Q, quotient, build, "Newton on the bounded-real Riccati equation")


def _general_level(system: JumpSystem, K: list, rtol: float, strict: bool, known_lower: cert.LowerProof | None = None) -> Level:
    """:func:`attenuation_level` without the reductions of :mod:`.reduction` (the coupled LMIs themselves)."""
    closed = system.closed_loop(K)
    Q = system.Q
    abscissa = mean_square_abscissa([c.A for c in closed], Q)  # a guide: the exact test decides

    def unstable() -> Level:
        inf = float("inf")
        return Level(inf, inf, False, None, None, abscissa, HURWITZ_PROOF)

    if not abscissa < 0 and not _stable_exactly(system, K):
        return unstable()
    zero = cert.zero_level_proof(system.modes, Q, K)
    if zero is not None:  # the output is identically zero: the level is 0, exactly
        return Level(0.0, 0.0, True, zero, nonnegative(), abscissa)
    make, frame, G_X = _brl_frame(closed, Q)
    raw = system.modes
    family = cert.analysis(Q)

    def near(g):
        return None if frame is None else (frame.T, frame.nearest(g))

    def prove_upper(g):
        def certify(X, eps):
            return cert.upper_proof(raw, Q, K, X, g, f"Newton on the bounded-real Riccati equations (C^T C + {eps:.0e} X)", frame.T)

        return prove_upper_by_newton(frame, g, certify) or (lifted.upper(g) if lifted is not None else None) or by_lmi(g)

    by_lmi = skipping_failures(lambda g: prove_upper_by_lmi(raw, family, g, coordinates(closed, near(g)), closed, K), below=True)

    quotient = stable_unobservable_quotient(raw[0], K[0]) if system.N == 1 else None
    found = [] if system.N > 1 else [q for q in (quotient, stable_unobservable_quotient(raw[0])) if q is not None]
    geometry = max(found, key=lambda q: q.removed) if found else None  # the open loop's removes more for gains designed on it (their rounding)
    lifted = None if geometry is None else _quotient_upper(raw, Q, K, geometry)

    def by_frequency(g):  # one mode: the level is the H-infinity norm, and one frequency can prove it
        c = closed[0]
        for w in peak_frequencies(c.A, c.G, c.C, c.F, g)[:FREQUENCIES_TRIED]:
            margin = frequency_lower_proof(raw[0], K[0], g, w)
            if margin is not None:
                return cert.LowerProof(float(g), margin, margin, f"the frequency response at {w:.6g} rad/s (ball arithmetic)", FREQUENCY_PROOF, None)
        return None

    unsolved = math.inf  # the lowest level where neither Farkas SDP gave a proof and the smaller could not be solved at all

    def farkas(g, coords):
        """The bounded real lemma's own Farkas certificate, then the (Y, W) one (unless the first found ``g`` in reach).

        Measured: after the smaller SDP found the level in reach, the (Y, W) one never gave a proof (corpus,
        3 tries); after it could not be solved in any coordinate system, the (Y, W) one, centered, still proves
        the lower end of the Note's RC gains under other OpenBLAS kernels. Where neither helped and the smaller
        could not be solved, neither is tried again within ``rtol`` below that level (a guide only: corpus seed
        274, a stiff loop near 1.8e4, failed so at every level tried, 0.5 s each).
        """
        nonlocal unsolved
        if g >= unsolved * (1 - rtol):
            return None
        proof, outcome = prove_lower_by_brl(raw, Q, K, g, coords, closed)
        if proof is not None or outcome == "in reach":
            return proof
        proof = prove_lower_by_sdp(raw, family, g, coords, closed, K)
        if proof is None and outcome == "not solved":
            unsolved = min(unsolved, g)
        return proof

    by_sdp = skipping_failures(farkas, below=False)
    frequency_first = system.N == 1 and system.n > FREQUENCY_FIRST_STATES

    def lower(g):
        proof = None if quotient is None else prove_lower_on_quotient(quotient, family, g)  # unobservable modes of the closed loop: the full dual is degenerate
        if proof is None and frequency_first:
            proof = by_frequency(g)
        if proof is None:
            coords = coordinates(closed, near(g))
            proof = prove_lower_by_adjoint(raw, family, g, coords, closed, K, () if frame is None else frame.above(g)) or by_sdp(g, coords)
        if proof is None and system.N == 1 and not frequency_first:
            proof = by_frequency(g)
        return proof

    start = prove_upper(level_up(frame.boundary * (1 + 1e-6), rtol)) if frame is not None else None
    estimate = frame.boundary if frame is not None else float(np.sqrt(max(G_X, 1e-300)))
    try:
        b = bracket(prove_upper, lower, estimate, start, rtol, what="bounded-real level of the gains", strict=strict, known_lower=known_lower)
    except BracketError as exc:
        if exc.bracket is None and not _stable_exactly(system, K):  # no level certified: is the loop unstable after all?
            return unstable()
        raise
    return Level(b.upper.level, b.lower.level, True, b.upper, b.lower, abscissa)
