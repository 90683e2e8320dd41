"""Planner benchmark: build + solve on two-robot joint floors, ours against
mdptoolbox-hiive's ValueIteration on the same CSR matrices, in child processes so
each row's peak RSS is its own.

For each floor (5x5, 8x8, 10x10, 16x16; deterministic, robot2 "goal" policy): build
time of the sparse joint model, our VI (sup-norm stop 1e-8) and EM (Z 100, H 15; the
least time of --repeats runs each; EM's time to its policy, then with the exact value
of that policy, which VI gets for free),
then hiive: its constructor as shipped (input checks and its iteration bound, a
Python loop over states) and with both skipped (skip_check=True, bound patched out),
and its solver loop (.run(), epsilon 0.01) against our VI run for the same number
of sweeps.  hiive is a bench-only dependency
(pip install mdptoolbox-hiive).

    python bench/planner.py [--sizes 5 8 10 16] [--repeats 5] [--hiive-timeout 120]
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # before numpy loads (see sim/__init__.py)

import argparse
import multiprocessing as mp
import resource
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _rss_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def _world(size: int):
    from proactive.config import scenario_from_dict
    from proactive.runs.assemble import multi_world

    return multi_world(scenario_from_dict({
        "floor": {"rows": size, "cols": size, "slip": 0.0},
        "robot2": {"policy": "goal", "goal": size - 1, "start": size * (size - 1)},
        "robot1": {"start": size * size - 1, "goal": 0},
        "inference": {"kernels": [0, size - 1]},
    }))


def _best(f, repeats: int):
    """(least wall seconds over ``repeats`` calls of f, f's last result)."""
    best, out = float("inf"), None
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = f()
        best = min(best, time.perf_counter() - t0)
    return best, out


def ours(size: int, repeats: int, q) -> None:
    import numpy as np

    from proactive.planner.em import em_plan
    from proactive.planner.vi import sparse_value_iteration

    w = _world(size)
    t0 = time.perf_counter()
    P = w.joint.transitions(w.pi2)
    build = time.perf_counter() - t0
    vi, (V, _, _, sweeps) = _best(lambda: sparse_value_iteration(P, w.R, 0.9, tol=1e-8), repeats)
    start = np.append(w.starts, 0.0)

    def em(**kw):
        res = [em_plan(P, w.R, 0.9, horizon=15, iterations=100, start=start, **kw)
               for _ in range(repeats)]
        return min(r.seconds for r in res), res[-1]  # seconds: to the policy, V excluded

    em_s, full = em()
    em_total, _ = _best(lambda: em_plan(P, w.R, 0.9, horizon=15, iterations=100, start=start),
                        repeats)
    em_tol_s, early = em(tolerance=1e-3)
    q.put({"states": w.joint.S, "nnz": sum(p.nnz for p in P), "build": build, "vi": vi,
           "vi_sweeps": sweeps, "em": em_s, "em_total": em_total, "em_tol": em_tol_s,
           "em_tol_z": early.iterations, "em_value": float(start @ full.V) / float(start @ V),
           "em_tol_value": float(start @ early.V) / float(start @ V), "rss_mb": _rss_mb()})


def run_hiive(size: int, skip_check: bool, q) -> None:
    import hiive.mdptoolbox.mdp as mdp
    import numpy as np

    from proactive.planner.vi import sparse_value_iteration, stack_actions

    w = _world(size)
    P = w.joint.transitions(w.pi2)
    R = w.R
    if skip_check:  # also skip the O(S^2) Python loop of its iteration bound (Puterman 6.6.6)
        mdp.ValueIteration._boundIter = lambda self, epsilon: None
    t0 = time.perf_counter()
    solver = mdp.ValueIteration(P, R, 0.9, epsilon=0.01, max_iter=10_000, skip_check=skip_check)
    ctor = time.perf_counter() - t0
    t0 = time.perf_counter()
    solver.run()
    run = time.perf_counter() - t0
    M = stack_actions(P)  # like hiive's tuple of matrices: built before its loop is timed
    t0 = time.perf_counter()
    sparse_value_iteration(M, R, 0.9, tol=0.0, max_iterations=solver.iter)
    ours_same = time.perf_counter() - t0
    V, _, _, _ = sparse_value_iteration(P, R, 0.9, tol=1e-10)
    q.put({"ctor": ctor, "run": run, "iters": solver.iter, "ours_same_sweeps": ours_same,
           "max_abs_V_diff": float(np.abs(np.asarray(solver.V) - V).max()), "rss_mb": _rss_mb()})


def _child(target, args, timeout: float, mem_gb: float | None = None):
    ctx = mp.get_context("spawn")
    q = ctx.Queue()
    p = ctx.Process(target=_limited, args=(target, args, q, mem_gb))
    p.start()
    p.join(timeout)
    if p.is_alive():
        p.kill()
        p.join()
        return {"error": f"timed out after {timeout:.0f} s"}
    if p.exitcode != 0:
        return {"error": f"failed (exit {p.exitcode}; memory limit {mem_gb} GB)"}
    return q.get()


def _limited(target, args, q, mem_gb):
    if mem_gb:
        lim = int(mem_gb * 2**30)
        resource.setrlimit(resource.RLIMIT_AS, (lim, lim))
    target(*args, q)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", type=int, nargs="+", default=[5, 8, 10, 16])
    ap.add_argument("--repeats", type=int, default=5,
                    help="our VI and EM: least time over this many runs")
    ap.add_argument("--hiive-timeout", type=float, default=120.0)
    ap.add_argument("--hiive-mem-gb", type=float, default=12.0)
    args = ap.parse_args(argv)
    try:
        import hiive.mdptoolbox  # noqa: F401
        have_hiive = True
    except ImportError:
        have_hiive = False
        print("mdptoolbox-hiive is not installed: pip install mdptoolbox-hiive", file=sys.stderr)
    print("| floor | joint states | build s | VI s (sweeps) | EM s (Z 100, H 15): policy / "
          "+ its value | EM / VI | EM value / VI value | EM, tolerance 1e-3: s (Z) | / VI | "
          "value / VI value | build + VI s | peak RSS MB | hiive ctor s (checks / skip_check) "
          "| hiive run s (iters) | our VI, same sweeps, s | hiive run / ours | "
          "hiive peak RSS MB |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    for size in args.sizes:
        o = _child(ours, (size, args.repeats), 600)
        row = (f"| {size}x{size} | {o['states']:,} | {o['build']:.3f} | {o['vi']:.4f} "
               f"({o['vi_sweeps']}) | {o['em']:.4f} / {o['em_total']:.4f} | "
               f"{o['em'] / o['vi']:.1f}x | {o['em_value']:.4f} | {o['em_tol']:.4f} "
               f"({o['em_tol_z']}) | {o['em_tol'] / o['vi']:.1f}x | {o['em_tol_value']:.4f} | "
               f"{o['build'] + o['vi']:.3f} | {o['rss_mb']:.0f} |")
        if have_hiive:
            checked = _child(run_hiive, (size, False), args.hiive_timeout, args.hiive_mem_gb)
            skipped = _child(run_hiive, (size, True), args.hiive_timeout, args.hiive_mem_gb)
            c = f"{checked['ctor']:.2f}" if "ctor" in checked else checked["error"]
            if "ctor" in skipped:
                row += (f" {c} / {skipped['ctor']:.2f} | {skipped['run']:.3f} "
                        f"({skipped['iters']}) | {skipped['ours_same_sweeps']:.3f} | "
                        f"{skipped['run'] / skipped['ours_same_sweeps']:.1f}x | "
                        f"{skipped['rss_mb']:.0f} |")
            else:
                row += f" {c} / {skipped['error']} | — | — | — | — |"
        print(row, flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
