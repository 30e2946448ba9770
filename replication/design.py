"""Sec. IV: the three controller designs, RC, SDH and MJC.

* **RC**, the robust (quadratically stabilising) controller of Boyd et al.
  (1994): one gain and one Lyapunov matrix common to both vertices of the
  polytope: LMI (6) with ``q = 0`` and ``S_1 = S_2``.
* **SDH**, a separate state-feedback H-infinity design at each vertex:
  LMI (6) for one mode with ``q = 0``.
* **MJC**, the Markovian jump controller of the Theorem: LMI (6) with the
  rate matrix ``Q``.

For each design ``gamma_opt`` is the infimum (maximal ``gamma^-2`` in one
SDP) and the gains are designed at ``gamma_design = BACKOFF * gamma_opt``
(gains at the optimum blow up) as the central gains of LMI (5) at the
maximal ``S`` (which tends to the stabilizing Riccati solution). Every
number is verified a second way (see ``verification`` in the result).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from .augmentation import augmented_plants
from .deterministic import closed_loop_norm
from .errors import VerificationError
from .parameters import MODES, Parameters
from .riccati import coupled_riccati, hinf_riccati, riccati_gain, sdh_riccati_gamma
from .stochastic import stochastic_level
from .theorem import solve_lmi6, solve_yw
from .verification import agreement, bound

__all__ = ["BACKOFF", "GAMMA_RTOL", "GAIN_RTOL", "Design", "design_rc", "design_sdh", "design_mjc", "all_designs"]

BACKOFF = 1.01
"""``gamma_design = BACKOFF * gamma_opt``."""

GAMMA_RTOL = 1e-4
"""Agreement required between the two methods for every optimal gamma."""

GAIN_RTOL = 1e-2
"""Agreement required between the LMI and the Riccati central gains (vector 2-norm, relative)."""

YW_FACTOR = 1 + 1e-3
"""The (Y, W) route must be feasible at ``gamma_opt * YW_FACTOR`` (closer to the optimum it is ill-posed: measured)."""


class Design(NamedTuple):
    """One design of Sec. IV.

    Attributes
    ----------
    name : str
        ``"RC"``, ``"SDH"`` or ``"MJC"``.
    gamma_opt : float or dict
        Optimal level (SDH: per mode).
    gamma_design : float or dict
        Level at which the gains are designed.
    K : dict
        ``{"folded": (1, 4) array, "open": (1, 4) array}``.
    verification : list of dict
        The independent checks.
    """

    name: str
    gamma_opt: object
    gamma_design: object
    K: dict
    verification: list


def _gain_agreement(quantity, K_lmi, K_check, check_method) -> dict:
    return agreement(quantity, "LMI (6) at gamma_design, maximal trace S, central gain of LMI (5)", K_lmi, check_method, K_check, GAIN_RTOL)


def design_sdh(params: Parameters) -> Design:
    """SDH: a separate state-feedback H-infinity design at each vertex (Sec. IV)."""
    plants = dict(zip(MODES, augmented_plants(params)))
    gamma_opt, gamma_design, K, checks = {}, {}, {}, []
    for mode, plant in plants.items():
        opt = solve_lmi6([plant], what=f"SDH LMI, wings {mode}")
        ric = sdh_riccati_gamma(plant)
        checks.append(agreement(f"designs.SDH.gamma_opt.{mode}", "LMI (6), q = 0, max gamma^-2 (Clarabel)", opt.gamma, "Riccati/Hamiltonian bisection", ric, GAMMA_RTOL))
        gd = BACKOFF * opt.gamma
        sol = solve_lmi6([plant], gamma=gd, what=f"SDH LMI, wings {mode}")
        checks.append(bound(f"designs.SDH.certificate.{mode}", "max eigenvalue of LMI (6) and of Eq. (4)", max(sol.lmi_max_eig + sol.brl_max_eig), "negative definite", 0.0))
        X = hinf_riccati(plant.A, plant.G, plant.L.T @ plant.L, gd, B=plant.B, R=plant.D.T @ plant.D)
        if X is None:
            raise VerificationError(f"designs.SDH.K.{mode}: the Riccati equation has no stabilizing solution at gamma_design = {gd:.6g}")
        checks.append(_gain_agreement(f"designs.SDH.K.{mode}", sol.K[0], riccati_gain(plant, X), "central Riccati gain -R^-1 B^T X at gamma_design"))
        norm = closed_loop_norm(plant, sol.K[0])
        checks.append(bound(f"designs.SDH.achieved.{mode}", "closed-loop H-infinity norm of the designed gain (ab13dd, checked by sweep)", norm.value, "gamma_design", gd))
        gamma_opt[mode], gamma_design[mode], K[mode] = opt.gamma, gd, sol.K[0]
    return Design("SDH", gamma_opt, gamma_design, K, checks)


def design_rc(params: Parameters) -> Design:
    """RC: one gain, one Lyapunov matrix common to both vertices (Sec. IV, Boyd et al. 1994)."""
    plants = augmented_plants(params)
    if any(not (np.allclose(p.B, plants[0].B) and np.allclose(p.D, plants[0].D)) for p in plants):
        raise VerificationError("RC: B and D differ between modes; the common-S elimination does not apply")
    opt = solve_lmi6(plants, common=True, what="RC LMI")
    second = solve_lmi6(plants, common=True, what="RC LMI (second solver)", solvers=("SCS",), coordinates=np.linalg.cholesky(opt.S[0]))
    checks = [
        agreement("designs.RC.gamma_opt", "LMI (6), common S, max gamma^-2 (Clarabel)", opt.gamma, "the same LMI solved by SCS (in the coordinates of the Clarabel solution)", second.gamma, GAMMA_RTOL)
    ]
    K_yw, eig_yw, _ = solve_yw(plants, opt.gamma * YW_FACTOR, common=True, what="RC (Y, W) synthesis")
    checks.append(bound("designs.RC.gamma_opt.yw", "max eigenvalue of the (Y, W) LMIs at gamma_opt (1 + 1e-3)", eig_yw, "negative definite (feasible)", 0.0))
    for mode, plant in zip(MODES, plants):
        checks.append(bound(f"designs.RC.yw_gain.{mode}", "H-infinity norm of the (Y, W) gain", closed_loop_norm(plant, K_yw[0]).value, "gamma_opt (1 + 1e-3)", opt.gamma * YW_FACTOR))
    gd = BACKOFF * opt.gamma
    sol = solve_lmi6(plants, common=True, gamma=gd, what="RC LMI")
    checks.append(bound("designs.RC.certificate", "max eigenvalue of LMI (6) and of Eq. (4), both vertices", max(sol.lmi_max_eig + sol.brl_max_eig), "negative definite", 0.0))
    for mode, plant in zip(MODES, plants):
        checks.append(bound(f"designs.RC.achieved.{mode}", "closed-loop H-infinity norm of the designed gain", closed_loop_norm(plant, sol.K[0]).value, "gamma_design", gd))
    return Design("RC", opt.gamma, gd, {mode: sol.K[0] for mode in MODES}, checks)


def design_mjc(params: Parameters) -> Design:
    """MJC: the Theorem, LMI (6) with the rate matrix ``Q`` (Secs. III and IV)."""
    plants = augmented_plants(params)
    Q = params.Q_effective
    opt = solve_lmi6(plants, Q=Q, what="MJC LMI (6)")
    above = coupled_riccati(plants, Q, opt.gamma * (1 + GAMMA_RTOL))
    below = coupled_riccati(plants, Q, opt.gamma * (1 - GAMMA_RTOL))
    checks = [
        {
            "quantity": "designs.MJC.gamma_opt",
            "kind": "bracket",
            "method": "LMI (6), max gamma^-2 (Clarabel)",
            "value": opt.gamma,
            "check_method": "coupled Riccati equations: solvable at gamma_opt (1 + 1e-4), not at gamma_opt (1 - 1e-4)",
            "check_value": [opt.gamma * (1 - GAMMA_RTOL), opt.gamma * (1 + GAMMA_RTOL)],
            "agreement": GAMMA_RTOL,
            "tolerance": GAMMA_RTOL,
            "passed": bool(above is not None and below is None),
        }
    ]
    if not checks[0]["passed"]:
        raise VerificationError(f"designs.MJC.gamma_opt: the coupled Riccati equations do not bracket the LMI optimum {opt.gamma:.8g} to {GAMMA_RTOL:.0e}")
    K_yw, eig_yw, _ = solve_yw(plants, opt.gamma * YW_FACTOR, Q=Q, what="MJC (Y, W) synthesis")
    checks.append(bound("designs.MJC.gamma_opt.yw", "max eigenvalue of the (Y, W) Markov-jump LMIs at gamma_opt (1 + 1e-3)", eig_yw, "negative definite (feasible)", 0.0))
    gd = BACKOFF * opt.gamma
    sol = solve_lmi6(plants, Q=Q, gamma=gd, what="MJC LMI (6)")
    checks.append(bound("designs.MJC.certificate", "max eigenvalue of LMI (6) and of Eq. (4), both modes", max(sol.lmi_max_eig + sol.brl_max_eig), "negative definite", 0.0))
    X = coupled_riccati(plants, Q, gd)
    if X is None:
        raise VerificationError(f"designs.MJC.K: the coupled Riccati equations have no solution at gamma_design = {gd:.6g}")
    for i, mode in enumerate(MODES):
        checks.append(_gain_agreement(f"designs.MJC.K.{mode}", sol.K[i], riccati_gain(plants[i], X[i]), "central gain of the coupled Riccati solution at gamma_design"))
    level = stochastic_level(plants, sol.K, Q)
    checks.append(bound("designs.MJC.achieved", "stochastic BRL level of the designed gains", level.value, "gamma_design", gd))
    return Design("MJC", opt.gamma, gd, {mode: sol.K[i] for i, mode in enumerate(MODES)}, checks)


def all_designs(params: Parameters) -> dict:
    """The three designs, ``{"RC": Design, "SDH": Design, "MJC": Design}``."""
    return {"RC": design_rc(params), "SDH": design_sdh(params), "MJC": design_mjc(params)}
