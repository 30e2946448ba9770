"""Shared by the benchmark scripts: where their tables go and how they are written."""

import datetime
import json
from pathlib import Path

RESULTS = Path(__file__).resolve().parent / "results"
"""The folder of the benchmark tables (shown by the book's Performance chapter)."""


def write_table(path: Path, table: dict) -> Path:
    """Write ``table`` as sorted, indented JSON to ``path`` (temporary file, then rename); return ``path``.

    The table records the UTC date of its measurement under ``measured`` (the book labels it with it).
    """
    table = {"measured": datetime.datetime.now(datetime.UTC).date().isoformat(), **table}
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(".json.tmp")
    tmp.write_text(json.dumps(table, indent=1, sort_keys=True) + "\n")
    tmp.replace(path)
    return path
