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

from . import artefacts, published
from .augmentation import augmented_plants
from .design import BACKOFF, DESIGNERS, jump_system
from .deterministic import closed_loop_norm
from .errors import ConfigError, InfeasibleError, SolverFailure, VerificationError
from .jsondata import json_ready, jsonable
from .markov import transition_probabilities
from .parameters import MODES, Parameters
from .plant import open_loop_poles
from .simulation import duration_study
from .stochastic import LEVEL_RTOL, stochastic_level
from .verification import agreement, bracket

__all__ = ["compute", "replicate", "reading_results", "DESIGNS"]

DESIGNS = ("RC", "SDH", "MJC")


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


FAILURES = (ConfigError, InfeasibleError, SolverFailure, VerificationError, ArithmeticError, np.linalg.LinAlgError, ValueError)
"""What a model other than the Note's may provoke in a stage (recorded, with ``tolerate``)."""


def compute(params: Parameters, progress=print, printed_gain_simulations: bool = True, tolerate: bool = False, durations=None, levels: dict | None = None) -> tuple[dict, dict]:
    """Run every section of the Note on ``params``.

    Parameters
    ----------
    params : Parameters
    progress : callable or None
        Receives one line per stage.
    printed_gain_simulations : bool
        ``False`` skips the duration study of the Note's printed gains (not needed for the ledger).
    tolerate : bool
        Record a failing design, norm, level or simulation (in ``results["failures"]``, the value
        replaced by the error's message) and go on, instead of raising: for the readings of the
        forensics study, some of which are not models the designs can handle. The optima of the
        designs that failed are then still bracketed (``results["gamma_opt"]``).
    durations : sequence of float, optional
        Deployment durations of the simulation study (default ``params.durations``).
    levels : dict, optional
        The level to design each design's gains at (:func:`replication.design.all_designs`;
        default ``BACKOFF`` times each optimum): ``replicate check --recompute`` passes a results
        file's own (:func:`replication.design.design_levels`).

    Returns
    -------
    results : dict
        JSON-ready results (see the README for the names).
    timings : dict
        Seconds per stage.
    """
    stage = _Stages(progress)
    checks: list = []
    failures: dict = {}

    def attempt(key, fn, *args):
        if not tolerate:
            return fn(*args)
        try:
            return fn(*args)
        except FAILURES as exc:
            failures[key] = f"{type(exc).__name__}: {exc}"
            return None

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
    for name, fn in DESIGNERS.items():
        with stage(f"design {name} (IV)"):
            d = attempt(f"designs.{name}", fn, params, plants, (levels or {}).get(name))
            if d is not None:
                designs[name] = d
                checks += d.verification
    for name, d in designs.items():
        for c in d.verification:
            if c["kind"] == "bracket":  # designs.<name>.gamma_opt[.<mode>] -> the ledger's gamma_opt.<name>[.<mode>]
                bounds[c["quantity"].replace(f"designs.{name}.gamma_opt", f"gamma_opt.{name}")] = _bounds(c["value"], c["check_value"][0], {"upper": c["method"], "lower": c["check_method"]})
    results["designs"] = {name: {"gamma_opt": d.gamma_opt, "gamma_lower": d.gamma_lower, "gamma_design": d.gamma_design, "K": {m: np.ravel(d.K[m]) for m in MODES}} for name, d in designs.items()}
    gains = {name: {m: np.ravel(d.K[m]) for m in MODES} for name, d in designs.items()}
    printed = {name: {m: np.array(published.PRINTED_GAINS[name][m]) for m in MODES} for name in DESIGNS}

    def norms(by_design, prefix):
        return {name: _fallback(attempt(f"{prefix}.{name}", _norms, plants, g, f"{prefix}.{name}", checks), failures, f"{prefix}.{name}") for name, g in by_design.items()}

    def level(lev_fn, what, row):
        lev = attempt(what, lev_fn)
        return _fallback(None if lev is None else attempt(what, _level, lev, what, row, checks, bounds), failures, what)

    with stage("deterministic comparison (IV.A)"):
        results["deterministic_hinf"] = norms(gains, "deterministic_hinf")
        printed_hinf = norms(printed, "published_gains.deterministic_hinf")
    with stage("stochastic comparison (IV.A)"):
        system = jump_system(params, plants)
        # the levels of the RC and MJC gains were certified by their syntheses; SDH's two gains meet here first
        own = {name: (lambda d=d: d.synthesis.gains_level) for name, d in designs.items() if name != "SDH"}
        if "SDH" in gains:
            own["SDH"] = lambda: stochastic_level(system, [gains["SDH"][m] for m in MODES])
        results["stochastic_level"] = {name: level(own[name], f"stochastic_level.{name}", f"level.{name}") for name in DESIGNS if name in own}
        printed_level = {
            name: level(lambda name=name: stochastic_level(system, [printed[name][m] for m in MODES]), f"published_gains.stochastic_level.{name}", f"audit.level.{name}") for name in DESIGNS
        }
    results["published_gains"] = {"K": printed, "deterministic_hinf": printed_hinf, "stochastic_level": printed_level}
    with stage("simulations (IV.B)"):
        results["simulation"] = {"durations": _fallback(attempt("simulation", duration_study, params, gains, durations), failures, "simulation"), "nominal_duration": params.duration}
        if printed_gain_simulations:
            results["published_gains"]["simulation"] = {
                "durations": _fallback(attempt("published_gains.simulation", duration_study, params, printed, durations), failures, "published_gains.simulation")
            }
    if tolerate:
        results["gamma_opt"] = _optima(plants, system, designs, attempt)
        results["failures"] = failures
    results["verification"] = checks
    results["bounds"] = bounds
    return results, stage.times


def _fallback(value, failures: dict, key: str):
    """``value``, or the recorded failure's message in its place."""
    return failures.get(key, "failed") if value is None else value


def _optima(plants, system, designs: dict, attempt) -> dict:
    """The four optimal levels, from the designs that went through, else bracketed alone (:func:`replication.mjls.optimal_level`)."""
    from .mjls import JumpSystem, optimal_level

    optima = {}
    for pid, args in (
        ("gamma_opt.RC", (system, True)),
        ("gamma_opt.SDH.folded", (JumpSystem.from_plants([plants[0]], [[0.0]]), False)),
        ("gamma_opt.SDH.open", (JumpSystem.from_plants([plants[1]], [[0.0]]), False)),
        ("gamma_opt.MJC", (system, False)),
    ):
        name, *mode = pid.split(".")[1:]
        if name in designs:  # the design bracketed this optimum already
            g = designs[name].gamma_opt
            optima[pid] = g[mode[0]] if mode else g
            continue
        opt = attempt(pid, lambda a=args: optimal_level(a[0], common=a[1], lmi6=False))
        optima[pid] = None if opt is None else opt.gamma
    return optima


READING_KEYS = ("designs", "deterministic_hinf", "stochastic_level", "published_gains", "verification", "simulation", "bounds")
"""What ``results.json`` keeps of the computation under the reading of the second column."""


def reading_results(params: Parameters, levels: dict | None = None) -> tuple[dict, float]:
    """The results kept for the second ledger column (:data:`READING_KEYS`) and their ledger rows, with the seconds taken.

    ``levels`` as :func:`compute`.
    """
    from . import ledger

    start = time.perf_counter()
    results, _ = compute(params, progress=None, levels=levels)
    results = jsonable(results)
    keep = {k: results[k] for k in READING_KEYS}
    keep["ledger"] = ledger.build_ledger(results)
    return keep, time.perf_counter() - start


def replicate(params: Parameters, progress=None, stage=None, levels: dict | None = None, reading_levels: dict | None = None, while_waiting=None) -> tuple[dict, dict]:
    """Everything ``results.json`` holds: the computation, both ledger columns, the reading, the summaries.

    The one computation that ``replicate run``, ``replicate check --recompute`` and the book
    share. The second column (the reading of :data:`replication.forensics.NOTE_READING`, which
    reproduces the Note) is computed in a worker process, on the other core; an error or a
    signal terminates it.

    Parameters
    ----------
    params : Parameters
    progress : callable, optional
        Receives one line per stage (as :func:`compute`).
    stage : callable, optional
        ``stage(name)`` is called as the computation enters its parts (for error reports).
    levels, reading_levels : dict, optional
        The levels to design the gains at, in each column (:func:`compute`; default
        ``BACKOFF`` times each optimum).
    while_waiting : callable, optional
        ``while_waiting(first)`` is called with the first column's results (rounded as
        ``results.json`` holds them) while the worker still computes the second: ``replicate run``
        draws the figures then, on the core the first column has finished with.

    Returns
    -------
    results : dict
        JSON-ready (infinite numbers as strings), with the digests of the package's source and
        of the parameters that computed it (:mod:`replication.artefacts`).
    timings : dict
        Seconds per stage.

    Example
    -------
    >>> results, _ = replicate(default_parameters())          # doctest: +SKIP
    >>> results["ledger_summary"]["results"]["reproduced"]    # doctest: +SKIP
    4
    """
    from concurrent.futures import ProcessPoolExecutor

    from . import interrupt, ledger
    from .readings import NOTE_READING, reading_spec

    stage = stage or (lambda name: None)
    digest = artefacts.source_digest()  # of the package that computes, taken before it computes
    spec = reading_spec(NOTE_READING)
    stage("its first stage")
    with interrupt.deferred():  # the pool's threads and worker block the signals the parent handles
        pool = ProcessPoolExecutor(max_workers=1, initializer=interrupt.worker_init)
        second = pool.submit(reading_results, spec.parameters(params), reading_levels)
    try:
        results, timings = compute(params, progress=progress, levels=levels)
        results = jsonable(results)
        if while_waiting is not None:
            stage("the figures (the second column computing)")
            while_waiting(json_ready(results))
        stage(f"the second column (reading {NOTE_READING})")
        reading, reading_time = second.result()
    except BaseException:
        interrupt.stop_children()
        raise
    finally:
        pool.shutdown(wait=True, cancel_futures=True)
    timings[f"second column: reading {NOTE_READING} (in parallel)"] = reading_time
    if progress:
        progress(f"[{len(timings):2d}] {'reading ' + NOTE_READING + ' (in parallel)':<34s} {reading_time:6.2f} s")
    rows = ledger.add_reading_column(ledger.build_ledger(results), reading["ledger"], NOTE_READING)
    results["ledger"] = rows
    results["ledger_summary"] = ledger.summary(rows)
    results["readings"] = {NOTE_READING: {"description": spec.description, "changes": spec.changes, **{k: v for k, v in reading.items() if k != "ledger"}}}
    results["readings"][NOTE_READING]["ledger_summary"] = ledger.summary(rows, "reading_status")
    results[artefacts.PARAMETERS_KEY] = artefacts.parameters_digest(params)
    results[artefacts.DIGEST_KEY] = digest
    interrupt.check()
    return json_ready(results), timings
