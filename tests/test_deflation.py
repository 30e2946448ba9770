"""Lower proofs where no rational Farkas certificate exists (replication.numerics.deflation), held to independent truths.

* a performance output wholly in the cross term (``z = D (M x + u)``, the helicopter-type weighting):
  the optimum against the scipy Riccati bisection of ``replication.validation.reference``;
* one frequency of the closed loop: against SLICOT's ``ab13dd`` (python-control's ``linfnorm``).
"""

import warnings

import control
import numpy as np
import pytest

from replication.mjls import JumpSystem, WideBracketWarning, attenuation_level, corpus, optimal_level, synthesize
from replication.numerics import certificates as cert
from replication.numerics import deflation as d
from replication.validation import reference

RTOL = 1e-4


def cross_term_problem(seed: int):
    """A random one-mode problem ``z = D (M x + u)`` whose ``A - B M`` has stable and unstable eigenvalues."""
    rng = np.random.default_rng(50_000 + seed)
    n, m = 3 + seed % 2, 2
    while True:
        A, B, M = rng.normal(size=(n, n)), rng.normal(size=(n, m)), rng.normal(size=(m, n))
        lam = np.linalg.eigvals(A - B @ M).real
        if lam.max() > 0.1 and lam.min() < -0.1 and np.abs(lam).min() > 0.05:
            break
    D = np.vstack([np.diag([1.0, 0.5]), np.zeros((1, m))])
    return A, B, rng.normal(size=(n, 1)), D @ M, D


def truth(mode):
    ref = reference.optimum(*mode)
    assert ref.status in ("regular", "non-monotone"), ref  # as bench_validation takes it
    return ref.lower * (1 - reference.ACCURACY), ref.upper * (1 + reference.ACCURACY)


SEEDS = range(8)


@pytest.fixture(scope="module")
def cross_term_results():
    out = {}
    for seed in SEEDS:
        mode = cross_term_problem(seed)
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always", WideBracketWarning)
            s = synthesize(JumpSystem(*mode, [[0.0]]))
        out[seed] = (mode, s, [w for w in caught if issubclass(w.category, WideBracketWarning)])
    return out


@pytest.mark.parametrize("seed", SEEDS)
def test_a_cross_term_only_optimum_is_bracketed_around_the_independent_reference(cross_term_results, seed):
    mode, s, wide = cross_term_results[seed]
    assert d.cross_term_only(mode)
    lo, hi = truth(mode)
    assert lo <= d.antistable_level(mode) <= hi  # the closed form is the reference's optimum
    assert s.gamma_lower <= hi and s.gamma >= lo  # the proven bracket holds the truth
    assert s.lower_proof.proof == d.ANTISTABLE_PROOF
    assert bool(wide) == (s.gamma / s.gamma_lower - 1 > RTOL)  # a wider bracket is returned with its warning
    assert s.gains_level.lower >= s.gamma_lower and s.gains_level.value <= 1.02 * s.gamma  # the designed gains, certified both ways


def test_most_cross_term_only_optima_are_narrowed_to_rtol(cross_term_results):
    """The upper proofs reach about 5e-5 above the optimum: the optimum is not attained, the gains grow like 1 / (gamma / gamma* - 1)."""
    widths = {seed: s.gamma / s.gamma_lower - 1 for seed, (_, s, _) in cross_term_results.items()}
    assert sum(w <= RTOL for w in widths.values()) >= len(SEEDS) - 2, widths
    assert max(widths.values()) < 1e-3, widths


@pytest.mark.parametrize("seed", range(6))
def test_no_projected_proof_is_found_above_the_optimum_nor_an_upper_one_below(seed):
    mode = cross_term_problem(seed)
    lo, hi = truth(mode)
    assert d.antistable_lower_proof(mode, hi * (1 + 1e-6)) is None
    assert d.antistable_lower_proof(mode, lo * (1 - 1e-6)) is not None
    for K, X in d.antistable_gains(mode, lo * (1 - 1e-6)):
        assert cert.upper_proof([mode], None, [K], [X], lo * (1 - 1e-6), "test") is None


def test_the_special_cross_term_problem_of_the_corpus_is_solved():
    name, system, _ = corpus.special_problems()[1]
    assert name == "cross term only"
    lo, hi = truth(system.modes[0][:5])
    o = optimal_level(system)
    assert o.gamma_lower <= hi and o.gamma >= lo and o.gamma / o.gamma_lower - 1 <= RTOL


def test_common_on_one_mode_is_the_same_problem():
    mode = cross_term_problem(0)
    a, b = optimal_level(JumpSystem(*mode, [[0.0]])), optimal_level(JumpSystem(*mode, [[0.0]]), common=True)
    assert (a.gamma_lower, a.gamma) == (b.gamma_lower, b.gamma)


@pytest.mark.parametrize("seed", range(5))
def test_a_frequency_proves_the_h_infinity_norm_from_below(seed):
    rng = np.random.default_rng(60_000 + seed)
    n = 3 + seed
    A = rng.normal(size=(n, n))
    A -= (np.linalg.eigvals(A).real.max() + 0.3) * np.eye(n)
    B, G, C, D = rng.normal(size=(n, 1)), rng.normal(size=(n, 2)), rng.normal(size=(2, n)), np.array([[0.0], [1.0]])
    mode, K = (A, B, G, C, D), np.zeros((1, n))
    norm, _ = control.linfnorm(control.ss(A, G, C, np.zeros((2, 2))), tol=1e-12)
    proven = [w for w in d.peak_frequencies(A, G, C, None, norm * (1 - 1e-6)) if d.frequency_lower_proof(mode, K, norm * (1 - 1e-6), w) is not None]
    assert proven, "a frequency near the peak proves a level just below the norm"
    assert all(d.frequency_lower_proof(mode, K, norm * (1 + 1e-9), w) is None for w in d.peak_frequencies(A, G, C, None, norm))
    level = attenuation_level(JumpSystem(*mode, [[0.0]]), K)
    assert level.lower <= norm * (1 + 1e-9) and level.value >= norm * (1 - 1e-9)
