"""The quotient by stable unobservable modes (replication.numerics.quotient), held to independent truths.

* CAREX 1.2's structure: the quotient is exact, and its Farkas certificate proves the lower bound;
* a plant with stable unobservable modes appended and mixed by an exact unimodular similarity:
  the optimum equals the reduced plant's (the scipy Riccati bisection of
  ``replication.validation.reference``), both proofs of the synthesis and of the designed gains'
  level come through the quotient, above the twelve states where the exact quotient is always
  looked for (the floating-point PBH guide then opens it);
* the lift itself: block lower-triangular coordinates and a Lyapunov term on the unobservable block.
"""

import warnings

import control
import numpy as np
import pytest

from replication.mjls import JumpSystem, WideBracketWarning, synthesize
from replication.numerics import quotient as qt
from replication.numerics.exact import exact
from replication.validation import reference

RTOL = 1e-4


def truth(mode):
    ref = reference.optimum(*mode)
    assert ref.status in ("regular", "non-monotone"), ref
    return ref.lower * (1 - reference.ACCURACY), ref.upper * (1 + reference.ACCURACY)


def carex12():
    """Laub's example 2 (CAREX 1.2): an uncontrollable and unobservable stable mode, ``z = [C x; u]``, ``G = B``."""
    A = np.array([[4.0, 3.0], [-4.5, -3.5]])
    B = np.array([[1.0], [-1.0]])
    C = np.array([[3.0, 2.0], [0.0, 0.0]])
    D = np.array([[0.0], [1.0]])
    return A, B, B.copy(), C, D


def test_the_quotient_by_a_stable_unobservable_mode_is_exact():
    mode = carex12()
    q = qt.stable_unobservable_quotient(mode)
    assert q is not None and q.removed == 1
    Lam, PB, PG, Cr, D = q.exact
    assert Lam.shape == (1, 1) and float(Lam.m[0, 0]) > 0  # the unstable mode is what remains
    assert (exact(mode[4]).T @ Cr).is_zero()  # no cross term in the quotient
    assert np.allclose(q.P @ q.right, np.eye(1)) and np.allclose(q.P @ q.unobservable, 0.0)
    assert qt.stable_unobservable_quotient((mode[0], mode[1], mode[2], np.eye(2), np.zeros((2, 1)) + [[0.0], [1.0]])) is None  # all observable


def test_a_stable_unobservable_mode_no_longer_hides_the_lower_bound():
    mode = carex12()
    lo, hi = truth(mode)
    with warnings.catch_warnings():
        warnings.simplefilter("error", WideBracketWarning)
        s = synthesize(JumpSystem(*mode, [[0.0]]))
    assert s.gamma_lower <= hi and s.gamma >= lo and s.gamma / s.gamma_lower - 1 <= RTOL
    assert s.lower_proof.proof == qt.QUOTIENT_PROOF


def hidden_modes(seed: int, k: int = 11):
    """A 3-state plant with ``k`` stable modes that the output never sees, mixed by an exact unimodular ``T``.

    Integer data throughout, so every product is exact in floating point: the hidden modes are
    exactly unobservable (and driven by the state, the input and the disturbance).
    """
    rng = np.random.default_rng(70_000 + seed)
    r, m = 3, 1
    A1 = rng.integers(-2, 3, size=(r, r)).astype(float)
    F = -np.diag(rng.integers(1, 4, size=k).astype(float)) + np.diag(rng.integers(-1, 2, size=k - 1).astype(float), 1)
    A = np.block([[A1, np.zeros((r, k))], [rng.integers(-1, 2, size=(k, r)).astype(float), F]])
    B = rng.integers(-2, 3, size=(r + k, m)).astype(float)
    B[0, 0] = 1.0
    G = rng.integers(-1, 2, size=(r + k, 1)).astype(float)
    G[1, 0] = 1.0
    C = np.vstack([np.hstack([np.eye(r), np.zeros((r, k))]), np.zeros((m, r + k))])
    D = np.vstack([np.zeros((r, m)), np.eye(m)])
    n = r + k
    T = np.eye(n) + np.triu(rng.integers(-1, 2, size=(n, n)), 1).astype(float)  # unit upper triangular: T^-1 is an integer matrix
    Ti = np.round(np.linalg.inv(T))
    assert np.array_equal(Ti @ T, np.eye(n))
    full = (Ti @ A @ T, Ti @ B, Ti @ G, C @ T, D)
    reduced = (A1, B[:r], G[:r], C[:, :r], D)
    return full, reduced


@pytest.mark.parametrize("seed", [0, 2, 3])  # seed 1's optimum needs gains near 100: its upper proof comes from the (Y, W) LMIs
def test_hidden_stable_modes_are_proven_through_the_quotient(seed):
    full, reduced = hidden_modes(seed)
    lo, hi = truth(reduced)
    assert full[0].shape[0] > qt.QUOTIENT_MAX_STATES  # the floating-point guide opens the exact quotient
    q = qt.stable_unobservable_quotient(full)
    assert q is not None and q.removed == 11
    with warnings.catch_warnings():
        warnings.simplefilter("error", WideBracketWarning)
        s = synthesize(JumpSystem(*full, [[0.0]]))
    assert s.gamma_lower <= hi and s.gamma >= lo and s.gamma / s.gamma_lower - 1 <= RTOL
    assert "lifted" in s.upper_proof.method and s.lower_proof.proof == qt.QUOTIENT_PROOF
    lev = s.gains_level
    assert s.gamma_lower <= lev.lower <= lev.value <= s.gamma_design * (1 + RTOL)


@pytest.mark.parametrize("seed", range(3))
def test_the_level_of_gains_through_the_quotient_is_proven_by_a_lifted_certificate(seed):
    full, _ = hidden_modes(seed)
    s = synthesize(JumpSystem(*full, [[0.0]]))
    lev = s.gains_level  # the designed gains' own level: their H-infinity norm (SLICOT ab13dd) lies in its bracket
    assert "lifted" in lev.upper_proof.method
    A, B, G, C, D = full
    K = s.gains[0]
    norm, _ = control.linfnorm(control.ss(A + B @ K, G, C + D @ K, np.zeros((C.shape[0], 1))), tol=1e-12)
    assert lev.lower * (1 - 1e-9) <= float(norm) <= lev.value * (1 + 1e-9)


def test_the_lift_is_block_triangular_and_strict_on_the_hidden_modes():
    full, reduced = hidden_modes(0)
    q = qt.stable_unobservable_quotient(full)
    A, B = full[0], full[1]
    K = np.zeros((1, A.shape[0])) - 1.0 * q.P[:1]  # any gain through the quotient (u = K_r P x) leaves U invariant
    T, X = qt.lift(q, A + B @ K, np.eye(q.P.shape[0]), np.eye(q.P.shape[0]), 1e-3)
    At = np.linalg.solve(T, (A + B @ K) @ T)
    r = q.P.shape[0]
    assert np.abs(At[:r, r:]).max() <= 1e-12 * np.abs(At).max()  # the unobservable block is invariant
    F = At[r:, r:]
    Z = X[r:, r:] / 1e-3
    assert np.allclose(F.T @ Z + Z @ F, -np.eye(F.shape[0]), atol=1e-9)
    assert np.array_equal(X[:r, :r], np.eye(r)) and not X[:r, r:].any()


def test_an_observable_plant_has_no_quotient_above_twelve_states():
    rng = np.random.default_rng(1)
    n = 14
    mode = (rng.normal(size=(n, n)), rng.normal(size=(n, 1)), rng.normal(size=(n, 1)), np.vstack([rng.normal(size=(2, n)), np.zeros((1, n))]), np.array([[0.0], [0.0], [1.0]]))
    assert qt.stable_unobservable_quotient(mode) is None
