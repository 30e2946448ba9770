"""Errors of the package, each naming what went wrong first."""

from __future__ import annotations

__all__ = ["ConfigError", "SolverFailure", "VerificationError", "InfeasibleError", "report"]


class ConfigError(ValueError):
    """A parameter, a reading or a configuration file is invalid.

    The message names the offending parameter (or file) first.
    """


class SolverFailure(RuntimeError):
    """An SDP solver did not return ``optimal`` after every recovery attempt."""


class InfeasibleError(ValueError):
    """The requested level (gamma) is not achievable: the LMIs are infeasible."""


class VerificationError(RuntimeError):
    """Two independent methods disagree beyond tolerance: the number is not reported."""


def report(fn, *args) -> int:
    """Run a command ``fn(*args)``; on a failure of this package print one line on stderr.

    Returns ``fn``'s exit status, 2 for bad input (:class:`ConfigError`), 3 when a solver
    failed, a level was infeasible or a verification did not pass.
    """
    import sys

    try:
        return fn(*args)
    except ConfigError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except (SolverFailure, VerificationError, InfeasibleError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 3
