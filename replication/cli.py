"""Command line: ``python -m replication run | check`` (console script ``replicate``).

``run`` computes every section of the Note and writes ``results.json``,
``ledger.csv``, ``ledger.md``, ``fig1a``-``fig1c`` (``.png``, ``.svg``) and
``timings.json`` into ``--out`` (default ``figures/``). Files are written to
a temporary folder first and moved into place only when everything
succeeded. ``check`` prints the ledger and exits 0 only if every row holds
its declared status.

Exit status: 0 success, 1 a check failed, 2 bad input (one line on stderr
naming the parameter or file), 3 a solver failed or a verification did not
pass.
"""

from __future__ import annotations

import argparse
import json
import shutil
import sys
import tempfile
import time
from pathlib import Path

__all__ = ["main"]

OUTPUTS = ("results.json", "ledger.csv", "ledger.md", "timings.json") + tuple(f"fig1{c}.{e}" for c in "abc" for e in ("png", "svg"))


def _dump(obj) -> str:
    return json.dumps(obj, indent=1, sort_keys=True, allow_nan=False) + "\n"


def _run(args) -> int:
    start = time.perf_counter()
    from .parameters import load_config

    params = load_config(args.config)
    out = Path(args.out)
    if out.exists() and not out.is_dir():
        from .errors import ConfigError

        raise ConfigError(f"--out: {out} exists and is not a directory")
    import matplotlib

    matplotlib.use("Agg")  # files only; the figures module leaves the backend to its caller (notebooks)
    from concurrent.futures import ProcessPoolExecutor

    from . import figures, ledger
    from .forensics import NOTE_READING, reading_spec
    from .pipeline import compute, jsonable

    spec = reading_spec(NOTE_READING)
    with ProcessPoolExecutor(max_workers=1) as pool:  # the second column, on the other core
        second = pool.submit(_reading_results, spec.parameters(params))
        results, timings = compute(params, progress=lambda line: print(line, flush=True))
        reading_results, reading_time = second.result()
    timings[f"second column: reading {NOTE_READING} (in parallel)"] = reading_time
    print(f"[{len(timings):2d}] {'reading ' + NOTE_READING + ' (in parallel)':<34s} {reading_time:6.2f} s", flush=True)
    results = jsonable(results)
    rows = ledger.add_reading_column(ledger.build_ledger(results), reading_results["ledger"], NOTE_READING)
    results["ledger"] = rows
    results["ledger_summary"] = ledger.summary(rows)
    results["readings"] = {NOTE_READING: {"description": spec.description, "changes": spec.changes, **{k: v for k, v in reading_results.items() if k != "ledger"}}}
    results["readings"][NOTE_READING]["ledger_summary"] = ledger.summary(rows, "reading_status")
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=".replicate-", dir=out.parent))
    try:
        t0 = time.perf_counter()
        (tmp / "results.json").write_text(_dump(results))
        (tmp / "ledger.csv").write_text(ledger.to_csv(rows))
        (tmp / "ledger.md").write_text(ledger.to_markdown(rows))
        gains = {name: d["K"] for name, d in results["designs"].items()}
        figures.save(figures.fig1a(params), tmp / "fig1a")
        f1b, f1c = figures.fig1b_1c(params, gains)
        figures.save(f1b, tmp / "fig1b")
        figures.save(f1c, tmp / "fig1c")
        timings["write outputs and figures"] = time.perf_counter() - t0
        print(f"[{len(timings):2d}] {'write outputs and figures':<34s} {timings['write outputs and figures']:6.2f} s", flush=True)
        timings["total (including imports)"] = time.perf_counter() - start
        (tmp / "timings.json").write_text(_dump({k: round(v, 3) for k, v in timings.items()}))
        out.mkdir(parents=True, exist_ok=True)
        for name in OUTPUTS:
            (tmp / name).replace(out / name)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    s = results["ledger_summary"]
    counts = ", ".join(f"{g} {v['reproduced']} reproduced / {v['deviates']} deviate" for g, v in sorted(s.items()))
    print(f"wrote {len(OUTPUTS)} files to {out}/ in {timings['total (including imports)']:.1f} s; ledger: {counts}")
    problems = ledger.check_ledger(rows)
    if problems:
        print(f"warning: {len(problems)} ledger rows do not hold their declared status (run `replicate check`)", file=sys.stderr)
    return 0


def _forensics(args) -> int:
    from .errors import ConfigError

    if args.workers < 1:
        raise ConfigError(f"--workers: must be at least 1, got {args.workers}")
    out = Path(args.out)
    if out.exists() and not out.is_dir():
        raise ConfigError(f"--out: {out} exists and is not a directory")
    import numpy as np

    from .forensics import REGISTRY, forensics, reading_spec
    from .pipeline import jsonable

    registry = REGISTRY if args.only is None else tuple(reading_spec(r.strip()) for r in args.only.split(","))
    start = time.perf_counter()
    with np.errstate(all="ignore"):
        study = forensics(progress=lambda line: print(line, flush=True), workers=args.workers, registry=registry)
    study = jsonable(study)
    out.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=".forensics-", suffix=".json", dir=out)
    with open(fd, "w") as fh:
        fh.write(_dump(study))
    Path(tmp).replace(out / "forensics.json")
    print(f"wrote {out / 'forensics.json'} in {time.perf_counter() - start:.1f} s: {study['conclusion']['sentence']}")
    return 0


def _reading_results(params) -> tuple[dict, float]:
    """Results and ledger rows under a reading (run in a worker process)."""
    from . import ledger
    from .pipeline import compute, jsonable

    start = time.perf_counter()
    results, _ = compute(params, progress=None)
    results = jsonable(results)
    keep = {k: results[k] for k in ("designs", "deterministic_hinf", "stochastic_level", "published_gains", "verification", "simulation")}
    keep["ledger"] = ledger.build_ledger(results)
    return keep, time.perf_counter() - start


def _check(args) -> int:
    from . import ledger
    from .errors import ConfigError

    path = Path(args.results)
    try:
        results = json.loads(path.read_text())
    except FileNotFoundError:
        raise ConfigError(f"{path}: results file not found (run `replicate run` first)") from None
    except json.JSONDecodeError as exc:
        raise ConfigError(f"{path}: not valid JSON ({exc})") from None
    rows = results.get("ledger")
    if rows is None:
        raise ConfigError(f"{path}: no ledger in the results file")
    declared = ledger.load_declared()
    width = max(len(r["id"]) for r in rows)

    def num(v):
        return f"{v:.6g}" if isinstance(v, float) else str(v)

    for r in rows:
        d = declared.get(r["id"], {})
        ok = d.get("status") == r["status"] and ("reading" not in r or d.get("reading", {}).get("status") == r["reading_status"])
        pub = num(r["published"]) if isinstance(r["published"], float) else "(claim)"
        line = f"{'ok  ' if ok else 'FAIL'} {r['id']:<{width}s}  published {pub:>10s}  as printed {num(r['reproduced']):>12s} {r['status']:<10s}"
        if "reading" in r:
            line += f"  {r['reading']} {num(r['reading_reproduced']):>12s} {r['reading_status']}"
        print(line)
    problems = ledger.check_ledger(rows, declared)
    for p in problems:
        print(f"FAIL {p}", file=sys.stderr)
    print(f"{len(rows) - len(problems)} of {len(rows)} rows hold their declared status")
    return 1 if problems else 0


def main(argv=None) -> int:
    """Entry point of ``python -m replication`` and ``replicate``."""
    parser = argparse.ArgumentParser(prog="replicate", description="Replication of Stoica & Yaesh (2002), JGCD: wing deployment by Markov-jump control.")
    sub = parser.add_subparsers(dest="command", required=True)
    run = sub.add_parser("run", help="compute everything, write results, ledger and figures")
    run.add_argument("--out", default="figures", help="output directory (default: figures)")
    run.add_argument("--config", default=None, help="TOML file overriding the Note's parameters")
    check = sub.add_parser("check", help="print the ledger; exit 0 only if every row holds its declared status")
    check.add_argument("--results", default="figures/results.json", help="results file (default: figures/results.json)")
    fx = sub.add_parser("forensics", help="run every reading of the Note and the free fit; write forensics.json")
    fx.add_argument("--out", default="figures", help="output directory (default: figures)")
    fx.add_argument("--workers", type=int, default=2, help="processes for the readings (default: 2)")
    fx.add_argument("--only", default=None, help="comma-separated reading ids (default: the whole registry)")
    from . import montecarlo, sweeps

    montecarlo.add_parser(sub)
    sweeps.add_parser(sub)
    args = parser.parse_args(argv)
    from .errors import report

    return report({"run": _run, "check": _check, "forensics": _forensics, "montecarlo": montecarlo.main, "sweep": sweeps.main}[args.command], args)
