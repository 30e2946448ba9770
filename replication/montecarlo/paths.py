"""Sample paths of the jump closed loop (3): the mode process on the grid and the paths, vectorised across paths.

The mode is the chain of Sec. III observed at the grid ``t_k = k h`` and held
between grid points (:func:`sample_modes`: exactly the law of the continuous
chain at ``t_k``); the plant is in mode ``theta_k`` on ``[t_k, t_k+1)``, so jumps
are delayed to the next grid point. :func:`simulate_paths` moves every path by
the exact step maps of :mod:`replication.montecarlo.maps`, the paths grouped by
mode so that each step is one small matrix product per mode.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import NamedTuple

import numpy as np

from ..errors import ConfigError, VerificationError
from ..markov import validate_rate_matrix
from .inputs import check_count, check_gains, check_mode, check_plants, check_rng, grid_steps
from .maps import ModeMaps, input_source, mode_maps, transition_matrix

__all__ = ["FLUSH_EVERY", "FLUSH_RELATIVE", "sample_modes", "PathResult", "simulate_paths"]

FLUSH_EVERY = 64
"""Steps between two flushes of negligible state entries (see :func:`_flush_tiny`)."""

FLUSH_RELATIVE = 1e-120
"""State entries below this fraction of the largest one seen are set to zero."""


def _switch_steps(P: np.ndarray, n_paths: int, n_steps: int, rng: np.random.Generator, theta0: int) -> np.ndarray:
    """Grid indices of the mode switches of each path, shape (rounds, n_paths).

    With two modes the grid chain leaves mode ``i`` for the other one, and
    its sojourn in ``i`` is geometric with success probability
    ``P[i, 1 - i]`` (steps until the first switch, counted from 1): the
    switches are cumulative sums of geometric draws, alternating the
    probability. Row ``r`` holds the step at which the ``r``-th switch takes
    effect; the last row exceeds ``n_steps`` for every path.
    """
    rows = []
    current = np.zeros(n_paths, dtype=np.int64)
    mode = theta0
    active = np.arange(n_paths)
    while active.size:
        nxt = np.full(n_paths, n_steps + 1, dtype=np.int64)
        nxt[active] = current[active] + rng.geometric(P[mode, 1 - mode], size=active.size)
        rows.append(nxt)
        current = nxt
        active = np.flatnonzero(nxt <= n_steps)
        mode = 1 - mode
    return np.array(rows)


def sample_modes(Q, n_paths: int, n_steps: int, step: float, rng: np.random.Generator, theta0: int = 0) -> np.ndarray:
    """Mode paths of the chain of Sec. III observed on the grid ``t_k = k h``.

    Exact at the grid: ``theta[k]`` has the law of ``theta(t_k)`` of the
    continuous chain, consecutive values follow ``P = expm(Q h)``. Sampled by
    geometric sojourns (two modes: the chain can only switch to the other
    mode), vectorised across paths; a few draws per path instead of one per
    step.

    Parameters
    ----------
    Q : array_like, (2, 2)
        Rate matrix, 1/s (``q_ij`` the rate from mode i to j).
    n_paths, n_steps : int
        Paths, and grid steps after ``t_0 = 0``.
    step : float
        ``h``, s.
    rng : numpy.random.Generator
    theta0 : int
        ``theta(0)``: 0 = folded (the Note's mode 1), 1 = open.

    Returns
    -------
    (n_steps + 1, n_paths) int8 array
        ``theta[k, p]`` in {0, 1}.
    """
    n_paths, n_steps = check_count(n_paths, "n_paths"), check_count(n_steps, "n_steps")
    theta0, rng = check_mode(theta0), check_rng(rng)
    S = _switch_steps(transition_matrix(Q, step), n_paths, n_steps, rng, theta0)
    flips = np.zeros((n_steps + 1, n_paths), dtype=np.int8)
    cols = np.arange(n_paths)
    for row in S:
        ok = row <= n_steps
        flips[row[ok], cols[ok]] = 1
    flips[0] = theta0
    return np.bitwise_xor.accumulate(flips, axis=0)


class PathResult(NamedTuple):
    """Sample paths of the closed loop (3).

    Attributes
    ----------
    z_energy : (n_paths,) array
        ``int_0^T |z|^2 dt`` per path (``z = [beta xi, rho delta_ec]``; units of z squared times s).
    w_energy : (n_paths,) array
        ``int_0^T |w|^2 dt`` per path (the exogenous input's units squared times s).
    z_sq : (len(z_at), n_paths) array
        ``|z(t_k)|^2`` at the requested steps (the mode ``theta_k`` applies at ``t_k``).
    z_at : (len(z_at),) int array
        The steps ``k`` of ``z_sq``.
    x : (n_steps + 1, record_paths, n) array
        State trajectories of the first ``record_paths`` paths (empty if none).
    theta : (n_steps + 1, record_paths) int8 array
        Their modes.
    t : (n_steps + 1,) array
        The grid, s.
    """

    z_energy: np.ndarray
    w_energy: np.ndarray
    z_sq: np.ndarray
    z_at: np.ndarray
    x: np.ndarray
    theta: np.ndarray
    t: np.ndarray


class _Kernel(NamedTuple):
    """Row layout of the per-mode step matrices of :func:`simulate_paths`."""

    n: int
    z_rows: slice
    z_lin: int | None
    w_rows: slice | None
    w_lin: int | None
    height: int


def _factor(W: np.ndarray) -> np.ndarray:
    """``R`` with ``R^T R = W`` (rows for the non-negligible eigenvalues only)."""
    lam, V = np.linalg.eigh(W)
    keep = lam > 1e-14 * max(lam.max(), 0.0)
    return np.sqrt(lam[keep])[:, None] * V[:, keep].T


def _affine_layout(maps: ModeMaps, per_path_w: bool):
    """Per-mode factors for a disturbance common to all paths (or a feedback with common ``v``).

    The state is carried as ``[x; 1]``; with ``u`` common, the step energy
    ``[x; u]^T W [x; u] = |R_xx x|^2 + 2 u^T W_ux x + u^T W_uu u`` needs the
    ``n`` rows of ``R_xx`` (``R_xx^T R_xx = W_xx``) and one affine row.
    """
    n = maps.Phi.shape[1]
    Rz = [_factor(W[:n, :n]) for W in maps.Wz]
    Rw = [_factor(W[:n, :n]) for W in maps.Ww] if per_path_w else None
    rz = max(r.shape[0] for r in Rz)
    z_rows = slice(n + 1, n + 1 + rz)
    z_lin = n + 1 + rz
    if per_path_w:
        rw = max(r.shape[0] for r in Rw)
        w_rows, w_lin = slice(z_lin + 1, z_lin + 1 + rw), z_lin + 1 + rw
        height = w_lin + 1
    else:
        w_rows = w_lin = None
        height = z_lin + 1
    return _Kernel(n, z_rows, z_lin, w_rows, w_lin, height), Rz, Rw


def _affine_matrices(maps: ModeMaps, layout: _Kernel, Rz, Rw, u: np.ndarray) -> list[np.ndarray]:
    """``T_i(u)`` with ``T_i(u) [x; 1] = [x_k+1; 1; R_xx^z x; z affine; R_xx^w x; w affine]`` for each mode."""
    n = layout.n
    out = []
    for i in range(2):
        T = np.zeros((layout.height, n + 1))
        T[:n, :n] = maps.Phi[i]
        T[:n, n] = maps.Gamma[i] @ u
        T[n, n] = 1.0
        T[layout.z_rows.start : layout.z_rows.start + Rz[i].shape[0], :n] = Rz[i]
        T[layout.z_lin, :n] = 2 * u @ maps.Wz[i][n:, :n]
        T[layout.z_lin, n] = u @ maps.Wz[i][n:, n:] @ u
        if Rw is not None:
            T[layout.w_rows.start : layout.w_rows.start + Rw[i].shape[0], :n] = Rw[i]
            T[layout.w_lin, :n] = 2 * u @ maps.Ww[i][n:, :n]
            T[layout.w_lin, n] = u @ maps.Ww[i][n:, n:] @ u
        out.append(T)
    return out


def _policy_matrices(maps: ModeMaps) -> tuple[_Kernel, list[np.ndarray]]:
    """``T_i`` with ``T_i [x; u] = [x_k+1; R^z [x; u]; R^w [x; u]]`` for a per-path ``u`` (a policy)."""
    n = maps.Phi.shape[1]
    Rz = [_factor(W) for W in maps.Wz]
    Rw = [_factor(W) for W in maps.Ww]
    rz, rw = max(r.shape[0] for r in Rz), max(r.shape[0] for r in Rw)
    N = maps.Wz.shape[1]
    layout = _Kernel(n, slice(n, n + rz), None, slice(n + rz, n + rz + rw), None, n + rz + rw)
    out = []
    for i in range(2):
        T = np.zeros((layout.height, N))
        T[:n] = np.hstack([maps.Phi[i], maps.Gamma[i]])
        T[n : n + Rz[i].shape[0]] = Rz[i]
        T[n + rz : n + rz + Rw[i].shape[0]] = Rw[i]
        out.append(T)
    return layout, out


class _Columns:
    """Per-path arrays kept in column order, folded paths first: ``[0, nf)`` folded, ``[nf, P)`` open.

    Each mode's block is then one matrix product (the paths "grouped by
    mode"); a mode switch swaps the few misplaced columns between the blocks.
    """

    def __init__(self, state: np.ndarray, theta0: int, S: np.ndarray):
        P = state.shape[1]
        self.state = state
        self.ids = np.arange(P)
        self.theta = np.full(P, theta0, dtype=np.int8)
        self.nf = P if theta0 == 0 else 0
        self.ptr = np.zeros(P, dtype=np.int64)
        self.nxt = S[0].copy()
        self.S = S
        self.ez = np.zeros(P)
        self.ew = np.zeros(P)

    def switch(self, k: int) -> None:
        """Apply the switches taking effect at step ``k`` and regroup the columns."""
        hit = np.flatnonzero(self.nxt == k)
        if not hit.size:
            return
        self.theta[hit] ^= 1
        self.ptr[hit] += 1
        self.nxt[hit] = self.S[self.ptr[hit], self.ids[hit]]
        nf = self.nf - int(np.count_nonzero(hit < self.nf)) + int(np.count_nonzero(hit >= self.nf))
        a = np.flatnonzero(self.theta[:nf] == 1)
        b = nf + np.flatnonzero(self.theta[nf:] == 0)
        self.nf = nf
        if a.size:
            for arr in (self.ids, self.theta, self.ptr, self.nxt, self.ez, self.ew):
                arr[a], arr[b] = arr[b], arr[a]
            self.state[:, a], self.state[:, b] = self.state[:, b], self.state[:, a]

    def in_path_order(self, values: np.ndarray) -> np.ndarray:
        """Column-ordered ``values`` (last axis) back in path order."""
        out = np.empty_like(values)
        out[..., self.ids] = values
        return out


def _flush_tiny(x: np.ndarray, peak: float) -> float:
    """Set to zero the entries of ``x`` below ``FLUSH_RELATIVE`` times the largest seen so far; return that peak.

    A decaying state would otherwise reach subnormal numbers (``e^-800`` after
    100 s at 8 1/s), which slow the arithmetic tenfold; their energy is below
    ``1e-240`` of the peak's.
    """
    peak = max(peak, float(np.max(np.abs(x), initial=0.0)))
    np.putmask(x, np.abs(x) < FLUSH_RELATIVE * peak, 0.0)
    return peak


def simulate_paths(
    plants,
    gains,
    Q,
    w,
    n_paths: int,
    horizon: float,
    step: float,
    rng: np.random.Generator,
    x0=None,
    theta0: int = 0,
    z_at: Sequence[int] = (),
    record_paths: int = 0,
    progress: Callable[[float], None] | None = None,
) -> PathResult:
    """Sample paths of the jump closed loop (3) on the grid, vectorised across paths.

    On step ``k`` every path in mode ``i = theta_k`` moves by the exact
    zero-order-hold map ``x_k+1 = Phi_i x_k + Gamma_i u_k`` and gains the
    exact step energies (:func:`~replication.montecarlo.maps.zoh_maps`); then the mode moves on by the
    grid chain (:func:`sample_modes`, whose random draws it shares: the same
    generator state gives the same mode paths). The paths are kept grouped
    by mode, so that each step is one small matrix product per mode; every
    64 steps state entries below ``1e-120`` of the largest are set to zero
    (:func:`_flush_tiny`: subnormal numbers would slow a decaying run tenfold).

    Parameters
    ----------
    plants : sequence of two AugmentedPlant
        Sec. II.C, folded then open.
    gains : sequence of two gains, or ``{"folded": K_1, "open": K_2}``
        ``u = K_i x`` (each (1, 4)); the same gain twice for RC.
    Q : array_like, (2, 2)
        Rate matrix of the chain, 1/s.
    w : (n_steps, m) array, LinearFeedback, or callable
        The disturbance ``w = [a_zc, Vw_dist_dot, q_dist_dot]``: an array is
        the same deterministic signal for every path, held on each step; a
        :class:`~replication.montecarlo.maps.LinearFeedback` is ``w(t) = F_theta(t) x(t) + v_k`` in
        continuous time; a callable ``policy(k, theta_k, x_k)`` (``theta_k``
        the (n_paths,) modes, ``x_k`` the (n_paths, n) states at ``t_k``)
        returns the (n_paths, m) value held on ``[t_k, t_k+1)``: a causal,
        mode-adapted (sample-and-hold) disturbance.
    n_paths : int
    horizon, step : float
        ``T`` and ``h``, s; ``T`` a multiple of ``h``.
    rng : numpy.random.Generator
    x0 : (n,) or (n_paths, n) array, optional
        Initial state (default 0, as in Eq. (1)).
    theta0 : int
        Initial mode (0 = folded).
    z_at : sequence of int
        Steps ``k`` at which to keep ``|z(t_k)|^2`` of every path.
    record_paths : int
        Keep the whole trajectory of the first ``record_paths`` paths.
    progress : callable, optional
        Called with the fraction done, about a hundred times.

    Returns
    -------
    PathResult
    """
    plants = check_plants(plants)
    K = check_gains(gains, plants)
    Qa = validate_rate_matrix(Q)
    n_paths = check_count(n_paths, "n_paths")
    n_steps = grid_steps(horizon, step)
    theta0, rng = check_mode(theta0), check_rng(rng)
    n, m = plants[0].A.shape[0], plants[0].G.shape[1]
    F, inputs, policy = input_source(w, n_steps, m, n)
    z_at = np.asarray(sorted(set(int(k) for k in z_at)), dtype=np.int64)
    if z_at.size and (z_at[0] < 0 or z_at[-1] > n_steps):
        raise ConfigError(f"z_at: steps must lie in 0..{n_steps}, got {z_at[0]}..{z_at[-1]}")
    if isinstance(record_paths, bool) or not isinstance(record_paths, (int, np.integer)) or not 0 <= record_paths <= n_paths:
        raise ConfigError(f"record_paths: must be an integer in 0..n_paths, got {record_paths!r}")
    state = np.zeros((n + 1, n_paths))
    state[n] = 1.0
    if x0 is not None:
        x0 = np.asarray(x0, dtype=float)
        if x0.shape not in ((n,), (n_paths, n)) or not np.all(np.isfinite(x0)):
            raise ConfigError(f"x0: must be a finite ({n},) or ({n_paths}, {n}) array, got shape {x0.shape}")
        state[:n] = x0.T if x0.ndim == 2 else x0[:, None]
    S = _switch_steps(transition_matrix(Qa, step), n_paths, n_steps, rng, theta0)
    maps = mode_maps(plants, K, step, F)
    per_path_w = policy is not None or maps.feedback
    if policy is None:
        layout, Rz, Rw = _affine_layout(maps, per_path_w)
        T_of = {}
    else:
        layout, T_pol = _policy_matrices(maps)
    if policy is None:  # two buffers of the step's rows: the state [x; 1] is the top of the current one
        buffers = [np.empty((layout.height, n_paths)), np.empty((layout.height, n_paths))]
        buffers[0][: n + 1] = state
        state = buffers[0][: n + 1]
    else:
        buffers = [np.empty((layout.height, n_paths))]
    current = 0
    cols = _Columns(state, theta0, S)
    common_w = 0.0
    z_sq = np.zeros((z_at.size, n_paths))
    z_pos = {int(k): j for j, k in enumerate(z_at)}
    xr = np.zeros((n_steps + 1, record_paths, n))
    thr = np.zeros((n_steps + 1, record_paths), dtype=np.int8)
    tick = max(1, n_steps // 100)
    peak = 0.0
    for k in range(n_steps + 1):
        if record_paths or k in z_pos:
            x_paths = cols.in_path_order(cols.state[:n])
            th_paths = cols.in_path_order(cols.theta)
            if record_paths:
                xr[k], thr[k] = x_paths[:, :record_paths].T, th_paths[:record_paths]
            if k in z_pos:
                z = np.where(th_paths.astype(bool), maps.C[1] @ x_paths, maps.C[0] @ x_paths)
                z_sq[z_pos[k]] = np.einsum("ip,ip->p", z, z)
        if k == n_steps:
            break
        nf = cols.nf
        if policy is not None:
            u = np.asarray(policy(k, cols.in_path_order(cols.theta), cols.in_path_order(cols.state[:n]).T), dtype=float)
            if u.shape != (n_paths, m):
                raise ConfigError(f"w: the policy must return an ({n_paths}, {m}) array, got {u.shape} at step {k}")
            inp = np.vstack([cols.state[:n], u[cols.ids].T])
            T0, T1 = T_pol
            out = buffers[0]
        else:
            uk = inputs[k]
            key = uk.tobytes()
            if key not in T_of:
                if len(T_of) > 64:
                    T_of.clear()
                T_of[key] = _affine_matrices(maps, layout, Rz, Rw, uk)
            T0, T1 = T_of[key]
            inp = cols.state
            out = buffers[1 - current]
            if not per_path_w:
                common_w += step * float(uk @ uk)
        np.matmul(T0, inp[:, :nf], out=out[:, :nf])
        np.matmul(T1, inp[:, nf:], out=out[:, nf:])
        zr = out[layout.z_rows]
        cols.ez += np.einsum("ip,ip->p", zr, zr)
        if layout.z_lin is not None:
            cols.ez += out[layout.z_lin]
        if per_path_w:
            wr = out[layout.w_rows]
            cols.ew += np.einsum("ip,ip->p", wr, wr)
            if layout.w_lin is not None:
                cols.ew += out[layout.w_lin]
        if policy is None:
            current = 1 - current
            cols.state = out[: n + 1]
        else:
            cols.state[:n] = out[:n]
        cols.switch(k + 1)
        if (k + 1) % FLUSH_EVERY == 0:
            peak = _flush_tiny(cols.state[:n], peak)
        if progress is not None and (k + 1) % tick == 0:
            progress((k + 1) / n_steps)
    ez, ew = cols.in_path_order(cols.ez), cols.in_path_order(cols.ew)
    if not per_path_w:
        ew[:] = common_w
    if not (np.all(np.isfinite(ez)) and np.all(np.isfinite(ew))):
        raise VerificationError("simulate_paths: non-finite energies (an unstable closed loop or a diverging policy)")
    return PathResult(ez, ew, z_sq, z_at, xr, thr, np.arange(n_steps + 1) * step)
