"""Every figure of the package, drawn reproducibly (fixed SVG ids, no dates or versions in the files).

Fig. 1a: transition probabilities ``P_11`` (solid) and ``P_12`` (dash-dotted).
Figs. 1b and 1c: angle of attack and elevon angle, 4.5-7 s, RC dashed, MJC
dotted, SDH dash-dotted (the Note's line styles). The book's other figures:
the short-period poles and zeros (:func:`poles_figure`), the closed-loop
frequency responses with the printed norms marked (:func:`frequency_figure`),
the measures of the duration study against the deployment duration
(:func:`duration_figure`) and the effort ratios against the claims' thresholds
(:func:`effort_ratio_figure`), the readings of the forensics study
(:func:`readings_figure`). Beyond the Note: the Monte Carlo energy gains
(:func:`montecarlo_figure`), the simulator against the exact moments
(:func:`moments_figure`), the random-deployment scenario
(:func:`scenario_figure`) and a certified sweep (:func:`sweep_figure`).

Every figure of the book is drawn at most :data:`BOOK_WIDTH` inches wide with no text smaller than
:data:`MIN_FONT` points, so that its text is at least 8 pt at the width the book displays it
(the browser test measures it).

The package's matplotlib settings (:data:`MATPLOTLIB_RC`) are applied as a
context (:func:`matplotlib.rc_context`) by each figure function and by
:func:`save`: importing this module changes no global setting, and a
notebook's own figures keep its settings. The backend is the caller's choice
(the command line selects Agg).
"""

from __future__ import annotations

import functools
import io
import re
from pathlib import Path

import matplotlib
import matplotlib.pyplot as plt
import numpy as np

from .files import write_atomic
from .markov import transition_probabilities
from .parameters import Parameters
from .simulation import simulate

__all__ = [
    "STYLES",
    "MATPLOTLIB_RC",
    "BOOK_WIDTH",
    "MIN_FONT",
    "SCENARIO_METRICS",
    "sequential_svg_ids",
    "fig1a",
    "fig1b_1c",
    "poles_figure",
    "frequency_figure",
    "duration_figure",
    "effort_ratio_figure",
    "readings_figure",
    "montecarlo_figure",
    "moments_figure",
    "scenario_figure",
    "sweep_figure",
    "save",
]

STYLES = {"RC": "--", "MJC": ":", "SDH": "-."}
"""Line styles of Figs. 1b and 1c, as in the Note."""

BOOK_WIDTH = 7.2
"""The widest figure of the book, inches (the book displays figures at most 688 px wide at a 1280 px window)."""

MIN_FONT = 9.0
"""The smallest text of a figure, points (at :data:`BOOK_WIDTH` and the book's 110 dpi, 8 pt or more on screen)."""

MATPLOTLIB_RC = {
    "svg.hashsalt": "stoica-yaesh-2002",
    "figure.dpi": 100,
    "savefig.dpi": 120,
    "font.size": 10,
    "legend.fontsize": MIN_FONT,
    "xtick.labelsize": MIN_FONT,
    "ytick.labelsize": MIN_FONT,
    "axes.titlesize": 10,
    "axes.labelsize": 10,
}
"""The settings every figure is drawn and saved with: a fixed salt for the SVG ids (reproducible files), sizes."""


def _styled(draw):
    """``draw`` run inside ``matplotlib.rc_context(MATPLOTLIB_RC)``."""

    @functools.wraps(draw)
    def styled(*args, **kwargs):
        with matplotlib.rc_context(MATPLOTLIB_RC):
            return draw(*args, **kwargs)

    return styled


@_styled
def fig1a(params: Parameters, t_max: float = 10.0, title: str | None = "Fig. 1a  Transition probability"):
    """Fig. 1a: ``P_11(t)`` and ``P_12(t)`` for ``theta(0) = 1`` (folded); ``title=None`` leaves the caption to the page."""
    t = np.linspace(0.0, t_max, 401)
    P = transition_probabilities(params.Q, t)
    fig, ax = plt.subplots(figsize=(5.5, 3.5))
    ax.plot(t, P[:, 0, 0], "-", color="k", label="$P_{1,1}$ (stay folded)")
    ax.plot(t, P[:, 0, 1], "-.", color="k", label="$P_{1,2}$ (open)")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("probability")
    if title:
        ax.set_title(title)
    ax.grid(True, alpha=0.3)
    ax.legend()
    fig.tight_layout()
    return fig


@_styled
def fig1b_1c(params: Parameters, gains: dict, duration: float | None = None, whose: str | None = None):
    """Figs. 1b (angle of attack) and 1c (elevon angle) for ``gains = {design: {mode: K}}``.

    ``whose`` names the gains in the titles ("this replication's gains", "the Note's printed gains");
    ``None`` gives the Note's titles alone (the files of ``replicate run``).
    """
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
        ax.set_title(title if whose is None else f"{title.split('  ')[1]}, {whose}")
        ax.grid(True, alpha=0.3)
        ax.legend()
        fig.tight_layout()
        figs.append(fig)
    return figs[0], figs[1]


@_styled
def poles_figure(poles: dict, zeros: dict):
    """The short-period poles and the zeros of ``a_z / delta_e`` in the complex plane, per wing state.

    Parameters
    ----------
    poles, zeros : dict
        ``{mode: complex array}`` (:func:`replication.plant.open_loop_poles`, ``control.zeros``).
    """
    fig, ax = plt.subplots(figsize=(5.8, 3.9))
    for mode, color in zip(poles, ("tab:blue", "tab:orange")):
        ax.plot(np.real(poles[mode]), np.imag(poles[mode]), "x", color=color, ms=9, mew=2, label=f"poles, wings {mode}")
        ax.plot(np.real(zeros[mode]), np.imag(zeros[mode]), "o", color=color, ms=8, mfc="none", mew=1.5, label=rf"zeros of $a_z/\delta_e$, wings {mode}")
    ax.axvline(0.0, color="k", lw=0.8)
    ax.axhline(0.0, color="k", lw=0.8)
    ax.set_xlabel("real part [1/s]")
    ax.set_ylabel("imaginary part [1/s]")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="center left")
    fig.tight_layout()
    return fig


@_styled
def frequency_figure(responses: dict, norms: dict, printed: dict):
    """The largest singular value of each closed loop against frequency, with the printed norm of each marked.

    Parameters
    ----------
    responses : dict
        ``{mode: {design: (omega, sigma_max)}}``.
    norms : dict
        ``{mode: {design: H-infinity norm}}`` of the curves (their peaks, marked by a dot).
    printed : dict
        ``{mode: {design: the Note's printed norm}}``, drawn as a short horizontal bar at the peak's frequency.
    """
    modes = list(responses)
    fig, axes = plt.subplots(len(modes), 1, figsize=(BOOK_WIDTH, 3.1 * len(modes)), sharex=True)
    for ax, mode in zip(np.atleast_1d(axes), modes):
        for k, name in enumerate(("RC", "MJC", "SDH")):
            omega, sigma = responses[mode][name]
            color = f"C{k}"
            ax.semilogx(omega, sigma, STYLES[name], color=color, lw=1.5, label=f"{name}: peak {norms[mode][name]:.2f}, printed {printed[mode][name]:g}")
            peak = omega[int(np.argmax(sigma))]
            ax.plot([peak], [norms[mode][name]], "o", color=color, ms=5)
            ax.plot([peak / 2.5, peak * 2.5], [printed[mode][name]] * 2, "-", color=color, lw=3, alpha=0.55, solid_capstyle="butt")
        ax.set_title(f"wings {mode}")
        ax.set_ylabel(r"$\sigma_{\max}(T_{zw}(j\omega))$")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(loc="lower left")
    np.atleast_1d(axes)[-1].set_xlabel("frequency [rad/s]")
    fig.tight_layout()
    return fig


DURATION_METRICS = {
    "elevon_deviation_energy": "energy of the deviation from trim [rad² s]",
    "elevon_energy": "elevon energy [rad² s]",
    "alpha_peak_excursion_deg": "peak angle-of-attack excursion [deg]",
}
"""The measures :func:`duration_figure` draws against the deployment duration, with their labels."""


@_styled
def duration_figure(studies: dict, metrics: dict | None = None):
    """Measures of the duration study against the deployment duration, per design and per set of gains.

    Parameters
    ----------
    studies : dict
        ``{title: {design: {duration s: {metric: value}}}}`` (``results["simulation"]["durations"]`` of
        this replication's gains and of the printed gains), one column of panels per entry.
    metrics : dict, optional
        ``{metric: label}``, one row of panels per metric (default :data:`DURATION_METRICS`).
    """
    metrics = DURATION_METRICS if metrics is None else metrics
    fig, axes = plt.subplots(len(metrics), len(studies), figsize=(BOOK_WIDTH, 2.5 * len(metrics) + 0.6), sharex=True, squeeze=False)
    for j, (title, study) in enumerate(studies.items()):
        for i, (key, label) in enumerate(metrics.items()):
            ax = axes[i, j]
            for k, name in enumerate(("RC", "SDH", "MJC")):
                durations = sorted(study[name], key=float)
                ax.plot([float(T) for T in durations], [study[name][T][key] for T in durations], STYLES[name], marker="os^"[k], ms=4, color=f"C{k}", label=name)
            ax.grid(True, alpha=0.3)
            if i == 0:
                ax.set_title(title)
            if j == 0:
                ax.set_ylabel(label, fontsize=MIN_FONT)
            if i == len(metrics) - 1:
                ax.set_xlabel("deployment duration T [s]")
    handles, labels = axes[0, 0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", ncol=3, frameon=False)
    fig.tight_layout(rect=(0, 0.05, 1, 1))
    return fig


@_styled
def effort_ratio_figure(ratios: dict, thresholds: dict, short: float, long: float, nominal: float):
    """MJC's control effort over the smaller of RC's and SDH's against the deployment duration, with the claims' thresholds.

    Parameters
    ----------
    ratios : dict
        ``{label: {duration s: ratio}}``, one curve per set of gains.
    thresholds : dict
        ``{text: value}``: horizontal lines (the claims' thresholds).
    short, long : float
        The claims' range of short openings ends at ``short``, that of long ones starts at ``long`` (shaded).
    nominal : float
        The nominal duration (a vertical line).
    """
    fig, ax = plt.subplots(figsize=(BOOK_WIDTH, 4.4))
    for k, (label, curve) in enumerate(ratios.items()):
        durations = sorted(curve, key=float)
        ax.plot([float(T) for T in durations], [curve[T] for T in durations], "-", marker="o^"[k % 2], color=f"C{k + 3}", lw=1.6, label=label)
    lo = min(float(T) for c in ratios.values() for T in c)
    hi = max(float(T) for c in ratios.values() for T in c)
    ax.axvspan(lo, short, color="0.85", alpha=0.5, lw=0)
    ax.axvspan(long, hi, color="0.93", alpha=0.8, lw=0)
    for k, (text, value) in enumerate(thresholds.items()):
        ax.axhline(value, color="k", ls=("--", ":", "-.")[k % 3], lw=1, label=text)
    ax.axvline(nominal, color="0.5", lw=0.8)
    ax.set_xlabel("deployment duration T [s] (shaded: the claims' short and long openings)")
    ax.set_ylabel("MJC effort / min(RC, SDH)")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.2), ncol=2, frameon=False)
    fig.tight_layout()
    return fig


@_styled
def readings_figure(labels: list[str], errors: list[float], tolerance: float, highlight: set[int], literal: int):
    """The largest relative error of each reading over the printed figures, on a log scale.

    Parameters
    ----------
    labels : list of str
        One label per reading (mathtext allowed), top to bottom.
    errors : list of float
        Its largest relative error over the printed figures (infinite: not computable).
    tolerance : float
        The tolerance, drawn as a dashed line.
    highlight : set of int
        Indices of the readings to draw in bold (the reading the ledger carries).
    literal : int
        Index of the Note read literally (drawn in red).
    """
    import math

    fig, ax = plt.subplots(figsize=(BOOK_WIDTH, 0.3 * len(labels) + 1.3))
    y = np.arange(len(labels))[::-1]
    finite = [100 * e for e in errors if math.isfinite(e)]
    top = 10 ** math.ceil(math.log10(max(finite) * 3))
    for k, (yk, err) in enumerate(zip(y, errors)):
        if not math.isfinite(err):
            ax.barh(yk, top, color="white", edgecolor="0.55", hatch="///", height=0.7)
            ax.text(top * 0.8, yk, "not computable", va="center", ha="right", fontsize=MIN_FONT, color="0.3")
        else:
            color = "tab:green" if err <= tolerance else "tab:red" if k == literal else "tab:gray"
            ax.barh(yk, 100 * err, color=color, height=0.7)
    ax.axvline(100 * tolerance, color="k", ls="--", lw=1)
    ax.text(100 * tolerance * 1.15, y[0] + 0.6, f"tolerance {100 * tolerance:g} %", fontsize=MIN_FONT, va="bottom")
    ax.set_xscale("log")
    ax.set_xlim(min(finite) / 3, top)
    ax.set_ylim(-0.7, len(labels) - 0.1)
    ax.set_yticks(y, labels)
    for k, label in enumerate(ax.get_yticklabels()):
        if k in highlight:
            label.set_fontweight("bold")
    ax.set_xlabel("largest relative error over the printed figures [%]")
    ax.grid(axis="x", which="major", alpha=0.3)
    fig.tight_layout()
    return fig


@_styled
def montecarlo_figure(result: dict, title: str | None = None):
    """The energy-gain estimates (two standard errors) against the lemma's levels, per design.

    Parameters
    ----------
    result : dict
        :func:`replication.montecarlo.montecarlo` (or ``montecarlo.json``).
    title : str, optional
        Above the axes (default: the paths and the horizon).
    """
    names = [n for n in ("RC", "SDH", "MJC") if n in result["designs"]]
    d = result["designs"]
    fig, ax = plt.subplots(figsize=(5.8, 3.6))
    x = np.arange(len(names))
    ax.bar(x - 0.2, [d[n]["bound"] for n in names], 0.4, color="0.8", edgecolor="k", label="lemma's level (bound)")
    ax.bar(x + 0.2, [d[n]["estimate"] for n in names], 0.4, yerr=[2 * d[n]["standard_error"] for n in names], color="0.45", edgecolor="k", capsize=4, label="Monte Carlo estimate (2 SE)")
    ax.set_xticks(x, names)
    ax.set_ylabel(r"energy gain $\sqrt{E\!\int|z|^2 / E\!\int|w|^2}$")
    ax.set_title(title if title is not None else f"Mode-adapted disturbances, {result['paths']} paths, {result['horizon_s']:g} s")
    ax.legend(loc="lower right")
    ax.grid(True, axis="y", alpha=0.3)
    fig.tight_layout()
    return fig


@_styled
def moments_figure(validation: dict):
    """The simulator against the exact second moments: the mean of ``|z(t)|^2`` over paths and its exact value, per design.

    Parameters
    ----------
    validation : dict
        ``validation`` of the Monte Carlo study (:func:`replication.montecarlo.validate_moments`):
        ``designs.<name>.{times_s, exact, monte_carlo, standard_error}``.
    """
    names = [n for n in ("RC", "SDH", "MJC") if n in validation["designs"]]
    fig, axes = plt.subplots(1, len(names), figsize=(BOOK_WIDTH, 3.0), sharey=True, squeeze=False)
    for ax, name in zip(axes[0], names):
        v = validation["designs"][name]
        t = np.asarray(v["times_s"])
        ax.plot(t, v["exact"], "-", color="k", lw=1.2, label="exact")
        ax.errorbar(t, v["monte_carlo"], yerr=2 * np.asarray(v["standard_error"]), fmt="o", ms=4, color="C3", capsize=3, label="paths (2 SE)")
        ax.set_xscale("log")
        ax.set_title(name)
        ax.set_xlabel("time [s]")
        ax.grid(True, which="both", alpha=0.3)
    axes[0, 0].set_ylabel(r"$E\,|z(t)|^2$")
    axes[0, 0].legend(loc="upper right")
    fig.tight_layout()
    return fig


SCENARIO_METRICS = {
    "alpha_peak_excursion_deg": r"peak excursion of $\alpha$ [deg]",
    "elevon_peak_deg": "peak elevon [deg]",
    "elevon_peak_deviation_deg": "peak elevon deviation from trim [deg]",
    "elevon_energy": "elevon energy [rad² s]",
    "elevon_deviation_energy": "energy of the deviation from trim [rad² s]",
    "elevon_trim_deg": "elevon trim [deg]",
}
"""The measures of :func:`replication.simulation.metrics` the scenario reports, with their labels and units."""


@_styled
def scenario_figure(scenario: dict, title: str = ""):
    """The random-deployment scenario: each measure against the deployment duration, per design.

    The median over paths (the Note's line styles), the band from the 5 % to the 95 % quantile,
    and the Note's fixed deployment instant (5 s) as dots; three rows of two panels.

    Parameters
    ----------
    scenario : dict
        ``scenario`` of :func:`replication.montecarlo.montecarlo` (or of ``montecarlo.json``), or
        its ``initial_vw_U0_alpha0_rad``: ``designs.<name>.<duration s>.<measure>.{q05, q50, q95, t_deploy_5s}``.
    title : str
        Above the panels.
    """
    designs = [n for n in ("RC", "SDH", "MJC") if n in scenario["designs"]]
    fig, axes = plt.subplots(3, 2, figsize=(BOOK_WIDTH, 8.2), sharex=True)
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
        ax.set_title(label)
        ax.grid(True, alpha=0.3)
    for ax in axes[-1]:
        ax.set_xlabel("deployment duration T [s]")
    handles, labels = axes[0, 0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", ncol=3, frameon=False)
    if title:
        fig.suptitle(title)
    fig.tight_layout(rect=(0, 0.07, 1, 1))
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
    fig, ax = plt.subplots(figsize=(BOOK_WIDTH, 5.0))
    styles = {"RC": ("--", "s", "C0"), "SDH_folded": ("-.", "v", "C1"), "SDH_open": ("-.", "^", "C2"), "MJC": (":", "o", "C3")}
    for name, (ls, mk, color) in styles.items():
        y = [np.nan if p[name] is None else p[name] for p in pts]
        ax.plot(x, y, ls, marker=mk, ms=4, lw=1.4, color=color, label=name.replace("_", " "))
    bad = [(p["value"], p["MJC"] if p["MJC"] is not None else np.nan) for p in pts if not p["certified"]]
    if bad:
        ax.plot(*zip(*bad), "x", color="k", ms=10, mew=1.5, label="not certified")
    printed = {"q12": result["base"]["Q"][0][1], "q21": result["base"]["Q"][1][0], "beta": result["base"]["beta"], "rho": result["base"]["rho"]}[param]
    symbol = {"q12": "$q_{12}$", "q21": "$q_{21}$", "beta": r"$\beta$", "rho": r"$\rho$"}[param]
    ax.axvline(printed, color="0.6", lw=0.8, label=f"the Note's {symbol} = {printed:g}")
    for key, lim in result.get("limits", {}).items():
        if "->" in key and lim.get("checked", True) and "limit" in lim:
            high = "infinity" in key
            ax.plot([x[-1] if high else x[0]], [lim["limit"]], ">" if high else "<", color="k", ms=7, mfc="none", label=f"limit as {symbol} → {'∞' if high else '0'}: {lim['limit']:.4g}")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.yaxis.set_major_locator(LogLocator(base=10, subs=(1.0, 2.0, 5.0)))
    ax.yaxis.set_major_formatter(ScalarFormatter())
    ax.yaxis.set_minor_formatter(NullFormatter())
    ax.set_xlabel({"q12": "$q_{12}$ [1/s] (deployment rate)", "q21": "$q_{21}$ [1/s] (refolding rate)", "beta": r"$\beta$ (weight on $\xi$)", "rho": r"$\rho$ (weight on $\delta_{e_c}$)"}[param])
    ax.set_ylabel(r"$\gamma_{\mathrm{opt}}$")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.16), ncol=3, frameon=False)
    fig.tight_layout()
    return fig


_HASHED_ID = re.compile(rb'id="([a-z][0-9a-f]{10})"')


def sequential_svg_ids(svg: bytes) -> bytes:
    """``svg`` with matplotlib's hashed element ids (``p87eb7df8ea``) renumbered in order of appearance (``p0000000001``).

    Matplotlib names a clip path or a marker by a hash of its coordinates, whose last bits
    follow the CPU's arithmetic (the BLAS kernels of the transforms): the same figure drawn on
    two machines differed in its ids alone (measured). The numbers in order of appearance are
    the same wherever the drawing is.

    Example
    -------
    >>> sequential_svg_ids(b'<clipPath id="p87eb7df8ea"/><g clip-path="url(#p87eb7df8ea)"/>')
    b'<clipPath id="p0000000001"/><g clip-path="url(#p0000000001)"/>'
    """
    names: dict[bytes, bytes] = {}
    for m in _HASHED_ID.finditer(svg):
        names.setdefault(m[1], m[1][:1] + b"%010d" % (len(names) + 1))
    if not names:
        return svg
    return re.sub(rb"\b(" + b"|".join(map(re.escape, names)) + rb")\b", lambda m: names[m[1]], svg)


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
        data = buffer.getvalue()
        out.append(write_atomic(path_stem.with_suffix(ext), sequential_svg_ids(data) if ext == ".svg" else data))
    plt.close(fig)
    return out


def closed_loop_responses(plants: dict, gains: dict, omega) -> dict:
    """The largest singular value of each closed loop over ``omega``: the data of :func:`frequency_figure`.

    Parameters
    ----------
    plants : dict
        ``{mode: AugmentedPlant}``.
    gains : dict
        ``{design: {mode: K}}``.
    omega : array_like
        Frequencies, rad/s.

    Returns
    -------
    dict
        ``{mode: {design: (omega, sigma_max)}}``.
    """
    import control

    from .theorem import closed_loop

    omega = np.asarray(omega, dtype=float)
    out = {}
    for mode, plant in plants.items():
        out[mode] = {}
        for name, K in gains.items():
            response = control.singular_values_response(closed_loop(plant, np.asarray(K[mode], dtype=float)), omega)
            out[mode][name] = (omega, np.asarray(response.magnitude[0, 0]))
    return out
