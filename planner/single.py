"""Single-agent proactive inference (thesis §4.2): Algorithm 1 and Algorithm 3.

Algorithm 1 ("single agent mini-batch inference"), :func:`run_single`: for
b = 1..B, roll out ``loop.trajectories`` trajectories of ``loop.length`` steps of
robot2's true policy from the start distribution I0^(b) (Alg. 2), append them to
the data set D, fit on all of D warm-started from the previous batch's (mu, nu)
(the prior for b = 1; the PGPE step is Eq. 4.4 of the current D when
``inference.step = "auto"``), and, when ``loop.active``, set the next batch's
starts from Eq. 4.3 on the new nu (Eqs. 4.1-4.2 with ``inference.known_threshold``);
otherwise they stay uniform.  I0^(1) is always uniform.

Algorithm 3 ("single-update active vs passive"), :func:`run_update`: the same loop
with exactly two batches.  Batch 1 is the shared initial data set D^(0) (uniform
starts) and the shared initial inference rho^(1) from the prior; batch 2 is one more
data set of the same size from uniform starts (passive) or from Eq. 4.3 given
rho^(1)'s nu (active), appended to D and refitted warm-started from rho^(1).

Randomness.  Every generator comes from ``planner.loops.streams(seed, 2 B)``: batch b
rolls out with generator 2(b-1) and fits with generator 2(b-1)+1.  Children of a
SeedSequence depend only on their index, so batch 1 uses exactly the generators of
``run_batch`` (batch 1 of these loops *is* ``run_batch`` with ``loop.trajectories``
trajectories), and nothing random happens before the active/passive choice is
applied: both arms of one seed share batch 1 bit for bit.  Start cells are drawn by
inverse CDF with one uniform number per trajectory, and a rollout draws a fixed
number of uniforms per step, so the two arms also use the same random numbers in
later batches (common random numbers): they differ only through the start
distribution and what follows from it.  Each batch's fit has its own generator, so a
PGPE fit that takes more iterations in one arm shifts no other batch's stream.

Warm start.  ``inference.fit.fit(..., mu=, nu=)``: PGPE starts its search
distribution at the last (mu, nu); Laplace keeps the prior N(mu0, nu0^2) and adds the
last mu as a starting point of its MAP search (its nu is the posterior width).

Fixed starts.  When ``robot2.start`` is a cell, every trajectory starts there and
``loop.active`` has no effect (robot1 cannot move robot2's start); start_entropy is 0.
Starts otherwise range over ``world.start_cells`` (every cell but shelves; the
thesis's uniform I0 includes hazards).  Eq. 4.3 weighs a hazard by its features like
any other cell, so active starts may fall in one too; such a trajectory stays put and,
under the ``exact`` likelihood, carries no information.
"""

from __future__ import annotations

import numpy as np

from proactive.inference.activity import omega, start_distribution
from proactive.inference.data import Transitions, single_transitions
from proactive.inference.fit import fit
from proactive.inference.policy import softmax_policy
from proactive.inference.result import FitResult
from proactive.planner.loops import (
    RunOutput,
    _l1_path,
    batch_record,
    poses_extra,
    run_loop,
    streams,
)
from proactive.planner.settings import InferenceSettings, LoopSettings
from proactive.planner.world import SingleWorld, start_weights
from proactive.sim.rollout import SingleRollout, sample_starts


def entropy(p: np.ndarray) -> float:
    """Shannon entropy of a distribution (n,), in nats (0 log 0 = 0)."""
    p = np.asarray(p, dtype=float)
    nz = p[p > 0]
    return float(-(nz * np.log(nz)).sum())


def active_starts(world: SingleWorld, nu: np.ndarray, threshold: float) -> np.ndarray:
    """Eq. 4.3 (with Eqs. 4.1-4.2): I0(s) proportional to sum_a Omega(s, a) over the start
    cells; uniform over them when every parameter is known (nu_w <= threshold)."""
    return start_distribution(omega(world.F, nu, threshold), world.start_cells)


class SingleSteps:
    """Algorithm 1's batches: robot2 alone from the batch's start distribution (uniform or
    its fixed start cell ``start``; with active starts, Eq. 4.3 on the last posterior),
    fitted on every batch so far, warm-started from the last posterior."""

    def __init__(self, world: SingleWorld, inference: InferenceSettings, loop: LoopSettings,
                 *, seed: int, start: int | str, batches: int):
        self.world, self.inference, self.loop = world, inference, loop
        self.gens = streams(seed, 2 * batches)  # per batch: rollout, fit
        self.uniform = start_weights(world, start)
        self.fixed_start = not isinstance(start, str)
        self.last = None

    def plan(self, b: int) -> np.ndarray:
        """I0^(b): uniform (or the fixed start cell) for b = 1 or passive, else Eq. 4.3."""
        if b == 1 or not self.loop.active or self.fixed_start:
            return self.uniform
        return active_starts(self.world, self.last.nu, self.inference.known_threshold)

    def roll(self, b: int, plan: np.ndarray) -> SingleRollout:
        rng = self.gens[2 * (b - 1)]
        starts = sample_starts(plan, self.loop.trajectories, rng)
        return self.world.backend.rollout_single(self.world.pi2, starts, self.loop.length, rng)

    def data(self, rolls: list[SingleRollout]) -> Transitions:
        self.states = np.concatenate([r.states for r in rolls])
        return single_transitions(self.world.floor, self.world.F, self.states)

    def fit(self, b: int, data: Transitions, last: FitResult | None) -> FitResult:
        mu, nu = (None, None) if last is None else (last.mu, last.nu)
        self.last = fit(data, self.inference, self.gens[2 * (b - 1) + 1], mu=mu, nu=nu)
        return self.last

    def record(self, b: int, plan: np.ndarray, roll: SingleRollout, data: Transitions,
               res: FitResult) -> dict:
        self.pi_hat = softmax_policy(self.world.F, res.mu, self.inference.temperature)
        return batch_record(b, self.world, self.pi_hat, res, data, self.states.shape[0],
                            start_entropy=entropy(plan))

    def output(self, rolls: list[SingleRollout], records: list[dict],
               res: FitResult) -> RunOutput:
        return RunOutput(self.world, self.states, np.concatenate([r.actions for r in rolls]),
                         records, res, self.pi_hat,
                         _l1_path(self.world, res, self.inference.temperature),
                         extra=poses_extra(self.world, rolls))


def _loop(world: SingleWorld, inference: InferenceSettings, loop: LoopSettings, batches: int,
          *, seed: int, start: int | str, progress=None, started: float | None = None
          ) -> RunOutput:
    """Algorithm 1 with ``batches`` batches (Algorithm 3 is the case batches = 2)."""
    steps = SingleSteps(world, inference, loop, seed=seed, start=start, batches=batches)
    return run_loop(steps, batches, progress, started=started)


def run_single(world: SingleWorld, inference: InferenceSettings, loop: LoopSettings, *,
               seed: int, start: int | str = "uniform", progress=None,
               started: float | None = None) -> RunOutput:
    """Algorithm 1: ``loop.batches`` batches of ``loop.trajectories`` trajectories from
    robot2's ``start`` (a cell, or "uniform"), each fitted on all data so far,
    warm-started from the last batch; active starts (Eq. 4.3) when ``loop.active``.

    ``progress`` (a tqdm bar) gets total = B and one update per batch; ``started``: see
    run_loop.  The returned batches carry the batch-loop keys plus ``start_entropy``
    (nats) of the start distribution that batch was drawn from; states/hidden_actions
    are all of D in order; fit/pi_hat/l1_path belong to the last batch's fit.
    """
    return _loop(world, inference, loop, loop.batches, seed=seed, start=start,
                 progress=progress, started=started)


def run_update(world: SingleWorld, inference: InferenceSettings, loop: LoopSettings, *,
               seed: int, start: int | str = "uniform", progress=None,
               started: float | None = None) -> RunOutput:
    """Algorithm 3: shared batch 1 (uniform D^(0), rho^(1) from the prior), then one
    update of the same size from uniform (``loop.active`` False) or Eq. 4.3 starts
    given rho^(1)'s nu (True), refitted on D^(0) + D^(1) from rho^(1).

    Always two batches (``loop.batches`` is not used).  Two runs with the same seed
    and active True/False are the two arms of Alg. 3: identical batch 1, the same
    random numbers in batch 2.
    """
    return _loop(world, inference, loop, 2, seed=seed, start=start, progress=progress,
                 started=started)
