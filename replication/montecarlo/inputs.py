"""The input checks of the Monte Carlo: each refuses a bad argument with a :class:`~replication.errors.ConfigError` naming it."""

from __future__ import annotations

import math

import numpy as np

from ..augmentation import AugmentedPlant
from ..errors import ConfigError
from ..parameters import MODES
from ..theorem import as_gain

__all__ = ["check_count", "check_positive", "grid_steps", "check_mode", "check_rng", "check_gains", "check_plants"]


def check_count(value, name: str) -> int:
    """``value`` as an ``int``, which must be at least 1 (a number of paths or steps).

    Raises
    ------
    ConfigError
        Named ``name``.
    """
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 1:
        raise ConfigError(f"{name}: must be an integer >= 1, got {value!r}")
    return int(value)


def check_positive(value, name: str) -> float:
    """``value`` as a ``float``, which must be finite and positive (a step, a horizon, a margin).

    Raises
    ------
    ConfigError
        Named ``name``.
    """
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)) or not math.isfinite(value) or value <= 0:
        raise ConfigError(f"{name}: must be a positive finite number, got {value!r}")
    return float(value)


def grid_steps(horizon, step) -> int:
    """Number of grid steps ``horizon / step``; the horizon must be a multiple of the step.

    Raises
    ------
    ConfigError
        Named ``horizon`` or ``step``.
    """
    horizon, step = check_positive(horizon, "horizon"), check_positive(step, "step")
    ratio = horizon / step
    n = int(round(ratio))
    if n < 1 or abs(ratio - n) > 1e-9 * max(ratio, 1.0):
        raise ConfigError(f"horizon: {horizon} s is not a positive multiple of the step {step} s")
    return n


def check_mode(theta0) -> int:
    """The initial mode ``theta0``: 0 (folded) or 1 (open).

    Raises
    ------
    ConfigError
        Named ``theta0``.
    """
    if isinstance(theta0, bool) or not isinstance(theta0, (int, np.integer)) or theta0 not in (0, 1):
        raise ConfigError(f"theta0: the initial mode must be 0 (folded) or 1 (open), got {theta0!r}")
    return int(theta0)


def check_rng(rng) -> np.random.Generator:
    """``rng``, which must be a :class:`numpy.random.Generator`.

    Raises
    ------
    ConfigError
        Named ``rng``.
    """
    if not isinstance(rng, np.random.Generator):
        raise ConfigError(f"rng: must be a numpy.random.Generator (e.g. numpy.random.Generator(numpy.random.PCG64(seed))), got {type(rng).__name__}")
    return rng


def check_gains(gains, plants) -> list[np.ndarray]:
    """``[K_folded, K_open]`` from a sequence or a ``{mode: K}`` mapping, each (1, n).

    Raises
    ------
    ConfigError
        Named ``gains`` (a missing mode, a wrong count) or ``K`` (a wrong shape, :func:`replication.theorem.as_gain`).
    """
    if isinstance(gains, dict):
        missing = [m for m in MODES if m not in gains]
        if missing:
            raise ConfigError(f"gains: missing the gain of mode {missing[0]!r}")
        gains = [gains[m] for m in MODES]
    if len(gains) != len(plants):
        raise ConfigError(f"gains: one gain per mode is needed ({len(plants)}), got {len(gains)}")
    return [as_gain(k, p) for k, p in zip(gains, plants)]


def check_plants(plants) -> list[AugmentedPlant]:
    """``plants`` as a list of the two wing states' plants (folded, open).

    Raises
    ------
    ConfigError
        Named ``plants``.
    """
    plants = list(plants)
    if len(plants) != 2:
        raise ConfigError(f"plants: the wing has two states, so two plants are needed, got {len(plants)}")
    return plants
