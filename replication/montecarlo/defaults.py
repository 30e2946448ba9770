"""The study's default grid (a module of constants only: the command line reads it without loading the study)."""

__all__ = ["DEFAULT_PATHS", "DEFAULT_SEED", "DEFAULT_HORIZON", "DEFAULT_STEP", "READING_PATHS", "READING_HORIZON"]

DEFAULT_PATHS = 10000
"""Sample paths of the stored study (``make montecarlo``: ``figures/montecarlo.json``)."""

DEFAULT_SEED = 0
"""Seed of the stored studies."""

DEFAULT_HORIZON = 300.0
"""Horizon of the energy-gain runs, s: three open-wing dwell times (``1/q21 = 100 s``)."""

DEFAULT_STEP = 0.01
"""Grid step, s."""

READING_PATHS = 2000
"""Sample paths of the stored study under the Note's reading (``make montecarlo``: ``figures/note_reading/``)."""

READING_HORIZON = 60.0
"""Horizon of the stored study under the Note's reading, s."""
