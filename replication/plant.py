"""Sec. II.B and Table 1: the short-period model of the UAV.

State ``x_a = [V_w, q]`` (ft/s, rad/s), control ``delta_e`` (rad),
disturbance ``d = [Vw_dist_dot, q_dist_dot]`` (ft/s^2, rad/s^2) and output
the normal acceleration ``a_z`` (ft/s^2) measured ``l_x`` ft ahead of the
centre of gravity::

    x_a' = A_a x_a + B_a delta_e + G_a d
    a_z  = C_a x_a + D_a delta_e
    A_a = [[Z_w, Z_q + U_0], [M_w, M_q]],   B_a = [Z_de, M_de]^T,   G_a = I_2
    C_a = [Z_w - l_x M_w, Z_q - l_x M_q],   D_a = Z_de - l_x M_de
"""

from __future__ import annotations

from typing import NamedTuple

import control
import numpy as np

from .parameters import Parameters, ShortPeriod

__all__ = ["CA_Q", "ShortPeriodMatrices", "short_period_matrices", "plant_matrices", "short_period", "open_loop_poles"]


class ShortPeriodMatrices(NamedTuple):
    """The matrices of Sec. II.B for one wing state."""

    A_a: np.ndarray
    """(2, 2) state matrix."""
    B_a: np.ndarray
    """(2, 1) elevon input matrix."""
    G_a: np.ndarray
    """(2, 2) disturbance input matrix (identity)."""
    C_a: np.ndarray
    """(1, 2) normal-acceleration output matrix."""
    D_a: np.ndarray
    """(1, 1) elevon feedthrough to the normal acceleration."""


CA_Q = {
    "Zq - lx*Mq": lambda sp, lx: sp.Zq - lx * sp.Mq,
    "Zq": lambda sp, lx: sp.Zq,
    "-lx*Mq": lambda sp, lx: -lx * sp.Mq,
    "ZqU0": lambda sp, lx: sp.ZqU0,
    "ZqU0 - lx*Mq": lambda sp, lx: sp.ZqU0 - lx * sp.Mq,
}
"""Readings of the q-entry of ``C_a`` (Sec. II.B), the printed one first."""


def short_period_matrices(sp: ShortPeriod, lx: float, ca_q: str = "Zq - lx*Mq") -> ShortPeriodMatrices:
    """The short-period matrices of Sec. II.B from one column of Table 1.

    Parameters
    ----------
    sp : ShortPeriod
        Table 1 derivatives of one wing state.
    lx : float
        Accelerometer location ahead of the centre of gravity, ft.
    ca_q : str
        Reading of the q-entry of ``C_a`` (a key of :data:`CA_Q`).

    Returns
    -------
    ShortPeriodMatrices
    """
    if ca_q not in CA_Q:
        raise ValueError(f"ca_q: unsupported reading {ca_q!r}")
    A_a = np.array([[sp.Zw, sp.ZqU0], [sp.Mw, sp.Mq]])
    B_a = np.array([[sp.Zde], [sp.Mde]])
    G_a = np.eye(2)
    C_a = np.array([[sp.Zw - lx * sp.Mw, CA_Q[ca_q](sp, lx)]])
    D_a = np.array([[sp.Zde - lx * sp.Mde]])
    return ShortPeriodMatrices(A_a, B_a, G_a, C_a, D_a)


def plant_matrices(params: Parameters, mode: str) -> ShortPeriodMatrices:
    """The Sec. II.B matrices of ``mode`` under the parameters' reading (Table 1 rows, ``l_x``, ``C_a``)."""
    return short_period_matrices(params.mode(mode), params.lx_signed, params.reading.ca_q)


def short_period(params: Parameters, mode: str) -> control.StateSpace:
    """Short-period model of Sec. II.B as a :class:`control.StateSpace`.

    Inputs ``[delta_e, Vw_dist_dot, q_dist_dot]``, states ``[V_w, q]``,
    output ``a_z``.
    """
    m = plant_matrices(params, mode)
    return control.ss(
        m.A_a,
        np.hstack([m.B_a, m.G_a]),
        m.C_a,
        np.hstack([m.D_a, np.zeros((1, 2))]),
        inputs=["delta_e", "Vw_dist_dot", "q_dist_dot"],
        states=["V_w", "q"],
        outputs=["a_z"],
        name=f"short_period_{mode}",
    )


def open_loop_poles(params: Parameters, mode: str) -> np.ndarray:
    """Poles of the short-period dynamics ``A_a`` of ``mode``, 1/s, sorted."""
    m = plant_matrices(params, mode)
    return np.sort_complex(np.linalg.eigvals(m.A_a))
