"""The benchmark tables as the Performance chapter shows them: figures, short tables, conclusions."""

import json
import shutil
from pathlib import Path

import matplotlib
import pytest
from matplotlib.figure import Figure

from replication import benchmark_figures as figures
from replication import performance

matplotlib.use("Agg")

RESULTS = Path(__file__).resolve().parent.parent / "benchmarks" / "results"
PRESENT = [name for name in performance.BENCHMARKS if (RESULTS / f"{name}.json").is_file()]


def corpus_table() -> dict:
    """A corpus table of the documented structure (``benchmarks/bench_corpus.py``), small and made up."""
    records = [
        {"seed": 0, "N": 1, "n": 2, "m": 1, "q": 1, "outcome": "solved", "seconds": 0.2},
        {"seed": 1, "N": 1, "n": 2, "m": 1, "q": 2, "outcome": "solved", "seconds": 0.4},
        {"seed": 2, "N": 2, "n": 4, "m": 2, "q": 1, "outcome": "infeasible", "seconds": 1.5},
        {"seed": 3, "N": 3, "n": 6, "m": 1, "q": 3, "outcome": "failed", "seconds": 6.0},
    ]
    return {
        "summary": {
            "counts": {"solved": 2, "infeasible": 1, "failed": 1, "wrong": 0},
            "seconds": {"median": 0.95, "max": 6.0, "total": 8.1, "median_by_size": {"N=1 n=2": 0.3, "N=2 n=4": 1.5, "N=3 n=6": 6.0}},
        },
        "records": records,
    }


@pytest.fixture(scope="module")
def tables():
    return performance.load_tables(RESULTS)


@pytest.mark.parametrize("name", PRESENT)
def test_every_benchmark_table_gives_a_figure_a_table_and_a_sentence(tables, name):
    rc = dict(matplotlib.rcParams)
    fig = getattr(figures, f"{name}_figure")(tables[name])
    assert isinstance(fig, Figure) and fig.axes
    assert dict(matplotlib.rcParams) == rc, "the style is a context, not a global change"
    header, rows = getattr(performance, f"{name}_table")(tables[name])
    assert rows and all(len(r) == len(header) for r in rows)
    sentence = getattr(performance, f"{name}_conclusion")(tables[name])
    assert sentence.endswith(".") and any(ch.isdigit() for ch in sentence)


def test_the_corpus_figure_takes_the_documented_structure():
    table = corpus_table()
    fig = figures.corpus_figure(table)
    outcomes, times = fig.axes
    assert [p.get_height() for p in outcomes.patches] == [2, 1, 1, 0]
    assert sum(len(c.get_offsets()) for c in times.collections) == len(table["records"])
    sentence = performance.corpus_conclusion(table)
    assert "Of 4 random jump systems the engine solved 2" in sentence and "got 0 wrong" in sentence
    assert "N=3 n=6" in sentence


def test_a_missing_table_is_none_and_a_new_one_is_loaded(tmp_path):
    shutil.copy(RESULTS / "montecarlo.json", tmp_path / "montecarlo.json")
    (tmp_path / "stages_before.json").write_text(json.dumps({"compute: stages (s)": {"a": 1.0}}))
    loaded = performance.load_tables(tmp_path)
    assert loaded["corpus"] is None and loaded["engine"] is None
    assert loaded["montecarlo"]["speedup_per_path"] > 1
    assert loaded["stages_before"] == {"compute: stages (s)": {"a": 1.0}}
    assert performance.measured_on({"measured": "2026-01-02T10:00"}, tmp_path / "x.json") == "2026-01-02"


def test_conclusions_follow_the_numbers():
    mc = {
        "vectorised": {"paths": 100, "seconds": 0.01, "ms_per_path": 0.1},
        "solve_ivp": {"paths": 2, "seconds": 0.2, "ms_per_path": 100.0},
        "speedup_per_path": 1000.0,
        "targets": {"speedup_min": 2000.0},
        "max_relative_energy_difference": 1e-9,
    }
    assert "1000 times faster" in performance.montecarlo_conclusion(mc) and "below the target of 2000" in performance.montecarlo_conclusion(mc)
    engine = {
        "rows": {"P": {"gamma": {"optimal_level": [1.0, 1.0001]}, "seconds": {"synthesize": 0.5}}},
        "scaling": {"N=1 n=2": {"newton / sdp": 2.0, "rel. difference": 1e-7}, "N=2 n=2": {"newton / sdp": 3.0, "rel. difference": 1e-6}},
    }
    assert "never faster than the SDP" in performance.engine_conclusion(engine)
    engine["scaling"]["N=2 n=2"]["newton / sdp"] = 0.5
    assert "faster than the SDP in 1 of 2 sizes" in performance.engine_conclusion(engine)
    before = {"compute: stages (s)": {"a": 1.0, "b": 3.0}, "compute: total (s)": 4.0}
    after = {"compute: stages (s)": {"a": 0.5, "b": 1.0}, "compute: total (s)": 1.5}
    header, rows = performance.stages_table(before, after)
    assert header[-1].startswith("in process, after") and rows[-1] == ["total", 4.0, None, 1.5]
    assert "the largest stage being b (75 %)" in performance.stages_conclusion(before)
    assert len(figures.stages_figure(before, after).axes[0].patches) == 4


def test_the_side_by_side_runs_give_a_table_and_a_sentence():
    """``benchmarks/bench_side_by_side.py``'s table (made up here; the committed one too, if present)."""
    made_up = {
        "before": {"commit": "25a1948" + "0" * 33, "wall (s)": [12.0, 11.0, 13.0], "median (s)": 12.0},
        "now": {"commit": "abcdef1" + "0" * 33, "wall (s)": [5.0, 6.5, 5.5], "median (s)": 5.5},
        "ratio of the medians (now / before)": 0.458,
    }
    committed = RESULTS / "side_by_side.json"
    for table in [made_up] + ([json.loads(committed.read_text())] if committed.is_file() else []):
        header, rows = performance.side_by_side_table(table)
        assert [r[0] for r in rows] == ["when issue 16 was filed", "now"] and all(len(r) == len(header) for r in rows)
        sentence = performance.side_by_side_conclusion(table)
        assert sentence.endswith(".") and f"{100 * table['ratio of the medians (now / before)']:.0f} %" in sentence
    assert "12.00 s at commit 25a1948" in performance.side_by_side_conclusion(made_up)
