"""Sec. IV.B: the exponential integrator against an independent stiff integrator."""

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.linalg import expm

from replication import published
from replication.augmentation import augmented_plants
from replication.simulation import (
    EXPM_REMAINDER,
    EXPM_TAYLOR,
    WINDOW_SUBSTEPS,
    affine_orbit,
    compose,
    deployment_fraction,
    elevon_trim,
    exogenous_input,
    expm_stack,
    homogeneous,
    initial_state,
    metrics,
    mode_system,
    simulate,
    step_maps,
    taylor_degree,
    window_maps,
)


@pytest.mark.parametrize("count, block", [(1, 128), (127, 128), (128, 128), (129, 128), (1000, 7), (5, 1)])
def test_affine_orbit_is_the_step_by_step_recurrence(count, block):
    """The blocked frozen-phase recurrence agrees with x_{k+1} = Phi x_k + gam to rounding (seeded maps, contractive and not)."""
    rng = np.random.default_rng(count + block)
    for radius in (0.999, 1.001):
        M = rng.standard_normal((4, 4))
        Phi = radius * M / np.max(np.abs(np.linalg.eigvals(M)))
        gam, x0 = rng.standard_normal(4), rng.standard_normal(4)
        x, expected = x0, []
        for _ in range(count):
            x = Phi @ x + gam
            expected.append(x)
        got = affine_orbit(Phi, gam, x0, count, block)
        assert got.shape == (count, 4)
        scale = np.abs(np.asarray(expected)).max()
        assert np.abs(got - np.asarray(expected)).max() <= 1e-11 * scale


def test_taylor_degree_is_the_smallest_that_meets_the_remainder():
    """For every scaled norm in [0, 1/2] the degree's remainder term is below EXPM_REMAINDER and the degree below it is not."""
    from math import factorial

    for theta in np.r_[0.0, np.geomspace(1e-12, 0.5, 200)]:
        m = taylor_degree(theta)
        assert m <= EXPM_TAYLOR
        assert theta ** (m + 1) / factorial(m + 1) <= EXPM_REMAINDER * (1 + 1e-12)
        if m > 0:
            assert theta**m / factorial(m) > EXPM_REMAINDER


@pytest.mark.parametrize("scale", [1e-6, 1e-2, 0.4, 3.0, 20.0])
def test_expm_stack_is_scipys_expm(scale):
    """Seeded stacks with norms from far below to far above the scaling threshold: the same exponentials as scipy's expm.

    To 1e-13 relative to the largest entry (the steps of the simulation have norms below 1; the
    conditioning of the exponential grows with the norm: at 200, the two agree to 3e-12).
    """
    M = np.random.default_rng(int(scale * 1e6) % 2**32).standard_normal((6, 5, 5)) * scale / 5
    got = expm_stack(M)
    for g, m in zip(got, M):
        ref = expm(m)
        assert np.abs(g - ref).max() <= 1e-13 * max(1.0, np.abs(ref).max())


@pytest.mark.parametrize("m", range(1, 10))
def test_compose_is_the_product_in_the_order_applied(m):
    E = np.random.default_rng(m).standard_normal((2, m, 3, 3))
    got = compose(E)
    for b in range(2):
        ref = np.eye(3)
        for j in range(m):
            ref = E[b, j] @ ref
        assert np.abs(got[b] - ref).max() <= 1e-12 * np.abs(ref).max()


def test_window_maps_are_the_substeps_applied_one_by_one(params):
    """Each step map of the deployment window is its WINDOW_SUBSTEPS midpoint substeps, applied in order (scipy's expm)."""
    gains = {m: np.array(published.PRINTED_GAINS["MJC"][m]).reshape(1, 4) for m in ("folded", "open")}
    f, o = _full(params)
    starts = params.t_deploy + np.array([0.0, 0.031, params.duration - 1e-3])
    W = window_maps(params, f, o, gains["folded"], gains["open"], starts, params.t_deploy, params.duration)
    h = 1e-3 / WINDOW_SUBSTEPS
    for w, t0 in zip(W, starts):
        ref = np.eye(5)
        for j in range(WINDOW_SUBSTEPS):
            s = deployment_fraction(t0 + (j + 0.5) * h, params.t_deploy, params.duration)
            A, g = mode_system(params, f, o, gains["folded"], gains["open"], float(s))
            M = np.zeros((5, 5))
            M[:4, :4], M[:4, 4] = A, g
            ref = expm(M * h) @ ref
        assert np.abs(w - ref).max() <= 1e-13 * np.abs(ref).max()
    Phi, gam = step_maps(*mode_system(params, f, o, gains["folded"], gains["open"], 1.0), 1e-3)
    assert np.array_equal(homogeneous(Phi, gam)[:4], np.c_[Phi, gam])


def _full(params):
    from replication.augmentation import augmented_plant

    return tuple(augmented_plant(params, mode, full_exogenous=True) for mode in ("folded", "open"))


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


def test_trim_is_the_final_steady_elevon_and_common_to_the_designs(params, results):
    """The trim is where the elevon settles, and the same for every design (the integrator sets it)."""
    gains = {"ours": results["designs"], "printed": {n: {"K": published.PRINTED_GAINS[n]} for n in ("RC", "SDH", "MJC")}}
    trims = [elevon_trim(params, gains[src][n]["K"]) for src in gains for n in ("RC", "SDH", "MJC")]
    assert max(trims) - min(trims) <= 1e-9 * abs(trims[0])
    assert trims[0] < -1.0  # the 1-g pull-up needs a trim deflection of several degrees
    r = simulate(params, results["designs"]["MJC"]["K"], t_end=40.0)
    assert r.elevon_deg[-1] == pytest.approx(trims[0], rel=1e-8)
    assert r.elevon_trim_deg == elevon_trim(params, results["designs"]["MJC"]["K"])
    assert abs(r.elevon_deg[r.t <= params.t_deploy][-1]) < 1e-6  # at rest before the deployment


def test_effort_measures_of_a_response(params, results):
    """Energy, energy of the deviation from trim and the peaks, each recomputed from the response."""
    r = simulate(params, results["designs"]["SDH"]["K"])
    m = metrics(params, r)
    after = r.t >= params.t_deploy - 1e-12
    t, de, c = r.t[after], np.radians(r.elevon_deg[after]), np.radians(r.elevon_trim_deg)
    # int (de - c)^2 = int de^2 - 2 c int de + c^2 (t_end - t_d), exactly for the trapezoidal rule
    expanded = m["elevon_energy"] - 2 * c * np.trapezoid(de, t) + c**2 * (t[-1] - t[0])
    assert m["elevon_deviation_energy"] == pytest.approx(expanded, rel=1e-9)
    assert 0 < m["elevon_deviation_energy"] < m["elevon_energy"]
    assert m["elevon_peak_deviation_deg"] == pytest.approx(np.max(np.abs(r.elevon_deg[after] - r.elevon_trim_deg)))
    assert m["elevon_peak_deviation_deg"] >= abs(m["elevon_trim_deg"]) - 1e-9  # the elevon starts at zero
    assert m["elevon_peak_deg"] >= abs(m["elevon_trim_deg"])
    no_trim = metrics(params, r._replace(elevon_trim_deg=0.0))
    assert no_trim["elevon_deviation_energy"] == pytest.approx(m["elevon_energy"], rel=1e-12)
    assert no_trim["elevon_peak_deviation_deg"] == m["elevon_peak_deg"]
