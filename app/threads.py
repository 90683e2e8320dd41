"""BLAS threads, decided in one place.

Our linear algebra is small dense matrices; OpenBLAS threads only add contention there (a
ch2 fit took 16x longer with 2 threads on a busy 2-core machine).  Importing proactive
sets one BLAS thread unless the user set ``OPENBLAS_NUM_THREADS``: through the variable
when numpy is not loaded yet (its BLAS reads it when it loads), else through
threadpoolctl on the BLAS already loaded.  Sweep workers get one thread of every kind
(THREAD_VARS) before they start.
"""

from __future__ import annotations

import os
import sys

BLAS_VAR = "OPENBLAS_NUM_THREADS"
THREAD_VARS = ("OMP_NUM_THREADS", BLAS_VAR, "MKL_NUM_THREADS", "NUMEXPR_NUM_THREADS",
               "VECLIB_MAXIMUM_THREADS")
"""Set to 1 in pool workers so K workers on K cores do not oversubscribe them."""


def one_blas_thread() -> None:
    """One BLAS thread in this process (and its children), unless BLAS_VAR is set."""
    if BLAS_VAR in os.environ:
        return
    os.environ[BLAS_VAR] = "1"
    if "numpy" in sys.modules:  # loaded before proactive: the variable comes too late
        from threadpoolctl import threadpool_limits

        threadpool_limits(limits=1, user_api="blas")
