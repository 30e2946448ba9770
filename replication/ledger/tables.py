"""The ledger as text: CSV (``ledger.csv``) and a Markdown table (``ledger.md``)."""

from __future__ import annotations

import csv
import io

from .rows import FIELDS, READING_FIELDS

__all__ = ["to_csv", "to_markdown"]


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
