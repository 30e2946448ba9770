"""The entry point of ``python -m replication`` and of the console script ``replicate``: see :mod:`replication.cli`.

:func:`main` sets the thread settings, then imports the command line (and so numpy,
lazily); nothing is set by importing this module or the library.
"""

import gc
import os
import sys

THREAD_SETTINGS = {"OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1"}
"""Small dense matrices: BLAS threads only cost time here (measured: 20x slower under load). Set unless already set."""


def main(argv=None) -> int:
    """Run the command line with single-threaded BLAS; return its exit status.

    The settings (:data:`THREAD_SETTINGS`, :func:`os.environ.setdefault`) take effect
    because numpy is imported after them: neither ``replication`` nor
    :mod:`replication.cli` imports it at import time. Worker processes inherit them.

    Parameters
    ----------
    argv : list of str, optional
        The arguments (default: ``sys.argv[1:]``).
    """
    for name, value in THREAD_SETTINGS.items():
        os.environ.setdefault(name, value)
    from .cli import main as cli_main

    status = cli_main(argv)
    gc.freeze()  # the interpreter's last collections over the libraries' objects took 0.4 s of each command (measured)
    return status


if __name__ == "__main__":
    sys.exit(main())
