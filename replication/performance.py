"""The benchmark tables of ``benchmarks/results/`` as the book's Performance chapter shows them.

Each script of ``benchmarks/`` writes one JSON table. For each, this module
gives a short table (:func:`engine_table` and the others: a header and rows
of numbers) and one sentence of conclusion computed from the numbers
(:func:`engine_conclusion` and the others); the figures are in
:mod:`replication.benchmark_figures`. Nothing here measures anything: the tables are
read as the scripts wrote them.
"""

from __future__ import annotations

import json
import math
import statistics
import subprocess
from pathlib import Path

__all__ = [
    "BENCHMARKS",
    "load_tables",
    "measured_on",
    "engine_table",
    "engine_conclusion",
    "corpus_table",
    "corpus_conclusion",
    "montecarlo_table",
    "montecarlo_conclusion",
    "sweeps_table",
    "sweeps_conclusion",
    "stages_table",
    "stages_conclusion",
    "side_by_side_table",
    "side_by_side_conclusion",
    "FAMILY_WORDS",
    "validation_table",
    "validation_conclusion",
]

BENCHMARKS = ("engine", "corpus", "montecarlo", "sweeps", "stages", "validation")
"""The benchmark tables, by the stem of their file in ``benchmarks/results/`` (the script is ``bench_<stem>.py``)."""


def load_tables(folder) -> dict:
    """Every table of :data:`BENCHMARKS` in ``folder``, ``None`` for one that is missing.

    Parameters
    ----------
    folder : str or pathlib.Path
        The folder of the tables (``benchmarks/results``).

    Returns
    -------
    dict
        ``{stem: table or None}``, plus any further ``*.json`` of the folder under its stem.
    """
    folder = Path(folder)
    out = {name: None for name in BENCHMARKS}
    for path in sorted(folder.glob("*.json")):
        out[path.stem] = json.loads(path.read_text())
    return out


def measured_on(table: dict | None, path) -> str | None:
    """The date a table was measured: its ``measured`` field, else the date of the commit that last wrote the file.

    Parameters
    ----------
    table : dict or None
        The loaded table.
    path : str or pathlib.Path
        Its file (for the commit date when the table records no date).

    Returns
    -------
    str or None
        ``YYYY-MM-DD``; ``None`` if neither the table nor git tells (for example outside a clone).
    """
    if table and isinstance(table.get("measured"), str):
        return table["measured"][:10]
    path = Path(path)
    try:
        proc = subprocess.run(["git", "log", "-1", "--format=%cs", "--", path.name], cwd=path.parent, capture_output=True, text=True, timeout=10)
    except (OSError, subprocess.SubprocessError):
        return None
    return proc.stdout.strip() or None


def _ms(seconds: float) -> float:
    return 1e3 * seconds


# --------------------------------------------------------------------------------------------
# engine.json


def _route(seconds: dict, route: str):
    return next((v for k, v in seconds.items() if k.split(" (")[0] == route), None)


def engine_table(table: dict) -> tuple[list[str], list[list]]:
    """Per problem of the Note: the proven bracket, its width, and the milliseconds of each route.

    Parameters
    ----------
    table : dict
        The loaded table of ``benchmarks/bench_engine.py``.

    Returns
    -------
    (list of str, list of list)
        The header and the rows (numbers, ``None`` where a route was not run).
    """
    from .benchmark_figures import ENGINE_ROUTES

    header = ["problem", "gamma (proven upper)", "bracket width (rel.)"] + [f"{r} [ms]" for r in ENGINE_ROUTES]
    rows = []
    for name, row in table["rows"].items():
        lower, upper = row["gamma"]["optimal_level"]
        rows.append([name, upper, (upper - lower) / upper] + [None if (v := _route(row["seconds"], r)) is None else _ms(v) for r in ENGINE_ROUTES])
    return header, rows


def engine_conclusion(table: dict) -> str:
    """One sentence: what synthesis costs on the Note's problems, and how the Newton walk scales against the SDP.

    Parameters
    ----------
    table : dict
        The loaded table of ``benchmarks/bench_engine.py``.

    Returns
    -------
    str
        The sentence, ending in a full stop.
    """
    syn = [row["seconds"]["synthesize"] for row in table["rows"].values() if "synthesize" in row["seconds"]]
    scaling = table.get("scaling", {})
    ratios = {k: v["newton / sdp"] for k, v in scaling.items()}
    sentence = f"On the Note's problems a whole synthesis (the proven bracket, the gains and their certified level) takes {min(syn):.2f}-{max(syn):.2f} s"
    floor = [row["seconds"]["riccati floor"] for row in table["rows"].values() if "riccati floor" in row["seconds"]]
    if floor:
        sentence += f", against a Riccati floor (one warm-started Newton solve at the level) of {_ms(min(floor)):.1f}-{_ms(max(floor)):.1f} ms"
    if ratios:
        faster = [k for k, r in ratios.items() if r < 1]
        worst = max(v["rel. difference"] for v in scaling.values())
        by_modes: dict = {}
        for k, r in ratios.items():
            by_modes.setdefault(int(k.split()[0].split("=")[1]), []).append(r)
        trend = ", ".join(f"{statistics.median(v):.2f} at N = {N}" for N, v in sorted(by_modes.items()))
        sentence += (
            f"; on random systems the Newton walk takes {min(ratios.values()):.2f}-{max(ratios.values()):.2f} times the time of the LMI (6) SDP "
            f"(median {trend}: {'faster than the SDP in ' + str(len(faster)) + ' of ' + str(len(ratios)) + ' sizes' if faster else 'never faster than the SDP'}), "
            f"and the two agree within {worst:.1e} relative"
        )
    return sentence + "."


# --------------------------------------------------------------------------------------------
# corpus.json


def corpus_table(table: dict) -> tuple[list[str], list[list]]:
    """The corpus's summary: the count of each outcome, the widest bracket, the times.

    Parameters
    ----------
    table : dict
        The table of ``benchmarks/bench_corpus.py`` (``summary`` with ``counts``
        and ``seconds``; the other fields of the summary are shown when present).

    Returns
    -------
    (list of str, list of list)
        The header and the rows ``[measurement, value]``.
    """
    s = table["summary"]
    rows = [[f"problems {k}", v] for k, v in s["counts"].items()]
    rows += [[f"of which {claim}", v] for claim, v in s.get("infeasible_claims", {}).items()]
    for key, label in (("solved_fraction", "solved / (all - infeasible)"), ("widest_bracket", "widest proven bracket (rel.)"), ("widest_gains_bracket", "widest bracket of the gains' level (rel.)")):
        if s.get(key) is not None:
            rows.append([label, s[key]])
    if isinstance(s.get("lmi6"), dict):
        rows.append(["LMI (6) SDP outside the proven bracket", s["lmi6"].get("outside_the_proven_bracket")])
    sec = s["seconds"]
    for key in ("median", "max", "total"):
        if key in sec:
            rows.append([f"seconds per problem, {key}" if key != "total" else "seconds, total", sec[key]])
    return ["measurement", "value"], rows


def corpus_conclusion(table: dict) -> str:
    """One sentence: how many problems the engine solved, how many it got wrong, and the time per problem.

    Parameters
    ----------
    table : dict
        The loaded table of ``benchmarks/bench_corpus.py``.

    Returns
    -------
    str
        The sentence, ending in a full stop.
    """
    s = table["summary"]
    c = s["counts"]
    total = sum(c.values())
    sizes = s["seconds"]["median_by_size"]
    slowest = max(sizes, key=sizes.get) if sizes else None
    sentence = (
        f"Of {total} random jump systems the engine solved {c.get('solved', 0)} with both bounds proven to rtol, "
        + (f"bracketed {c['bracketed']} more between two proofs wider than rtol, " if c.get("bracketed") else "")
        + f"found {c.get('infeasible', 0)} infeasible, failed on {c.get('failed', 0)} and got {c.get('wrong', 0)} wrong"
    )
    if "median" in s["seconds"]:
        sentence += f"; the median problem took {s['seconds']['median']:.2f} s"
    if slowest is not None:
        sentence += f", the slowest size ({slowest}) {sizes[slowest]:.2f} s at the median"
    return sentence + "."


# --------------------------------------------------------------------------------------------
# montecarlo.json


def montecarlo_table(table: dict) -> tuple[list[str], list[list]]:
    """The two methods side by side: paths, seconds, milliseconds per path.

    Parameters
    ----------
    table : dict
        The loaded table of ``benchmarks/bench_montecarlo.py``.

    Returns
    -------
    (list of str, list of list)
        The header and the rows.
    """
    rows = [[m, table[m]["paths"], table[m]["seconds"], table[m]["ms_per_path"]] for m in ("vectorised", "solve_ivp")]
    return ["method", "paths", "seconds", "ms per path"], rows


def montecarlo_conclusion(table: dict) -> str:
    """One sentence: the speed-up per path against its target, and the agreement of the energies.

    Parameters
    ----------
    table : dict
        The loaded table of ``benchmarks/bench_montecarlo.py``.

    Returns
    -------
    str
        The sentence, ending in a full stop.
    """
    target = table.get("targets", {}).get("speedup_min")
    met = "" if target is None else f" ({'above' if table['speedup_per_path'] >= target else 'below'} the target of {target:g})"
    return (
        f"The vectorised Monte Carlo integrates a path in {table['vectorised']['ms_per_path']:.3g} ms, {table['speedup_per_path']:.0f} times faster than "
        f"solve_ivp{met}, and the energies of the paths both integrate agree within {table['max_relative_energy_difference']:.1e} relative."
    )


# --------------------------------------------------------------------------------------------
# sweeps.json


def sweeps_table(table: dict) -> tuple[list[str], list[list]]:
    """Per swept parameter: the LMIs' speed-ups (rebuilt over compiled, over structured) and the whole sweep's.

    Parameters
    ----------
    table : dict
        The loaded table of ``benchmarks/bench_sweeps.py``.

    Returns
    -------
    (list of str, list of list)
        The header and the rows.
    """
    header = ["parameter", "LMIs: rebuild / compiled", "LMIs: rebuild / structured", "whole sweep: rebuild / compiled", "certified"]
    rows = []
    for p, row in table["lmis_only"].items():
        whole = table.get("whole_sweep", {}).get(p, {})
        certified = all(whole.get("certified", {}).values()) if whole else None
        rows.append([p, row["ratio_rebuild_over_compiled"], row["ratio_rebuild_over_structured"], whole.get("ratio_rebuild_over_compiled"), certified])
    return header, rows


def sweeps_conclusion(table: dict) -> str:
    """One sentence: what compiling the LMIs buys, for the LMIs and for the whole sweep, and the fastest backend.

    Parameters
    ----------
    table : dict
        The loaded table of ``benchmarks/bench_sweeps.py``.

    Returns
    -------
    str
        The sentence, ending in a full stop.
    """
    lmis = [row["ratio_rebuild_over_compiled"] for row in table["lmis_only"].values()]
    whole = [row["ratio_rebuild_over_compiled"] for row in table.get("whole_sweep", {}).values()]
    gm = math.exp(statistics.fmean(math.log(r) for r in lmis))
    sentence = f"Compiling the LMIs once makes solving them {gm:.2f} times faster (geometric mean over the parameters)"
    if whole:
        gw = math.exp(statistics.fmean(math.log(r) for r in whole))
        share = statistics.median(table["lmis_only"][p]["seconds"]["rebuild"] / w["seconds"]["rebuild"] for p, w in table["whole_sweep"].items() if p in table["lmis_only"])
        sentence += f", but a whole certified sweep only {gw:.2f} times: the LMIs are {100 * share:.0f} % of a sweep's time (median), the rest is the other work of each point"
    backends = table.get("backends", {})
    warm = {k: v["seconds"] for k, v in backends.items() if k.endswith("(warm)")}
    if warm:
        best = min(warm, key=warm.get)
        seq = next((v for k, v in warm.items() if k.startswith("sequential")), None)
        same = all(v.get("identical_to_sequential") for v in backends.values())
        sentence += f"; warm, the fastest backend is {best.removesuffix(' (warm)')} at {warm[best]:.2f} s"
        if seq is not None:
            sentence += f" against {seq:.2f} s sequentially"
        sentence += ", with results identical to the sequential run" if same else ", but not every backend's results are identical to the sequential run"
    return sentence + "."


# --------------------------------------------------------------------------------------------
# stages.json


def stages_table(table: dict, after: dict | None = None) -> tuple[list[str], list[list]]:
    """Seconds per stage, in process and as ``replicate run`` wrote them (and in process afterwards, with ``after``).

    Parameters
    ----------
    table : dict
        The loaded table of ``benchmarks/bench_stages.py``.
    after : dict, optional
        A later table of the same script: its in-process stages as a last column.

    Returns
    -------
    (list of str, list of list)
        The header and the rows (``None`` where a stage was not timed), the totals last.
    """
    compute = table.get("compute: stages (s)", {})
    run = table.get("run: timings.json (s)") or {}
    later = None if after is None else after.get("compute: stages (s)", {})
    stages = list(compute) + [k for k in run if k not in compute] + ([k for k in later if k not in compute and k not in run] if later else [])
    header = ["stage", "in process [s]", "replicate run [s]"] + (["in process, after [s]"] if later is not None else [])
    rows = [[st, compute.get(st), run.get(st)] + ([later.get(st)] if later is not None else []) for st in stages]
    total = ["total", table.get("compute: total (s)"), table.get("run: wall time (s)")] + ([after.get("compute: total (s)")] if later is not None else [])
    return header, rows + [total]


def stages_conclusion(table: dict) -> str:
    """One sentence: the time of the computation, its largest stage, and the command's wall time.

    Parameters
    ----------
    table : dict
        The loaded table of ``benchmarks/bench_stages.py``.

    Returns
    -------
    str
        The sentence, ending in a full stop.
    """
    compute = table.get("compute: stages (s)", {})
    total = table.get("compute: total (s)") or sum(compute.values())
    largest = max(compute, key=compute.get)
    sentence = f"In process the computation takes {total:.1f} s, the largest stage being {largest} ({100 * compute[largest] / total:.0f} %)"
    if table.get("run: wall time (s)") is not None:
        sentence += f"; replicate run takes {table['run: wall time (s)']:.1f} s wall time, imports, second column and outputs included"
    return sentence + "."


def side_by_side_table(table: dict) -> tuple[list[str], list[list]]:
    """The runs of ``benchmarks/bench_side_by_side.py``: one row per version, its commit, runs and median.

    Parameters
    ----------
    table : dict
        The loaded ``side_by_side.json``.

    Returns
    -------
    header : list of str
    rows : list of list
        ``[version, commit (12 characters), wall times (s, in the order run), median (s)]``.
    """
    header = ["version", "commit", "wall times, in the order run (s)", "median (s)"]
    words = {"before": "when issue 16 was filed", "now": "now"}
    rows = [[words[k], table[k]["commit"][:12], ", ".join(f"{v:.2f}" for v in table[k]["wall (s)"]), table[k]["median (s)"]] for k in ("before", "now")]
    return header, rows


def side_by_side_conclusion(table: dict) -> str:
    """One sentence: the two versions' median wall times of ``replicate run`` and their ratio.

    Parameters
    ----------
    table : dict
        The loaded ``side_by_side.json``.

    Returns
    -------
    str
        The sentence, ending in a full stop.
    """
    before, now = table["before"], table["now"]
    ratio = table["ratio of the medians (now / before)"]
    runs = len(now["wall (s)"])
    return (
        f"Run alternately {runs} times each, replicate run took a median {before['median (s)']:.2f} s at commit {before['commit'][:7]} "
        f"(when issue 16 was filed) and {now['median (s)']:.2f} s at commit {now['commit'][:7]}: {100 * ratio:.0f} % of the time "
        f"(the issue's goal: at most 50 %)."
    )


# --------------------------------------------------------------------------------------------
# validation.json (benchmarks/bench_validation.py)


FAMILY_WORDS = {
    "carex": "CAREX collection, one mode",
    "carex-jump": "CAREX pairs of operating points",
    "corpus": "random corpus",
    "similarity": "corpus under power-of-two similarities",
    "stiff": "stiff and badly scaled modes",
    "special": "zero optimum, cross term, feedthrough",
}
"""The families of ``benchmarks/bench_validation.py`` in words (the book's table and figure)."""


def validation_table(table: dict) -> tuple[list[str], list[list]]:
    """Per family: the problems, the count of each outcome that occurs, the fraction within ``rtol``, the median and worst seconds.

    Parameters
    ----------
    table : dict
        The table of ``benchmarks/bench_validation.py`` (``summary`` per family with ``counts``,
        ``within_rtol_fraction`` and ``seconds``).

    Returns
    -------
    (list of str, list of list)
        The header and one row per family; an outcome that no family has gets no column.

    Example
    -------
    >>> s = {"carex": {"problems": 2, "counts": {"solved": 2}, "within_rtol_fraction": 1.0, "seconds": {"median": 0.5, "max": 0.7}}}
    >>> validation_table({"summary": s})
    (['family', 'problems', 'solved', 'within rtol (of finite optima)', 'median s', 'worst s'], [['CAREX collection, one mode', 2, 2, 1.0, 0.5, 0.7]])
    """
    outcomes = ("solved", "bracketed", "unjudged", "refused", "failed", "timeout", "wrong", "excluded", "not expressible")
    families = {fam: s for fam, s in table["summary"].items() if "counts" in s}
    seen = [o for o in outcomes if any(s["counts"].get(o, 0) for s in families.values())]
    rows = [
        [FAMILY_WORDS.get(fam, fam), s["problems"]] + [s["counts"].get(o, 0) for o in seen] + [s["within_rtol_fraction"], s["seconds"]["median"], s["seconds"]["max"]] for fam, s in families.items()
    ]
    return ["family", "problems", *seen, "within rtol (of finite optima)", "median s", "worst s"], rows


def validation_conclusion(table: dict) -> str:
    """One sentence: on the collection and on the corpus with its stiff family, how many within rtol, how many wrong, and the times.

    Parameters
    ----------
    table : dict
        The loaded table of ``benchmarks/bench_validation.py``.

    Returns
    -------
    str
        The sentence, ending in a full stop.
    """
    s = table["summary"]
    parts = []
    if "carex" in s:
        c = s["carex"]
        parts.append(
            f"on the CAREX collection the engine bracketed {c['within_rtol']} of {c['with_a_finite_optimum']} regular problems within rtol "
            f"({100 * c['within_rtol_under_2_minutes_fraction']:.1f} % in under 2 minutes each) and got {len(c['wrong'])} wrong"
        )
    corpus = s.get("corpus with its stiff family")
    if corpus:
        parts.append(
            f"on the corpus with its stiff family {100 * corpus['within_rtol_fraction']:.1f} % of {corpus['with_a_finite_optimum']} problems with a finite optimum "
            f"were within rtol, {corpus['wrong']} wrong, the median problem {corpus['seconds']['median']:.2f} s and the worst {corpus['seconds']['max']:.1f} s"
        )
    if not parts:
        return "No family was measured."
    text = "; ".join(parts)
    return text[0].upper() + text[1:] + "."
