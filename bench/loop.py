"""Loop benchmark: one ch4-multi trial end to end on the discrete backend, where its
time goes by stage, and a sweep of active + passive arms in the local process pool
against one process, all in this run.

    python bench/loop.py [--scenario scenarios/ch4-multi.toml] [--trials 50]
                         [--compare-trials 10] [--workers 2]
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

from proactive.config import load_scenario  # noqa: E402
from proactive.runs.assemble import run_scenario  # noqa: E402
from proactive.runs.sweep import LocalExecutor, SerialExecutor, run_sweep  # noqa: E402


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", default=str(ROOT / "scenarios" / "ch4-multi.toml"))
    ap.add_argument("--trials", type=int, default=50, help="trials of the full sweep")
    ap.add_argument("--compare-trials", type=int, default=10,
                    help="trials of the pool-vs-one-process comparison")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--set", dest="overrides", action="append", default=[])
    args = ap.parse_args(argv)
    sc = load_scenario(args.scenario, args.overrides)
    print(f"### {sc.name}: {sc.loop.batches} batches x {sc.loop.trajectories} trajectories x "
          f"{sc.loop.length} steps, planner {sc.robot1.planner}, "
          f"{sc.inference.estimator}+{sc.inference.likelihood}\n")
    print("| run | total s | planning s | rollout s | inference s |")
    print("|---|---|---|---|---|")
    for arm in ("passive", "active"):
        import dataclasses

        s = dataclasses.replace(sc, loop=dataclasses.replace(sc.loop, active=arm == "active"))
        t0 = time.perf_counter()
        out = run_scenario(s)
        total = time.perf_counter() - t0
        t = out.timings
        print(f"| one trial, {arm} | {total:.2f} | {t['planning']:.2f} | {t['rollout']:.2f} | "
              f"{t['inference']:.2f} |", flush=True)
    print()
    print("| sweep | trials x arms | workers | wall s | speed-up |")
    print("|---|---|---|---|---|")
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        a = run_sweep(sc, args.compare_trials, Path(tmp) / "one", executor=SerialExecutor(),
                      progress=False)
        one = time.perf_counter() - t0
        t0 = time.perf_counter()
        b = run_sweep(sc, args.compare_trials, Path(tmp) / "pool",
                      executor=LocalExecutor(args.workers), progress=False)
        pool = time.perf_counter() - t0
        same = a["aggregates"] == b["aggregates"]
        print(f"| one process | {args.compare_trials} x 2 | 1 | {one:.1f} | 1.0x |")
        print(f"| local pool | {args.compare_trials} x 2 | {args.workers} | {pool:.1f} | "
              f"{one / pool:.2f}x (same numbers: {same}) |", flush=True)
        t0 = time.perf_counter()
        run_sweep(sc, args.trials, Path(tmp) / "full", executor=LocalExecutor(args.workers),
                  progress=False)
        print(f"| local pool | {args.trials} x 2 | {args.workers} | "
              f"{time.perf_counter() - t0:.1f} | — |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
