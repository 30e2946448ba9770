"""SIGINT and SIGTERM as interruptions, whatever a solver does with them.

A command of the command line runs inside :func:`handling`: the first SIGINT
(Ctrl-C) or SIGTERM terminates the worker processes and raises
:class:`Interrupted`, which the command line turns into exit status 130 (143)
and one line on stderr, with nothing written.

A solver may trap a signal: SCS installs its own SIGINT handler while it
solves and, on Ctrl-C, returns "interrupted", which cvxpy reports as a solver
failure and :func:`replication.sdp.solve` then retries (measured: the run went
on, exited 0 and wrote different results). :func:`deferred` prevents this:
inside it SIGINT and SIGTERM are blocked in the calling thread, so no handler
(SCS's included) sees them, and a signal that arrived is raised when the block
ends. The command line creates its worker pool inside :func:`deferred` as
well, so that the pool's threads block the signals too (a signal goes to a
thread that does not block it).
"""

from __future__ import annotations

import logging
import multiprocessing
import os
import signal
import threading
from contextlib import contextmanager

__all__ = ["SIGNALS", "THREADED_LIBRARIES", "Interrupted", "handling", "deferred", "load_threaded_libraries", "check", "arrived", "received", "finish", "stop_children", "worker_init"]

SIGNALS = (signal.SIGINT, signal.SIGTERM)
"""The signals that interrupt a command."""

_MASKABLE = hasattr(signal, "pthread_sigmask")

_state = {"received": None, "armed": False, "depth": 0}
"""``received``: the first signal since :func:`handling` began; ``armed``: a signal raises
(cleared by :func:`finish`); ``depth``: nesting of :func:`deferred`."""


class Interrupted(KeyboardInterrupt):
    """A command was interrupted by ``signum`` (a ``KeyboardInterrupt``, so no solver wrapper retries it)."""

    def __init__(self, signum: int):
        super().__init__(signum)
        self.signum = int(signum)

    @property
    def exit_status(self) -> int:
        """``128 + signum``: 130 for SIGINT, 143 for SIGTERM."""
        return 128 + self.signum

    def __str__(self) -> str:
        return f"interrupted by {signal.Signals(self.signum).name}"


def received() -> int | None:
    """The first signal received since :func:`handling` began, or ``None``."""
    return _state["received"]


def check() -> None:
    """Raise :class:`Interrupted` if a signal was received (one a library swallowed, say)."""
    if _state["received"] is not None and _state["armed"]:
        raise Interrupted(_state["received"])


def finish() -> None:
    """The command has committed its outputs: from now on a signal is recorded, not raised."""
    _state["armed"] = False


def stop_children(timeout: float = 2.0) -> None:
    """Terminate this process's worker processes (``multiprocessing`` children) and wait for them."""
    children = multiprocessing.active_children()
    for p in children:
        p.terminate()
    for p in children:
        p.join(timeout)
        if p.is_alive():
            p.kill()
            p.join(timeout)


def _handler(signum, frame) -> None:
    first = _state["received"] is None
    if first:
        _state["received"] = signum
    if first and _state["armed"]:
        logging.disable(logging.CRITICAL)  # the command ends: its one line is printed, not the logs of stopping workers
        stop_children()
        if _state["depth"] == 0:
            raise Interrupted(signum)


@contextmanager
def handling():
    """Install the handlers of :data:`SIGNALS` for one command; restore the previous ones afterwards.

    Outside the main thread (where Python cannot install handlers) this does nothing.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = {s: signal.getsignal(s) for s in SIGNALS}
    logging_disabled = logging.root.manager.disable
    _state.update(received=None, armed=True, depth=0)
    for s in SIGNALS:
        signal.signal(s, _handler)
    try:
        yield
    finally:
        _state.update(received=None, armed=False)
        for s, h in previous.items():
            signal.signal(s, h)
        logging.disable(logging_disabled)


THREADED_LIBRARIES = ("numpy", "scipy.linalg", "slycot")
"""The libraries whose import starts threads (each bundles an OpenBLAS that starts its workers when loaded)."""


def load_threaded_libraries() -> None:
    """Import :data:`THREADED_LIBRARIES` inside :func:`deferred`: the threads they start block SIGINT and SIGTERM.

    A process-directed signal is delivered to a thread that does not block it;
    with every thread but the main one blocking them, the signal reaches the
    main thread's handler. The command line calls this before a command runs
    (not for ``--help`` or a command-line error, which need none of them).
    """
    import importlib

    with deferred():
        for name in THREADED_LIBRARIES:
            importlib.import_module(name)


@contextmanager
def deferred():
    """Hold SIGINT and SIGTERM until the block ends, then raise the one that arrived.

    Blocks the signals in the calling thread (threads and processes started
    inside inherit the block) so that no C-level handler, such as a solver's,
    can take them; under :func:`handling` a signal that arrived raises
    :class:`Interrupted` when the block ends, otherwise Python's default
    handler (``KeyboardInterrupt``) runs then.
    """
    old = signal.pthread_sigmask(signal.SIG_BLOCK, SIGNALS) if _MASKABLE else None
    _state["depth"] += 1
    try:
        yield
    finally:
        try:
            if old is not None:
                signal.pthread_sigmask(signal.SIG_SETMASK, old)  # a pending signal is delivered here
        finally:
            _state["depth"] -= 1
    if _state["depth"] == 0:
        check()


def _take_pending() -> None:
    """Take a signal pending in this thread (blocked by :func:`deferred`) and record it."""
    if not (_MASKABLE and hasattr(signal, "sigtimedwait")) or not set(SIGNALS) & signal.sigpending():
        return
    info = signal.sigtimedwait(SIGNALS, 0)
    if info is not None and _state["received"] is None:
        _state["received"] = info.si_signo


def arrived() -> bool:
    """Under :func:`handling`, inside :func:`deferred`: has a signal arrived (pending ones included)?

    ``False`` outside :func:`handling` or after :func:`finish` (a pending signal then goes to
    whatever handler is installed when :func:`deferred` ends).
    """
    if not _state["armed"]:
        return False
    _take_pending()
    return _state["received"] is not None


def worker_init() -> None:
    """Initializer of the command line's worker processes: the parent decides, so SIGINT is ignored.

    SIGTERM keeps its default action (the parent terminates its workers with
    it) and both signals are unblocked (a worker forked inside
    :func:`deferred` inherits the block). A process forked while a command
    runs gets the same (:func:`os.register_at_fork`), whoever forks it: it
    must not take a SIGTERM for an interruption of its own and carry on.
    """
    _state.update(received=None, armed=False, depth=0)
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    if _MASKABLE:
        signal.pthread_sigmask(signal.SIG_UNBLOCK, SIGNALS)


def _after_fork_in_child() -> None:
    if _state["armed"] or _state["depth"]:
        worker_init()


if hasattr(os, "register_at_fork"):
    os.register_at_fork(after_in_child=_after_fork_in_child)
