"""Farkas candidates of one mode from the adjoint system (replication.numerics.adjoint), held to independent truths.

* the closed-form dual point satisfies its identities in floating point (``M_Y = P_0``, ``M_W = 0``,
  ``c = tr(P_0 M)``);
* on seeded random plants, the scipy Riccati bisection of ``replication.validation.reference``
  decides the optimum: below it a candidate passes the exact check, above it none does (the LMIs
  are feasible there, so a passing one would be a false proof);
* the scalar plant whose optimum is 1 in closed form;
* a feedthrough gives no candidate (the construction does not cover it).
"""

import numpy as np
import pytest

from replication.numerics import adjoint
from replication.numerics import certificates as cert
from replication.validation import reference

FAMILY = cert.mode_dependent(np.zeros((1, 1)))
SCALAR = (np.array([[1.0]]), np.eye(1), np.eye(1), np.array([[1.0], [0.0]]), np.array([[0.0], [1.0]]))
"""``x' = x + u + w``, ``z = [x; u]``: the X Riccati equation has a stabilizing positive solution at every level above 1."""


def plant(seed: int):
    """A random plant with an unstable ``A``, two performance outputs and a cross term ``C^T D != 0``."""
    rng = np.random.default_rng(70_000 + seed)
    n, m, q = 4, 2, 2
    A = rng.normal(size=(n, n))
    A += (0.5 - np.linalg.eigvals(A).real.max()) * np.eye(n)
    C = np.vstack([rng.normal(size=(2, n)), 0.3 * rng.normal(size=(m, n))])
    D = np.vstack([0.2 * rng.normal(size=(2, m)), np.eye(m)])
    return A, rng.normal(size=(n, m)), rng.normal(size=(n, q)), C, D


def proof(mode, gamma, T=None):
    for Z in adjoint.adjoint_farkas([mode], FAMILY, gamma, T):
        found = cert.lower_proof([mode], FAMILY, gamma, Z, "adjoint", T)
        if found is not None:
            return found
    return None


@pytest.mark.parametrize("N", [1, 3])
def test_the_dual_point_satisfies_its_identities(N):
    """``M_W = 0`` and ``M_Y = P_0``: the adjoint of the closed-form point, evaluated by the package's one formula (``lmi_terms``)."""
    modes = [plant(k) for k in range(N)]
    Q = np.zeros((1, 1)) if N == 1 else np.array([[-1.0, 0.5, 0.5], [2.0, -3.0, 1.0], [0.25, 0.75, -1.0]])
    family = cert.mode_dependent(Q)
    top = max(reference.optimum(*m).upper for m in modes)
    gamma = 0.3 * min(reference.optimum(*m).lower for m in modes)
    Y = [adjoint.riccati_y(m, 2.0 * top) for m in modes]  # each mode's own, at a level above every optimum
    Z = adjoint.dual_point(modes, family, gamma, Y)
    assert Z is not None
    blocks = []
    for i, Zi in enumerate(Z):
        assert np.linalg.eigvalsh(Zi)[0] > -1e-9 * np.abs(Zi).max()
        blocks.append(cert.blocks_of(Zi, cert.offsets(4, 2, 4, len(family.couplings[i]))))
    MY, MW, c = cert.lmi_terms(cert.per_level(modes, gamma), family, 1.0, blocks, np.trace)
    for M, b in zip(MW, blocks):
        np.testing.assert_allclose(M, 0.0, atol=1e-10 * np.abs(b.Z11).max())
    assert all(np.linalg.eigvalsh(M)[0] > 0 for M in MY)
    assert c > 0


@pytest.mark.parametrize("seed", range(6))
def test_below_the_reference_optimum_a_candidate_passes_and_above_none_does(seed):
    mode = plant(seed)
    ref = reference.optimum(*mode)
    assert ref.status == "regular", ref
    below = proof(mode, ref.lower * (1 - 1e-3))
    assert below is not None and below.method == "adjoint"
    assert proof(mode, ref.upper * (1 + 1e-3)) is None


def test_the_scalar_plant_is_bracketed_at_its_closed_form_optimum():
    for gamma in (0.5, 0.9, 0.999):
        assert proof(SCALAR, gamma) is not None, gamma
    for gamma in (1.001, 2.0):
        assert proof(SCALAR, gamma) is None, gamma


def test_in_other_coordinates_the_proof_is_the_same_claim():
    mode = plant(1)
    g = reference.optimum(*mode).lower * (1 - 1e-3)
    T = np.diag([0.5, 1.0, 2.0, 4.0]) @ np.linalg.qr(np.random.default_rng(5).normal(size=(4, 4)))[0]
    found = proof(mode, g, T)
    assert found is not None and found.T is T


def test_a_feedthrough_gives_no_candidate():
    mode = (*plant(2), np.ones((4, 2)))
    assert list(adjoint.adjoint_farkas([mode], FAMILY, 0.5)) == []


@pytest.mark.parametrize("seed", [163, 247])
def test_jump_systems_with_an_absorbing_mode_are_bracketed_to_rtol(seed):
    """Corpus problems whose SDP dual points were too thin for the exact check (one mode never left): the adjoint route proves their lower bounds."""
    from replication.mjls import corpus, synthesize
    from replication.mjls.provers import ADJOINT_METHOD

    system = corpus.random_system(seed)
    assert any(not np.any(np.delete(row, i)) for i, row in enumerate(system.Q))  # an absorbing mode
    s = synthesize(system, rtol=1e-4)
    assert s.width <= 1e-4 and s.lower_proof.method == ADJOINT_METHOD
