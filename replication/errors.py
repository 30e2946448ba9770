"""Errors of the package, each naming what went wrong first, and the command line's one-line report."""

from __future__ import annotations

import os
import re
from contextlib import contextmanager
from contextvars import ContextVar

__all__ = [
    "ConfigError",
    "SolverFailure",
    "VerificationError",
    "InfeasibleError",
    "report",
    "print_error",
    "failure_context",
    "brief",
    "short_error",
    "shown",
    "EXIT_CHECK_FAILED",
    "EXIT_BAD_INPUT",
    "EXIT_NUMERICAL",
]

EXIT_CHECK_FAILED = 1
"""Exit status of a check that did not hold."""

EXIT_BAD_INPUT = 2
"""Exit status for bad input: a parameter, an option, a file."""

EXIT_NUMERICAL = 3
"""Exit status for a numerical failure: a solver, an infeasible level, a verification."""

TRACEBACK_ENV = "REPLICATE_TRACEBACK"
"""Set this environment variable to 1 to get the traceback of an unexpected error instead of its one line."""

BRIEF_CHARS = 200
"""Longest excerpt of an exception's message in the one-line report."""


class ConfigError(ValueError):
    """A parameter, a reading or a configuration file is invalid.

    The message names the offending parameter (or file) first.
    """


class SolverFailure(RuntimeError):
    """An SDP solver did not return ``optimal`` after every recovery attempt."""


class InfeasibleError(ValueError):
    """The requested level (gamma) is not achievable: the LMIs are infeasible."""


class VerificationError(RuntimeError):
    """Two independent methods disagree beyond tolerance: the number is not reported."""


_CONTEXT: ContextVar[dict | None] = ContextVar("replication_failure_context", default=None)


@contextmanager
def failure_context(stage: str, advice: str = ""):
    """Say, in the report of a numerical failure inside the block, where it happened and what to change.

    Yields the context (a dict); a caller may update its ``"stage"`` as the computation advances.
    """
    context = {"stage": stage, "advice": advice}
    token = _CONTEXT.set(context)
    try:
        yield context
    except Exception as exc:
        if not hasattr(exc, "failure_context"):  # the innermost context names the stage
            try:
                exc.failure_context = dict(context)
            except AttributeError:
                pass
        raise
    finally:
        _CONTEXT.reset(token)


def shown(value, limit: int = 80) -> str:
    """``repr(value)`` cut to ``limit`` characters: a message stays short whatever the input holds."""
    text = repr(value)
    return text if len(text) <= limit else text[: limit - 3] + "..."


def _detail(inside: str) -> bool:
    """A parenthesised part that is detail: options or attempts (``:;{'=``), or a number among words."""
    return bool(re.search(r"[:;{'=]", inside)) or (" " in inside.strip() and bool(re.search(r"\d", inside)))


def brief(message: str, limit: int = BRIEF_CHARS) -> str:
    """The first clause of a long one-line message: parenthesised details and repeated attempts dropped.

    A solver failure lists every attempt (solver, options, margin) and can run
    to kilobytes; its first clause names the LMI and what went wrong.
    """
    text = " ".join(str(message).split())
    previous = None
    while previous != text:  # drop (nested) parenthesised details, innermost first: options, attempts, "margin 1e-08"
        previous, text = text, re.sub(r"\s*\(([^()]*)\)", lambda m: "" if _detail(m[1]) else m[0].replace("(", "\x01").replace(")", "\x02"), text)
    text = text.replace("\x01", "(").replace("\x02", ")")
    text = text.split("; ")[0].strip() or " ".join(str(message).split())
    return text if len(text) <= limit else text[: limit - 3].rstrip() + "..."


def short_error(message: str, attempts: int = 1) -> str:
    """A failure message cut to its first ``attempts`` ``;``-separated attempts, with the count of the rest.

    A certified solve that failed lists every attempt; the first names what went wrong.

    Parameters
    ----------
    message : str
    attempts : int
        How many attempts to keep.

    Returns
    -------
    str

    Examples
    --------
    >>> short_error("a failed; b failed; c failed")
    'a failed; … (2 further attempts)'
    """
    parts = [p.strip() for p in str(message).split("; ")]
    if len(parts) <= attempts:
        return str(message)
    rest = len(parts) - attempts
    return "; ".join(parts[:attempts]) + f"; … ({rest} further attempt{'s' if rest > 1 else ''})"


def _numerical(exc: BaseException) -> bool:
    return isinstance(exc, (SolverFailure, VerificationError, InfeasibleError, ArithmeticError, ValueError, MemoryError)) or type(exc).__name__ == "SolverError"


def _failure_line(exc: BaseException) -> str:
    context = getattr(exc, "failure_context", None) or _CONTEXT.get() or {}
    what = {SolverFailure: "the solver failed", InfeasibleError: "infeasible", VerificationError: "a verification did not pass", MemoryError: "out of memory"}
    kind = next((v for k, v in what.items() if isinstance(exc, k)), "numerical failure" if _numerical(exc) else f"unexpected {type(exc).__name__}")
    where = context.get("stage") or "computation"
    line = f"{where}: {kind}: {brief(exc) or type(exc).__name__}"
    if context.get("advice"):
        line += f". {context['advice']}"
    if not _numerical(exc):
        line += f" (set {TRACEBACK_ENV}=1 for the traceback)"
    return line


def print_error(message: str) -> None:
    """Print ``error: message`` as one line on stderr, on a line of its own (after a progress bar's ``\\r``)."""
    import sys

    stream = sys.stderr
    if not getattr(stream, "at_line_start", True):
        stream.write("\n")
    print(f"error: {' '.join(str(message).split())}", file=stream, flush=True)


def report(fn, *args) -> int:
    """Run a command ``fn(*args)``; on a failure print one line on stderr and return the exit status.

    Returns ``fn``'s exit status, :data:`EXIT_BAD_INPUT` (2) for bad input
    (:class:`ConfigError`, or a file that cannot be read or written),
    :data:`EXIT_NUMERICAL` (3) when a solver failed, a level was infeasible, a
    verification did not pass or the numerics failed otherwise (the line
    names the stage and, under :func:`failure_context`, what to change).
    Another exception is reported the same way with status 3, unless the
    environment variable :data:`TRACEBACK_ENV` is set. Interruptions
    (``KeyboardInterrupt``) propagate.
    """
    try:
        return fn(*args)
    except ConfigError as exc:
        print_error(str(exc))
        return EXIT_BAD_INPUT
    except OSError as exc:
        print_error(f"{exc.filename if exc.filename is not None else 'a file'}: {exc.strerror or brief(exc)}")
        return EXIT_BAD_INPUT
    except Exception as exc:
        if not _numerical(exc) and os.environ.get(TRACEBACK_ENV):
            raise
        print_error(_failure_line(exc))
        return EXIT_NUMERICAL
