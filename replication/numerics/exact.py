"""Exact rational arithmetic for the certificates (python-flint).

A floating-point number is an exact dyadic rational, so a matrix computed in
floating point (a Lyapunov variable, a gain, a dual multiplier) is an exact
matrix of rationals. Every certificate of the package is checked on those exact
numbers with the problem data taken as given (each float exactly): sums,
products and the positive-definiteness tests are done in exact rational
arithmetic by FLINT, so no rounding error has to be argued and no solver has
to be trusted. A certificate that passes here is a proof about the data as
stored in memory.

:class:`Exact` wraps :class:`flint.fmpq_mat` with the operators the LMI
formulas use (``@``, ``+``, ``-``, scalar ``*`` and ``/``, ``.T``), so the
same formula can be evaluated on numpy arrays, on cvxpy expressions and on
exact matrices.

Example
-------
>>> import numpy as np
>>> from replication.numerics.exact import exact, positive_definite
>>> positive_definite(exact(np.array([[2.0, 1.0], [1.0, 1e-300]])))
False
"""

from __future__ import annotations

from fractions import Fraction

import flint
import numpy as np

__all__ = ["Exact", "exact", "scalar", "positive_definite", "positive_semidefinite", "trace", "identity", "zeros", "block", "null_space"]


def scalar(x) -> flint.fmpq:
    """The exact rational value of a float, an int or a :class:`fractions.Fraction`."""
    if isinstance(x, flint.fmpq):
        return x
    if isinstance(x, Fraction):
        return flint.fmpq(x.numerator, x.denominator)
    if isinstance(x, (int, np.integer)):
        return flint.fmpq(int(x))
    num, den = float(x).as_integer_ratio()  # raises on inf and nan
    return flint.fmpq(num, den)


class Exact:
    """An exact rational matrix with numpy-like operators (``@``, ``+``, ``-``, ``*``, ``/``, ``.T``)."""

    __slots__ = ("m",)

    def __init__(self, m: flint.fmpq_mat):
        self.m = m

    @property
    def shape(self) -> tuple[int, int]:
        return (self.m.nrows(), self.m.ncols())

    @property
    def T(self) -> Exact:
        return Exact(self.m.transpose())

    def __matmul__(self, other: Exact) -> Exact:
        return Exact(self.m * other.m)

    def __add__(self, other) -> Exact:
        if isinstance(other, int) and other == 0:
            return self
        return Exact(self.m + other.m)

    __radd__ = __add__

    def __sub__(self, other: Exact) -> Exact:
        return Exact(self.m - other.m)

    def __neg__(self) -> Exact:
        return Exact(-self.m)

    def __mul__(self, s) -> Exact:
        return Exact(scalar(s) * self.m)

    __rmul__ = __mul__

    def __truediv__(self, s) -> Exact:
        return Exact(self.m * (1 / scalar(s)))

    def inv(self) -> Exact:
        return Exact(self.m.inv())

    def is_zero(self) -> bool:
        return all(e == 0 for e in self.m.entries())

    def to_float(self) -> np.ndarray:
        r, c = self.shape
        return np.array([float(e) for e in self.m.entries()], dtype=float).reshape(r, c)


def exact(M) -> Exact:
    """The exact value of a float matrix (each entry the dyadic rational it stores); an :class:`Exact` is returned as it is."""
    if isinstance(M, Exact):
        return M
    A = np.atleast_2d(np.asarray(M, dtype=float))
    if not np.all(np.isfinite(A)):
        raise ValueError("exact: a non-finite entry has no rational value")
    r, c = A.shape
    return Exact(flint.fmpq_mat(r, c, [scalar(v) for v in A.ravel()]))


def trace(M) -> flint.fmpq:
    """Exact trace."""
    n = min(M.shape)
    return sum((M.m[i, i] for i in range(n)), flint.fmpq(0))


def identity(n: int, value=1) -> Exact:
    """``value * I_n``, exactly."""
    v = scalar(value)
    return Exact(flint.fmpq_mat(n, n, [v if i == j else flint.fmpq(0) for i in range(n) for j in range(n)]))


def zeros(r: int, c: int) -> Exact:
    """The exact ``(r, c)`` zero matrix."""
    return Exact(flint.fmpq_mat(r, c))


def block(rows) -> Exact:
    """Assemble a block matrix of :class:`Exact` blocks (rows of equal heights)."""
    entries: list = []
    height = [r[0].shape[0] for r in rows]
    width = sum(b.shape[1] for b in rows[0])
    for row, h in zip(rows, height):
        lists = [b.m.tolist() for b in row]
        for k in range(h):
            for lst in lists:
                entries.extend(lst[k])
    return Exact(flint.fmpq_mat(sum(height), width, entries))


def null_space(M: Exact) -> Exact:
    """An exact basis of the null space of ``M`` (columns), each column scaled by a power of two
    to a norm between 1/2 and 1 (exact, and well scaled in floating point)."""
    numer, _ = M.m.numer_denom()
    basis, nullity = numer.nullspace()
    rows = basis.tolist()
    cols = []
    for j in range(nullity):
        col = [int(rows[i][j]) for i in range(len(rows))]  # integers (the fraction-free basis), possibly beyond the float range
        norm = max(abs(v) for v in col)
        shift = (norm - 1).bit_length() if norm > 1 else 0  # ceil(log2(norm)), exactly
        cols.append([flint.fmpq(v, 2**shift) for v in col])
    r = M.shape[1]
    return Exact(flint.fmpq_mat(r, nullity, [cols[j][i] for i in range(r) for j in range(nullity)]))


BALL_PRECISIONS = (128, 512)
"""Precisions (bits) at which :func:`positive_definite` first tries to decide in ball arithmetic, in turn."""


def _ldl_in_balls(rows: list, prec: int) -> bool | None:
    """The sign pattern of the pivots of ``M = L D L^T`` (no pivoting) enclosed in Arb balls at ``prec`` bits.

    Every ball holds the exact pivot computed from the exact entries (ball arithmetic is rigorous),
    so ``True`` (every pivot ball is positive) proves ``M`` positive definite, and ``False`` (a
    pivot ball is negative after positive ones) proves it is not; ``None``: a ball contains 0.
    """
    old = flint.ctx.prec
    flint.ctx.prec = prec
    try:
        a = [[flint.arb(v) for v in r] for r in rows]
        n = len(a)
        for k in range(n):
            d = a[k][k]
            if not d > 0:
                return False if d < 0 else None
            row = a[k]
            inv = 1 / d
            for i in range(k + 1, n):
                if row[i] == 0:  # an exact zero (a ball of radius 0): nothing to eliminate
                    continue
                f = row[i] * inv
                ai = a[i]
                for j in range(i, n):
                    ai[j] -= f * row[j]
        return True
    finally:
        flint.ctx.prec = old


def positive_definite(M: Exact) -> bool:
    """True iff the symmetric exact matrix ``M`` is positive definite.

    First in ball arithmetic (:func:`_ldl_in_balls` at :data:`BALL_PRECISIONS`): the pivots of
    ``L D L^T`` enclosed in Arb balls decide whenever no ball contains 0, a proof as exact as the
    rational one and much faster on large matrices with long entries. Otherwise Sylvester's
    criterion, exactly: the fraction-free (Bareiss) LU factorisation of the integer matrix
    ``d M`` (``d > 0`` the common denominator) has the leading principal minors on the diagonal
    of ``U`` when no row exchange is needed; a row exchange means a zero leading minor, so ``M``
    is not positive definite.

    Raises
    ------
    ValueError
        If ``M`` is not square or not exactly symmetric.
    """
    n, c = M.shape
    if n != c:
        raise ValueError("positive_definite: the matrix is not square")
    if M.m != M.m.transpose():
        raise ValueError("positive_definite: the matrix is not exactly symmetric")
    if n == 0:
        return True
    rows = M.m.tolist()
    for prec in BALL_PRECISIONS:
        decided = _ldl_in_balls(rows, prec)
        if decided is not None:
            return decided
    numer, _ = M.m.numer_denom()  # M = numer / d with d > 0
    P, _, _, U = numer.fflu()
    if P != flint.fmpz_mat(n, n, [int(i == j) for i in range(n) for j in range(n)]):
        return False
    return all(U[k, k] > 0 for k in range(n))


def positive_semidefinite(M: Exact) -> bool:
    """True iff the symmetric exact matrix ``M`` is positive semidefinite, decided exactly.

    The kernel ``K`` of ``M`` is computed exactly (:func:`null_space`), and ``M`` is positive
    semidefinite iff ``P^T M P`` is positive definite for ``P`` a basis of the orthogonal
    complement of ``K`` (for ``x = P a + K b``, ``x^T M x = a^T P^T M P a``, and ``P^T M P`` is
    nonsingular). So a singular matrix is decided as exactly as a definite one, provided its
    kernel is exact: a float matrix whose kernel is only approximate is not semidefinite.

    Example
    -------
    >>> import numpy as np
    >>> positive_semidefinite(exact(np.array([[1.0, 1.0], [1.0, 1.0]]))), positive_semidefinite(exact(np.array([[1.0, 2.0], [2.0, 1.0]])))
    (True, False)
    """
    kernel = null_space(M)
    if kernel.shape[1] == 0:
        return positive_definite(M)
    complement = null_space(kernel.T)
    if complement.shape[1] == 0:
        return True  # M = 0
    return positive_definite(complement.T @ M @ complement)
