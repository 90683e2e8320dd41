"""Two robots: robot1 plans against its estimate of robot2 (Algorithm 4), and the
two-robot ``batch`` data set of Ch. 3 (robot1 on its plan against the true pi2).
"""

from __future__ import annotations

import math
import time

import numpy as np

from proactive.inference.activity import omega
from proactive.inference.belief import Belief
from proactive.inference.bonus import (
    information_gain,
    outcome_scores,
    policy_jacobian_gram,
    variance_reduction,
)
from proactive.inference.data import joint_transitions
from proactive.inference.fit import initial_belief, update_belief
from proactive.inference.policy import softmax_policy
from proactive.inference.result import FitResult
from proactive.planner.bayes import bayes_plan
from proactive.planner.em import em_plan
from proactive.planner.evaluation import TaskOracle, decision_error, task_oracle
from proactive.planner.loops import (
    RunOutput,
    _l1_path,
    batch_record,
    poses_extra,
    run_loop,
    streams,
)
from proactive.planner.settings import InferenceSettings, LoopSettings, Robot1Settings
from proactive.planner.vi import sparse_value_iteration
from proactive.planner.voi import (
    PROBES,
    Exploit,
    Hypotheses,
    Rule,
    Task,
    look_plan,
    probe_sizes,
    value_of_information,
)
from proactive.planner.world import MultiWorld
from proactive.sim.joint import JointRollout
from proactive.sim.rollout import SwitchingPolicy, sample_starts
from proactive.threads import map_threads

PER_BATCH_LIMIT = 10_000
"""Joint floors up to this many states keep each batch's pi2_hat and Omega (float32), for
the replay's per-batch overlays."""


def plan(world: MultiWorld, pi2: np.ndarray, r1: Robot1Settings,
         bonus: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray, dict]:
    """robot1's policy (S, 5) and value (S,) against pi2 (n*n, 5) with reward R + bonus.

    ``r1``: robot1's [robot1] settings (planner, gamma, horizon, em_iterations,
    em_tolerance);
    bonus (n*n,) is added to every action's reward at each joint state.
    """
    P = world.joint.slot_model(pi2)
    R = world.R.copy()
    if bonus is not None:
        R[: len(bonus)] += bonus[:, None]
    t0 = time.perf_counter()
    if r1.planner == "vi":
        V, _, pi1, it = sparse_value_iteration(P, R, r1.gamma)
    else:
        start = np.append(world.starts, 0.0)
        res = em_plan(P, R, r1.gamma, horizon=r1.horizon, iterations=r1.em_iterations,
                      start=start, tolerance=r1.em_tolerance)
        pi1, V, it = res.pi, res.V, res.iterations
    return pi1, V, {"planner": r1.planner, "iterations": it, "seconds": time.perf_counter() - t0}


def make_bonus(world: MultiWorld, res, loop: LoopSettings,
               inference: InferenceSettings) -> np.ndarray:
    """The active arm's bonus (n*n,) after a fit, by ``loop.bonus``; 0 off scored states."""
    kind, eps = loop.bonus, loop.bonus_weight
    if kind == "thesis":
        b = eps * omega(world.F, res.nu, inference.known_threshold).sum(axis=1)
    else:
        kappa, cov = inference.temperature, res.covariance
        G = outcome_scores(world.F, res.mu, kappa, world.slots2)
        if kind == "info":
            b = eps * information_gain(G, cov)
        else:
            M = policy_jacobian_gram(world.F, res.mu, kappa, world.scored)
            b = eps * variance_reduction(G, cov, M)
    return np.where(world.joint.occupiable, b, 0.0)


def task_of(world: MultiWorld, gamma: float, loop: LoopSettings) -> Task:
    """robot1's task on the joint floor (discount ``gamma``, the loop's batches of
    trajectories), for value of information."""
    return Task(world.R, gamma, np.append(world.starts, 0.0), world.goal_states, loop.length,
                loop.trajectories)


def rule_of(loop: LoopSettings) -> Rule:
    """Value of information's rule from the loop's keys."""
    return Rule(loop.voi_tolerance, PROBES[loop.probe], probe_counts(loop, loop.trajectories),
                goal_drop=loop.goal_drop)


def hypotheses_of(world: MultiWorld, belief: Belief, count: int, kappa: float,
                  rng: np.random.Generator, every_weight: bool = False) -> Hypotheses:
    """``count`` weighted hypotheses of robot2 from the belief, as outcome-slot policies
    (in threads, proactive.threads.map_threads): draws of its reaction's weights, the rest
    at their conditional mean (Belief.hypotheses), or with ``every_weight`` draws of all of
    its weights (Belief.draws, keyed (component, draw) the same way)."""
    if every_weight:
        thetas, weights = belief.draws(count, rng)
        keys = [(i, j) for i, k in enumerate(belief.allocation(count)) for j in range(k)]
    else:
        thetas, weights, keys = belief.hypotheses(count, rng)
    q2 = np.stack(map_threads(
        lambda th: world.joint.robot2_slots(softmax_policy(world.F, th, kappa)), thetas))
    return Hypotheses(q2, weights, keys)


def probe_counts(loop: LoopSettings, trajectories: int) -> list[int]:
    """The numbers of a batch's trajectories that may probe: loop.probes ("auto": 1, 2,
    4, ... and the whole batch), at most loop.exploit_share's cap."""
    most = probe_cap(loop)
    sizes = probe_sizes(trajectories) if loop.probes == "auto" else [
        trajectories if loop.probes == 0 else min(loop.probes, trajectories)]
    return [m for m in sizes if m <= most]


def choose_plan(world: MultiWorld, r1: Robot1Settings, loop: LoopSettings, kappa: float,
                b: int, pi2_hat: np.ndarray, belief: Belief, bonus: np.ndarray | None,
                rng: np.random.Generator) -> tuple[list[tuple[np.ndarray, int]], dict]:
    """Batch b's plans [(pi1 (S, 5), trajectories)] by the arm's design (one plan for the
    whole batch, or the exploit plan and a probe plan, the probe last), and what the
    design recorded.

    Passive, or active with loop.exploration = "bonus": the plan against pi2_hat (the
    belief's predictive policy) with the reward bonus (None for passive).  "thompson":
    the plan against robot2's policy at a draw from the belief.  "voi": the exploit plan,
    or probes worth their information (planner.voi).  kappa: the inferred policy's
    temperature (inference.temperature).
    """
    design = loop.exploration if loop.active else "passive"
    D = loop.trajectories
    if design in ("passive", "bonus"):
        pi1, _, info = plan(world, pi2_hat, r1, bonus if design == "bonus" else None)
        if design == "passive":
            pi1, info = first_plan(world, r1, loop, kappa, belief, pi1, info, rng)
        return [(pi1, D)], {"planning": info, "explored": design == "bonus"}
    if design == "thompson":
        theta = belief.sample(rng)
        pi1, _, info = plan(world, softmax_policy(world.F, theta, kappa), r1)
        return [(pi1, D)], {"planning": info, "explored": True}
    pi0, _, info = plan(world, pi2_hat, r1)
    pi0, info = first_plan(world, r1, loop, kappa, belief, pi0, info, rng)
    t0 = time.perf_counter()
    if world.F.mobile is None:  # nothing robot1 could provoke
        return [(pi0, D)], {"planning": info, "explored": False, "evpi": 0.0, "probes": 0}
    prior = loop.first_plan == "bayes" and belief.data is None  # the Bayes act's own draws
    hyp = hypotheses_of(world, belief, loop.hypotheses, kappa, rng, every_weight=prior)
    exploit = Exploit(pi0, world.joint.robot2_slots(pi2_hat),
                      lambda: look_plan(world, pi2_hat, r1.gamma))
    choice = value_of_information(world, hyp, task_of(world, r1.gamma, loop), exploit,
                                  rule_of(loop), batches_left=loop.batches - b, rng=rng)
    info = dict(info, seconds=info["seconds"] + choice.seconds)
    return choice.plans, {"planning": info, "explored": choice.explored, "evpi": choice.evpi,
                          "probes": choice.option[1], "exploit": pi0,
                          "voi_seconds": time.perf_counter() - t0}


def first_plan(world: MultiWorld, r1: Robot1Settings, loop: LoopSettings, kappa: float,
               belief: Belief, pi: np.ndarray, info: dict, rng: np.random.Generator
               ) -> tuple[np.ndarray, dict]:
    """The plan pi against the predictive policy, or, before any data with
    loop.first_plan = "bayes", the Bayes act over draws of robot2 (planner.bayes), and
    its planning info (the Bayes act's seconds added)."""
    if loop.first_plan != "bayes" or belief.data is not None:
        return pi, info
    t0 = time.perf_counter()
    best, scores = bayes_plan(world, belief, pi, r1.gamma, kappa, rng)
    return best, dict(info, seconds=info["seconds"] + time.perf_counter() - t0,
                      first_plan=scores)


def probe_cap(loop: LoopSettings) -> int:
    """voi: the most trajectories of a batch that may probe (loop.exploit_share's cap)."""
    D = loop.trajectories
    return D - math.ceil(loop.exploit_share * D - 1e-9)


def batch_policy(plans: list[tuple[np.ndarray | SwitchingPolicy, int]]
                 ) -> np.ndarray | SwitchingPolicy:
    """The policy to roll out: the one plan (S, 5), one per trajectory (D, S, 5), or, when a
    plan switches (a probe that gives up after its look), a SwitchingPolicy of them."""
    if len(plans) == 1:
        return plans[0][0]

    def stack(part) -> np.ndarray:
        return np.concatenate([np.broadcast_to(part(pi), (count,) + part(pi).shape)
                               for pi, count in plans])

    switch = [pi for pi, _ in plans if isinstance(pi, SwitchingPolicy)]
    if not switch:
        return stack(lambda pi: pi)
    return SwitchingPolicy(stack(lambda pi: getattr(pi, "first", pi)),
                           stack(lambda pi: getattr(pi, "after", pi)), switch[0].trigger)


def _widths(res: FitResult) -> list[float] | None:
    """The distinct prior widths of a fit (fixed, then mobile), for the batch record."""
    nu0 = res.info.get("nu0")
    if nu0 is None:
        return None
    nu0 = np.atleast_1d(nu0)
    return [float(nu0[0])] + ([float(nu0[-1])] if nu0[-1] != nu0[0] else [])


def _starts(world: MultiWorld, count: int, rng) -> np.ndarray:
    s = sample_starts(world.starts, count, rng)
    return np.stack(world.joint.split(s), axis=1)


def task_record(oracle: TaskOracle, world: MultiWorld, plans: list[tuple[np.ndarray, int]],
                pi2_hat: np.ndarray, length: int) -> dict:
    """A batch's task metrics: ``value`` of the executed plans on the true model (their
    mean over the batch's trajectories), ``oracle_value``, ``regret``, the
    ``decision_error`` of pi2_hat and ``goal_probability``, the exact expected share of
    the batch's trajectories of ``length`` steps that reach robot1's goal."""
    count = sum(c for _, c in plans)
    value = sum(c * oracle.value_of(pi) for pi, c in plans) / count
    reach = sum(c * oracle.goal_reach(pi, length) for pi, c in plans) / count
    return {"value": value, "oracle_value": oracle.value, "regret": oracle.value - value,
            "decision_error": decision_error(oracle, world.pi2, pi2_hat, world.scored),
            "goal_probability": reach}


def _goal_reached(states: np.ndarray, collision_step: np.ndarray, goal: int) -> np.ndarray:
    """(D,) robot1 stood on its goal at some step before any collision."""
    T1 = states.shape[1]
    alive = np.arange(T1)[None, :] <= np.where(collision_step < 0, T1, collision_step)[:, None]
    return ((states[:, :, 0] == goal) & alive).any(axis=1)


class MultiSteps:
    """Algorithm 4's batches: robot1's plans by the arm's design (choose_plan) against its
    belief over robot2, both robots rolled out with the true pi2, the belief refitted on
    every batch so far (warm-started from the last), and the batch's task regret."""

    def __init__(self, world: MultiWorld, r1: Robot1Settings, inference: InferenceSettings,
                 loop: LoopSettings, *, seed: int):
        self.world, self.r1, self.inference, self.loop = world, r1, inference, loop
        self.oracle = task_oracle(world, r1)
        self.r_roll, self.r_fit, self.r_explore = streams(seed, 3)  # the first two as in
        W = world.F.shape[1] * world.F.shape[2]                    # every loop
        self.belief = initial_belief(inference, W)
        mu0 = self.belief.mu0
        self.pi2_hat = (np.full((world.floor.n ** 2, 5), 0.2) if not mu0.any()  # the prior's
                        else self.belief.policy(world.F))  # mean: uniform for mu0 = 0
        self.bonus = None
        self.last = None
        self.per_batch: dict[str, list[np.ndarray]] = {"pi_hat_batches": [], "omega_batches": []}

    def plan(self, b: int) -> tuple[list[tuple[np.ndarray, int]], dict]:
        return choose_plan(self.world, self.r1, self.loop, self.inference.temperature, b,
                           self.pi2_hat, self.belief, self.bonus, self.r_explore)

    def roll(self, b: int, plan) -> JointRollout:
        plans, _ = plan
        world = self.world
        return world.backend.rollout_joint(
            batch_policy(plans), world.pi2, _starts(world, self.loop.trajectories, self.r_roll),
            self.loop.length, self.r_roll)

    def data(self, rolls: list[JointRollout]):
        self.states = np.concatenate([r.states for r in rolls])
        self.hits = np.concatenate([r.collision_step for r in rolls])
        return joint_transitions(self.world.floor, self.world.F, self.states, self.hits)

    def fit(self, b: int, data, last: FitResult | None) -> FitResult:
        self.belief = update_belief(data, self.inference, self.r_fit, self.belief)
        self.last = self.belief.top.fit
        return self.last

    def record(self, b: int, plan, roll: JointRollout, data, res: FitResult) -> dict:
        world, loop = self.world, self.loop
        plans, design = plan
        self.pi2_hat = self.belief.policy(world.F)
        self.om = omega(world.F, res.nu, self.inference.known_threshold)
        if world.floor.n ** 2 <= PER_BATCH_LIMIT:  # for the replay's per-batch overlays
            self.per_batch["pi_hat_batches"].append(self.pi2_hat.astype(np.float32))
            self.per_batch["omega_batches"].append(self.om.astype(np.float32))
        self.bonus = (make_bonus(world, res, loop, self.inference)
                      if loop.active and loop.exploration == "bonus" else None)
        self.pi1 = design.get("exploit", plans[0][0])  # the exploit plan
        reached = _goal_reached(roll.states, roll.collision_step, self.r1.goal)
        task = task_record(self.oracle, world, plans, self.pi2_hat, loop.length)
        weights = self.belief.weights
        return batch_record(
            b, world, self.pi2_hat, res, data, self.states.shape[0], int(reached.sum()),
            int((roll.collision_step >= 0).sum()),
            planner_iterations=design["planning"]["iterations"],
            bonus_max=float(self.bonus.max()) if self.bonus is not None else 0.0,
            explored=design["explored"], evpi=design.get("evpi"), probes=design.get("probes"),
            voi_seconds=design.get("voi_seconds"),
            prior_width=_widths(res),
            reaction_weights=[float(w) for w in weights] if len(weights) > 1 else None,
            inference_seconds=self.belief.seconds, **task)

    def output(self, rolls: list[JointRollout], records: list[dict],
               res: FitResult) -> RunOutput:
        out = RunOutput(self.world, self.states, np.concatenate([r.actions2 for r in rolls]),
                        records, res, self.pi2_hat,
                        _l1_path(self.world, res, self.inference.temperature))
        out.extra = {"actions1": np.concatenate([r.actions1 for r in rolls]),
                     "collision_step": self.hits, "pi1": self.pi1, "omega": self.om,
                     **poses_extra(self.world, rolls),
                     **{k: np.stack(v) for k, v in self.per_batch.items() if v}}
        return out


def run_multi(world: MultiWorld, r1: Robot1Settings, inference: InferenceSettings,
              loop: LoopSettings, *, seed: int, progress=None, started: float | None = None
              ) -> RunOutput:
    """Algorithm 4: per batch plan pi1 (EM or VI) against pi2_hat with reward R (+ the
    Eq. 4.5 bonus when active), roll out with the true pi2, refit on all data warm-
    started from the last posterior (step by Eq. 4.4 when "auto").  ``started``: see
    run_loop; timings["oracle"] runs from it to the end of the setup."""
    started = time.perf_counter() if started is None else started
    steps = MultiSteps(world, r1, inference, loop, seed=seed)
    return run_loop(steps, loop.batches, progress,
                    {"oracle": time.perf_counter() - started}, started)


class JointBatchSteps(MultiSteps):
    """Ch. 3 (§3.4): one data set with robot1 on its plan against the true pi2, fitted
    once; the fit reports its progress."""

    def __init__(self, world: MultiWorld, r1: Robot1Settings, inference: InferenceSettings,
                 loop: LoopSettings, *, seed: int, progress=None):
        self.world, self.r1, self.inference, self.loop = world, r1, inference, loop
        self.progress = progress
        self.r_roll, self.r_fit = streams(seed, 2)

    def plan(self, b: int) -> tuple[list[tuple[np.ndarray, int]], dict]:
        pi1, _, info = plan(self.world, self.world.pi2, self.r1)
        return [(pi1, self.loop.trajectories)], {"planning": info}

    def fit(self, b: int, data, last: FitResult | None) -> FitResult:
        self.belief = update_belief(data, self.inference, self.r_fit, None, self.progress)
        return self.belief.top.fit

    def record(self, b: int, plan, roll: JointRollout, data, res: FitResult) -> dict:
        world, loop = self.world, self.loop
        plans, design = plan
        self.pi1 = plans[0][0]
        self.pi2_hat = self.belief.policy(world.F)
        reached = _goal_reached(roll.states, roll.collision_step, self.r1.goal)
        task = task_record(task_oracle(world, self.r1), world, plans, self.pi2_hat,
                           loop.length)
        return batch_record(1, world, self.pi2_hat, res, data, loop.trajectories,
                            int(reached.sum()), int((roll.collision_step >= 0).sum()),
                            planner_iterations=design["planning"]["iterations"], bonus_max=0.0,
                            **task)

    def output(self, rolls: list[JointRollout], records: list[dict],
               res: FitResult) -> RunOutput:
        roll = rolls[-1]
        out = RunOutput(self.world, roll.states, roll.actions2, records, res,
                        self.pi2_hat, _l1_path(self.world, res, self.inference.temperature))
        out.extra = {"actions1": roll.actions1, "collision_step": roll.collision_step,
                     "pi1": self.pi1, **poses_extra(self.world, rolls)}
        return out


def run_joint_batch(world: MultiWorld, r1: Robot1Settings, inference: InferenceSettings,
                    loop: LoopSettings, *, seed: int, progress=None,
                    started: float | None = None) -> RunOutput:
    """Ch. 3 (§3.4): one data set with robot1 on its plan against the true pi2, then infer."""
    steps = JointBatchSteps(world, r1, inference, loop, seed=seed, progress=progress)
    return run_loop(steps, 1, started=started)
