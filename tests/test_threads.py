"""proactive.threads: one BLAS thread, whether numpy loads before proactive or after, and
the user's own OPENBLAS_NUM_THREADS wins."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest

from tests.helpers import ROOT

PROBE = ("import json, numpy, proactive, threadpoolctl; "
         "print(json.dumps([i['num_threads'] for i in threadpoolctl.threadpool_info() "
         "if i['user_api'] == 'blas']))")


def _blas_threads(code: str, **env) -> list[int]:
    base = {k: v for k, v in os.environ.items() if k != "OPENBLAS_NUM_THREADS"}
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT,
                       env={**base, **env}, timeout=120)
    assert r.returncode == 0, r.stderr
    return json.loads(r.stdout)


@pytest.mark.parametrize("order", ["numpy first", "proactive first"])
def test_one_blas_thread_in_either_import_order(order):
    code = PROBE if order == "numpy first" else "import proactive; " + PROBE
    threads = _blas_threads(code)
    assert threads and all(t == 1 for t in threads), threads


def test_the_users_setting_wins():
    if (os.cpu_count() or 1) < 2:
        pytest.skip("one CPU: OpenBLAS uses one thread whatever is asked")
    assert all(t == 2 for t in _blas_threads(PROBE, OPENBLAS_NUM_THREADS="2"))
