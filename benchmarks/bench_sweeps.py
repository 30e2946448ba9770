"""Compile once and re-solve against rebuilding every point: the sweeps of replication.sweeps, side by side.

Two measurements, in one process (one core), for each parameter on the same grid:

* **LMIs only**: the optimal levels of RC, SDH (both modes) and MJC at every point, by the
  compiled route (:class:`replication.sweeps.CompiledLMI6`, compiled once; its first build
  counted), by the structured route (``sweep_routes.StructuredLMI6``, as specified:
  Parameters for ``q_ii``, ``sqrt(q_ij)``, ``beta``; rebuilt per point for ``rho``) and by
  rebuilding (:func:`replication.theorem.solve_lmi6` at every point); the two routes the
  package does not use are in ``benchmarks/sweep_routes.py``.
* **whole certified sweep** (:func:`replication.sweeps.sweep`, ``backend="sequential"``) by the
  compiled route and by rebuilding: the same checks (Riccati bisections, coupled-Riccati
  brackets) in both, so the ratio is diluted by the checks' time.
* **backends** (``--backends``, on by default): the compiled ``q21`` sweep sequentially, with
  loky (2 workers) and on a local Dask cluster (2 worker processes), each twice (cold: the first
  call on fresh workers, imports and compilation included, and for loky the worker start; the
  Dask cluster is started before the timing; warm: the same workers again), and whether the
  results are identical.

Accuracy of each route: the largest relative distance of its SDH levels from the Riccati
bisection, and of its levels from those of ``solve_lmi6``. The machine's load average is
recorded: other work shares the two cores, timings are indicative.

Usage: ``python benchmarks/bench_sweeps.py [--points N]``; writes ``benchmarks/results/sweeps.json``.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import time

from _results import RESULTS, write_table  # the sibling modules (the script's folder is on sys.path)

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np  # noqa: E402
from sweep_routes import ROUTES, structured_cached  # noqa: E402

from replication import sweeps  # noqa: E402
from replication.augmentation import augmented_plants  # noqa: E402
from replication.parameters import default_parameters  # noqa: E402
from replication.riccati import sdh_riccati_gamma  # noqa: E402

OUT = RESULTS / "sweeps.json"


def _lmis(route: str, param: str, values, base) -> tuple[float, dict]:
    """Seconds to solve the four LMIs at every point by ``route``; the levels."""
    sweeps.compiled_problem.cache_clear()  # the compiled route pays its build inside the timing
    structured_cached.cache_clear()
    levels = {}
    start = time.perf_counter()
    for v in values:
        params = sweeps.variant(base, param, v)
        plants = augmented_plants(params)
        Q = params.Q_effective
        solver = ROUTES[route].solver(param, v, base)
        levels[v] = {}
        for name in sweeps.DESIGNS:
            sol, used, err = sweeps.solve_design(route, solver, name, plants, Q if name == "MJC" else None)
            levels[v][name] = (None if sol is None else sol.gamma, used)
    return time.perf_counter() - start, levels


def _rel(a, b) -> float:
    return abs(a - b) / abs(b)


def _backends(base, points: int) -> dict:
    from dask.distributed import Client, LocalCluster

    values = sweeps.grid("q21", points)
    out, ref = {}, None

    def run(label, **kw):
        nonlocal ref
        for attempt in ("cold", "warm"):
            start = time.perf_counter()
            res = sweeps.sweep("q21", values, base=base, **kw)
            seconds = time.perf_counter() - start
            text = json.dumps(res, sort_keys=True)
            ref = ref or text
            out[f"{label} ({attempt})"] = {"seconds": round(seconds, 3), "identical_to_sequential": text == ref}
            print(f"  q21 sweep, {len(values)} points, {label} ({attempt}): {seconds:.2f} s", flush=True)

    sweeps.compiled_problem.cache_clear()
    run("sequential", backend="sequential")
    run("loky n_jobs=2", backend="loky", n_jobs=2)
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster, Client(cluster) as client:
        run("dask LocalCluster 2 workers", backend="dask", scheduler=client, n_jobs=2)
    return out


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--points", type=int, default=9)
    parser.add_argument("--params", default=",".join(sweeps.PARAMS))
    parser.add_argument("--no-backends", dest="backends", action="store_false", help="skip the loky / Dask timings")
    args = parser.parse_args(argv)
    base = default_parameters()
    table = {
        "what": "compile once and re-solve (compiled, structured) against solve_lmi6 at every point (rebuild)",
        "points": args.points,
        "machine": {"cpus": os.cpu_count(), "python": platform.python_version(), "load_average_start": os.getloadavg()},
        "lmis_only": {},
        "whole_sweep": {},
    }
    for param in args.params.split(","):
        values = sweeps.grid(param, args.points)
        ric = {v: {m: sdh_riccati_gamma(p) for m, p in zip(("SDH_folded", "SDH_open"), augmented_plants(sweeps.variant(base, param, v)))} for v in values}
        times, levels = {}, {}
        for route in ("rebuild", "compiled", "structured"):
            times[route], levels[route] = _lmis(route, param, values, base)
        row = {"seconds": {k: round(t, 3) for k, t in times.items()}, "seconds_per_point": {k: round(t / len(values), 4) for k, t in times.items()}}
        row["ratio_rebuild_over_compiled"] = round(times["rebuild"] / times["compiled"], 2)
        row["ratio_rebuild_over_structured"] = round(times["rebuild"] / times["structured"], 2)
        for route in ("compiled", "structured", "rebuild"):
            got = levels[route]
            row[f"{route}_max_rel_from_riccati_SDH"] = float(max(_rel(got[v][m][0], ric[v][m]) for v in values for m in ("SDH_folded", "SDH_open")))
            row[f"{route}_fallbacks"] = sum(got[v][n][1].endswith("(fallback)") for v in values for n in sweeps.DESIGNS)
            if route != "rebuild":
                row[f"{route}_max_rel_from_rebuild"] = float(max(_rel(got[v][n][0], levels["rebuild"][v][n][0]) for v in values for n in sweeps.DESIGNS))
        table["lmis_only"][param] = row
        rb, co, st = times["rebuild"], times["compiled"], times["structured"]
        print(f"{param:>5s} LMIs only, {len(values)} points: rebuild {rb:.2f} s, compiled {co:.2f} s (x{rb / co:.2f}), structured {st:.2f} s (x{rb / st:.2f})", flush=True)
        whole = {}
        for route in ("rebuild", "compiled"):
            sweeps.compiled_problem.cache_clear()
            start = time.perf_counter()
            res = sweeps.sweep(param, values, base=base, backend="sequential", route=ROUTES[route])
            whole[route] = (time.perf_counter() - start, res)
        t_r, r_r = whole["rebuild"]
        t_c, r_c = whole["compiled"]
        table["whole_sweep"][param] = {
            "seconds": {"rebuild": round(t_r, 3), "compiled": round(t_c, 3)},
            "ratio_rebuild_over_compiled": round(t_r / t_c, 2),
            "certified": {"rebuild": r_r["certified"], "compiled": r_c["certified"]},
            "max_rel_diff_of_levels": float(max(_rel(pc[n], pr[n]) for pc, pr in zip(r_c["points"], r_r["points"]) for n in sweeps.DESIGNS)),
        }
        print(f"{param:>5s} whole certified sweep: rebuild {t_r:.2f} s, compiled {t_c:.2f} s (x{t_r / t_c:.2f}); certified {r_r['certified']}/{r_c['certified']}", flush=True)
    if args.backends:
        table["backends"] = _backends(base, args.points)
    lo = table["lmis_only"]
    table["summary"] = {
        "lmis_only_ratio_rebuild_over_compiled": {p: lo[p]["ratio_rebuild_over_compiled"] for p in lo},
        "whole_sweep_ratio_rebuild_over_compiled": {p: table["whole_sweep"][p]["ratio_rebuild_over_compiled"] for p in table["whole_sweep"]},
        "geometric_mean_lmis_only": round(float(np.exp(np.mean([np.log(lo[p]["ratio_rebuild_over_compiled"]) for p in lo]))), 2),
    }
    table["machine"]["load_average_end"] = os.getloadavg()
    write_table(OUT, table)
    print(f"wrote {OUT}: LMIs only, rebuild / compiled = {table['summary']['lmis_only_ratio_rebuild_over_compiled']}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
