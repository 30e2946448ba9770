"""The Farkas certificate of the bounded real lemma (4) for given gains (replication.numerics.bounded_real).

Held against what nobody here wrote: SLICOT's ``ab13dd`` (python-control's ``linfnorm``) for one
mode, with and without a feedthrough; for jump systems against an upper bound certified by the
engine's other route (Newton on the bounded-real Riccati equations, checked by Eq. (4)), which no
lower proof may exceed, and against the exact identity that one gain on identical modes has the
norm of the time-invariant loop; and against exact changes of coordinates and forged certificates.
"""

import control
import numpy as np
import pytest

from replication.mjls import JumpSystem, attenuation_level
from replication.mjls.corpus import generator
from replication.mjls.provers import BRL_OUTCOMES, coordinates, prove_lower_by_brl
from replication.numerics import bounded_real
from replication.numerics.certificates import BRL_LOWER_PROOF

RTOL = 1e-3  # the levels tested: a thousandth below the truth (a proof expected) and above it (none allowed)


def plant(rng, n, q=2, feedthrough=False):
    """``(A, B, G, C, D, F)`` with ``A`` Hurwitz, so that the gain 0 stabilizes it (``m = 1``, ``p = 3``)."""
    A = rng.normal(size=(n, n))
    A -= (np.linalg.eigvals(A).real.max() + rng.uniform(0.2, 1.0)) * np.eye(n)
    C = np.vstack([rng.normal(size=(2, n)), np.zeros((1, n))])
    D = np.array([[0.0], [0.0], [1.0]])
    F = np.vstack([0.4 * rng.normal(size=(2, q)), np.zeros((1, q))]) if feedthrough else None
    return A, rng.normal(size=(n, 1)), rng.normal(size=(n, q)), C, D, F


def closed(modes, gains):
    """Eq. (3) in floating point (the SDP's data; the proof forms the loop exactly)."""
    out = []
    for mode, K in zip(modes, gains):
        A, B, G, C, D = mode[:5]
        out.append((A + B @ K, np.zeros((A.shape[0], 0)), G, C + D @ K, np.zeros((C.shape[0], 0)), mode[5] if len(mode) > 5 else None))
    return out


def proven(modes, Q, gains, g, coords=(None,)):
    """A lower proof at ``g`` in the first coordinates that give one, or ``None``."""
    loop = closed(modes, gains)
    for T in coords:
        Z, _ = bounded_real.farkas_candidate(loop, Q, g, T)
        if Z is not None:
            proof = bounded_real.lower_proof(modes, Q, gains, g, Z, "test", T)
            if proof is not None:
                return proof
    return None


def small_gain(rng, n):
    return [0.1 * rng.normal(size=(1, n))]


@pytest.mark.parametrize("feedthrough", [False, True])
@pytest.mark.parametrize("seed", range(8))
def test_one_mode_is_proven_just_below_the_slicot_norm_and_never_above(seed, feedthrough):
    rng = np.random.default_rng(500 + seed)
    n = int(rng.integers(2, 6))
    mode = plant(rng, n, feedthrough=feedthrough)
    K = small_gain(rng, n)
    (Acl, _, G, Ccl, _, F) = closed([mode], K)[0]
    loop = control.ss(Acl, G, Ccl, np.zeros((3, 2)) if F is None else F)
    if not np.all(np.linalg.eigvals(Acl).real < 0):
        pytest.skip("the small gain destabilized this draw")
    norm = float(control.linfnorm(loop)[0])
    Q = np.zeros((1, 1))
    coords = coordinates(closed([mode], K))
    below = proven([mode], Q, K, norm * (1 - RTOL), coords)
    assert below is not None and below.proof == BRL_LOWER_PROOF and below.margin > 0 and below.min_eig > 0
    assert proven([mode], Q, K, norm * (1 + RTOL), coords) is None


def jump_system(seed, N):
    rng = np.random.default_rng(600 + seed)
    n = int(rng.integers(2, 5))
    modes = [plant(rng, n) for _ in range(N)]
    Q = generator(rng.uniform(0.1, 3.0, size=(N, N)))
    system = JumpSystem(*[[m[k] for m in modes] for k in range(5)], Q)
    return system, [m[:5] for m in modes], Q, [0.1 * rng.normal(size=(1, n)) for _ in range(N)]


@pytest.mark.parametrize("seed", range(6))
def test_jump_systems_are_proven_below_the_certified_level_and_never_above_it(seed):
    system, modes, Q, K = jump_system(seed, 2 + seed % 2)
    lev = attenuation_level(system, K)
    assert lev.mean_square_stable
    coords = coordinates(system.closed_loop(K))
    assert proven(modes, Q, K, lev.value * (1 + RTOL), coords) is None  # lev.value is certified by Eq. (4): nothing above it is provable
    assert proven(modes, Q, K, lev.lower * (1 - RTOL), coords) is not None


def test_one_gain_on_identical_modes_has_the_norm_of_the_time_invariant_loop():
    rng = np.random.default_rng(700)
    mode = plant(rng, 3)[:5]
    K = [0.2 * rng.normal(size=(1, 3))] * 3
    Q = generator(rng.uniform(0.5, 4.0, size=(3, 3)))
    (Acl, _, G, Ccl, _, _) = closed([mode], K[:1])[0]
    norm = float(control.linfnorm(control.ss(Acl, G, Ccl, np.zeros((3, 2))))[0])
    modes = [mode] * 3
    coords = coordinates(closed(modes, K))
    assert proven(modes, Q, K, norm * (1 - RTOL), coords) is not None
    assert proven(modes, Q, K, norm * (1 + RTOL), coords) is None


def test_the_certificate_carries_over_an_exact_change_of_coordinates():
    system, modes, Q, K = jump_system(1, 2)
    g = attenuation_level(system, K).lower * (1 - RTOL)
    T = np.diag(np.ldexp(1.0, [-6, 3, 9, -2][: system.n]))  # powers of two: T, T^-1 and the congruence are exact
    loop = closed(modes, K)
    Zs, _ = bounded_real.farkas_candidate(loop, Q, g, T)
    in_T = bounded_real.lower_proof(modes, Q, K, g, Zs, "test", T)
    assert in_T is not None
    Tw = [np.block([[T, np.zeros((system.n, z.shape[0] - system.n))], [np.zeros((z.shape[0] - system.n, system.n)), np.eye(z.shape[0] - system.n)]]) for z in Zs]
    Z = [t @ z @ t.T for t, z in zip(Tw, Zs)]  # <Z_s, M_s(X_s)> = <diag(T, I) Z_s diag(T, I)^T, M(X)>
    assert bounded_real.lower_proof(modes, Q, K, g, Z, "test") is not None


def test_a_forged_or_perturbed_certificate_is_rejected():
    system, modes, Q, K = jump_system(2, 2)
    lev = attenuation_level(system, K)
    g = lev.lower * (1 - RTOL)
    loop = closed(modes, K)
    Z, _ = bounded_real.farkas_candidate(loop, Q, g)
    n = system.n
    assert bounded_real.lower_proof(modes, Q, K, g, Z, "test") is not None
    assert bounded_real.lower_proof(modes, Q, K, g, [-z for z in Z], "test") is None  # no positive part: Z = 0
    big_w = [z * np.concatenate([np.ones(n), 1e3 * np.ones(z.shape[0] - n)])[:, None] * np.concatenate([np.ones(n), 1e3 * np.ones(z.shape[0] - n)])[None, :] for z in Z]
    assert bounded_real.lower_proof(modes, Q, K, g, big_w, "test") is None  # c < 0: the disturbance's energy dominates
    assert bounded_real.lower_proof(modes, Q, K, lev.value * (1 + RTOL), Z, "test") is None  # above the certified level
    assert bounded_real.lower_proof(modes, Q, K, g, [np.eye(z.shape[0]) for z in Z], "test") is None  # S_k = A + A^T + ...: not definite
    with pytest.raises(ValueError, match="Z: 1 blocks for 2 modes"):
        bounded_real.lower_proof(modes, Q, K, g, Z[:1], "test")


def test_a_level_in_reach_gives_no_candidate():
    system, modes, Q, K = jump_system(3, 2)
    lev = attenuation_level(system, K)
    Z, t = bounded_real.farkas_candidate(closed(modes, K), Q, 2 * lev.value)
    assert Z is None and t <= 0


@pytest.mark.parametrize("seed", range(3))
def test_every_lower_proof_about_given_gains_is_one_kind(seed):
    system, modes, Q, K = jump_system(seed, 2 + seed % 2)
    lev = attenuation_level(system, K)
    assert lev.lower_proof.proof == BRL_LOWER_PROOF  # whichever form won: check --recompute compares what is proven
    proof, outcome = prove_lower_by_brl(modes, Q, K, lev.lower * (1 - RTOL), coordinates(system.closed_loop(K)), system.closed_loop(K))
    assert proof is not None and outcome == "proven" and outcome in BRL_OUTCOMES
    proof, outcome = prove_lower_by_brl(modes, Q, K, 2 * lev.value, coordinates(system.closed_loop(K)), system.closed_loop(K))
    assert proof is None and outcome == "in reach"
