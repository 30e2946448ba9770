"""Each SDP against the Riccati bisection of the same gamma: SDH per wing state, and MJC.

For each problem, at the printed parameters:

* the SDP: :func:`replication.theorem.solve_lmi6` (built and compiled at every call), and the
  same optimum by :class:`replication.sweeps.CompiledLMI6` (compiled once, re-solved; its
  one-off build timed separately);
* the Riccati route: :func:`replication.riccati.sdh_riccati_gamma` (Hamiltonian/ARE bisection)
  for SDH; :func:`replication.riccati.coupled_riccati_gamma` (bisection on the coupled-ARE
  iteration) for MJC, at ``rtol`` 1e-6 and 1e-9; and the two-call bracket of the sweeps'
  certificate (solvable at ``gamma (1 + 1e-4)``, not at ``gamma (1 - 1e-4)``).

Times are medians of ``--repeat`` runs (the slow coupled bisections run once). RC has no
Riccati counterpart (a common Lyapunov matrix): it is not in the table. Other work shares
the two cores: the load average is recorded.

Usage: ``python benchmarks/bench_sdp_vs_riccati.py [--repeat N]``; writes ``benchmarks/results/sdp_vs_riccati.json``.
"""

from __future__ import annotations

import argparse
import os
import statistics
import time

from _results import RESULTS, write_table  # the sibling module (the script's folder is on sys.path)

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")

from replication.augmentation import augmented_plants  # noqa: E402
from replication.parameters import MODES, default_parameters  # noqa: E402
from replication.riccati import coupled_riccati, coupled_riccati_gamma, sdh_riccati_gamma  # noqa: E402
from replication.sweeps import GAMMA_RTOL, CompiledLMI6  # noqa: E402
from replication.theorem import solve_lmi6  # noqa: E402

OUT = RESULTS / "sdp_vs_riccati.json"


def timed(fn, repeat: int):
    """``(median seconds, last value)`` of ``repeat`` calls."""
    times, value = [], None
    for _ in range(repeat):
        start = time.perf_counter()
        value = fn()
        times.append(time.perf_counter() - start)
    return statistics.median(times), value


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5)
    args = parser.parse_args(argv)
    params = default_parameters()
    plants = augmented_plants(params)
    Q = params.Q_effective
    table = {"repeat": args.repeat, "load_average_start": os.getloadavg(), "rows": {}}
    for mode, plant in zip(MODES, plants):
        start = time.perf_counter()
        compiled = CompiledLMI6.for_plants([plant], what=f"SDH {mode}")
        build = time.perf_counter() - start
        t_sdp, sdp = timed(lambda plant=plant: solve_lmi6([plant]).gamma, args.repeat)
        t_cmp, cmp_ = timed(lambda plant=plant, compiled=compiled: compiled.solve([plant]).gamma, args.repeat)
        t_ric, ric = timed(lambda plant=plant: sdh_riccati_gamma(plant), args.repeat)
        t_ric6, ric6 = timed(lambda plant=plant: sdh_riccati_gamma(plant, rtol=1e-6), args.repeat)
        table["rows"][f"SDH {mode}"] = {
            "gamma": {"sdp solve_lmi6": sdp, "sdp compiled": cmp_, "riccati bisection rtol 1e-9": ric, "riccati bisection rtol 1e-6": ric6},
            "seconds": {"sdp solve_lmi6": t_sdp, "sdp compiled (re-solve)": t_cmp, "sdp compiled (one-off build)": build, "riccati bisection rtol 1e-9": t_ric, "riccati bisection rtol 1e-6": t_ric6},
            "rel_diff_sdp_vs_riccati": abs(sdp - ric) / ric,
            "ratio_sdp_over_riccati_1e-9": t_sdp / t_ric,
            "ratio_compiled_over_riccati_1e-9": t_cmp / t_ric,
        }
        print(f"SDH {mode:6s}: SDP {t_sdp * 1e3:7.1f} ms (compiled {t_cmp * 1e3:6.1f} ms), Riccati bisection {t_ric * 1e3:7.1f} ms (1e-6: {t_ric6 * 1e3:6.1f} ms)", flush=True)
        print(f"            gamma {sdp:.8g} (SDP) vs {ric:.8g} (Riccati)", flush=True)
    start = time.perf_counter()
    compiled = CompiledLMI6.for_plants(plants, coupled=True, what="MJC")
    build = time.perf_counter() - start
    t_sdp, sdp = timed(lambda: solve_lmi6(plants, Q=Q).gamma, args.repeat)
    t_cmp, cmp_ = timed(lambda: compiled.solve(plants, Q).gamma, args.repeat)
    t_br, bracket = timed(lambda: (coupled_riccati(plants, Q, sdp * (1 + GAMMA_RTOL)) is not None, coupled_riccati(plants, Q, sdp * (1 - GAMMA_RTOL)) is not None), args.repeat)
    t_c6, c6 = timed(lambda: coupled_riccati_gamma(plants, Q, rtol=1e-6), 1)
    t_c9, c9 = timed(lambda: coupled_riccati_gamma(plants, Q, rtol=1e-9), 1)
    table["rows"]["MJC"] = {
        "gamma": {"sdp solve_lmi6": sdp, "sdp compiled": cmp_, "coupled riccati bisection rtol 1e-6": c6, "coupled riccati bisection rtol 1e-9": c9},
        "seconds": {
            "sdp solve_lmi6": t_sdp,
            "sdp compiled (re-solve)": t_cmp,
            "sdp compiled (one-off build)": build,
            "coupled riccati bracket (two calls, +-1e-4)": t_br,
            "coupled riccati bisection rtol 1e-6": t_c6,
            "coupled riccati bisection rtol 1e-9": t_c9,
        },
        "bracket_solvable_above_not_below": bool(bracket[0] and not bracket[1]),
        "rel_diff_sdp_vs_riccati": abs(sdp - c9) / c9,
        "ratio_riccati_1e-9_over_sdp": t_c9 / t_sdp,
        "ratio_riccati_1e-6_over_sdp": t_c6 / t_sdp,
        "ratio_bracket_over_sdp": t_br / t_sdp,
    }
    print(f"MJC       : SDP {t_sdp * 1e3:7.1f} ms (compiled {t_cmp * 1e3:6.1f} ms), coupled Riccati bisection {t_c9:6.2f} s (1e-6: {t_c6:.2f} s), bracket {t_br * 1e3:6.1f} ms", flush=True)
    print(f"            gamma {sdp:.8g} (SDP) vs {c9:.8g} (coupled Riccati)", flush=True)
    table["load_average_end"] = os.getloadavg()
    write_table(OUT, table)
    print(f"wrote {OUT}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
