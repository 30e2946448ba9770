"""The engine on a seeded corpus of random jump systems: solved, bracketed wider than rtol, infeasible, failed, wrong, and the time.

Each problem is :func:`replication.mjls.corpus.random_system` of its seed (``N`` 1-4, ``n`` 2-6,
``m`` 1-3, ``q`` 1-3, control weight 0.1-10, rates 0.1-5, ``B`` shared in about a third, a
cross term in about a fifth), run through :func:`replication.mjls.synthesize` and classified by
:func:`replication.mjls.corpus.evaluate`. The table has the counts, the widest bracket among
the solved, how often the Theorem's SDP (LMI (6) with fixed margins) lands outside the proven
bracket, and the time per size; ``records`` keeps every problem's record.

Usage: ``python benchmarks/bench_corpus.py [--problems N] [--workers W]``; writes
``benchmarks/results/corpus.json`` (default 300 problems on 2 processes: about 20 minutes here).
"""

from __future__ import annotations

import argparse
import os
import statistics
import time
from collections import Counter
from concurrent.futures import ProcessPoolExecutor

from _results import RESULTS, write_table  # the sibling module (the script's folder is on sys.path)

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")

from replication.mjls.corpus import CLAIMS, OUTCOMES, evaluate  # noqa: E402

OUT = RESULTS / "corpus.json"


def summary(records: list[dict], rtol: float) -> dict:
    """Counts, widths, the SDP's disagreements and times per size, from the records."""
    counts = Counter(r["outcome"] for r in records)
    solved = [r for r in records if r["outcome"] == "solved"]
    sdp = [r for r in solved if isinstance(r["lmi6"], float)]
    outside = [r for r in sdp if not (r["gamma_lower"] / r["gamma"] - 1 - 1e-9 <= r["lmi6"] <= 1e-9)]
    by_size: dict = {}
    for r in records:
        by_size.setdefault(f"N={r['N']} n={r['n']}", []).append(r["seconds"])
    return {
        "problems": len(records),
        "counts": {k: counts.get(k, 0) for k in OUTCOMES},
        "infeasible_claims": {c: sum(r.get("claim") == c for r in records) for c in CLAIMS},
        "solved_fraction": counts.get("solved", 0) / max(len(records) - counts.get("infeasible", 0), 1),
        "bracketed_wider_than_rtol": [{"seed": r["seed"], "width": r["width"]} for r in records if r["outcome"] == "bracketed"],
        "rtol": rtol,
        "widest_bracket": max((r["width"] for r in solved), default=None),
        "widest_gains_bracket": max((r["gains_width"] for r in solved), default=None),
        "gains_brackets_wider_than_rtol": sum(r["gains_width"] > rtol for r in solved),
        "lmi6": {
            "solved_by_the_sdp": len(sdp),
            "sdp_failed": len(solved) - len(sdp),
            "outside_the_proven_bracket": len(outside),
            "worst_above": max((r["lmi6"] for r in outside), default=0.0),
        },
        "seconds": {
            "median": statistics.median(r["seconds"] for r in records),
            "max": max(r["seconds"] for r in records),
            "total": sum(r["seconds"] for r in records),
            "median_by_size": {k: statistics.median(v) for k, v in sorted(by_size.items())},
        },
        "failures": [{"seed": r["seed"], "error": r["error"]} for r in records if r["outcome"] == "failed"],
    }


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--problems", type=int, default=300)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--rtol", type=float, default=1e-4)
    args = parser.parse_args(argv)
    start = time.perf_counter()
    load = os.getloadavg()
    with ProcessPoolExecutor(max_workers=args.workers) as pool:
        records = []
        for r in pool.map(evaluate, range(args.problems), [args.rtol] * args.problems):
            records.append(r)
            print(f"{r['seed']:4d} N={r['N']} n={r['n']} m={r['m']} q={r['q']} {r['outcome']:10s} {r['seconds']:7.2f} s", flush=True)
    table = {"summary": summary(records, args.rtol), "records": records, "workers": args.workers}
    table.update(load_average_start=load, load_average_end=os.getloadavg(), wall_seconds=time.perf_counter() - start)
    print(table["summary"]["counts"], f"{table['wall_seconds']:.0f} s")
    print(f"wrote {write_table(OUT, table)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
