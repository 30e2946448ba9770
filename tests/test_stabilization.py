"""Proofs that no state feedback stabilizes a jump system (replication.numerics.stabilization, .stability).

Each claim is checked against what the certificate rules out: gains that stabilize the system
(found by the regulator iteration and certified exactly by coupled Lyapunov inequalities), and
against the exact re-check after an exact change of coordinates.
"""

import numpy as np
import pytest

from replication.errors import InfeasibleError
from replication.mjls import JumpSystem, synthesize
from replication.mjls.corpus import CLAIMS, evaluate, infeasibility_claim, random_system
from replication.mjls.scaling import balanced
from replication.mjls.synthesis import stabilizability
from replication.numerics.exact import exact
from replication.numerics.newton import mean_square_abscissa, stabilizing_lqr
from replication.numerics.stability import common_obstruction, exact_generator, lyapunov_certificate
from replication.numerics.stabilization import Unstabilizable, in_coordinates, supports, unstabilizable, verify

A2 = [np.array([[2.0, 0.0], [2.0, 1.0]]), np.array([[2.0, 1.0], [0.0, 1.0]])]
B2 = [np.array([[1.0], [1.0]]), np.array([[0.0], [1.0]])]
Q2 = np.array([[-1.0, 1.0], [1.0, -1.0]])


def weighted(A, B, Q) -> JumpSystem:
    n, m = B[0].shape
    C = np.vstack([np.eye(n), np.zeros((m, n))])
    D = np.vstack([np.zeros((n, m)), np.eye(m)])
    return JumpSystem(A, B, [np.eye(n)] * len(A), [C] * len(A), [D] * len(A), Q)


def test_each_mode_controllable_yet_no_gains_stabilize_the_jump_system():
    system = weighted(A2, B2, Q2)
    assert stabilizability(system) is None  # no single-mode or common obstruction: only the jumps defeat the gains
    with pytest.raises(InfeasibleError, match="no mode-dependent linear state feedback makes the system mean-square stable") as info:
        synthesize(system)
    proof = info.value.proof
    assert isinstance(proof, Unstabilizable) and proof.support == (0, 1)
    assert verify(A2, B2, Q2, proof.Z)
    assert infeasibility_claim(info.value) == CLAIMS[0]


def test_a_forged_or_perturbed_certificate_is_rejected():
    Z = unstabilizable(A2, B2, Q2).Z
    assert verify(A2, B2, Q2, Z)
    assert not verify(A2, B2, Q2, [exact(-z.to_float()) for z in Z])  # not positive semidefinite
    assert not verify(A2, B2, Q2, [None, None])  # zero
    assert not verify(A2, B2, Q2, [exact(z.to_float() + 1e-9 * np.eye(2)) for z in Z])  # Z_i B_i != 0
    assert not verify(A2, B2, 0.01 * Q2, Z)  # at slow switching the modes' own gains stabilize: the same Z fails
    assert unstabilizable(A2, B2, 0.01 * Q2) is None


def test_the_certificate_carries_over_an_exact_change_of_coordinates():
    T = np.array([[1.0, 0.5], [0.0, 0.25]])  # x = T x_s; its inverse is exact in binary
    Ti = np.linalg.inv(T)
    As = [Ti @ a @ T for a in A2]
    Bs = [Ti @ b for b in B2]
    assert all(np.array_equal(T @ a @ Ti, a0) for a, a0 in zip(As, A2))  # exactly similar
    proof = unstabilizable(As, Bs, Q2)
    assert proof is not None and verify(As, Bs, Q2, proof.Z)
    assert verify(A2, B2, Q2, in_coordinates(proof, T).Z)
    assert not verify(A2, B2, Q2, proof.Z)


def test_a_certificate_lives_on_a_closed_set_of_modes_when_another_mode_is_stabilizable():
    A = [A2[0], A2[1], np.diag([1.0, 1.0])]
    B = [B2[0], B2[1], np.eye(2)]  # mode 3: fully actuated, absorbing, never entered from 1 and 2
    Q = np.array([[-1.0, 1.0, 0.0], [1.0, -1.0, 0.0], [0.0, 0.0, 0.0]])
    assert supports(Q, B) == [(0, 1)]  # mode 3's Z is zero (B_3 = I), and its own reachable set is itself
    proof = unstabilizable(A, B, Q)
    assert proof.support == (0, 1) and proof.Z[2] is None
    assert verify(A, B, Q, proof.Z)


def _random_pair(rng, n: int, N: int):
    A = [rng.normal(size=(n, n)) + 2.0 * np.eye(n) for _ in range(N)]  # unstable modes, one input: some not stabilizable
    B = [rng.normal(size=(n, 1))] * N if rng.random() < 0.5 else [rng.normal(size=(n, 1)) for _ in range(N)]  # a shared B: forced faces
    rates = rng.uniform(0.5, 10.0, size=(N, N))
    np.fill_diagonal(rates, 0.0)
    Q = np.round(rates * 2**20) / 2**20
    np.fill_diagonal(Q, -Q.sum(axis=1))
    return A, B, Q


def test_never_a_proof_against_gains_that_are_certified_stabilizing():
    """Seeded random systems: the regulator gains, where they are certified mean-square stabilizing
    by exact Lyapunov inequalities, and the Farkas certificate are never both found; where the
    certificate is found, none of the regulator's or many random gains stabilizes in numpy."""
    rng = np.random.default_rng(20261225)
    proven = stabilized = 0
    for _ in range(60):
        n, N = int(rng.integers(2, 4)), int(rng.integers(2, 4))
        A, B, Q = _random_pair(rng, n, N)
        proof = unstabilizable(A, B, Q)
        R, P = [np.eye(1)] * N, [np.eye(n)] * N
        lqr = stabilizing_lqr(A, B, R, P, Q)
        if lqr.X is not None:
            F = [a - b @ b.T @ x for a, b, x in zip(A, B, lqr.X)]
            if lyapunov_certificate(F, [exact(f) for f in F], exact_generator(Q)):
                stabilized += 1
                assert proof is None
        if proof is not None:
            proven += 1
            assert lqr.X is None
            for _ in range(200):
                K = [rng.normal(scale=10.0 ** rng.uniform(-1, 2), size=(1, n)) for _ in range(N)]
                assert mean_square_abscissa([a + b @ k for a, b, k in zip(A, B, K)], Q) > 0
    assert proven >= 3 and stabilized >= 10, (proven, stabilized)


def test_an_uncontrollable_part_unstable_in_every_mode_is_proven_exactly():
    A = [np.diag([0.5, -1.0]), np.diag([0.5, 2.0])]
    B = [np.array([[0.0], [1.0]])] * 2
    Q = np.array([[-9.0, 9.0], [9.0, -9.0]])
    system = weighted(A, B, Q)
    assert verify(A, B, Q, unstabilizable(A, B, Q).Z)  # the Farkas certificate on its faces says the same
    found = stabilizability(system)
    assert found is not None and found.mode is None and found.eigenvalues == [[0.5], [0.5]]
    with pytest.raises(InfeasibleError, match="no state feedback makes the system mean-square stable.*no mode's input reaches"):
        synthesize(system)
    # the same part stable in one mode and the chain fast enough: stabilizable, no claim
    assert common_obstruction([np.diag([0.5, -1.0]), np.diag([-2.0, 2.0])], B, Q) is None


@pytest.mark.parametrize("seed", [238, 268])
def test_corpus_problems_that_no_gains_stabilize(seed):
    record = evaluate(seed)
    assert record["outcome"] == "infeasible" and record["claim"] == CLAIMS[0], record
    system = random_system(seed)
    proof = unstabilizable([m.A for m in system.modes], [m.B for m in system.modes], system.Q)
    assert verify([m.A for m in system.modes], [m.B for m in system.modes], system.Q, proof.Z)


def test_the_certificate_of_a_badly_scaled_system_is_stated_for_the_system_as_given():
    T = np.diag([2.0**12, 2.0**-12])  # x = T x_s: exact in binary, and balanced away by synthesize
    Ti = np.diag([2.0**-12, 2.0**12])
    A = [Ti @ a @ T for a in A2]
    B = [Ti @ b for b in B2]
    assert balanced(weighted(A, B, Q2))[1] is not None  # the proof is found on the balanced system, then mapped back
    with pytest.raises(InfeasibleError, match="mean-square stable") as info:
        synthesize(weighted(A, B, Q2))
    assert verify(A, B, Q2, info.value.proof.Z)
