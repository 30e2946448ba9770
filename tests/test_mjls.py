"""The Markov-jump toolkit (replication.mjls) against what nobody here wrote, exact identities and proofs.

* python-control's ``hinfsyn`` (SLICOT) for one mode: state feedback is the limit of output feedback
  with ``y = x + eps v``, whose optimum decreases to the state-feedback one as ``eps -> 0``;
* identities: identical modes give the one-mode optimum for every ``Q``; one gain in every mode of
  identical modes gives its H-infinity norm; designed gains never beat the proven lower bound;
* the proofs themselves: a certificate that is tampered with fails its exact check.
"""

import control
import flint
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from replication.deterministic import hinf_norm
from replication.mjls import ConfigError, InfeasibleError, JumpSystem, attenuation_level, optimal_level, synthesize
from replication.mjls.analysis import _general_level
from replication.mjls.synthesis import _mode_dependent_route
from replication.numerics import certificates as cert
from replication.numerics.exact import exact, positive_definite
from replication.numerics.newton import coupled_lyapunov, newton
from replication.theorem import closed_loop

SETTINGS = settings(max_examples=6, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow])


def random_modes(seed: int, N: int = 1, n: int = 3, m: int = 1, q: int = 2):
    """Per-mode ``(A, B, G, C, D)`` of a random, open-loop stable-ish plant with ``D^T C = 0``."""
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(N):
        A = rng.normal(size=(n, n)) - 1.0 * np.eye(n)
        C = np.vstack([rng.normal(size=(2, n)), np.zeros((m, n))])
        D = np.vstack([np.zeros((2, m)), rng.uniform(0.5, 2.0) * np.eye(m)])
        out.append((A, rng.normal(size=(n, m)), rng.normal(size=(n, q)), C, D))
    return out


def output_feedback_plant(mode, eps: float) -> control.StateSpace:
    """The generalised plant of output feedback with ``y = x + eps v``: inputs ``[w, v, u]``, outputs ``[z, y]``."""
    A, B, G, C, D = mode
    n, q, m, p = A.shape[0], G.shape[1], B.shape[1], C.shape[0]
    return control.ss(
        A,
        np.hstack([G, np.zeros((n, n)), B]),
        np.vstack([C, np.eye(n)]),
        np.block([[np.zeros((p, q + n)), D], [np.zeros((n, q)), eps * np.eye(n), np.zeros((n, m))]]),
    )


def state_feedback_by_hinfsyn(mode, eps: float) -> float:
    """The optimum of output feedback with ``y = x + eps v`` by python-control's ``hinfsyn``."""
    n, m = mode[0].shape[0], mode[1].shape[1]
    return float(control.hinfsyn(output_feedback_plant(mode, eps), n, m)[2])


def state_feedback_by_sb10ad(mode, eps: float) -> float:
    """The same by SLICOT's ``sb10ad`` (the routine behind ``hinfsyn``), gamma by bisection from 1e3.

    ``control.hinfsyn`` starts sb10ad's gamma iteration at 1e100 with its default options; on random
    plants that iteration was measured to hang, or to return a wrong level (2.975 for seed 0, whose
    optimum sb10ad's bisection and this package both put at 2.8069).
    """
    from slycot import sb10ad

    P = output_feedback_plant(mode, eps)
    n, m = mode[0].shape[0], mode[1].shape[1]
    return float(sb10ad(P.nstates, P.ninputs, P.noutputs, m, n, 1e3, P.A, P.B, P.C, P.D, job=1, gtol=1e-8)[0])


@pytest.mark.parametrize("mode_index", [0, 1])
def test_note_wing_states_against_hinfsyn(plants, mode_index):
    mode = plants[mode_index]
    opt = optimal_level(JumpSystem.from_plants([mode], [[0.0]]), lmi6=False)
    gams = [state_feedback_by_hinfsyn(mode, eps) for eps in (1e-2, 1e-3, 1e-4)]
    assert gams[0] >= gams[1] >= gams[2] >= opt.gamma_lower  # no output feedback beats the proven bound
    assert gams[2] <= opt.gamma * (1 + 1e-4)  # and the limit meets the certified optimum


def test_random_plants_against_slicot():
    """SLICOT's level is achieved by its controller, so it never falls below the proven lower bound;
    where its bisection converges it meets the certified optimum (measured: 7 of 8 here; seed 6 stops
    at 3.906, twice the optimum 1.655 that an explicit gain achieves, exactly certified)."""
    tight = 0
    for seed in range(8):
        mode = random_modes(seed)[0]
        opt = optimal_level(JumpSystem(*mode, [[0.0]]), lmi6=False)
        gam = state_feedback_by_sb10ad(mode, 1e-4)
        assert opt.gamma_lower <= gam
        tight += gam <= opt.gamma * (1 + 1e-3)
    assert tight >= 7


@pytest.mark.parametrize("Q", [[[-1.0, 1.0], [0.01, -0.01]], [[-5.0, 5.0], [2.0, -2.0]], [[-0.1, 0.05, 0.05], [1.0, -2.0, 1.0], [0.0, 3.0, -3.0]]])
def test_identical_modes_give_the_one_mode_optimum(Q):
    mode = random_modes(11, m=2)[0]
    N = len(Q)
    one = optimal_level(JumpSystem(*mode, [[0.0]]), lmi6=False)
    system = JumpSystem(*[[M] * N for M in mode], Q)
    many = optimal_level(system, lmi6=False)
    assert (many.gamma_lower, many.gamma) == (one.gamma_lower, one.gamma)  # the engine reduces exactly (replication.mjls.reduction)
    general, _, _ = _mode_dependent_route(system, 1e-4, False, False)  # the coupled LMIs themselves, not reduced
    assert general.lower.level <= one.gamma and one.gamma_lower <= general.upper.level  # the two brackets overlap


def test_one_gain_in_every_mode_gives_its_hinf_norm():
    mode = random_modes(5)[0]
    s = synthesize(JumpSystem(*mode, [[0.0]]), factor=1.2)
    K = s.gains[0]
    norm = hinf_norm(closed_loop(mode, K)).value
    jump = JumpSystem(*[[M] * 3 for M in mode], [[-2.0, 1.0, 1.0], [0.5, -0.5, 0.0], [0.0, 4.0, -4.0]])
    lev = attenuation_level(jump, K)
    assert lev.lower <= norm <= lev.value
    general = _general_level(jump, jump.gains(K), 1e-4, False)  # the coupled bounded real lemma itself, not reduced
    assert general.lower <= norm <= general.value


@pytest.mark.slow
@SETTINGS
@given(st.integers(0, 10_000))
def test_designed_gains_never_beat_the_proven_bound(seed):
    modes = random_modes(seed, N=2, m=2)
    system = JumpSystem(*zip(*modes), [[-1.0, 1.0], [0.3, -0.3]])
    s = synthesize(system, lmi6=False)
    assert s.gamma / s.gamma_lower - 1 <= 1e-4
    assert s.gamma_lower <= s.gains_level.value <= s.gamma_design
    assert s.gains_level.lower <= s.gains_level.value <= s.gains_level.lower * (1 + 1e-4)
    quadratic = optimal_level(system, common=True, lmi6=False)
    assert s.gamma_lower <= quadratic.gamma  # one S and one gain cannot do better than mode-dependent gains


def test_rounded_gains_are_evaluated_like_any_others(plants, params):
    from replication.design import jump_system

    system = jump_system(params, plants)
    s = synthesize(system)
    rounded = [np.array([float(f"{v:.10g}") for v in np.ravel(k)]) for k in s.gains]
    lev = attenuation_level(system, rounded)
    assert lev.value / lev.lower - 1 <= 1e-4
    assert lev.value == pytest.approx(s.gains_level.value, rel=1e-6)


def test_the_notes_mjc_bracket(plants, params):
    from replication.design import jump_system

    s = synthesize(jump_system(params, plants), lmi6=True)
    assert 23.189 < s.gamma_lower < s.gamma < 23.191
    assert isinstance(s.estimates["lmi6"], float) and s.estimates["lmi6"] == pytest.approx(s.gamma, rel=1e-4)
    assert "exact rational arithmetic" in s.proofs["upper"] and "Farkas" in s.proofs["lower"]


def test_given_level_designs_there_or_proves_infeasibility(plants):
    system = JumpSystem.from_plants([plants[0]], [[0.0]])
    s = synthesize(system, gamma=25.0)
    assert s.gamma_design == 25.0 and s.gains_level.value <= 25.0
    with pytest.raises(InfeasibleError, match="^gamma: 15 is not achievable") as info:
        synthesize(system, gamma=15.0)
    assert info.value.proof.level > 15.0


def test_cross_term_is_removed_not_rejected():
    A, B, G, C, D = random_modes(3, m=1)[0]
    rng = np.random.default_rng(0)
    C = C + np.vstack([np.zeros((2, 3)), rng.normal(size=(1, 3))])  # D^T C != 0
    s = synthesize(JumpSystem(A, B, G, C, D, [[0.0]]))
    assert s.gamma_lower <= s.gains_level.value <= s.gamma_design
    # the same problem by the explicit change of variables u = v - F x
    F = np.linalg.solve(D.T @ D, D.T @ C)
    t = optimal_level(JumpSystem(A - B @ F, B, G, C - D @ F, D, [[0.0]]), lmi6=False)
    assert s.gamma_lower <= t.gamma and t.gamma_lower <= s.gamma


def test_unstabilizable_mode_is_one_clear_error():
    A = np.diag([1.0, -1.0])
    B = np.array([[0.0], [1.0]])  # the unstable state is not controllable
    with pytest.raises(InfeasibleError, match=r"no linear state feedback makes the system mean-square stable.*mode 1 the eigenvalue\(s\) 1\+0j .*not controllable.*exact") as info:
        synthesize(JumpSystem(A, B, np.eye(2), np.vstack([np.eye(2), np.zeros((1, 2))]), np.array([[0.0], [0.0], [1.0]]), [[0.0]]))
    assert info.value.proof.mode == 0


def test_unstable_gains_have_an_infinite_level(plants):
    system = JumpSystem.from_plants(plants, [[-1.0, 1.0], [0.01, -0.01]])
    lev = attenuation_level(system, [np.zeros((1, 4))] * 2)
    assert not lev.mean_square_stable and lev.value == lev.lower == float("inf")
    assert "Routh-Hurwitz" in lev.proofs["lower"]  # an exact proof, not a floating-point eigenvalue


# --------------------------------------------------------------------------------------------
# the proofs: tampering is caught by the exact checks


def _mjc_optimum(plants):
    system = JumpSystem.from_plants(plants, [[-1.0, 1.0], [0.01, -0.01]])
    return system, optimal_level(system, lmi6=False)


def test_a_tampered_upper_certificate_fails(plants):
    system, opt = _mjc_optimum(plants)
    up = opt.upper_proof
    assert cert.upper_proof(system.modes, system.Q, up.gains, [up.T.T @ x @ up.T for x in up.X], up.level, "again", up.T) is not None
    below = opt.gamma_lower
    assert cert.upper_proof(system.modes, system.Q, up.gains, [up.T.T @ x @ up.T for x in up.X], below, "below", up.T) is None
    worse = [k * 1.5 for k in up.gains]
    assert cert.upper_proof(system.modes, system.Q, worse, [up.T.T @ x @ up.T for x in up.X], up.level, "other gains", up.T) is None


def test_a_farkas_certificate_does_not_prove_an_achievable_level(plants):
    from replication.numerics.candidates import farkas_candidate

    system, opt = _mjc_optimum(plants)
    family = cert.mode_dependent(system.Q)
    T = opt.lower_proof.T
    Z = farkas_candidate(system.modes, family, opt.gamma_lower, T)
    assert cert.lower_proof(system.modes, family, opt.gamma_lower, Z, "again", T) is not None
    # the same certificate cannot prove a level above the optimum: c turns negative exactly
    assert cert.lower_proof(system.modes, family, opt.gamma * 1.01, Z, "above", T) is None


def test_exact_positive_definiteness_is_exact():
    tiny = np.array([[1.0, 0.0], [0.0, 1e-300]])
    assert positive_definite(exact(tiny))
    assert not positive_definite(exact(np.array([[1.0, 1.0], [1.0, 1.0 - 2.0**-52]])))  # det < 0 by one ulp
    assert positive_definite(exact(np.array([[1.0, 1.0], [1.0, 1.0 + 2.0**-52]])))


# --------------------------------------------------------------------------------------------
# Newton's method


def test_coupled_lyapunov_solves_its_equations():
    rng = np.random.default_rng(1)
    F = [rng.normal(size=(3, 3)) - 3 * np.eye(3) for _ in range(3)]
    Q = np.array([[-1.0, 0.5, 0.5], [0.2, -0.2, 0.0], [1.0, 1.0, -2.0]])
    rhs = [np.eye(3), np.diag([1.0, 2.0, 3.0]), -np.eye(3)]
    X = coupled_lyapunov(F, Q, rhs)
    for i in range(3):
        assert np.allclose(F[i].T @ X[i] + X[i] @ F[i] + sum(Q[i, j] * X[j] for j in range(3)), rhs[i], atol=1e-12)


def test_newton_matches_scipy_on_one_mode():
    from scipy.linalg import solve_continuous_are

    A, B, G, C, D = random_modes(2)[0]
    R = D.T @ D
    X_are = solve_continuous_are(A, B, C.T @ C, R)
    r = newton([A], [-B @ np.linalg.solve(R, B.T)], [C.T @ C], np.zeros((1, 1)), [X_are * 1.3])
    assert r.X is not None and np.allclose(r.X[0], X_are, rtol=1e-9, atol=1e-12)


# --------------------------------------------------------------------------------------------
# the API's own errors


@pytest.mark.parametrize(
    "change, match",
    [
        ({"A": [[1.0, 2.0]]}, "^A: must be square"),
        ({"B": np.ones((3, 1))}, "^B: mode 1 has shape"),
        ({"G": [[np.nan], [1.0]]}, "^G: mode 1 has a non-finite entry"),
        ({"Q": [[-1.0, 2.0], [0.0, 0.0]]}, "^Q: row 1 sums to 1"),
        ({"Q": [[1.0, -1.0], [0.0, 0.0]]}, "^Q: the rate q_12 = -1 is negative"),
        ({"D": np.zeros((2, 1))}, "^D: R_1 = D_1\\^T D_1 is singular.*add a control weight"),
        ({"F": np.ones((3, 1))}, "^F: mode 1 has shape"),
        ({"Q": "0"}, "^Q: must be"),
        ({"A": "abc"}, "^A: expected"),
    ],
)
def test_bad_systems_name_the_argument(change, match):
    args = {"A": -np.eye(2), "B": [[0.0], [1.0]], "G": [[1.0], [0.0]], "C": [[1.0, 0.0], [0.0, 0.0]], "D": [[0.0], [1.0]], "Q": [[0.0]]}
    args.update(change)
    with pytest.raises(ConfigError, match=match):
        JumpSystem(**args)


@pytest.mark.parametrize(
    "kwargs, match",
    [({"gamma": -1.0}, "^gamma: must be a positive"), ({"gamma": float("nan")}, "^gamma: must be a positive"), ({"factor": 0.5}, "^factor: must be at least 1"), ({"rtol": 0.0}, "^rtol")],
)
def test_bad_synthesis_arguments_name_the_argument(kwargs, match):
    system = JumpSystem(-np.eye(2), [[0.0], [1.0]], [[1.0], [0.0]], [[1.0, 0.0], [0.0, 0.0]], [[0.0], [1.0]], [[0.0]])
    with pytest.raises(ConfigError, match=match):
        synthesize(system, **kwargs)


@pytest.mark.parametrize("gains, match", [([[1.0, 2.0, 3.0]], "^gains: mode 1 has shape"), ([np.zeros((1, 2))] * 3, "^gains: 3 gains given"), ([[np.inf, 0.0]], "^gains: mode 1 has a non-finite")])
def test_bad_gains_name_the_argument(gains, match):
    system = JumpSystem(-np.eye(2), [[0.0], [1.0]], [[1.0], [0.0]], [[1.0, 0.0], [0.0, 0.0]], [[0.0], [1.0]], [[0.0]])
    with pytest.raises(ConfigError, match=match):
        attenuation_level(system, gains)


def test_shapes_are_forgiving_where_python_control_is():
    """A 1-D B, G or D is a column, a 1-D C a row, and one mode takes Q = 0."""
    a = JumpSystem(A=-np.eye(2), B=[0.0, 1.0], G=[1.0, 0.0], C=[1.0, 0.0], D=[1.0], Q=0)
    b = JumpSystem(A=-np.eye(2), B=[[0.0], [1.0]], G=[[1.0], [0.0]], C=[[1.0, 0.0]], D=[[1.0]], Q=[[0.0]])
    assert all(np.array_equal(x, y) for x, y in zip(a.modes[0], b.modes[0]))


def test_an_inexact_rate_matrix_is_corrected_exactly_and_said(recwarn):
    from replication.mjls.system import RateCorrection
    from replication.numerics.certificates import mode_dependent

    Q = [[-0.3, 0.1, 0.2], [0.5, -0.5, 0.0], [0.25, 0.25, -0.5]]  # 0.1 + 0.2 is not 0.3 in floating point
    with pytest.warns(RateCorrection, match="row 1"):
        JumpSystem(A=[-np.eye(1)] * 3, B=[[1.0]], G=[[1.0]], C=[[1.0], [0.0]], D=[[0.0], [1.0]], Q=Q)
    family = mode_dependent(Q)
    assert family.q_exact[0] + sum(flint.fmpq(*v.as_integer_ratio()) for _, v in family.couplings[0]) == 0


def _full_information_bisection(A, B, G, C, D, F, lo=1e-3, hi=1e4, rtol=1e-9) -> float:
    """The state-feedback optimum with a feedthrough, independently: bisection on scipy's Riccati solver.

    ``A^T X + X A + C^T C - (X [B G] + C^T [D F]) R^-1 (...)^T = 0`` with ``R = [D F]^T [D F] - diag(0, g^2 I)``:
    ``g`` is achievable iff the Schur complement of ``R`` is negative definite and a stabilizing ``X >= 0`` exists.
    """
    import scipy.linalg as sl

    BG, N = np.hstack([B, G]), np.hstack([D, F])
    m, q = B.shape[1], G.shape[1]

    def ok(g):
        R = N.T @ N - sl.block_diag(np.zeros((m, m)), g * g * np.eye(q))
        schur = R[m:, m:] - R[m:, :m] @ np.linalg.solve(R[:m, :m], R[:m, m:])
        if np.max(np.linalg.eigvalsh(schur)) >= 0:
            return False
        try:
            X = sl.solve_continuous_are(A, BG, C.T @ C, R, s=C.T @ N)
        except (np.linalg.LinAlgError, ValueError):
            return False
        closed = A - BG @ np.linalg.solve(R, BG.T @ X + N.T @ C)
        return np.min(np.linalg.eigvalsh((X + X.T) / 2)) > -1e-9 * np.abs(X).max() and np.max(np.linalg.eigvals(closed).real) < 0

    while hi / lo - 1 > rtol:
        mid = np.sqrt(lo * hi)
        lo, hi = (lo, mid) if ok(mid) else (mid, hi)
    return hi


def test_a_feedthrough_is_solved_and_agrees_with_an_independent_riccati_bisection():
    rng = np.random.default_rng(11)
    A, B, G = rng.normal(size=(3, 3)), rng.normal(size=(3, 1)), rng.normal(size=(3, 2))
    C = np.vstack([rng.normal(size=(2, 3)), np.zeros((1, 3))])
    D = np.array([[0.0], [0.0], [0.5]])
    F = np.vstack([rng.normal(size=(2, 2)) * 0.3, np.zeros((1, 2))])
    s = synthesize(JumpSystem(A, B, G, C, D, 0, F=F))
    truth = _full_information_bisection(A, B, G, C, D, F)
    assert s.gamma_lower < truth * (1 + 1e-7) and truth < s.gamma * (1 + 1e-7) and s.width <= 1e-4
    loop = control.ss(A + B @ s.gains[0], G, C + D @ s.gains[0], F)
    assert hinf_norm(loop).value <= s.gamma_design * (1 + 1e-6)
    # the same plant through python-control's partition [w, u] -> z: D = [D11, D12]
    plant = control.ss(A, np.hstack([G, B]), C, np.hstack([F, D]))
    t = optimal_level(JumpSystem.from_statespace(plant, 0, ncon=1), lmi6=False)
    assert (t.gamma, t.gamma_lower) == (s.gamma, s.gamma_lower)


def test_a_feedthrough_level_of_given_gains_is_the_norm():
    rng = np.random.default_rng(12)
    A, G = -np.eye(3) + 0.3 * rng.normal(size=(3, 3)), rng.normal(size=(3, 2))
    C, F = rng.normal(size=(2, 3)), 0.5 * rng.normal(size=(2, 2))
    system = JumpSystem(A, np.zeros((3, 1)) + [[1.0], [0.0], [0.0]], G, np.vstack([C, np.zeros((1, 3))]), [[0.0], [0.0], [1.0]], [[0.0]], F=np.vstack([F, np.zeros((1, 2))]))
    lev = attenuation_level(system, np.zeros((1, 3)))
    norm = hinf_norm(control.ss(A, G, C, F)).value
    assert lev.lower <= norm * (1 + 1e-9) and norm <= lev.value * (1 + 1e-9) and lev.width <= 1e-4


def test_a_level_refused_for_a_common_gain_says_so():
    """The proof behind a refusal with common=True covers one gain and one Lyapunov matrix only: the message says so."""
    rng = np.random.default_rng(5)
    A0 = 0.5 * rng.normal(size=(2, 2))
    A = [A0, A0 + 0.1 * rng.normal(size=(2, 2))]  # two nearby vertices: a common gain exists
    system = JumpSystem(A, [[0.0], [1.0]], [[1.0], [0.5]], [[1.0, 0.0], [0.0, 1.0], [0.0, 0.0]], [[0.0], [0.0], [1.0]], [[-1.0, 1.0], [1.0, -1.0]])
    quadratic = optimal_level(system, common=True)
    with pytest.raises(InfeasibleError, match="no common gain with one Lyapunov matrix for every mode"):
        synthesize(system, gamma=quadratic.gamma_lower * 0.99, common=True)


def test_an_sdp_prover_is_not_run_again_beyond_a_level_where_it_found_nothing():
    from replication.mjls.provers import skipping_failures

    calls = []

    def upper(g, tag):
        calls.append((g, tag))
        return "proof" if g >= 10.0 else None

    up = skipping_failures(upper, below=True)
    assert up(8.0, "a") is None and up(7.0, "b") is None and up(8.0, "c") is None  # the last two at or below 8: not run
    assert up(12.0, "d") == "proof" and up(9.0, "e") is None
    assert calls == [(8.0, "a"), (12.0, "d"), (9.0, "e")]
    calls.clear()
    low = skipping_failures(lambda g, tag: upper(-g, tag), below=False)  # a lower prover: fails at and above its failures
    assert low(-9.0, "a") is None and low(-8.0, "b") is None and low(-12.0, "c") == "proof"
    assert calls == [(9.0, "a"), (12.0, "c")]


def test_a_known_lower_proof_starts_the_bisection_instead_of_the_ladder_below_the_upper_end():
    from replication.mjls.bracket import bracket
    from replication.numerics.certificates import LowerProof, UpperProof

    truth = 103.0
    tried = []

    def up(g):
        tried.append(("up", g))
        return UpperProof(g, [], [], "fake", 0.0) if g > truth else None

    def low(g):
        tried.append(("low", g))
        return LowerProof(g, 1.0, 1.0, "fake") if g < truth else None

    known = LowerProof(100.0, 1.0, 1.0, "known")
    b = bracket(up, low, 110.0, rtol=1e-4, known_lower=known, strict=True)
    assert b.lower.level <= truth <= b.upper.level and b.upper.level / b.lower.level - 1 <= 1e-4
    lows = [g for kind, g in tried if kind == "low"]
    assert all(g > 100.0 for g in lows)  # no level below the known one is tried
    assert len(lows) == len(set(lows))  # each level once
    ladder = bracket(up, low, 110.0, rtol=1e-4, strict=True)  # without it: the same truth bracketed
    assert ladder.lower.level <= truth <= ladder.upper.level
    ignored = bracket(up, low, 110.0, rtol=1e-4, known_lower=LowerProof(200.0, 1.0, 1.0, "above the upper end"), strict=True)
    assert ignored.lower.level <= truth <= ignored.upper.level
