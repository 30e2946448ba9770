"""The whole replication, stage by stage: everything ``results.json`` holds.

:func:`compute` runs the stages in the Note's order and returns the results
(JSON-ready, no figures) with the time of each stage. Every optimum and every
stochastic level is a bracket between two proofs checked in exact arithmetic:
``results["bounds"]`` holds both ends and the name of each proof under the id of
its ledger row (``gamma_opt.MJC``, ``level.RC``, ``audit.level.SDH``, ...), and the
``verification`` entries of kind ``bracket`` hold the same with the width.
"""

from __future__ import annotations

import time
from contextlib import contextmanager
from dataclasses import asdict

import numpy as np

from . import published
from .augmentation import augmented_plants
from .design import BACKOFF, design_mjc, design_rc, design_sdh, jump_system
from .deterministic import closed_loop_norm
from .markov import transition_probabilities
from .parameters import MODES, Parameters
from .plant import open_loop_poles
from .simulation import duration_study
from .stochastic import LEVEL_RTOL, comparison, stochastic_level
from .verification import agreement, bracket

__all__ = ["compute", "DESIGNS", "jsonable"]

DESIGNS = ("RC", "SDH", "MJC")


def jsonable(obj, digits: int = 10):
    """Nested lists/dicts of plain floats rounded to ``digits`` significant digits.

    Infinite values become the strings ``"inf"``/``"-inf"``; keys are kept.
    """
    if isinstance(obj, dict):
        return {str(k): jsonable(v, digits) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [jsonable(v, digits) for v in obj]
    if isinstance(obj, np.ndarray):
        return jsonable(obj.tolist(), digits)
    if isinstance(obj, (bool, np.bool_)):
        return bool(obj)
    if isinstance(obj, (int, np.integer)) and not isinstance(obj, bool):
        return int(obj)
    if isinstance(obj, (float, np.floating)):
        x = float(obj)
        if np.isinf(x):
            return "inf" if x > 0 else "-inf"
        if np.isnan(x):
            return "nan"
        return float(f"{x:.{digits}g}") if x != 0 else 0.0
    return obj


class _Stages:
    """Times each stage and prints one progress line per stage."""

    def __init__(self, progress):
        self.times: dict[str, float] = {}
        self.progress = progress

    @contextmanager
    def __call__(self, name: str):
        start = time.perf_counter()
        yield
        self.times[name] = time.perf_counter() - start
        if self.progress:
            self.progress(f"[{len(self.times):2d}] {name:<34s} {self.times[name]:6.2f} s")


def _poles(values) -> list:
    return [[float(v.real), float(v.imag)] for v in values]


def _norms(plants, gains: dict, what: str, checks: list) -> dict:
    out = {}
    for mode, plant in zip(MODES, plants):
        norm = closed_loop_norm(plant, gains[mode])
        if norm.stable:
            checks.append(agreement(f"{what}.{mode}", "H-infinity norm, SLICOT ab13dd", norm.value, "dense frequency sweep, refined", norm.sweep, 1e-6))
        out[mode] = norm.value
    return out


def _bounds(value, lower, proofs) -> dict:
    return {"upper": value, "lower": lower, "upper_proof": proofs["upper"], "lower_proof": proofs["lower"]}


def _level(level, what: str, row: str, checks: list, bounds: dict) -> float:
    """Record a level's bracket (a verification entry, and its bounds under ledger row ``row``); return its certified value."""
    if level.mean_square_stable:
        checks.append(bracket(what, level.value, level.lower, level.proofs, LEVEL_RTOL))
    bounds[row] = _bounds(level.value, level.lower, level.proofs)
    return level.value


def compute(params: Parameters, progress=print, printed_gain_simulations: bool = True) -> tuple[dict, dict]:
    """Run every section of the Note on ``params``.

    ``printed_gain_simulations=False`` skips the duration study of the Note's
    printed gains (not needed for the ledger).

    Returns
    -------
    results : dict
        JSON-ready results (see the README for the names).
    timings : dict
        Seconds per stage.
    """
    stage = _Stages(progress)
    checks: list = []
    results: dict = {"parameters": asdict(params), "backoff": BACKOFF}
    with stage("plant and augmentation (II.B-C)"):
        plants = augmented_plants(params)
        results["plant"] = {mode: p._asdict() for mode, p in zip(MODES, plants)}
        results["open_loop_poles"] = {mode: _poles(open_loop_poles(params, mode)) for mode in MODES}
        results["augmented_poles"] = {mode: _poles(np.sort_complex(np.linalg.eigvals(p.A))) for mode, p in zip(MODES, plants)}
    with stage("Markov chain (III, Fig. 1a)"):
        t = np.linspace(0.0, 10.0, 101)
        P = transition_probabilities(params.Q, t)
        results["markov"] = {"Q": params.Q, "t": t, "P11": P[:, 0, 0], "P12": P[:, 0, 1]}
    designs, bounds = {}, {}
    for name, fn in (("RC", design_rc), ("SDH", design_sdh), ("MJC", design_mjc)):
        with stage(f"design {name} (IV)"):
            designs[name] = fn(params, plants)
            checks += designs[name].verification
    for name, d in designs.items():
        for c in d.verification:
            if c["kind"] == "bracket":  # designs.<name>.gamma_opt[.<mode>] -> the ledger's gamma_opt.<name>[.<mode>]
                bounds[c["quantity"].replace(f"designs.{name}.gamma_opt", f"gamma_opt.{name}")] = _bounds(c["value"], c["check_value"][0], {"upper": c["method"], "lower": c["check_method"]})
    results["designs"] = {name: {"gamma_opt": d.gamma_opt, "gamma_lower": d.gamma_lower, "gamma_design": d.gamma_design, "K": {m: np.ravel(d.K[m]) for m in MODES}} for name, d in designs.items()}
    gains = {name: {m: np.ravel(d.K[m]) for m in MODES} for name, d in designs.items()}
    printed = {name: {m: np.array(published.PRINTED_GAINS[name][m]) for m in MODES} for name in DESIGNS}
    with stage("deterministic comparison (IV.A)"):
        results["deterministic_hinf"] = {name: _norms(plants, gains[name], f"deterministic_hinf.{name}", checks) for name in DESIGNS}
        printed_hinf = {name: _norms(plants, printed[name], f"published_gains.deterministic_hinf.{name}", checks) for name in DESIGNS}
    with stage("stochastic comparison (IV.A)"):
        system = jump_system(params, plants)
        # the levels of the RC and MJC gains were certified by their syntheses; SDH's two gains meet here first
        levels = {"RC": designs["RC"].synthesis.gains_level, "SDH": stochastic_level(system, [gains["SDH"][m] for m in MODES]), "MJC": designs["MJC"].synthesis.gains_level}
        results["stochastic_level"] = {name: _level(levels[name], f"stochastic_level.{name}", f"level.{name}", checks, bounds) for name in DESIGNS}
        printed_levels = comparison(system, {name: [printed[name][m] for m in MODES] for name in DESIGNS})
        printed_level = {name: _level(printed_levels[name], f"published_gains.stochastic_level.{name}", f"audit.level.{name}", checks, bounds) for name in DESIGNS}
    results["published_gains"] = {"K": printed, "deterministic_hinf": printed_hinf, "stochastic_level": printed_level}
    with stage("simulations (IV.B)"):
        results["simulation"] = {"durations": duration_study(params, gains), "nominal_duration": params.duration}
        if printed_gain_simulations:
            results["published_gains"]["simulation"] = {"durations": duration_study(params, printed)}
    results["verification"] = checks
    results["bounds"] = bounds
    return results, stage.times
