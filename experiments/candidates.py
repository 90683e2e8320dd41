"""Does value of information have a candidate worth probing for?  On one generated floor,
after a number of batches of the loop, draw robot1's hypotheses of robot2 from its belief,
plan against each, and score each plan under the true robot2: where no hypothesis's plan
does better than the exploit plan, no probe can lead robot1 to the better way.

    python experiments/candidates.py SEED [--batches B] [--count K] [--set key=value ...]

Besides the belief's own hypotheses it scores the same draws with each mobile kernel's
five action weights set to the first's: a strength of reaction shared by robot2's moves
(how much it avoids or seeks robot1), the hypothesis a shared-strength component draws.
"""

from __future__ import annotations

import argparse
import tomllib

import numpy as np

from proactive.config import apply_overrides, scenario_from_dict
from proactive.generate import generate_floor
from proactive.inference.policy import softmax_policy
from proactive.planner.loops import run_loop
from proactive.planner.multi import plan
from proactive.runs.assemble import multi_steps


def shared(thetas: np.ndarray, block: np.ndarray) -> np.ndarray:
    """thetas (K, W) with each mobile kernel's five action weights (block, kernel-major)
    set to its first action's."""
    out = thetas.copy()
    m = thetas[:, block].reshape(len(thetas), -1, 5)
    out[:, block] = np.repeat(m[:, :, :1], 5, axis=2).reshape(len(thetas), -1)
    return out


def main(argv=None) -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("seed", type=int)
    ap.add_argument("--batches", type=int, default=2)
    ap.add_argument("--count", type=int, default=40)
    ap.add_argument("--set", action="append", default=[])
    a = ap.parse_args(argv)
    sc = scenario_from_dict(apply_overrides(tomllib.loads(generate_floor(a.seed).toml), a.set),
                            "<candidates>")
    steps = multi_steps(sc)
    if a.batches:
        run_loop(steps, a.batches)
    world, oracle, belief = steps.world, steps.oracle, steps.belief
    kappa = sc.inference.temperature

    def regret(theta: np.ndarray) -> float:
        pi1 = plan(world, softmax_policy(world.F, theta, kappa), sc.robot1)[0]
        return 1.0 - oracle.value_of(pi1) / oracle.value

    thetas, _, keys = belief.hypotheses(a.count, np.random.default_rng(0))
    exploit = plan(world, belief.policy(world.F), sc.robot1)[0]
    print(f"floor {a.seed} after {a.batches} batches: the exploit plan's regret "
          f"{1.0 - oracle.value_of(exploit) / oracle.value:.3f} of the oracle value; "
          f"hypotheses by component {belief.allocation(a.count).tolist()}")
    for name, th in (("the belief's", thetas), ("shared strength", shared(thetas, belief.block))):
        r = np.array([regret(t) for t in th])
        print(f"{name:16s} hypotheses' plans under the true robot2: least regret {r.min():.3f}, "
              f"share under 0.05 {np.mean(r < 0.05):.2f}")


if __name__ == "__main__":
    main()
