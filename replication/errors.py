"""Errors of the package, each naming what went wrong first."""

from __future__ import annotations

__all__ = ["ConfigError", "SolverFailure", "VerificationError", "InfeasibleError"]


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
