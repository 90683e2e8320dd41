"""Exploration benchmark: the cost of one batch of each exploration design against a
passive batch on ch4-multi (the thesis's EM planner, 30 batches), or on a generated floor
(``--floor SEED``: proactive.generate_floor, its defaults), all in this run.

    python bench/exploration.py [--scenario ch4-multi | --floor SEED] [--repeats 3]
                                [--batches 30]

Each design runs the same trial (the same seed) ``repeats`` times; the table gives the
least wall time per batch and its ratio to the passive arm's (target: at most 2x).
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
import time

import proactive
from proactive.runs.assemble import run_scenario

DESIGNS = {"passive": {"active": False}, "bonus-thesis": {"exploration": "bonus",
                                                          "bonus": "thesis"},
           "bonus-variance": {"exploration": "bonus", "bonus": "variance"},
           "thompson": {"exploration": "thompson"}, "voi": {"exploration": "voi"}}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", default="ch4-multi")
    ap.add_argument("--floor", type=int, default=None, help="a generated floor's seed")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--batches", type=int, default=30)
    args = ap.parse_args(argv)
    if args.floor is None:
        sc = proactive.load_scenario(args.scenario, overrides={"loop.batches": args.batches})
    else:
        g = proactive.generate_floor(args.floor).scenario
        sc = dataclasses.replace(g, loop=dataclasses.replace(g.loop, batches=args.batches))
    print(f"### {sc.name} ({sc.floor.rows}x{sc.floor.cols}): {sc.loop.batches} batches x "
          f"{sc.loop.trajectories} trajectories x {sc.loop.length} steps, planner "
          f"{sc.robot1.planner}; least of {args.repeats}\n")
    print("| design | ms per batch | planning ms per batch | × passive | explored batches | "
          "cumulative regret |")
    print("|---|---|---|---|---|---|")
    base = None
    for name, loop in DESIGNS.items():
        s = dataclasses.replace(sc, loop=dataclasses.replace(sc.loop, **{"active": True,
                                                                        **loop}))
        best, out = float("inf"), None
        for _ in range(args.repeats):
            t0 = time.perf_counter()
            out = run_scenario(s, algorithm="multi")
            best = min(best, time.perf_counter() - t0)
        per = 1000 * best / len(out.batches)
        base = per if base is None else base
        plan_ms = 1000 * out.timings["planning"] / len(out.batches)
        print(f"| {name} | {per:.1f} | {plan_ms:.1f} | {per / base:.2f}x | "
              f"{sum(bool(b['explored']) for b in out.batches)} | "
              f"{sum(b['regret'] for b in out.batches):.3f} |", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
