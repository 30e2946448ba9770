"""The sweep (:func:`sweep`): the certified points of one parameter's grid, on one machine or a Dask cluster.

The points are cut into chunks (:data:`CHUNKS_PER_JOB` per worker) and solved by
:func:`~replication.sweeps.points.evaluate_chunk` sequentially, on joblib's
loky processes or on Dask workers; the result is identical, number for number,
whichever ran it. :func:`estimated_seconds` is the measured cost the command
line bounds a request by.
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable, Sequence

import numpy as np

from .. import artefacts
from ..errors import ConfigError
from ..parameters import Parameters, default_parameters
from .choices import BACKENDS
from .limits import limits
from .points import COMPILED, check_param, evaluate_chunk, static_designs, variant

__all__ = ["BACKENDS", "ROUTES", "CHUNKS_PER_JOB", "LAST_STATS", "SECONDS_PER_POINT", "sweep", "study_inputs", "load_or_sweep", "estimated_seconds"]


ROUTES = (COMPILED.name,)
"""The routes a sweep names (see the package docstring); another route is passed as an object (:class:`~replication.sweeps.points.CompiledRoute`)."""

CHUNKS_PER_JOB = 4
"""Chunks per job: each worker still compiles once (a per-process cache); more chunks, finer progress and balance."""

LAST_STATS: dict = {}
"""Of the last :func:`sweep` in this process: per worker process, chunks, points and problems compiled (not part of the result)."""

SECONDS_PER_POINT = 0.5
"""Computing time of one point of a sweep (all three designs, certified): measured, 2.7-4.9 s for 9 points
sequentially (``benchmarks/results/sweeps.json``, ``whole_sweep``)."""


def _route(route):
    """The route object of ``route`` (a name of :data:`ROUTES`, or an object with ``name`` and ``solver``)."""
    if isinstance(route, str):
        if route == COMPILED.name:
            return COMPILED
        raise ConfigError(f"route: {route!r} is not one of {', '.join(ROUTES)} (another route is an object with name and solver)")
    if not (isinstance(getattr(route, "name", None), str) and callable(getattr(route, "solver", None))):
        raise ConfigError(f"route: must be one of {', '.join(ROUTES)} or an object with name and solver, got {route!r}")
    return route


def _chunks(values: list, n: int) -> list[list]:
    k = max(1, min(len(values), n))
    return [list(map(float, c)) for c in np.array_split(np.asarray(values, dtype=float), k) if len(c)]


def sweep(
    param: str,
    values: Sequence[float],
    base: Parameters | None = None,
    backend: str = "loky",
    scheduler=None,
    n_jobs: int = 2,
    progress: Callable[[int, int], None] | None = None,
    *,
    route="compiled",
) -> dict:
    """Certified optima of RC, SDH (folded, open) and MJC at each value of ``param``.

    Parameters
    ----------
    param : str
        ``"q12"``, ``"q21"``, ``"beta"`` or ``"rho"`` (see :func:`~replication.sweeps.points.variant`).
    values : sequence of float
        Values of ``param`` (positive, finite); the points come back sorted by value.
    base : Parameters, optional
        The other parameters (default: as printed).
    backend : str
        ``"loky"`` (``joblib.Parallel(n_jobs, backend="loky")``), ``"dask"``
        (the same ``joblib.Parallel`` under ``joblib.parallel_config(backend="dask")``
        on a ``dask.distributed.Client``) or ``"sequential"`` (this process).
    scheduler : str or dask.distributed.Client, optional
        Dask scheduler address (or a client). ``None`` with ``backend="dask"``
        starts a ``LocalCluster`` of ``n_jobs`` single-threaded worker processes
        (and closes it). Remote workers need this package installed.
    n_jobs : int
        Workers (loky, local cluster) and number of chunks per :data:`CHUNKS_PER_JOB`.
    progress : callable, optional
        ``progress(done, total)`` after each chunk (points done, points in all).
    route : str or route object
        ``"compiled"`` (default: :class:`~replication.sweeps.lmi.CompiledLMI6`, compiled
        once per process) or an object with ``name`` and ``solver``
        (:class:`~replication.sweeps.points.CompiledRoute`; the benchmarks' routes,
        ``benchmarks/sweep_routes.py``); the same checks whichever solves.

    Returns
    -------
    dict
        ``param``, ``values``, ``base`` (``beta``, ``rho``, ``Q``, reading changes),
        ``route``, ``solved_once`` (designs solved once for the whole sweep), ``points`` (a list of
        ``{value, RC, SDH_folded, SDH_open, MJC, certified, checks}`` sorted by value),
        ``certified`` (all points) and ``limits`` (:func:`limits`). Identical, number for
        number, whichever backend ran it.

    Raises
    ------
    ConfigError
        Named ``param``, ``values``, ``route``, ``backend``, ``n_jobs`` or ``scheduler``.
    """
    check_param(param)
    route = _route(route)
    if backend not in BACKENDS:
        raise ConfigError(f"backend: {backend!r} is not one of {', '.join(BACKENDS)}")
    if isinstance(n_jobs, bool) or not isinstance(n_jobs, (int, np.integer)) or n_jobs < 1:
        raise ConfigError(f"n_jobs: must be a positive integer, got {n_jobs!r}")
    if scheduler is not None and backend != "dask":
        raise ConfigError(f"scheduler: only the dask backend uses a scheduler (backend is {backend!r})")
    try:
        vals = sorted(float(v) for v in values)
    except (TypeError, ValueError):
        raise ConfigError(f"values: must be numbers, got {values!r}") from None
    if not vals or any(not (math.isfinite(v) and v > 0) for v in vals):
        raise ConfigError(f"values: {param} needs positive finite values, got {list(values)!r}")
    if len(set(vals)) != len(vals):
        raise ConfigError(f"values: {param} has repeated values")
    base = default_parameters() if base is None else base
    for v in vals:
        variant(base, param, v)  # every point's Parameters validate before any work
    static = static_designs(param, base, route)
    chunks = _chunks(vals, n_jobs * CHUNKS_PER_JOB)
    total, done = len(vals), 0
    if progress:
        progress(0, total)
    results: list[dict] = []
    if backend == "sequential":
        for c in chunks:
            results.append(evaluate_chunk(param, c, base, static, route))
            done += len(results[-1]["points"])
            if progress:
                progress(done, total)
    else:
        import joblib

        tasks = [joblib.delayed(evaluate_chunk)(param, c, base, static, route) for c in chunks]

        def collect(parallel):
            nonlocal done
            for res in parallel(tasks):
                results.append(res)
                done += len(res["points"])
                if progress:
                    progress(done, total)

        if backend == "loky":
            collect(joblib.Parallel(n_jobs=int(n_jobs), backend="loky", return_as="generator"))
        else:
            from dask.distributed import Client, LocalCluster

            owned = []
            try:
                if scheduler is None:
                    cluster = LocalCluster(n_workers=int(n_jobs), threads_per_worker=1, processes=True, dashboard_address=None)
                    owned.append(cluster)
                    client = Client(cluster)
                    owned.insert(0, client)
                elif isinstance(scheduler, Client):
                    client = scheduler
                else:
                    try:
                        client = Client(scheduler, timeout=30)
                    except (OSError, TimeoutError, ValueError, TypeError) as exc:
                        raise ConfigError(f"scheduler: cannot connect to {scheduler!r} ({exc})") from None
                    owned.append(client)
                with joblib.parallel_config(backend="dask", client=client, wait_for_workers_timeout=60):
                    collect(joblib.Parallel(n_jobs=int(n_jobs), return_as="generator"))
            finally:
                for obj in owned:
                    obj.close()
    points = [p for chunk in results for p in chunk["points"]]
    LAST_STATS.clear()
    for chunk in results:
        w = LAST_STATS.setdefault(chunk["pid"], {"chunks": 0, "points": 0, "compiles": 0})
        w["chunks"] += 1
        w["points"] += len(chunk["points"])
        w["compiles"] += chunk["compiles"]
    result = {
        "param": param,
        "values": vals,
        "base": {"beta": base.beta, "rho": base.rho, "Q": [list(r) for r in base.Q], "reading": base.reading.changes()},
        "route": route.name,
        "solved_once": "RC, SDH (they do not depend on Q)" if param in ("q12", "q21") else "",
        "points": points,
        "certified": bool(all(p["certified"] for p in points)),
    }
    result["limits"] = limits(result, base)
    return result


def study_inputs(param: str, values: Sequence[float], base: Parameters) -> dict:
    """What a stored sweep records of its inputs: ``param``, the sorted ``values`` and the parameters' digest.

    A stored ``sweep-<param>.json`` is the sweep of these inputs when it records each of them
    (:func:`replication.artefacts.records`) and this package's source digest: the test of
    ``replicate sweep --if-stale`` and of the book.

    Example
    -------
    >>> sorted(study_inputs("q12", [1.0, 0.1], default_parameters()))
    ['param', 'parameters_digest', 'values']
    """
    return {"param": param, "values": sorted(float(v) for v in values), artefacts.PARAMETERS_KEY: artefacts.parameters_digest(base)}


def load_or_sweep(path, param: str, values: Sequence[float], base: Parameters, backend: str = "sequential") -> tuple[dict, bool]:
    """``(result, loaded)``: the stored sweep at ``path`` if it is current for these inputs, else :func:`sweep` now.

    Parameters
    ----------
    path : str or Path
        A ``sweep-<param>.json`` written by ``replicate sweep``.
    param, values, base
        As for :func:`sweep`.
    backend : str
        Of the sweep computed when the stored one is not current (the result is the same on every backend).

    Returns
    -------
    (dict, bool)
        The sweep, with the inputs it records (:func:`study_inputs`), and whether it was read from ``path``.
    """
    return artefacts.load_or_compute_for(path, lambda: sweep(param, values, base=base, backend=backend), study_inputs(param, values, base))


def estimated_seconds(points: int, jobs: int) -> float:
    """Computing time of a sweep of ``points`` points on ``jobs`` workers, s (no more workers than cores count)."""
    return points * SECONDS_PER_POINT / max(1, min(jobs, os.cpu_count() or 1))
