"""The jump system of Eq. (1): ``N`` modes and a rate matrix.

``dx = (A_i x + B_i u + G_i w) dt``, ``z = C_i x + D_i u`` in mode
``i = theta(t)``, a Markov chain with rate matrix ``Q``. Any number of modes
``N``, states ``n``, inputs ``m``, disturbances ``q`` and outputs ``p``.
``N = 1`` with ``Q = [[0]]`` is the deterministic problem.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import NamedTuple

import control
import numpy as np

from ..errors import ConfigError
from ..markov import validate_generator

__all__ = ["JumpSystem", "Mode", "validate_generator"]


class Mode(NamedTuple):
    """The matrices of one mode of Eq. (1) (the Note writes ``L`` for ``C``)."""

    A: np.ndarray
    """(n, n) state matrix, 1/s."""
    B: np.ndarray
    """(n, m) control input matrix."""
    G: np.ndarray
    """(n, q) disturbance input matrix."""
    C: np.ndarray
    """(p, n) performance output matrix."""
    D: np.ndarray
    """(p, m) control feedthrough to the performance output."""


def _per_mode(value, N: int, name: str, rows: int | None, cols: int | None) -> tuple:
    """``N`` finite 2-D float arrays from one array (shared) or a sequence of ``N``."""
    try:
        arr = np.array(value, dtype=float)
        mats = [arr] * N if arr.ndim == 2 else list(arr) if arr.ndim == 3 else None
    except (TypeError, ValueError):
        if isinstance(value, (str, bytes)) or not isinstance(value, Sequence):
            raise ConfigError(f"{name}: expected a matrix or a sequence of {N} matrices of numbers, got {type(value).__name__}") from None
        try:
            mats = [np.array(v, dtype=float) for v in value]
        except (TypeError, ValueError):
            raise ConfigError(f"{name}: expected a matrix or a sequence of {N} matrices of numbers") from None
    if mats is None:
        raise ConfigError(f"{name}: expected a 2-D matrix or a sequence of {N} of them, got an array of {np.ndim(value)} dimensions")
    if len(mats) != N:
        raise ConfigError(f"{name}: {len(mats)} matrices given, but Q has {N} modes")
    out = []
    for i, M in enumerate(mats):
        M = np.atleast_2d(np.array(M, dtype=float))
        if M.ndim != 2:
            raise ConfigError(f"{name}: mode {i + 1} is not a 2-D matrix (shape {M.shape})")
        if (rows is not None and M.shape[0] != rows) or (cols is not None and M.shape[1] != cols):
            want = f"({rows if rows is not None else '.'}, {cols if cols is not None else '.'})"
            raise ConfigError(f"{name}: mode {i + 1} has shape {M.shape}, expected {want}")
        if not np.all(np.isfinite(M)):
            raise ConfigError(f"{name}: mode {i + 1} has a non-finite entry")
        M.setflags(write=False)
        out.append(M)
    shapes = {M.shape for M in out}
    if len(shapes) > 1:
        raise ConfigError(f"{name}: the modes have different shapes {sorted(shapes)}")
    return tuple(out)


class JumpSystem:
    """A Markov-jump linear system, Eq. (1) of the Note.

    ``dx = (A_i x + B_i u + G_i w) dt``, ``z = C_i x + D_i u`` in mode ``i``;
    the mode is a Markov chain with rate matrix ``Q``.

    Parameters
    ----------
    A, B, G, C, D : array_like
        Each one 2-D array shared by every mode, or a sequence of ``N`` arrays (one per mode):
        ``A`` (n, n) 1/s, ``B`` (n, m), ``G`` (n, q), ``C`` (p, n), ``D`` (p, m).
    Q : array_like, shape (N, N)
        Rate matrix, 1/s (:func:`validate_generator`); ``[[0]]`` for one mode.

    Raises
    ------
    ConfigError
        Naming the argument: a wrong shape, a non-finite entry, an invalid ``Q``, or a control
        weight ``R_i = D_i^T D_i`` that is not positive definite (every input must be weighted
        in ``z``). A cross term ``D_i^T C_i != 0`` is allowed: the design removes it by the
        change of variables ``u = v - R_i^-1 D_i^T C_i x`` (:meth:`normalized`).

    Example
    -------
    >>> import numpy as np
    >>> sys = JumpSystem(A=[[[0.0, 1.0], [0.0, 0.0]], [[0.0, 1.0], [1.0, 0.0]]], B=[[0.0], [1.0]],
    ...                  G=[[0.0], [1.0]], C=[[1.0, 0.0], [0.0, 0.0]], D=[[0.0], [1.0]],
    ...                  Q=[[-1.0, 1.0], [0.5, -0.5]])
    >>> (sys.N, sys.n, sys.m, sys.q, sys.p)
    (2, 2, 1, 1, 2)
    """

    __slots__ = ("A", "B", "G", "C", "D", "Q")

    def __init__(self, A, B, G, C, D, Q):
        Qa = validate_generator(Q)
        N = Qa.shape[0]
        A_ = _per_mode(A, N, "A", None, None)
        n = A_[0].shape[0]
        if A_[0].shape != (n, n) or n < 1:
            raise ConfigError(f"A: must be square, got shape {A_[0].shape}")
        B_ = _per_mode(B, N, "B", n, None)
        G_ = _per_mode(G, N, "G", n, None)
        C_ = _per_mode(C, N, "C", None, n)
        D_ = _per_mode(D, N, "D", C_[0].shape[0], B_[0].shape[1])
        if B_[0].shape[1] < 1:
            raise ConfigError("B: at least one control input is needed")
        if G_[0].shape[1] < 1:
            raise ConfigError("G: at least one disturbance input is needed")
        for i, Di in enumerate(D_):
            R = Di.T @ Di
            w = np.linalg.eigvalsh(R)
            if not w[0] > 1e-12 * max(w[-1], 1e-300):
                raise ConfigError(f"D: R_{i + 1} = D_{i + 1}^T D_{i + 1} is not positive definite (every control input must appear in z)")
        for name, value in (("A", A_), ("B", B_), ("G", G_), ("C", C_), ("D", D_), ("Q", Qa)):
            object.__setattr__(self, name, value)

    def __setattr__(self, name, value):
        raise AttributeError("JumpSystem is immutable")

    def __repr__(self) -> str:
        return f"JumpSystem(N={self.N}, n={self.n}, m={self.m}, q={self.q}, p={self.p})"

    @property
    def N(self) -> int:
        """Number of modes."""
        return self.Q.shape[0]

    @property
    def n(self) -> int:
        """Number of states."""
        return self.A[0].shape[0]

    @property
    def m(self) -> int:
        """Number of control inputs."""
        return self.B[0].shape[1]

    @property
    def q(self) -> int:
        """Number of disturbance inputs."""
        return self.G[0].shape[1]

    @property
    def p(self) -> int:
        """Number of performance outputs."""
        return self.C[0].shape[0]

    @property
    def modes(self) -> list[Mode]:
        """The modes' matrices, ``[Mode(A_i, B_i, G_i, C_i, D_i)]``."""
        return [Mode(*m) for m in zip(self.A, self.B, self.G, self.C, self.D)]

    def mode(self, i: int) -> control.StateSpace:
        """Mode ``i`` (0-based) as a :class:`control.StateSpace` with inputs ``[w, u]`` and output ``z``."""
        A, B, G, C, D = self.modes[i]
        return control.ss(A, np.hstack([G, B]), C, np.hstack([np.zeros((self.p, self.q)), D]))

    def normalized(self) -> tuple[list[Mode], list[np.ndarray]]:
        """The modes with the cross term removed, and the feedback that removes it.

        With ``R_i = D_i^T D_i`` and ``F_i = R_i^-1 D_i^T C_i``, the input ``u = v - F_i x``
        gives ``A_i - B_i F_i`` and ``C_i - D_i F_i`` with ``D_i^T (C_i - D_i F_i) = 0``
        (the orthogonality ``D^T [D, L] = [R, 0]`` of Sec. III); ``z`` is unchanged. A gain
        ``K'`` of the normalized system is ``K = K' - F_i`` of this one.

        Returns
        -------
        modes : list of Mode
        F : list of (m, n) arrays
        """
        out, F = [], []
        for A, B, G, C, D in self.modes:
            Fi = np.linalg.solve(D.T @ D, D.T @ C)
            if not np.any(Fi):
                Fi = np.zeros_like(Fi)
                out.append(Mode(A, B, G, C, D))
            else:
                Cn = C - D @ Fi
                Cn = Cn - D @ np.linalg.solve(D.T @ D, D.T @ Cn)  # one refinement: D^T C' = 0 to rounding
                out.append(Mode(A - B @ Fi, B, G, Cn, D))
            F.append(Fi)
        return out, F

    def closed_loop(self, gains) -> list[Mode]:
        """Eq. (3): the modes ``(A_i + B_i K_i, 0, G_i, C_i + D_i K_i, 0)`` under ``u = K_i x``."""
        K = self.gains(gains)
        return [Mode(A + B @ k, np.zeros((self.n, 0)), G, C + D @ k, np.zeros((self.p, 0))) for (A, B, G, C, D), k in zip(self.modes, K)]

    def gains(self, gains) -> list[np.ndarray]:
        """Validate state-feedback gains ``u = K_i x``; return one ``(m, n)`` array per mode.

        Parameters
        ----------
        gains : array_like
            A sequence of ``N`` gains (each ``(m, n)``, or ``m n`` entries), or one gain of shape
            ``(m, n)`` (or ``m n`` entries) used in every mode.

        Raises
        ------
        ConfigError
            Named ``gains``: wrong number or shape, or a non-finite entry.
        """
        m, n, N = self.m, self.n, self.N
        try:
            arr = np.array(gains, dtype=float)
        except (TypeError, ValueError):
            arr = None
        if arr is not None and (arr.shape == (m, n) or (arr.ndim == 1 and arr.size == m * n)):
            items = [arr] * N
        elif isinstance(gains, (str, bytes)) or not hasattr(gains, "__len__"):
            raise ConfigError(f"gains: expected a sequence of {N} gains of shape ({m}, {n}), or one such gain")
        elif len(gains) != N:
            raise ConfigError(f"gains: {len(gains)} gains given, but the system has {N} modes (or pass one ({m}, {n}) gain)")
        else:
            items = list(gains)
        out = []
        for i, k in enumerate(items):
            try:
                k = np.array(k, dtype=float)
            except (TypeError, ValueError):
                raise ConfigError(f"gains: mode {i + 1} is not an array of numbers") from None
            if k.ndim > 2 or k.size != m * n or (k.ndim == 2 and k.shape not in ((m, n), (1, m * n))):
                raise ConfigError(f"gains: mode {i + 1} has shape {k.shape}, expected ({m}, {n})")
            if not np.all(np.isfinite(k)):
                raise ConfigError(f"gains: mode {i + 1} has a non-finite entry")
            out.append(k.reshape(m, n))
        return out

    @classmethod
    def from_plants(cls, plants, Q) -> JumpSystem:
        """From per-mode ``(A, B, G, L, D)`` tuples (the Note's :class:`~replication.augmentation.AugmentedPlant`).

        Example
        -------
        >>> from replication.augmentation import augmented_plants
        >>> from replication.parameters import default_parameters
        >>> p = default_parameters()
        >>> JumpSystem.from_plants(augmented_plants(p), p.Q_matrix)
        JumpSystem(N=2, n=4, m=1, q=3, p=2)
        """
        plants = list(plants)
        return cls(*([pl[k] for pl in plants] for k in range(5)), Q)

    @classmethod
    def from_statespace(cls, systems, Q, ncon: int = 1) -> JumpSystem:
        """From python-control state-space models with inputs ``[w, u]`` and output ``z``.

        Parameters
        ----------
        systems : control.StateSpace or sequence of them
            One model shared by every mode, or one per mode; continuous time. The last
            ``ncon`` inputs are the control (python-control's ``hinfsyn`` convention); the
            feedthrough from ``w`` to ``z`` must be zero (Eq. (1)).
        Q : array_like
            Rate matrix, 1/s.
        ncon : int
            Number of control inputs.

        Example
        -------
        >>> import control
        >>> P = control.ss([[-1.0]], [[1.0, 1.0]], [[1.0], [0.0]], [[0.0, 0.0], [0.0, 1.0]])
        >>> JumpSystem.from_statespace(P, [[0.0]])
        JumpSystem(N=1, n=1, m=1, q=1, p=2)
        """
        Qa = validate_generator(Q)
        seq = [systems] * Qa.shape[0] if isinstance(systems, control.StateSpace) else list(systems)
        if not seq or not all(isinstance(s, control.StateSpace) for s in seq):
            raise ConfigError("systems: expected a control.StateSpace or a sequence of them")
        if not (isinstance(ncon, (int, np.integer)) and 1 <= ncon < seq[0].ninputs):
            raise ConfigError(f"ncon: must be an integer between 1 and {seq[0].ninputs - 1} (the last ncon inputs are controls), got {ncon!r}")
        parts = {k: [] for k in "ABGCD"}
        for i, s in enumerate(seq):
            if s.isdtime(strict=True):
                raise ConfigError(f"systems: mode {i + 1} is a discrete-time model; Eq. (1) is in continuous time")
            q = s.ninputs - ncon
            if np.any(np.asarray(s.D)[:, :q]):
                raise ConfigError(f"systems: mode {i + 1} has a feedthrough from w to z; Eq. (1) has none")
            parts["A"].append(s.A)
            parts["B"].append(np.asarray(s.B)[:, q:])
            parts["G"].append(np.asarray(s.B)[:, :q])
            parts["C"].append(s.C)
            parts["D"].append(np.asarray(s.D)[:, q:])
        return cls(parts["A"], parts["B"], parts["G"], parts["C"], parts["D"], Qa)
