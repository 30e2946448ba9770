"""The search that brackets a level between two proofs.

A level (an optimum of LMI (6), or the bounded-real level of given gains) is
reported only with a proof that it is achieved (an upper bound) and a proof
that a level slightly below it is not (a lower bound), both checked in exact
arithmetic (:mod:`replication.numerics.certificates`). The estimates that
guide the search (Newton's method, an SDP) may be wrong; the provers decide.

The provers are asked only about levels on a decimal grid of
:func:`~replication.numerics.grid.level_digits` significant digits
(:func:`level_up`, :func:`level_down`), so that both ends of a bracket are
short decimals determined by the data, not by the rounding of the machine that
searched (:mod:`replication.numerics.grid`).
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Callable
from typing import NamedTuple

from ..errors import SolverFailure
from ..numerics.certificates import LowerProof, UpperProof
from ..numerics.grid import level_digits, round_down, round_up

__all__ = ["RTOL", "Bracket", "BracketError", "WideBracketWarning", "deliver", "NONNEGATIVE", "nonnegative", "relative_width", "bracket", "level_up", "level_down", "on_grid"]

RTOL = 1e-4
"""Default relative width of a bracket: ``upper / lower - 1 <= RTOL``."""

MAX_ATTEMPTS = 40
"""Proof attempts after which the narrowing stops and the bracket proven so far is returned (or raised, ``strict``):
where the provers keep failing near the level, more attempts cost seconds each and rarely succeed."""

_FIRST_LOWER = (2e-5, 5e-5, 9e-5)
"""Relative distances below a proven upper bound at which a lower bound is tried first."""


def level_up(g: float, rtol: float = RTOL) -> float:
    """The grid level at or above ``g`` for brackets of width ``rtol`` (:func:`~replication.numerics.grid.round_up`).

    Example
    -------
    >>> level_up(23.190409061)
    23.1905
    """
    return round_up(g, level_digits(rtol))


def level_down(g: float, rtol: float = RTOL) -> float:
    """The grid level at or below ``g`` (:func:`~replication.numerics.grid.round_down`).

    Example
    -------
    >>> level_down(23.190409061)
    23.1904
    """
    return round_down(g, level_digits(rtol))


def on_grid(g: float, rtol: float = RTOL) -> bool:
    """Whether ``g`` is a level of the grid for brackets of width ``rtol``."""
    return level_up(g, rtol) == g


NONNEGATIVE = "a level is a norm: never below 0 (no certificate needed)"
"""The proof of the lower bound 0, which holds for every level."""


def relative_width(upper: float, lower: float) -> float:
    """``upper / lower - 1``: ``inf`` above a lower bound of 0, and 0 if both ends are 0 (a zero optimum).

    Example
    -------
    >>> relative_width(1.0001, 1.0) < 1.01e-4, relative_width(2.0, 0.0), relative_width(0.0, 0.0)
    (True, inf, 0.0)
    """
    if lower > 0:
        return upper / lower - 1.0
    return 0.0 if upper == 0 else math.inf


def nonnegative() -> LowerProof:
    """The lower bound 0 of every level (a norm): the lower end of a bracket when no positive lower bound is proven."""
    return LowerProof(0.0, 0.0, 0.0, "none needed", NONNEGATIVE, None)


class Bracket(NamedTuple):
    """A level between two checked proofs.

    Attributes
    ----------
    upper : UpperProof
        The level ``upper.level`` is achieved.
    lower : LowerProof
        No level at or below ``lower.level`` is achieved (for the lower bound 0 of
        :func:`nonnegative`: no level below 0).
    attempts : int
        Proof attempts made (each an SDP or a Newton run plus an exact check).
    """

    upper: UpperProof
    lower: LowerProof
    attempts: int

    @property
    def width(self) -> float:
        """``upper / lower - 1`` (:func:`relative_width`)."""
        return relative_width(self.upper.level, self.lower.level)


class WideBracketWarning(UserWarning):
    """A proven bracket wider than the ``rtol`` asked for was returned (``strict=False``): its width is in the message and on the result."""


class BracketError(SolverFailure):
    """The provers could not narrow a level to the required width (raised with ``strict=True``, or when an end has no proof).

    Attributes
    ----------
    bracket : Bracket or None
        The narrowest bracket that was proven (``None`` if no level could be certified).
    upper : UpperProof or None
        Its upper end.
    lower : LowerProof or None
        Its lower end; without a bracket, a lower bound proven on its own (no level up to it is
        achievable), if any.
    width : float
        ``bracket.width`` (``inf`` without a bracket).
    """

    def __init__(self, message: str, bracket: Bracket | None = None, lower: LowerProof | None = None):
        super().__init__(message)
        self.bracket = bracket
        self.upper = None if bracket is None else bracket.upper
        self.lower = lower if bracket is None else bracket.lower
        self.width = math.inf if bracket is None else bracket.width


def deliver(best: Bracket, message: str, strict: bool, stacklevel: int = 3) -> Bracket:
    """A bracket wider than asked for: raised as :class:`BracketError` (``strict``), else returned with a :class:`WideBracketWarning` saying ``message``.

    Parameters
    ----------
    best : Bracket
        The narrowest bracket proven.
    message : str
        What was not reached (the warning or the error says it).
    strict : bool
    stacklevel : int
        Of the warning (the caller of the public function).

    Returns
    -------
    Bracket
        ``best``, if not ``strict``.

    Raises
    ------
    BracketError
        If ``strict``, with ``best`` on it.
    """
    if strict:
        raise BracketError(message, best)
    warnings.warn(WideBracketWarning(f"{message}; the proven bracket is returned"), stacklevel=stacklevel)
    return best


def bracket(
    prove_upper: Callable[[float], UpperProof | None],
    prove_lower: Callable[[float], LowerProof | None],
    estimate: float,
    upper: UpperProof | None = None,
    rtol: float = RTOL,
    what: str = "level",
    strict: bool = True,
    known_lower: LowerProof | None = None,
) -> Bracket:
    """Bracket a level to ``rtol`` between an upper and a lower proof.

    Parameters
    ----------
    prove_upper, prove_lower : callable
        ``prove_*(gamma)`` returns a checked proof at ``gamma`` or ``None``.
    estimate : float
        Where the level probably is (used if ``upper`` is not given: the first upper proof is
        tried at the grid level at or above the estimate, then higher).
    upper : UpperProof, optional
        An upper proof already found, at a level of the grid (:func:`on_grid`).
    rtol : float
        Required relative width.
    what : str
        Named in error messages.
    strict : bool
        ``False``: a bracket that cannot be narrowed to ``rtol`` is returned as proven, with a
        :class:`WideBracketWarning` (its lower end may be the bound 0 of :func:`nonnegative`);
        ``True``: :class:`BracketError` is raised instead.
    known_lower : LowerProof, optional
        A lower proof found before (for the level of given gains: the optimum's, which no gains
        beat). If it is below the upper end and the first lower attempts just below the upper end
        fail, the bisection starts from it instead of trying levels further and further below.

    Returns
    -------
    Bracket

    Raises
    ------
    BracketError
        If no level can be certified (``exc.lower`` holds a lower bound proven on its own, if
        any), or, with ``strict``, if the bracket cannot be narrowed to ``rtol`` (``exc.bracket``
        is the narrowest one proven).
    ValueError
        If ``upper`` is not at a level of the grid (a caller's bug).
    """
    if upper is not None and not on_grid(upper.level, rtol):
        raise ValueError(f"bracket: the upper proof given is at {upper.level!r}, not at a level of the grid (level_up)")
    attempts = 0

    def up(g):  # g on the grid
        nonlocal attempts
        attempts += 1
        return prove_upper(g)

    def low(g):
        nonlocal attempts
        attempts += 1
        return prove_lower(g)

    def between(g):
        return lower.level < g < upper.level

    if upper is None:
        for g in dict.fromkeys(level_up(estimate * f, rtol) for f in (1.0, 1 + 1e-6, 1 + 1e-5, 1 + 1e-4, 1 + 1e-3, 1.01, 1.1, 1.5, 2.0, 4.0, 16.0)):
            upper = up(g)
            if upper is not None:
                break
        else:
            top = level_down(16.0 * estimate, rtol)
            none = low(top)
            said = f"; no level up to {top:.8g} is achievable ({none.proof})" if none is not None else ""
            raise BracketError(f"{what}: no level up to 16 times the estimate {estimate:.6g} could be certified{said}", None, none)

    def give(best: Bracket, message: str) -> Bracket:
        return deliver(best, message, strict, stacklevel=4)

    lower = None
    for d in _FIRST_LOWER:  # (lower is None here: between() is not used before the loop below)
        if d < rtol:
            lower = low(level_down(upper.level * (1 - d), rtol))
            if lower is not None:
                return Bracket(upper, lower, attempts)
    if known_lower is not None and 0 < known_lower.level < upper.level:
        lower = known_lower
    else:
        for d in (3e-4, 1e-3, 1e-2, 0.1, 0.5, 0.9, 0.99):
            lower = low(level_down(upper.level * (1 - d), rtol))
            if lower is not None:
                break
    if lower is None:  # no lower bound: at least bring the upper one down, as far as the upper provers reach
        for d in (0.5, 0.1, 1e-2, 1e-3, 1e-4, 2e-5):
            while attempts < MAX_ATTEMPTS:
                found = up(level_down(upper.level * (1 - d), rtol))
                if found is None or found.level >= upper.level:
                    break
                upper = found
        return give(Bracket(upper, nonnegative(), attempts), f"{what}: no lower bound could be proven below the certified level {upper.level:.8g}")
    while upper.level / lower.level - 1 > rtol:
        if attempts >= MAX_ATTEMPTS:
            best = Bracket(upper, lower, attempts)
            return give(best, f"{what}: the proven bracket [{lower.level:.8g}, {upper.level:.8g}] (width {best.width:.1e}) was not narrowed to {rtol:.0e} in {attempts} proof attempts")
        width = math.log(upper.level / lower.level)
        mid = math.sqrt(upper.level * lower.level)
        for g in (mid, mid * math.exp(-width / 4), mid * math.exp(width / 4)):
            g_low, g_up = level_down(g, rtol), level_up(g, rtol)  # neighbours on the grid, or g itself
            found = low(g_low) if between(g_low) else None
            if found is not None:
                lower = found
                break
            found = up(g_up) if between(g_up) else None
            if found is not None:
                upper = found
                break
        else:
            best = Bracket(upper, lower, attempts)
            return give(best, f"{what}: the proven bracket [{lower.level:.8g}, {upper.level:.8g}] (width {best.width:.1e}) could not be narrowed to {rtol:.0e}")
    return Bracket(upper, lower, attempts)
