"""The study's default grid (a module of constants only: the command line reads it without loading the study)."""

__all__ = ["DEFAULT_HORIZON", "DEFAULT_STEP"]

DEFAULT_HORIZON = 300.0
"""Horizon of the energy-gain runs, s: three open-wing dwell times (``1/q21 = 100 s``)."""

DEFAULT_STEP = 0.01
"""Grid step, s."""
