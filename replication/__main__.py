"""``python -m replication``: see :mod:`replication.cli`."""

import os
import sys

# Small dense matrices: BLAS threads only cost time here (measured: 20x slower under load).
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")

from .cli import main  # noqa: E402

sys.exit(main())
