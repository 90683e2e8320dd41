"""What closes voi's gate after a batch: the data, or the prior widths fitted to it?

    python experiments/width_check.py scenarios/corridor-bay-slip.toml --trial 6 \\
        --set loop.goal_floor=0.6

Replays batch 1 of a sweep's trial (the voi arm) and keeps two of voi's decisions: the
first after a probe within the batch ("mid": the data of the trajectories run so far and
the fit to them) and the first of batch 2 ("end": the whole batch).  Then it computes the
EVPI a batch over ``--count`` hypotheses resampled from the exact posterior for each
pairing of a fit's prior widths (inference.prior_width = "evidence" re-estimates the fixed
kernels' width at every fit) with either data, and prints the widths.  The trial needs
loop.replan = "probe" and a probe in batch 1.
"""

from __future__ import annotations

import numpy as np
from replay import trial_parser, trial_steps

from proactive.inference.policy import softmax_policy
from proactive.planner import multi
from proactive.planner.exploration import ExactPosterior


def main() -> None:
    ap = trial_parser(__doc__)
    ap.add_argument("--count", type=int, default=200)
    args = ap.parse_args()
    steps = trial_steps(args)
    calls, voi_plan = [], multi.voi_plan

    def kept(world, res, *a, **kw):
        calls.append((res, steps.seen, kw))
        return voi_plan(world, res, *a, **kw)

    multi.voi_plan = kept
    chosen = steps.plan(1)
    roll = steps.roll(1, chosen)
    data = steps.data([roll])
    res = steps.fit(1, data, None)
    steps.record(1, chosen, roll, data, res)
    steps.plan(2)
    if len(calls) < 3:
        raise SystemExit(f"{args.scenario}: trial {args.trial} ran no probe in batch 1 "
                         "with loop.replan = \"probe\"")
    (mid, seen_mid, _), (end, seen_end, kw) = calls[1], calls[-1]
    sc, W = steps.sc, len(end.mu)
    mu0 = multi.prior_means(sc.inference, W)
    print("| prior widths of the fit | data | rows | fixed width | mobile width | exact EVPI |")
    print("|---|---|---|---|---|---|")
    kappa = sc.inference.temperature
    for wname, fitted in (("mid", mid), ("end", end)):
        nu0 = np.broadcast_to(fitted.info["nu0"], (W,)).astype(float)
        pi2_hat = softmax_policy(steps.world.F, fitted.mu, kappa)
        pi0, V0, _ = multi.plan(steps.world, pi2_hat, sc.robot1)
        for dname, seen in (("mid", seen_mid), ("end", seen_end)):
            post = ExactPosterior(seen, sc.inference.likelihood, kappa, mu0, nu0)
            c = voi_plan(steps.world, fitted, pi0, pi2_hat, sc.robot1, kappa,
                         np.random.default_rng(0), **(kw | {
                             "hypotheses": args.count, "exact": post,
                             "exploit_value": V0 if sc.robot1.planner == "em" else None}))
            print(f"| {wname} | {dname} | {seen.count.sum():.0f} | {nu0[0]:.2f} | "
                  f"{nu0[-1]:.2f} | {c.evpi:.4f} |")


if __name__ == "__main__":
    main()
