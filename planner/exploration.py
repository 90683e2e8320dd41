"""How the active two-robot loop explores (``loop.exploration``), beyond the bonus rewards.

``thompson`` -- posterior sampling (PSRL, Osband, Russo & Van Roy 2013): each batch,
draw theta from the Laplace posterior N(mu, Sigma), plan against robot2's policy at that
theta, and execute the plan.  It explores exactly as much as the posterior is wide.

``voi`` -- value of information over posterior hypotheses.  Draw K hypotheses theta_k
from the posterior; for each, robot2's policy pi2_k, its joint model and its optimal
plan pi_k* (policy iteration from the exploit plan).  Then

* the gate: EVPI = mean_k [V_k(pi_k*) - V_k(pi_map)], the expected gain of knowing
  robot2 exactly, where V_k(pi) is the exact value of plan pi at robot1's start
  distribution if hypothesis k were true and pi_map is the optimal plan against the
  posterior's point estimate.  When B_left x EVPI <= ``tolerance`` x pi_map's value,
  nothing robot1 could still learn would pay: it executes the exploit plan (the passive
  arm's plan).  A point-mass posterior has EVPI = 0.
* the lookahead, otherwise: among the candidate plans {exploit, pi_1*, ..., pi_K*},
  let ``probes`` of the batch's trajectories follow the one with the largest

      (value of the batch)  +  B_left * EVSI_j,

  the batch's Bayes-expected task value (mean_k of the trajectories' V_k) plus the
  expected value of the sample information it collects, counted once for each batch
  left; the other trajectories follow the exploit plan, so a probe that fails costs one
  trajectory, not the batch.  EVSI_j
  simulates the batch under pi_j in each hypothesis k (the same trajectories and
  length as the loop), reweights the hypotheses by the likelihood of robot2's simulated
  moves (its cells only, as robot1 sees them), lets robot1 pick the best candidate under
  the reweighted hypotheses, and scores that pick under k:

      EVSI_j = mean_k V_k(pick(data_kj)) - max_i mean_k V_k(pi_i)  >= 0 (in expectation).

  A plan is therefore chosen for what it would teach only when that could change a later
  plan, and every candidate is a task plan (optimal for some plausible robot2), so
  exploration rides along the task instead of abandoning it.

With ``probes = "auto"`` (the default) the lookahead also weighs how many of the batch's
trajectories probe (1, 2, 4, ..., all, up to a cap that keeps ``loop.exploit_share`` of
them on the exploit plan; _sized_lookahead), and with ``give_up`` a probe follows its plan
only until its look (a step next to robot2), then the exploit plan (a SwitchingPolicy);
a ``"glance"`` (the default) takes the exploit plan's step at the look already, so robot1
sees robot2's reaction without betting on it (a probe that steps towards robot2 collides
where robot2 stays).  The batch's value counts what such a probe does; the picks after
the simulated data, and max_i in EVSI, are over the whole candidate plans, since those
(not a look) are what robot1 may follow in the batches after it.
With ``loop.replan = "probe"`` the loop (planner.multi.MultiSteps) runs an exploring
batch's probes one trajectory at a time; after each it refits robot2's policy on all it
has seen and calls voi_plan again for the trajectories left, so a look that shows robot2
ignoring robot1 ends the batch's probing, and one that shows it giving way changes the
exploit plan of the same batch.
With ``react`` < 1 (``inference.mobile_react``) the prior also allows a robot2 that
ignores robot1 (interaction weights exactly 0): that hypothesis joins the drawn ones with
its posterior probability (no_reaction_weight), and every mean over hypotheses above is
weighted.
With ``short`` (``loop.voi_looks``: robot1 has watched robot2 from next to it fewer times
than asked) a batch that would not probe sends one probe all the same, by the whole plan
behind the last probe it ran (looks_seen counts the looks): a gate shut by one misleading
look, or by prior widths refitted after it, opens again until the looks are in.

Candidate plans are value-iteration plans (the exploit plan is the scenario's planner's);
the posterior hypotheses, the simulations and the picks use their own random stream.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np
from scipy.sparse.linalg import bicgstab, gmres, splu
from scipy.special import expit

from proactive.inference.data import Transitions
from proactive.inference.likelihood import loglik_batch
from proactive.inference.policy import greedy_policy, softmax_policy
from proactive.planner.em import switched_value
from proactive.planner.evaluation import reach_within
from proactive.sim.joint import JointKernel
from proactive.sim.rollout import SwitchingPolicy, sample_categorical


def draw_thetas(mu: np.ndarray, cov: np.ndarray, count: int, rng: np.random.Generator
                ) -> np.ndarray:
    """``count`` draws (count, W) from N(mu, cov); a semi-definite cov (a direction the
    data pins exactly, or a point mass) is factored by its eigenvalues, negative rounding
    errors clipped to 0."""
    mu = np.asarray(mu, dtype=float)
    cov = 0.5 * (np.asarray(cov, dtype=float) + np.asarray(cov, dtype=float).T)
    try:
        L = np.linalg.cholesky(cov)
    except np.linalg.LinAlgError:
        lam, vec = np.linalg.eigh(cov)
        L = vec * np.sqrt(np.clip(lam, 0.0, None))
    return mu + rng.standard_normal((count, len(mu))) @ L.T


def draw_interactions(mu: np.ndarray, cov: np.ndarray, block: np.ndarray, count: int,
                      rng: np.random.Generator) -> np.ndarray:
    """``count`` hypotheses (count, W) that differ in the interaction weights ``block``
    (indices into theta) only; the other weights sit at their conditional mean given
    them, mu + cov[:, b] cov_bb^-1 (m - mu_b).

    The interaction weights m = mu_b + L z (L L^T = cov_bb; one weight per action, Stay
    first) take z on the sphere of radius sqrt(|b|) -- where draws from the posterior
    typically lie, so each hypothesis is as plausible as a draw -- first along structured
    directions: robot2 *avoids* robot1 (z all -1: the thesis's repulsive robot2), robot2
    *approaches* robot1 (all +1), and, for each move a, robot2 *gives way by a* (+1 for a,
    -1 for the rest: it takes that move when robot1 comes close, e.g. into a bay); then
    draws z ~ N(0, I) in antithetic pairs (z, -z)."""
    mu = np.asarray(mu, dtype=float)
    cov = np.asarray(cov, dtype=float)
    Cbb = 0.5 * (cov[np.ix_(block, block)] + cov[np.ix_(block, block)].T)
    nb = len(block)
    try:
        L = np.linalg.cholesky(Cbb)
    except np.linalg.LinAlgError:
        lam, vec = np.linalg.eigh(Cbb)
        L = vec * np.sqrt(np.clip(lam, 0.0, None))
    signs = [-np.ones(nb), np.ones(nb)]
    signs += [np.where(np.arange(nb) == a, 1.0, -1.0) for a in range(1, nb)]
    z = [s for s in signs][:count]
    while len(z) < count:
        d = rng.standard_normal(nb)
        z += [d, -d]
    m = mu[block] + np.array(z[:count]) @ L.T
    return _conditional(mu, cov, block, m)


PROPOSALS = 256
"""voi_posterior = "exact": proposals of the interaction weights per resampling."""


@dataclass(frozen=True)
class ExactPosterior:
    """What weighs voi's hypotheses by the exact posterior (loop.voi_posterior =
    "exact"): the data the fit saw, its likelihood kind, and the prior N(mu0, diag(nu0^2))
    (W,) each."""

    data: Transitions
    kind: str
    kappa: float
    mu0: np.ndarray
    nu0: np.ndarray


def _log_normal(x: np.ndarray, mean: np.ndarray, L: np.ndarray) -> np.ndarray:
    """log N(x; mean, L L^T) for rows x (m, d); L lower triangular with a positive
    diagonal."""
    z = np.linalg.solve(L, (x - mean).T).T
    return (-0.5 * np.sum(z * z, axis=1) - np.sum(np.log(np.diag(L)))
            - 0.5 * x.shape[1] * np.log(2 * np.pi))


def resampled_interactions(mu: np.ndarray, cov: np.ndarray, block: np.ndarray, count: int,
                           rng: np.random.Generator, post: ExactPosterior,
                           proposals: int = PROPOSALS) -> np.ndarray:
    """``count`` hypotheses (count, W) from the exact posterior of the interaction
    weights, by importance resampling.  ``proposals`` draws m of the weights ``block``,
    half from the Laplace posterior N(mu_b, cov_bb) and half from their prior (a
    defensive mixture: the prior bounds the weights where the Laplace tails are too
    thin, as a softmax's are after a few looks), the other weights at their conditional
    mean given m; each weighed by the exact posterior density there (likelihood x
    prior) over the mixture's density, then ``count`` of them drawn by systematic
    resampling (a hypothesis may repeat where the posterior is narrow)."""
    mu = np.asarray(mu, dtype=float)
    cov = np.asarray(cov, dtype=float)
    nb = len(block)
    Cbb = 0.5 * (cov[np.ix_(block, block)] + cov[np.ix_(block, block)].T)
    lam, vec = np.linalg.eigh(Cbb)
    Cbb = (vec * np.clip(lam, 1e-9, None)) @ vec.T
    L = np.linalg.cholesky(Cbb)
    P = np.diag(post.nu0[block])
    half = proposals // 2
    z = rng.standard_normal((proposals, nb))
    m = np.vstack([mu[block] + z[:half] @ L.T, post.mu0[block] + z[half:] @ P.T])
    logq = np.logaddexp(_log_normal(m, mu[block], L), _log_normal(m, post.mu0[block], P))
    thetas = _conditional(mu, cov, block, m)
    logp = (loglik_batch(post.data, thetas, post.kappa, post.kind)
            - 0.5 * np.sum(((thetas - post.mu0) / post.nu0) ** 2, axis=1))
    logw = logp - logq
    w = np.exp(logw - logw.max())
    c = np.cumsum(w / w.sum())
    idx = np.searchsorted(c, (rng.random() + np.arange(count)) / count)
    return thetas[np.minimum(idx, proposals - 1)]


def _conditional(mu: np.ndarray, cov: np.ndarray, block: np.ndarray, m: np.ndarray
                 ) -> np.ndarray:
    """theta (..., W) with the weights ``block`` at m (..., |b|) and the others at their
    conditional mean given them, mu + cov[:, b] cov_bb^-1 (m - mu_b)."""
    Cbb = 0.5 * (cov[np.ix_(block, block)] + cov[np.ix_(block, block)].T)
    gain = np.linalg.lstsq(Cbb, cov[block, :], rcond=None)[0]  # cov_bb^-1 cov_b. (|b|, W)
    return mu + (m - mu[block]) @ gain


def no_reaction(mu: np.ndarray, cov: np.ndarray, block: np.ndarray) -> np.ndarray:
    """theta (W,) of a robot2 that ignores robot1: the interaction weights 0, the others at
    their conditional mean given that."""
    return _conditional(np.asarray(mu, dtype=float), np.asarray(cov, dtype=float), block,
                        np.zeros(len(block)))


def no_reaction_weight(mu_b: np.ndarray, cov_bb: np.ndarray, mu0: float,
                       nu0: float | np.ndarray, react: float) -> float:
    """Posterior probability that robot2 ignores robot1 (interaction weights exactly 0),
    when the prior gives that 1 - react and N(mu0, diag(nu0^2)) to the weights otherwise
    (nu0 one width or one per weight), and the posterior under the Gaussian is N(mu_b,
    cov_bb): the Bayes factor of the nested model is the Savage-Dickey ratio of the
    posterior's to the prior's density at 0."""
    if react >= 1.0:
        return 0.0
    nb = len(mu_b)
    C = 0.5 * (cov_bb + cov_bb.T)
    sign, logdet = np.linalg.slogdet(C)
    if sign <= 0:  # a direction the data pins exactly: the density at 0 is 0 or infinite
        lam, vec = np.linalg.eigh(C)
        C = (vec * np.clip(lam, 1e-12, None)) @ vec.T
        logdet = float(np.sum(np.log(np.clip(lam, 1e-12, None))))
    post = -0.5 * float(mu_b @ np.linalg.solve(C, mu_b)) - 0.5 * (logdet + nb * np.log(2 * np.pi))
    nu2 = np.broadcast_to(np.asarray(nu0, dtype=float) ** 2, (nb,))
    prior = -0.5 * float(np.sum(mu0 ** 2 / nu2 + np.log(2 * np.pi * nu2)))
    log_odds = np.log1p(-react) - np.log(react) + post - prior
    return float(expit(log_odds))


def interaction_block(world) -> np.ndarray:
    """Indices of theta's mobile-kernel weights (kernel-major: the last kernel's five
    actions), the part of robot2's policy that depends on robot1's cell; empty without a
    mobile kernel."""
    F = world.F
    if getattr(F, "mobile", None) is None:
        return np.zeros(0, dtype=np.int64)
    K = F.shape[2]
    return np.arange((K - 1) * 5, K * 5)


def look_states(world) -> np.ndarray:
    """(S,) bool: the joint states where robot1 stands next to robot2 (one move apart),
    where robot2's reaction to robot1 shows -- a probe's look (the collision sink: no)."""
    grid = world.floor.grid
    r, c = grid.to_rc(np.arange(grid.n))
    apart = np.abs(r[:, None] - r[None, :]) + np.abs(c[:, None] - c[None, :])
    return np.append((apart == 1).reshape(-1), False)


def looks_seen(world, states: np.ndarray, hits: np.ndarray) -> int:
    """How many steps of the trajectories ``states`` (D, T+1, 2: cells of robot1, robot2)
    begin in a look state (robot2's next move shows its reaction to robot1), before any
    collision (hits (D,): the collision step, or -1)."""
    look = look_states(world)
    idx = states[:, :-1, 0] * world.floor.grid.n + states[:, :-1, 1]
    T = idx.shape[1]
    alive = np.arange(T)[None, :] < np.where(hits < 0, T, hits)[:, None]
    return int((look[idx] & alive).sum())


def thompson_policy(world, res, kappa: float, rng: np.random.Generator) -> np.ndarray:
    """robot2's policy (n*n, 5) at one posterior draw of theta."""
    theta = draw_thetas(res.mu, res.covariance, 1, rng)[0]
    return softmax_policy(world.F, theta, kappa)


LU_MAX_STATES = 1025
"""Joint floors up to this many states (32 cells) solve voi's policy evaluations by sparse
LU in the natural order (the joint index keeps the system banded); larger ones by
BiCGSTAB, one sparse mat-vec an iteration.  The LU's fill grows with the band (robot1's
row stride times the floor's cells) and with slip (each robot1 action reaching three
cells): ``python bench/solves.py`` has LU 1.2-18x faster on the scenarios up to 1,025
states, and BiCGSTAB 11x faster on chaser's slippery 1,297, 1.5x on fire-doors' 6,562 and
160x on warehouse's slippery 10,001."""


def solve_system(M, b: np.ndarray, tol: float = 1e-12) -> np.ndarray:
    """x (S,) with M x = b, M = I - gamma P_pi (S, S) sparse: LU up to LU_MAX_STATES, else
    BiCGSTAB (GMRES where it breaks down, LU where both fail) to a residual 2-norm of
    tol * max(1, |b|): |x - x*| <= that / (1 - gamma), M's inverse being at most
    1 / (1 - gamma) in the max norm."""
    if M.shape[0] <= LU_MAX_STATES:
        return splu(M, permc_spec="NATURAL").solve(b)
    atol = tol * max(1.0, float(np.linalg.norm(b)))
    x, info = bicgstab(M, b, rtol=0.0, atol=atol, maxiter=2000)
    if info != 0:
        x, info = gmres(M, b, rtol=0.0, atol=atol, restart=50, maxiter=200)
    if info != 0:
        return splu(M.tocsc(), permc_spec="NATURAL").solve(b)
    return x


def _value(jk: JointKernel, q2: np.ndarray, pi1: np.ndarray, R: np.ndarray, gamma: float
           ) -> np.ndarray:
    """Exact value (S,) of robot1's pi1 (S, 5) when robot2 moves by q2 (n*n, 5)."""
    return solve_system(jk.system(q2, pi1, gamma), (pi1 * R).sum(axis=1))


def _improve(jk: JointKernel, q2: np.ndarray, R: np.ndarray, gamma: float,
             start: np.ndarray, pi: np.ndarray, max_iterations: int = 30,
             V: np.ndarray | None = None) -> tuple[np.ndarray, float, float]:
    """Policy iteration from pi when robot2 moves by q2: (pi*, value of pi at start,
    value of pi* at start); V (S,): pi's exact value under q2 when known."""
    V = _value(jk, q2, pi, R, gamma) if V is None else V
    v0 = float(start @ V)
    for _ in range(max_iterations):
        Q = R + gamma * jk.expect(q2, V)
        new = greedy_policy(Q)
        gain = (Q * new).sum(axis=1) - (Q * pi).sum(axis=1)
        if gain.max() <= 1e-10 * max(1.0, float(np.abs(V).max())):
            break
        pi, V = new, _value(jk, q2, new, R, gamma)
    return pi, v0, float(start @ V)


def _switched(jk: JointKernel, q2: np.ndarray, plan: SwitchingPolicy, V_after: np.ndarray,
              R: np.ndarray, gamma: float) -> np.ndarray:
    """Exact value (S,) of a switching plan ((S, 5) members) when robot2 moves by q2, with
    V_after the value of its ``after`` plan under q2."""
    return switched_value(jk.matrix(q2, plan.first), (plan.first * R).sum(axis=1), V_after,
                          plan.trigger, gamma)


def goal_reach_under(jk: JointKernel, q2: np.ndarray, pi1: np.ndarray | SwitchingPolicy,
                     start: np.ndarray, goal: np.ndarray, length: int) -> float:
    """P(robot1 reaches its goal within ``length`` steps before any collision) under pi1
    (S, 5) or a SwitchingPolicy of two when robot2 moves by q2
    (planner.evaluation.reach_within); goal (S,) bool."""
    if not isinstance(pi1, SwitchingPolicy):
        return reach_within(jk.matrix(q2, pi1), start, goal, length)
    return reach_within(jk.matrix(q2, pi1.first), start, goal, length,
                        jk.matrix(q2, pi1.after), pi1.trigger)


def _simulate(world, dest: np.ndarray, pi1: np.ndarray | SwitchingPolicy, q2: np.ndarray,
              trajectories: int, length: int, rng: np.random.Generator
              ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """One batch on a hypothesis: robot2's observed (joint state, outcome slot) pairs and
    the trajectory each belongs to, as (steps,) arrays, steps after a collision dropped;
    pi1 (S, 5) or a SwitchingPolicy of two (S, 5) plans."""
    n = world.floor.n
    C = n * n
    slots1 = world.joint.floor1.outcome_slots
    s = sample_categorical(np.broadcast_to(world.starts, (trajectories, C)), rng)
    switch = isinstance(pi1, SwitchingPolicy)
    done = np.zeros(trajectories, dtype=bool)
    states, slots, trajs = [], [], []
    for _ in range(length):
        alive = s < C
        if not alive.any():
            break
        sa = s[alive]
        if switch:
            rows = np.where(done[alive, None], pi1.after[sa], pi1.first[sa])
            done[alive] |= pi1.trigger[sa]
        else:
            rows = pi1[sa]
        a1 = sample_categorical(rows, rng)
        c1 = sample_categorical(slots1[sa // n, a1], rng)
        c2 = sample_categorical(q2[sa], rng)
        states.append(sa)
        slots.append(c2)
        trajs.append(np.flatnonzero(alive))
        s = s.copy()
        s[alive] = dest[sa, c1, c2]
    if not states:
        empty = np.zeros(0, dtype=np.int64)
        return empty, empty, empty
    return np.concatenate(states), np.concatenate(slots), np.concatenate(trajs)


@dataclass
class VOIChoice:
    """What the value-of-information step decided for one batch.

    plans: [(pi1 (S, 5), trajectories)], the exploit plan first (left out when every
    trajectory probes), then the probe plan when the batch explores (``probes`` of its
    trajectories follow it)."""

    plans: list[tuple[np.ndarray, int]]
    explored: bool
    evpi: float
    chosen: int
    """Index of the probe candidate (0: none, the whole batch exploits)."""
    scores: list[float]
    seconds: float
    details: dict = field(default_factory=dict)
    """U (K, J): candidate j's value under hypothesis k; T (K, J): the value of the whole
    plan behind candidate j (U itself for plan probes; for a look or a glance the
    hypothesis's plan it looks by), what robot1 may follow once it knows; picks (J, K): the
    candidate robot1 picks after simulating batch j under hypothesis k; evsi (J,); with
    a goal floor, goal (J,): candidate j's goal reach averaged over the hypotheses, and
    goal_ran: the expected goals of the batch's trajectories already run; plan (S, 5):
    the whole plan behind the probe (None: no probe); forced: the probe is loop.voi_looks'
    (the lookahead would not have probed)."""


def _screen(jk: JointKernel, q2: np.ndarray, R: np.ndarray, gamma: float,
            start: np.ndarray, pi: np.ndarray, V: np.ndarray) -> tuple[np.ndarray, float]:
    """(pi_k*, gain at start) of hypothesis q2 over the plan pi with value V under q2: when
    one policy-improvement step changes nothing, pi is optimal for the hypothesis (gain 0)
    at the cost of one backup; otherwise policy iteration to the hypothesis's optimum (a
    detour that becomes a shortcut needs several steps: each improves the states before
    the last one's)."""
    Q = R + gamma * jk.expect(q2, V)
    new = greedy_policy(Q)
    if ((Q * new).sum(axis=1) - (Q * pi).sum(axis=1)).max() <= 1e-10 * max(1.0, np.abs(V).max()):
        return pi, 0.0
    best, _, v_best = _improve(jk, q2, R, gamma, start, new)
    return best, max(0.0, v_best - float(start @ V))


SIMULATIONS = 6
"""probes = "auto": simulated batches per hypothesis and plan in the lookahead
(loop.voi_simulations); a misleading look is a rare event, one batch per hypothesis
seldom shows it."""


def probe_sizes(trajectories: int) -> list[int]:
    """The numbers of probe trajectories ``probes = "auto"`` weighs: 1, 2, 4, ... and the
    whole batch."""
    sizes = [m for m in (2 ** i for i in range(trajectories.bit_length())) if m < trajectories]
    return sizes + [trajectories]


def _per_trajectory_loglik(logq: np.ndarray, sim: tuple, trajectories: int) -> np.ndarray:
    """(K, D): each simulated trajectory's log-likelihood of robot2's moves under every
    hypothesis."""
    s, c2, traj = sim
    K = logq.shape[0]
    out = np.zeros((K, trajectories))
    for k in range(K):
        out[k] = np.bincount(traj, weights=logq[k, s, c2], minlength=trajectories)
    return out


def _sized_lookahead(world, dest: np.ndarray, logq: np.ndarray, q2s: list, cands: list,
                     U: np.ndarray, base: float, trajectories: int, length: int,
                     batches_left: int, evpi: float, rng: np.random.Generator,
                     t0: float, weights: np.ndarray | None = None,
                     most: int | None = None, simulations: int = SIMULATIONS,
                     share: float = 1.0, T: np.ndarray | None = None,
                     allowed=None) -> VOIChoice:
    """The lookahead of ``probes = "auto"``: over every candidate j and every number m of
    probe trajectories (probe_sizes), the batch's value plus B_left x EVSI(j, m), with
    common random numbers -- per hypothesis ``simulations`` simulated exploit batches and as
    many probe batches per candidate, option (j, m) observing a probe batch's first m
    trajectories and its exploit batch's last D - m; sizes above ``most`` are left out, and
    so are the options (j, m) for which ``allowed(j, m)`` is false (the goal floor)."""
    D = trajectories
    T = U if T is None else T
    sizes = [m for m in probe_sizes(D) if most is None or m <= most]
    reps = range(simulations)
    exploit_ll = [[_per_trajectory_loglik(logq, _simulate(world, dest, cands[0], q2, D, length,
                                                          rng), D) for _ in reps] for q2 in q2s]
    options, scores, evsis = [(0, 0)], [], []

    def score(lls: list[list[np.ndarray]], j: int, m: int) -> None:
        picked = []
        for k, per_k in enumerate(lls):
            for ll in per_k:
                w = np.exp(ll - ll.max()) if weights is None else np.exp(ll - ll.max()) * weights
                picked.append(T[k, int(np.argmax((w / w.sum()) @ T))])
        if weights is None:
            evsi = float(np.mean(picked)) - base
            value = (m * U[:, j] + (D - m) * U[:, 0]).mean() / D
        else:
            evsi = float(weights @ np.reshape(picked, (len(lls), -1)).mean(axis=1)) - base
            value = weights @ (m * U[:, j] + (D - m) * U[:, 0]) / D
        scores.append(float(value) * share + batches_left * evsi)
        evsis.append(evsi)

    score([[e.sum(axis=1) for e in per_k] for per_k in exploit_ll], 0, 0)
    for j in range(1, len(cands)):
        probe_ll = [[_per_trajectory_loglik(logq, _simulate(world, dest, cands[j], q2, D,
                                                            length, rng), D) for _ in reps]
                    for q2 in q2s]
        for m in sizes:
            if allowed is not None and not allowed(j, m):
                continue
            options.append((j, m))
            score([[p[:, :m].sum(axis=1) + e[:, m:].sum(axis=1)
                    for p, e in zip(pk, ek, strict=True)]
                   for pk, ek in zip(probe_ll, exploit_ll, strict=True)], j, m)
    best = int(np.argmax(scores))
    j, m = options[best]
    plans = [(cands[0], D)] if j == 0 else [(cands[0], D - m), (cands[j], m)]
    plans = [(pi, c) for pi, c in plans if c > 0]
    return VOIChoice(plans, j != 0, evpi, j, scores, time.perf_counter() - t0,
                     {"U": U, "T": T, "options": options, "evsi": np.array(evsis),
                      "probes": m})


def voi_plan(world, res, pi_exploit: np.ndarray, pi2_hat: np.ndarray, r1, kappa: float,
             rng: np.random.Generator, *, hypotheses: int, batches_left: int,
             trajectories: int, length: int, tolerance: float, probes: int | str,
             give_up: bool | str = False, react: float = 1.0,
             prior: tuple[float, float] = (0.0, 1.0), most: int | None = None,
             exploit_value: np.ndarray | None = None,
             simulations: int = SIMULATIONS, batch: int | None = None,
             goal_floor: float = 0.0, ran: list | tuple = (),
             exact: ExactPosterior | None = None, widen: float = 1.0,
             short: bool = False, look: np.ndarray | None = None) -> VOIChoice:
    """The ``voi`` design's plan for one batch (see the module doc).

    pi_exploit (S, 5): the plan against the point estimate pi2_hat (n*n, 5) that the
    passive arm would execute; res: the last fit (mu, covariance); probes: how many of
    the batch's ``trajectories`` follow a probe plan when it explores (0: all of them;
    "auto": the value of information chooses, see _sized_lookahead);
    give_up: a probe follows its plan only until its look (a step next to robot2, see
    look_states), then the exploit plan (a SwitchingPolicy), and is valued so; "glance":
    the look's own step is the exploit plan's too;
    most: at most this many of the batch's trajectories probe (None: all may);
    exploit_value (S,): pi_exploit's exact value against pi2_hat when the planner has it
    (EM's; a stochastic plan's evaluation is the gate's dearest);
    simulations: probes = "auto"'s simulated batches per hypothesis and candidate;
    batch: the whole batch's trajectories when ``trajectories`` is what is left of it
    (loop.replan = "probe"): the lookahead weighs the trajectories' value as their share of
    a batch, as it weighs the information in batches;
    goal_floor > 0: a chance constraint on robot1's task -- an option may probe only if
    the batch's expected share of trajectories that reach robot1's goal within ``length``
    steps stays at goal_floor or above, by robot1's belief now: each of the batch's
    trajectories, those already run (``ran``, [(plan, trajectories)], with loop.replan =
    "probe") and those left, at its plan's goal reach averaged over the hypotheses
    (goal_reach_under; a plan's chance, as the batch's goal_probability is, not whether
    it happened to reach the goal), or, where the exploit plan alone keeps less, at
    least that much;
    exact: the hypotheses come from the exact posterior of the interaction weights
    given the fit's data and prior (resampled_interactions), not the Laplace one;
    short, look: robot1 has watched robot2 from next to it fewer times than
    loop.voi_looks asks, and ``look`` (S, 5) is the whole plan behind the last probe it
    ran (a hypothesis's optimal plan, VOIChoice.details["plan"]): where the gate is shut
    or the lookahead would not probe, one trajectory probes by that plan all the same (a
    probe of the same kind, with today's exploit plan after its look), if the goal floor
    allows it and the plan takes a step next to robot2 with probability 1/2 or more;
    widen >= 1: without ``exact``, the hypotheses come from the Laplace posterior with its
    covariance scaled by widen^2 (optimism: a wider region of robot2s is thought plausible);
    react < 1: the prior gives 1 - react to a robot2 that ignores robot1 (prior: the
    interaction weights' prior mean and width otherwise; the fit's own widths,
    res.info["nu0"], where it has them), and that hypothesis joins the
    K drawn ones with its posterior weight (no_reaction_weight), the drawn ones sharing
    the rest.
    """
    t0 = time.perf_counter()
    share = 1.0 if batch is None else trajectories / batch
    exploit = [(pi_exploit, trajectories)]
    block = interaction_block(world)
    most = trajectories if most is None else min(most, trajectories)
    if len(block) == 0 or batches_left <= 0 or most <= 0:  # nothing to provoke or to gain
        return VOIChoice(exploit, False, 0.0, 0, [], time.perf_counter() - t0)
    R, gamma = world.R, r1.gamma
    start = np.append(world.starts, 0.0)
    thetas = (draw_interactions(res.mu, widen ** 2 * np.asarray(res.covariance), block,
                                hypotheses, rng) if exact is None
              else resampled_interactions(res.mu, res.covariance, block, hypotheses, rng, exact))
    weights = None
    if react < 1.0:
        cov = np.asarray(res.covariance, dtype=float)
        nu0 = res.info.get("nu0")
        nu0 = prior[1] if nu0 is None else np.broadcast_to(nu0, res.mu.shape)[block]
        ws = no_reaction_weight(res.mu[block], cov[np.ix_(block, block)], prior[0], nu0,
                                react)
        thetas = np.vstack([thetas, no_reaction(res.mu, cov, block)])
        weights = np.append(np.full(hypotheses, (1.0 - ws) / hypotheses), ws)
    jk = world.joint.kernel
    q2s = [world.joint.robot2_slots(softmax_policy(world.F, th, kappa)) for th in thetas]
    goal, trigger = world.goal_states, look_states(world)

    def reach(p, to: np.ndarray = goal, steps: int = length) -> float:  # the mean over
        g = np.array([goal_reach_under(jk, q2, p, start, to, steps) for q2 in q2s])  # them
        return float(g.mean() if weights is None else weights @ g)

    def probe_by(p: np.ndarray) -> np.ndarray | SwitchingPolicy:  # a probe of the loop's kind
        if not give_up:
            return p
        if give_up == "glance":  # the look state's own step is the exploit plan's
            p = np.where(trigger[:, None], pi_exploit, p)
        return SwitchingPolicy(p, pi_exploit, trigger)

    def forced(choice: VOIChoice) -> VOIChoice:  # loop.voi_looks: look again all the same
        if not short or look is None or choice.explored:
            return choice
        if reach(look, trigger, length - 1) < 0.5:  # a plan that seldom stands next to
            return choice  # robot2 (one that waits for it to leave) is no look
        probe = probe_by(look)
        if goal_floor > 0:
            g0 = reach(pi_exploit)
            done = sum(c * reach(p) for p, c in ran)
            total = trajectories + sum(c for _, c in ran)
            keep = (done + reach(probe) + (trajectories - 1) * g0) / total
            if keep < min(goal_floor, (done + trajectories * g0) / total) - 1e-12:
                return choice
        plans = [(pi, c) for pi, c in [(pi_exploit, trajectories - 1), (probe, 1)] if c > 0]
        return VOIChoice(plans, True, choice.evpi, choice.chosen, choice.scores,
                         time.perf_counter() - t0,
                         dict(choice.details, forced=True, plan=look, probes=1))

    # the optimal plan against the point estimate: the gate measures information, not
    # the exploit planner's own gap to optimality
    pi_map, _, v_map0 = _improve(jk, world.joint.robot2_slots(pi2_hat), R, gamma, start,
                                 pi_exploit, V=exploit_value)
    tol = tolerance * max(v_map0, 1e-12)
    gains, best_plans = [], []
    for q2 in q2s:
        pi_k, g = _screen(jk, q2, R, gamma, start, pi_map, _value(jk, q2, pi_map, R, gamma))
        gains.append(g)
        best_plans.append(pi_k)
    evpi = float(np.mean(gains)) if weights is None else float(weights @ gains)
    if batches_left * evpi <= tol:  # all a probe could ever gain, over the batches left
        return forced(VOIChoice(exploit, False, evpi, 0, [], time.perf_counter() - t0))

    # candidates: the exploit plan and every hypothesis's plan that gains over pi_map
    cands = [pi_exploit] + [p for p, g in zip(best_plans, gains, strict=True) if g > tol]
    task = cands  # what robot1 may follow in later batches: the whole plans
    if give_up:
        cands = [pi_exploit] + [probe_by(p) for p in cands[1:]]
        U, T = [], []
        for q2 in q2s:
            V0 = _value(jk, q2, pi_exploit, R, gamma)
            U.append([float(start @ V0)] + [float(start @ _switched(jk, q2, p, V0, R, gamma))
                                            for p in cands[1:]])
            T.append([U[-1][0]] + [float(start @ _value(jk, q2, p, R, gamma)) for p in task[1:]])
        U, T = np.array(U), np.array(T)  # (K, J)
    else:
        U = np.array([[float(start @ _value(jk, q2, p, R, gamma)) for p in cands]
                      for q2 in q2s])  # (K, J)
        T = U
    base = T.mean(axis=0).max() if weights is None else (weights @ T).max()
    allowed = None
    if goal_floor > 0:
        G = [reach(p) for p in cands]
        done = sum(c * reach(p) for p, c in ran)
        total = trajectories + sum(c for _, c in ran)

        def expected(j: int, m: int) -> float:
            return (done + m * G[j] + (trajectories - m) * G[0]) / total

        # a probe that keeps more of the goals than the exploit plan is never refused
        floor = min(goal_floor, expected(0, 0)) - 1e-12

        def allowed(j: int, m: int) -> bool:
            return expected(j, m) >= floor
    dest = world.joint.destinations
    logq = np.log(np.clip(np.stack(q2s), 1e-300, None))  # (K, n*n, 5)
    if probes == "auto":
        choice = _sized_lookahead(world, dest, logq, q2s, cands, U, base, trajectories,
                                  length, batches_left, evpi, rng, t0, weights, most,
                                  simulations, share, T, allowed)
        choice.details.update(plan=task[choice.chosen] if choice.chosen else None)
        if goal_floor > 0:
            choice.details.update(goal=np.array(G), goal_ran=done)
        return forced(choice)
    m = min(trajectories if probes <= 0 else probes, most)
    scores, picks, evsis = [], [], []
    for j, p in enumerate(cands):
        picked, chose = [], []
        for k, q2 in enumerate(q2s):
            batch = [(p, m), (pi_exploit, trajectories - m)] if j else exploit
            steps = [_simulate(world, dest, pi, q2, count, length, rng)
                     for pi, count in batch if count > 0]
            s = np.concatenate([x[0] for x in steps])
            c2 = np.concatenate([x[1] for x in steps])
            ll = logq[:, s, c2].sum(axis=1)  # (K,) log-likelihood under every hypothesis
            w = np.exp(ll - ll.max()) if weights is None else np.exp(ll - ll.max()) * weights
            w /= w.sum()
            chose.append(int(np.argmax(w @ T)))
            picked.append(T[k, chose[-1]])
        if weights is None:
            evsi = float(np.mean(picked)) - base
            value = (m * U[:, j] + (trajectories - m) * U[:, 0]).mean() / trajectories if j \
                else U[:, 0].mean()
        else:
            evsi = float(weights @ picked) - base
            value = weights @ (m * U[:, j] + (trajectories - m) * U[:, 0]) / trajectories
        ok = j == 0 or allowed is None or allowed(j, m)
        scores.append(float(value) * share + batches_left * evsi if ok else -np.inf)
        picks.append(chose)
        evsis.append(evsi)
    j = int(np.argmax(scores))
    plans = exploit if j == 0 else [(pi_exploit, trajectories - m), (cands[j], m)]
    plans = [(pi, c) for pi, c in plans if c > 0]
    details = {"U": U, "T": T, "picks": np.array(picks), "evsi": np.array(evsis),
               "plan": task[j] if j else None}
    if goal_floor > 0:
        details.update(goal=np.array(G), goal_ran=done)
    return forced(VOIChoice(plans, j != 0, evpi, j, scores, time.perf_counter() - t0,
                            details))
