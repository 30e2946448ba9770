"""Secs. II.B, II.C and III: the model as printed, and the rate matrix."""

import numpy as np
import pytest

from replication import published
from replication.augmentation import augmented_plant, control_weight
from replication.errors import ConfigError
from replication.markov import is_mean_square_stable, transition_probabilities, validate_rate_matrix
from replication.parameters import Parameters, default_parameters
from replication.plant import open_loop_poles, short_period, short_period_matrices


@pytest.mark.parametrize("mode", ["folded", "open"])
def test_short_period_matrices_follow_sec_IIB(params, mode):
    t = published.TABLE1[mode]
    m = short_period_matrices(params.mode(mode), params.lx)
    assert m.A_a.tolist() == [[t["Zw"], t["ZqU0"]], [t["Mw"], t["Mq"]]]
    assert m.B_a.ravel().tolist() == [t["Zde"], t["Mde"]]
    assert np.allclose(m.C_a, [[t["Zw"] - 4.92 * t["Mw"], t["Zq"] - 4.92 * t["Mq"]]], rtol=0, atol=1e-15)
    assert m.D_a[0, 0] == pytest.approx(t["Zde"] - 4.92 * t["Mde"], rel=1e-15)
    # a_z = Z_w V_w + Z_q q + Z_de de - l_x q_dot, evaluated on a random point
    rng = np.random.default_rng(0)
    x, de = rng.normal(size=2), rng.normal()
    qdot = t["Mw"] * x[0] + t["Mq"] * x[1] + t["Mde"] * de
    az = t["Zw"] * x[0] + t["Zq"] * x[1] + t["Zde"] * de - 4.92 * qdot
    assert (m.C_a @ x + m.D_a[0] * de).item() == pytest.approx(az, rel=1e-12)
    sys = short_period(params, mode)
    assert sys.ninputs == 3 and sys.noutputs == 1 and sys.nstates == 2


@pytest.mark.parametrize("mode", ["folded", "open"])
def test_open_loop_short_period_is_stable_and_augmented_plant_has_integrator(params, mode):
    poles = open_loop_poles(params, mode)
    assert np.all(poles.real < 0) and np.all(np.abs(poles.imag) > 0)
    p = augmented_plant(params, mode)
    ev = np.sort(np.linalg.eigvals(p.A).real)
    assert ev[0] == pytest.approx(-30.0) and abs(ev[-1]) < 1e-12


def test_augmented_matrices_as_printed(plants):
    f, _ = plants
    assert f.B.ravel().tolist() == [0, 0, 30, 0]
    assert f.A[2].tolist() == [0, 0, -30, 0]
    assert f.G.tolist() == [[0, 1, 0], [0, 0, 1], [0, 0, 0], [-1, 0, 0]]
    assert f.L.tolist() == [[0, 0, 0, 20], [0, 0, 0, 0]]
    assert f.D.ravel().tolist() == [0, 100]
    assert control_weight(f).item() == 100.0**2


def test_orthogonality_is_checked_not_assumed(plants):
    f, _ = plants
    bad = f._replace(D=np.array([[1.0], [100.0]]))
    with pytest.raises(ConfigError, match="^D: "):
        control_weight(bad)


def test_transition_probabilities_fig1a(params):
    Q = params.Q_matrix
    P = transition_probabilities(Q, np.array([0.0, 1.0, 5.0]))
    assert np.allclose(P[0], np.eye(2))
    assert np.allclose(P.sum(axis=2), 1.0)
    assert np.allclose(P[2], P[1] @ transition_probabilities(Q, 4.0))
    # P_11(t) = (q21 + q12 exp(-(q12 + q21) t)) / (q12 + q21) for a two-state chain
    assert P[1, 0, 0] == pytest.approx((0.01 + np.exp(-1.01)) / 1.01, rel=1e-12)


@pytest.mark.parametrize(
    "Q, message",
    [
        ([[-1, 1], [0.01, -0.02]], "Q: row 2 sums"),
        ([[-1, 1], [-0.01, 0.01]], "Q: the rate q_21 = -0.01 is negative"),
        ([[-1, 1, 0], [0, -1, 1], [1, 0, -1]], "Q: the wing has two states"),
        ([[-1, 1]], "Q: must be a square"),
        ([[0, 0], [0.01, -0.01]], "Q: q_11 = 0"),
    ],
)
def test_bad_rate_matrix(Q, message):
    with pytest.raises(ConfigError, match=message.replace("(", r"\(")):
        validate_rate_matrix(Q)


@pytest.mark.parametrize("changes, name", [({"rho": 0.0}, "rho"), ({"tau": -1.0}, "tau"), ({"tau": 0.0}, "tau"), ({"beta": 0.0}, "beta")])
def test_bad_parameters_name_themselves(changes, name):
    with pytest.raises(ConfigError, match=f"^{name}: "):
        Parameters(**changes)


def test_mean_square_stability(plants, params):
    A = [p.A for p in plants]
    assert not is_mean_square_stable(A, params.Q)  # the open-loop integrator
    stable = [a - 0.1 * np.eye(4) for a in A]
    assert is_mean_square_stable(stable, params.Q)


def test_defaults_are_the_printed_numbers():
    p = default_parameters()
    assert p.lx == published.INPUTS["lx"].value and p.beta == 20 and p.rho == 100
    assert p.Q == ((-1.0, 1.0), (0.01, -0.01))
    assert p.durations == (0.05, 0.1, 0.15, 0.2, 0.25, 0.3)
