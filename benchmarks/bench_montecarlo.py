"""Speed of the vectorised Monte Carlo against a straightforward ``solve_ivp`` loop over the same paths.

Both integrate the same system: the MJC closed loop (3) under the worst-case
disturbance of :func:`replication.montecarlo.energy_gain` (``w = F_theta x + v``,
a unit pulse ``v``), with the same mode paths (the grid chain, jumps at grid
points), over 60 s, and return the per-path energies ``int |z|^2`` and
``int |w|^2``. The vectorised run does 10,000 paths at a 0.01 s step; the
``solve_ivp`` loop (RK45, ``rtol = 1e-8``, ``atol = 1e-10``, one call per
constant-mode segment, the energies as two extra states) does the first 20
of them, and its time is scaled per path. Run::

    OPENBLAS_NUM_THREADS=1 .venv/bin/python benchmarks/bench_montecarlo.py

Prints both timings side by side and writes ``benchmarks/results/montecarlo.json``.
"""

from __future__ import annotations

import os
import platform
import sys
import time
from pathlib import Path

from _results import RESULTS, write_table  # the sibling module (the script's folder is on sys.path)

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np  # noqa: E402
from scipy.integrate import solve_ivp  # noqa: E402

from replication import montecarlo as mc  # noqa: E402
from replication.augmentation import augmented_plants  # noqa: E402
from replication.design import design_mjc  # noqa: E402
from replication.parameters import MODES, default_parameters  # noqa: E402

PATHS = 10_000
IVP_PATHS = 20
HORIZON = 60.0
STEP = 0.01
SEED = 2024
TARGET_S = 10.0
TARGET_RATIO = 50.0
OUT = RESULTS / "montecarlo.json"


def setup():
    params = default_parameters()
    plants = augmented_plants(params)
    Q = params.Q_matrix
    design = design_mjc(params)
    K = [np.reshape(design.K[m], (1, 4)) for m in MODES]
    level = mc.bound_level(plants, K, Q)["value"]
    eps, F, _, _ = mc.choose_eps(plants, K, Q, level)
    duration, e, _ = mc.best_pulse(plants, K, Q, F, STEP)
    n_steps = int(round(HORIZON / STEP))
    v = mc.unit_pulse(e, n_steps, STEP, duration)
    return plants, K, Q, F, v, duration, eps


def vectorised(plants, K, Q, F, v, n_paths):
    start = time.perf_counter()
    r = mc.simulate_paths(plants, K, Q, mc.LinearFeedback(F, v), n_paths, HORIZON, STEP, np.random.Generator(np.random.PCG64(SEED)))
    return r, time.perf_counter() - start


def ivp_loop(plants, K, Q, F, v, duration, n_paths):
    """One ``solve_ivp`` call per constant-mode (and constant-pulse) segment of each path."""
    n_steps = int(round(HORIZON / STEP))
    theta = mc.sample_modes(Q, n_paths, n_steps, STEP, np.random.Generator(np.random.PCG64(SEED)))
    A = [p.A + p.B @ k for p, k in zip(plants, K)]
    C = [p.L + p.D @ k for p, k in zip(plants, K)]
    G = plants[0].G
    e = v[0]
    k_pulse = int(round(duration / STEP))
    start = time.perf_counter()
    out = np.zeros((n_paths, 2))
    for j in range(n_paths):
        cuts = np.flatnonzero(np.diff(theta[:, j]) != 0) + 1
        knots = np.unique(np.concatenate([[0, k_pulse, n_steps], cuts]))
        y = np.zeros(6)
        for a, b in zip(knots[:-1], knots[1:]):
            i = int(theta[a, j])
            u = e if a < k_pulse else np.zeros(3)
            Ai, Ci, Fi = A[i], C[i], F[i]

            def rhs(t, y, Ai=Ai, Ci=Ci, Fi=Fi, u=u):
                x = y[:4]
                w = Fi @ x + u
                z = Ci @ x
                return np.concatenate([Ai @ x + G @ w, [z @ z, w @ w]])

            sol = solve_ivp(rhs, (a * STEP, b * STEP), y, method="RK45", rtol=1e-8, atol=1e-10)
            y = sol.y[:, -1]
        out[j] = y[4:]
    return out, time.perf_counter() - start


def main() -> int:
    plants, K, Q, F, v, duration, eps = setup()
    vectorised(plants, K, Q, F, v, 200)  # warm-up (imports, caches)
    big, t_vec = vectorised(plants, K, Q, F, v, PATHS)
    small, _ = vectorised(plants, K, Q, F, v, IVP_PATHS)  # the same first draws as the solve_ivp loop
    ivp, t_ivp = ivp_loop(plants, K, Q, F, v, duration, IVP_PATHS)
    per_vec, per_ivp = t_vec / PATHS, t_ivp / IVP_PATHS
    ratio = per_ivp / per_vec
    rel = float(np.max(np.abs(ivp - np.column_stack([small.z_energy, small.w_energy])) / np.abs(ivp)))
    rows = [
        ("vectorised (simulate_paths)", PATHS, t_vec, per_vec),
        ("solve_ivp loop (RK45)", IVP_PATHS, t_ivp, per_ivp),
    ]
    print(f"MJC closed loop, worst-case disturbance (eps = {eps:g}, pulse {duration:g} s), {HORIZON:g} s at {STEP:g} s, one process")
    print(f"{'method':<30s} {'paths':>7s} {'time s':>9s} {'ms / path':>10s}")
    for name, n, t, per in rows:
        print(f"{name:<30s} {n:7d} {t:9.3f} {1e3 * per:10.4f}")
    print(f"speed-up per path: {ratio:,.0f}x (target >= {TARGET_RATIO:g}x)")
    print(f"{PATHS} paths in {t_vec:.2f} s (target <= {TARGET_S:g} s): {'PASS' if t_vec <= TARGET_S else 'FAIL'}")
    print(f"largest relative difference of the per-path energies, solve_ivp vs vectorised: {rel:.1e}")
    table = {
        "system": "MJC closed loop (3), w = F_theta x + v (energy_gain), grid chain",
        "horizon_s": HORIZON,
        "step_s": STEP,
        "seed": SEED,
        "eps": eps,
        "pulse_duration_s": duration,
        "vectorised": {"paths": PATHS, "seconds": round(t_vec, 4), "ms_per_path": round(1e3 * per_vec, 5)},
        "solve_ivp": {"paths": IVP_PATHS, "seconds": round(t_ivp, 4), "ms_per_path": round(1e3 * per_ivp, 5), "method": "RK45", "rtol": 1e-8, "atol": 1e-10},
        "speedup_per_path": round(ratio, 1),
        "max_relative_energy_difference": float(f"{rel:.3g}"),
        "targets": {"vectorised_seconds_max": TARGET_S, "speedup_min": TARGET_RATIO},
        "passed": bool(t_vec <= TARGET_S and ratio >= TARGET_RATIO),
        "machine": {"python": platform.python_version(), "numpy": np.__version__, "cpus": os.cpu_count(), "OPENBLAS_NUM_THREADS": os.environ.get("OPENBLAS_NUM_THREADS")},
    }
    write_table(OUT, table)
    print(f"wrote {OUT.relative_to(Path.cwd()) if OUT.is_relative_to(Path.cwd()) else OUT}")
    return 0 if table["passed"] else 1


if __name__ == "__main__":
    sys.exit(main())
