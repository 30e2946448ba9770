"""The engine on what nobody here wrote: a published collection, and the corpus with its stiff family, each held to an independent truth.

Families (each problem one record; ``replication.validation.judge`` gives its outcome: solved within
rtol, bracketed wider, refused with which error, failed, timeout, wrong, unjudged):

* ``carex``: the CAREX collection (SLICOT ``BB01AD`` via ``ctrlsys``) as state-feedback problems
  with its own weights (:mod:`replication.validation.carex`), one mode; the truth is the
  independent Riccati bisection (:mod:`replication.validation.reference`); the plants that are not
  regular are recorded as excluded, with the reason;
* ``carex-jump``: jump systems from pairs of its operating points; the truth by the exact
  identities (identical modes: the one-mode optimum; ``Q = 0``: the larger one-mode optimum), else
  the LMI estimate is recorded (unjudged);
* ``corpus``: the random corpus (:func:`replication.mjls.corpus.random_system`); one mode against
  the reference; more modes against the consistency of the designed gains only;
* ``similarity``: corpus problems in coordinates ``x = T x~`` (``T`` exact powers of two,
  ``2^-20 .. 2^20``); the truth is the untransformed problem's proven bracket;
* ``stiff``: stiff modes, one, identical or decoupled (:func:`replication.mjls.corpus.stiff_modes`),
  against the reference;
* ``special``: a zero optimum, cross-term-only weightings, a feedthrough.

Every problem runs in its own process with a time limit (default 120 s, the issue's 2 minutes),
on ``--workers`` processes (default 2). Writes ``benchmarks/results/validation.json``.

With ``--merge FILE`` the families run replace their records in the table ``FILE`` (an earlier run) and
keep the others'; ``family_measured`` records the date and commit of each family's run.

Usage: ``python benchmarks/bench_validation.py [--corpus 300] [--similarity 30] [--stiff 30] [--timeout 120] [--only FAMILY ...] [--merge FILE]``
"""

from __future__ import annotations

import argparse
import datetime
import json
import math
import multiprocessing as mp
import os
import statistics
import time
from collections import Counter
from pathlib import Path

from _results import RESULTS, write_table  # the sibling module (the script's folder is on sys.path)

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np  # noqa: E402

from replication.mjls import JumpSystem, corpus  # noqa: E402
from replication.validation import carex, judge, reference  # noqa: E402

OUT = RESULTS / "validation.json"
RTOL = 1e-4
SLOP = reference.ACCURACY
FAMILIES = ("carex", "carex-jump", "corpus", "similarity", "stiff", "special")


def _ref_truth(mode) -> tuple[tuple[float, float] | None, dict]:
    """The reference bracket of one mode as a truth interval, and what to record of it."""
    ref = reference.optimum(*mode)
    info = {"reference": ref.status, "reference_value": ref.value, "reference_lower": ref.lower, "reference_note": ref.reason[:200]}
    if ref.status in ("regular", "non-monotone"):
        return (ref.lower, ref.upper), info
    if ref.status == "zero":
        return (0.0, ref.upper), info
    return None, info


def _sizes(system) -> dict:
    return {"N": system.N, "n": system.n, "m": system.m, "q": system.q}


def task_carex(name, ex, dist) -> dict:
    rec = {"family": "carex", "id": name, "default": ex.default, "note": ex.note}
    why = carex.regularity(ex)
    if why is not None:
        rec.update(outcome="excluded", reason=why, n=ex.A.shape[0], m=ex.B.shape[1])
        return rec
    mode = carex.problem(ex, dist)
    system = JumpSystem(*mode, [[0.0]])
    rec.update(_sizes(system))
    truth, info = _ref_truth(mode)
    rec.update(info)
    if truth is None:  # the reference failed: the LMI estimate is recorded instead
        try:
            rec["lmi_estimate"] = reference.lmi_estimate(*[[M] for M in mode], [[0.0]])
        except Exception as exc:  # noqa: BLE001
            rec["lmi_estimate"] = f"failed: {exc}"[:200]
    return rec, system, truth


def task_jump(name, modes, Q, kind) -> tuple:
    system = JumpSystem(*[[m[k] for m in modes] for k in range(5)], Q)
    rec = {"family": "carex-jump", "id": name, "kind": kind, **_sizes(system)}
    truth = None
    if kind == "identical":
        truth, info = _ref_truth(modes[0])
        rec.update(info)
    elif kind == "decoupled":
        parts = [_ref_truth(m) for m in modes]
        if all(t is not None for t, _ in parts):
            truth = (max(t[0] for t, _ in parts), max(t[1] for t, _ in parts))
        rec["reference"] = [i["reference"] for _, i in parts]
    try:
        rec["lmi_estimate"] = reference.lmi_estimate(*[[m[k] for m in modes] for k in range(5)], Q)
    except Exception as exc:  # noqa: BLE001
        rec["lmi_estimate"] = f"failed: {exc}"[:200]
    return rec, system, truth


def task_corpus(seed) -> tuple:
    system = corpus.random_system(seed)
    rec = {"family": "corpus", "id": f"seed {seed}", "seed": seed, **_sizes(system)}
    truth = None
    if system.N == 1:
        truth, info = _ref_truth(system.modes[0])
        rec.update(info)
    return rec, system, truth


def task_stiff(seed) -> tuple:
    modes, Q, kind = corpus.stiff_modes(seed)
    system = corpus.stiff_system(seed)
    rec = {"family": "stiff", "id": f"stiff {seed}", "seed": seed, "kind": kind, **_sizes(system)}
    parts = [_ref_truth(m) for m in (modes[:1] if kind != "decoupled modes" else modes)]
    truth = None
    if all(t is not None for t, _ in parts):
        truth = (max(t[0] for t, _ in parts), max(t[1] for t, _ in parts))
    rec["reference"] = [i["reference"] for _, i in parts]
    return rec, system, truth


def task_similarity(seed) -> tuple:
    base, scaled = corpus.similarity_system(seed)
    rec = {"family": "similarity", "id": f"similarity {seed}", "seed": seed, **_sizes(base)}
    b = judge.run(base, RTOL)
    rec["untransformed"] = {k: b.get(k) for k in ("result", "gamma", "gamma_lower", "width", "error_type", "seconds")}
    truth = (b["gamma_lower"], b["gamma"]) if b["result"] == "bracket" else None
    if b["result"] == "refused" and b["error_type"] == "InfeasibleError":
        rec["untransformed_refused"] = b.get("error", "")[:200]
    return rec, scaled, truth


def task_special(index) -> tuple:
    specials = corpus.special_problems()
    if index < len(specials):
        name, system, truth = specials[index]
        rec = {"family": "special", "id": name, **_sizes(system)}
        if truth is None:
            truth, info = _ref_truth(system.modes[0])
            rec.update(info)
        return rec, system, truth
    f = corpus.feedthrough_problem(index - len(specials))
    name = f"feedthrough {index - len(specials)}"
    ref = reference.optimum(f["A"], f["B"], f["G"], f["C"], f["D"], f["F"])
    rec = {"family": "special", "id": name, "reference": ref.status, "reference_value": ref.value}
    try:
        system = JumpSystem(f["A"], f["B"], f["G"], f["C"], f["D"], f["Q"], F=f["F"])
    except TypeError as exc:
        rec.update(outcome="not expressible", error=str(exc)[:200])
        return rec
    rec.update(_sizes(system))
    return rec, system, (ref.lower, ref.upper)


def tasks(args) -> list[tuple]:
    out = []
    if "carex" in args.only:
        out += [("carex", task_carex, (name, ex, dist)) for name, ex, dist in carex.problems()]
    if "carex-jump" in args.only:
        out += [("carex-jump", task_jump, p) for p in carex.jump_problems()]
    if "special" in args.only:
        out += [("special", task_special, (i,)) for i in range(len(corpus.special_problems()) + 2)]
    if "similarity" in args.only:
        out += [("similarity", task_similarity, (s,)) for s in range(args.similarity)]
    if "stiff" in args.only:
        out += [("stiff", task_stiff, (s,)) for s in range(args.stiff)]
    if "corpus" in args.only:
        out += [("corpus", task_corpus, (s,)) for s in range(args.corpus)]
    return out


def _child(fn, fargs, conn) -> None:
    start = time.perf_counter()
    try:
        built = fn(*fargs)
        if isinstance(built, dict):  # recorded without a run (excluded, not expressible)
            conn.send(built)
            return
        rec, system, truth = built
        rec["truth"] = None if truth is None else list(truth)
        run = judge.run(system, RTOL)
        rec.update({k: v for k, v in run.items()})
        rec["outcome"] = judge.verdict(run, truth, SLOP, RTOL)
        if rec["outcome"] == "wrong" and run["result"] == "bracket" and truth is not None and (system.N == 1 or rec.get("kind") in ("identical", "identical modes")):
            recheck(rec, system.modes[0], truth)
        lmi = rec.get("lmi_estimate")
        if isinstance(lmi, float) and run["result"] == "bracket":
            rec["lmi_in_bracket"] = bool(run["gamma_lower"] * (1 - 1e-6) <= lmi <= run["gamma"] * (1 + 1e-6))
    except Exception as exc:  # noqa: BLE001 - a failure of the yardstick itself, recorded
        rec = {"id": repr(fargs)[:80], "outcome": "harness error", "error": f"{type(exc).__name__}: {exc}"[:300]}
    rec["wall_seconds"] = time.perf_counter() - start
    conn.send(rec)


def recheck(rec: dict, mode, truth) -> None:
    """A bracket that misses the reference: the reference's float test at the engine's own bounds decides who is wrong.

    The engine's bounds are exact proofs; the reference's bisection can be fooled by a spurious
    failure or pass (:func:`replication.validation.reference.optimum`). If the float test passes at
    the engine's upper bound while the reference put the optimum above it, or fails (a decided
    failure) at the engine's lower bound while the reference put the optimum below it, the
    reference was fooled: the outcome becomes ``unjudged`` (``reference_disputed``). Otherwise the
    float test contradicts an exact proof at that very level: ``wrong`` stays.
    """
    F = mode[5] if len(mode) > 5 else None
    up = reference.achievable(*mode[:5], rec["gamma"], F=F)
    lo = reference.achievable(*mode[:5], rec["gamma_lower"], F=F) if rec["gamma_lower"] > 0 else None
    rec["recheck"] = {"at the engine's upper": [up.ok, up.reason[:120]], "at the engine's lower": None if lo is None else [lo.ok, lo.reason[:120]]}
    if (rec["gamma"] < truth[0] and up.ok is True) or (lo is not None and rec["gamma_lower"] > truth[1] and lo.ok is False):
        rec["outcome"] = "unjudged"
        rec["reference_disputed"] = True


def run_all(todo, workers: int, timeout: float, checkpoint=None) -> list[dict]:
    """Each task in its own forked process, ``workers`` at a time, killed after ``timeout`` s (``checkpoint(records)`` every 10 records)."""
    ctx = mp.get_context("fork")
    pending = list(enumerate(todo))
    running: dict = {}
    records: list = [None] * len(todo)
    while pending or running:
        while pending and len(running) < workers:
            i, (family, fn, fargs) = pending.pop(0)
            recv, send = ctx.Pipe(duplex=False)
            p = ctx.Process(target=_child, args=(fn, fargs, send), daemon=True)
            p.start()
            send.close()
            running[i] = (p, recv, time.perf_counter(), family, fargs)
        time.sleep(0.02)
        for i, (p, recv, t0, family, fargs) in list(running.items()):
            rec = None
            if recv.poll():
                try:
                    rec = recv.recv()
                except EOFError:
                    rec = {"family": family, "id": repr(fargs)[:80], "outcome": "failed", "error": f"process died (exit {p.exitcode})"}
            elif not p.is_alive():
                rec = {"family": family, "id": repr(fargs)[:80], "outcome": "failed", "error": f"process died (exit {p.exitcode})"}
            elif time.perf_counter() - t0 > timeout:
                p.kill()
                rec = {"family": family, "id": _task_id(family, fargs), "outcome": "timeout", "seconds": timeout}
            if rec is not None:
                p.join()
                rec.setdefault("family", family)
                records[i] = rec
                del running[i]
                done = sum(r is not None for r in records)
                if checkpoint is not None and done % 10 == 0:
                    checkpoint([r for r in records if r is not None])
                print(f"{rec['family']:11s} {rec['id'][:60]:60s} {rec['outcome']:10s} {rec.get('seconds', 0.0):7.2f} s", flush=True)
    return records


def _task_id(family, fargs) -> str:
    if family == "carex":
        return fargs[0]
    if family == "carex-jump":
        return fargs[0]
    return f"{family} {fargs[0]}"


def summary(records: list[dict], timeout: float) -> dict:
    """Counts per family and outcome, the fractions the issue asks for, and the times."""
    out = {}
    for fam in FAMILIES:
        rs = [r for r in records if r and r.get("family") == fam]
        if not rs:
            continue
        counts = Counter(r["outcome"] for r in rs)
        ran = [r for r in rs if r["outcome"] not in ("excluded", "not expressible")]
        times = [r.get("seconds", timeout) for r in ran]
        # problems with a finite optimum: a finite truth, or (no truth known) not refused as infeasible
        finite = [r for r in ran if (r.get("truth") and math.isfinite(r["truth"][0])) or (not r.get("truth") and not (r["outcome"] == "refused" and r.get("error_type") == "InfeasibleError"))]
        within = [r for r in finite if r["outcome"] == "solved" or (r["outcome"] == "unjudged" and r.get("width", math.inf) <= RTOL)]
        fast = [r for r in within if r.get("seconds", timeout) < 120.0]
        out[fam] = {
            "problems": len(rs),
            "counts": dict(sorted(counts.items())),
            "with_a_finite_optimum": len(finite),
            "within_rtol": len(within),
            "within_rtol_fraction": len(within) / max(len(finite), 1),
            "within_rtol_under_2_minutes_fraction": len(fast) / max(len(finite), 1),
            "wrong": [r["id"] for r in rs if r["outcome"] == "wrong"],
            "seconds": {"median": statistics.median(times) if times else None, "max": max(times) if times else None, "total": sum(times)},
        }
    stiff = [r for r in records if r and r.get("family") in ("corpus", "similarity", "stiff", "special") and r["outcome"] not in ("excluded", "not expressible")]
    if stiff:
        fin = [r for r in stiff if (r.get("truth") and math.isfinite(r["truth"][0])) or (not r.get("truth") and not (r["outcome"] == "refused" and r.get("error_type") == "InfeasibleError"))]
        win = [r for r in fin if r["outcome"] == "solved" or (r["outcome"] == "unjudged" and r.get("width", math.inf) <= RTOL)]
        t = [r.get("seconds", timeout) for r in stiff]
        out["corpus with its stiff family"] = {
            "problems": len(stiff),
            "with_a_finite_optimum": len(fin),
            "within_rtol_fraction": len(win) / max(len(fin), 1),
            "wrong": sum(r["outcome"] == "wrong" for r in stiff),
            "seconds": {"median": statistics.median(t), "max": max(t)},
            "goal": "within rtol >= 99.5 % of the problems with a finite optimum; median < 0.3 s, worst < 5 s; none wrong",
        }
    return out


def _commit() -> str | None:
    """The commit that runs the benchmark, ``-dirty`` if the engine's source (the package, the benchmark scripts, the
    project file) has uncommitted changes; the tables in ``benchmarks/results`` do not count (``None`` outside git)."""
    import subprocess

    def git(*args: str) -> str:
        return subprocess.run(["git", *args], capture_output=True, text=True, check=True, cwd=Path(__file__).parent.parent).stdout.strip()

    try:
        head = git("rev-parse", "--short=7", "HEAD")
        dirty = git("status", "--porcelain", "--untracked-files=no", "--", "replication", "pyproject.toml", ":(glob)benchmarks/*.py")
    except (OSError, subprocess.CalledProcessError):
        return None
    return head + ("-dirty" if dirty else "")


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--corpus", type=int, default=300)
    parser.add_argument("--similarity", type=int, default=30)
    parser.add_argument("--stiff", type=int, default=30)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--timeout", type=float, default=120.0)
    parser.add_argument("--only", nargs="+", default=list(FAMILIES), choices=FAMILIES)
    parser.add_argument("--out", default=str(OUT))
    parser.add_argument("--merge", default=None, help="an earlier table whose other families' records are kept")
    args = parser.parse_args(argv)
    start = time.perf_counter()
    load = os.getloadavg()

    earlier = json.loads(Path(args.merge).read_text()) if args.merge else {"records": [], "family_measured": {}}
    kept = [r for r in earlier["records"] if r and r.get("family") not in args.only]
    stamp = {"measured": datetime.datetime.now(datetime.UTC).date().isoformat(), "commit": _commit(), "load_average_start": load}
    measured = {f: v for f, v in earlier.get("family_measured", {}).items() if f not in args.only}
    for f in {r["family"] for r in kept} - set(measured):  # a table of before --merge: its own date
        measured[f] = {"measured": earlier.get("measured"), "commit": None, "load_average_start": earlier.get("load_average_start")}

    def table_of(records, complete):
        records = kept + records
        table = {"summary": summary(records, args.timeout), "records": records, "workers": args.workers, "timeout_seconds": args.timeout, "rtol": RTOL, "reference_slop": SLOP}
        table.update(load_average_start=load, load_average_end=os.getloadavg(), wall_seconds=time.perf_counter() - start, complete=complete, families=args.only)
        table["family_measured"] = {**measured, **{f: stamp for f in args.only}}
        table["numpy"] = np.__version__
        return table

    records = run_all(tasks(args), args.workers, args.timeout, checkpoint=lambda rs: write_table(Path(args.out), table_of(rs, False)))
    table = table_of(records, True)
    for fam, s in table["summary"].items():
        print(fam, s.get("counts", ""), f"within rtol {s['within_rtol_fraction']:.3f}", s["seconds"])
    print(f"wrote {write_table(Path(args.out), table)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
