"""A small parameter study: how the prior width nu0 of robot1's estimate of robot2 changes
what the active loop learns on a bundled scenario, on the same seeds.

    python examples/parameter_study.py [--scenario ch4-multi] [--nu0 0.5 1 3] [--seeds 3]

Each setting is one overrides mapping on a loaded scenario; each run writes its own folder
under --out; the table at the end is mean final error fraction and goal-reach rate.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from statistics import mean

import proactive


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--scenario", default="ch4-multi")
    ap.add_argument("--nu0", type=float, nargs="+", default=[0.5, 1.0, 3.0])
    ap.add_argument("--seeds", type=int, default=3)
    ap.add_argument("--batches", type=int, default=10)
    ap.add_argument("--out", default="runs/parameter-study")
    args = ap.parse_args()
    rows = []
    for nu0 in args.nu0:
        summaries = []
        for seed in range(args.seeds):
            sc = proactive.load_scenario(args.scenario, overrides={
                "inference.nu0": nu0, "loop.batches": args.batches}, seed=seed)
            run = proactive.run(sc, out=Path(args.out) / f"nu0-{nu0:g}-seed-{seed}", force=True)
            summaries.append(run.summary)
        goal = [s["goal_reach_rate"] for s in summaries if s["goal_reach_rate"] is not None]
        rows.append((nu0, mean(s["final_error_fraction"] for s in summaries),
                     mean(goal) if goal else float("nan")))
    print(f"{args.scenario}, {args.seeds} seeds, {args.batches} batches")
    print(f"{'nu0':>6} {'error fraction':>15} {'goal reach':>11}")
    for nu0, ef, goal in rows:
        print(f"{nu0:>6g} {ef:>15.4f} {goal:>11.3f}")


if __name__ == "__main__":
    main()
