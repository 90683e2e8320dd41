"""How often the oracle itself (robot1 knowing robot2's policy) falls below 60% goals in a
batch: the floor under issue 11's goal target on a slippery floor.

For each scenario, robot1 executes the oracle's plan (value iteration against robot2's
true policy) in --batches batches of the scenario's trajectories and length on its
discrete backend; a batch counts below 60% when fewer than 60% of its trajectories reach
robot1's goal before any collision.  The exact column is the chance that one trajectory
does (planner.evaluation.TaskOracle.goal_reach), which the sampled mean estimates.

    python experiments/oracle_goals.py [scenario ...] [--batches 3000]
"""

from __future__ import annotations

import argparse

import numpy as np

from proactive.config import load_scenario
from proactive.planner.multi import MultiSteps, _goal_reached


def oracle_goals(path: str, batches: int, seed: int = 0
                 ) -> tuple[float, float, int, float]:
    """(mean goal reach, share of batches below 60%, trajectories per batch, the exact
    goal reach)."""
    sc = load_scenario(path, overrides=[f"seed={seed}"])
    steps = MultiSteps(sc)
    D = sc.loop.trajectories
    reached = []
    for _ in range(batches):
        roll = steps.roll(0, ([(steps.oracle.pi, D)], {}))
        reached.append(_goal_reached(roll.states, roll.collision_step, sc.robot1.goal))
    r = np.array(reached, dtype=float)  # (batches, D)
    exact = steps.oracle.goal_reach(steps.oracle.pi, sc.loop.length)
    return float(r.mean()), float((r.mean(axis=1) < 0.6).mean()), D, exact


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("scenarios", nargs="*", default=[
        "scenarios/corridor-bay.toml", "scenarios/aisle-bay.toml",
        "scenarios/corridor-bay-slip.toml", "scenarios/corridor-parked-slip.toml",
        "scenarios/fire-doors.toml"])
    ap.add_argument("--batches", type=int, default=3000)
    args = ap.parse_args()
    print("| scenario | trajectories per batch | oracle's goal reach (exact) | batches below "
          "60% goals |")
    print("|---|---|---|---|")
    for path in args.scenarios:
        mean, low, D, exact = oracle_goals(path, args.batches)
        print(f"| {path.split('/')[-1].removesuffix('.toml')} | {D} | {mean:.3f} ({exact:.3f}) "
              f"| {low:.2%} of {args.batches} |", flush=True)


if __name__ == "__main__":
    main()
