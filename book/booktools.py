"""Presentation helpers shared by the book's notebooks (formatting only).

Nothing here computes anything about the model: every number shown by the
book comes from :mod:`replication`. These helpers only turn numbers into
Markdown tables and LaTeX matrices (pandas is not a dependency of the book),
and :func:`per_build` lets the pages of one build share a result instead of
recomputing it.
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


def short_error(message: str, attempts: int = 1) -> str:
    """A failure message cut to its first ``attempts`` ``;``-separated attempts, with the count of the rest."""
    parts = [p.strip() for p in str(message).split("; ")]
    if len(parts) <= attempts:
        return str(message)
    rest = len(parts) - attempts
    return "; ".join(parts[:attempts]) + f"; … ({rest} further attempt{'s' if rest > 1 else ''})"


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
