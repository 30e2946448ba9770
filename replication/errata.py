"""Errata of the Note: each typo or inconsistency, with the evidence and the reading used.

The evidence comes from the computation (the forensics readings and the free
fit, :mod:`replication.forensics`) or from the algebra; each entry says which
reading the replication uses and why. OCR artefacts of the transcript (broken
words, the split gain vectors, the stray "]") are not listed: they are the
transcript's, not the authors'.
"""

from __future__ import annotations

import numpy as np

from . import published
from .parameters import Parameters
from .simulation import initial_state

__all__ = ["errata"]


def _reading(readings: list[dict], id: str) -> dict:
    return next(r for r in readings if r["id"] == id)


def _fmt(x) -> str:
    return f"{x:.4g}" if isinstance(x, (int, float)) else str(x)


def errata(readings: list[dict], fit: dict, base: Parameters | None = None) -> list[dict]:
    """The errata list, with evidence computed from ``readings`` and ``fit``.

    Each entry: ``id``, ``where``, ``printed`` (what the Note says), ``finding``,
    ``evidence``, ``reading`` (what the replication uses) and ``why``.
    """
    params = base or Parameters()
    as_printed = _reading(readings, "as_printed")
    zq = _reading(readings, "ca_q_Zq")
    xi = _reading(readings, "coupling_Xi")
    fp = fit["parameters"]
    sdh_xi = {m: xi["results"]["gamma_opt"][f"gamma_opt.SDH.{m}"] for m in ("folded", "open")}
    mjc_xi = xi["results"]["gamma_opt"]["gamma_opt.MJC"]
    alpha_initial_deg = float(np.degrees(initial_state(params)[0] / params.folded.U0))
    alpha_state = _reading(readings, "alpha_state")
    entries = [
        {
            "id": "ca_q",
            "where": "Sec. II.B, C_a",
            "printed": "C_a = [Z_w - l_x M_w, Z_q - l_x M_q]",
            "finding": (
                "The Note's numbers were computed with the q-entry of C_a equal to Z_q alone: the -l_x M_q term is missing "
                "from the computation, not from the printed equation (which is right: a_z = ... - l_x q-dot)."
            ),
            "evidence": (
                f"Read as printed, the worst relative error against the 13 printed gammas, norms and levels is {as_printed['max_rel_error']:.1%}; "
                f"with Z_q alone it is {zq['max_rel_error']:.2%}, every one within the LMI Control Toolbox's 1 %. Independently, a free fit of "
                f"C_a and D_a of both modes to 8 printed figures puts the q-entry at {fp['folded.Ca_q']['fitted']:.4g} (folded; Z_q = "
                f"{params.folded.Zq:.4g}, Z_q - l_x M_q = {fp['folded.Ca_q']['table1']:.4g}) and {fp['open.Ca_q']['fitted']:.4g} (open; Z_q = "
                f"{params.open.Zq:.4g}), leaves D_a within {max(abs(fp['folded.Da']['ratio'] - 1), abs(fp['open.Da']['ratio'] - 1)):.1%} of Table 1, "
                f"and predicts the 5 figures it did not see within {fit['max_predicted_rel_error']:.2%}."
            ),
            "reading": "As printed (Z_q - l_x M_q) for the model; Z_q alone (reading ca_q_Zq) as the ledger's second column.",
            "why": (
                "The printed equation is the physically consistent one and is what the Note states; the reading that "
                "reproduces the numbers is a finding about how they were computed, not a correction of the model."
            ),
        },
        {
            "id": "eq4_coupling",
            "where": "Sec. III, Eq. (4)",
            "printed": "sum_j q_ij X_i",
            "finding": "Should be sum_j q_ij X_j. With X_i the sum is X_i times a row sum of Q, which is zero: the jump would leave no trace in the lemma.",
            "evidence": (
                f"Taken literally (reading coupling_Xi) the modes decouple and the MJC optimum is the larger per-mode optimum: "
                f"{_fmt(mjc_xi)} against SDH {_fmt(sdh_xi.get('folded'))} and {_fmt(sdh_xi.get('open'))}; the printed MJC gamma is "
                f"{published.RESULTS['gamma_opt.MJC'].value:g}. LMI (6), as printed, carries sqrt(q_ij) S_i and -S_j, which is the X_j form."
            ),
            "reading": "sum_j q_ij X_j (LMI (6) as printed).",
            "why": "It is the form LMI (6) is derived from, and the one under which the printed numbers reproduce.",
        },
        {
            "id": "matrices_list",
            "where": "Sec. III, after Eq. (4)",
            "printed": '"The matrices A, G, B, D, and D are piecewise constant"',
            "finding": "The second D should be L; and the C_i = C[theta(t)] defined just before plays no role (L is the output matrix of z).",
            "evidence": "Algebra: Eqs. (1)-(6) use A, B, G, L and D only.",
            "reading": "A_i, B_i, G_i, L_i, D_i per mode.",
            "why": "The only reading consistent with Eqs. (1)-(6).",
        },
        {
            "id": "vw0_units",
            "where": "Sec. IV.B, initial conditions",
            "printed": "V_w0 = alpha_0 pi/180, alpha_0 = 2 deg",
            "finding": "V_w is a speed (ft/s); alpha_0 pi/180 is an angle in rad. Read literally, the initial angle of attack alpha = V_w/U_0 is a tiny fraction of 2 deg.",
            "evidence": (
                f"As printed, alpha(0) = V_w0/U_0 = {alpha_initial_deg:.3g} deg. The alternative that the first state was alpha itself "
                f"(reading alpha_state) reproduces only {sum(float(v) <= published.GAMMA_TOL for v in alpha_state['errors'].values())} "
                f"of the {len(alpha_state['errors'])} printed figures."
            ),
            "reading": "As printed (V_w0 = alpha_0 pi/180 ft/s); V_w0 = U_0 alpha_0 pi/180 is available as the reading initial_vw = U0_alpha0_rad.",
            "why": "The initial condition does not enter any printed number (gammas, norms, levels); the deployment transient of Figs. 1b-1c starts from trim either way.",
        },
        {
            "id": "g_sign",
            "where": "Sec. IV.B, acceleration command",
            "printed": '"jumps to -1 g = 32.174 ft/s^2 (pitch up)"',
            "finding": "-1 g is -32.174 ft/s^2: the sign is lost on the number. With the z axis down (Z_w < 0 in Table 1), a pitch-up acceleration is negative.",
            "evidence": f"Table 1: Z_w = {params.folded.Zw:g} < 0 (lift opposes positive w), so body z points down.",
            "reading": "a_zc = -32.174 ft/s^2 (reading command_sign = minus_1g); +32.174 is the reading plus_1g.",
            "why": "It is what the words -1 g and pitch up both say.",
        },
        {
            "id": "table1_units",
            "where": "Table 1",
            "printed": "eight units for seven rows",
            "finding": "The unit column does not match the rows.",
            "evidence": "Units from the equations of Sec. II.B: Z_w 1/s; Z_q + U_0 ft/s; Z_de ft/(s^2 rad); M_de 1/s^2; Z_q ft/s; M_w 1/(ft s); M_q 1/s.",
            "reading": "Values as printed, in the units the equations imply (the transcript note gives the row order).",
            "why": "The readings that rescale or swap rows (forensics) do not reproduce the printed numbers; the as-printed values with Z_q alone in C_a do.",
        },
        {
            "id": "pitch_step_units",
            "where": "Sec. IV.B, disturbances",
            "printed": '"a corresponding step change of 0.56 rad/s in pitch rate"',
            "finding": "The step enters q_dist_dot, a pitch acceleration: rad/s^2.",
            "evidence": "Sec. II.B: d = [Vw_dist_dot, q_dist_dot] enters x_a-dot through G_a = I.",
            "reading": "0.56 rad/s^2 on q-dot.",
            "why": "The units of the equation it enters.",
        },
        {
            "id": "servo_dot",
            "where": "Sec. II.C, servo model",
            "printed": "delta_e = -(delta_e - delta_ec)/tau",
            "finding": "The left-hand side is delta_e-dot (the augmented A and B print -30 and 30).",
            "evidence": "Algebra: the augmented matrices of Sec. II.C.",
            "reading": "delta_e-dot = -(delta_e - delta_ec)/tau, tau = 1/30 s.",
            "why": "The only reading consistent with A and B.",
        },
    ]
    return entries
