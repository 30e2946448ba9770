"""Sec. III numerics: LMI (6), the central gain of LMI (5), Riccati cross-checks, norms.

Property-based tests run on random small systems.
"""

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from replication.augmentation import AugmentedPlant
from replication.deterministic import closed_loop_norm, frequency_sweep_norm, hinf_norm
from replication.errors import InfeasibleError
from replication.riccati import hinf_riccati, riccati_gain, sdh_riccati_gamma
from replication.stochastic import stochastic_level
from replication.theorem import brl4_matrix, closed_loop, solve_lmi6


def random_plant(seed: int, n: int = 3) -> AugmentedPlant:
    rng = np.random.default_rng(seed)
    A = rng.normal(size=(n, n)) - 1.5 * np.eye(n)
    B = rng.normal(size=(n, 1))
    G = rng.normal(size=(n, 2))
    L = np.vstack([rng.normal(size=(1, n)), np.zeros((1, n))])
    D = np.array([[0.0], [rng.uniform(0.5, 2.0)]])
    return AugmentedPlant(A, B, G, L, D)


SETTINGS = settings(max_examples=25, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow])


@SETTINGS
@given(st.integers(0, 10_000))
def test_lmi_gamma_equals_riccati_gamma(seed):
    plant = random_plant(seed)
    lmi = solve_lmi6([plant]).gamma
    ric = sdh_riccati_gamma(plant)
    assert lmi == pytest.approx(ric, rel=1e-4)


@SETTINGS
@given(st.integers(0, 10_000))
def test_norm_equals_frequency_sweep(seed):
    plant = random_plant(seed)
    level = 1.05 * sdh_riccati_gamma(plant)
    X = hinf_riccati(plant.A, plant.G, plant.L.T @ plant.L, level, B=plant.B, R=plant.D.T @ plant.D)
    K = riccati_gain(plant, X)
    norm = closed_loop_norm(plant, K)
    assert norm.stable
    assert norm.value == pytest.approx(frequency_sweep_norm(closed_loop(plant, K))[0], rel=1e-6)
    assert norm.value <= level * (1 + 1e-9)


def test_central_gain_solves_eq4_for_the_mjc_solution(plants, params):
    Q = params.Q_matrix
    opt = solve_lmi6(plants, Q=Q)
    sol = solve_lmi6(plants, Q=Q, gamma=1.01 * opt.gamma)
    assert max(sol.lmi_max_eig) < 0 and max(sol.brl_max_eig) < 0 and sol.S_min_eig > 0
    X = [np.linalg.inv(S) for S in sol.S]
    for i in range(2):
        M = brl4_matrix(plants[i], sol.K[i], X[i], [(Q[i, 1 - i], X[1 - i])], sol.gamma, Q[i, i])
        scale = np.abs(M).max()
        assert np.max(np.linalg.eigvalsh(M)) < 1e-9 * scale


def test_infeasible_gamma_is_an_error(plants):
    with pytest.raises(InfeasibleError):
        solve_lmi6([plants[0]], gamma=15.0)


def test_sdh_optimum_by_two_methods(plants):
    for plant, expected in zip(plants, (21.3843, 13.3664)):
        lmi, ric = solve_lmi6([plant]).gamma, sdh_riccati_gamma(plant)
        assert lmi == pytest.approx(ric, rel=1e-4)
        assert ric == pytest.approx(expected, rel=1e-5)


def test_the_theorem_optimum_lies_in_the_proven_bracket(plants, params):
    from replication.mjls import JumpSystem, optimal_level

    opt = solve_lmi6(plants, Q=params.Q_matrix).gamma
    bracket = optimal_level(JumpSystem.from_plants(plants, params.Q_matrix), lmi6=False)
    assert bracket.gamma_lower <= opt <= bracket.gamma * (1 + 1e-5)


def test_stochastic_level_of_identical_modes_is_the_norm():
    # identical modes: the jump is invisible, so the Markov-jump level of one gain is its H-infinity norm
    from replication.mjls import JumpSystem

    plant = random_plant(7)
    sol = solve_lmi6([plant], gamma=1.1 * solve_lmi6([plant]).gamma)
    system = JumpSystem.from_plants([plant, plant], [[-1.0, 1.0], [1.0, -1.0]])
    level = stochastic_level(system, [sol.K[0], sol.K[0]])
    assert level.lower <= closed_loop_norm(plant, sol.K[0]).value <= level.value


def test_unstable_closed_loop_has_infinite_norm(plants):
    assert hinf_norm(closed_loop(plants[0], np.zeros(4))).value == float("inf")


def test_missing_solver_is_one_clear_error(plants, monkeypatch):
    import cvxpy as cp

    from replication.errors import SolverFailure

    monkeypatch.setattr(cp, "installed_solvers", lambda: ["ECOS"])
    with pytest.raises(SolverFailure, match="none of the solvers CLARABEL, SCS is installed"):
        solve_lmi6([plants[0]])


def test_infeasible_gamma_names_the_parameter(plants):
    with pytest.raises(InfeasibleError, match="^gamma: 15 is below the optimal level 21.38"):
        solve_lmi6([plants[0]], gamma=15.0)


def test_bartels_stewart_is_scipys_lyapunov_solver_to_the_last_bit():
    """Newton's one-mode Lyapunov solve (``numerics.newton.bartels_stewart``) against scipy's own, bit for bit."""
    import warnings

    from scipy.linalg import solve_continuous_lyapunov

    from replication.numerics.exact import exact, positive_definite
    from replication.numerics.newton import bartels_stewart

    rng = np.random.default_rng(80_000)
    for t in range(300):
        n = int(rng.integers(1, 25))
        a = rng.standard_normal((n, n)) * 10.0 ** float(rng.integers(-6, 7))
        if t % 3 == 0:
            a = a.T  # a transposed view, as coupled_lyapunov passes it
        if t % 7 == 0:
            a[0, :] = 0.0  # a zero eigenvalue: scipy warns, the result is still compared
        q = rng.standard_normal((n, n))
        q = q + q.T
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            expected = solve_continuous_lyapunov(a, q)
        assert np.array_equal(bartels_stewart(a, q), expected, equal_nan=True)
    a = -np.eye(3) + np.triu(np.ones((3, 3)), 1)
    x = bartels_stewart(a, -np.eye(3))  # a stable a and a negative right-hand side: X > 0
    assert positive_definite(exact((x + x.T) / 2))


def test_the_coupled_lyapunov_operator_follows_its_rate_matrix():
    """``coupled_lyapunov`` uses ``kron(Q^T, I)`` formed once per ``Q`` (``markov.mean_square_stability_matrix``):
    a changed ``Q`` (same shape) must change the solution, and each solves its equations."""
    from replication.numerics.newton import coupled_lyapunov

    rng = np.random.default_rng(81_000)
    n = 3
    F = [rng.standard_normal((n, n)) - 3 * np.eye(n) for _ in range(2)]
    rhs = [-np.eye(n), -2 * np.eye(n)]
    for q in (1.0, 5.0, 1.0):
        Q = np.array([[-q, q], [2.0, -2.0]])
        X = coupled_lyapunov(F, Q, rhs)
        for i in range(2):
            residual = F[i].T @ X[i] + X[i] @ F[i] + sum(Q[i, j] * X[j] for j in range(2)) - rhs[i]
            assert np.abs(residual).max() <= 1e-12 * max(1.0, np.abs(X[i]).max())
    assert not np.allclose(coupled_lyapunov(F, np.array([[-1.0, 1.0], [2.0, -2.0]]), rhs)[0], coupled_lyapunov(F, np.array([[-5.0, 5.0], [2.0, -2.0]]), rhs)[0])


def test_the_second_moment_generator_is_its_kronecker_formula_bit_for_bit():
    """``markov.mean_square_stability_matrix`` (one batched construction, the coupling cached per ``Q``) is
    ``blkdiag(kron(I, A_i) + kron(A_i, I)) + kron(Q^T, I)`` formed term by term, to the last bit (its transpose
    is the coupled Lyapunov operator that ``coupled_lyapunov`` solves)."""
    from scipy.linalg import block_diag

    from replication.markov import mean_square_stability_matrix

    for seed in range(60):
        rng = np.random.default_rng(82_000 + seed)
        N, n = 1 + seed % 4, 1 + seed % 5
        A = [rng.standard_normal((n, n)) * 10.0 ** rng.uniform(-3, 3) for _ in range(N)]
        Q = rng.random((N, N)) * 10.0 ** rng.uniform(-3, 3)
        np.fill_diagonal(Q, 0.0)
        np.fill_diagonal(Q, -Q.sum(axis=1))
        formula = block_diag(*[np.kron(np.eye(n), a) + np.kron(a, np.eye(n)) for a in A]) + np.kron(Q.T, np.eye(n * n))
        assert np.array_equal(mean_square_stability_matrix(A, Q), formula)


def test_the_coupled_residual_is_each_modes_riccati_residual():
    """``coupled_residual`` (stacked) against the equations written mode by mode."""
    from replication.numerics.newton import coupled_residual

    rng = np.random.default_rng(83_000)
    N, n = 3, 4
    A, S, P, X = ([rng.standard_normal((n, n)) for _ in range(N)] for _ in range(4))
    S, P, X = ([(m + m.T) / 2 for m in ms] for ms in (S, P, X))
    Q = rng.random((N, N))
    np.fill_diagonal(Q, 0.0)
    np.fill_diagonal(Q, -Q.sum(axis=1))
    res, rel = coupled_residual(A, S, P, Q, X)
    scale = 0.0
    for i in range(N):
        expected = A[i].T @ X[i] + X[i] @ A[i] + sum(Q[i, j] * X[j] for j in range(N)) + P[i] + X[i] @ S[i] @ X[i]
        assert np.allclose(res[i], expected, rtol=1e-13, atol=1e-13)
        scale = max(scale, np.abs(A[i].T @ X[i]).max(), np.abs(P[i]).max(), np.abs(X[i] @ S[i] @ X[i]).max())
    assert rel == pytest.approx(max(np.abs(r).max() for r in res) / scale, rel=1e-15)


def test_the_regulator_iteration_gives_up_on_a_plateau():
    """Corpus seed 122 (four modes, not stabilizable): the Lyapunov-type iteration's mean-square abscissa settles
    at a positive value; it gives up once it has stopped falling (``SWEEP_PROGRESS``), well before its 200 sweeps,
    and claims nothing (the (Y, W) LMIs decide: tests/test_corpus.py)."""
    from replication.mjls.corpus import random_system
    from replication.numerics.newton import SWEEP_PROGRESS, stabilizing_lqr

    system = random_system(122)
    modes, _ = system.normalized()
    r = stabilizing_lqr([m.A for m in modes], [m.B for m in modes], [m.D.T @ m.D for m in modes], [m.C.T @ m.C for m in modes], system.Q)
    assert r.X is None and "stopped falling" in r.reason
    assert SWEEP_PROGRESS[1] <= r.steps < 200


def test_a_warm_start_below_the_level_fails_in_a_few_steps():
    """``x' = -x + w``, ``z = x``: level 1. From the solution at 1.001, Newton's method converges at 1.0005 and,
    below the level (0.9999, no real solution), stops within four steps (``WARM_RESIDUAL``: it had nine)."""
    from replication.numerics.newton import newton

    A, P, Q = [np.array([[-1.0]])], [np.eye(1)], np.zeros((1, 1))
    start = newton(A, [np.eye(1) / 1.001**2], P, Q, [np.zeros((1, 1))])
    assert start.X is not None and abs(start.X[0][0, 0] - (1 - np.sqrt(1 - 1 / 1.001**2)) * 1.001**2) < 1e-9
    above = newton(A, [np.eye(1) / 1.0005**2], P, Q, start.X)
    assert above.X is not None
    below = newton(A, [np.eye(1) / 0.9999**2], P, Q, start.X)
    assert below.X is None and below.steps <= 4


@pytest.mark.parametrize("seed", [3, 11, 122])
def test_the_two_forms_of_the_farkas_sdp_have_one_optimum_and_checkable_candidates(seed):
    """farkas_dual posed directly and through its Lagrange dual (FARKAS_FORMS): the same optimum t, by strong
    duality, to the solver's accuracy; at a level far below the optimum both candidates pass the exact check."""
    from replication.mjls.corpus import random_system
    from replication.numerics.candidates import FARKAS_FORMS, farkas_dual
    from replication.numerics.certificates import lower_proof, mode_dependent

    system = random_system(seed)
    raw = [(m.A, m.B, m.G, m.C, m.D) for m in system.modes]
    family = mode_dependent(system.Q)
    scale = max(np.linalg.norm(m.G, 2) * np.linalg.norm(m.C, 2) for m in system.modes)
    for g in (1e-3 * scale, 1e-1 * scale):
        found = {form: farkas_dual(raw, family, g, None, form) for form in FARKAS_FORMS}
        (Za, ta), (Zb, tb) = found.values()
        assert abs(ta - tb) <= 1e-6 * max(1.0, abs(ta))
        if g == 1e-3 * scale:
            assert ta > 0 and all(lower_proof(raw, family, g, Z, form) is not None for form, (Z, _) in found.items())


def test_farkas_dual_names_an_unknown_form():
    from replication.numerics.candidates import farkas_dual
    from replication.numerics.certificates import mode_dependent

    mode = (np.array([[-1.0]]), np.array([[0.0]]), np.array([[1.0]]), np.array([[1.0], [0.0]]), np.array([[0.0], [1.0]]))
    with pytest.raises(ValueError, match="form"):
        farkas_dual([mode], mode_dependent(np.zeros((1, 1))), 0.5, None, "primal")
