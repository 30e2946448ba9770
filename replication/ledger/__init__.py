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

Layout: ``ledger.rows`` builds the rows and holds them to their declared
status, ``ledger.verify`` verifies a results file, ``ledger.tables`` writes
``ledger.csv`` and ``ledger.md``; every name is re-exported here.
"""

from .rows import (
    EFFORT_CLAIMS,
    FIELDS,
    GROUPS,
    INPUT_TOL,
    READING_FIELDS,
    STATUSES,
    add_reading_column,
    as_float,
    build_ledger,
    check_ledger,
    claim_holds,
    claim_measurements,
    effort_verdicts,
    group,
    load_declared,
    lookup,
    reading_verdict,
    rel_error,
    status_of,
    summary,
    verdict,
)
from .tables import to_csv, to_markdown
from .verify import BOUNDED, BOUNDS_RTOL, NONFINITE, RESULTS_DIGITS, RESULTS_RTOL, agree, differences, row_problems, validate_rows, verify

__all__ = [
    "FIELDS",
    "READING_FIELDS",
    "GROUPS",
    "STATUSES",
    "INPUT_TOL",
    "RESULTS_RTOL",
    "RESULTS_DIGITS",
    "NONFINITE",
    "BOUNDED",
    "BOUNDS_RTOL",
    "add_reading_column",
    "agree",
    "as_float",
    "build_ledger",
    "check_ledger",
    "claim_holds",
    "claim_measurements",
    "differences",
    "EFFORT_CLAIMS",
    "effort_verdicts",
    "group",
    "load_declared",
    "lookup",
    "reading_verdict",
    "rel_error",
    "row_problems",
    "status_of",
    "summary",
    "to_csv",
    "to_markdown",
    "validate_rows",
    "verdict",
    "verify",
]
