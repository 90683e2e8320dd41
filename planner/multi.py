"""Two robots: robot1 plans against its estimate of robot2 (Algorithm 4), and the
two-robot ``batch`` data set of Ch. 3 (robot1 on its plan against the true pi2).
"""

from __future__ import annotations

import math
import time

import numpy as np

from proactive.inference.activity import omega
from proactive.inference.bonus import (
    information_gain,
    outcome_scores,
    policy_jacobian_gram,
    variance_reduction,
)
from proactive.inference.data import Transitions, joint_transitions
from proactive.inference.fit import fit, prior_means, prior_widths
from proactive.inference.policy import softmax_policy
from proactive.inference.result import FitResult
from proactive.planner.backend import shows
from proactive.planner.em import em_plan
from proactive.planner.evaluation import TaskOracle, decision_error, task_oracle
from proactive.planner.exploration import (
    ExactPosterior,
    looks_seen,
    thompson_policy,
    voi_plan,
)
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


def prior_result(world: MultiWorld, inf) -> FitResult:
    """The prior N(mu0, diag(nu0^2)) as a FitResult: the posterior before any data."""
    W = world.F.shape[1] * world.F.shape[2]
    nu = prior_widths(inf, W)
    return FitResult(mu=prior_means(inf, W), nu=nu, loglik=0.0, iterations=0,
                     converged=True, estimator="prior", likelihood=inf.likelihood,
                     cov=np.diag(nu**2))


def exact_posterior(sc, res: FitResult, data: Transitions) -> ExactPosterior:
    """The exact posterior of robot2's weights that ``res`` was fitted to from ``data``:
    the scenario's likelihood and temperature, and the fit's prior (its own widths,
    res.info["nu0"], where it learnt them)."""
    W = len(res.mu)
    nu0 = res.info.get("nu0", prior_widths(sc.inference, W))
    return ExactPosterior(data, sc.inference.likelihood, sc.inference.temperature,
                          prior_means(sc.inference, W),
                          np.broadcast_to(nu0, (W,)).astype(float))


def choose_plan(world: MultiWorld, sc, b: int, pi2_hat: np.ndarray, res: FitResult | None,
                bonus: np.ndarray | None, rng: np.random.Generator,
                trajectories: int | None = None, most: int | None = None,
                ran: list | tuple = (), data: Transitions | None = None, looks: int = 0,
                look: np.ndarray | None = None
                ) -> tuple[list[tuple[np.ndarray, int]], dict]:
    """Batch b's plans [(pi1 (S, 5), trajectories)] by the arm's design (one plan for the
    whole batch, or the exploit plan and a probe plan, the probe last), and what the
    design recorded.  ``trajectories`` (default loop.trajectories) and ``most`` (voi: at
    most this many probe; default loop.exploit_share's cap) plan what is left of a batch,
    its value weighed as a share of the whole batch, ``ran`` [(plan, trajectories)] the
    batch's plans already run (for loop.goal_floor), ``data`` what ``res`` was fitted
    to (for loop.voi_posterior = "exact"; None before any data); ``looks`` the steps so
    far at which robot1 watched robot2 from next to it (looks_seen) and ``look`` the whole
    plan behind its last probe (design["look"]), for loop.voi_looks.

    Passive, or active with loop.exploration = "bonus": the plan against pi2_hat with the
    reward bonus (None for passive).  "thompson": the plan against robot2's policy at a
    posterior draw.  "voi": the exploit plan, or a probe plan worth its information for
    loop.probes of the trajectories (planner.exploration).  In the first loop.warmup
    batches every design plans as passive does.  ``res`` is the last fit (None
    before any data: the prior).
    """
    loop, kappa = sc.loop, sc.inference.temperature
    design = loop.exploration if loop.active and b > loop.warmup else "passive"
    D = loop.trajectories if trajectories is None else trajectories
    if design in ("passive", "bonus"):
        pi1, _, info = plan(world, pi2_hat, sc.robot1, bonus if design == "bonus" else None)
        return [(pi1, D)], {"planning": info, "explored": design == "bonus"}
    post = res if res is not None else prior_result(world, sc.inference)
    if design == "thompson":
        pi1, _, info = plan(world, thompson_policy(world, post, kappa, rng), sc.robot1)
        return [(pi1, D)], {"planning": info, "explored": True}
    pi0, V0, info = plan(world, pi2_hat, sc.robot1)
    exact = (exact_posterior(sc, res, data) if loop.voi_posterior == "exact" and
             data is not None and res is not None else None)
    choice = voi_plan(world, post, pi0, pi2_hat, sc.robot1, kappa, rng,
                      hypotheses=loop.hypotheses, batches_left=loop.batches - b,
                      trajectories=D, length=loop.length, tolerance=loop.voi_tolerance,
                      probes=loop.probes,
                      give_up="glance" if loop.probe == "glance" else loop.probe == "look",
                      react=sc.inference.mobile_react,
                      prior=(sc.inference.mu0 if sc.inference.mobile_mu0 is None
                             else sc.inference.mobile_mu0,
                             sc.inference.mobile_nu0 or sc.inference.nu0),
                      most=probe_cap(loop) if most is None else most,
                      exploit_value=V0 if sc.robot1.planner == "em" else None,
                      simulations=loop.voi_simulations,
                      batch=None if trajectories is None else loop.trajectories,
                      goal_floor=loop.goal_floor, ran=ran, exact=exact,
                      widen=loop.voi_widen, short=looks < loop.voi_looks, look=look)
    info = dict(info, seconds=info["seconds"] + choice.seconds)
    return choice.plans, {"planning": info, "explored": choice.explored, "evpi": choice.evpi,
                          "probes": choice.plans[-1][1] if choice.explored else 0,
                          "exploit": pi0, "look": choice.details.get("plan")}


def probe_cap(loop) -> int:
    """voi: the most trajectories of a batch that may probe (loop.exploit_share's cap)."""
    D = loop.trajectories
    return D - math.ceil(loop.exploit_share * D - 1e-9)


def join_rollouts(parts: list[JointRollout]) -> JointRollout:
    """One batch's JointRollout from parts run one after the other (trajectories stacked)."""
    if len(parts) == 1:
        return parts[0]
    poses = None if any(p.poses is None for p in parts) else np.concatenate(
        [p.poses for p in parts])
    return JointRollout(*(np.concatenate([getattr(p, k) for p in parts])
                          for k in ("states", "actions1", "actions2", "collision_step")),
                        poses=poses)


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
    """Algorithm 4's batches: robot1's plans by the arm's design (choose_plan) against the
    last estimate of robot2, both robots rolled out with the true pi2, a fit on every
    batch so far warm-started from the last posterior, and the batch's task regret."""

    def __init__(self, sc, progress=None):
        self.sc = sc
        self.world = world = multi_world(sc, shows(progress))
        self.oracle = task_oracle(world, sc.robot1)
        self.r_roll, self.r_fit, self.r_explore = streams(sc.seed, 3)  # the first two as in
        self.pi2_hat = np.full((world.floor.n ** 2, 5), 0.2)  # every loop; the prior's mean
        if sc.inference.mobile_mu0 is not None:  # robot2 reacts to robot1 a priori
            self.pi2_hat = softmax_policy(world.F, prior_result(world, sc.inference).mu,
                                          sc.inference.temperature)
        self.bonus = None
        self.last = None
        self.seen = None  # the data self.last was fitted to
        self.look = None  # the whole plan behind voi's last probe (loop.voi_looks)
        self.per_batch: dict[str, list[np.ndarray]] = {"pi_hat_batches": [], "omega_batches": []}

    def plan(self, b: int) -> tuple[list[tuple[np.ndarray, int]], dict]:
        looks = 0 if b == 1 else looks_seen(self.world, self.states, self.hits)
        chosen = choose_plan(self.world, self.sc, b, self.pi2_hat, self.last, self.bonus,
                             self.r_explore, data=self.seen, looks=looks, look=self.look)
        if chosen[1].get("look") is not None:
            self.look = chosen[1]["look"]
        return chosen

    def roll(self, b: int, plan) -> JointRollout:
        sc = self.sc
        plans, design = plan
        if sc.loop.replan == "probe" and design["explored"] and "evpi" in design:
            return self._roll_probes(b, plans, design)
        return self._rollout(batch_policy(plans), sc.loop.trajectories)

    def _rollout(self, pi1, count: int) -> JointRollout:
        sc, world = self.sc, self.world
        return world.backend.rollout_joint(pi1, world.pi2, _starts(world, count, self.r_roll),
                                           sc.loop.length, self.r_roll)

    def _roll_probes(self, b: int, plans, design: dict) -> JointRollout:
        """loop.replan = "probe": the batch's probes one trajectory at a time, each followed
        by a fit on everything seen so far and voi's plans for the rest of the batch; once
        those no longer probe, the rest of the batch follows their exploit plan.  Records
        the plans executed in design["executed"] [(plan, trajectories)], the last exploit
        plan in design["exploit"] and the probes run in design["probes"]."""
        sc, world = self.sc, self.world
        left, most, last = sc.loop.trajectories, probe_cap(sc.loop), self.last
        if isinstance(sc.loop.probes, int) and sc.loop.probes > 0:  # a batch's probes
            most = min(most, sc.loop.probes)
        parts, executed, probes = [], [], 0
        seen = [] if b == 1 else [(self.states, self.hits)]
        explored, exploit = True, design["exploit"]
        while left > 0:
            if not explored:
                parts.append(self._rollout(exploit, left))
                executed.append((exploit, left))
                break
            part = self._rollout(plans[-1][0], 1)  # the probe plan is the last
            parts.append(part)
            executed.append((plans[-1][0], 1))
            seen.append((part.states, part.collision_step))
            left, most, probes = left - 1, most - 1, probes + 1
            if left == 0:
                break
            states = np.concatenate([s for s, _ in seen])
            hits = np.concatenate([h for _, h in seen])
            last = self.fit(b, self._transitions(states, hits), last)
            pi2_hat = softmax_policy(world.F, last.mu, sc.inference.temperature)
            plans, again = choose_plan(world, sc, b, pi2_hat, last, None, self.r_explore,
                                       trajectories=left, most=most, ran=executed,
                                       data=self.seen, looks=looks_seen(world, states, hits),
                                       look=self.look)
            if again.get("look") is not None:
                self.look = again["look"]
            explored, exploit = again["explored"], again["exploit"]
        design.update(executed=executed, exploit=exploit, probes=probes)
        return join_rollouts(parts)

    def data(self, rolls: list[JointRollout]):
        self.states = np.concatenate([r.states for r in rolls])
        self.hits = np.concatenate([r.collision_step for r in rolls])
        return self._transitions(self.states, self.hits)

    def _transitions(self, states: np.ndarray, hits: np.ndarray):
        return joint_transitions(self.world.floor, self.world.F, states, hits)

    def fit(self, b: int, data, last: FitResult | None) -> FitResult:
        mu, nu = (None, None) if last is None else (last.mu, last.nu)
        self.seen = data
        self.last = fit(data, self.sc.inference, self.r_fit, mu=mu, nu=nu,
                        nu0=None if last is None else last.info.get("nu0"))
        return self.last

    def record(self, b: int, plan, roll: JointRollout, data, res: FitResult) -> dict:
        sc, world = self.sc, self.world
        plans, design = plan
        plans = design.get("executed", plans)
        self.pi2_hat = softmax_policy(world.F, res.mu, sc.inference.temperature)
        self.om = omega(world.F, res.nu, sc.inference.known_threshold)
        if world.floor.n ** 2 <= PER_BATCH_LIMIT:  # for the replay's per-batch overlays
            self.per_batch["pi_hat_batches"].append(self.pi2_hat.astype(np.float32))
            self.per_batch["omega_batches"].append(self.om.astype(np.float32))
        self.bonus = (make_bonus(world, res, sc)
                      if sc.loop.active and sc.loop.exploration == "bonus" else None)
        self.pi1 = design.get("exploit", plans[0][0])  # the exploit plan
        reached = _goal_reached(roll.states, roll.collision_step, sc.robot1.goal)
        task = task_record(self.oracle, world, plans, self.pi2_hat, sc.loop.length)
        return batch_record(
            b, world, self.pi2_hat, res, data, self.states.shape[0], int(reached.sum()),
            int((roll.collision_step >= 0).sum()),
            planner_iterations=design["planning"]["iterations"],
            bonus_max=float(self.bonus.max()) if self.bonus is not None else 0.0,
            explored=design["explored"], evpi=design.get("evpi"), probes=design.get("probes"),
            prior_width=_widths(res), **task)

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
        return fit(data, self.sc.inference, self.r_fit, progress=self.progress)

    def record(self, b: int, plan, roll: JointRollout, data, res: FitResult) -> dict:
        sc, world = self.sc, self.world
        plans, design = plan
        self.pi1 = plans[0][0]
        self.pi2_hat = softmax_policy(world.F, res.mu, sc.inference.temperature)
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
