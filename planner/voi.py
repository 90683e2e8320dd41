"""Value of information: when robot1 should go and look at how robot2 reacts, and how.

Robot1's belief gives K weighted hypotheses theta_k of robot2 (inference.belief), each a
robot2 policy q2_k over joint states.  For each, the exact value V_k(pi) of any plan pi of
robot1 and the hypothesis's own optimal plan pi_k (policy iteration from the exploit plan).

* **The gate.**  EVPI = sum_k w_k [V_k(pi_k) - V_k(pi_0)], pi_0 the exploit plan (the plan
  against the predictive policy): what knowing robot2 exactly would gain in one batch.
  Where ``batches_left`` x EVPI is at most ``tolerance`` x the exploit plan's value,
  nothing robot1 could still learn would pay for itself, and the batch exploits.
* **The candidates.**  The distinct plans pi_k whose gain under their own hypothesis,
  over the batches left, passes the same test: every candidate is a task plan, optimal for
  some plausible robot2, so a probe rides along the task.  A probe trajectory follows a
  candidate in the manner of its ``Probe`` (by default a glance: to robot2 on the
  candidate, robot1's step from next to robot2 the exploit plan's, the exploit plan after).
* **The lookahead.**  Option (j, m): m of the batch's D trajectories probe by candidate j,
  the rest exploit.  Its score is the batch's expected task value plus ``batches_left`` x
  EVSI(j, m), the value of what the batch would show: simulated under each hypothesis
  (``simulations`` batches each, common random numbers across options), the hypotheses
  reweighed by the likelihood of robot2's simulated cells (all robot1 sees), robot1 picks
  the whole candidate plan best under them, scored under the hypothesis that was true:

      EVSI(j, m) = sum_k w_k mean_s T_k(pick_s) - max_i sum_k w_k T_k(i),

  T_k(i) the value of candidate i's whole plan (what robot1 would follow once it knows).
  Only the probe sizes the caller allows are weighed (the exploit-share cap).

A point-mass belief has EVPI = 0; where no hypothesis's plan differs from the exploit plan
EVPI is 0 too, and the batch exploits.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np

from proactive.inference.policy import greedy_policy
from proactive.planner.hypotheses import (
    goal_reach_under,
    improve,
    look_states,
    optimal_plan,
    plan_start_value,
    plan_value,
    simulated_logliks,
    switching_start_value,
)
from proactive.sim.rollout import SwitchingPolicy
from proactive.threads import map_threads

SIMULATIONS = 6
"""Simulated batches per hypothesis and option in the lookahead: a misleading look (a slip
that shows robot2 stepping towards robot1) is a rare event that one batch seldom shows."""

Plan = np.ndarray | SwitchingPolicy
"""A robot1 plan: (S, 5), or a SwitchingPolicy of two (a probe that goes back)."""


@dataclass(frozen=True)
class Hypotheses:
    """K weighted hypotheses of robot2: q2 (K, n*n, 5) its outcome-slot probabilities
    per joint state (JointFloor.robot2_slots), weights (K,) summing to 1, and each one's
    key (its component and draw: the same key, batch after batch, is the same draw of a
    posterior that moved)."""

    q2: np.ndarray
    weights: np.ndarray
    keys: list = field(default_factory=list)

    @property
    def logq(self) -> np.ndarray:
        return np.log(np.clip(self.q2, 1e-300, None))


class Probe:
    """How a probe trajectory follows a candidate plan: ``plan`` its whole length."""

    name = "plan"

    def policy(self, candidate: np.ndarray, exploit: np.ndarray, look: np.ndarray) -> Plan:
        return candidate


class Look(Probe):
    """The candidate until robot1 has taken a step from next to robot2 (``look``
    states), then the exploit plan: a failed look costs the way there and back."""

    name = "look"

    def policy(self, candidate: np.ndarray, exploit: np.ndarray, look: np.ndarray) -> Plan:
        return SwitchingPolicy(candidate, exploit, look)


class Glance(Probe):
    """A look whose step from next to robot2 is already the exploit plan's: robot2's
    reaction shows all the same, and robot1 never bets on it by stepping towards it."""

    name = "glance"

    def policy(self, candidate: np.ndarray, exploit: np.ndarray, look: np.ndarray) -> Plan:
        return SwitchingPolicy(np.where(look[:, None], exploit, candidate), exploit, look)


PROBES = {p.name: p for p in (Probe(), Look(), Glance())}


@dataclass
class Decision:
    """A batch's plans [(plan, trajectories)] (the exploit plan first, then the probe
    plan when the batch explores), and why: the EVPI, the chosen option (candidate j,
    probes m; (0, 0) exploits) and the scores of every option weighed."""

    plans: list[tuple[Plan, int]]
    explored: bool
    evpi: float
    option: tuple[int, int] = (0, 0)
    scores: dict = field(default_factory=dict)
    seconds: float = 0.0
    plan: np.ndarray | None = None
    """The whole candidate plan behind the probe (None: no probe)."""


@dataclass(frozen=True)
class Task:
    """What robot1's task is on the joint floor: its reward R (S, 5), discount gamma, the
    start distribution (S,), the goal's joint states (S,) bool, the trajectories' length
    and how many a batch has."""

    R: np.ndarray
    gamma: float
    start: np.ndarray
    goal: np.ndarray
    length: int
    trajectories: int


@dataclass(frozen=True)
class Exploit:
    """The batch's exploit plan (S, 5), the predictive policy of robot2 it was made
    against (n*n, 5 outcome slots), and ``look``: a plan (S, 5) that only goes to robot2
    to look, made when first asked for (None: no such candidate)."""

    plan: np.ndarray
    predictive: np.ndarray
    look: Callable[[], np.ndarray] | None = None


@dataclass(frozen=True)
class Rule:
    """How value of information decides: the gate's and the candidates' ``tolerance``
    (a share of the exploit plan's value), the probe style, the numbers of a batch's
    trajectories that may probe (``sizes``, after the caps), the simulated batches
    per hypothesis and option in the lookahead, and ``goal_drop``: the most the probes
    may lower the batch's chance of robot1's goal under any hypothesis (None: no limit)."""

    tolerance: float
    probe: Probe
    sizes: Sequence[int]
    simulations: int = SIMULATIONS
    goal_drop: float | None = None


def probe_sizes(trajectories: int) -> list[int]:
    """The numbers of probe trajectories weighed: 1, 2, 4, ... and the whole batch."""
    sizes = [m for m in (2 ** i for i in range(trajectories.bit_length())) if m < trajectories]
    return sizes + [trajectories]


@dataclass
class Values:
    """Every plan's value under every hypothesis: U (K, J) of the probe trajectories
    (column 0 the exploit plan), T (K, I) of the whole plans robot1 may follow once it
    knows more (column 0 the exploit plan, then the hypotheses' plans), the probes (J),
    the whole plans (I) and, for each probe, the whole plan behind it (J,) (0 for a
    look's)."""

    U: np.ndarray
    T: np.ndarray
    probes: list[Plan]
    wholes: list[np.ndarray]
    behind: list[int]


@dataclass
class Solved:
    """What hypothesis_plans solved, for candidate_values to reuse and start from: the plan
    ``base``, its value (S,) under each hypothesis, each hypothesis's optimal plan and
    that plan's value (S,) under its own hypothesis."""

    base: np.ndarray
    values: list[np.ndarray]
    plans: list[np.ndarray]
    own: list[np.ndarray]


def hypothesis_plans(world, hyp: Hypotheses, task: Task, base: np.ndarray,
                     x0: np.ndarray | None = None
                     ) -> tuple[list[np.ndarray], np.ndarray, float, Solved]:
    """(plans pi_k, gains (K,), v, solved): each hypothesis's optimal plan (policy
    iteration from ``base``, the optimal plan against the predictive policy: where a
    hypothesis changes nothing, one backup shows it), its gain at the start distribution
    over ``base``, base's Bayes value and what was solved (Solved).  Base's value under
    each hypothesis is solved from x0 (S,), its value under the predictive policy.  The
    hypotheses are solved in threads (proactive.threads.map_threads)."""
    jk = world.joint.kernel

    def one(q2: np.ndarray):
        V = plan_value(jk, q2, base, task.R, task.gamma, x0)
        pi_k, g, V_k = optimal_plan(jk, q2, task.R, task.gamma, task.start, base, V)
        return pi_k, g, V, V_k

    out = map_threads(one, hyp.q2)
    plans, gains = [o[0] for o in out], np.array([o[1] for o in out])
    v = np.array([float(task.start @ o[2]) for o in out])
    solved = Solved(base, [o[2] for o in out], plans, [o[3] for o in out])
    return plans, gains, float(hyp.weights @ v), solved


def candidate_values(world, hyp: Hypotheses, task: Task, exploit: np.ndarray,
                     candidates: Sequence[np.ndarray], probe: Probe,
                     look_plan: np.ndarray | None = None,
                     solved: Solved | None = None) -> Values:
    """Values (U, T) of the exploit plan, of a probe by ``look_plan`` (one that only goes
    and looks, when given) and of a probe by each candidate, and of the candidates
    whole, under every hypothesis (in threads), reusing what ``solved`` holds (the exploit
    plan's value where it is the base plan, a hypothesis's own plan's value) and solving
    from it: a candidate from its value under the hypothesis it is optimal for, a probe
    from the exploit plan's value."""
    jk, look = world.joint.kernel, look_states(world)
    probes = [exploit] + ([] if look_plan is None else [probe.policy(look_plan, exploit, look)])
    behind = [0] * len(probes)
    probes += [probe.policy(c, exploit, look) for c in candidates]
    behind += list(range(1, len(candidates) + 1))
    reuse = solved is not None and np.array_equal(solved.base, exploit)
    origin = [None if solved is None else
              next((k for k, p in enumerate(solved.plans) if np.array_equal(c, p)), None)
              for c in candidates]  # the hypothesis a candidate is optimal for
    R, gamma, start = task.R, task.gamma, task.start

    def one(k: int) -> tuple[list[float], list[float]]:
        q2 = hyp.q2[k]
        V0 = solved.values[k] if reuse else plan_value(jk, q2, exploit, R, gamma)
        v0 = float(start @ V0)
        whole = [v0]
        for c, o in zip(candidates, origin, strict=True):
            whole.append(float(start @ solved.own[k]) if o is not None
                         and np.array_equal(c, solved.plans[k]) else
                         plan_start_value(jk, q2, c, R, gamma, start,
                                          None if o is None else solved.own[o]))
        u = [v0]
        for p, i in zip(probes[1:], behind[1:], strict=True):
            u.append(whole[i] if not isinstance(p, SwitchingPolicy) else
                     switching_start_value(jk, q2, p, V0, R, gamma, start, V0))
        return u, whole

    out = map_threads(one, range(len(hyp.q2)))
    return Values(np.array([o[0] for o in out]), np.array([o[1] for o in out]), probes,
                  [exploit, *candidates], behind)


CANDIDATES = 3
"""The most hypotheses' plans voi weighs as probes and picks: those of the largest expected
gain (each plan's gain under the hypotheses it is optimal for, weighted)."""


def candidates(plans: Sequence[np.ndarray], gains: np.ndarray, weights: np.ndarray,
               keep: np.ndarray, most: int = CANDIDATES) -> list[int]:
    """Indices of the kept plans, one of each set of equal plans, the ``most`` of largest
    weighted gain summed over the hypotheses that share the plan."""
    groups: list[list[int]] = []
    for k in np.flatnonzero(keep):
        for g in groups:
            if np.array_equal(plans[k], plans[g[0]]):
                g.append(int(k))
                break
        else:
            groups.append([int(k)])
    worth = [float(weights[g] @ gains[g]) for g in groups]
    order = sorted(range(len(groups)), key=lambda i: (-worth[i], groups[i][0]))
    return [groups[i][0] for i in order[:most]]


def lookahead(world, hyp: Hypotheses, vals: Values, trajectories: int, length: int,
              batches_left: int, rng: np.random.Generator, simulations: int,
              sizes: Sequence[int]) -> tuple[tuple[int, int], dict]:
    """The option (j, m) of the largest batch value + batches_left x EVSI (module doc),
    with its scores {(j, m): (score, evsi)}; (0, 0), the exploit batch, is always one."""
    D, w, T, U = trajectories, hyp.weights, vals.T, vals.U  # U (K, J), T (K, I)
    base = float((w @ T).max())

    def batches(plan: Plan) -> np.ndarray:  # (K, reps, K', D)
        return simulated_logliks(world, plan, hyp.q2, simulations, D, length, rng)

    def evsi(ll: np.ndarray) -> float:  # ll (K, reps, K'): each simulated batch's
        post = w * np.exp(ll - ll.max(axis=-1, keepdims=True))  # evidence
        pick = np.argmax(post @ T, axis=-1)  # (K, reps): robot1's plan after the batch
        got = np.take_along_axis(T, pick, axis=1).mean(axis=1)  # (K,) under the truth
        return float(w @ got) - base

    exploit = batches(vals.probes[0])
    scores = {(0, 0): (float(w @ U[:, 0]) + batches_left * (e := evsi(exploit.sum(-1))), e)}
    for j in range(1, U.shape[1]):
        probe = batches(vals.probes[j])
        for m in sizes:
            ll = probe[..., :m].sum(-1) + exploit[..., m:].sum(-1)
            value = float(w @ (m * U[:, j] + (D - m) * U[:, 0])) / D
            e = evsi(ll)
            scores[(j, m)] = (value + batches_left * e, e)
    best = max(scores, key=lambda o: (scores[o][0], -o[1], -o[0]))
    return best, scores


def value_of_information(world, hyp: Hypotheses, task: Task, exploit: Exploit, rule: Rule,
                         *, batches_left: int, rng: np.random.Generator) -> Decision:
    """The batch's plans by value of information (module doc): the exploit plan for the
    whole batch, or m trajectories probing, m among ``rule.sizes``, by one hypothesis's
    plan or by ``exploit.look()``, in the manner of ``rule.probe``.  The gate measures
    information against the optimal plan for ``exploit.predictive``, not the exploit
    planner's own gap to it (EM's)."""
    t0 = time.perf_counter()
    whole = [(exploit.plan, task.trajectories)]
    if batches_left <= 0 or len(hyp.weights) == 0 or not rule.sizes:
        return Decision(whole, False, 0.0, seconds=time.perf_counter() - t0)
    base, _, _, V_base = improve(world.joint.kernel, exploit.predictive, task.R, task.gamma,
                                 task.start, exploit.plan)
    plans, gains, v0, solved = hypothesis_plans(world, hyp, task, base, V_base)
    evpi = float(hyp.weights @ gains)
    tol = rule.tolerance * max(v0, 1e-12)
    if batches_left * evpi <= tol:
        return Decision(whole, False, evpi, seconds=time.perf_counter() - t0)
    keep = candidates(plans, gains, hyp.weights, batches_left * gains > tol)
    looks = exploit.look() if exploit.look is not None and rule.probe.name != "plan" else None
    vals = candidate_values(world, hyp, task, exploit.plan, [plans[k] for k in keep],
                            rule.probe, looks, solved)
    (j, m), scores = lookahead(world, hyp, vals, task.trajectories, task.length, batches_left,
                               rng, rule.simulations, rule.sizes)
    if rule.goal_drop is not None:
        j, m = safest_best(scores, goal_reach(world, hyp, vals.probes, task),
                           task.trajectories, rule.goal_drop)
    if j == 0:
        return Decision(whole, False, evpi, (0, 0), scores, time.perf_counter() - t0)
    D = task.trajectories
    plans_out = [(p, c) for p, c in [(exploit.plan, D - m), (vals.probes[j], m)] if c > 0]
    return Decision(plans_out, True, evpi, (j, m), scores, time.perf_counter() - t0,
                    vals.wholes[vals.behind[j]] if vals.behind[j] else None)


def safest_best(scores: dict, G: np.ndarray, trajectories: int, drop: float
                ) -> tuple[int, int]:
    """The option (j, m) of the best score (lookahead's order) among those whose m probes
    lower the batch's chance of robot1's goal, (m / trajectories) x (G[k, 0] - G[k, j]),
    by at most ``drop`` under every hypothesis k; G (K, J) each probe's goal chance
    (goal_reach, column 0 the exploit plan's).  The exploit batch always qualifies."""
    ok = [o for o in scores if o == (0, 0) or
          np.all(o[1] / trajectories * (G[:, 0] - G[:, o[0]]) <= drop + 1e-12)]
    return max(ok, key=lambda o: (scores[o][0], -o[1], -o[0]))


def goal_reach(world, hyp: Hypotheses, plans: Sequence[Plan], task: Task) -> np.ndarray:
    """(K, J): P(robot1 reaches its goal within a trajectory) by each plan (J) when robot2
    follows each hypothesis (K) (hypotheses.goal_reach_under), in threads."""
    jk = world.joint.kernel
    return np.array(map_threads(
        lambda q2: [goal_reach_under(jk, q2, p, task.start, task.goal, task.length)
                    for p in plans], hyp.q2))


def look_plan(world, pi2: np.ndarray, gamma: float, tol: float = 1e-8) -> np.ndarray:
    """robot1's plan (S, 5) that goes to stand next to robot2 (a look state) as soon and as
    surely as it can when robot2 follows pi2 (n*n, 5): value iteration on V(look) = 1, a
    look ending the trip, and V = gamma max_a E[V(s')] elsewhere (the collision sink 0)."""
    model = world.joint.slot_model(pi2)
    look = look_states(world)
    V = look.astype(float)
    while True:
        Q = gamma * model.expect_T(V)  # (5, S)
        new = np.where(look, 1.0, Q.max(axis=0))
        new[-1] = 0.0
        if np.abs(new - V).max() < tol:
            return greedy_policy(np.ascontiguousarray(Q.T))
        V = new
