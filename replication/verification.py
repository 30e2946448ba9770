"""Records of the second, independent check behind every reported number.

Each check becomes one entry of ``results.json["verification"]``. A check
that fails raises :class:`~replication.errors.VerificationError`: an
unverified number is not reported.
"""

from __future__ import annotations

import math

import numpy as np

from .errors import VerificationError

__all__ = ["agreement", "bound", "bracket", "within", "estimate", "estimate_failed"]


def _record(quantity, kind, method, value, check_method, check_value, agreement, tolerance, passed) -> dict:
    """One entry of ``results.json["verification"]`` (every kind has these fields)."""
    fields = ("quantity", "kind", "method", "value", "check_method", "check_value", "agreement", "tolerance", "passed")
    return dict(zip(fields, (quantity, kind, method, value, check_method, check_value, agreement, tolerance, bool(passed))))


def agreement(quantity: str, method: str, value, check_method: str, check_value, tolerance: float) -> dict:
    """Two methods must agree to ``tolerance``: ``|value - check| / |check|`` (2-norm for vectors)."""
    a, b = np.ravel(np.asarray(value, dtype=float)), np.ravel(np.asarray(check_value, dtype=float))
    rel = float(np.linalg.norm(a - b) / max(np.linalg.norm(b), 1e-300))
    entry = _record(
        quantity,
        "agreement",
        method,
        value if a.size == 1 and np.ndim(value) == 0 else a.tolist(),
        check_method,
        check_value if b.size == 1 and np.ndim(check_value) == 0 else b.tolist(),
        rel,
        tolerance,
        rel <= tolerance,
    )
    if not entry["passed"]:
        raise VerificationError(f"{quantity}: {method} gives {np.array2string(a, precision=8)}, {check_method} {np.array2string(b, precision=8)} (relative difference {rel:.2e} > {tolerance:.0e})")
    return entry


def bound(quantity: str, method: str, value: float, check_method: str, limit: float, tolerance: float = 0.0) -> dict:
    """``value`` must not exceed ``limit (1 + tolerance)`` (a certificate, a stability margin)."""
    ok = math.isfinite(value) and value <= limit * (1 + tolerance) if limit >= 0 else value <= limit
    entry = _record(quantity, "bound", method, value, check_method, limit, value - limit, tolerance, ok)
    if not ok:
        raise VerificationError(f"{quantity}: {method} gives {value:.8g}, above the bound {limit:.8g} ({check_method})")
    return entry


def bracket(quantity: str, upper: float, lower: float, proofs: dict, tolerance: float) -> dict:
    """A level between two proofs: ``upper`` achieved, ``lower`` not, ``upper / lower - 1 <= tolerance``.

    ``proofs`` names the proof of each end (``{"upper": ..., "lower": ...}``, as
    :attr:`replication.mjls.Synthesis.proofs`).
    """
    width = upper / lower - 1 if lower > 0 and math.isfinite(upper) else float("inf")
    entry = _record(quantity, "bracket", proofs["upper"], upper, proofs["lower"], [lower, upper], width, tolerance, width <= tolerance)
    if not entry["passed"]:
        raise VerificationError(f"{quantity}: the proven bracket [{lower:.8g}, {upper:.8g}] is {width:.1e} wide, more than {tolerance:.0e}")
    return entry


def within(quantity: str, method: str, value: float, check_method: str, lower: float, upper: float, rtol: float = 1e-9) -> dict:
    """``value`` (another method's number) must lie in a proven bracket ``[lower, upper]`` (to ``rtol``)."""
    ok = math.isfinite(value) and lower * (1 - rtol) <= value <= upper * (1 + rtol)
    entry = _record(quantity, "within", method, value, check_method, [lower, upper], max(lower - value, value - upper, 0.0) / max(abs(upper), 1e-300), rtol, ok)
    if not ok:
        raise VerificationError(f"{quantity}: {method} gives {value:.10g}, outside the proven bracket [{lower:.10g}, {upper:.10g}] ({check_method})")
    return entry


def estimate(quantity: str, method: str, value: float, lower: float, upper: float) -> dict:
    """An estimate held against a proven bracket ``[lower, upper]``: its relative distance is recorded.

    Not a check (the bracket is the result, and does not use the estimate): ``agreement`` is the
    distance of ``value`` from the bracket relative to ``upper`` (0 inside it).
    """
    return _record(quantity, "estimate", method, value, "the proven bracket (the result; it does not use this estimate)", [lower, upper], max(lower - value, value - upper, 0.0) / upper, None, True)


def estimate_failed(quantity: str, method: str, reason: str, lower: float, upper: float) -> dict:
    """A record that one estimating route failed (its status was not ``optimal``): nothing from it is used.

    The quantity is still bracketed by its proofs (``[lower, upper]``); the entry says which route
    could not be held against them.
    """
    return _record(quantity, "estimate failed", method, reason, "the proven bracket, which does not use this route", [lower, upper], None, None, True)
