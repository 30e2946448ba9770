"""The engine's routes side by side: the Theorem's SDP, the Riccati floor, Newton's method, the proofs, the whole synthesis.

For each problem of the Note (SDH per wing state, MJC, and RC's quadratic design):

* ``lmi6 sdp``: the Theorem's LMI (6), max gamma^-2, one SDP (:func:`replication.theorem.solve_lmi6`);
* ``riccati floor``: one warm-started Newton solve of the coupled Riccati equations at the level (the
  physical floor of any route: a Riccati solve per mode and step);
* ``newton walk``: Newton's method on the coupled Riccati equations, continuation in gamma to
  where it stops converging (no proof; :func:`replication.mjls.provers.walk`);
* ``upper proof``: one Newton solve at the level and the exact check of Eq. (4);
* ``lower proof``: as the engine does it, the adjoint candidates of the walk's solutions
  (:mod:`replication.numerics.adjoint`), then the dual SDP's, and the exact check;
* ``optimal_level``: the whole bracket (:func:`replication.mjls.optimal_level`, without the SDP);
* ``synthesize``: the bracket, the gains and their certified level (without the SDP estimate, its default).

Then the scaling of the Newton walk and of the SDP with the number of modes ``N`` and states
``n`` on random systems of the corpus generator (:func:`replication.mjls.corpus.random_system`
shapes, fixed seeds): the second route must not be slower than the SDP it checks.

Times are medians of ``--repeat`` runs. The load average is recorded (two cores, shared).

Usage: ``python benchmarks/bench_engine.py [--repeat N]``; writes ``benchmarks/results/engine.json``.
"""

from __future__ import annotations

import argparse
import os
import statistics
import time

from _results import RESULTS, write_table  # the sibling module (the script's folder is on sys.path)

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np  # noqa: E402

from replication.augmentation import AugmentedPlant, augmented_plants  # noqa: E402
from replication.design import jump_system  # noqa: E402
from replication.mjls import JumpSystem, optimal_level, synthesize  # noqa: E402
from replication.mjls.bracket import level_down, level_up  # noqa: E402
from replication.mjls.provers import coordinates, prove_lower, prove_upper_by_newton, walk  # noqa: E402
from replication.mjls.synthesis import hinf_solver  # noqa: E402
from replication.numerics import certificates as cert  # noqa: E402
from replication.numerics.newton import stabilizing_lqr  # noqa: E402
from replication.parameters import MODES, default_parameters  # noqa: E402
from replication.theorem import solve_lmi6  # noqa: E402

OUT = RESULTS / "engine.json"


def timed(fn, repeat: int):
    """``(median seconds, last value)`` of ``repeat`` calls."""
    times, value = [], None
    for _ in range(repeat):
        start = time.perf_counter()
        value = fn()
        times.append(time.perf_counter() - start)
    return statistics.median(times), value


def _walk(system: JumpSystem):
    modes, L = system.normalized()
    make = hinf_solver(modes, L, system.Q)
    lqr = stabilizing_lqr([m.A for m in modes], [m.B for m in modes], [m.D.T @ m.D for m in modes], [m.C.T @ m.C for m in modes], system.Q)
    G_X = max(float(np.max(np.linalg.eigvalsh(m.G.T @ x @ m.G))) for m, x in zip(modes, lqr.X))
    return make, walk(make, lqr.X, 2.0 * np.sqrt(G_X), system.n)


def row(system: JumpSystem, repeat: int, lmi6_Q) -> dict:
    """Times of every route on one mode-dependent problem."""
    plants = [AugmentedPlant(*m[:5]) for m in system.normalized()[0]]
    t_sdp, sdp = timed(lambda: solve_lmi6(plants, Q=lmi6_Q).gamma, repeat)
    t_walk, (make, frame) = timed(lambda: _walk(system), repeat)
    g = level_up(frame.boundary * (1 + 1e-6))

    def upper():  # as the engine does it: the strictness ladder, then the exact check
        return prove_upper_by_newton(frame, g, lambda X, eps: cert.upper_proof(system.modes, system.Q, make.gains(frame.T, X, g), X, g, "bench", frame.T))

    def floor():  # the physical floor: one Newton solve at the level, warm-started (a Riccati solve per mode and step)
        return frame.solve(g, frame.nearest(g))

    t_up, up = timed(upper, repeat)
    t_floor, _ = timed(floor, repeat)
    family = cert.mode_dependent(system.Q)
    g_lo = level_down(g * (1 - 5e-5))
    t_lo, lo = timed(lambda: prove_lower(system.modes, family, g_lo, coordinates(system.modes, (frame.T, frame.nearest(g))), solutions=frame.above(g_lo)), repeat)
    t_opt, opt = timed(lambda: optimal_level(system, lmi6=False), repeat)
    t_syn, syn = timed(lambda: synthesize(system), max(1, repeat // 2))
    return {
        "gamma": {"lmi6 sdp": sdp, "newton walk": frame.boundary, "upper proof": up.level if up else None, "lower proof": lo.level if lo else None, "optimal_level": [opt.gamma_lower, opt.gamma]},
        "seconds": {"lmi6 sdp": t_sdp, "riccati floor": t_floor, "newton walk": t_walk, "upper proof": t_up, "lower proof": t_lo, "optimal_level": t_opt, "synthesize": t_syn},
    }


def scaling(repeat: int) -> dict:
    """Newton walk against the LMI (6) SDP on random systems of growing ``N`` and ``n``."""
    out = {}
    for N in (1, 2, 4):
        for n in (2, 4, 6):
            rng = np.random.default_rng(1000 * N + n)
            A = [rng.normal(size=(n, n)) - 1.5 * np.eye(n) for _ in range(N)]
            B = [rng.normal(size=(n, 1)) for _ in range(N)]
            G = [rng.normal(size=(n, 2)) for _ in range(N)]
            C = [np.vstack([rng.normal(size=(2, n)), np.zeros((1, n))]) for _ in range(N)]
            D = [np.vstack([np.zeros((2, 1)), np.ones((1, 1))])] * N
            Q = rng.uniform(0.5, 2.0, size=(N, N)) if N > 1 else np.zeros((1, 1))
            np.fill_diagonal(Q, 0.0)
            np.fill_diagonal(Q, -Q.sum(axis=1))
            system = JumpSystem(A, B, G, C, D, Q)
            plants = [AugmentedPlant(*m[:5]) for m in system.modes]
            t_sdp, sdp = timed(lambda plants=plants, Q=Q, N=N: solve_lmi6(plants, Q=Q if N > 1 else None).gamma, repeat)
            t_walk, (_, frame) = timed(lambda system=system: _walk(system), repeat)
            g = level_up(frame.boundary * (1 + 1e-6))
            t_floor, _ = timed(lambda frame=frame, g=g: frame.solve(g, frame.nearest(g)), repeat)
            t_opt, _ = timed(lambda system=system: optimal_level(system), repeat)
            t_syn, _ = timed(lambda system=system: synthesize(system), repeat)
            out[f"N={N} n={n}"] = {
                "N": N,
                "n": n,
                "lmi6 sdp seconds": t_sdp,
                "newton walk seconds": t_walk,
                "riccati floor seconds": t_floor,
                "optimal_level seconds": t_opt,
                "synthesize seconds": t_syn,
                "newton / sdp": t_walk / t_sdp,
                "rel. difference": abs(frame.boundary - sdp) / sdp,
            }
    return out


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args(argv)
    params = default_parameters()
    plants = augmented_plants(params)
    table = {"repeat": args.repeat, "load_average_start": os.getloadavg(), "rows": {}}
    for mode, plant in zip(MODES, plants):
        table["rows"][f"SDH {mode}"] = row(JumpSystem.from_plants([plant], [[0.0]]), args.repeat, None)
        print(f"SDH {mode}: {table['rows'][f'SDH {mode}']['seconds']}", flush=True)
    system = jump_system(params, plants)
    table["rows"]["MJC"] = row(system, args.repeat, system.Q)
    print(f"MJC: {table['rows']['MJC']['seconds']}", flush=True)
    t_rc, rc = timed(lambda: optimal_level(system, common=True), args.repeat)
    table["rows"]["RC"] = {"gamma": {"optimal_level": [rc.gamma_lower, rc.gamma], "lmi6 sdp": rc.estimates["lmi6"]}, "seconds": {"optimal_level (SDP routes only)": t_rc}}
    table["scaling"] = scaling(args.repeat)
    table["load_average_end"] = os.getloadavg()
    print(f"wrote {write_table(OUT, table)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
