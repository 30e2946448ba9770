"""Sec. IV.A, second comparison: the stochastic (Markov-jump) attenuation level of given gains.

The level of gains ``K_1, K_2`` (RC: ``K_1 = K_2``) is the smallest ``gamma``
for which the bounded real lemma (4) holds for the closed loop (3): there are
``X_i > 0`` with

.. math::

    \\begin{bmatrix} A_{cl,i}^T X_i + X_i A_{cl,i} + \\sum_j q_{ij} X_j + C_{cl,i}^T C_{cl,i} & X_i G_i \\\\
    G_i^T X_i & -\\gamma^2 I \\end{bmatrix} < 0,

``A_cl,i = A_i + B K_i``, ``C_cl,i = L + D K_i``. It is computed by
:func:`replication.mjls.attenuation_level`: a certificate ``X_i`` found by
Newton's method on the bounded-real Riccati equations and a Farkas
certificate below, both checked in exact arithmetic, at most
:data:`LEVEL_RTOL` apart.
"""

from __future__ import annotations

from .mjls import JumpSystem, Level, attenuation_level

__all__ = ["LEVEL_RTOL", "stochastic_level", "comparison"]

LEVEL_RTOL = 1e-4
"""Required width of every level's bracket."""


def stochastic_level(system: JumpSystem, gains) -> Level:
    """The Markov-jump bounded-real level of ``gains`` on ``system``, Eq. (4), bracketed.

    Parameters
    ----------
    system : JumpSystem
        The wing system (:func:`replication.design.jump_system`).
    gains : sequence of array_like
        ``K_i`` per mode (``(1, 4)`` or 4 entries each); pass the same gain twice for RC.

    Returns
    -------
    Level
        ``value`` certified achieved, ``lower`` proven not; an unstable closed loop has both
        infinite. The bracket may be wider than :data:`LEVEL_RTOL` only where the provers could
        not narrow it (``Level.width`` says; the pipeline's verification then fails).

    Example
    -------
    >>> from replication.design import jump_system
    >>> from replication.parameters import default_parameters
    >>> from replication import published
    >>> K = [published.PRINTED_GAINS["MJC"][m] for m in ("folded", "open")]
    >>> lev = stochastic_level(jump_system(default_parameters()), K)
    >>> round(lev.value, 2)
    26.33
    """
    return attenuation_level(system, gains, LEVEL_RTOL, strict=False)


def comparison(system: JumpSystem, designs_gains: dict) -> dict:
    """The stochastic comparison of Sec. IV.A: ``{design: Level}`` for ``{design: [K_1, K_2]}``."""
    return {name: stochastic_level(system, gains) for name, gains in designs_gains.items()}
