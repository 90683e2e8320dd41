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

import numpy as np
from replay import replay, trial_parser, trial_steps

from proactive.planner import multi
from proactive.planner.multi import MultiSteps


def main() -> None:
    ap = trial_parser(__doc__)
    ap.add_argument("--batches", type=int, default=1)
    args = ap.parse_args()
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
    replay(trial_steps(args), args.batches)


if __name__ == "__main__":
    main()
