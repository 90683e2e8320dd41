"""The loops around inference: one skeleton, :func:`run_loop` (per batch: plan -> roll out
-> fit on all data so far -> record), that every loop configures with its
:class:`LoopSteps` -- here ``batch`` (one data set, Ch. 2: ``proactive run`` and
``proactive infer``); Algorithms 1 and 3 in planner.single, Algorithm 4 and the Ch. 3
joint batch in planner.multi.  Each loop takes its world (planner.world) and the sections
of settings it reads (planner.settings), and a seed.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np

from proactive.inference.data import Transitions, single_transitions
from proactive.inference.fit import fit
from proactive.inference.metrics import error_fraction, l1, outcome_l1
from proactive.inference.policy import softmax_policy
from proactive.inference.result import FitResult
from proactive.planner.settings import InferenceSettings, LoopSettings
from proactive.planner.world import SingleWorld, start_weights
from proactive.sim.joint import JointRollout
from proactive.sim.rollout import SingleRollout, sample_starts

Rollout = SingleRollout | JointRollout
"""A batch's trajectories, of robot2 alone or of both robots."""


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


def poses_extra(world, rolls: list[Rollout]) -> dict:
    """``poses`` (D, frames, R, 3) and ``frame_rate`` of physics rollouts, for the
    trajectory file; nothing for the discrete backend."""
    if not rolls or rolls[0].poses is None:
        return {}
    return {"poses": np.concatenate([r.poses for r in rolls]),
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


class LoopSteps(Protocol):
    """What a loop configures; :func:`run_loop` calls these in this order for every batch
    b = 1, 2, ...  Each keeps what it needs between batches (its random streams, the last
    posterior)."""

    world: Any

    def plan(self, b: int) -> Any:
        """Batch b's plan: robot1's policies, or robot2's start distribution."""
        ...

    def roll(self, b: int, plan: Any) -> Rollout:
        """Batch b's trajectories (a backend's rollout dict)."""
        ...

    def data(self, rolls: list[Rollout]) -> Transitions:
        """The estimator's data from every batch's trajectories so far."""
        ...

    def fit(self, b: int, data: Transitions, last: FitResult | None) -> FitResult:
        """The posterior after batch b (``last``: after batch b - 1, None before)."""
        ...

    def record(self, b: int, plan: Any, roll: Rollout, data: Transitions,
               res: FitResult) -> dict:
        """Batch b's row of metrics (batch_record)."""
        ...

    def output(self, rolls: list[Rollout], records: list[dict],
               res: FitResult) -> RunOutput:
        """The run's output after the last batch."""
        ...


def run_loop(steps: LoopSteps, batches: int, progress=None,
             timings: dict[str, float] | None = None, started: float | None = None
             ) -> RunOutput:
    """Run ``batches`` batches of ``steps``; each stage's seconds add up in ``timings``
    (planning, rollout (with building the data), inference, evaluation; a loop may
    start it with its own, its setup's).  ``progress`` (a tqdm bar, or None) counts the
    batches.  timings["total"] runs from ``started`` (perf_counter; default now)."""
    t_start = time.perf_counter() if started is None else started
    timings = {"planning": 0.0, "rollout": 0.0, "inference": 0.0, "evaluation": 0.0,
               **(timings or {})}
    if progress is not None:
        progress.total = batches
        progress.refresh()
    rolls: list[Rollout] = []
    records: list[dict] = []
    res = None
    for b in range(1, batches + 1):
        t0 = time.perf_counter()
        plan = steps.plan(b)
        t1 = time.perf_counter()
        rolls.append(steps.roll(b, plan))
        data = steps.data(rolls)
        t2 = time.perf_counter()
        res = steps.fit(b, data, res)
        t3 = time.perf_counter()
        records.append(steps.record(b, plan, rolls[-1], data, res))
        t4 = time.perf_counter()
        for key, dt in zip(("planning", "rollout", "inference", "evaluation"),
                           (t1 - t0, t2 - t1, t3 - t2, t4 - t3), strict=True):
            timings[key] += dt
        if progress is not None:
            progress.update(1)
    out = steps.output(rolls, records, res)
    out.timings = {**timings, "total": time.perf_counter() - t_start}
    return out


class BatchSteps:
    """One data set of robot2 alone (rolled out on the backend from ``start``, robot2's
    start cell or "uniform", or given as ``states``), fitted once (Ch. 2); the fit reports
    its progress (a PGPE run's iterations)."""

    def __init__(self, world: SingleWorld, inference: InferenceSettings,
                 loop: LoopSettings | None, *, seed: int, start: int | str = "uniform",
                 states: np.ndarray | None = None, progress=None):
        self.world, self.inference, self.loop = world, inference, loop
        self.start, self.states, self.progress = start, states, progress
        if states is None:
            self.r_roll, self.r_fit = streams(seed, 2)
        else:
            (self.r_fit,) = streams(seed, 1)

    def plan(self, b: int) -> np.ndarray | None:
        if self.states is not None:
            return None
        return start_weights(self.world, self.start)

    def roll(self, b: int, plan: np.ndarray | None) -> Rollout:
        if plan is None:
            return SingleRollout(self.states, None)
        starts = sample_starts(plan, self.loop.trajectories, self.r_roll)
        return self.world.backend.rollout_single(self.world.pi2, starts, self.loop.length,
                                                 self.r_roll)

    def data(self, rolls: list[Rollout]) -> Transitions:
        return single_transitions(self.world.floor, self.world.F, rolls[-1].states)

    def fit(self, b: int, data: Transitions, last: FitResult | None) -> FitResult:
        return fit(data, self.inference, self.r_fit, progress=self.progress)

    def record(self, b: int, plan, roll: Rollout, data: Transitions,
               res: FitResult) -> dict:
        self.pi_hat = softmax_policy(self.world.F, res.mu, self.inference.temperature)
        return batch_record(1, self.world, self.pi_hat, res, data, roll.states.shape[0])

    def output(self, rolls: list[Rollout], records: list[dict],
               res: FitResult) -> RunOutput:
        roll = rolls[-1]
        out = RunOutput(self.world, roll.states, roll.actions, records, res,
                        self.pi_hat, _l1_path(self.world, res, self.inference.temperature))
        if self.states is None:
            out.extra.update(poses_extra(self.world, rolls))
        return out


def run_batch(world: SingleWorld, inference: InferenceSettings, loop: LoopSettings, *,
              seed: int, start: int | str = "uniform", progress=None,
              started: float | None = None) -> RunOutput:
    """Roll out one data set of robot2 on the world's backend (``loop.trajectories`` of
    ``loop.length`` steps from ``start``), infer, evaluate; ``started``: see run_loop."""
    return run_loop(BatchSteps(world, inference, loop, seed=seed, start=start,
                               progress=progress), 1, started=started)


def infer_batch(world: SingleWorld, states: np.ndarray, inference: InferenceSettings, *,
                seed: int, progress=None, started: float | None = None) -> RunOutput:
    """Fit robot2's policy to given trajectories (D, T+1) and evaluate against the truth."""
    return run_loop(BatchSteps(world, inference, None, seed=seed, states=np.asarray(states),
                               progress=progress), 1, started=started)
