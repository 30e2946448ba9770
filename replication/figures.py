"""Figs. 1a-1c, drawn reproducibly (fixed SVG ids, no dates or versions in the files).

Fig. 1a: transition probabilities ``P_11`` (solid) and ``P_12`` (dash-dotted).
Figs. 1b and 1c: angle of attack and elevon angle, 4.5-7 s, RC dashed, MJC
dotted, SDH dash-dotted (the Note's line styles).
"""

from __future__ import annotations

from pathlib import Path

import matplotlib.pyplot as plt

from .markov import transition_probabilities
from .parameters import Parameters
from .simulation import simulate

__all__ = ["STYLES", "fig1a", "fig1b_1c", "save"]

STYLES = {"RC": "--", "MJC": ":", "SDH": "-."}
"""Line styles of Figs. 1b and 1c, as in the Note."""

plt.rcParams.update({"svg.hashsalt": "stoica-yaesh-2002", "figure.dpi": 100, "savefig.dpi": 120, "font.size": 10})


def fig1a(params: Parameters, t_max: float = 10.0):
    """Fig. 1a: ``P_11(t)`` and ``P_12(t)`` for ``theta(0) = 1`` (folded)."""
    import numpy as np

    t = np.linspace(0.0, t_max, 401)
    P = transition_probabilities(params.Q, t)
    fig, ax = plt.subplots(figsize=(5.5, 3.5))
    ax.plot(t, P[:, 0, 0], "-", color="k", label="$P_{1,1}$ (stay folded)")
    ax.plot(t, P[:, 0, 1], "-.", color="k", label="$P_{1,2}$ (open)")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("probability")
    ax.set_title("Fig. 1a  Transition probability")
    ax.grid(True, alpha=0.3)
    ax.legend()
    fig.tight_layout()
    return fig


def fig1b_1c(params: Parameters, gains: dict, duration: float | None = None):
    """Figs. 1b (angle of attack) and 1c (elevon angle) for ``gains = {design: {mode: K}}``."""
    responses = {name: simulate(params, g, duration=duration) for name, g in gains.items()}
    lo, hi = params.plot_window
    figs = []
    for key, label, title in (("alpha_deg", "angle of attack [deg]", "Fig. 1b  Angle of attack"), ("elevon_deg", "elevon angle [deg]", "Fig. 1c  Elevon angle")):
        fig, ax = plt.subplots(figsize=(5.5, 3.5))
        for name in ("RC", "MJC", "SDH"):
            r = responses[name]
            window = (r.t >= lo) & (r.t <= hi)
            ax.plot(r.t[window], getattr(r, key)[window], STYLES[name], color="k", label=name)
        ax.set_xlim(lo, hi)
        ax.set_xlabel("time [s]")
        ax.set_ylabel(label)
        ax.set_title(title)
        ax.grid(True, alpha=0.3)
        ax.legend()
        fig.tight_layout()
        figs.append(fig)
    return figs[0], figs[1]


def save(fig, path_stem: Path) -> list[Path]:
    """Save ``fig`` as ``.png`` and ``.svg`` with no date or software metadata; close it."""
    path_stem = Path(path_stem)
    out = []
    for ext, meta in ((".png", {"Software": None}), (".svg", {"Date": None, "Creator": None})):
        path = path_stem.with_suffix(ext)
        fig.savefig(path, metadata=meta)
        out.append(path)
    plt.close(fig)
    return out
