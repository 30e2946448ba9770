"""Exact reductions (replication.mjls.reduction): identical modes, and modes that never jump, held to independent truths.

* identical modes: the optimum against the scipy Riccati bisection of the one mode
  (``replication.validation.reference``), and the reduction's two halves checked by the exact
  checkers on the jump system itself (the mode's certificate repeated in every mode; a one-mode
  Farkas certificate lifted by the stationary distribution);
* ``Q = 0``: the optimum against the largest of the modes' references;
* the level of one gain on identical modes, and of gains on modes that never jump, against SLICOT's
  ``ab13dd`` (python-control's ``linfnorm``) of each mode's closed loop.
"""

import warnings

import control
import numpy as np
import pytest

from replication.mjls import JumpSystem, WideBracketWarning, attenuation_level, reduction, synthesize
from replication.numerics import certificates as cert
from replication.numerics.candidates import farkas_candidate
from replication.validation import reference

RTOL = 1e-4


def mode(seed: int):
    """A random one-mode problem with an unstable ``A`` (a positive optimum), ``z = [C x; u]``."""
    rng = np.random.default_rng(60_000 + seed)
    n, m, q = 3, 1, 2
    A = rng.normal(size=(n, n))
    A += (0.3 - np.linalg.eigvals(A).real.max()) * np.eye(n)  # abscissa 0.3
    C = np.vstack([rng.normal(size=(2, n)), np.zeros((m, n))])
    D = np.vstack([np.zeros((2, m)), np.eye(m)])
    return A, rng.normal(size=(n, m)), rng.normal(size=(n, q)), C, D


def truth(m):
    ref = reference.optimum(*m)
    assert ref.status == "regular", ref
    return ref.lower * (1 - reference.ACCURACY), ref.upper * (1 + reference.ACCURACY)


Q3 = [[-3.0, 2.0, 1.0], [0.5, -0.5, 0.0], [4.0, 1.0, -5.0]]


def identical(seed: int, Q=Q3) -> JumpSystem:
    m = mode(seed)
    N = len(Q)
    return JumpSystem(*[[M] * N for M in m], Q)


def holds(lower, upper, interval):
    return lower <= interval[1] and upper >= interval[0]


@pytest.mark.parametrize("seed", range(3))
def test_identical_modes_have_the_optimum_of_the_one_mode_reference(seed):
    system = identical(seed)
    s = synthesize(system)
    assert s.lower_proof.proof.startswith(reduction.IDENTICAL_MODES) and s.upper_proof.proof.startswith(reduction.IDENTICAL_MODES)
    assert holds(s.gamma_lower, s.gamma, truth(mode(seed)))
    assert s.width <= RTOL
    assert len(s.gains) == 3 and all(np.array_equal(k, s.gains[0]) for k in s.gains)
    assert s.gains_level.lower >= s.gamma_lower and s.gains_level.value <= s.gamma_design


def test_the_mode_certificate_repeated_in_every_mode_passes_the_jump_check_exactly():
    system = identical(0)
    one = reduction.mode_system(system, 0)
    s = synthesize(one)
    K, X = s.upper_proof.gains[0], s.upper_proof.X[0]  # original coordinates
    assert cert.upper_proof(one.modes, None, [K], [X], s.gamma, "the mode's") is not None
    proof = cert.upper_proof(system.modes, system.Q, [K] * 3, [X] * 3, s.gamma, "repeated")
    assert proof is not None  # Eq. (4) of every mode, coupled by Q, checked in rationals
    # and the jump check is not vacuous: below the level the same certificate fails
    assert cert.upper_proof(system.modes, system.Q, [K] * 3, [X] * 3, s.gamma_lower * 0.9, "repeated") is None


def _reduced_coordinates(full: np.ndarray, basis) -> np.ndarray:
    """A full dual variable in the coordinates of the null-space basis the jump family uses (``Z = N Z~ N^T``)."""
    N = basis.to_float()
    P = np.linalg.pinv(N)
    return P @ full @ P.T


def test_a_one_mode_farkas_certificate_lifted_by_the_stationary_distribution_passes_the_jump_check_exactly():
    system = identical(1)
    one = reduction.mode_system(system, 0)
    g = truth(mode(1))[0] * 0.99
    fam1 = cert.mode_dependent(one.Q)
    Zt = farkas_candidate(one.modes, fam1, g)
    assert Zt is not None and cert.lower_proof(one.modes, fam1, g, Zt, "one mode") is not None
    N1 = cert.w_free_basis(cert.exact_modes(one.modes)[0], 0).to_float()
    lifted = reduction.lift_farkas(N1 @ Zt[0] @ N1.T, system)
    fam = cert.mode_dependent(system.Q)
    data = cert.exact_modes(system.modes)
    Z = [_reduced_coordinates(z, cert.w_free_basis(data[i], len(fam.couplings[i]))) for i, z in enumerate(lifted)]
    proof = cert.lower_proof(system.modes, fam, g, Z, "lifted")
    assert proof is not None  # M_Y,i = pi_i M_Y > 0 and c > 0 in rationals: the jump LMIs are infeasible at g
    assert np.allclose(reduction.stationary(system.Q) @ np.asarray(system.Q), 0.0, atol=1e-12)


def test_modes_that_never_jump_have_the_largest_of_their_optima():
    modes = [mode(3), mode(4)]
    system = JumpSystem(*[[m[k] for m in modes] for k in range(5)], np.zeros((2, 2)))
    s = synthesize(system)
    t = [truth(m) for m in modes]
    assert holds(s.gamma_lower, s.gamma, (max(a for a, _ in t), max(b for _, b in t)))
    assert s.width <= RTOL and s.lower_proof.proof.startswith(reduction.NO_JUMPS)
    assert not np.array_equal(s.gains[0], s.gains[1])
    assert s.gains_level.lower >= s.gamma_lower and s.gains_level.value <= s.gamma_design


def hinf(A, G, C):
    return float(control.linfnorm(control.ss(A, G, C, np.zeros((C.shape[0], G.shape[1]))))[0])


def test_one_gain_on_identical_modes_has_the_norm_of_the_time_invariant_loop():
    system = identical(2)
    A, B, G, C, D = mode(2)
    K = synthesize(reduction.mode_system(system, 0)).gains[0]
    lev = attenuation_level(system, K)
    norm = hinf(A + B @ K, G, C + D @ K)
    assert lev.lower <= norm * (1 + 1e-8) and lev.value >= norm * (1 - 1e-8) and lev.width <= RTOL
    assert lev.upper_proof.proof.startswith(reduction.IDENTICAL_MODES)


def test_gains_on_modes_that_never_jump_have_the_largest_of_the_modes_norms_and_an_unstable_mode_is_proven():
    modes = [mode(5), mode(6)]
    system = JumpSystem(*[[m[k] for m in modes] for k in range(5)], np.zeros((2, 2)))
    K = [synthesize(reduction.mode_system(system, i)).gains[0] for i in range(2)]
    lev = attenuation_level(system, K)
    norm = max(hinf(A + B @ k, G, C + D @ k) for (A, B, G, C, D), k in zip(modes, K))
    assert lev.lower <= norm * (1 + 1e-8) and lev.value >= norm * (1 - 1e-8) and lev.width <= RTOL
    unstable = attenuation_level(system, [K[0], np.zeros_like(K[1])])  # mode 2's A has abscissa 0.3
    assert not unstable.mean_square_stable and "mode 2" in unstable.instability and unstable.value == float("inf")


def test_no_reduction_where_its_hypothesis_fails_exactly():
    system = identical(0)
    A = [np.array(a) for a in system.A]
    A[1] = A[1] + np.diag([0.0, 0.0, 1e-15 * abs(A[1][2, 2]) + 1e-300])  # one bit of one entry
    other = JumpSystem(A, list(system.B), list(system.G), list(system.C), list(system.D), system.Q)
    assert reduction.parts(other) is None
    assert reduction.parts(system, [np.zeros((1, 3)), np.ones((1, 3)), np.zeros((1, 3))]) is None  # gains differ
    assert reduction.parts(reduction.mode_system(system, 0)) is None  # one mode: nothing to reduce
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", WideBracketWarning)
        s = synthesize(other)  # the general route
    assert not s.lower_proof.proof.startswith(reduction.IDENTICAL_MODES)
