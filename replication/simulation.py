"""Sec. IV.B: time responses through the wing deployment (Figs. 1b and 1c).

The scenario, as the Note describes it: the closed loop of Sec. II.C starts
folded at ``x_0 = [V_w0, 0, 0, 0]``, ``V_w0 = alpha_0 pi/180`` (as printed;
see :class:`~replication.parameters.Reading`), with a zero acceleration
command. The wings open at ``t_d = 5 s`` over a deployment time ``T``
(0.1 s nominal), during which plant, controller gains, the lift and pitch
disturbance steps (18 ft/s^2, 0.56) and the 1-g command are interpolated
linearly from their folded to their open values.

The linear time-varying system is integrated with an exponential
integrator on a uniform grid that has ``t_d`` and ``t_d + T`` as nodes:
exact for the frozen (constant) phases, second order (midpoint, with
:data:`WINDOW_SUBSTEPS` substeps per step) inside the deployment window.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from scipy.linalg import expm

from .augmentation import DEG, augmented_plant
from .parameters import MODES, Parameters

__all__ = [
    "STEP",
    "WINDOW_SUBSTEPS",
    "Response",
    "deployment_fraction",
    "exogenous_input",
    "initial_state",
    "elevon_trim",
    "mode_system",
    "step_maps",
    "taylor_degree",
    "expm_stack",
    "homogeneous",
    "compose",
    "window_maps",
    "affine_orbit",
    "simulate",
    "metrics",
    "duration_study",
]

STEP = 1e-3
"""Integration step, s."""

WINDOW_SUBSTEPS = 8
"""Midpoint substeps per step inside the deployment window (error below 1e-5 of the peak: tested against Radau)."""


class Response(NamedTuple):
    """A simulated response.

    Attributes
    ----------
    t : numpy.ndarray
        Time, s.
    x : numpy.ndarray, shape (len(t), 4)
        State ``[V_w (ft/s), q (rad/s), delta_e (rad), xi (ft/s)]``.
    alpha_deg : numpy.ndarray
        Angle of attack ``V_w / U_0`` in degrees (``U_0`` interpolated).
    elevon_deg : numpy.ndarray
        Elevon angle ``delta_e`` in degrees.
    elevon_trim_deg : float
        The elevon's trim, deg: its final steady value (:func:`elevon_trim`);
        NaN when it is not given.
    """

    t: np.ndarray
    x: np.ndarray
    alpha_deg: np.ndarray
    elevon_deg: np.ndarray
    elevon_trim_deg: float = float("nan")


def deployment_fraction(t, t_deploy: float, duration: float):
    """Fraction ``s(t)`` of the deployment completed: 0 before ``t_deploy``, 1 after ``t_deploy + duration``."""
    return np.clip((np.asarray(t, dtype=float) - t_deploy) / duration, 0.0, 1.0)


def exogenous_input(params: Parameters, s: float) -> np.ndarray:
    """``w = [a_zc, Vw_dist_dot, q_dist_dot]`` at deployment fraction ``s`` (ft/s^2, ft/s^2, rad/s^2)."""
    sign = -1.0 if params.reading.command_sign == "minus_1g" else 1.0
    return s * np.array([sign * params.g, params.lift_step, params.pitch_step])


def initial_state(params: Parameters) -> np.ndarray:
    """``x_0 = [V_w0, 0, 0, 0]`` per the reading of ``V_w0`` (Sec. IV.B).

    The printed ``V_w0 = alpha_0 pi/180`` goes to the first state whatever it is
    (``V_w``, or ``alpha`` under that reading, where it is exactly ``alpha_0``).
    """
    alpha0 = params.alpha0_deg * np.pi / 180.0
    vw0 = alpha0 if params.reading.initial_vw == "alpha0_rad" else params.mode("folded").U0 * alpha0
    return np.array([vw0, 0.0, 0.0, 0.0])


def elevon_trim(params: Parameters, gains: dict) -> float:
    """The elevon's trim: its final steady value after the deployment, deg.

    The equilibrium ``x_inf = -(A_2 + B K_2)^-1 G_2 w(1)`` of the open-wing
    closed loop under the final inputs (1-g command, both disturbance steps),
    computed exactly rather than read off the end of a simulation (the
    slowest closed loop has not settled by the end of the window). The
    integrator state ``xi`` holds ``a_z`` at the command, so ``V_w``, ``q``
    and ``delta_e`` at the equilibrium solve three equations of the plant
    alone: the trim is the same for every stabilising gain with this
    structure, a deflection that no design spends or saves.

    Parameters
    ----------
    params : Parameters
    gains : dict
        Mode gains ``{"folded": K_1, "open": K_2}``; only ``K_2`` enters.

    Returns
    -------
    float
        The trim deflection in degrees (NaN if ``A_2 + B K_2`` is singular).
    """
    o = augmented_plant(params, "open", full_exogenous=True)
    K2 = np.asarray(gains["open"], dtype=float).reshape(1, -1)
    try:
        x_inf = -np.linalg.solve(o.A + o.B @ K2, o.G @ exogenous_input(params, 1.0))
    except np.linalg.LinAlgError:
        return float("nan")
    return float(x_inf[2] if params.reading.elevon_unit == "deg" else np.degrees(x_inf[2]))


def mode_system(params: Parameters, f, o, K1, K2, s) -> tuple[np.ndarray, np.ndarray]:
    """Closed-loop ``(A(s) + B K(s), G(s) w(s))`` at deployment fraction ``s`` (linear interpolation).

    ``s`` a number, or an array of fractions: then stacks ``(len(s), n, n)`` and ``(len(s), n)``.
    """
    sa = np.asarray(s, dtype=float)
    k = sa[..., None, None]
    A = (1 - k) * f.A + k * o.A + f.B @ ((1 - k) * K1 + k * K2)
    G = (1 - k) * f.G + k * o.G
    return A, (G @ exogenous_input(params, 1.0)) * sa[..., None]  # w(s) = s w(1)


def step_maps(A: np.ndarray, f: np.ndarray, h: float) -> tuple[np.ndarray, np.ndarray]:
    """Exact map over ``h`` of ``x' = A x + f`` (``f`` constant): ``x -> Phi x + gamma``.

    ``A`` may be a stack ``(k, n, n)`` with ``f`` a stack ``(k, n)``: the maps of every substep of
    the deployment window at once (:func:`expm_stack`).
    """
    n = A.shape[-1]
    M = np.zeros(A.shape[:-2] + (n + 1, n + 1))
    M[..., :n, :n] = A
    M[..., :n, n] = f
    E = expm(M * h) if M.ndim == 2 else expm_stack(M * h)
    return E[..., :n, :n], E[..., :n, n]


EXPM_TAYLOR = 18
"""Largest degree of the Taylor polynomial of :func:`expm_stack`, after scaling to a norm of at most 1/2."""

EXPM_REMAINDER = 0.5 ** (EXPM_TAYLOR + 1) / math.factorial(EXPM_TAYLOR + 1)
"""Bound on the Taylor remainder of :func:`expm_stack` (``0.5^19 / 19! ~ 2e-23``, far below rounding): the degree
is the smallest at which ``theta^(m+1) / (m+1)!`` is below it, ``theta`` the stack's scaled 1-norm."""


def taylor_degree(theta: float) -> int:
    """The smallest Taylor degree ``m <= EXPM_TAYLOR`` with ``theta^(m+1) / (m+1)! <= EXPM_REMAINDER``.

    A function of the 1-norm ``theta`` alone, so the degree (and with it every rounding of
    :func:`expm_stack`) is determined by the data. The substeps of the deployment window have
    norms of about 1e-2: degree 8 instead of 18.

    Example
    -------
    >>> taylor_degree(0.5), taylor_degree(1e-2), taylor_degree(0.0)
    (18, 8, 0)
    """
    term, m = 1.0, 0
    while m < EXPM_TAYLOR and term * theta / (m + 1) > EXPM_REMAINDER:
        m += 1
        term *= theta / m
    return m


def expm_stack(M: np.ndarray) -> np.ndarray:
    """``expm`` of every matrix of a stack ``(k, n, n)``: scaling and squaring with a Taylor polynomial, vectorized.

    One scaling ``2^-s`` for the whole stack (``s`` from its largest 1-norm, so that every scaled
    matrix has a norm ``theta`` of at most 1/2), the Taylor polynomial of degree
    :func:`taylor_degree` of ``theta`` by Horner's rule, then ``s`` squarings: the same
    operations on every matrix, so the maps are a deterministic function of the data (scipy's
    ``expm`` one call at a time cost 70 % of the simulations, measured).

    Example
    -------
    >>> import numpy as np
    >>> from scipy.linalg import expm
    >>> M = np.array([[[0.0, 1.0], [-2.0, -3.0]], [[1.0, 0.0], [0.0, 2.0]]])
    >>> bool(np.allclose(expm_stack(M), [expm(m) for m in M], rtol=1e-14, atol=1e-14))
    True
    """
    norm = float(np.max(np.abs(M).sum(axis=-2))) if M.size else 0.0
    s = max(0, int(np.ceil(np.log2(norm / 0.5)))) if norm > 0.5 else 0
    X = M / 2.0**s
    degree = taylor_degree(norm / 2.0**s)
    eye = np.broadcast_to(np.eye(M.shape[-1]), M.shape)
    E = eye + X / degree if degree else np.array(eye)
    for k in range(degree - 1, 0, -1):
        E = eye + (X @ E) / k
    for _ in range(s):
        E = E @ E
    return E


def homogeneous(Phi: np.ndarray, gam: np.ndarray) -> np.ndarray:
    """The map ``x -> Phi x + gam`` acting on ``[x; 1]``: ``[[Phi, gam], [0, 1]]`` (stacks too)."""
    n = Phi.shape[-1]
    E = np.zeros(Phi.shape[:-2] + (n + 1, n + 1))
    E[..., :n, :n], E[..., :n, n], E[..., n, n] = Phi, gam, 1.0
    return E


def compose(E: np.ndarray) -> np.ndarray:
    """The product ``E_{m-1} ... E_1 E_0`` of the maps ``E[..., j, :, :]`` applied in the order ``j = 0, 1, ...``.

    By pairwise products (``log2 m`` stacked products instead of ``m`` one by one); a fixed
    order, so the product is a deterministic function of the maps.

    Example
    -------
    >>> import numpy as np
    >>> E = np.random.default_rng(0).normal(size=(5, 3, 3))
    >>> bool(np.allclose(compose(E), E[4] @ E[3] @ E[2] @ E[1] @ E[0], rtol=1e-13))
    True
    """
    while E.shape[-3] > 1:
        m = E.shape[-3]
        even = m - m % 2
        pairs = E[..., 1:even:2, :, :] @ E[..., 0:even:2, :, :]
        E = np.concatenate([pairs, E[..., even:, :, :]], axis=-3) if m % 2 else pairs
    return E[..., 0, :, :]


def window_maps(params: Parameters, f, o, K1, K2, starts, t_deploy: float, duration: float, step: float = STEP) -> np.ndarray:
    """Homogeneous maps (:func:`homogeneous`) of the steps ``[t, t + step]``, ``t`` in ``starts``, inside the deployment window.

    Each is the composition (:func:`compose`) of :data:`WINDOW_SUBSTEPS` exact substeps of the
    closed loop frozen at its midpoint fraction (:func:`mode_system`): the integrator of
    :func:`simulate` and of the random-deployment study (``replication.montecarlo``).

    Returns
    -------
    (len(starts), n + 1, n + 1) array
        ``n`` the number of states of the augmented plant.
    """
    size = f.A.shape[0] + 1
    h = step / WINDOW_SUBSTEPS
    mids = (np.asarray(starts, dtype=float)[:, None] + (np.arange(WINDOW_SUBSTEPS) + 0.5) * h).ravel()
    if not mids.size:
        return np.zeros((0, size, size))
    E = homogeneous(*step_maps(*mode_system(params, f, o, K1, K2, deployment_fraction(mids, t_deploy, duration)), h))
    return compose(E.reshape(-1, WINDOW_SUBSTEPS, size, size))


ORBIT_BLOCK = 128
"""Steps of a frozen phase advanced at once by :func:`affine_orbit` (its powers ``Phi^j`` are formed up to this ``j``)."""


def affine_orbit(Phi: np.ndarray, gam: np.ndarray, x0: np.ndarray, count: int, block: int = ORBIT_BLOCK) -> np.ndarray:
    """The ``count`` states after ``x0`` of ``x_{k+1} = Phi x_k + gam``, in blocks of ``block`` steps.

    Within a block from ``x_b``, ``x_{b+j} = Phi^j x_b + c_j`` with ``c_j = sum_{i<j} Phi^i gam``:
    the powers and offsets are formed once (``block`` products), then each block is one stacked
    product. The recurrence of a frozen phase costs a Python step per ``block`` steps instead of
    one per step; the states agree with the step-by-step recurrence to rounding.

    Parameters
    ----------
    Phi : (n, n) array
        Map of one step.
    gam : (n,) array
        Offset of one step.
    x0 : (n,) array
        The state before the first step.
    count : int
        Steps.
    block : int
        Steps per block.

    Returns
    -------
    (count, n) array
        ``x_1, ..., x_count``.

    Example
    -------
    >>> import numpy as np
    >>> Phi, gam = np.array([[0.5, 0.0], [0.1, 0.9]]), np.array([1.0, 0.0])
    >>> x, xs = np.zeros(2), []
    >>> for _ in range(5):
    ...     x = Phi @ x + gam
    ...     xs.append(x)
    >>> bool(np.allclose(affine_orbit(Phi, gam, np.zeros(2), 5, block=2), xs, rtol=1e-15, atol=1e-15))
    True
    """
    n = Phi.shape[0]
    size = max(1, min(block, count))
    powers, offsets = np.empty((size, n, n)), np.empty((size, n))
    powers[0], offsets[0] = Phi, gam
    for j in range(1, size):
        powers[j] = Phi @ powers[j - 1]
        offsets[j] = Phi @ offsets[j - 1] + gam
    out = np.empty((count, n))
    x = np.asarray(x0, dtype=float)
    for start in range(0, count, size):
        m = min(size, count - start)
        out[start : start + m] = powers[:m] @ x + offsets[:m]
        x = out[start + m - 1]
    return out


def simulate(params: Parameters, gains: dict, duration: float | None = None, t_end: float | None = None, step: float = STEP) -> Response:
    """Simulate the Sec. IV.B scenario for the gains ``{"folded": K_1, "open": K_2}``.

    Parameters
    ----------
    params : Parameters
    gains : dict
        Mode gains, each (1, 4) or (4,), ``u = K x``.
    duration : float, optional
        Deployment duration ``T``, s (default ``params.duration``).
    t_end : float, optional
        Final time, s (default the end of the Figs. 1b-1c window).
    step : float
        Integration step, s; ``t_deploy`` and ``t_deploy + T`` must be nodes.
    """
    T = params.duration if duration is None else float(duration)
    t_end = params.plot_window[1] if t_end is None else float(t_end)
    td = params.t_deploy
    for name, value in (("t_deploy", td), ("duration", T), ("t_end", t_end)):
        if abs(value / step - round(value / step)) > 1e-9:
            raise ValueError(f"{name}: {value} s is not a multiple of the step {step} s")
    f, o = (augmented_plant(params, mode, full_exogenous=True) for mode in MODES)
    K1 = np.asarray(gains["folded"], dtype=float).reshape(1, -1)
    K2 = np.asarray(gains["open"], dtype=float).reshape(1, -1)
    nsteps = int(round(t_end / step))
    t = np.arange(nsteps + 1) * step
    x = np.empty((nsteps + 1, 4))
    x[0] = initial_state(params)
    # frozen phases: one exact map each; the deployment window: one composed map per step
    maps = {s: step_maps(*mode_system(params, f, o, K1, K2, s), step) for s in (0.0, 1.0)}
    s_mid = deployment_fraction(t[:-1] + step / 2, td, T)
    k_window = np.flatnonzero((s_mid > 0.0) & (s_mid < 1.0))
    W = window_maps(params, f, o, K1, K2, t[k_window], td, T, step)
    Phis, gams = W[:, :4, :4], W[:, :4, 4]
    phase = np.where(s_mid >= 1.0, 1, 0)  # per step: 0 folded, 1 open (frozen), 2 in the window
    phase[k_window] = 2
    cuts = np.flatnonzero(np.diff(phase)) + 1
    j = 0  # the window's next step
    for a, b in zip(np.r_[0, cuts], np.r_[cuts, nsteps]) if nsteps else ():
        if phase[a] < 2:
            x[a + 1 : b + 1] = affine_orbit(*maps[float(phase[a])], x[a], int(b - a))
            continue
        for k in range(a, b):
            x[k + 1] = Phis[j] @ x[k] + gams[j]
            j += 1
    s_all = deployment_fraction(t, td, T)
    r = params.reading
    if r.first_state == "alpha":
        alpha = x[:, 0] * DEG
    else:
        alpha = np.degrees(x[:, 0] / ((1 - s_all) * params.mode("folded").U0 + s_all * params.mode("open").U0))
    elevon = x[:, 2] if r.elevon_unit == "deg" else np.degrees(x[:, 2])
    return Response(t, x, alpha, elevon, elevon_trim(params, gains))


def metrics(params: Parameters, response: Response) -> dict:
    """Per-response figures after deployment (``t >= t_deploy``).

    The elevon's effort is measured four ways (see
    :data:`replication.published.EFFORT_MEASURES`), with ``delta_e,trim`` the
    trim of :func:`elevon_trim` (its final steady value; before the
    deployment the elevon rests at zero, so ``elevon_peak_deg`` is also its
    peak deviation from the value before deployment).

    Parameters
    ----------
    params : Parameters
    response : Response
        A response of :func:`simulate`.

    Returns
    -------
    dict
        ``alpha_peak_excursion_deg``: ``max |alpha(t) - alpha(t_d)|``, deg;
        ``elevon_peak_deg``: ``max |delta_e(t)|``, deg;
        ``elevon_energy``: ``int delta_e^2 dt`` over ``[t_d, t_end]``, rad^2 s;
        ``elevon_trim_deg``: ``delta_e,trim``, deg;
        ``elevon_peak_deviation_deg``: ``max |delta_e(t) - delta_e,trim|``, deg;
        ``elevon_deviation_energy``: ``int (delta_e - delta_e,trim)^2 dt`` over ``[t_d, t_end]``, rad^2 s.
    """
    after = response.t >= params.t_deploy - 1e-12
    t = response.t[after]
    alpha = response.alpha_deg[after]
    elevon = response.elevon_deg[after]
    trim = float(response.elevon_trim_deg)
    de = np.radians(elevon)
    return {
        "alpha_peak_excursion_deg": float(np.max(np.abs(alpha - alpha[0]))),
        "elevon_peak_deg": float(np.max(np.abs(elevon))),
        "elevon_energy": float(np.trapezoid(de**2, t)),
        "elevon_trim_deg": trim,
        "elevon_peak_deviation_deg": float(np.max(np.abs(elevon - trim))),
        "elevon_deviation_energy": float(np.trapezoid((de - np.radians(trim)) ** 2, t)),
    }


def duration_study(params: Parameters, designs_gains: dict, durations=None) -> dict:
    """Metrics per design for every deployment duration (default ``params.durations``, s).

    Returns ``{design: {f"{T:g}": metrics}}``.
    """
    durations = params.durations if durations is None else durations
    return {name: {f"{T:g}": metrics(params, simulate(params, gains, duration=T)) for T in durations} for name, gains in designs_gains.items()}
