"""Sec. IV.B with the deployment instant drawn from the chain (:func:`random_deployment`)."""

from __future__ import annotations

import numpy as np
from scipy.linalg import expm

from ..augmentation import DEG, AugmentedPlant, augmented_plant
from ..errors import ConfigError
from ..parameters import MODES, Parameters
from ..simulation import STEP as SIMULATION_STEP
from ..simulation import deployment_fraction, elevon_trim, homogeneous, initial_state, mode_system, step_maps, window_maps
from .inputs import check_count, check_positive, check_rng

__all__ = ["QUANTILES", "random_deployment"]

QUANTILES = (0.05, 0.5, 0.95)
"""Quantiles of the random-deployment scenario."""


def _deployment_maps(params: Parameters, f: AugmentedPlant, o: AugmentedPlant, K1, K2, duration: float, window: float) -> np.ndarray:
    """Transition matrices ``Psi_k`` of ``[x; 1]`` from the deployment instant to ``s_k = k STEP`` (local time).

    The Sec. IV.B deployment: plant, gains, disturbance steps and command
    interpolated linearly over ``duration`` s, then frozen open. The same
    integrator as :func:`replication.simulation.simulate` (exact frozen
    phases, midpoint substeps inside the window), on the same grid, so that
    a deployment at 5 s reproduces it.
    """
    STEP = SIMULATION_STEP  # noqa: N806 (the grid of replication.simulation)
    n = int(round(window / STEP))
    s_mid = deployment_fraction((np.arange(n) + 0.5) * STEP, 0.0, duration)
    maps = np.broadcast_to(homogeneous(*step_maps(*mode_system(params, f, o, K1, K2, 1.0), STEP)), (n, 5, 5)).copy()
    inside = np.flatnonzero(s_mid < 1.0)
    maps[inside] = window_maps(params, f, o, K1, K2, inside * STEP, 0.0, duration)
    Psi = np.empty((n + 1, 5, 5))
    Psi[0] = np.eye(5)
    for k in range(n):
        Psi[k + 1] = maps[k] @ Psi[k]
    return Psi


def _deployment_metrics(params: Parameters, Psi: np.ndarray, xi: np.ndarray, duration: float, trim_deg: float, chunk: int = 2000) -> dict:
    """The metrics of :func:`replication.simulation.metrics` for the paths ``[x(t_d); 1]`` (rows of ``xi``).

    ``trim_deg`` is the elevon's trim (:func:`replication.simulation.elevon_trim`,
    deg): the same for every deployment instant, since it is the open-wing
    equilibrium under the final inputs. As the last entry of every row of
    ``xi`` is 1, a deviation from it is the linear form ``(e - trim e_5) xi``.
    """
    STEP = SIMULATION_STEP  # noqa: N806
    n = Psi.shape[0]
    s = deployment_fraction(np.arange(n) * STEP, 0.0, duration)
    r = params.reading
    if r.first_state == "alpha":
        a_rows = Psi[:, 0, :] * DEG
    else:
        U0 = (1 - s) * params.mode("folded").U0 + s * params.mode("open").U0
        a_rows = Psi[:, 0, :] / U0[:, None] * DEG
    a_rows = a_rows - a_rows[0]
    e_scale = 1.0 if r.elevon_unit == "deg" else DEG  # elevon in degrees
    e_rows = Psi[:, 2, :] * e_scale
    dev_rows = e_rows.copy()
    dev_rows[:, -1] -= trim_deg
    wts = np.full(n, STEP)
    wts[0] = wts[-1] = STEP / 2
    W = np.einsum("k,ka,kb->ab", wts, np.radians(e_rows), np.radians(e_rows))
    W_dev = np.einsum("k,ka,kb->ab", wts, np.radians(dev_rows), np.radians(dev_rows))
    excursion, peak, peak_dev = (np.empty(xi.shape[0]) for _ in range(3))
    for lo in range(0, xi.shape[0], chunk):
        part = xi[lo : lo + chunk]
        excursion[lo : lo + chunk] = np.max(np.abs(part @ a_rows.T), axis=1)
        peak[lo : lo + chunk] = np.max(np.abs(part @ e_rows.T), axis=1)
        peak_dev[lo : lo + chunk] = np.max(np.abs(part @ dev_rows.T), axis=1)
    return {
        "alpha_peak_excursion_deg": excursion,
        "elevon_peak_deg": peak,
        "elevon_energy": np.einsum("pa,ab,pb->p", xi, W, xi),
        "elevon_trim_deg": np.full(xi.shape[0], trim_deg),
        "elevon_peak_deviation_deg": peak_dev,
        "elevon_deviation_energy": np.einsum("pa,ab,pb->p", xi, W_dev, xi),
    }


def _states_at(A: np.ndarray, x0: np.ndarray, times: np.ndarray, chunk: int = 4096) -> np.ndarray:
    """``expm(A t) x0`` for every ``t`` of ``times`` (batched matrix exponentials), (len(times), n)."""
    out = np.empty((times.size, x0.size))
    for lo in range(0, times.size, chunk):
        out[lo : lo + chunk] = expm(A[None] * times[lo : lo + chunk, None, None]) @ x0
    return out


def random_deployment(params: Parameters, gains: dict, n_paths: int, rng: np.random.Generator, durations=None) -> dict:
    """The Sec. IV.B scenario with the deployment instant drawn from the chain, per design.

    Each path starts folded at ``x_0 = [V_w0, 0, 0, 0]`` with a zero command
    (as in :func:`replication.simulation.simulate`); the wings start to
    deploy at ``t_d ~ Exp(q12)`` (the first jump time of the chain from
    folded, mean ``1/q12`` = 1 s, in continuous time) instead of 5 s, and
    deploy over each duration of Sec. IV.B (0.05-0.3 s). After ``t_d`` the
    closed loop is the same in local time ``t - t_d`` for every path, so the
    response is affine in ``x(t_d) = expm((A_1 + B K_1) t_d) x_0``: one set of
    transition matrices per design and duration serves all the paths
    (vectorised). The window after ``t_d`` is as long as the Note's
    (``plot_window[1] - t_deploy`` = 2 s).

    Returns
    -------
    dict
        ``deploy_time_s`` quantiles, and per design and duration (``f"{T:g}"``)
        the quantiles ``q05, q50, q95`` of every metric of
        :func:`replication.simulation.metrics` (``alpha_peak_excursion_deg``,
        the four measures of the elevon's effort and its trim), with the
        fixed ``t_d = 5 s`` value of the Note's scenario (``t_deploy_5s``).
    """
    n_paths, rng = check_count(n_paths, "paths"), check_rng(rng)
    Qa = params.Q_matrix
    q12 = Qa[0, 1]
    durations = tuple(params.durations if durations is None else durations)
    for T in durations:
        check_positive(T, "durations")
    window = params.plot_window[1] - params.t_deploy
    if window <= 0:
        raise ConfigError(f"plot_window: must end after t_deploy, got {params.plot_window} and {params.t_deploy}")
    td = rng.exponential(1.0 / q12, size=n_paths)
    f, o = (augmented_plant(params, mode, full_exogenous=True) for mode in MODES)
    x0 = initial_state(params)
    out = {
        "paths": n_paths,
        "deployment_rate_per_s": float(q12),
        "window_after_deployment_s": float(window),
        "deploy_time_s": _quantiles(td),
        "designs": {},
    }
    fixed = np.array([params.t_deploy])
    for name, g in gains.items():
        K1, K2 = (np.asarray(g[m], dtype=float).reshape(1, -1) for m in MODES)
        A1 = f.A + f.B @ K1
        xs = np.hstack([_states_at(A1, x0, td), np.ones((n_paths, 1))])
        x5 = np.hstack([_states_at(A1, x0, fixed), np.ones((1, 1))])
        per = {}
        trim = elevon_trim(params, g)
        for T in durations:
            Psi = _deployment_maps(params, f, o, K1, K2, float(T), window)
            metrics = _deployment_metrics(params, Psi, xs, float(T), trim)
            ref = _deployment_metrics(params, Psi, x5, float(T), trim)
            per[f"{T:g}"] = {key: {**_quantiles(vals), "t_deploy_5s": float(ref[key][0])} for key, vals in metrics.items()}
        out["designs"][name] = per
    return out


def _quantiles(values) -> dict:
    q = np.quantile(np.asarray(values, dtype=float), QUANTILES)
    return {f"q{round(100 * p):02d}": float(v) for p, v in zip(QUANTILES, q)}
