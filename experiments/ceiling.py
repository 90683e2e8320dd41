"""ch4-multi's ceiling: the lowest error fraction of robot2's policy that any robot1
behaviour reaches by batch 15, against the passive arm's error at batches 15 and 30.

Robot1 behaviours, each ignoring its own goal (its task reward is dropped):

* ``random``: robot1 moves uniformly at random;
* ``info``: robot1 plans (VI) for the information bonus alone (expected information gain
  about theta from robot2's next move, inference.bonus.information_gain), weight 100;
* ``variance``: robot1 plans for the variance bonus alone (expected drop of the
  posterior variance of pi2 summed over states), weight 100 -- it herds robot2 towards
  the states whose policy is most uncertain;
* ``passive``: robot1 on its task plan (the passive arm), for reference.

Everything else is ch4-multi's: the same floor, robot2, inference (Laplace + exact),
batches of 10 trajectories x 10 steps, the same seeds.

    python experiments/ceiling.py [--trials 50] [--batches 30] [--workers 2]
"""

from __future__ import annotations

import argparse
import concurrent.futures as cf
import dataclasses
import math

import numpy as np

import proactive
from proactive.inference.data import joint_transitions
from proactive.inference.fit import fit
from proactive.inference.metrics import error_fraction
from proactive.inference.policy import softmax_policy
from proactive.planner.loops import streams
from proactive.planner.multi import _starts, make_bonus, plan
from proactive.runs.assemble import multi_world
from proactive.runs.sweep import trial_seeds

BEHAVIOURS = ("passive", "random", "info", "variance")


def run(behaviour: str, seed: int, batches: int) -> list[float]:
    """Error fraction after each batch for one trial."""
    sc = proactive.load_scenario("ch4-multi", seed=seed)
    sc = dataclasses.replace(sc, robot1=dataclasses.replace(sc.robot1, planner="vi"))
    world = multi_world(sc)
    r_roll, r_fit = streams(sc.seed, 2)
    kappa = sc.inference.temperature
    pi2_hat = np.full((world.floor.n ** 2, 5), 0.2)
    res = None
    chunks, errors = [], []
    for _ in range(batches):
        if behaviour == "passive":
            pi1, _, _ = plan(world, pi2_hat, sc.robot1)
        elif behaviour == "random" or res is None:
            pi1 = np.full((world.joint.S, 5), 0.2)
        else:
            bonus_sc = dataclasses.replace(sc, loop=dataclasses.replace(
                sc.loop, bonus=behaviour, bonus_weight=100.0))
            bonus = make_bonus(world, res, bonus_sc.loop, bonus_sc.inference)
            no_task = dataclasses.replace(world, R=np.zeros_like(world.R))
            pi1, _, _ = plan(no_task, pi2_hat, sc.robot1, bonus)
        roll = world.backend.rollout_joint(pi1, world.pi2, _starts(world, sc.loop.trajectories,
                                                                    r_roll),
                                           sc.loop.length, r_roll)
        chunks.append(roll)
        states = np.concatenate([c.states for c in chunks])
        hits = np.concatenate([c.collision_step for c in chunks])
        data = joint_transitions(world.floor, world.F, states, hits)
        res = fit(data, sc.inference, r_fit, mu=None if res is None else res.mu)
        pi2_hat = softmax_policy(world.F, res.mu, kappa)
        errors.append(error_fraction(world.pi2, pi2_hat, world.scored))
    return errors


def _task(args):
    return args[0], run(*args)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--trials", type=int, default=50)
    ap.add_argument("--batches", type=int, default=30)
    ap.add_argument("--workers", type=int, default=2)
    args = ap.parse_args()
    seeds = trial_seeds(0, args.trials)
    tasks = [(b, s, args.batches) for b in BEHAVIOURS for s in seeds]
    out: dict[str, list[list[float]]] = {b: [] for b in BEHAVIOURS}
    with cf.ProcessPoolExecutor(args.workers) as pool:
        for behaviour, errs in pool.map(_task, tasks):
            out[behaviour].append(errs)
    print(f"ch4-multi, {args.trials} trials, VI; error fraction mean ± 95% half-width")
    print("| robot1 behaviour | batch 5 | batch 15 | batch 30 |")
    print("|---|---|---|---|")
    for b in BEHAVIOURS:
        e = np.array(out[b])
        cells = []
        for k in (5, 15, 30):
            if k <= e.shape[1]:
                col = e[:, k - 1]
                ci = 1.96 * col.std(ddof=1) / math.sqrt(len(col)) if len(col) > 1 else 0.0
                cells.append(f"{col.mean():.4f} ± {ci:.4f}")
            else:
                cells.append("-")
        print(f"| {b} | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()
