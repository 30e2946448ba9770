"""Shared by the benchmark scripts: where their tables go and how they are written."""

from pathlib import Path

from replication.files import write_json

RESULTS = Path(__file__).resolve().parent / "results"
"""The folder of the benchmark tables (shown by the book's Performance chapter)."""


def write_table(path: Path, table: dict) -> Path:
    """Write ``table`` as sorted, indented JSON to ``path``, as one step (:func:`replication.files.write_json`); return ``path``."""
    path.parent.mkdir(parents=True, exist_ok=True)
    return write_json(path, table, allow_nan=True)
