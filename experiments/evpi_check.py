"""How much the value of information's gate depends on its hypotheses: replay a sweep's
trial and, at every call of voi, recompute its EVPI over other hypothesis sets.

    python experiments/evpi_check.py scenarios/corridor-bay-slip.toml --trial 6 \\
        --batches 2 --set loop.goal_floor=0.6

The trial runs as in ``proactive sweep`` (the same trial seed, the voi arm) and as its
design decides.  At each call the line gives the trajectories left of the batch and the
EVPI a batch by: the run's own hypotheses (loop.hypotheses, loop.voi_posterior); ``count``
draws of the Laplace posterior (its six structured directions, then antithetic random
pairs); ``count`` draws importance-resampled from the exact posterior given the data
(loop.voi_posterior = "exact"; before any data, the prior).  The extra sets draw from
their own generator, so the trial is the sweep's whatever ``count`` is.
"""

from __future__ import annotations

import numpy as np
from replay import replay, trial_parser, trial_steps

from proactive.planner import multi
from proactive.planner.multi import exact_posterior


def main() -> None:
    ap = trial_parser(__doc__)
    ap.add_argument("--batches", type=int, default=2)
    ap.add_argument("--count", type=int, default=200, help="hypotheses of the extra sets")
    args = ap.parse_args()
    steps = trial_steps(args)
    voi_plan = multi.voi_plan

    def traced_voi(world, res, *a, **kw):
        c = voi_plan(world, res, *a, **kw)
        extra = dict(kw, hypotheses=args.count)
        evpi = [voi_plan(world, res, *a[:4], np.random.default_rng(0), *a[5:],
                         **(extra | {"exact": post})).evpi
                for post in (None, None if steps.seen is None
                             else exact_posterior(steps.sc, res, steps.seen))]
        print(f"  voi: {kw['trajectories']} left, EVPI {c.evpi:.4f} "
              f"({'probes ' + str(c.plans[-1][1]) if c.explored else 'exploits'}); "
              f"Laplace x{args.count} {evpi[0]:.4f}, exact x{args.count} {evpi[1]:.4f}")
        return c

    multi.voi_plan = traced_voi
    replay(steps, args.batches)


if __name__ == "__main__":
    main()
