"""Sec. IV.B: the exponential integrator against an independent stiff integrator."""

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from replication import published
from replication.augmentation import augmented_plants
from replication.simulation import deployment_fraction, exogenous_input, initial_state, metrics, simulate


def test_simulation_matches_radau(params):
    gains = {m: np.array(published.PRINTED_GAINS["MJC"][m]) for m in ("folded", "open")}
    r = simulate(params, gains, t_end=6.0)
    f, o = augmented_plants(params)
    K1, K2 = gains["folded"].reshape(1, 4), gains["open"].reshape(1, 4)

    def rhs(t, x):
        s = float(deployment_fraction(t, params.t_deploy, params.duration))
        A = (1 - s) * f.A + s * o.A + f.B @ ((1 - s) * K1 + s * K2)
        return A @ x + ((1 - s) * f.G + s * o.G) @ exogenous_input(params, s)

    # integrate piecewise so that the kinks at t_d and t_d + T are segment ends
    td, T = params.t_deploy, params.duration
    x, ys = initial_state(params), []
    for a, b in ((0.0, td), (td, td + T), (td + T, 6.0)):
        grid = r.t[(r.t >= a - 1e-12) & (r.t <= b + 1e-12)]
        seg = solve_ivp(rhs, (a, b), x, method="Radau", t_eval=np.clip(grid, a, b), rtol=1e-11, atol=1e-13)
        ys.append(seg.y.T if not ys else seg.y.T[1:])
        x = seg.y[:, -1]
    ref = np.vstack(ys)
    scale = np.abs(ref).max(axis=0)
    assert np.max(np.abs(r.x - ref) / scale) < 1e-5


def test_scenario_as_described(params):
    assert exogenous_input(params, 1.0).tolist() == [-32.174, 18.0, 0.56]
    assert initial_state(params)[0] == pytest.approx(2 * np.pi / 180)
    assert params.with_reading(initial_vw="U0_alpha0_rad") is not params
    assert initial_state(params.with_reading(initial_vw="U0_alpha0_rad"))[0] == pytest.approx(params.folded.U0 * 2 * np.pi / 180)
    assert exogenous_input(params.with_reading(command_sign="plus_1g"), 0.5)[0] == pytest.approx(32.174 / 2)


def test_metrics_of_the_designs(params, results):
    study = results["simulation"]["durations"]
    assert set(study) == {"RC", "SDH", "MJC"}
    assert sorted(study["MJC"], key=float) == ["0.05", "0.1", "0.15", "0.2", "0.25", "0.3"]
    gains = results["designs"]["MJC"]["K"]
    m = metrics(params, simulate(params, gains))
    assert m["elevon_energy"] == pytest.approx(study["MJC"]["0.1"]["elevon_energy"], rel=1e-9)
    assert all(v["elevon_energy"] > 0 for d in study.values() for v in d.values())
