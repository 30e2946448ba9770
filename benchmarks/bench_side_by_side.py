"""``replicate run`` now against an earlier commit, in one side-by-side run on this machine.

Issue 16 asks that ``python -m replication run`` take at most half the time it took when the issue
was filed (:data:`BEFORE`, the main branch then: 11.1 s measured that day). Run times on this
2-core machine vary by a factor of up to two from one minute to the next, so the two versions are
timed alternately (``before, now, before, now, ...``), each run in a fresh process writing into its
own temporary folder, and their median wall times compared.

The earlier commit runs from a ``git worktree`` with its own environment built from *its* lock
(``make env`` there, about a minute the first time; kept under ``--cache`` for the next run), so that
each version runs with the libraries it was locked to.

Usage: ``python benchmarks/bench_side_by_side.py [--before COMMIT] [--repeat 5]``; writes
``benchmarks/results/side_by_side.json``.
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import tempfile
import time
from pathlib import Path

from _results import RESULTS, write_table  # the sibling module (the script's folder is on sys.path)

ROOT = Path(__file__).resolve().parent.parent
OUT = RESULTS / "side_by_side.json"

BEFORE = "25a1948"
"""The main branch when issue 16 was filed (issue 14 merged, before the first commit of issue 16)."""

ENV = dict(os.environ, OPENBLAS_NUM_THREADS="1", OMP_NUM_THREADS="1")


def _git(*args, cwd=ROOT) -> str:
    return subprocess.run(["git", *args], cwd=cwd, check=True, capture_output=True, text=True).stdout.strip()


def checkout(commit: str, cache: Path) -> Path:
    """A worktree of ``commit`` with its environment (``make env``), under ``cache``; reused if present."""
    full = _git("rev-parse", commit)
    tree = cache / full[:12]
    if not (tree / ".venv" / ".installed").is_file():
        if not tree.is_dir():
            cache.mkdir(parents=True, exist_ok=True)
            _git("worktree", "add", "--detach", "--force", str(tree), full)
        print(f"building the environment of {full[:12]} (make env) ...", flush=True)
        subprocess.run(["make", "env"], cwd=tree, check=True, env=ENV, stdout=subprocess.DEVNULL)
    return tree


def run_once(tree: Path) -> float:
    """Wall time of ``python -m replication run`` in ``tree``, s (its own environment); raises if it fails."""
    with tempfile.TemporaryDirectory(prefix="bench-side-") as out:
        start = time.perf_counter()
        proc = subprocess.run([str(tree / ".venv" / "bin" / "python"), "-m", "replication", "run", "--out", out], cwd=tree, env=ENV, capture_output=True, text=True)
        wall = time.perf_counter() - start
    if proc.returncode != 0:
        raise SystemExit(f"replicate run failed in {tree} (exit {proc.returncode}):\n{proc.stderr[-2000:]}")
    return wall


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--before", default=BEFORE, help=f"the earlier commit (default {BEFORE}, main when issue 16 was filed)")
    parser.add_argument("--repeat", type=int, default=5, help="runs of each version (default 5)")
    parser.add_argument("--cache", type=Path, default=Path(tempfile.gettempdir()) / "replication-side-by-side", help="where the earlier worktree and its environment are kept")
    args = parser.parse_args(argv)
    if args.repeat < 1:
        parser.error("--repeat: at least 1")
    before = checkout(args.before, args.cache)
    now = _git("rev-parse", "HEAD")
    dirty = bool(_git("status", "--porcelain", "--untracked-files=no"))
    if dirty:
        print("warning: the working tree has uncommitted changes; 'now' is the tree, not its commit", flush=True)
    walls: dict[str, list[float]] = {"before": [], "now": []}
    load = os.getloadavg()
    for k in range(args.repeat):
        for name, tree in (("before", before), ("now", ROOT)):
            walls[name].append(round(run_once(tree), 3))
            print(f"  run {k + 1}/{args.repeat} {name:6s} {walls[name][-1]:6.2f} s", flush=True)
    medians = {name: statistics.median(v) for name, v in walls.items()}
    table = {
        "before": {"commit": _git("rev-parse", args.before), "wall (s)": walls["before"], "median (s)": medians["before"]},
        "now": {"commit": now, "uncommitted changes": dirty, "wall (s)": walls["now"], "median (s)": medians["now"]},
        "ratio of the medians (now / before)": round(medians["now"] / medians["before"], 3),
        "pairwise ratios (now / before)": [round(b / a, 3) for a, b in zip(walls["before"], walls["now"])],
        "load_average_start": load,
        "load_average_end": os.getloadavg(),
    }
    print(f"median: before {medians['before']:.2f} s, now {medians['now']:.2f} s, ratio {table['ratio of the medians (now / before)']:.3f}")
    print(f"wrote {write_table(OUT, table)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
