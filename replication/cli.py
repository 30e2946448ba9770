"""Command line: ``python -m replication run | check | forensics | montecarlo | sweep`` (console script ``replicate``).

``run`` computes every section of the Note and writes ``results.json``,
``ledger.csv``, ``ledger.md``, ``fig1a``-``fig1c`` (``.png``, ``.svg``) and
``timings.json`` into ``--out`` (default ``figures/``). ``check`` verifies a
results file (:func:`replication.ledger.verify`; ``--recompute`` also reruns
the computation on the parameters it records) and exits 0 only if all of it
holds.

Every input computes or gets one line: parameters are checked for physical
sense before anything is solved
(:func:`replication.physical.validate_physical`), ``--out`` before
anything is computed (:func:`replication.files.check_out_dir`), sizes
against memory and time (:mod:`replication.budget`); a command-line error is
one line too. Outputs replace the old ones in ``--out`` as one set, or not at
all (:func:`replication.files.output_set`). SIGINT and SIGTERM end a command
at any moment, with nothing written and no worker left
(:mod:`replication.interrupt`). Messages that native libraries write to the
standard error (the solver Clarabel prints its caught panics there) are
dropped, so that a failure is the one line of this package.

Exit status
-----------
0
    success
1
    a check failed (``check``; ``sweep``: a point not certified)
2
    bad input: one line on stderr naming the parameter, option or file
3
    a numerical failure: one line naming the stage and what to change
130, 143
    interrupted by SIGINT (Ctrl-C) or SIGTERM: one line, nothing written
"""

from __future__ import annotations

import argparse
import gc
import io
import json
import os
import re
import signal
import sys
import time
import warnings
from contextlib import contextmanager
from pathlib import Path

from . import artefacts, interrupt
from .budget import RESULTS_MAX_BYTES
from .errors import EXIT_BAD_INPUT, EXIT_CHECK_FAILED, ConfigError, failure_context, print_error, report

__all__ = ["main", "CommandLineParser", "OUTPUTS", "write_outputs", "RESULTS_MAX_BYTES", "add_montecarlo_parser", "montecarlo_main", "add_sweep_parser", "sweep_main"]

OUTPUTS = ("results.json", "ledger.csv", "ledger.md", "timings.json") + tuple(f"fig1{c}.{e}" for c in "abc" for e in ("png", "svg"))
"""The files ``run`` writes, replaced as one set."""

MONTECARLO_OUTPUTS = ("montecarlo.json", "montecarlo.png", "montecarlo.svg")
"""The files ``montecarlo`` writes."""


READING_HELP = "a registered reading of the Note applied to the parameters (replication.forensics.REGISTRY); note: the one that reproduces the printed numbers"

_STAGE_LINE = re.compile(r"^\[\s*\d+\]\s+(?P<name>.+?)\s+-?[\d.]+ s$")


class CommandLineParser(argparse.ArgumentParser):
    """An argument parser whose errors are one line: a :class:`~replication.errors.ConfigError` naming the option."""

    def error(self, message):
        """Raise :class:`~replication.errors.ConfigError` (argparse would print its usage block and exit)."""
        raise ConfigError(f"{message} (see `{self.prog} --help`)")


def _dump(obj) -> str:
    return json.dumps(obj, indent=1, sort_keys=True, allow_nan=False) + "\n"


def _parameters(config):
    """The parameters of ``--config`` (the printed ones if ``None``), checked for physical sense."""
    from .parameters import load_config
    from .physical import validate_physical

    return validate_physical(load_config(config))


def _study_parameters(args):
    """The parameters of ``--config`` with the registered reading of ``--reading`` applied (``note``: the Note's reading)."""
    params = _parameters(getattr(args, "config", None))
    reading = getattr(args, "reading", None)
    if reading is None:
        return params
    from .physical import validate_physical
    from .readings import NOTE_READING, REGISTRY, reading_spec

    ids = [spec.id for spec in REGISTRY]
    name = NOTE_READING if reading == "note" else reading
    if name not in ids:
        raise ConfigError(f"--reading: {reading!r} is not a registered reading; known: note ({NOTE_READING}), {', '.join(ids)}")
    return validate_physical(reading_spec(name).parameters(params))


def _is_current(out: Path, names, inputs: dict) -> bool:
    """``--if-stale``: every file of the set is in ``out`` and its JSON (the first name) is current for ``inputs``."""
    return all((out / name).is_file() for name in names) and artefacts.current(out / names[0], artefacts.records(inputs)) is not None


def _advice(params) -> str:
    """What to change after a numerical failure: the parameters that differ from the Note's."""
    from .parameters import changes_from_printed

    changes = changes_from_printed(params)
    if not changes:
        return "The Note's own parameters fail here: a bug, please report it"
    return f"Parameters changed from the Note: {'; '.join(changes)}: move them toward the printed values (input limits: README)"


class _Progress:
    """Prints the stage lines of a computation, names the stage a failure happens in, and checks for a signal."""

    def __init__(self, context: dict, command: str, echo: bool = True):
        self.context, self.command, self.echo = context, command, echo

    def __call__(self, line: str) -> None:
        if self.echo:
            print(line, flush=True)
        m = _STAGE_LINE.match(line)
        self.context["stage"] = f"{self.command}, in the stage after '{m['name'] if m else line.strip()}'"
        interrupt.check()


def _compute_results(params, command: str, echo: bool = True, **levels) -> tuple[dict, dict]:
    """:func:`replication.pipeline.replicate` (``levels``: its design levels), its stages echoed and named in a failure's report."""
    from .pipeline import replicate  # and with it the numerical libraries

    gc.freeze()  # what is loaded now lives to the end: the collections stop traversing it (0.3 s of a run, measured), in the worker too
    with failure_context(f"{command}, in its first stage", _advice(params)) as context:
        return replicate(params, progress=_Progress(context, command, echo), stage=lambda name: context.update(stage=f"{command}, {name}"), **levels)


def write_outputs(folder: Path, params, results: dict) -> None:
    """Write what ``run`` writes of ``results`` into ``folder``, all of :data:`OUTPUTS` but ``timings.json``.

    ``results.json``, ``ledger.csv``, ``ledger.md`` (:func:`write_tables`) and Figs. 1a-1c
    (``.png``, ``.svg``, :func:`write_figures`), each a pure function of ``params`` and
    ``results`` (:func:`replication.pipeline.replicate`).
    """
    write_tables(folder, results)
    write_figures(folder, params, results)


def write_tables(folder: Path, results: dict) -> None:
    """``results.json``, ``ledger.csv`` and ``ledger.md`` of ``results`` into ``folder``."""
    from . import ledger

    rows = results["ledger"]
    (folder / "results.json").write_text(_dump(results))
    (folder / "ledger.csv").write_text(ledger.to_csv(rows))
    (folder / "ledger.md").write_text(ledger.to_markdown(rows))


def write_figures(folder: Path, params, results: dict) -> None:
    """Figs. 1a-1c (``.png``, ``.svg``) into ``folder``: ``params`` and the designs' gains of ``results`` (the first column's suffice)."""
    from . import figures

    gains = {name: d["K"] for name, d in results["designs"].items()}
    figures.save(figures.fig1a(params), folder / "fig1a")
    f1b, f1c = figures.fig1b_1c(params, gains)
    figures.save(f1b, folder / "fig1b")
    figures.save(f1c, folder / "fig1c")


def _run(args) -> int:
    start = time.perf_counter()
    from .files import check_out_dir, output_set

    params = _parameters(args.config)
    out = check_out_dir(args.out)
    import matplotlib

    matplotlib.use("Agg")  # files only; the figures module leaves the backend to its caller (notebooks)
    from . import ledger

    with output_set(out, OUTPUTS) as tmp:
        drawn: list[float] = []

        def draw(first: dict) -> None:  # while the second column is computed (pipeline.replicate)
            t0 = time.perf_counter()
            write_figures(tmp, params, first)
            drawn.append(time.perf_counter() - t0)

        results, timings = _compute_results(params, "run", while_waiting=draw)
        rows = results["ledger"]
        with failure_context("run, writing the outputs and figures", _advice(params)):
            if not drawn:
                draw(results)
            t0 = time.perf_counter()
            write_tables(tmp, results)
        timings["write outputs and figures"] = time.perf_counter() - t0 + drawn[0]
        print(f"[{len(timings):2d}] {'write outputs and figures':<34s} {timings['write outputs and figures']:6.2f} s", flush=True)
        timings["total (including imports)"] = time.perf_counter() - start
        (tmp / "timings.json").write_text(_dump({k: round(v, 3) for k, v in timings.items()}))
    s = results["ledger_summary"]
    counts = ", ".join(f"{g} {v['reproduced']} reproduced / {v['deviates']} deviate" for g, v in sorted(s.items()))
    print(f"wrote {len(OUTPUTS)} files to {out}/ in {timings['total (including imports)']:.1f} s; ledger: {counts}")
    problems = ledger.check_ledger(rows)
    if problems:
        print(f"warning: {len(problems)} ledger rows do not hold their declared status (run `replicate check`)", file=sys.stderr)
    return 0


def _forensics(args) -> int:
    from .budget import check_workers
    from .files import check_out_dir, output_set
    from .parameters import default_parameters
    from .physical import validate_physical

    workers = check_workers("--workers", args.workers)
    out = check_out_dir(args.out)
    import numpy as np

    from .forensics import REGISTRY, forensics, reading_spec
    from .jsondata import jsonable

    params = validate_physical(default_parameters())
    registry = REGISTRY if args.only is None else tuple(reading_spec(r.strip()) for r in args.only.split(","))
    if args.if_stale and artefacts.current(out / "forensics.json", lambda s: [r["id"] for r in s.get("readings", [])] == [spec.id for spec in registry]) is not None:
        print(f"{out / 'forensics.json'} is current (it records this package's source digest): nothing to do")
        return 0
    start = time.perf_counter()
    with failure_context("forensics", _advice(params)), np.errstate(all="ignore"):
        study = jsonable(forensics(progress=lambda line: print(line, flush=True), workers=workers, registry=registry))
    with output_set(out, ("forensics.json",)) as tmp:
        (tmp / "forensics.json").write_text(_dump(study))
    print(f"wrote {out / 'forensics.json'} in {time.perf_counter() - start:.1f} s: {study['conclusion']['sentence']}")
    return 0


class _Failed(Exception):
    """A command reported its own failure (its one line is printed): roll its outputs back, return its status."""

    def __init__(self, status: int):
        super().__init__(status)
        self.status = status


def _own_outputs(command, args, params, names) -> int:
    """Run a command that writes its own files (``montecarlo``, ``sweep``) with its outputs as one set."""
    from .files import check_out_dir, output_set

    out = check_out_dir(args.out)
    try:
        with failure_context(args.command, _advice(params)), output_set(out, names, staged=False):
            status = command(args)
            if status >= EXIT_BAD_INPUT:
                raise _Failed(status)
    except _Failed as failed:
        return failed.status
    return status


def add_montecarlo_parser(subparsers) -> argparse.ArgumentParser:
    """Add ``montecarlo [--paths N] [--seed S] [--out DIR] [--if-stale]`` to an argparse ``subparsers``."""
    from .montecarlo.defaults import DEFAULT_HORIZON, DEFAULT_PATHS, DEFAULT_SEED, DEFAULT_STEP

    p = subparsers.add_parser("montecarlo", help="Monte Carlo of the jump closed loop: energy gains vs the stochastic levels, random deployment; writes montecarlo.json")
    p.add_argument("--paths", type=int, default=DEFAULT_PATHS, help=f"sample paths (default: {DEFAULT_PATHS})")
    p.add_argument("--seed", type=int, default=DEFAULT_SEED, help=f"random seed (default: {DEFAULT_SEED})")
    p.add_argument("--out", default="figures", help="output directory (default: figures)")
    p.add_argument("--horizon", type=float, default=DEFAULT_HORIZON, help=f"horizon of the energy-gain runs, s (default: {DEFAULT_HORIZON:g})")
    p.add_argument("--step", type=float, default=DEFAULT_STEP, help=f"grid step, s (default: {DEFAULT_STEP:g})")
    p.add_argument("--config", default=None, help="TOML file overriding the Note's parameters")
    p.add_argument("--reading", default=None, help=READING_HELP)
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.add_argument("--if-stale", action="store_true", help="do nothing if --out holds a current montecarlo.json (same source digest, paths, seed, horizon, step and parameters)")
    return p


def montecarlo_main(args) -> int:
    """Run :func:`replication.montecarlo.montecarlo` for parsed ``args``; write ``DIR/montecarlo.json`` and its figure.

    Each file is written as one step (:func:`replication.files.write_json`,
    :func:`replication.figures.save`; the command line replaces the three as one set,
    ``_own_outputs``); ``montecarlo.json`` records the package's source digest
    (:mod:`replication.artefacts`) and the digest of the parameters, so that
    ``--if-stale`` can skip a current study. Exit status: 0 success, 2 bad input (one
    line on stderr naming the parameter), 3 a verification failed.
    """
    return report(_montecarlo_study, args)


def _montecarlo_study(args) -> int:
    from .budget import check_size
    from .files import check_out_dir, write_json
    from .montecarlo import DEFAULT_HORIZON, DEFAULT_STEP, ProgressBar, estimated_bytes, estimated_seconds, montecarlo, study_inputs
    from .montecarlo.inputs import check_positive

    params = _study_parameters(args)
    out = check_out_dir(args.out)
    horizon, step = check_positive(getattr(args, "horizon", DEFAULT_HORIZON), "horizon"), check_positive(getattr(args, "step", DEFAULT_STEP), "step")
    if isinstance(args.paths, int) and args.paths >= 1:
        asked = f"{args.paths} paths of {horizon / step:.4g} steps (--horizon / --step)"
        check_size("--paths", asked, estimated_bytes(args.paths, horizon, step, params.Q_matrix), estimated_seconds(args.paths, horizon, step))
    inputs = study_inputs(params, args.paths, args.seed, horizon, step)
    if getattr(args, "if_stale", False) and _is_current(out, MONTECARLO_OUTPUTS, inputs):
        print(f"{out / 'montecarlo.json'} is current (this package's source digest, the same paths, seed, horizon, step and parameters): nothing to do")
        return 0
    start = time.perf_counter()
    digest = artefacts.source_digest()  # of the package that computes, taken before it computes
    with ProgressBar() as bar:
        result = montecarlo(params, paths=args.paths, seed=args.seed, horizon=horizon, step=step, progress=None if getattr(args, "quiet", False) else bar)
    result = artefacts.stamp(result, inputs, digest)
    import matplotlib

    matplotlib.use("Agg")
    from .figures import montecarlo_figure, save

    out.mkdir(parents=True, exist_ok=True)
    write_json(out / "montecarlo.json", result)
    save(montecarlo_figure(result), out / "montecarlo")
    d = result["designs"]
    summary = ", ".join(f"{k} {v['estimate']:.4g} +- {v['standard_error']:.2g} (bound {v['bound']:.4g})" for k, v in d.items())
    print(f"wrote {out / 'montecarlo.json'} in {time.perf_counter() - start:.1f} s: {summary}; validation max |z| {result['validation']['max_abs_z_score']:.2f}")
    return 0


def add_sweep_parser(subparsers) -> argparse.ArgumentParser:
    """Add ``sweep`` to an argparse ``subparsers`` (``python -m replication sweep``)."""
    from .sweeps.choices import BACKENDS, PARAMS

    p = subparsers.add_parser("sweep", help="certified sweep of the RC, SDH and MJC optima over one parameter (or all); writes sweep-<param>.json/.png/.svg")
    p.add_argument("--param", default="q12", help=f"parameter to sweep: {', '.join(PARAMS)}, or all (default: q12)")
    p.add_argument("--points", default="9", help="number of points, at least 2 (default: 9)")
    p.add_argument("--backend", default="loky", help=f"{', '.join(BACKENDS)} (default: loky)")
    p.add_argument("--scheduler", default=None, help="Dask scheduler address (backend dask; default: a local cluster)")
    p.add_argument("--jobs", default="2", help="workers (default: 2)")
    p.add_argument("--out", default="figures", help="output directory (default: figures)")
    p.add_argument("--config", default=None, help="TOML file overriding the Note's parameters")
    p.add_argument("--reading", default=None, help=READING_HELP)
    p.add_argument("--if-stale", action="store_true", help="skip a parameter whose sweep in --out is current (same source digest, grid and parameters)")
    return p


def _sweep_params(param: str) -> tuple[str, ...]:
    """The parameters ``--param`` names (``all``: every one of :data:`replication.sweeps.PARAMS`)."""
    from .sweeps.choices import PARAMS

    if param == "all":
        return PARAMS
    if param not in PARAMS:
        raise ConfigError(f"--param: {param!r} is not one of {', '.join(PARAMS)} or all")
    return (param,)


def _sweep_outputs(param: str) -> tuple[str, ...]:
    return tuple(f"sweep-{param}.{e}" for e in ("json", "png", "svg"))


def _int_arg(name: str, text, least: int) -> int:
    try:
        value = int(str(text))
    except ValueError:
        raise ConfigError(f"{name}: must be an integer, got {text!r}") from None
    if value < least:
        raise ConfigError(f"{name}: must be at least {least}, got {value}")
    return value


def sweep_main(args) -> int:
    """``python -m replication sweep``: run :func:`replication.sweeps.sweep`, write ``DIR/sweep-<param>.json``, ``.png`` and ``.svg``.

    ``args`` is the namespace of :func:`add_sweep_parser` (or a list of command-line
    words); ``--param all`` sweeps each parameter in turn. Each file is written as one step
    (:func:`replication.files.write_json`, :func:`replication.figures.save`; the command line
    replaces the files as one set, ``_own_outputs``); the JSON records the package's source
    digest and the parameters' (:mod:`replication.artefacts`), so that ``--if-stale`` skips a
    current sweep. Exit status 0 if every point is certified, 1 otherwise.

    Raises
    ------
    ConfigError
        Named ``--param``, ``--points``, ``--backend``, ``--jobs``, ``--scheduler``, ``--reading`` or ``--out``.
    """
    from .budget import check_size, check_workers
    from .files import check_out_dir
    from .progress import CountBar
    from .sweeps import BACKENDS, estimated_seconds, grid, study_inputs, sweep

    if not isinstance(args, argparse.Namespace):
        parser = CommandLineParser(prog="replicate")
        add_sweep_parser(parser.add_subparsers(dest="command", required=True))
        args = parser.parse_args(["sweep", *list(args)])
    names = _sweep_params(args.param)
    points = _int_arg("--points", args.points, 2)
    jobs = check_workers("--jobs", _int_arg("--jobs", getattr(args, "jobs", 2), 1))
    check_size("--points", points * len(names), needed_seconds=estimated_seconds(points * len(names), jobs))
    if args.backend not in BACKENDS:
        raise ConfigError(f"--backend: {args.backend!r} is not one of {', '.join(BACKENDS)}")
    if args.scheduler is not None and args.backend != "dask":
        raise ConfigError(f"--scheduler: needs --backend dask (got {args.backend!r})")
    out = check_out_dir(args.out)
    base = _study_parameters(args)
    import matplotlib

    matplotlib.use("Agg")
    from .figures import save, sweep_figure
    from .files import write_json

    status = 0
    for param in names:
        values = grid(param, points)
        inputs = study_inputs(param, values, base)
        stem = out / f"sweep-{param}"
        if getattr(args, "if_stale", False) and _is_current(out, _sweep_outputs(param), inputs):
            print(f"{stem}.json is current (this package's source digest, the same grid and parameters): nothing to do")
            continue
        start = time.perf_counter()
        digest = artefacts.source_digest()  # of the package that computes, taken before it computes
        with CountBar(f"sweep {param}") as bar:
            result = sweep(param, values, base=base, backend=args.backend, scheduler=args.scheduler, n_jobs=jobs, progress=bar)
        result = artefacts.stamp(result, inputs, digest)
        elapsed = time.perf_counter() - start
        out.mkdir(parents=True, exist_ok=True)
        write_json(stem.with_suffix(".json"), result)
        save(sweep_figure(result), stem)
        n_ok = sum(p["certified"] for p in result["points"])
        print(f"wrote {stem}.json/.png/.svg in {elapsed:.1f} s ({args.backend}): {n_ok} of {len(result['points'])} points certified")
        for key, lim in result["limits"].items():
            print(
                f"  {key}: {'holds' if lim.get('holds') else ('not checked' if lim.get('checked') is False else 'does NOT hold')}" + (f" (fails at {lim['fails_at']})" if lim.get("fails_at") else "")
            )
        status = status if result["certified"] else 1
    return status


def _montecarlo(args) -> int:
    return _own_outputs(montecarlo_main, args, _study_parameters(args), MONTECARLO_OUTPUTS)


def _sweep(args) -> int:
    return _own_outputs(sweep_main, args, _study_parameters(args), tuple(n for p in _sweep_params(args.param) for n in _sweep_outputs(p)))


def _load_results(path: Path) -> dict:
    from .files import read_text

    text = read_text(path, RESULTS_MAX_BYTES, "results file")
    try:
        results = json.loads(text)
    except (ValueError, RecursionError) as exc:
        raise ConfigError(f"{path}: not valid JSON ({' '.join(str(exc).split())[:120]})") from None
    if not isinstance(results, dict):
        raise ConfigError(f"{path}: must be a JSON object (a results file of `replicate run`), got {type(results).__name__}")
    return results


def _recomputed(results: dict, path: Path) -> list:
    """``check --recompute``: where the file and a rerun on the parameters and design levels it records disagree.

    The gains are designed at the file's own levels (``designs.*.gamma_design``), which ``check``
    holds to ``BACKOFF`` times the file's optima; every number is then compared within its
    declared accuracy (:mod:`replication.ledger.accuracy`).
    """
    from .design import design_levels
    from .errors import InfeasibleError
    from .ledger.accuracy import recompute_differences
    from .parameters import parameters_from_record
    from .physical import validate_physical
    from .readings import NOTE_READING

    if "parameters" not in results:
        raise ConfigError(f"{path}: no parameters in the results file, nothing to recompute")
    try:
        params = validate_physical(parameters_from_record(results["parameters"]))
        levels = design_levels(results)
        reading = results.get("readings", {}).get(NOTE_READING)
        reading_levels = design_levels(reading) if isinstance(reading, dict) else None
    except ConfigError as exc:
        raise ConfigError(f"{path}: {exc}") from None
    found = []
    try:
        fresh, _ = _compute_results(params, "check --recompute", levels=levels, reading_levels=reading_levels)
    except InfeasibleError as exc:  # a level of the file below what is proven achievable: say so, then compare the rest
        found.append((None, f"recomputed: the file's design levels are not all achievable ({exc}); recomputed at BACKOFF times the optima instead"))
        fresh, _ = _compute_results(params, "check --recompute")
    found += [(None, f"recomputed: {d}") for d in recompute_differences(fresh, results)]
    verdict = "every number agrees within its declared accuracy" if not found else f"{len(found)} differences"
    print(f"recomputed from the recorded parameters and design levels: {verdict} (replication.ledger.accuracy)")
    return found


def _check(args) -> int:
    from . import ledger

    path = Path(args.results)
    results = _load_results(path)
    try:
        problems = ledger.verify(results)
    except ConfigError as exc:
        raise ConfigError(f"{path}: {exc}") from None
    if args.recompute:
        problems += _recomputed(results, path)
    rows = results["ledger"]
    failing = {rid for rid, _ in problems if rid is not None}
    width = max(len(r["id"]) for r in rows)

    def num(v):
        return f"{v:.6g}" if isinstance(v, float) else str(v)

    for r in rows:
        pub = num(r["published"]) if not isinstance(r["published"], str) else "(claim)"
        line = f"{'FAIL' if r['id'] in failing else 'ok  '} {r['id']:<{width}s}  published {pub:>10s}  as printed {num(r['reproduced']):>12s} {r['status']:<10s}"
        if "reading" in r:
            line += f"  {r['reading']} {num(r['reading_reproduced']):>12s} {r['reading_status']}"
        print(line)
    for rid, message in problems:
        print(f"FAIL {rid + ': ' if rid else ''}{message}", file=sys.stderr)
    print(_currency(results))
    held = sum(r["id"] not in failing for r in rows)
    general = sum(rid is None for rid, _ in problems)
    print(f"{held} of {len(rows)} rows verified and hold their declared status" + (f"; {general} problems of no single row" if general else ""))
    return EXIT_CHECK_FAILED if problems else 0


def _currency(results: dict) -> str:
    """Whether a results file was written by the installed package (its source digest, :mod:`replication.artefacts`)."""
    recorded = results.get(artefacts.DIGEST_KEY)
    if not isinstance(recorded, str):
        return "provenance: the file records no source digest (written by an older version of the package)"
    if recorded == artefacts.source_digest():
        return f"provenance: written by the installed package (source digest {recorded[:12]})"
    installed = artefacts.source_digest()[:12]
    return f"provenance: written by another version of the package (source digest {recorded[:12]}, installed {installed}): its numbers are that version's; `replicate run` writes the installed one's"


def build_parser() -> CommandLineParser:
    """The parser of ``replicate`` (imports the modules whose commands it lists)."""
    parser = CommandLineParser(prog="replicate", description="Replication of Stoica & Yaesh (2002), JGCD: wing deployment by Markov-jump control.")
    sub = parser.add_subparsers(dest="command", required=True)
    run = sub.add_parser("run", help="compute everything, write results, ledger and figures")
    run.add_argument("--out", default="figures", help="output directory (default: figures)")
    run.add_argument("--config", default=None, help="TOML file overriding the Note's parameters")
    check = sub.add_parser("check", help="verify a results file; exit 0 only if every row verifies and holds its declared status")
    check.add_argument("--results", default="figures/results.json", help="results file (default: figures/results.json)")
    check.add_argument("--recompute", action="store_true", help="also rerun the computation on the recorded parameters and compare every number")
    fx = sub.add_parser("forensics", help="run every reading of the Note and the free fit; write forensics.json")
    fx.add_argument("--out", default="figures", help="output directory (default: figures)")
    fx.add_argument("--workers", type=int, default=2, help="processes for the readings (default: 2)")
    fx.add_argument("--only", default=None, help="comma-separated reading ids (default: the whole registry)")
    fx.add_argument("--if-stale", action="store_true", help="do nothing if --out holds a current forensics.json (same source digest, same readings)")
    add_montecarlo_parser(sub)
    add_sweep_parser(sub)
    return parser


COMMANDS = {"run": _run, "check": _check, "forensics": _forensics, "montecarlo": _montecarlo, "sweep": _sweep}
"""The commands, by name."""


def _dispatch(argv) -> int:
    parser = build_parser()  # loads no numerical library (replication.lazy)
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # --help
        return exc.code if isinstance(exc.code, int) else 0
    interrupt.load_threaded_libraries()  # the threads their imports start block the signals
    return COMMANDS[args.command](args)


class _Stderr(io.TextIOWrapper):
    """The command line's stderr: knows whether the last write ended a line (:func:`replication.errors.print_error`)."""

    at_line_start = True

    def write(self, text):
        n = super().write(text)
        if text:
            self.at_line_start = text.endswith("\n")
        return n


@contextmanager
def _native_stderr_dropped():
    """Send what native code writes to file descriptor 2 to the null device; Python's ``sys.stderr`` keeps the terminal.

    Only when ``sys.stderr`` is file descriptor 2 (the command line); under a
    capture (tests) nothing changes.
    """
    try:
        own = sys.stderr.fileno() == 2
    except (AttributeError, OSError, ValueError):
        own = False
    if not own:
        yield
        return
    sys.stderr.flush()
    saved, null = os.dup(2), os.open(os.devnull, os.O_WRONLY)
    stream = sys.stderr
    sys.stderr = _Stderr(open(saved, "wb", buffering=0, closefd=False), encoding=stream.encoding, errors="backslashreplace", line_buffering=True, write_through=True)
    os.dup2(null, 2)
    try:
        yield
    finally:
        mid_line = not sys.stderr.at_line_start  # a progress bar cut short: what follows starts a line
        sys.stderr.flush()
        os.dup2(saved, 2)
        sys.stderr = stream
        if mid_line:
            stream.write("\n")
        os.close(saved)
        os.close(null)


def main(argv=None) -> int:
    """Entry point of ``python -m replication`` and ``replicate``; returns the exit status.

    Parameters
    ----------
    argv : list of str, optional
        The arguments (default: ``sys.argv[1:]``).
    """
    if sys.stdout is sys.__stdout__ and hasattr(sys.stdout, "reconfigure"):
        sys.stdout.reconfigure(errors="backslashreplace")  # a path that is not valid UTF-8 is printed, not fatal
    with interrupt.handling():
        try:
            with warnings.catch_warnings(), _native_stderr_dropped():
                warnings.simplefilter("ignore")
                status = report(_dispatch, argv)
            interrupt.check()
            return status
        except KeyboardInterrupt as exc:
            signum = getattr(exc, "signum", signal.SIGINT)
            interrupt.stop_children()
            print_error(f"interrupted by {signal.Signals(signum).name}; nothing written")
            return 128 + signum
