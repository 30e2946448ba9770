"""Time of each stage of the replication, in process and as the command line runs it.

* ``replication.pipeline.compute(default_parameters(), progress=None)``: the stages it reports
  (plant, Markov chain, the three designs, comparisons, simulations), plus the import time of
  the package;
* ``python -m replication run --out <tmp>`` as a subprocess: its wall time, and the stage times
  it writes to ``timings.json`` (the CLI computes the second column, a reading of the Note, in a
  second process in parallel).

Other work shares the two cores: the load average is recorded.

Usage: ``python benchmarks/bench_stages.py [--skip-run]``; writes ``benchmarks/results/stages.json``.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from _results import RESULTS, write_table  # the sibling module (the script's folder is on sys.path)

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")

ROOT = Path(__file__).resolve().parent.parent
OUT = RESULTS / "stages.json"


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--skip-run", action="store_true", help="do not time `python -m replication run`")
    args = parser.parse_args(argv)
    table = {"load_average_start": os.getloadavg()}
    start = time.perf_counter()
    from replication.parameters import default_parameters
    from replication.pipeline import compute

    table["import replication.pipeline (s)"] = round(time.perf_counter() - start, 3)
    start = time.perf_counter()
    _, timings = compute(default_parameters(), progress=None)
    total = time.perf_counter() - start
    table["compute: stages (s)"] = {k: round(v, 3) for k, v in timings.items()}
    table["compute: total (s)"] = round(total, 3)
    width = max(map(len, timings))
    for name, seconds in timings.items():
        print(f"  {name:<{width}s} {seconds:7.2f} s  {100 * seconds / total:5.1f} %")
    print(f"  {'compute total':<{width}s} {total:7.2f} s", flush=True)
    if not args.skip_run:
        with tempfile.TemporaryDirectory(prefix="bench-stages-") as tmp:
            env = dict(os.environ, OPENBLAS_NUM_THREADS="1", OMP_NUM_THREADS="1")
            start = time.perf_counter()
            proc = subprocess.run([sys.executable, "-m", "replication", "run", "--out", tmp], cwd=ROOT, env=env, capture_output=True, text=True)
            wall = time.perf_counter() - start
            table["run: exit status"] = proc.returncode
            table["run: wall time (s)"] = round(wall, 3)
            timings_file = Path(tmp) / "timings.json"
            table["run: timings.json (s)"] = json.loads(timings_file.read_text()) if timings_file.is_file() else None
            if proc.returncode != 0:
                table["run: stderr (tail)"] = proc.stderr[-2000:]
        print(f"  python -m replication run: {wall:.2f} s wall (exit {proc.returncode})")
    table["load_average_end"] = os.getloadavg()
    write_table(OUT, table)
    print(f"wrote {OUT}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
