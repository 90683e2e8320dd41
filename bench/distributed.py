"""Ray benchmark: one sweep of active + passive arms on a local Ray instance with 1 and
with ``--workers`` workers, and in the local process pool, all in this run; the
speed-up is Ray-on-N against Ray-on-1, and every sweep must give the same numbers.

    python bench/distributed.py [--scenario scenarios/ch4-multi.toml] [--trials 50] [--workers 2]
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # before numpy loads (see sim/__init__.py)

import argparse
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

from proactive.config import ScenarioError, load_scenario  # noqa: E402
from proactive.runs.sweep import LocalExecutor, RayExecutor, run_sweep  # noqa: E402


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", default=str(ROOT / "scenarios" / "ch4-multi.toml"))
    ap.add_argument("--trials", type=int, default=50)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--set", dest="overrides", action="append", default=[])
    args = ap.parse_args(argv)
    sc = load_scenario(args.scenario, args.overrides)
    try:
        RayExecutor(1)
    except ScenarioError as err:
        print(f"Ray is not installed here ({err}); no Ray rows.")
        return 0
    print(f"### {sc.name}: {args.trials} trials x 2 arms, {os.cpu_count()} CPUs\n")
    print("| sweep | workers | wall s | speed-up vs Ray on 1 | same numbers as Ray on 1 |")
    print("|---|---|---|---|---|")
    runs = [("Ray, local instance", 1, lambda: RayExecutor(1)),
            ("Ray, local instance", args.workers, lambda: RayExecutor(args.workers)),
            ("local process pool", args.workers, lambda: LocalExecutor(args.workers))]
    base = base_aggs = None
    walls = []
    with tempfile.TemporaryDirectory() as tmp:
        for i, (name, workers, make) in enumerate(runs):
            t0 = time.perf_counter()
            doc = run_sweep(sc, args.trials, Path(tmp) / str(i), executor=make(),
                            progress=False)
            wall = time.perf_counter() - t0
            if base is None:
                base, base_aggs = wall, doc["aggregates"]
            walls.append(wall)
            same = doc["aggregates"] == base_aggs
            print(f"| {name} | {workers} | {wall:.1f} | {base / wall:.2f}x | {same} |",
                  flush=True)
            if not same:
                print("\nnumbers differ from the Ray-on-1 sweep")
                return 1
    print(f"\n- Ray on {args.workers} workers against the local pool on {args.workers}: "
          f"{walls[2] / walls[1]:.2f}x (above 1: Ray faster); Ray on {args.workers} against "
          f"Ray on 1: {walls[0] / walls[1]:.2f}x (target >= 1.6x)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
