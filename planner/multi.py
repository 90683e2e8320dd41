"""Two robots: robot1 plans against its estimate of robot2 (Algorithm 4), and the
two-robot ``batch`` data set of Ch. 3 (robot1 on its plan against the true pi2).
"""

from __future__ import annotations

import time

import numpy as np

from proactive.inference.activity import omega
from proactive.inference.bonus import (
    information_gain,
    outcome_scores,
    policy_jacobian_gram,
    variance_reduction,
)
from proactive.inference.data import joint_transitions
from proactive.inference.fit import fit, prior_widths
from proactive.inference.policy import softmax_policy
from proactive.inference.result import FitResult
from proactive.planner.backend import shows
from proactive.planner.em import em_plan
from proactive.planner.evaluation import TaskOracle, decision_error, task_oracle
from proactive.planner.exploration import thompson_policy, voi_plan
from proactive.planner.loops import RunOutput, _l1_path, batch_record, poses_extra, streams
from proactive.planner.vi import sparse_value_iteration
from proactive.planner.world import MultiWorld, multi_world
from proactive.sim.rollout import sample_starts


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


PER_BATCH_LIMIT = 10_000
"""Joint floors up to this many states keep each batch's pi2_hat and Omega (float32)."""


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
    return FitResult(mu=np.full(W, float(inf.mu0)), nu=nu, loglik=0.0, iterations=0,
                     converged=True, estimator="prior", likelihood=inf.likelihood,
                     cov=np.diag(nu**2))


def choose_plan(world: MultiWorld, sc, b: int, pi2_hat: np.ndarray, res: FitResult | None,
                bonus: np.ndarray | None, rng: np.random.Generator
                ) -> tuple[list[tuple[np.ndarray, int]], dict]:
    """Batch b's plans [(pi1 (S, 5), trajectories)] by the arm's design (one plan for the
    whole batch, or the exploit plan and a probe plan), and what the design recorded.

    Passive, or active with loop.exploration = "bonus": the plan against pi2_hat with the
    reward bonus (None for passive).  "thompson": the plan against robot2's policy at a
    posterior draw.  "voi": the exploit plan, or a probe plan worth its information for
    loop.probes of the trajectories (planner.exploration).  ``res`` is the last fit (None
    before any data: the prior).
    """
    loop, kappa = sc.loop, sc.inference.temperature
    design = loop.exploration if loop.active else "passive"
    D = loop.trajectories
    if design in ("passive", "bonus"):
        pi1, _, info = plan(world, pi2_hat, sc.robot1, bonus)
        return [(pi1, D)], {"planning": info, "explored": design == "bonus"}
    post = res if res is not None else prior_result(world, sc.inference)
    if design == "thompson":
        pi1, _, info = plan(world, thompson_policy(world, post, kappa, rng), sc.robot1)
        return [(pi1, D)], {"planning": info, "explored": True}
    pi0, _, info = plan(world, pi2_hat, sc.robot1)
    choice = voi_plan(world, post, pi0, pi2_hat, sc.robot1, kappa, rng,
                      hypotheses=loop.hypotheses, batches_left=loop.batches - b,
                      trajectories=D, length=loop.length, tolerance=loop.voi_tolerance,
                      probes=loop.probes)
    info = dict(info, seconds=info["seconds"] + choice.seconds)
    return choice.plans, {"planning": info, "explored": choice.explored, "evpi": choice.evpi}


def batch_policy(plans: list[tuple[np.ndarray, int]]) -> np.ndarray:
    """The policy to roll out: the one plan (S, 5), or one per trajectory (D, S, 5)."""
    if len(plans) == 1:
        return plans[0][0]
    return np.concatenate([np.broadcast_to(pi, (count,) + pi.shape) for pi, count in plans])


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
                pi2_hat: np.ndarray) -> dict:
    """A batch's task metrics: ``value`` of the executed plans on the true model (their
    mean over the batch's trajectories), ``oracle_value``, ``regret`` and the
    ``decision_error`` of pi2_hat."""
    count = sum(c for _, c in plans)
    value = sum(c * oracle.value_of(pi) for pi, c in plans) / count
    return {"value": value, "oracle_value": oracle.value, "regret": oracle.value - value,
            "decision_error": decision_error(oracle, world.pi2, pi2_hat, world.scored)}


def _goal_reached(states: np.ndarray, collision_step: np.ndarray, goal: int) -> np.ndarray:
    """(D,) robot1 stood on its goal at some step before any collision."""
    T1 = states.shape[1]
    alive = np.arange(T1)[None, :] <= np.where(collision_step < 0, T1, collision_step)[:, None]
    return ((states[:, :, 0] == goal) & alive).any(axis=1)


def run_multi(sc, progress=None) -> RunOutput:
    """Algorithm 4: per batch plan pi1 (EM or VI) against pi2_hat with reward R (+ the
    Eq. 4.5 bonus when active), roll out with the true pi2, refit on all data warm-
    started from the last posterior (step by Eq. 4.4 when "auto")."""
    t_start = time.perf_counter()
    world = multi_world(sc, shows(progress))
    oracle = task_oracle(world, sc.robot1)
    r_roll, r_fit, r_explore = streams(sc.seed, 3)  # the first two as in every loop
    n2 = world.floor.n ** 2
    kappa = sc.inference.temperature
    pi2_hat = np.full((n2, 5), 0.2)
    bonus = None
    mu = nu = None
    res = None
    chunks: list[dict] = []
    batches = []
    per_batch: dict[str, list[np.ndarray]] = {"pi_hat_batches": [], "omega_batches": []}
    timings = {"planning": 0.0, "rollout": 0.0, "inference": 0.0,
               "oracle": time.perf_counter() - t_start, "evaluation": 0.0}
    if progress is not None:
        progress.total = sc.loop.batches
    for b in range(1, sc.loop.batches + 1):
        plans, design = choose_plan(world, sc, b, pi2_hat, res, bonus, r_explore)
        pi1 = plans[0][0]  # the exploit plan (the batch's only plan unless it probes)
        pinfo = design["planning"]
        timings["planning"] += pinfo["seconds"]
        t0 = time.perf_counter()
        roll = world.backend.rollout_joint(batch_policy(plans), world.pi2,
                                           _starts(world, sc.loop.trajectories, r_roll),
                                           sc.loop.length, r_roll)
        chunks.append(roll)
        timings["rollout"] += time.perf_counter() - t0
        states = np.concatenate([c["states"] for c in chunks])
        hits = np.concatenate([c["collision_step"] for c in chunks])
        data = joint_transitions(world.floor, world.F, states, hits)
        res = fit(data, sc.inference, r_fit, mu=mu, nu=nu,
                  nu0=None if res is None else res.info.get("nu0"))
        timings["inference"] += res.seconds
        mu, nu = res.mu, res.nu
        pi2_hat = softmax_policy(world.F, mu, kappa)
        om = omega(world.F, nu, sc.inference.known_threshold)
        if n2 <= PER_BATCH_LIMIT:  # for the replay's per-batch overlays
            per_batch["pi_hat_batches"].append(pi2_hat.astype(np.float32))
            per_batch["omega_batches"].append(om.astype(np.float32))
        bonus = (make_bonus(world, res, sc) if sc.loop.active and sc.loop.exploration == "bonus"
                 else None)
        reached = _goal_reached(roll["states"], roll["collision_step"], sc.robot1.goal)
        t0 = time.perf_counter()
        task = task_record(oracle, world, plans, pi2_hat)
        timings["evaluation"] += time.perf_counter() - t0
        batches.append(batch_record(
            b, world, pi2_hat, res, data, states.shape[0], int(reached.sum()),
            int((roll["collision_step"] >= 0).sum()), planner_iterations=pinfo["iterations"],
            bonus_max=float(bonus.max()) if bonus is not None else 0.0,
            explored=design["explored"], evpi=design.get("evpi"),
            prior_width=_widths(res), **task))
        if progress is not None:
            progress.update(1)
    timings["total"] = time.perf_counter() - t_start
    out = RunOutput(world, states, np.concatenate([c["actions2"] for c in chunks]), batches, res,
                    pi2_hat, _l1_path(world, res, kappa), timings)
    out.extra = {"actions1": np.concatenate([c["actions1"] for c in chunks]),
                 "collision_step": hits, "pi1": pi1, "omega": om, **poses_extra(world, chunks),
                 **{k: np.stack(v) for k, v in per_batch.items() if v}}
    return out


def run_joint_batch(sc, progress=None) -> RunOutput:
    """Ch. 3 (§3.4): one data set with robot1 on its plan against the true pi2, then infer."""
    t_start = time.perf_counter()
    world = multi_world(sc, shows(progress))
    r_roll, r_fit = streams(sc.seed, 2)
    pi1, _, pinfo = plan(world, world.pi2, sc.robot1)
    t0 = time.perf_counter()
    roll = world.backend.rollout_joint(pi1, world.pi2,
                                       _starts(world, sc.loop.trajectories, r_roll),
                                       sc.loop.length, r_roll)
    t_roll = time.perf_counter() - t0
    data = joint_transitions(world.floor, world.F, roll["states"], roll["collision_step"])
    res = fit(data, sc.inference, r_fit, progress=progress)
    kappa = sc.inference.temperature
    pi2_hat = softmax_policy(world.F, res.mu, kappa)
    reached = _goal_reached(roll["states"], roll["collision_step"], sc.robot1.goal)
    task = task_record(task_oracle(world, sc.robot1), world, [(pi1, 1)], pi2_hat)
    batch = batch_record(1, world, pi2_hat, res, data, sc.loop.trajectories, int(reached.sum()),
                         int((roll["collision_step"] >= 0).sum()),
                         planner_iterations=pinfo["iterations"], bonus_max=0.0, **task)
    timings = {"planning": pinfo["seconds"], "rollout": t_roll, "inference": res.seconds,
               "total": time.perf_counter() - t_start}
    out = RunOutput(world, roll["states"], roll["actions2"], [batch], res, pi2_hat,
                    _l1_path(world, res, kappa), timings)
    out.extra = {"actions1": roll["actions1"], "collision_step": roll["collision_step"],
                 "pi1": pi1, **poses_extra(world, [roll])}
    return out
