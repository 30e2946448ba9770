"""Sec. II.C: the plant augmented with the servo and the integral action.

State ``x = [V_w, q, delta_e, xi]``, control ``u = delta_ec`` (rad),
exogenous input ``w = [a_zc, Vw_dist_dot, q_dist_dot]`` and performance
output ``z = [beta xi, rho delta_ec]``::

    x' = A x + B u + G w,      z = L x + D u
    delta_e' = -(delta_e - delta_ec)/tau,      xi' = a_z - a_zc
"""

from __future__ import annotations

from typing import NamedTuple

import control
import numpy as np

from .errors import ConfigError
from .parameters import MODES, Parameters
from .plant import plant_matrices

__all__ = ["AugmentedPlant", "augmented_plant", "augmented_plants", "as_statespace", "control_weight", "STATES", "EXOGENOUS", "OUTPUTS"]

STATES = ("V_w", "q", "delta_e", "xi")
EXOGENOUS = ("a_zc", "Vw_dist_dot", "q_dist_dot")
OUTPUTS = ("beta_xi", "rho_delta_ec")


class AugmentedPlant(NamedTuple):
    """The augmented matrices of Sec. II.C for one wing state."""

    A: np.ndarray
    """(4, 4) state matrix."""
    B: np.ndarray
    """(4, 1) control input matrix (elevon command)."""
    G: np.ndarray
    """(4, 3) exogenous input matrix."""
    L: np.ndarray
    """(2, 4) performance output matrix."""
    D: np.ndarray
    """(2, 1) performance feedthrough of the control."""


def augmented_plant(params: Parameters, mode: str, full_exogenous: bool = False) -> AugmentedPlant:
    """The augmented plant ``(A, B, G, L, D)`` of Sec. II.C for ``mode``.

    As printed: ``A = [[A_a, B_a, 0], [0, -1/tau, 0], [C_a, D_a, 0]]``,
    ``B = [0, 0, 1/tau, 0]^T``, ``G = [[0, I_2], [0, 0], [-1, 0]]``,
    ``L = [[0, 0, 0, beta], [0, 0, 0, 0]]``, ``D = [0, rho]^T`` (the Note
    prints ``-30`` and ``30`` for ``tau = 1/30 s``). The parameters' reading
    then places the disturbance in ``a_z``, the command's unit, the units of
    the states and of the elevon, and which inputs ``w`` holds (see
    :class:`~replication.parameters.Reading`).

    Parameters
    ----------
    full_exogenous : bool
        Keep all three exogenous inputs whatever the reading (the simulation
        always applies the command).
    """
    r = params.reading
    m = plant_matrices(params, mode)
    A = np.zeros((4, 4))
    A[:2, :2] = m.A_a
    A[:2, 2:3] = m.B_a
    A[2, 2] = -1.0 / params.tau
    A[3:4, :2] = m.C_a
    A[3:4, 2:3] = m.D_a
    B = np.zeros((4, 1))
    B[2, 0] = 1.0 / params.tau
    G = np.zeros((4, 3))
    G[:2, 1:] = m.G_a
    G[3, 0] = -(params.g if r.command_unit == "g" else 1.0)
    if r.disturbance_in_az in ("q_dot", "both"):
        G[3, 2] = -params.lx_signed  # a_z = ... - l_x q-dot sees q_dist_dot
    if r.disturbance_in_az == "both":
        G[3, 1] = 1.0  # a_z = V_w-dot - U_0 q sees Vw_dist_dot
    L = np.zeros((2, 4))
    L[0, 3] = params.beta
    D = np.array([[0.0], [params.rho]])
    # units and first state: x_new = S x with the exogenous inputs read in the new units
    S = np.diag(
        [
            1.0 / params.mode(mode).U0 if r.first_state == "alpha" else 1.0,
            DEG if r.pitch_rate_unit == "deg" else 1.0,
            DEG if r.elevon_unit == "deg" else 1.0,
            1.0,
        ]
    )
    Si = np.diag(1.0 / np.diag(S))
    u_scale = DEG if r.elevon_unit == "deg" else 1.0
    A, B, L = S @ A @ Si, S @ B / u_scale, L @ Si
    if r.exogenous == "Vw_dot, q_dot" and not full_exogenous:
        G = G[:, 1:]
    return AugmentedPlant(A, B, G, L, D)


DEG = 180.0 / np.pi
"""Degrees per radian."""


def augmented_plants(params: Parameters) -> tuple[AugmentedPlant, AugmentedPlant]:
    """The augmented plants of both modes, ``(folded, open)``."""
    return tuple(augmented_plant(params, mode) for mode in MODES)


def control_weight(plant: AugmentedPlant, rtol: float = 1e-12) -> np.ndarray:
    """Check the orthogonality assumption ``D^T [D, L] = [R, 0]`` (Sec. III); return ``R``.

    Raises
    ------
    ConfigError
        Named ``D`` if ``D^T L != 0`` or ``R = D^T D`` is not positive definite.
    """
    _, _, _, L, D = plant
    R = D.T @ D
    cross = D.T @ L
    scale = max(np.abs(D).max() * np.abs(L).max(), 1.0)
    if np.abs(cross).max() > rtol * scale:
        raise ConfigError(f"D: the orthogonality assumption D^T L = 0 of Sec. III fails (max |D^T L| = {np.abs(cross).max():.3g})")
    if np.min(np.linalg.eigvalsh(R)) <= 0:
        raise ConfigError("D: R = D^T D is not positive definite (rho = 0?)")
    return R


def as_statespace(plant: AugmentedPlant, mode: str = "") -> control.StateSpace:
    """The augmented plant as a :class:`control.StateSpace` with inputs ``[w, u]`` and output ``z``."""
    return control.ss(
        plant.A,
        np.hstack([plant.G, plant.B]),
        plant.L,
        np.hstack([np.zeros((plant.L.shape[0], plant.G.shape[1])), plant.D]),
        inputs=[*EXOGENOUS, "delta_ec"],
        states=list(STATES),
        outputs=list(OUTPUTS),
        name=f"augmented_{mode}" if mode else None,
    )
