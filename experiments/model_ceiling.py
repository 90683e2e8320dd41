"""What robot1's model of robot2 can learn at all, apart from the loop: on generated floors,
fit robot1's belief to many trajectories with robot1 near the oracle's plan (robot2's true
policy), plan against its predictive policy, and measure that plan's regret.

    python experiments/model_ceiling.py SEED ... [--set inference.mobile_sigma=1.0]
        [--trajectories 200]

A floor whose regret stays high here cannot be escaped by any way of exploring: the
model (kernel widths, kernels, temperature) cannot represent what robot2 does.
"""

from __future__ import annotations

import argparse
import tomllib

import numpy as np

from proactive.config import apply_overrides, scenario_from_dict
from proactive.generate import generate_floor
from proactive.inference.data import joint_transitions
from proactive.inference.fit import update_belief
from proactive.planner.evaluation import task_oracle
from proactive.planner.multi import plan
from proactive.runs.assemble import multi_world
from proactive.sim.rollout import sample_starts


def ceiling(seed: int, overrides: list[str], trajectories: int) -> tuple[float, np.ndarray]:
    """(regret of the fitted plan as a fraction of the oracle's value, the belief's
    component weights) on generated floor ``seed``."""
    g = generate_floor(seed)
    sc = scenario_from_dict(apply_overrides(tomllib.loads(g.toml), overrides), "<ceiling>")
    world = multi_world(sc)
    oracle = task_oracle(world, sc.robot1)
    rng = np.random.default_rng(0)
    pi1 = 0.8 * oracle.pi + 0.2 * np.full_like(oracle.pi, 0.2)  # near the oracle, and off it
    starts = np.stack(world.joint.split(sample_starts(world.starts, trajectories, rng)), axis=1)
    roll = world.backend.rollout_joint(pi1, world.pi2, starts, sc.loop.length, rng)
    data = joint_transitions(world.floor, world.F, roll.states, roll.collision_step)
    belief = update_belief(data, sc.inference, rng, None)
    fitted, _, _ = plan(world, belief.policy(world.F), sc.robot1)
    return 1.0 - oracle.value_of(fitted) / oracle.value, belief.weights


def main(argv=None) -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("seeds", type=int, nargs="+")
    ap.add_argument("--set", action="append", default=[])
    ap.add_argument("--trajectories", type=int, default=200)
    a = ap.parse_args(argv)
    for s in a.seeds:
        gap, w = ceiling(s, a.set, a.trajectories)
        print(f"{s:6d} regret {100 * gap:6.1f}% of the oracle  weights {np.round(w, 2)}")


if __name__ == "__main__":
    main()
