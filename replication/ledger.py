"""The ledger: every printed number next to the reproduced one.

Each row has ``id, quantity, where, published, reproduced, rel_error,
tolerance, status, reason``; ``status`` is ``reproduced`` when
``rel_error <= tolerance`` and ``deviates`` otherwise, and every
``deviates`` row carries a reason built from the computed numbers. The
declared status of each row (``data/declared.json``) is what ``replicate
check`` and the tests hold the computation to.

:func:`verify` is what ``replicate check`` runs on a results file: it trusts
no field of a row. Each row's published value and tolerance must be those of
:mod:`replication.published`, its relative error and status must follow from
them, its declared status must hold, and the ledger rebuilt from the rest of
the results file (both columns) must be the ledger the file holds; numbers
agree when they agree to :data:`RESULTS_RTOL` plus one unit of the last of the
:data:`RESULTS_DIGITS` significant digits the file keeps (:func:`agree`).
"""

from __future__ import annotations

import csv
import io
import json
import math
from importlib import resources

import numpy as np

from . import published
from .errors import shown
from .parameters import MODES

__all__ = [
    "FIELDS",
    "READING_FIELDS",
    "GROUPS",
    "STATUSES",
    "RESULTS_RTOL",
    "RESULTS_DIGITS",
    "add_reading_column",
    "agree",
    "build_ledger",
    "check_ledger",
    "claim_holds",
    "claim_measurements",
    "differences",
    "EFFORT_CLAIMS",
    "effort_verdicts",
    "group",
    "load_declared",
    "reading_verdict",
    "rel_error",
    "status_of",
    "summary",
    "to_csv",
    "to_markdown",
    "validate_rows",
    "verdict",
    "verify",
]

INPUT_TOL = 1e-9
"""Inputs are compared at the precision of ``results.json`` (10 significant digits)."""

RESULTS_DIGITS = 10
"""Significant digits of the numbers in ``results.json`` (:func:`replication.pipeline.jsonable`)."""

RESULTS_RTOL = 1e-9
"""Relative tolerance of :func:`agree`, on top of the rounding to :data:`RESULTS_DIGITS` digits."""

STATUSES = ("reproduced", "deviates")
"""The statuses of a ledger row."""

FIELDS = ("id", "quantity", "where", "published", "reproduced", "rel_error", "tolerance", "status", "reason")
READING_FIELDS = ("reading", "reading_reproduced", "reading_rel_error", "reading_status", "reading_reason")
"""The second column: the same row under the reading that reproduces the Note (see :mod:`replication.forensics`)."""


def _get(results: dict, dotted: str):
    node = results
    for part in dotted.split("."):
        node = node[int(part)] if isinstance(node, list) else node[part]
    return node


def _num(x) -> float:
    return float("inf") if x == "inf" else float(x)


def claim_measurements(results: dict, gains: str = "designs", measure: str | None = None) -> dict:
    """The figure behind each simulation claim of Sec. IV.B (see :data:`replication.published.CLAIMS`).

    Parameters
    ----------
    results : dict
        A results tree with ``simulation`` (and ``published_gains.simulation``
        for ``gains="published_gains"``).
    gains : str
        ``"designs"``: this replication's designs; ``"published_gains"``: the
        Note's printed gains (the ``audit.claim.*`` rows).
    measure : str, optional
        The measure of control effort, a key of
        :data:`replication.published.EFFORT_MEASURES` (default
        :data:`replication.published.EFFORT_MEASURE`, the ledger's).

    Returns
    -------
    dict
        The measured figure of every claim id, and under ``"effort"`` MJC's
        effort over the smaller of RC's and SDH's at the nominal duration by
        every measure (for the reason of a deviating row).
    """
    measure = published.EFFORT_MEASURE if measure is None else measure
    if measure not in published.EFFORT_MEASURES:
        raise KeyError(f"no effort measure {measure!r} (replication.published.EFFORT_MEASURES)")
    study = (results["simulation"] if gains == "designs" else results["published_gains"]["simulation"])["durations"]
    nominal = f"{results['simulation']['nominal_duration']:g}"
    durations = sorted(study["MJC"], key=float)

    def ratio(key, T):
        return study["MJC"][T][key] / min(study["RC"][T][key], study["SDH"][T][key])

    alpha = [study[d][nominal]["alpha_peak_excursion_deg"] for d in ("RC", "SDH", "MJC")]
    short = [T for T in durations if float(T) <= 0.15 + 1e-9]
    long = [T for T in durations if float(T) >= 0.2 - 1e-9]
    sdh_over_mjc = {T: study["SDH"][T][measure] / study["MJC"][T][measure] for T in durations}
    return {
        "claim.alpha_similar": max(alpha) / min(alpha),
        "claim.mjc_less_effort": ratio(measure, nominal),
        "claim.mjc_advantage_short": max(ratio(measure, T) for T in short),
        "claim.mjc_advantage_diminishes": float(np.mean([sdh_over_mjc[T] for T in long]) / np.mean([sdh_over_mjc[T] for T in short])),
        "effort": {key: ratio(key, nominal) for key in published.EFFORT_MEASURES},
    }


EFFORT_CLAIMS = ("claim.mjc_less_effort", "claim.mjc_advantage_short", "claim.mjc_advantage_diminishes")
"""The claims judged on a measure of control effort."""


def effort_verdicts(results: dict, gains: str = "designs") -> list[dict]:
    """Every effort claim judged by every measure of :data:`replication.published.EFFORT_MEASURES`.

    Parameters
    ----------
    results : dict
        As for :func:`claim_measurements`.
    gains : str
        ``"designs"`` or ``"published_gains"``.

    Returns
    -------
    list of dict
        One row per measure, in the order of ``EFFORT_MEASURES``: ``measure``,
        ``label``, ``default`` (the ledger's measure), and per claim id of
        :data:`EFFORT_CLAIMS` ``{"value", "holds"}``.
    """
    out = []
    for key, label in published.EFFORT_MEASURES.items():
        measured = claim_measurements(results, gains, key)
        row = {"measure": key, "label": label, "default": key == published.EFFORT_MEASURE}
        row.update({cid: {"value": measured[cid], "holds": claim_holds(cid, measured[cid])} for cid in EFFORT_CLAIMS})
        out.append(row)
    return out


def claim_holds(claim_id: str, value: float) -> bool:
    """The test of claim ``claim_id`` (:data:`replication.published.CLAIMS`, ``audit.`` prefix allowed) on its measured ``value``.

    At most the threshold; strictly below it for ``claim.mjc_advantage_diminishes`` ("diminished").
    """
    c = published.CLAIMS[claim_id.removeprefix("audit.")]
    return value <= c.threshold if c.id != "claim.mjc_advantage_diminishes" else value < c.threshold


def _claim_rows(results: dict, gains: str) -> list[dict]:
    measured = claim_measurements(results, gains)
    prefix = "" if gains == "designs" else "audit."
    whose = "this replication's designs" if gains == "designs" else "the Note's printed gains"
    others = "; ".join(f"{published.EFFORT_MEASURES[k].split(',')[0]} {v:.3g}" for k, v in measured["effort"].items() if k != published.EFFORT_MEASURE)
    rows = []
    for c in published.CLAIMS.values():
        value = measured[c.id]
        holds = claim_holds(c.id, value)
        extra = f" MJC's effort over the smaller of RC's and SDH's by the other measures: {others}." if c.id == "claim.mjc_less_effort" else ""
        rows.append(
            {
                "id": prefix + c.id,
                "quantity": c.quantity + ("" if gains == "designs" else ", with the Note's printed gains"),
                "where": c.where,
                "published": f"test: {c.test}",
                "reproduced": value,
                "rel_error": "",
                "tolerance": c.threshold,
                "status": "reproduced" if holds else "deviates",
                "reason": "" if holds else f"Measured {value:.3g} with {whose} against the threshold {c.threshold:g} ({c.test}).{extra}",
            }
        )
    return rows


def _reproduced(results: dict, pid: str):
    """The reproduced value of printed result ``pid``."""
    kind, *rest = pid.split(".")
    if kind == "gamma_opt":
        design, *mode = rest
        value = results["designs"][design]["gamma_opt"]
        return value[mode[0]] if mode else value
    if kind == "K":
        design, mode, k = rest
        return results["designs"][design]["K"][mode][int(k)]
    if kind == "hinf":
        return results["deterministic_hinf"][rest[0]][rest[1]]
    if kind == "level":
        return results["stochastic_level"][rest[0]]
    raise KeyError(pid)


def _input_value(params: dict, pid: str):
    if pid.startswith("table1."):
        _, mode, key = pid.split(".")
        return params[mode][key]
    if pid.startswith("Q."):
        i, j = int(pid[2]) - 1, int(pid[3]) - 1
        return params["Q"][i][j]
    mapping = {
        "sim.lift_step": "lift_step",
        "sim.pitch_step": "pitch_step",
        "sim.t_deploy": "t_deploy",
        "sim.alpha0": "alpha0_deg",
        "sim.g": "g",
        "sim.duration": "duration",
    }
    if pid in mapping:
        return params[mapping[pid]]
    if pid == "sim.duration_min":
        return min(params["durations"])
    if pid == "sim.duration_max":
        return max(params["durations"])
    if pid == "sim.plot_start":
        return params["plot_window"][0]
    if pid == "sim.plot_end":
        return params["plot_window"][1]
    return params[pid]


def rel_error(reproduced: float, published_value: float) -> float:
    """``|reproduced - published| / |published|`` (absolute difference for a printed zero)."""
    return abs(reproduced - published_value) / abs(published_value) if published_value else abs(reproduced - published_value)


def status_of(rel: float, tolerance: float) -> str:
    """``"reproduced"`` if ``rel <= tolerance``, else ``"deviates"``."""
    return "reproduced" if rel <= tolerance else "deviates"


GROUPS = ("inputs", "results", "audits", "claims")
"""The ledger's groups: printed inputs, printed results, audits of the printed gains, simulation claims."""


def group(rid: str) -> str:
    """The group of ledger row ``rid`` (one of :data:`GROUPS`)."""
    if rid.startswith("claim.") or rid.startswith("audit.claim."):
        return "claims"
    if rid.startswith("audit."):
        return "audits"
    return "inputs" if rid in published.INPUTS else "results"


def verdict(rows: list[dict]) -> str:
    """The replication's verdict in the ReScience C manner, from the printed results' rows.

    ``"reproduced"`` if every printed result is reproduced, ``"not reproduced"`` if none is,
    ``"partially reproduced"`` otherwise.
    """
    return _verdict([r["status"] for r in rows if group(r["id"]) == "results"])


def reading_verdict(rows: list[dict]) -> str:
    """:func:`verdict` of the second column (the reading that reproduces the Note)."""
    return _verdict([r["reading_status"] for r in rows if group(r["id"]) == "results"])


def _verdict(statuses: list[str]) -> str:
    if all(s == "reproduced" for s in statuses):
        return "reproduced"
    if not any(s == "reproduced" for s in statuses):
        return "not reproduced"
    return "partially reproduced"


def _fmt(x: float) -> str:
    return f"{x:.4g}"


def _reason(results: dict, pid: str, rep: float, pub: float) -> str:
    kind, *rest = pid.split(".")
    pg = results["published_gains"]
    if kind == "gamma_opt":
        checks = {c["quantity"]: c for c in results["verification"]}
        design = rest[0]
        check = checks.get(".".join(["designs", design, "gamma_opt", *rest[1:]]), {})
        audit = ", ".join(f"{m} {_fmt(_num(pg['deterministic_hinf'][design][m]))}" for m in MODES)
        return (
            f"The printed data give {_fmt(rep)}, confirmed by {check.get('check_method', 'a second method')} "
            f"(relative difference {check.get('agreement', float('nan')):.1e}). The Note's own printed {design} gains, "
            f"evaluated on the printed model, give closed-loop norms {audit}: the printed model data do not reproduce "
            f"the Note's numbers, so the discrepancy lies in the data or their reading, not in the solver."
        )
    if kind == "K":
        design, mode, _ = rest
        ours = np.array(results["designs"][design]["K"][mode], dtype=float)
        theirs = np.array(published.PRINTED_GAINS[design][mode], dtype=float)
        angle = np.degrees(np.arccos(np.clip(ours @ theirs / (np.linalg.norm(ours) * np.linalg.norm(theirs)), -1.0, 1.0)))
        return (
            f"Gains are not unique: this is the central gain at gamma_design = {results['backoff']:g} gamma_opt of this "
            f"model, whose gamma_opt itself differs from the printed one. As vectors, this gain and the printed one "
            f"differ in direction by {angle:.1f} deg and in norm by a factor {np.linalg.norm(ours) / np.linalg.norm(theirs):.3g}; "
            f"the performance of the printed gain is in the audit rows (audit.hinf.{design}.{mode})."
        )
    if kind == "hinf":
        design, mode = rest
        return (
            f"Norm of this replication's {design} gain designed at {_fmt(_design_level(results, design, mode))}; "
            f"the Note's printed gain gives {_fmt(_num(pg['deterministic_hinf'][design][mode]))} on the printed model."
        )
    if kind == "level":
        design = rest[0]
        return f"Certified Markov-jump level of this replication's {design} gains; the Note's printed gains give {_fmt(_num(pg['stochastic_level'][design]))} on the printed model."
    if kind == "audit":
        return "The Note's printed gains, on the model as printed, do not give the printed value: the model or its data differ from the Note's."
    if kind in ("table1",) or pid in published.INPUTS:
        return "The model runs with a value other than the printed one (a --config override)."
    return ""


def _design_level(results, design, mode):
    gd = results["designs"][design]["gamma_design"]
    return gd[mode] if isinstance(gd, dict) else gd


def _row(pid, quantity, where, pub, rep, tol, reason_fn) -> dict:
    rep_f = _num(rep)
    rel = rel_error(rep_f, pub)
    status = status_of(rel, tol)
    return {
        "id": pid,
        "quantity": quantity,
        "where": where,
        "published": pub,
        "reproduced": rep_f,
        "rel_error": rel,
        "tolerance": tol,
        "status": status,
        "reason": "" if status == "reproduced" else reason_fn(),
    }


def build_ledger(results: dict) -> list[dict]:
    """All ledger rows: printed inputs, results, audits of the printed gains, and simulation claims."""
    rows = []
    for p in published.INPUTS.values():
        rep = _input_value(results["parameters"], p.id)
        rows.append(_row(p.id, p.quantity, p.where, p.value, rep, INPUT_TOL, lambda p=p, rep=rep: _reason(results, p.id, rep, p.value)))
    for p in published.RESULTS.values():
        rep = _reproduced(results, p.id)
        rows.append(_row(p.id, p.quantity, p.where, p.value, rep, p.tolerance, lambda p=p, rep=rep: _reason(results, p.id, _num(rep), p.value)))
    pg = results["published_gains"]
    for p in published.RESULTS.values():
        kind, *rest = p.id.split(".")
        if kind == "hinf":
            rep = pg["deterministic_hinf"][rest[0]][rest[1]]
        elif kind == "level":
            rep = pg["stochastic_level"][rest[0]]
        else:
            continue
        aid = f"audit.{p.id}"
        rows.append(_row(aid, f"{p.quantity}, of the Note's printed gains", p.where, p.value, rep, p.tolerance, lambda aid=aid: _reason(results, aid, 0, 0)))
    rows += _claim_rows(results, "designs")
    if "simulation" in results["published_gains"]:
        rows += _claim_rows(results, "published_gains")
    return rows


def add_reading_column(rows: list[dict], reading_rows: list[dict], reading: str) -> list[dict]:
    """Rows with the second column: each row's reproduced value, error and status under ``reading``.

    ``reading_rows`` is :func:`build_ledger` of the results computed under that reading.
    """
    by_id = {r["id"]: r for r in reading_rows}
    out = []
    for r in rows:
        q = by_id[r["id"]]
        out.append({**r, "reading": reading, "reading_reproduced": q["reproduced"], "reading_rel_error": q["rel_error"], "reading_status": q["status"], "reading_reason": q["reason"]})
    return out


def load_declared() -> dict:
    """The declared status (and, for ``deviates`` rows, the reference value) of every ledger row."""
    return json.loads(resources.files("replication").joinpath("data/declared.json").read_text())


def check_ledger(rows: list[dict], declared: dict | None = None) -> list[str]:
    """Problems found: rows whose status differs from the declared one, or whose reproduced value left its reference.

    An empty list means every row holds its declared status.
    """
    declared = load_declared() if declared is None else declared
    problems = []
    ids = {r["id"] for r in rows}
    for missing in sorted(set(declared) - ids):
        problems.append(f"{missing}: declared but not in the ledger")
    for r in rows:
        d = declared.get(r["id"])
        if d is None:
            problems.append(f"{r['id']}: no declared status")
            continue
        problems += _check_status(r["id"], r["status"], r["reproduced"], d, "")
        if "reading" in r:
            dr = d.get("reading")
            if dr is None:
                problems.append(f"{r['id']}: no declared status under the reading {r['reading']}")
            else:
                problems += _check_status(r["id"], r["reading_status"], r["reading_reproduced"], dr, f" (reading {r['reading']})")
    return problems


def _check_status(rid: str, status: str, value: float, declared: dict, where: str) -> list[str]:
    if status != declared["status"]:
        return [f"{rid}{where}: status {status}, declared {declared['status']}"]
    if declared["status"] == "deviates":
        ref, rtol = declared["reference"], declared["rtol"]
        value = _num(value)  # "inf" as results.json writes it
        if not abs(value - ref) <= rtol * abs(ref):
            return [f"{rid}{where}: reproduced {value:.8g} left its reference {ref:.8g} (rtol {rtol:g})"]
    return []


def to_csv(rows: list[dict]) -> str:
    """The ledger as CSV text (fixed float formatting)."""
    buf = io.StringIO()
    fieldnames = FIELDS + (READING_FIELDS if rows and "reading" in rows[0] else ())
    writer = csv.DictWriter(buf, fieldnames=fieldnames, lineterminator="\n")
    writer.writeheader()
    for r in rows:
        writer.writerow({k: (f"{v:.10g}" if isinstance(v, float) else v) for k, v in r.items()})
    return buf.getvalue()


def _cell(v) -> str:
    if isinstance(v, float):
        return f"{v:.4g}"
    return str(v).replace("|", "\\|")


def to_markdown(rows: list[dict]) -> str:
    """The ledger as a Markdown table."""
    head = ("id", "where", "published", "reproduced", "rel_error", "tolerance", "status")
    if rows and "reading" in rows[0]:
        head += ("reading_reproduced", "reading_rel_error", "reading_status")
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for r in rows:
        lines.append("| " + " | ".join(_cell(r[k]) for k in head) + " |")
    return "\n".join(lines) + "\n"


def summary(rows: list[dict], column: str = "status") -> dict:
    """Counts of rows by group (:data:`GROUPS`) and status (``column="reading_status"``: the second column)."""
    out: dict = {}
    for r in rows:
        g = out.setdefault(group(r["id"]), {"reproduced": 0, "deviates": 0})
        g[r[column]] += 1
    return out


# --------------------------------------------------------------------------------------------
# verification of a results file (``replicate check``)


def _is_number(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def agree(a: float, b: float, rtol: float = RESULTS_RTOL) -> bool:
    """Two numbers of a results file agree: within ``rtol`` relative, plus one unit of the last kept digit.

    The unit is that of the :data:`RESULTS_DIGITS`-th significant digit of the
    larger magnitude (the rounding of ``results.json``); equal infinities agree, NaN agrees with nothing.
    """
    x, y = float(a), float(b)
    if x == y:
        return True
    if not (math.isfinite(x) and math.isfinite(y)):
        return False
    m = max(abs(x), abs(y))
    return abs(x - y) <= rtol * m + 10.0 ** (math.floor(math.log10(m)) - RESULTS_DIGITS + 1)


def differences(expected, actual, path: str = "", what: str = "expected", rtol: float = RESULTS_RTOL) -> list[str]:
    """Where the JSON tree ``actual`` differs from ``expected``: numbers by :func:`agree`, the rest exactly.

    Each difference is one line ``path: <actual> in the file, <expected> <what>``.
    """
    out: list[str] = []
    _diff(expected, actual, path, what, rtol, out)
    return out


def _diff(e, a, path: str, what: str, rtol: float, out: list) -> None:
    if isinstance(e, dict) and isinstance(a, dict):
        for k in sorted(set(e) | set(a), key=str):
            p = f"{path}.{k}" if path else str(k)
            if k not in a:
                out.append(f"{p}: missing in the file, {shown(e[k])} {what}")
            elif k not in e:
                out.append(f"{p}: {shown(a[k])} in the file, absent {what}")
            else:
                _diff(e[k], a[k], p, what, rtol, out)
    elif isinstance(e, list) and isinstance(a, list) and len(e) == len(a):
        for i, (x, y) in enumerate(zip(e, a)):
            _diff(x, y, f"{path}[{i}]", what, rtol, out)
    elif _is_number(e) and _is_number(a):
        if not agree(e, a, rtol):
            out.append(f"{path}: {a!r} in the file, {e!r} {what}")
    elif type(e) is not type(a) or e != a:
        out.append(f"{path}: {shown(a)} in the file, {shown(e)} {what}")


_KINDS = {
    "id": "text",
    "quantity": "text",
    "where": "text",
    "reason": "text",
    "published": "a number or text",
    "reproduced": "a number",
    "rel_error": "a number or empty",
    "tolerance": "a number",
    "status": "reproduced or deviates",
    "reading": "text",
    "reading_reproduced": "a number",
    "reading_rel_error": "a number or empty",
    "reading_status": "reproduced or deviates",
    "reading_reason": "text",
}


NONFINITE = ("inf", "-inf", "nan")
"""How ``results.json`` writes the numbers JSON cannot hold (:func:`replication.pipeline.jsonable`)."""

_NUMERIC = ("reproduced", "rel_error", "tolerance", "reading_reproduced", "reading_rel_error")


def _kind_holds(kind: str, v) -> bool:
    number = _is_number(v) or v in NONFINITE
    return {
        "text": isinstance(v, str),
        "a number or text": isinstance(v, str) or _is_number(v),
        "a number": number,
        "a number or empty": v == "" or number,
        "reproduced or deviates": v in STATUSES,
    }[kind]


def _floats(row: dict) -> dict:
    """The row with its numbers as floats (``"inf"`` as written in the file read back)."""
    return {k: (_num(v) if k in _NUMERIC and v in NONFINITE else v) for k, v in row.items()}


def validate_rows(rows) -> None:
    """Refuse a ledger that is not a list of well-formed rows (the fields of :data:`FIELDS`, with their types).

    Either every row has the second column (:data:`READING_FIELDS`, one reading) or none has.

    Raises
    ------
    ConfigError
        Naming the row (its index and id) and the field.
    """
    from .errors import ConfigError

    if not isinstance(rows, list) or not rows:
        raise ConfigError(f"ledger: must be a non-empty list of rows, got {shown(rows, 40)}")
    second = isinstance(rows[0], dict) and "reading" in rows[0]
    expected = FIELDS + (READING_FIELDS if second else ())
    seen: set = set()
    for k, r in enumerate(rows):
        where = f"ledger row {k}"
        if not isinstance(r, dict):
            raise ConfigError(f"{where}: must be a table, got {shown(r, 40)}")
        if isinstance(r.get("id"), str):
            where += f" ({r['id'][:60]})"
        missing = [f for f in expected if f not in r]
        if missing:
            raise ConfigError(f"{where}: missing {', '.join(missing)}")
        extra = [shown(f, 40) for f in r if f not in expected]
        if extra:
            raise ConfigError(f"{where}: unknown field {', '.join(extra)}")
        for f in expected:
            if not _kind_holds(_KINDS[f], r[f]):
                raise ConfigError(f"{where}: {f} must be {_KINDS[f]}, got {shown(r[f], 60)}")
        if r["id"] in seen:
            raise ConfigError(f"{where}: a second row with this id")
        seen.add(r["id"])
        if second and r["reading"] != rows[0]["reading"]:
            raise ConfigError(f"{where}: reading {shown(r['reading'], 40)}, but row 0 has {shown(rows[0]['reading'], 40)}")


def _printed_for(rid: str):
    """``(published, tolerance)`` of row ``rid`` as :mod:`replication.published` gives them, or ``None``."""
    base = rid.removeprefix("audit.")
    if group(rid) == "claims":
        c = published.CLAIMS.get(base)
        return None if c is None else (f"test: {c.test}", c.threshold)
    if rid in published.INPUTS:
        return published.INPUTS[rid].value, INPUT_TOL
    p = published.RESULTS.get(base)
    if p is None or (rid != base and base.split(".")[0] not in ("hinf", "level")):
        return None
    return p.value, p.tolerance


def _same(a, b) -> bool:
    return agree(a, b) if _is_number(a) and _is_number(b) else type(a) is type(b) and a == b


def _column_problems(rid: str, label: str, pub, tol: float, rep: float, rel, status: str, reason: str) -> list[str]:
    """A column of row ``rid``: its relative error and status follow from published, reproduced and tolerance."""
    out = []
    if group(rid) == "claims":
        if rel != "":
            out.append(f"rel_error{label} {shown(rel)} on a claim row, which has none")
        expected, why = ("reproduced" if claim_holds(rid, rep) else "deviates"), f"the measured {rep:.6g} against the threshold {tol:g}"
    elif not _is_number(rel):
        return [f"rel_error{label} is empty on a row with a printed number"]
    else:
        recomputed = rel_error(rep, pub)
        if not agree(rel, recomputed):
            out.append(f"rel_error{label} {rel!r}, but |reproduced - published| / |published| = {recomputed!r}")
        expected, why = status_of(recomputed, tol), f"rel_error {recomputed:.4g} against the tolerance {tol:g}"
    if status != expected:
        out.append(f"status{label} {status}, but {why} gives {expected}")
    if status == "deviates" and not reason:
        out.append(f"reason{label}: empty, but a deviating row gives its reason")
    if status == "reproduced" and reason:
        out.append(f"reason{label}: a reproduced row carries none, got {shown(reason, 40)}")
    return out


def _row_problems(r: dict) -> list[str]:
    """What does not follow within row ``r``: published value and tolerance, then each column's error and status."""
    printed = _printed_for(r["id"])
    if printed is None:
        return ["not a number the Note prints (replication.published)"]
    pub, tol = printed
    out = []
    if not _same(r["published"], pub):
        out.append(f"published {shown(r['published'])}, but the Note prints {shown(pub)}")
    if not _same(r["tolerance"], tol):
        out.append(f"tolerance {r['tolerance']!r}, but the package's is {tol!r}")
    out += _column_problems(r["id"], "", pub, tol, r["reproduced"], r["rel_error"], r["status"], r["reason"])
    if "reading" in r:
        out += _column_problems(r["id"], f" (reading {r['reading']})", pub, tol, r["reading_reproduced"], r["reading_rel_error"], r["reading_status"], r["reading_reason"])
    return out


def _reading_results(results: dict, reading: str) -> dict:
    """The results of the second column as :func:`build_ledger` needs them: the reading's own, with its parameters."""
    from .forensics import reading_spec

    spec = reading_spec(reading)
    params = dict(results["parameters"])
    params["reading"] = {**params["reading"], **spec.changes}
    return {**results["readings"][reading], "parameters": params, "backoff": results["backoff"]}


def _rebuilt(results: dict) -> list[dict]:
    """The ledger rebuilt from the rest of ``results`` (both columns), as ``run`` builds it."""
    from .errors import ConfigError

    rows = results["ledger"]
    try:
        rebuilt = build_ledger(results)
        if "reading" in rows[0]:
            rebuilt = add_reading_column(rebuilt, build_ledger(_reading_results(results, rows[0]["reading"])), rows[0]["reading"])
    except ConfigError:
        raise
    except (KeyError, IndexError, TypeError, ValueError, AttributeError, ArithmeticError) as exc:
        raise ConfigError(f"the results the ledger is built from are incomplete or malformed ({type(exc).__name__}: {shown(str(exc), 100)})") from None
    return rebuilt


def _verification_problems(tree: dict, where: str) -> list[tuple[str | None, str]]:
    """Every check of ``tree["verification"]`` passed, and names the value it checked (agreements, brackets)."""
    out = []
    checks = tree.get("verification", [])
    if not isinstance(checks, list):
        return [(None, f"{where}verification: must be a list of checks")]
    for k, c in enumerate(checks):
        if not isinstance(c, dict) or not isinstance(c.get("quantity"), str):
            out.append((None, f"{where}verification[{k}]: not a check"))
            continue
        if c.get("passed") is not True:
            out.append((None, f"{where}verification[{k}] ({c['quantity']}): did not pass"))
        if c.get("kind") == "bound":
            continue
        try:
            value = _get(tree, c["quantity"])
        except (KeyError, IndexError, TypeError, ValueError):
            continue
        out += [(None, f"{where}verification[{k}] {d}") for d in differences(value, c.get("value"), f"({c['quantity']}).value", f"at {c['quantity']}")]
    return out


def verify(results: dict, declared: dict | None = None) -> list[tuple[str | None, str]]:
    """Everything ``replicate check`` holds a results file to; an empty list when it all holds.

    For every row, in both columns: the published value and tolerance are
    those of :mod:`replication.published`; the relative error is recomputed
    from published and reproduced; the status follows from the tolerance (or
    the claim's threshold, :func:`claim_holds`); a ``deviates`` row has a
    reason; the declared status holds and a ``deviates`` row still matches its
    reference (:func:`check_ledger`). Then the ledger rebuilt from the rest of
    the file (:func:`build_ledger`, both columns) must equal the file's row by
    row; the summaries must count the rows; the second column's reading must
    be the registered one; every verification entry must have passed and
    agree with the value it names.

    Returns
    -------
    list of (str or None, str)
        ``(row id, problem)``; the id is ``None`` for a problem of no single row.

    Raises
    ------
    ConfigError
        The file is not a results file: not an object, no ledger, a malformed
        row (:func:`validate_rows`), or results the ledger cannot be rebuilt from.
    """
    from .errors import ConfigError

    if not isinstance(results, dict):
        raise ConfigError(f"must be a JSON object, got {type(results).__name__}")
    if "ledger" not in results:
        raise ConfigError("no ledger in the results file")
    validate_rows(results["ledger"])
    rows = [_floats(r) for r in results["ledger"]]
    rebuilt = _rebuilt(results)
    problems = [(r["id"], p) for r in rows for p in _row_problems(r)]
    stored = {r["id"]: r for r in rows}
    fresh = {r["id"]: r for r in rebuilt}
    for rid in fresh:
        if rid not in stored:
            problems.append((None, f"{rid}: missing from the ledger"))
    for rid, r in stored.items():
        if rid not in fresh:
            problems.append((rid, "not a row of the ledger built from these results"))
            continue
        problems += [(rid, d) for d in differences({k: v for k, v in fresh[rid].items() if k != "id"}, {k: v for k, v in r.items() if k != "id"}, "", "rebuilt from the results")]
    if [r["id"] for r in rows if r["id"] in fresh] != [rid for rid in fresh if rid in stored]:
        problems.append((None, "ledger: the rows are not in the order the ledger is built in"))
    for p in check_ledger(rows, declared):
        head, _, message = p.partition(": ")
        rid = head.split(" (")[0]
        problems.append((rid, f"{head[len(rid) :].strip()} {message}".strip()))
    problems += [(None, d) for d in differences(summary(rows), results.get("ledger_summary"), "ledger_summary", "counted from the rows")]
    problems += _verification_problems(results, "")
    problems += _bounds_problems(rows, results.get("bounds"), "reproduced", "")
    if "reading" in rows[0]:
        reading = rows[0]["reading"]
        from .forensics import reading_spec

        spec = reading_spec(reading)
        entry = results.get("readings", {}).get(reading, {})
        mine = {"description": entry.get("description"), "changes": entry.get("changes"), "ledger_summary": entry.get("ledger_summary")}
        expected = {"description": spec.description, "changes": spec.changes, "ledger_summary": summary(rows, "reading_status")}
        problems += [(None, d) for d in differences(expected, mine, f"readings.{reading}", "expected")]
        problems += _verification_problems(entry, f"readings.{reading}.")
        problems += _bounds_problems(rows, entry.get("bounds"), "reading_reproduced", f"readings.{reading}.")
    return problems


BOUNDED = ("gamma_opt.", "level.", "audit.level.")
"""Ledger rows whose value is a level between two proofs (``results["bounds"]``)."""

BOUNDS_RTOL = 1e-4
"""Largest width of a proven bracket."""


def _bounds_problems(rows: list[dict], bounds, column: str, where: str) -> list[tuple[str | None, str]]:
    """Every bounded row's value must be the certified end of its bracket, the bracket at most :data:`BOUNDS_RTOL` wide."""
    if not isinstance(bounds, dict):
        return [(None, f"{where}bounds: missing (every optimum and level carries its two proven bounds)")]
    problems = []
    for r in rows:
        if not r["id"].startswith(BOUNDED):
            continue
        b = bounds.get(r["id"])
        value = _num(r[column])
        if not math.isfinite(value):
            continue  # an unstable closed loop: no bracket, both ends infinite
        if not isinstance(b, dict) or not all(isinstance(b.get(k), (int, float)) for k in ("upper", "lower")) or not all(isinstance(b.get(k), str) and b[k] for k in ("upper_proof", "lower_proof")):
            problems.append((r["id"], f"{where}bounds: no proven bracket with its proofs for this row"))
            continue
        if not math.isclose(b["upper"], value, rel_tol=1e-9):
            problems.append((r["id"], f"{column} {value:.10g} is not the certified end {b['upper']:.10g} of {where}bounds"))
        if not 0 < b["lower"] <= b["upper"] <= b["lower"] * (1 + BOUNDS_RTOL):
            problems.append((r["id"], f"{where}bounds: [{b['lower']:.10g}, {b['upper']:.10g}] is not a bracket at most {BOUNDS_RTOL:.0e} wide"))
    return problems
