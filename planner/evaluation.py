"""Robot1's task, measured exactly on the true joint model: values, regret against an
oracle that knows robot2, and the decision-relevant part of robot2's policy error.

The oracle plans by value iteration against robot2's *true* policy.  A policy pi1 that
robot1 executes (whatever it was planned against, bonus included) is evaluated on the
same true model and the task reward alone: ``value = start . V^pi1`` with V^pi1 the
solution of (I - gamma P_pi1) V = R_pi1 (planner.em.policy_value), so
``regret = oracle_value - value >= 0`` up to the solver's tolerance.

The decision-relevant error weighs robot2's policy error by where the oracle's own plan
spends its time: d*(s) = (1 - gamma) sum_t gamma^t P(s_t = s | start, pi1*, pi2), the
normalised discounted occupancy of joint states, and

    decision_error = sum_s d*(s) * 1/2 sum_a |pi2(a|s) - pi2_hat(a|s)|  /  sum_s d*(s)

over scored states (a total-variation distance in [0, 1]): the part of the estimate that
robot1's optimal behaviour depends on.

The goal reach of a batch is exact too: the probability that robot1 stands on its goal at
some step 0..T of a T-step trajectory before any collision (what a rollout's goal count
estimates from a handful of trajectories), by T steps of the start distribution forward
through the true model with the goal's joint states absorbing.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.sparse import identity
from scipy.sparse.linalg import splu

from proactive.planner.em import DIRECT_MAX_STATES, PolicyEvaluator, switched_value
from proactive.planner.vi import sparse_value_iteration
from proactive.sim.rollout import SwitchingPolicy


@dataclass(frozen=True)
class TaskOracle:
    """Robot1's task on the true joint model of a two-robot world.

    model: the true joint model (sim.joint.SlotModel under robot2's true policy), and a
    PolicyEvaluator on it; R (S, 5) robot1's reward; gamma; start (S,) the joint start
    distribution; V (S,) and pi (S, 5) the oracle's value and greedy policy; value =
    start . V; occupancy (S,) the oracle's normalised discounted occupancy d*.
    """

    model: object
    evaluator: PolicyEvaluator
    R: np.ndarray
    gamma: float
    start: np.ndarray
    V: np.ndarray
    pi: np.ndarray
    value: float
    occupancy: np.ndarray
    goal: np.ndarray
    """(S,) bool: the joint states with robot1 on its goal."""

    def value_of(self, pi1: np.ndarray | SwitchingPolicy) -> float:
        """start . V^pi1: the exact discounted task value of robot1's policy pi1 (S, 5), or
        of a SwitchingPolicy of two (S, 5) policies."""
        if not isinstance(pi1, SwitchingPolicy):
            return float(self.start @ self.evaluator.value(self.R, self.gamma, pi1))
        V_after = self.evaluator.value(self.R, self.gamma, pi1.after)
        P = self.evaluator.transitions(pi1.first)
        V = switched_value(P, (pi1.first * self.R).sum(axis=1), V_after, pi1.trigger,
                           self.gamma)
        return float(self.start @ V)

    def goal_reach(self, pi1: np.ndarray | SwitchingPolicy, length: int) -> float:
        """P(robot1 stands on its goal at some step 0..length before any collision) from
        the start distribution, under pi1 (S, 5) or a SwitchingPolicy of two, on the true
        model: the expected share of a batch's trajectories of ``length`` steps that reach
        the goal."""
        if not isinstance(pi1, SwitchingPolicy):
            return reach_within(self.evaluator.transitions(pi1), self.start, self.goal, length)
        P_first = self.evaluator.transitions(pi1.first).copy()  # the evaluator reuses it
        return reach_within(P_first, self.start, self.goal, length,
                            self.evaluator.transitions(pi1.after), pi1.trigger)

    def regret(self, pi1: np.ndarray) -> tuple[float, float]:
        """(value, regret) of pi1; regret = oracle value - value."""
        v = self.value_of(pi1)
        return v, self.value - v

    def losses(self, pi1: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Where pi1 (S, 5) loses: (loss (S,), occupancy (S,)) with occupancy pi1's
        normalised discounted occupancy d on the true model and loss(s) = d(s) x
        [V*(s) - Q*(s, pi1)] / (1 - gamma), each state's share of the regret (the
        performance-difference lemma: the losses sum to regret(pi1))."""
        d = discounted_occupancy(self.evaluator.transitions(pi1), self.start, self.gamma)
        Q = self.R + self.gamma * self.model.expect(self.V)
        advantage = Q.max(axis=1) - (Q * pi1).sum(axis=1)
        return d * advantage / (1.0 - self.gamma), d


def reach_within(P_first, start: np.ndarray, goal: np.ndarray, length: int,
                 P_after=None, trigger: np.ndarray | None = None) -> float:
    """P(the goal at some step 0..length before the collision sink, the last state) from
    ``start`` (S,) through a policy's transitions P_first (S, S); with P_after and trigger
    (S,) bool, a switching policy: P_first until the first step taken from a trigger
    state, P_after from the next state on.  goal (S,) bool; its states absorb."""
    Pf = P_first.T.tocsr()
    Pa = P_after.T.tocsr() if P_after is not None else None
    keep = ~np.asarray(goal, dtype=bool)
    keep[-1] = False  # the collision sink
    trig = np.asarray(trigger, dtype=float) if Pa is not None else None
    first, after = np.asarray(start, dtype=float), np.zeros(len(start))
    reached = 0.0
    for t in range(length + 1):
        reached += first[goal].sum() + after[goal].sum()
        if t == length:
            break
        first, after = first * keep, after * keep
        if Pa is not None:
            first, after = Pf @ (first * (1.0 - trig)), Pf @ (first * trig) + Pa @ after
        else:
            first = Pf @ first
    return float(reached)


def discounted_occupancy(P_pi, start: np.ndarray, gamma: float,
                         tol: float = 1e-12) -> np.ndarray:
    """d (S,) = (1 - gamma) sum_t gamma^t alpha_t, alpha_0 = start, alpha_{t+1} = P_pi^T
    alpha_t, for a policy's transition matrix P_pi (S, S): solves
    (I - gamma P_pi^T) d = (1 - gamma) start (sums to 1)."""
    rhs = (1.0 - gamma) * np.asarray(start, dtype=float)
    S = len(rhs)
    if S <= DIRECT_MAX_STATES:
        M = identity(S, format="csc") - gamma * P_pi.T.tocsc()
        return np.asarray(splu(M, permc_spec="NATURAL").solve(rhs), dtype=float)
    d, x = rhs.copy(), rhs.copy()
    while x.sum() > tol:
        x = gamma * (P_pi.T @ x)
        d += x
    return d


def task_oracle(world, r1) -> TaskOracle:
    """The oracle of a two-robot world (planner.world.MultiWorld) and its [robot1]
    section ``r1`` (for gamma): VI against robot2's true policy."""
    model = world.joint.slot_model(world.pi2)
    start = np.append(world.starts, 0.0)
    V, _, pi, _ = sparse_value_iteration(model, world.R, r1.gamma, tol=1e-10)
    evaluator = PolicyEvaluator(model)
    d = discounted_occupancy(evaluator.transitions(pi), start, r1.gamma)
    return TaskOracle(model=model, evaluator=evaluator, R=world.R, gamma=r1.gamma,
                      start=start, V=V, pi=pi, value=float(start @ V), occupancy=d,
                      goal=world.goal_states)


def decision_error(oracle: TaskOracle, pi2: np.ndarray, pi2_hat: np.ndarray,
                   scored: np.ndarray) -> float:
    """Robot2's policy error (total variation per state) weighted by the oracle's
    occupancy d* over scored joint states; pi2, pi2_hat (n*n, 5), scored (n*n,)."""
    n2 = len(pi2)
    w = oracle.occupancy[:n2] * scored
    if w.sum() <= 0:
        return 0.0
    tv = 0.5 * np.abs(pi2 - pi2_hat).sum(axis=1)
    return float((w * tv).sum() / w.sum())
