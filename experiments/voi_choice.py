"""What does voi decide for one batch, and on what scores?

Replays one trial of a sweep (the same trial seed and arm as ``proactive sweep``) for
--after batches, then calls the value of information for the next batch as the loop
would, with --hypotheses posterior hypotheses (default: the scenario's), on --draws
random streams of its own (its hypotheses, simulations and picks), and prints for each
stream its gate (EVPI a batch), how many candidate plans it admitted, the exploit plan's
score and the best probe's (this batch's value plus the batches left times the option's
EVSI), and what it chose; then the share of streams that probe.

    python experiments/voi_choice.py scenarios/corridor-bay-slip.toml --trial 2 --after 1 \\
        --set loop.exploit_share=0.8
"""

from __future__ import annotations

import numpy as np
from replay import replay, trial_parser, trial_steps

from proactive.planner.exploration import voi_plan
from proactive.planner.multi import plan, probe_cap


def main() -> None:
    ap = trial_parser(__doc__)
    ap.add_argument("--after", type=int, default=1, help="batches to replay first")
    ap.add_argument("--hypotheses", type=int, default=None)
    ap.add_argument("--draws", type=int, default=10, help="voi's own random streams")
    args = ap.parse_args()
    steps = trial_steps(args)
    sc = steps.sc
    res = replay(steps, args.after, head=False)
    world, loop = steps.world, sc.loop
    pi0, V0, _ = plan(world, steps.pi2_hat, sc.robot1)
    probe = loop.probe if loop.probe == "glance" else loop.probe == "look"
    K = args.hypotheses or loop.hypotheses
    probed = 0
    for d in range(args.draws):
        c = voi_plan(world, res, pi0, steps.pi2_hat, sc.robot1, sc.inference.temperature,
                     np.random.default_rng(d), hypotheses=K,
                     batches_left=loop.batches - args.after, trajectories=loop.trajectories,
                     length=loop.length, tolerance=loop.voi_tolerance, probes=loop.probes,
                     give_up=probe, most=probe_cap(loop), simulations=loop.voi_simulations,
                     exploit_value=V0 if sc.robot1.planner == "em" else None)
        cands = c.details["U"].shape[1] if "U" in c.details else 1
        best = f"{max(c.scores[1:]):.3f}" if len(c.scores) > 1 else "-"
        exploit = f"{c.scores[0]:.3f}" if c.scores else "-"
        probed += c.explored
        print(f"stream {d}: EVPI {c.evpi:.4f} a batch, {cands} candidates, exploit "
              f"{exploit}, best probe {best}: "
              f"{'probes with ' + str(c.plans[-1][1]) if c.explored else 'exploits'}")
    print(f"batch {args.after + 1} ({K} hypotheses): {probed} of {args.draws} streams probe")

if __name__ == "__main__":
    main()
