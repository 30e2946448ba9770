"""Exact reductions of a jump system to one-mode problems: identical modes, and modes that never jump.

Two facts about the LMIs of the Theorem (and of the bounded real lemma (4) for given gains), each
used only when its hypothesis holds exactly (matrices equal bit for bit, ``Q`` exactly zero):

* **Identical modes.** If every mode is ``(A, B, G, C, D, F)``, the jump LMIs are feasible at a
  level iff the one-mode LMIs are. One way, ``Y_i = Y`` and ``W_i = W``: the coupling terms
  ``sum_j q_ij Y Y^-1 Y`` vanish, since the rows of ``Q`` sum to zero exactly (in the arithmetic
  of the proofs, :class:`~replication.mjls.system.RateCorrection`). The other way, a Farkas
  certificate ``Z`` of the one-mode LMIs lifts to the jump LMIs (:func:`lift_farkas`): with
  ``pi`` a stationary distribution of ``Q`` (``pi^T Q = 0``, ``pi >= 0``, which every rate
  matrix has), ``Z_i = pi_i L_i Z L_i^T`` whose coupling rows are ``q_ij`` times its state rows
  gives ``M_Y,i = pi_i M_Y`` and the same ``c``, so it is a Farkas certificate of the jump
  LMIs (``M_Y,i >= 0``, ``c > 0``). By the theorem of alternatives for strict LMIs every
  one-mode infeasibility is then a jump infeasibility, whatever proved it. The closed loop of
  one gain on identical modes is time invariant: its jump level is its H-infinity norm.
* **No jumps** (``Q = 0``). The modes' LMIs share no variable: the optimum (and the level of
  given gains) is the largest of the modes' own. Each mode's lower proof is a lower proof of the
  jump system (its LMI is one of the jump LMIs), and each mode's certificate at its own level
  holds at every higher level (Eq. (4) is monotone in ``gamma``), so the largest upper bound is
  certified.

The reduced problems are solved and proven by the one-mode engine; what it proves is restated for
the jump system (:func:`lifted_bracket`).
"""

from __future__ import annotations

import numpy as np

from ..numerics import certificates as cert
from .bracket import Bracket, deliver
from .system import JumpSystem

__all__ = ["IDENTICAL_MODES", "NO_JUMPS", "identical_modes", "without_jumps", "parts", "mode_system", "lifted_bracket", "lift_farkas", "stationary"]

IDENTICAL_MODES = "identical modes reduce exactly to one mode (the mode's proof lifted: Y_i = Y above, a Farkas certificate lifted by the stationary distribution below)"
"""The reduction behind a proof of a jump system whose modes are identical."""

NO_JUMPS = "the modes never jump (Q = 0): the LMIs of the modes share no variable, each mode's proofs hold for the jump system"
"""The reduction behind a proof of a jump system with ``Q = 0``."""


def identical_modes(system: JumpSystem, gains=None) -> bool:
    """Whether ``N > 1`` and every mode (and every gain, if given) equals the first, bit for bit.

    Parameters
    ----------
    system : JumpSystem
    gains : list of (m, n) arrays, optional
        ``K_i`` per mode (:meth:`JumpSystem.gains`), for the level of given gains.

    Returns
    -------
    bool

    Example
    -------
    >>> A = [[0.0]]
    >>> identical_modes(JumpSystem([A, A], [[1.0]], [[1.0]], [[1.0], [0.0]], [[0.0], [1.0]], [[-1.0, 1.0], [2.0, -2.0]]))
    True
    """
    if system.N < 2:
        return False
    first = system.modes[0]
    same = all(all(np.array_equal(a, b) for a, b in zip(m, first)) for m in system.modes[1:])
    if gains is not None:
        same = same and all(np.array_equal(k, gains[0]) for k in gains[1:])
    return same


def without_jumps(system: JumpSystem) -> bool:
    """Whether ``N > 1`` and ``Q`` is exactly zero (every mode absorbing: the modes never jump).

    Example
    -------
    >>> A = [[0.0]]
    >>> without_jumps(JumpSystem([A, [[1.0]]], [[1.0]], [[1.0]], [[1.0], [0.0]], [[0.0], [1.0]], [[0.0, 0.0], [0.0, 0.0]]))
    True
    """
    return system.N > 1 and not np.any(system.Q)


def parts(system: JumpSystem, gains=None) -> tuple[str, list[int]] | None:
    """The exact reduction that applies to ``system``, and the modes to solve alone.

    Parameters
    ----------
    system : JumpSystem
    gains : list of (m, n) arrays, optional
        For the level of given gains: identical modes reduce only under one gain in every mode.

    Returns
    -------
    tuple or None
        ``(IDENTICAL_MODES, [0])``, ``(NO_JUMPS, [0, ..., N-1])`` (0-based modes), or ``None``.

    Example
    -------
    >>> A = [[0.0]]
    >>> parts(JumpSystem([A, A], [[1.0]], [[1.0]], [[1.0], [0.0]], [[0.0], [1.0]], [[-1.0, 1.0], [2.0, -2.0]]))[1]
    [0]
    """
    if identical_modes(system, gains):
        return IDENTICAL_MODES, [0]
    if without_jumps(system):
        return NO_JUMPS, list(range(system.N))
    return None


def mode_system(system: JumpSystem, i: int) -> JumpSystem:
    """Mode ``i`` (0-based) alone, as a one-mode :class:`JumpSystem` (``Q = 0``).

    Example
    -------
    >>> A = [[0.0]]
    >>> mode_system(JumpSystem([A, [[1.0]]], [[1.0]], [[1.0]], [[1.0], [0.0]], [[0.0], [1.0]], [[-1.0, 1.0], [2.0, -2.0]]), 1).A[0].tolist()
    [[1.0]]
    """
    A, B, G, C, D, F = system.modes[i]
    return JumpSystem(A, B, G, C, D, [[0.0]], F=F)


def _restated(proof, reason: str, i: int):
    where = "the mode" if reason == IDENTICAL_MODES else f"mode {i + 1}"
    return proof._replace(method=f"{proof.method}; on {where} alone", proof=f"{reason}: {proof.proof}", T=None)


def lifted_bracket(reason: str, indices: list[int], N: int, uppers: list, lowers: list, rtol: float, what: str, strict: bool, attempts: int = 0, stacklevel: int = 6) -> Bracket:
    """The jump system's bracket from the reduced problems' proofs (``uppers[k]``, ``lowers[k]`` of mode ``indices[k]``).

    The upper bound is the largest of the modes' (identical modes: the one); its proof carries
    every mode's gains and ``X`` (identical modes: the mode's, repeated). The lower bound is the
    largest of the modes' lower bounds, with that mode's proof. A bracket wider than ``rtol`` is
    delivered as :func:`~replication.mjls.bracket.deliver` does (a warning, or raised if ``strict``).

    Parameters
    ----------
    reason : str
        :data:`IDENTICAL_MODES` or :data:`NO_JUMPS`, recorded in the proofs.
    indices : list of int
        The modes solved alone (:func:`parts`).
    N : int
        Modes of the jump system.
    uppers, lowers : lists of UpperProof and LowerProof
        The reduced problems' proofs, one per index.
    rtol : float
    what : str
        The level bracketed, named in the warning.
    strict : bool
    attempts : int
        The reduced problems' proof attempts, together.
    stacklevel : int
        Of the warning, counted from :func:`~replication.mjls.bracket.deliver` (the caller of the public function).

    Returns
    -------
    Bracket
        Stated for the jump system (no coordinates: each mode's proof was checked in its own).
    """
    top = max(range(len(uppers)), key=lambda k: uppers[k].level)
    if reason == IDENTICAL_MODES:
        gains, X = list(uppers[0].gains) * N, list(uppers[0].X) * N
    else:
        gains, X = [u.gains[0] for u in uppers], [u.X[0] for u in uppers]
    upper = _restated(uppers[top], reason, indices[top])._replace(gains=gains, X=X, max_eig=max(u.max_eig for u in uppers))
    k = max(range(len(lowers)), key=lambda k: lowers[k].level)
    lower = _restated(lowers[k], reason, indices[k]) if lowers[k].level > 0 else lowers[k]
    b = Bracket(upper, lower, attempts)
    if b.width > rtol:
        b = deliver(b, f"{what} ({reason}): the proven bracket [{lower.level:.8g}, {upper.level:.8g}] (width {b.width:.1e}) was not narrowed to {rtol:.0e}", strict, stacklevel)
    return b


def stationary(Q) -> np.ndarray:
    """A stationary distribution of the rate matrix ``Q``: ``pi >= 0``, ``sum pi = 1``, ``pi^T Q = 0`` (floating point).

    Example
    -------
    >>> stationary([[-1.0, 1.0], [2.0, -2.0]]).round(6).tolist()
    [0.666667, 0.333333]
    """
    Q = np.asarray(Q, dtype=float)
    N = Q.shape[0]
    M = np.vstack([Q.T, np.ones((1, N))])
    pi = np.linalg.lstsq(M, np.append(np.zeros(N), 1.0), rcond=None)[0]
    pi = np.maximum(pi, 0.0)
    return pi / pi.sum()


def lift_farkas(Z: np.ndarray, system: JumpSystem) -> list[np.ndarray]:
    """A Farkas certificate of one mode's LMIs lifted to the jump LMIs of ``N`` identical modes (the constructive half of :data:`IDENTICAL_MODES`).

    ``Z`` is a one-mode dual variable (rows ``x, w, z``,
    :func:`~replication.numerics.candidates.farkas_candidate` of the mode with ``Q = 0``, the
    family :func:`~replication.numerics.certificates.mode_dependent`). Mode ``i`` gets
    ``pi_i L_i Z L_i^T``, ``L_i`` appending to the rows ``q_ij`` times the state rows for each
    coupling ``j`` of :func:`~replication.numerics.certificates.mode_dependent` ``(Q)``: then
    ``M_Y,i = pi_i M_Y`` and ``c`` is unchanged. Checked like any candidate, by
    :func:`~replication.numerics.certificates.lower_proof` on the jump system
    (``tests/test_reduction.py``).

    Parameters
    ----------
    Z : (n + q + p, n + q + p) array
        The one-mode dual variable, in full (not on the null space of the ``W`` columns).
    system : JumpSystem
        The jump system of identical modes.

    Returns
    -------
    list of arrays
        ``Z_i``, one per mode, in the layout of the jump family.
    """
    family = cert.mode_dependent(system.Q)
    n = system.n
    pi = stationary(system.Q)
    out = []
    for i in range(system.N):
        L = np.vstack([np.eye(Z.shape[0])] + [np.hstack([q * np.eye(n), np.zeros((n, Z.shape[0] - n))]) for _, q in family.couplings[i]])
        out.append(pi[i] * L @ Z @ L.T)
    return out
