"""The loops around inference.  Here: ``batch`` (one data set, Ch. 2), used by
``proactive run`` and ``proactive infer``; the active loops (Alg. 1, 3, 4) build on
the same pieces.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from proactive.inference.data import single_transitions
from proactive.inference.fit import fit
from proactive.inference.metrics import error_fraction, l1, outcome_l1
from proactive.inference.policy import softmax_policy
from proactive.inference.result import FitResult
from proactive.planner.backend import shows
from proactive.planner.world import SingleWorld, single_world, start_weights
from proactive.sim.rollout import sample_starts


@dataclass
class RunOutput:
    """What a loop produced, ready for the run folder.

    states: (D, T+1) robot2 cells; hidden_actions: (D, T) robot2's actions (never
    shown to the estimator; kept for analysis) or None for given data; batches: one
    dict per batch; fit: the last FitResult; pi_hat: (n, 5); l1_path: (N,) L1 of the
    last fit's iterates; timings in seconds.
    """

    world: SingleWorld
    states: np.ndarray
    hidden_actions: np.ndarray | None
    batches: list[dict]
    fit: FitResult
    pi_hat: np.ndarray
    l1_path: np.ndarray
    timings: dict = field(default_factory=dict)
    extra: dict = field(default_factory=dict)


def poses_extra(world, rolls: list[dict]) -> dict:
    """``poses`` (D, frames, R, 3) and ``frame_rate`` of physics rollouts, for the
    trajectory file; nothing for the discrete backend."""
    if not rolls or "poses" not in rolls[0]:
        return {}
    return {"poses": np.concatenate([r["poses"] for r in rolls]),
            "frame_rate": np.array(world.backend.frame_rate)}


def streams(seed: int, count: int) -> list[np.random.Generator]:
    """Independent generators derived from one seed (SeedSequence.spawn)."""
    return [np.random.default_rng(s) for s in np.random.SeedSequence(seed).spawn(count)]


def score(world, pi_hat: np.ndarray) -> dict:
    """The inference metrics of pi_hat against the world's hidden policy.

    ``l1``/``error_fraction`` compare action probabilities (the thesis's metric,
    Eq. 3.6, with absolute values); ``outcome_error_fraction`` compares the predicted
    distributions of robot2's next cell, which is all the data can reveal.
    """
    slots = world.slots2
    m = world.scored
    return {"l1": l1(world.pi2, pi_hat, m),
            "error_fraction": error_fraction(world.pi2, pi_hat, m),
            "outcome_error_fraction": outcome_l1(world.pi2, pi_hat, slots, m) / (2.0 * m.sum())}


def batch_record(b: int, world, pi_hat: np.ndarray, res: FitResult, data, trajectories: int,
                 goal_reached: int | None = None, collisions: int | None = None,
                 **extra) -> dict:
    """One batch's row of metrics.csv / summary.json ``batches``: its scores, robot1's
    task counts (None for a single robot), the data size and the fit's outcome."""
    return {"batch": b, **score(world, pi_hat), "goal_reached": goal_reached,
            "collisions": collisions, "trajectories": int(trajectories), "steps": data.n_steps,
            "iterations": res.iterations, "converged": res.converged, "loglik": res.loglik,
            "inference_seconds": res.seconds, **extra}


def _l1_path(world, fit_result: FitResult, kappa: float) -> np.ndarray:
    return np.array([l1(world.pi2, softmax_policy(world.F, th, kappa), world.scored)
                     for th in fit_result.path["mu"]])


def _evaluate(world: SingleWorld, states: np.ndarray, hidden, sc, rng, progress,
              timings: dict) -> RunOutput:
    data = single_transitions(world.floor, world.F, states)
    t0 = time.perf_counter()
    res = fit(data, sc.inference, rng, progress=progress)
    timings["inference"] = timings.get("inference", 0.0) + time.perf_counter() - t0
    kappa = sc.inference.temperature
    pi_hat = softmax_policy(world.F, res.mu, kappa)
    batch = batch_record(1, world, pi_hat, res, data, states.shape[0])
    return RunOutput(world, states, hidden, [batch], res, pi_hat, _l1_path(world, res, kappa),
                     timings)


def run_batch(sc, progress=None) -> RunOutput:
    """Roll out one data set of robot2 on the scenario's backend, infer, evaluate."""
    t0 = time.perf_counter()
    world = single_world(sc, shows(progress))
    r_roll, r_fit = streams(sc.seed, 2)
    starts = sample_starts(start_weights(world, sc.robot2.start), sc.loop.trajectories, r_roll)
    roll = world.backend.rollout_single(world.pi2, starts, sc.loop.length, r_roll)
    timings = {"rollout": time.perf_counter() - t0}
    out = _evaluate(world, roll["states"], roll["actions"], sc, r_fit, progress, timings)
    out.extra.update(poses_extra(world, [roll]))
    return out


def infer_batch(sc, states: np.ndarray, progress=None) -> RunOutput:
    """Fit robot2's policy to given trajectories (D, T+1) and evaluate against the truth."""
    world = single_world(sc, shows(progress))
    (r_fit,) = streams(sc.seed, 1)
    return _evaluate(world, states, None, sc, r_fit, progress, {})
