"""Subpackages whose public names are loaded on first use (PEP 562).

``replication.montecarlo`` and ``replication.sweeps`` re-export the names of
their modules; importing every module when the package is imported would load
cvxpy and python-control (about 1.5 s) for a command line that only builds its
parser or rejects a bad input. :func:`exports` gives such a package a module
``__getattr__`` that imports the module holding a name when the name is first
asked for (``from replication.sweeps import sweep`` works as before).
"""

from __future__ import annotations

import importlib

__all__ = ["exports"]


def exports(package: str, table: dict[str, tuple[str, ...]]):
    """``(__getattr__, __dir__, __all__)`` for ``package``, from ``{module: names}``.

    Parameters
    ----------
    package : str
        The package's ``__name__``.
    table : dict
        For each module, relative to the package (``".study"``, ``"..progress"``),
        the names it provides, in the order ``__all__`` lists them.

    Returns
    -------
    tuple
        A module-level ``__getattr__`` (an unknown name raises
        :class:`AttributeError`), ``__dir__`` and the list ``__all__``.

    Example
    -------
    >>> getattr_, dir_, all_ = exports("replication", {".published": ("TABLE1",)})
    >>> all_
    ['TABLE1']
    """
    where = {name: module for module, names in table.items() for name in names}

    def __getattr__(name: str):
        if name not in where:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        return getattr(importlib.import_module(where[name], package), name)

    def __dir__() -> list[str]:
        return sorted(set(where) | set(importlib.import_module(package).__dict__))

    return __getattr__, __dir__, list(where)
