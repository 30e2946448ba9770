"""Presentation helpers shared by the book's notebooks (formatting only).

Nothing here computes anything about the model: every number shown by the
book comes from :mod:`replication` (the tables and verdicts the chapters show
from :mod:`replication.tables` and the modules of the sections). These helpers
only turn numbers, ledger rows and verification entries into Markdown tables,
lists and LaTeX matrices (pandas is not a dependency of the book), record the
build (versions, commit), and :func:`per_build` lets the pages of one build
share a result instead of recomputing it.
"""

from __future__ import annotations

import hashlib
import math
import os
import pickle
import re
import shutil
from pathlib import Path

import numpy as np
from IPython.display import Markdown, Math

MARK = {"reproduced": "✔\u00a0**reproduced**", "deviates": "✘\u00a0**deviates**"}
"""How a ledger status is shown in a Markdown table."""

MARK_TEXT = {"reproduced": "✔ reproduced", "deviates": "✘ deviates"}
"""How a ledger status is shown as plain text (glued into prose)."""

MARK_SHORT = {"reproduced": "✔", "deviates": "✘"}
"""A ledger status as its mark alone (wide tables, with :data:`MARK_LEGEND` beside them)."""

MARK_LEGEND = "✔ reproduced, ✘ deviates"


def fmt(x, spec: str = ".4g") -> str:
    """Format a number (or pass a string through); infinities as the symbol."""
    if isinstance(x, str):
        return x
    if x is None:
        return ""
    if isinstance(x, (bool, np.bool_)):
        return "yes" if x else "no"
    x = float(x)
    if math.isinf(x):
        return "∞" if x > 0 else "−∞"
    if math.isnan(x):
        return "n/a"
    return format(x, spec)


def pct(x, spec: str = ".1f") -> str:
    """A relative error as a percentage."""
    if isinstance(x, str) or x is None:
        return "" if x in ("", None) else str(x)
    x = float(x)
    if math.isinf(x) or math.isnan(x):
        return fmt(x)
    return format(100.0 * x, spec) + "\u00a0%"


def pct_value(x) -> str:
    """A relative error in percent, without the sign, with as many digits as it needs.

    ``0.0039 -> "0.39"``, ``0.103 -> "10.3"``, ``1.16 -> "116"``; infinite or missing as ``"—"``.
    """
    if x is None or isinstance(x, str) and x in ("", "inf", "nan"):
        return "—"
    x = 100.0 * float(x)
    if not math.isfinite(x):
        return "—"
    return format(x, ".2f" if x < 10 else ".1f" if x < 100 else ".0f")


def md_escape(text) -> str:
    """Plain text with Markdown's inline markup characters escaped (for generated prose).

    ``|`` is left alone: :func:`md_table` escapes it in table cells.
    """
    return re.sub(r"([\\`*_\[\]<>$~])", r"\\\1", str(text))


def _cell(v) -> str:
    text = v if isinstance(v, str) else fmt(v)
    return text.replace("|", "\\|").replace("\n", " ")


def md_table(header, rows, align=None) -> Markdown:
    """A Markdown (pipe) table; ``align`` is a string of ``l``, ``r``, ``c`` per column."""
    align = align or "l" * len(header)
    rule = {"l": ":---", "r": "---:", "c": ":---:"}
    lines = ["| " + " | ".join(header) + " |", "| " + " | ".join(rule[a] for a in align) + " |"]
    lines += ["| " + " | ".join(_cell(v) for v in row) + " |" for row in rows]
    return Markdown("\n".join(lines) + "\n")


def bmatrix(M, spec: str = ".5g") -> str:
    """LaTeX ``bmatrix`` of a 2-D array."""
    M = np.atleast_2d(np.asarray(M, dtype=float))
    body = r" \\ ".join(" & ".join(_tex_number(v, spec) for v in row) for row in M)
    return r"\begin{bmatrix} " + body + r" \end{bmatrix}"


def _tex_number(v: float, spec: str) -> str:
    if v == 0:
        return "0"
    text = format(float(v), spec)
    if "e" in text:
        mant, exp = text.split("e")
        return rf"{mant} \cdot 10^{{{int(exp)}}}"
    return text


def equations(*lines: str) -> Math:
    """One displayed block of aligned equations (``&=`` alignment points allowed)."""
    return Math(r"\begin{aligned} " + r" \\[4pt] ".join(lines) + r" \end{aligned}")


def printed(x) -> str:
    """A printed number as the Note prints it (shortest round-trip form)."""
    if isinstance(x, str):
        return x
    text = repr(float(x))
    return text if len(text) <= 10 else format(float(x), ".6g")


PER_BUILD = Path(__file__).resolve().parent / "_build" / ".per_build"
"""Where :func:`per_build` keeps the results of the current build."""


def per_build(name: str, fn, *args, **kwargs):
    """``fn(*args, **kwargs)``, computed once per book build and shared by its pages.

    The notebooks of one build are kernels started by the same Sphinx process, so
    the parent process id identifies the build; the key also holds the package's
    source digest (:func:`replication.artefacts.source_digest`, the one that decides
    whether any stored artefact is current) and the arguments, so a changed package
    or parameter is recomputed. Nothing outlives the build: the folder of an earlier
    build is removed when a new build stores its first result.
    """
    from replication.artefacts import source_digest

    key = hashlib.sha256(f"{source_digest()}|{name}|{args!r}|{sorted(kwargs.items())!r}".encode()).hexdigest()[:20]
    folder = PER_BUILD / f"build-{os.getppid()}"
    path = folder / f"{name}-{key}.pkl"
    if path.is_file():
        with path.open("rb") as f:
            return pickle.load(f)
    value = fn(*args, **kwargs)
    if not folder.is_dir():
        if PER_BUILD.is_dir():
            for old in PER_BUILD.iterdir():
                shutil.rmtree(old, ignore_errors=True)
        folder.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(f".tmp{os.getpid()}")
    with tmp.open("wb") as f:
        pickle.dump(value, f)
    tmp.replace(path)
    return value


def stored_source(read: list[bool], where: str) -> str:
    """Where a page's numbers come from: the stored, current files ``where`` or a computation at this build.

    ``read`` holds, per stored study the page shows, whether it was read (it records this package's
    source digest and the same inputs: :func:`replication.artefacts.records`) or computed now.
    """
    if all(read):
        return f"{where}, current for this package (its source digest and the same inputs)"
    if not any(read):
        return f"computed at this build ({where} is missing or not current)"
    return f"{sum(read)} of {len(read)} read from {where}, the others computed at this build (not current)"


def show_figure(fig, dpi: int = 110) -> None:
    """Display a matplotlib figure as a PNG and close it.

    Rendering explicitly does not depend on the notebook's matplotlib backend:
    ``replication.figures`` selects the non-interactive Agg backend when it is
    imported, which switches off the inline display of figures.
    """
    import io

    import matplotlib.pyplot as plt
    from IPython.display import Image, display

    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=dpi, bbox_inches="tight")
    plt.close(fig)
    display(Image(data=buffer.getvalue(), format="png"))


# --------------------------------------------------------------------------------------------
# the verification entries of results.json (Chapter 4)


def check_value(v) -> str:
    """A checked value: a number, or a list of numbers in brackets."""
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(fmt(x, ".4g") for x in v) + "]"
    return fmt(v, ".6g")


def check_measure(c: dict) -> str:
    """How a verification entry measured its agreement, in words (by the entry's ``kind``)."""
    if c["kind"] == "bracket":
        lo, hi = c["check_value"]
        return f"proven in [{lo:.7g}, {hi:.7g}], width {fmt(c['agreement'], '.1e')}"
    if c["kind"] == "within":
        lo, hi = c["check_value"]
        return f"inside the proven bracket [{lo:.7g}, {hi:.7g}]"
    if c["kind"] == "estimate failed":
        return "this route failed; the bracket does not use it"
    if c["kind"] == "estimate":
        return f"an estimate, {fmt(c['agreement'], '.1e')} from the proven bracket (the result)"
    if c["kind"] == "bound":
        return f"result − bound = {fmt(c['agreement'], '.2e')} ≤ 0"
    return f"relative difference {fmt(c['agreement'], '.1e')} ≤ {fmt(c['tolerance'], '.0e')}"


def check_line(c: dict, prefix: str = "designs.") -> str:
    """A verification entry as one Markdown list item: its mark, what was checked against what, and how."""
    mark = "✔" if c["passed"] else "✘ **failed**"
    against = check_value(c["check_value"]) if c["kind"] not in ("bracket", "within", "estimate") else "a bracket"
    return f"- {mark} `{c['quantity'].removeprefix(prefix)}`: **{check_value(c['value'])}** ({c['method']}) against **{against}** ({c['check_method']}); {check_measure(c)}."


def found_by(proof: str) -> str:
    """How the certificate of a proof was found (the part of its name after "found by"), or the name itself."""
    return proof.split("; found by ", 1)[1] if "; found by " in proof else proof


# --------------------------------------------------------------------------------------------
# ledger rows (Chapter 8)


def show_value(value) -> str:
    """A ledger value: a float as the Note prints it, anything else as text."""
    return printed(value) if isinstance(value, float) else str(value)


def row_id(r: dict) -> str:
    """A row id that may wrap after its dots (the tables have two columns of results)."""
    return "`" + r["id"].replace(".", ".\u200b") + "`"


def small(table: Markdown) -> Markdown:
    """A wide table in the theme's (Bootstrap's) smaller type."""
    return Markdown(":::{container} small\n" + table.data + ":::\n")


def reason_list(title: str, reasons: dict) -> Markdown | None:
    """``{reason: [ids]}`` (:func:`replication.tables.shared_reasons`) as a titled list, or ``None`` if empty."""
    if not reasons:
        return None
    return Markdown(f"**{title}.**\n\n" + "\n".join(f"- {', '.join(f'`{i}`' for i in ids)}: {reason}" for reason, ids in reasons.items()))


def result_table(rows: list[dict], reading: str) -> list:
    """The ledger rows of printed results (or audits) with both columns, the legend and the reasons of each column.

    Returns the Markdown blocks to display, in order.
    """
    from replication.tables import shared_reasons

    table = md_table(
        ["id", "quantity", "printed", "tol.", "reproduced", "rel. error", "status", f"`{reading}`: reproduced", "rel. error", "status"],
        [
            [
                row_id(r),
                f"{r['quantity']} ({r['where']})",
                show_value(r["published"]),
                pct(r["tolerance"], ".0f"),
                fmt(r["reproduced"], ".5g"),
                pct(r["rel_error"]),
                MARK_SHORT[r["status"]],
                fmt(r["reading_reproduced"], ".5g"),
                pct(r["reading_rel_error"]),
                MARK_SHORT[r["reading_status"]],
            ]
            for r in rows
        ],
        "llrrrrcrrc",
    )
    blocks = [small(table), Markdown(f"Status: {MARK_LEGEND}.")]
    for title, key in (("Reasons", "reason"), (f"Reasons under the reading `{reading}`", "reading_reason")):
        listed = reason_list(title, shared_reasons(rows, key))
        if listed is not None:
            blocks.append(listed)
    return blocks


# --------------------------------------------------------------------------------------------
# the forensics study (Chapter 10)

FIGURE_KIND = {"gamma_opt": "γ", "hinf": "‖T‖", "level": "γ̄"}
"""The symbol of each kind of printed attenuation figure in the wide tables."""

FIGURE_MODE = {"folded": "₁", "open": "₂"}
"""The subscript of each wing state (theta = 1 folded, theta = 2 open)."""


def figure_label(pid: str) -> str:
    """A printed figure's short label: ``"hinf.SDH.folded"`` as ``"‖T‖ SDH₁"``."""
    kind, design, *mode = pid.split(".")
    return f"{FIGURE_KIND[kind]} {design}{FIGURE_MODE[mode[0]] if mode else ''}"


def error_cell(err, tol: float) -> str:
    """A relative error as a cell in percent: bold within ``tol``, ``—`` if it could not be computed."""
    err = float(err)
    if math.isinf(err):
        return "—"
    text = pct_value(err)
    return f"**{text}**" if err <= tol else text


def within_mark(err, tol: float) -> str:
    """✔ if the relative error is within ``tol``, else ✘."""
    return "✔" if float(err) <= tol else "✘"


def reading_label(rid: str, highlight: str | None = None) -> str:
    """A reading's id as a table cell that may wrap after its underscores; bold if it is ``highlight``."""
    text = md_escape(rid).replace("\\_", "\\_\u200b")
    return f"**{text}**" if rid == highlight else text


def changes_text(changes: dict) -> str:
    """What a reading changes, as code: ``k = v``, comma-separated; ``(none)`` for no change."""
    return ", ".join(f"`{k} = {v}`" for k, v in changes.items()) if changes else "(none)"


def sigma_text(z: float) -> str:
    """A distance in standard deviations, signed: ``+1.23 σ``."""
    return f"{z:+.2f}\u00a0σ"


# --------------------------------------------------------------------------------------------
# the build itself (Chapter 9)


def versions(names) -> dict:
    """The installed version of each distribution in ``names`` (``"not installed"`` if absent)."""
    from importlib import metadata

    out = {}
    for name in names:
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            out[name] = "not installed"
    return out


def git(*args, cwd: str = "..") -> tuple[str | None, str]:
    """``(output, "")`` of a git command run in ``cwd``, or ``(None, error)`` if it could not run or failed."""
    import subprocess

    try:
        out = subprocess.run(["git", *args], capture_output=True, text=True, timeout=10, cwd=cwd)
    except (OSError, subprocess.SubprocessError) as exc:
        return None, str(exc)
    if out.returncode != 0:
        return None, out.stderr.strip()
    return out.stdout.strip(), ""


# --------------------------------------------------------------------------------------------
# sweeps (Chapter 11) and nested studies as key/value tables (Chapter 12)


def sweep_table(result: dict, advantage, label: str) -> Markdown:
    """A sweep's points: the parameter, the four optimal levels, MJC's ratios and whether the point is certified.

    ``advantage`` is :func:`replication.tables.sweep_advantage` of ``result``.
    """
    return md_table(
        [label, "RC", "SDH folded", "SDH open", "MJC", "MJC / RC", "MJC / max SDH", "certified"],
        [
            [fmt(pt["value"], ".3g"), fmt(pt["RC"]), fmt(pt["SDH_folded"]), fmt(pt["SDH_open"]), fmt(pt["MJC"]), fmt(to_rc, ".3f"), fmt(to_sdh, ".3f"), "✔" if pt["certified"] else "✘"]
            for pt, (_, to_rc, to_sdh) in zip(result["points"], advantage)
        ],
        "rrrrrrrc",
    )
