"""The theory limits and bounds of MJC (:func:`limits`), from the coupled Riccati equations, checked against a sweep's points."""

from __future__ import annotations

import math

import numpy as np

from ..augmentation import augmented_plants
from ..mjls import JumpSystem, optimal_level
from ..parameters import MODES, Parameters, default_parameters
from ..riccati import sdh_riccati_gamma
from .points import GAMMA_RTOL

__all__ = ["limits"]


def _approach(points, limit: float, end: str) -> dict:
    """How the sweep's MJC approaches ``limit`` at its ``end`` (``"low"`` or ``"high"``).

    Uses the end point and the points within a decade of it (at least its neighbour):
    the limit holds if the end lies above it within ``1e-4``, no more than 1 % away, and
    the gap shrinks towards the end. ``rate`` is the observed ``d log(gap) / d log(value)``
    between the end and its neighbour.
    """
    pts = [p for p in points if p["MJC"] is not None]
    if len(pts) < 2:
        return {"checked": False, "holds": False, "reason": "fewer than two MJC values"}
    inward = pts if end == "low" else pts[::-1]
    v0 = inward[0]["value"]
    tail = [p for p in inward if max(p["value"], v0) / min(p["value"], v0) <= 10.0]
    tail = tail if len(tail) >= 2 else inward[:2]
    gaps = [(p["MJC"] - limit) / limit for p in tail]
    monotone = all(a <= b * (1 + 1e-9) + 1e-12 for a, b in zip(gaps, gaps[1:]))
    rate = None
    if gaps[0] > 0 and gaps[1] > 0:
        rate = float(math.log(gaps[1] / gaps[0]) / math.log(tail[1]["value"] / tail[0]["value"]))
    return {
        "end_value": float(v0),
        "end_MJC": float(tail[0]["MJC"]),
        "rel_gap_at_end": float(gaps[0]),
        "rel_gaps_inwards": [float(g) for g in gaps],
        "observed_rate": rate,
        "from_above": bool(gaps[0] >= -GAMMA_RTOL),
        "gap_shrinks_towards_end": bool(monotone),
        "holds": bool(gaps[0] >= -GAMMA_RTOL and monotone and gaps[0] <= 1e-2),
    }


def limits(result: dict, base: Parameters | None = None) -> dict:
    """The theory limits and bounds of MJC for the sweep ``result``, computed and checked against its points.

    Limit values come from the Riccati equations (no SDP): ``SDH_open`` for
    ``q12 -> infinity``; the coupled-Riccati optimum with ``q12 = 0`` (folded
    absorbing) for ``q12 -> 0``; with ``q21 = 0`` (open absorbing) for
    ``q21 -> 0``. A limit ``holds`` if the sweep's end point lies above it within
    ``1e-4``, no more than 1 % away, and the gap shrinks towards that end over the
    points within a decade of it (see ``_approach``). The limits are computed for the
    as-printed coupling reading (``sum_j q_ij X_j``) only. The bounds ``MJC <= RC`` and
    ``MJC >= max_i gamma_opt(A_i + q_ii/2 I)`` are theorems (checked at every
    point); ``MJC >= max(SDH)`` and ``MJC >= min(SDH)`` are not, and are reported.
    """
    base = default_parameters() if base is None else base
    param, points = result["param"], result["points"]
    plants = augmented_plants(base)
    out: dict = {}
    if param in ("q12", "q21") and base.reading.coupling != "sum_j q_ij X_j":
        out[f"{param} limits"] = {"checked": False, "holds": False, "reason": f"coupling reading {base.reading.coupling!r}: the limits are derived for sum_j q_ij X_j"}
    elif param in ("q12", "q21"):
        sdh = {m: sdh_riccati_gamma(p) for m, p in zip(MODES, plants)}
        q12, q21 = base.Q[0][1], base.Q[1][0]
        if param == "q12":
            Q0 = np.array([[0.0, 0.0], [q21, -q21]])
            lim0 = optimal_level(JumpSystem.from_plants(plants, Q0), lmi6=False).gamma
            out["q12 -> infinity"] = {
                "statement": "instant deployment: X_1 -> X_2 and the q21 terms cancel, so MJC -> SDH_open (any q21)",
                "limit": float(sdh["open"]),
                **_approach(points, sdh["open"], "high"),
            }
            out["q12 -> 0"] = {
                "statement": "wings never open: mode 1 decouples into the folded ARE; MJC -> gamma_MJC(q12 = 0) >= SDH_folded",
                "limit": float(lim0),
                "SDH_folded": float(sdh["folded"]),
                "limit_above_SDH_folded": bool(lim0 >= sdh["folded"] * (1 - 1e-8)),
                **_approach(points, lim0, "low"),
            }
        else:
            Q0 = np.array([[-q12, q12], [0.0, 0.0]])
            lim0 = optimal_level(JumpSystem.from_plants(plants, Q0), lmi6=False).gamma
            out["q21 -> 0"] = {
                "statement": "open wing absorbing: X_2 solves the open ARE, mode 1 sees q12 X_2; MJC -> gamma_MJC(q21 = 0) >= SDH_open",
                "limit": float(lim0),
                "SDH_open": float(sdh["open"]),
                "limit_above_SDH_open": bool(lim0 >= sdh["open"] * (1 - 1e-8)),
                **_approach(points, lim0, "low"),
            }
            out["q21 -> infinity"] = {
                "statement": "(outside the range, not checked here) X_2 -> X_1 and MJC -> SDH_folded, slowly: measured 28.60, 22.23, 21.45, 21.39 at q21 = 10, 1e2, 1e3, 1e4",
                "limit": float(sdh["folded"]),
                "checked": False,
            }
    have = [p for p in points if p["MJC"] is not None and p["RC"] is not None and p["SDH_folded"] is not None and p["SDH_open"] is not None]

    def where(pred):
        return [p["value"] for p in have if not pred(p)]

    out["MJC <= RC"] = {"kind": "theorem (the RC pair satisfies the jump BRL with X_1 = X_2)", "fails_at": where(lambda p: p["MJC"] <= p["RC"] * (1 + GAMMA_RTOL))}
    out["MJC >= max_i gamma_opt(A_i + q_ii/2 I)"] = {
        "kind": "theorem (q_ij X_j >= 0 only adds to the output)",
        "fails_at": where(lambda p: p["checks"]["theory"]["MJC >= max_i gamma_opt(A_i + q_ii/2 I)"]),
    }
    out["MJC >= max(SDH)"] = {"kind": "not a theorem", "fails_at": where(lambda p: p["MJC"] >= max(p["SDH_folded"], p["SDH_open"]) * (1 - GAMMA_RTOL))}
    out["MJC >= min(SDH)"] = {"kind": "not a theorem (observed)", "fails_at": where(lambda p: p["MJC"] >= min(p["SDH_folded"], p["SDH_open"]) * (1 - GAMMA_RTOL))}
    for key in ("MJC <= RC", "MJC >= max_i gamma_opt(A_i + q_ii/2 I)", "MJC >= max(SDH)", "MJC >= min(SDH)"):
        out[key]["holds"] = not out[key]["fails_at"] and bool(have)
    return out
