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
from proactive.planner.backend import shows
from proactive.planner.em import em_plan
from proactive.planner.evaluation import TaskOracle, decision_error, task_oracle
from proactive.planner.footprint import PER_BATCH_LIMIT
from proactive.planner.loops import (
    RunOutput,
    _l1_path,
    batch_record,
    poses_extra,
    run_loop,
    streams,
)
from proactive.planner.vi import sparse_value_iteration
from proactive.planner.voi import (
    PROBES,
    SIMULATIONS,
    Hypotheses,
    Task,
    look_plan,
    probe_sizes,
    value_of_information,
)
from proactive.planner.world import MultiWorld, multi_world
from proactive.sim.joint import JointRollout
from proactive.sim.rollout import SwitchingPolicy, sample_starts


def plan(world: MultiWorld, pi2: np.ndarray, r1, bonus: np.ndarray | None = None
         ) -> tuple[np.ndarray, np.ndarray, dict]:
    """robot1's policy (S, 5) and value (S,) against pi2 (n*n, 5) with reward R + bonus.

    ``r1`` is the scenario's [robot1] section (planner, gamma, horizon, em_iterations);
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


def make_bonus(world: MultiWorld, res, sc) -> np.ndarray:
    """The active arm's bonus (n*n,) after a fit, by ``loop.bonus``; 0 off scored states."""
    kind, eps = sc.loop.bonus, sc.loop.bonus_weight
    if kind == "thesis":
        b = eps * omega(world.F, res.nu, sc.inference.known_threshold).sum(axis=1)
    else:
        kappa, cov = sc.inference.temperature, res.covariance
        G = outcome_scores(world.F, res.mu, kappa, world.slots2)
        if kind == "info":
            b = eps * information_gain(G, cov)
        else:
            M = policy_jacobian_gram(world.F, res.mu, kappa, world.scored)
            b = eps * variance_reduction(G, cov, M)
    return np.where(world.joint.occupiable, b, 0.0)


def task_of(world: MultiWorld, sc) -> Task:
    """robot1's task on the joint floor, for value of information."""
    return Task(world.R, sc.robot1.gamma, np.append(world.starts, 0.0), world.goal_states,
                sc.loop.length)


def hypotheses_of(world: MultiWorld, belief: Belief, count: int, kappa: float,
                  rng: np.random.Generator) -> Hypotheses:
    """``count`` weighted hypotheses of robot2 from the belief (Belief.hypotheses), as
    outcome-slot policies."""
    thetas, weights, keys = belief.hypotheses(count, rng)
    q2 = np.stack([world.joint.robot2_slots(softmax_policy(world.F, th, kappa))
                   for th in thetas])
    return Hypotheses(q2, weights, keys)


def probe_counts(loop, trajectories: int) -> list[int]:
    """The numbers of a batch's trajectories that may probe: loop.probes ("auto": 1, 2,
    4, ... and the whole batch), at most loop.exploit_share's cap."""
    most = probe_cap(loop)
    sizes = probe_sizes(trajectories) if loop.probes == "auto" else [
        trajectories if loop.probes == 0 else min(loop.probes, trajectories)]
    return [m for m in sizes if m <= most]


def choose_plan(world: MultiWorld, sc, b: int, pi2_hat: np.ndarray, belief: Belief,
                bonus: np.ndarray | None, rng: np.random.Generator
                ) -> tuple[list[tuple[np.ndarray, int]], dict]:
    """Batch b's plans [(pi1 (S, 5), trajectories)] by the arm's design (one plan for the
    whole batch, or the exploit plan and a probe plan, the probe last), and what the
    design recorded.

    Passive, or active with loop.exploration = "bonus": the plan against pi2_hat (the
    belief's predictive policy) with the reward bonus (None for passive).  "thompson":
    the plan against robot2's policy at a draw from the belief.  "voi": the exploit plan,
    or probes worth their information (planner.voi).
    """
    loop, kappa = sc.loop, sc.inference.temperature
    design = loop.exploration if loop.active else "passive"
    D = loop.trajectories
    if design in ("passive", "bonus"):
        pi1, _, info = plan(world, pi2_hat, sc.robot1, bonus if design == "bonus" else None)
        return [(pi1, D)], {"planning": info, "explored": design == "bonus"}
    if design == "thompson":
        theta = belief.sample(rng)
        pi1, _, info = plan(world, softmax_policy(world.F, theta, kappa), sc.robot1)
        return [(pi1, D)], {"planning": info, "explored": True}
    pi0, _, info = plan(world, pi2_hat, sc.robot1)
    t0 = time.perf_counter()
    if world.F.mobile is None:  # nothing robot1 could provoke
        return [(pi0, D)], {"planning": info, "explored": False, "evpi": 0.0, "probes": 0}
    hyp = hypotheses_of(world, belief, loop.hypotheses, kappa, rng)
    choice = value_of_information(
        world, hyp, task_of(world, sc), pi0, world.joint.robot2_slots(pi2_hat),
        batches_left=loop.batches - b, trajectories=D, rng=rng,
        tolerance=loop.voi_tolerance, probe=PROBES[loop.probe],
        sizes=probe_counts(loop, D), simulations=SIMULATIONS,
        look=lambda: look_plan(world, pi2_hat, sc.robot1.gamma))
    info = dict(info, seconds=info["seconds"] + choice.seconds)
    return choice.plans, {"planning": info, "explored": choice.explored, "evpi": choice.evpi,
                          "probes": choice.option[1], "exploit": pi0,
                          "voi_seconds": time.perf_counter() - t0}


def probe_cap(loop) -> int:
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

    def __init__(self, sc, progress=None):
        self.sc = sc
        self.world = world = multi_world(sc, shows(progress))
        self.oracle = task_oracle(world, sc.robot1)
        self.r_roll, self.r_fit, self.r_explore = streams(sc.seed, 3)  # the first two as in
        W = world.F.shape[1] * world.F.shape[2]                       # every loop
        self.belief = initial_belief(sc.inference, W)
        mu0 = self.belief.mu0
        self.pi2_hat = (np.full((world.floor.n ** 2, 5), 0.2) if not mu0.any()  # the prior's
                        else self.belief.policy(world.F))  # mean: uniform for mu0 = 0
        self.bonus = None
        self.last = None
        self.per_batch: dict[str, list[np.ndarray]] = {"pi_hat_batches": [], "omega_batches": []}

    def plan(self, b: int) -> tuple[list[tuple[np.ndarray, int]], dict]:
        return choose_plan(self.world, self.sc, b, self.pi2_hat, self.belief, self.bonus,
                           self.r_explore)

    def roll(self, b: int, plan) -> JointRollout:
        plans, _ = plan
        world = self.world
        return world.backend.rollout_joint(
            batch_policy(plans), world.pi2, _starts(world, self.sc.loop.trajectories,
                                                    self.r_roll),
            self.sc.loop.length, self.r_roll)

    def data(self, rolls: list[JointRollout]):
        self.states = np.concatenate([r.states for r in rolls])
        self.hits = np.concatenate([r.collision_step for r in rolls])
        return joint_transitions(self.world.floor, self.world.F, self.states, self.hits)

    def fit(self, b: int, data, last: FitResult | None) -> FitResult:
        self.belief = update_belief(data, self.sc.inference, self.r_fit, self.belief)
        self.last = self.belief.top.fit
        return self.last

    def record(self, b: int, plan, roll: JointRollout, data, res: FitResult) -> dict:
        sc, world = self.sc, self.world
        plans, design = plan
        self.pi2_hat = self.belief.policy(world.F)
        self.om = omega(world.F, res.nu, sc.inference.known_threshold)
        if world.floor.n ** 2 <= PER_BATCH_LIMIT:  # for the replay's per-batch overlays
            self.per_batch["pi_hat_batches"].append(self.pi2_hat.astype(np.float32))
            self.per_batch["omega_batches"].append(self.om.astype(np.float32))
        self.bonus = (make_bonus(world, res, sc)
                      if sc.loop.active and sc.loop.exploration == "bonus" else None)
        self.pi1 = design.get("exploit", plans[0][0])  # the exploit plan
        reached = _goal_reached(roll.states, roll.collision_step, sc.robot1.goal)
        task = task_record(self.oracle, world, plans, self.pi2_hat, sc.loop.length)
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
                        _l1_path(self.world, res, self.sc.inference.temperature))
        out.extra = {"actions1": np.concatenate([r.actions1 for r in rolls]),
                     "collision_step": self.hits, "pi1": self.pi1, "omega": self.om,
                     **poses_extra(self.world, rolls),
                     **{k: np.stack(v) for k, v in self.per_batch.items() if v}}
        return out


def run_multi(sc, progress=None) -> RunOutput:
    """Algorithm 4: per batch plan pi1 (EM or VI) against pi2_hat with reward R (+ the
    Eq. 4.5 bonus when active), roll out with the true pi2, refit on all data warm-
    started from the last posterior (step by Eq. 4.4 when "auto")."""
    started = time.perf_counter()
    steps = MultiSteps(sc, progress)
    return run_loop(steps, sc.loop.batches, progress,
                    {"oracle": time.perf_counter() - started}, started)


class JointBatchSteps(MultiSteps):
    """Ch. 3 (§3.4): one data set with robot1 on its plan against the true pi2, fitted
    once; the fit reports its progress."""

    def __init__(self, sc, progress=None):
        self.sc, self.progress = sc, progress
        self.world = multi_world(sc, shows(progress))
        self.r_roll, self.r_fit = streams(sc.seed, 2)

    def plan(self, b: int) -> tuple[list[tuple[np.ndarray, int]], dict]:
        pi1, _, info = plan(self.world, self.world.pi2, self.sc.robot1)
        return [(pi1, self.sc.loop.trajectories)], {"planning": info}

    def fit(self, b: int, data, last: FitResult | None) -> FitResult:
        self.belief = update_belief(data, self.sc.inference, self.r_fit, None, self.progress)
        return self.belief.top.fit

    def record(self, b: int, plan, roll: JointRollout, data, res: FitResult) -> dict:
        sc, world = self.sc, self.world
        plans, design = plan
        self.pi1 = plans[0][0]
        self.pi2_hat = self.belief.policy(world.F)
        reached = _goal_reached(roll.states, roll.collision_step, sc.robot1.goal)
        task = task_record(task_oracle(world, sc.robot1), world, plans, self.pi2_hat,
                           sc.loop.length)
        return batch_record(1, world, self.pi2_hat, res, data, sc.loop.trajectories,
                            int(reached.sum()), int((roll.collision_step >= 0).sum()),
                            planner_iterations=design["planning"]["iterations"], bonus_max=0.0,
                            **task)

    def output(self, rolls: list[JointRollout], records: list[dict],
               res: FitResult) -> RunOutput:
        roll = rolls[-1]
        out = RunOutput(self.world, roll.states, roll.actions2, records, res,
                        self.pi2_hat, _l1_path(self.world, res, self.sc.inference.temperature))
        out.extra = {"actions1": roll.actions1, "collision_step": roll.collision_step,
                     "pi1": self.pi1, **poses_extra(self.world, rolls)}
        return out


def run_joint_batch(sc, progress=None) -> RunOutput:
    """Ch. 3 (§3.4): one data set with robot1 on its plan against the true pi2, then infer."""
    started = time.perf_counter()
    return run_loop(JointBatchSteps(sc, progress), 1, started=started)
