"""Defaults audit: floors of 3 x 3 to 32 x 32 cells, open and shelved, written with only
floor, robot2 and robot1 keys (runs.audit); robot1's default plan against the oracle's,
and a default run's timings on the smaller ones.

    python bench/defaults.py [--sizes 3 4 6 8 12 16 24 32] [--run-max 8]

The value and goal-reach columns are the default plan's over the oracle's (1.000: the
same); the plan's seconds are the default planner's (value iteration) on the joint floor.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

from proactive.runs.audit import audit, audit_floor


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", type=int, nargs="+", default=[3, 4, 6, 8, 12, 16, 24, 32])
    ap.add_argument("--run-max", type=int, default=8,
                    help="a default run (proactive.run) on floors up to this many cells a side")
    args = ap.parse_args(argv)
    import proactive
    from proactive.config import scenario_from_dict

    print("| floor | joint states | value / oracle | goal reach / oracle | plan s | "
          "default run s (inference s) |")
    print("|---|---|---|---|---|---|")
    for N in args.sizes:
        for shelved in (False, True):
            doc = audit_floor(N, shelved)
            a = audit(doc)
            run = "--"
            if N <= args.run_max:
                t0 = time.perf_counter()
                with tempfile.TemporaryDirectory() as tmp:
                    out = proactive.run(scenario_from_dict(doc, "<audit>"), Path(tmp) / "run")
                t = out.summary["timings"]
                run = f"{time.perf_counter() - t0:.1f} ({t['inference']:.1f})"
            print(f"| {N}x{N} {'shelved' if shelved else 'open'} | {a.states:,} | "
                  f"{a.value / a.oracle_value:.3f} | {a.goal_reach / a.oracle_goal_reach:.3f} | "
                  f"{a.seconds:.2f} | {run} |", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
