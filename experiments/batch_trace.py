"""Replay a sweep's trial batch by batch and print every decision voi takes in it.

    python experiments/batch_trace.py scenarios/corridor-bay-slip.toml --trial 9 \\
        --batches 2 --set loop.goal_floor=0.6

The trial runs as in ``proactive sweep`` (the same trial seed, the voi arm).  For each call
of the value of information: the trajectories left of the batch, its gate (EVPI a batch),
whether it probes and how many, and with a goal floor each candidate's goal reach by
robot1's belief (the exploit plan first) and the expected goals of the trajectories
already run; for each single probe trajectory, robot1's and robot2's cells.
"""

from __future__ import annotations

import argparse

import numpy as np

from proactive.config import load_scenario
from proactive.planner import multi
from proactive.planner.multi import MultiSteps
from proactive.runs.trials import arm_scenario, trial_seeds


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("scenario")
    ap.add_argument("--trial", type=int, required=True, help="the sweep's trial index")
    ap.add_argument("--batches", type=int, default=1)
    ap.add_argument("--set", dest="overrides", action="append", default=[],
                    help="key=value, as proactive sweep --set")
    args = ap.parse_args()
    sc = load_scenario(args.scenario, overrides=args.overrides)
    sc = arm_scenario(sc, trial_seeds(sc.seed, args.trial + 1)[args.trial], "voi")
    voi_plan, rollout = multi.voi_plan, MultiSteps._rollout

    def traced_voi(*a, **kw):
        c = voi_plan(*a, **kw)
        line = (f"  voi: {kw['trajectories']} left, EVPI {c.evpi:.3f}, "
                f"{'probes ' + str(c.plans[-1][1]) if c.explored else 'exploits'}")
        if "goal" in c.details:
            line += (f"; goal reach by belief {np.round(c.details['goal'], 2).tolist()}, "
                     f"already run {c.details['goal_ran']:.2f}")
        print(line)
        return c

    def traced_rollout(self, pi1, count):
        r = rollout(self, pi1, count)
        if count == 1:
            print(f"  one trajectory: robot1 {r.states[0, :, 0].tolist()}, "
                  f"robot2 {r.states[0, :, 1].tolist()}")
        return r

    multi.voi_plan, MultiSteps._rollout = traced_voi, traced_rollout
    steps = MultiSteps(sc)
    rolls, res = [], None
    for b in range(1, args.batches + 1):
        print(f"batch {b}")
        chosen = steps.plan(b)
        rolls.append(steps.roll(b, chosen))
        data = steps.data(rolls)
        res = steps.fit(b, data, res)
        rec = steps.record(b, chosen, rolls[-1], data, res)
        print(f"  {rec['probes']} probes, exact goal probability {rec['goal_probability']:.3f}, "
              f"regret {rec['regret']:.3f}")


if __name__ == "__main__":
    main()
