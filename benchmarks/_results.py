"""Shared by the benchmark scripts: where their tables go and how they are written."""

import datetime
from pathlib import Path

from replication.files import write_json

RESULTS = Path(__file__).resolve().parent / "results"
"""The folder of the benchmark tables (shown by the book's Performance chapter)."""


def write_table(path: Path, table: dict) -> Path:
    """Write ``table`` as sorted, indented JSON to ``path`` as one step (:func:`replication.files.write_json`); return ``path``.

    The table records the UTC date of its measurement under ``measured`` (the book labels it with it).
    """
    table = {"measured": datetime.datetime.now(datetime.UTC).date().isoformat(), **table}
    path.parent.mkdir(parents=True, exist_ok=True)
    return write_json(path, table, allow_nan=True)
