"""What did robot1 see when it looked, in the trials that stay on the long way?

Replays every trial of a sweep (the same trial seeds and arm as ``proactive sweep``) for
--batches batches and lists each *look* of the first --show batches: a step that robot1
takes standing next to robot2 (planner.exploration.look_states) while robot2 is at its
parked cell (its goal, or --at), with robot2's move in that step (Stay, or the direction
it went: on a slippery floor a sideways slip of a step into the bay shows as E or W).  A
trial counts as trapped when its regret at the last batch is above --trapped of the
oracle's value.  The summary splits the trials by the moves robot2 made at their looks
of the first batch.  For each trapped trial it also prints robot1's estimate of robot2's
policy after the last batch at the look states with robot2 at its parked cell (robot1
on a neighbour cell; moves Stay, N, S, E, W): what keeps robot1 from the corridor.

    python experiments/looks.py scenarios/corridor-bay-slip.toml [--set seed=1]
"""

from __future__ import annotations

import argparse
from collections import Counter

import numpy as np

from proactive.config import load_scenario
from proactive.planner.exploration import look_states
from proactive.planner.multi import MultiSteps
from proactive.runs.trials import arm_scenario, trial_seeds


def move_name(grid, c: int, c2: int) -> str:
    """robot2's move from cell c to c2 as Stay, N, S, E or W."""
    r, k = grid.to_rc(np.array([c, c2]))
    dr, dk = int(r[1] - r[0]), int(k[1] - k[0])
    return {(0, 0): "Stay", (-1, 0): "N", (1, 0): "S", (0, 1): "E", (0, -1): "W"}[(dr, dk)]


def trial_looks(sc, batches: int, show: int, at: int
                ) -> tuple[float, list[tuple[int, str]], dict[int, np.ndarray]]:
    """(regret at the last batch as a fraction of the oracle's value, [(batch, robot2's
    move)] at every look of the first ``show`` batches with robot2 at cell ``at``, and
    {robot1's cell: the estimate of robot2's policy (5,)} at the look states with robot2
    at ``at`` after the last batch)."""
    steps = MultiSteps(sc)
    grid, n = steps.world.floor.grid, steps.world.floor.n
    look = look_states(steps.world)
    rolls, res, looks, rec = [], None, [], None
    for b in range(1, batches + 1):
        chosen = steps.plan(b)
        rolls.append(steps.roll(b, chosen))
        data = steps.data(rolls)
        res = steps.fit(b, data, res)
        rec = steps.record(b, chosen, rolls[-1], data, res)
        if b > show:
            continue
        S = rolls[-1].states  # (D, T + 1, 2) cells of robot1 and robot2
        hit = rolls[-1].collision_step  # (D,): both stay put from there on (-1: never)
        for traj, h in zip(S, hit, strict=True):
            for t in range(len(traj) - 1 if h < 0 else h + 1):
                c1, c2 = int(traj[t, 0]), int(traj[t, 1])
                if c2 == at and look[c1 * n + c2]:
                    looks.append((b, move_name(grid, c2, int(traj[t + 1, 1]))))
    open_ = ~steps.world.floor.shelf
    estimate = {c1: steps.pi2_hat[c1 * n + at] for c1 in range(n)
                if look[c1 * n + at] and open_[c1]}
    return rec["regret"] / rec["oracle_value"], looks, estimate


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("scenario")
    ap.add_argument("--trials", type=int, default=50)
    ap.add_argument("--arm", default="voi")
    ap.add_argument("--batches", type=int, default=5, help="batches to replay")
    ap.add_argument("--show", type=int, default=2, help="batches whose looks are listed")
    ap.add_argument("--trapped", type=float, default=0.2,
                    help="regret at the last batch, as a fraction of the oracle's value")
    ap.add_argument("--at", type=int, default=None,
                    help="robot2's cell at a look (default: robot2's goal)")
    ap.add_argument("--set", dest="overrides", action="append", default=[],
                    help="key=value, as proactive sweep --set (e.g. seed=1)")
    args = ap.parse_args()
    sc0 = load_scenario(args.scenario, overrides=args.overrides)
    at = sc0.robot2.goal if args.at is None else args.at
    groups: dict[str, list[bool]] = {}
    for t, seed in enumerate(trial_seeds(sc0.seed, args.trials)):
        frac, looks, estimate = trial_looks(arm_scenario(sc0, seed, args.arm), args.batches,
                                            args.show, at)
        trapped = frac > args.trapped
        first = Counter(m for b, m in looks if b == 1)
        key = ", ".join(f"{k} {first[k]}" for k in sorted(first)) or "no look"
        groups.setdefault(key, []).append(trapped)
        print(f"trial {t:3d}  regret at batch {args.batches} {100 * frac:5.1f}%"
              f"{'  trapped' if trapped else '         '}  looks: "
              + " ".join(f"b{b}:{m}" for b, m in looks), flush=True)
        if trapped:
            print("           estimate after it, robot1 at "
                  + "; ".join(f"{c1}: " + " ".join(f"{p:.2f}" for p in pi)
                              for c1, pi in estimate.items()), flush=True)
    print(f"\n| robot2's moves at the looks of batch 1 | trials | trapped at batch "
          f"{args.batches} |\n|---|---|---|")
    for key, flags in sorted(groups.items(), key=lambda kv: -len(kv[1])):
        print(f"| {key} | {len(flags)} | {sum(flags)} |")


if __name__ == "__main__":
    main()
