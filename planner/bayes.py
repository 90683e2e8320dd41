"""Robot1's plan before it has seen robot2: the Bayes act over draws of robot2.

The predictive policy at the prior mean (theta = mu0 = 0) is uniform: a robot2 that leaves
any cell four times in five, every step.  Robot2 follows a fixed policy, though, so a plan
made against the uniform one -- waiting next to a parked robot2 for it to wander off --
can lose the whole batch.  Before any data robot1 therefore weighs plans by draws theta_d
of every weight of robot2 (its own motion's and its reaction's) from the belief:

    pi = argmax_i  sum_d w_d V_d(pi_i),

pi_i the plan against the predictive policy (i = 0, the first of equals) and the optimal
plans of ``CANDIDATES`` of the draws (policy iteration from it), V_d a plan's exact value at
the start distribution when robot2 follows draw d.  Value of information then weighs its
first probes against the same kind of draws (planner.multi.hypotheses_of's
``every_weight``): held at the prior mean, robot2's own motion is a uniform wanderer that
no draw behind the Bayes act resembles.
"""

from __future__ import annotations

import numpy as np

from proactive.inference.belief import Belief
from proactive.inference.policy import softmax_policy
from proactive.planner.hypotheses import improve, plan_start_value
from proactive.threads import map_threads

DRAWS = 16
"""Draws of robot2 the plans are scored on."""
CANDIDATES = 4
"""Draws (evenly spread over the strata) whose optimal plans are candidates."""


def bayes_plan(world, belief: Belief, pi0: np.ndarray, gamma: float, kappa: float,
               rng: np.random.Generator, draws: int = DRAWS) -> tuple[np.ndarray, dict]:
    """(plan (S, 5), info): bayes_act over ``draws`` draws of robot2 from ``belief``
    (Belief.draws: every weight); pi0 (S, 5) the plan against the predictive policy, kappa
    the inferred policy's temperature."""
    thetas, w = belief.draws(draws, rng)
    q2 = map_threads(
        lambda th: world.joint.robot2_slots(softmax_policy(world.F, th, kappa)), thetas)
    return bayes_act(world, np.stack(q2), w, pi0, gamma)


def bayes_act(world, q2: np.ndarray, weights: np.ndarray, pi0: np.ndarray, gamma: float,
              candidates: int = CANDIDATES) -> tuple[np.ndarray, dict]:
    """(plan (S, 5), info): of pi0 and the optimal plans of ``candidates`` of the robot2s
    q2 (D, n*n, 5) (evenly spread over them), the plan of the largest weighted value
    (weights (D,)) at the start distribution (module doc); info: the distinct candidates'
    scores and the index of the one chosen (0: pi0)."""
    jk, R = world.joint.kernel, world.R
    start = np.append(world.starts, 0.0)
    picks = np.unique(np.linspace(0, len(q2) - 1, min(candidates, len(q2))).round().astype(int))
    plans = [pi0]
    for p in map_threads(lambda k: improve(jk, q2[k], R, gamma, start, pi0)[0], picks):
        if not any(np.array_equal(p, q) for q in plans):
            plans.append(p)
    T = np.array(map_threads(
        lambda q: [plan_start_value(jk, q, p, R, gamma, start) for p in plans], q2))
    scores = weights @ T
    best = int(np.argmax(scores))
    return plans[best], {"scores": [float(x) for x in scores], "chosen": best}
