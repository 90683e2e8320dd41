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

import time

import numpy as np

from proactive.inference.activity import omega, start_distribution
from proactive.inference.data import single_transitions
from proactive.inference.fit import fit
from proactive.inference.policy import softmax_policy
from proactive.planner.backend import shows
from proactive.planner.loops import RunOutput, _l1_path, batch_record, poses_extra, streams
from proactive.planner.world import SingleWorld, single_world, start_weights
from proactive.sim.rollout import sample_starts


def entropy(p: np.ndarray) -> float:
    """Shannon entropy of a distribution (n,), in nats (0 log 0 = 0)."""
    p = np.asarray(p, dtype=float)
    nz = p[p > 0]
    return float(-(nz * np.log(nz)).sum())


def active_starts(world: SingleWorld, nu: np.ndarray, threshold: float) -> np.ndarray:
    """Eq. 4.3 (with Eqs. 4.1-4.2): I0(s) proportional to sum_a Omega(s, a) over the start
    cells; uniform over them when every parameter is known (nu_w <= threshold)."""
    return start_distribution(omega(world.F, nu, threshold), world.start_cells)


def _loop(sc, batches: int, progress=None) -> RunOutput:
    """Algorithm 1 with ``batches`` batches (Algorithm 3 is the case batches = 2)."""
    world = single_world(sc, shows(progress))
    inf, loop = sc.inference, sc.loop
    kappa = inf.temperature
    fixed_start = not isinstance(sc.robot2.start, str)
    uniform = start_weights(world, sc.robot2.start)
    gens = streams(sc.seed, 2 * batches)
    if progress is not None:
        progress.total = batches
        progress.refresh()

    dist = uniform  # I0^(1): uniform (or the fixed start cell)
    states_parts, hidden_parts, records = [], [], []
    timings = {"rollout": 0.0, "inference": 0.0}
    mu = nu = None  # batch 1 starts from the prior
    res = None
    rolls: list[dict] = []
    for b in range(batches):
        r_roll, r_fit = gens[2 * b], gens[2 * b + 1]
        t0 = time.perf_counter()
        starts = sample_starts(dist, loop.trajectories, r_roll)
        roll = world.backend.rollout_single(world.pi2, starts, loop.length, r_roll)
        rolls.append(roll)
        states_parts.append(roll["states"])
        hidden_parts.append(roll["actions"])
        states = np.concatenate(states_parts)
        data = single_transitions(world.floor, world.F, states)
        timings["rollout"] += time.perf_counter() - t0

        t0 = time.perf_counter()
        res = fit(data, inf, r_fit, mu=mu, nu=nu)
        timings["inference"] += time.perf_counter() - t0
        mu, nu = res.mu, res.nu

        pi_hat = softmax_policy(world.F, res.mu, kappa)
        records.append(batch_record(b + 1, world, pi_hat, res, data, states.shape[0],
                                    start_entropy=entropy(dist)))
        # I0^(b+1): Eq. 4.3 on the new nu (active), else unchanged (uniform / fixed cell)
        if loop.active and not fixed_start:
            dist = active_starts(world, res.nu, inf.known_threshold)
        if progress is not None:
            progress.update(1)

    states = np.concatenate(states_parts)
    hidden = np.concatenate(hidden_parts)
    return RunOutput(world, states, hidden, records, res, pi_hat,
                     _l1_path(world, res, kappa), timings, poses_extra(world, rolls))


def run_single(sc, progress=None) -> RunOutput:
    """Algorithm 1: ``sc.loop.batches`` batches of ``sc.loop.trajectories`` trajectories,
    each fitted on all data so far, warm-started from the last batch; active starts
    (Eq. 4.3) when ``sc.loop.active``.

    ``progress`` (a tqdm bar) gets total = B and one update per batch.  The returned
    batches carry the batch-loop keys plus ``start_entropy`` (nats) of the start
    distribution that batch was drawn from; states/hidden_actions are all of D in
    order; fit/pi_hat/l1_path belong to the last batch's fit.
    """
    return _loop(sc, sc.loop.batches, progress)


def run_update(sc, progress=None) -> RunOutput:
    """Algorithm 3: shared batch 1 (uniform D^(0), rho^(1) from the prior), then one
    update of the same size from uniform (``sc.loop.active`` False) or Eq. 4.3 starts
    given rho^(1)'s nu (True), refitted on D^(0) + D^(1) from rho^(1).

    Always two batches (``sc.loop.batches`` is not used).  Two runs with the same seed
    and active True/False are the two arms of Alg. 3: identical batch 1, the same
    random numbers in batch 2.
    """
    return _loop(sc, 2, progress)
