"""Every figure of the package, drawn reproducibly (fixed SVG ids, no dates or versions in the files).

Fig. 1a: transition probabilities ``P_11`` (solid) and ``P_12`` (dash-dotted).
Figs. 1b and 1c: angle of attack and elevon angle, 4.5-7 s, RC dashed, MJC
dotted, SDH dash-dotted (the Note's line styles). Beyond the Note: the Monte
Carlo energy gains (:func:`montecarlo_figure`), the random-deployment scenario
(:func:`scenario_figure`) and a certified sweep (:func:`sweep_figure`).

The package's matplotlib settings (:data:`MATPLOTLIB_RC`) are applied as a
context (:func:`matplotlib.rc_context`) by each figure function and by
:func:`save`: importing this module changes no global setting, and a
notebook's own figures keep its settings. The backend is the caller's choice
(the command line selects Agg).
"""

from __future__ import annotations

import functools
import io
from pathlib import Path

import matplotlib
import matplotlib.pyplot as plt
import numpy as np

from .files import write_atomic
from .markov import transition_probabilities
from .parameters import Parameters
from .simulation import simulate

__all__ = ["STYLES", "MATPLOTLIB_RC", "SCENARIO_METRICS", "fig1a", "fig1b_1c", "montecarlo_figure", "scenario_figure", "sweep_figure", "save"]

STYLES = {"RC": "--", "MJC": ":", "SDH": "-."}
"""Line styles of Figs. 1b and 1c, as in the Note."""

MATPLOTLIB_RC = {"svg.hashsalt": "stoica-yaesh-2002", "figure.dpi": 100, "savefig.dpi": 120, "font.size": 10}
"""The settings every figure is drawn and saved with: a fixed salt for the SVG ids (reproducible files), sizes."""


def _styled(draw):
    """``draw`` run inside ``matplotlib.rc_context(MATPLOTLIB_RC)``."""

    @functools.wraps(draw)
    def styled(*args, **kwargs):
        with matplotlib.rc_context(MATPLOTLIB_RC):
            return draw(*args, **kwargs)

    return styled


@_styled
def fig1a(params: Parameters, t_max: float = 10.0):
    """Fig. 1a: ``P_11(t)`` and ``P_12(t)`` for ``theta(0) = 1`` (folded)."""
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


@_styled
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


@_styled
def montecarlo_figure(result: dict):
    """The energy-gain estimates (two standard errors) against the lemma's levels, per design.

    Parameters
    ----------
    result : dict
        :func:`replication.montecarlo.montecarlo` (or ``montecarlo.json``).
    """
    names = [n for n in ("RC", "SDH", "MJC") if n in result["designs"]]
    d = result["designs"]
    fig, ax = plt.subplots(figsize=(5.5, 3.5))
    x = np.arange(len(names))
    ax.bar(x - 0.2, [d[n]["bound"] for n in names], 0.4, color="0.8", edgecolor="k", label="lemma's level (bound)")
    ax.bar(x + 0.2, [d[n]["estimate"] for n in names], 0.4, yerr=[2 * d[n]["standard_error"] for n in names], color="0.45", edgecolor="k", capsize=4, label="Monte Carlo estimate (2 SE)")
    ax.set_xticks(x, names)
    ax.set_ylabel("energy gain sqrt(E|z|^2 / E|w|^2)")
    ax.set_title(f"Mode-adapted disturbances, {result['paths']} paths, {result['horizon_s']:g} s")
    ax.legend(fontsize=8, loc="lower right")
    ax.grid(True, axis="y", alpha=0.3)
    fig.tight_layout()
    return fig


SCENARIO_METRICS = {
    "alpha_peak_excursion_deg": "peak excursion of alpha [deg]",
    "elevon_peak_deg": "peak elevon [deg]",
    "elevon_peak_deviation_deg": "peak elevon deviation from trim [deg]",
    "elevon_energy": "elevon energy [rad^2 s]",
    "elevon_deviation_energy": "energy of the deviation from trim [rad^2 s]",
    "elevon_trim_deg": "elevon trim [deg]",
}
"""The measures of :func:`replication.simulation.metrics` the scenario reports, with their labels and units."""


@_styled
def scenario_figure(scenario: dict, title: str = ""):
    """The random-deployment scenario: each measure against the deployment duration, per design.

    The median over paths (the Note's line styles), the band from the 5 % to the 95 % quantile,
    and the Note's fixed deployment instant (5 s) as dots.

    Parameters
    ----------
    scenario : dict
        ``scenario`` of :func:`replication.montecarlo.montecarlo` (or of ``montecarlo.json``), or
        its ``initial_vw_U0_alpha0_rad``: ``designs.<name>.<duration s>.<measure>.{q05, q50, q95, t_deploy_5s}``.
    title : str
        Above the panels.
    """
    designs = [n for n in ("RC", "SDH", "MJC") if n in scenario["designs"]]
    fig, axes = plt.subplots(2, 3, figsize=(9.6, 5.6), sharex=True)
    for ax, (key, label) in zip(axes.ravel(), SCENARIO_METRICS.items()):
        for k, name in enumerate(designs):
            per = scenario["designs"][name]
            durations = sorted(per, key=float)
            x = [float(d) for d in durations]
            q = {s: [per[d][key][s] for d in durations] for s in ("q05", "q50", "q95", "t_deploy_5s")}
            color = f"C{k}"
            ax.fill_between(x, q["q05"], q["q95"], color=color, alpha=0.18, lw=0)
            ax.plot(x, q["q50"], STYLES[name], color=color, lw=1.4, label=f"{name} median (5-95 % band)")
            ax.plot(x, q["t_deploy_5s"], ".", color=color, ms=5, label=f"{name} at t = 5 s")
        ax.set_title(label, fontsize=9)
        ax.grid(True, alpha=0.3)
    for ax in axes[1]:
        ax.set_xlabel("deployment duration T [s]")
    handles, labels = axes[0, 0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", ncol=3, fontsize=8, frameon=False)
    if title:
        fig.suptitle(title, fontsize=10)
    fig.tight_layout(rect=(0, 0.1, 1, 1))
    return fig


@_styled
def sweep_figure(result: dict):
    """A sweep as a figure: ``gamma_opt`` of each design against the parameter (log-log).

    Line styles as the Note's figures (RC dashed, MJC dotted, SDH dash-dotted); the
    theory limits as arrows at the ends of the range; uncertified points crossed out.

    Parameters
    ----------
    result : dict
        :func:`replication.sweeps.sweep` (or ``sweep-<param>.json``).
    """
    from matplotlib.ticker import LogLocator, NullFormatter, ScalarFormatter

    param, pts = result["param"], result["points"]
    x = [p["value"] for p in pts]
    fig, ax = plt.subplots(figsize=(7.2, 4.0))
    styles = {"RC": ("--", "s", "C0"), "SDH_folded": ("-.", "v", "C1"), "SDH_open": ("-.", "^", "C2"), "MJC": (":", "o", "C3")}
    for name, (ls, mk, color) in styles.items():
        y = [np.nan if p[name] is None else p[name] for p in pts]
        ax.plot(x, y, ls, marker=mk, ms=4, lw=1.4, color=color, label=name.replace("_", " "))
    bad = [(p["value"], p["MJC"] if p["MJC"] is not None else np.nan) for p in pts if not p["certified"]]
    if bad:
        ax.plot(*zip(*bad), "x", color="k", ms=10, mew=1.5, label="not certified")
    printed = {"q12": result["base"]["Q"][0][1], "q21": result["base"]["Q"][1][0], "beta": result["base"]["beta"], "rho": result["base"]["rho"]}[param]
    ax.axvline(printed, color="0.6", lw=0.8, label=f"base {param} = {printed:g}")
    for key, lim in result.get("limits", {}).items():
        if "->" in key and lim.get("checked", True) and "limit" in lim:
            high = "infinity" in key
            ax.plot([x[-1] if high else x[0]], [lim["limit"]], ">" if high else "<", color="k", ms=7, mfc="none", label=f"limit {key.replace('infinity', 'inf')}: {lim['limit']:.4g}")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.yaxis.set_major_locator(LogLocator(base=10, subs=(1.0, 2.0, 5.0)))
    ax.yaxis.set_major_formatter(ScalarFormatter())
    ax.yaxis.set_minor_formatter(NullFormatter())
    ax.set_xlabel({"q12": "$q_{12}$ [1/s] (deployment rate)", "q21": "$q_{21}$ [1/s] (refolding rate)", "beta": r"$\beta$ (weight on $\xi$)", "rho": r"$\rho$ (weight on $\delta_{ec}$)"}[param])
    ax.set_ylabel(r"$\gamma_{opt}$")
    ax.set_title(f"Optimal levels against {param} ({'all points certified' if result['certified'] else 'NOT all points certified'})", fontsize=10)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7, loc="center left", bbox_to_anchor=(1.01, 0.5))
    fig.tight_layout()
    return fig


@_styled
def save(fig, path_stem: Path) -> list[Path]:
    """Save ``fig`` as ``.png`` and ``.svg`` with no date or software metadata, each file written as one step; close it.

    Returns
    -------
    list of pathlib.Path
        The two files (:func:`replication.files.write_atomic`).
    """
    path_stem = Path(path_stem)
    out = []
    for ext, meta in ((".png", {"Software": None}), (".svg", {"Date": None, "Creator": None})):
        buffer = io.BytesIO()
        fig.savefig(buffer, format=ext[1:], metadata=meta)
        out.append(write_atomic(path_stem.with_suffix(ext), buffer.getvalue()))
    plt.close(fig)
    return out
