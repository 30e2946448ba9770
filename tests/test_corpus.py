"""A seeded sample of the random corpus (the full corpus is a benchmark: benchmarks/bench_corpus.py).

The sample is the first 30 corpus problems with ``N n <= 8`` (small enough to run in a few
seconds each). None may be wrong; a problem is solved (optimum bracketed to 1e-4, gains
designed and certified) or has a proof that no level in reach is achievable.
"""

import pytest

from replication.mjls.corpus import evaluate, random_system

SAMPLE = [s for s in range(400) if random_system(s).N * random_system(s).n <= 8][:30]


@pytest.fixture(scope="module")
def records():
    return [evaluate(seed) for seed in SAMPLE]


def test_the_sample_is_the_documented_one():
    assert len(SAMPLE) == 30 and SAMPLE[:5] == [1, 3, 6, 11, 14]


@pytest.mark.slow
def test_none_is_wrong_and_every_one_is_decided(records):
    outcomes = {r["seed"]: r["outcome"] for r in records}
    assert "wrong" not in outcomes.values()
    assert set(outcomes.values()) <= {"solved", "infeasible"}, {s: r.get("error") for s, r in zip(SAMPLE, records) if r["outcome"] == "failed"}
    assert sum(o == "solved" for o in outcomes.values()) >= 25


def test_every_bracket_is_within_its_tolerance(records):
    for r in records:
        if r["outcome"] == "solved":
            assert 0 < r["width"] <= 1e-4
            assert r["gamma_lower"] <= r["gains_level"] <= r["gamma"] * 1.01 * (1 + 1e-9)
