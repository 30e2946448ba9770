"""A seeded sample of the random corpus (the full corpus is a benchmark: benchmarks/bench_corpus.py), and its stiff family.

The sample is the first 30 corpus problems with ``N n <= 8`` (small enough to run in a few
seconds each). None may be wrong; a problem is solved (optimum bracketed to 1e-4, gains
designed and certified) or has a proof that no level in reach is achievable.
"""

import warnings

import numpy as np
import pytest

from replication.mjls import optimal_level
from replication.mjls.corpus import STIFF_KINDS, evaluate, feedthrough_problem, random_system, similarity, similarity_system, special_problems, stiff_modes, stiff_system
from replication.mjls.scaling import balanced
from replication.mjls.system import RateCorrection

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


# The stiff and badly scaled family, and the special weightings (replication.mjls.corpus): the truths they carry.


@pytest.mark.parametrize("seed", range(8))
def test_the_similarity_is_exact_so_the_optimum_is_the_untransformed_one(seed):
    """T is a permuted diagonal of powers of two: undoing it gives the untransformed problem bit for bit."""
    base, scaled = similarity_system(seed)
    t = similarity(seed, base.n)
    assert t.min() == 2.0**-20 and t.max() == 2.0**20 and np.array_equal(np.log2(t), np.round(np.log2(t)))
    for i in range(base.N):
        assert np.array_equal(scaled.A[i] * t[:, None] / t[None, :], base.A[i])
        assert np.array_equal(scaled.B[i] * t[:, None], base.B[i]) and np.array_equal(scaled.G[i] * t[:, None], base.G[i])
        assert np.array_equal(scaled.C[i] / t[None, :], base.C[i]) and np.array_equal(scaled.D[i], base.D[i])
    assert np.array_equal(scaled.Q, base.Q)


@pytest.mark.parametrize("seed", range(8))
def test_a_system_and_its_similarity_balance_to_the_same_matrices_bit_for_bit(seed):
    """The engine's canonical balancing (replication.mjls.scaling): the same computation, so the same bracket, in any units."""
    base, scaled = similarity_system(seed)
    b, Tb = balanced(base)
    s, Ts = balanced(scaled)
    for name in ("A", "B", "G", "C", "D", "F"):
        assert all(np.array_equal(x, y) for x, y in zip(getattr(b, name), getattr(s, name))), name
    t = similarity(seed, base.n)
    diag = [np.ones(base.n) if T is None else np.diag(T) for T in (Tb, Ts)]
    assert np.array_equal(diag[1] * t, diag[0])  # x = t x_s = t T_s x_b = T_b x_b


def test_the_corpus_rates_sum_to_zero_exactly():
    """The rates are multiples of 2^-40: no row needs the exact correction of its diagonal (no RateCorrection warning)."""
    with warnings.catch_warnings():
        warnings.simplefilter("error", RateCorrection)
        systems = [random_system(s) for s in range(300)] + [stiff_system(s) for s in range(30)]
    assert all(np.all(S.Q.sum(axis=1) == 0) for S in systems)


def test_the_stiff_family_is_stiff_and_a_pure_function_of_its_seed():
    kinds = []
    for seed in range(6):
        modes, Q, kind = stiff_modes(seed)
        again = stiff_modes(seed)
        assert all(np.array_equal(a, b) for m1, m2 in zip(modes, again[0]) for a, b in zip(m1, m2))
        kinds.append(kind)
        for A, *_ in modes:
            re = np.sort(np.linalg.eigvals(A).real)
            assert re[-1] > 0 and (re[re < 0].min() / re[re < 0].max()) > 1 and re[-1] <= 0.1 * (1 + 1e-6)
        if kind == "identical modes":
            assert all(m is modes[0] for m in modes) and np.allclose(Q.sum(axis=1), 0) and Q.shape[0] >= 2
        if kind == "decoupled modes":
            assert not np.any(Q) and len(modes) == 2
        assert stiff_system(seed).N == len(modes)
    assert kinds == list(STIFF_KINDS) * 2


def test_the_special_weightings_are_what_they_say():
    (zname, zero, ztruth), (cname, cross, ctruth), (c0name, cross0, c0truth) = special_problems()
    A, B, G, C, D = zero.modes[0][:5]
    K = -np.eye(zero.n)  # u = -x
    assert ztruth == (0.0, 0.0) and not np.any(C + D @ K) and np.linalg.eigvals(A + B @ K).real.max() < 0
    for system in (cross, cross0):
        A, B, G, C, D = system.modes[0][:5]
        M = np.linalg.solve(D.T @ D, D.T @ C)
        assert np.abs(C - D @ M).max() < 1e-12 * np.abs(C).max()  # all the weighting in the cross term
    A, B, G, C, D = cross0.modes[0][:5]
    M = np.linalg.solve(D.T @ D, D.T @ C)
    assert c0truth == (0.0, 0.0) and np.linalg.eigvals(A - B @ M).real.max() < 0  # u = -M x: z = 0, stable
    A, B, G, C, D = cross.modes[0][:5]
    assert ctruth is None and np.linalg.eigvals(A - B @ M).real.max() > 0  # a positive optimum (the reference's)
    f = feedthrough_problem(0)
    assert not np.any(f["D"].T @ f["F"]) and abs(np.linalg.norm(f["F"], 2) - 0.5) < 1e-12


@pytest.mark.parametrize("index", [0, 2])
def test_a_zero_optimum_is_a_result(index):
    name, system, truth = special_problems()[index]
    assert truth == (0.0, 0.0)
    o = optimal_level(system, lmi6=False)
    assert o.gamma_lower == 0.0 and o.gamma == 0.0, name


@pytest.mark.slow
@pytest.mark.parametrize("seed", [1, 28])
def test_stiff_problems_are_bracketed_to_rtol_around_the_reference(seed):
    """Two stiff problems whose bracket once stopped short (a lower proof skipped at every level where
    Newton's method had converged, a solution that does not make the level achievable): bracketed to
    1e-4, around the optimum of the independent Riccati bisection (replication.validation.reference)."""
    from replication.mjls import WideBracketWarning, synthesize
    from replication.validation.reference import optimum

    modes, _, kind = stiff_modes(seed)
    with warnings.catch_warnings():
        warnings.simplefilter("error", WideBracketWarning)
        s = synthesize(stiff_system(seed))
    assert s.gamma / s.gamma_lower - 1 <= 1e-4
    truths = [optimum(*m[:5]) for m in (modes[:1] if kind != "decoupled modes" else modes)]
    assert all(t.status == "regular" for t in truths)
    low, high = max(t.lower for t in truths), max(t.upper for t in truths)
    assert s.gamma_lower <= high and low <= s.gamma
