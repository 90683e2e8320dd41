"""BLAS threads, decided in one place.

Our linear algebra is small dense matrices; OpenBLAS threads only add contention there (a
ch2 fit took 16x longer with 2 threads on a busy 2-core machine).  Importing proactive
sets one BLAS thread unless the user set ``OPENBLAS_NUM_THREADS``: through the variable
when numpy is not loaded yet (its BLAS reads it when it loads), else through
threadpoolctl on the BLAS already loaded.  Sweep workers get one thread of every kind
(THREAD_VARS) before they start.

Value of information evaluates its hypotheses in ``PROACTIVE_THREADS`` threads (default:
the CPUs this process may use; SciPy's sparse products release the GIL), each hypothesis
on its own, so a result does not depend on the count.
"""

from __future__ import annotations

import os
import sys
from collections.abc import Callable, Iterable
from concurrent.futures import ThreadPoolExecutor

BLAS_VAR = "OPENBLAS_NUM_THREADS"
POOL_VAR = "PROACTIVE_THREADS"
THREAD_VARS = ("OMP_NUM_THREADS", BLAS_VAR, "MKL_NUM_THREADS", "NUMEXPR_NUM_THREADS",
               "VECLIB_MAXIMUM_THREADS", POOL_VAR)
"""Set to 1 in pool workers so K workers on K cores do not oversubscribe them."""


def one_blas_thread() -> None:
    """One BLAS thread in this process (and its children), unless BLAS_VAR is set."""
    if BLAS_VAR in os.environ:
        return
    os.environ[BLAS_VAR] = "1"
    if "numpy" in sys.modules:  # loaded before proactive: the variable comes too late
        from threadpoolctl import threadpool_limits

        threadpool_limits(limits=1, user_api="blas")


def pool_threads() -> int:
    """The threads that map_threads uses: POOL_VAR, else the CPUs this process may use."""
    value = os.environ.get(POOL_VAR, "")
    if value.strip().isdigit() and int(value) > 0:
        return int(value)
    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (
        os.cpu_count() or 1)


def map_threads(f: Callable, items: Iterable) -> list:
    """[f(x) for x in items], in pool_threads() threads (a pool for this call only: a
    process forked later inherits no idle pool), in the items' order."""
    items = list(items)
    workers = min(pool_threads(), len(items))
    if workers <= 1:
        return [f(x) for x in items]
    with ThreadPoolExecutor(workers) as pool:
        return list(pool.map(f, items))
