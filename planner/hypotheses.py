"""Robot1's plans evaluated under one hypothesis of robot2 (its outcome-slot policy q2,
(n*n, 5)): exact values by sparse solves, policy iteration to the hypothesis's own optimal
plan, goal reach within a trajectory's length, and simulated batches -- the arithmetic of
value of information (planner.voi).
"""

from __future__ import annotations

import numpy as np
from scipy.sparse.linalg import bicgstab, gmres, splu

from proactive.inference.policy import greedy_policy
from proactive.planner.em import switched_value
from proactive.planner.evaluation import reach_within
from proactive.sim.joint import JointKernel
from proactive.sim.rollout import SwitchingPolicy, sample_categorical

LU_MAX_STATES = 1025
"""Joint floors up to this many states (32 cells) solve voi's policy evaluations by sparse
LU in the natural order (the joint index keeps the system banded); larger ones by
BiCGSTAB, one sparse mat-vec an iteration.  The LU's fill grows with the band (robot1's
row stride times the floor's cells) and with slip (each robot1 action reaching three
cells): ``python bench/solves.py`` has LU 1.2-18x faster on the scenarios up to 1,025
states, and BiCGSTAB 11x faster on chaser's slippery 1,297, 1.5x on fire-doors' 6,562 and
160x on warehouse's slippery 10,001."""


LU_FALLBACK_STATES = 4000
"""Where BiCGSTAB breaks down (about one system in eight on a deterministic plan), floors up
to this many joint states fall back to the sparse LU (about 1 ms at 1,226 states), larger
ones to GMRES."""


def solve_system(M, b: np.ndarray, tol: float = 1e-12) -> np.ndarray:
    """x (S,) with M x = b, M = I - gamma P_pi (S, S) sparse: LU up to LU_MAX_STATES, else
    BiCGSTAB (the LU up to LU_FALLBACK_STATES where it breaks down, GMRES above, the LU
    where both fail) to a residual 2-norm of tol * max(1, |b|): |x - x*| <= that /
    (1 - gamma), M's inverse being at most 1 / (1 - gamma) in the max norm."""
    if M.shape[0] <= LU_MAX_STATES:
        return splu(M, permc_spec="NATURAL").solve(b)
    atol = tol * max(1.0, float(np.linalg.norm(b)))
    x, info = bicgstab(M, b, rtol=0.0, atol=atol, maxiter=2000)
    if info != 0 and M.shape[0] > LU_FALLBACK_STATES:
        x, info = gmres(M, b, rtol=0.0, atol=atol, restart=50, maxiter=200)
    if info != 0:
        return splu(M.tocsc()).solve(b)
    return x


def plan_value(jk: JointKernel, q2: np.ndarray, pi1: np.ndarray, R: np.ndarray,
               gamma: float) -> np.ndarray:
    """Exact value (S,) of robot1's pi1 (S, 5) when robot2 moves by q2 (n*n, 5)."""
    return solve_system(jk.system(q2, pi1, gamma), (pi1 * R).sum(axis=1))


def improve(jk: JointKernel, q2: np.ndarray, R: np.ndarray, gamma: float,
            start: np.ndarray, pi: np.ndarray, max_iterations: int = 30,
            V: np.ndarray | None = None) -> tuple[np.ndarray, float, float]:
    """Policy iteration from pi when robot2 moves by q2: (pi*, value of pi at start,
    value of pi* at start); V (S,): pi's exact value under q2 when known."""
    V = plan_value(jk, q2, pi, R, gamma) if V is None else V
    v0 = float(start @ V)
    for _ in range(max_iterations):
        Q = R + gamma * jk.expect(q2, V)
        new = greedy_policy(Q)
        gain = (Q * new).sum(axis=1) - (Q * pi).sum(axis=1)
        if gain.max() <= 1e-10 * max(1.0, float(np.abs(V).max())):
            break
        pi, V = new, plan_value(jk, q2, new, R, gamma)
    return pi, v0, float(start @ V)


def switching_value(jk: JointKernel, q2: np.ndarray, plan: SwitchingPolicy,
                    V_after: np.ndarray, R: np.ndarray, gamma: float) -> np.ndarray:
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


def simulated_logliks(world, pi1: np.ndarray | SwitchingPolicy, q2: np.ndarray,
                      reps: int, trajectories: int, length: int, rng: np.random.Generator
                      ) -> np.ndarray:
    """(K, reps, K, D): batches of ``trajectories`` simulated ``reps`` times with robot1 on
    pi1 (S, 5) or a SwitchingPolicy and robot2 moving by each hypothesis k of q2
    (K, n*n, 5) in turn; entry [k, r, k', d] is the log-likelihood under hypothesis k' of
    robot2's cells in trajectory d of repetition r under k (steps after a collision
    dropped): what robot1 would see, weighed by every hypothesis, all at once."""
    K = len(q2)
    n = world.floor.n
    C = n * n
    dest = world.joint.destinations
    slots1 = world.joint.floor1.outcome_slots
    logq = np.log(np.clip(q2, 1e-300, None))
    N = K * reps * trajectories
    h = np.repeat(np.arange(K), reps * trajectories)  # the true hypothesis of each one
    s = sample_categorical(np.broadcast_to(world.starts, (N, C)), rng)
    switch = isinstance(pi1, SwitchingPolicy)
    done = np.zeros(N, dtype=bool)
    ll = np.zeros((K, N))
    for _ in range(length):
        alive = np.flatnonzero(s < C)
        if len(alive) == 0:
            break
        sa = s[alive]
        if switch:
            rows = np.where(done[alive, None], pi1.after[sa], pi1.first[sa])
            done[alive] |= pi1.trigger[sa]
        else:
            rows = pi1[sa]
        a1 = sample_categorical(rows, rng)
        c1 = sample_categorical(slots1[sa // n, a1], rng)
        c2 = sample_categorical(q2[h[alive], sa], rng)
        ll[:, alive] += logq[:, sa, c2]
        s = s.copy()
        s[alive] = dest[sa, c1, c2]
    return ll.reshape(K, K, reps, trajectories).transpose(1, 2, 0, 3)


def optimal_plan(jk: JointKernel, q2: np.ndarray, R: np.ndarray, gamma: float,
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
    best, _, v_best = improve(jk, q2, R, gamma, start, new)
    return best, max(0.0, v_best - float(start @ V))


def look_states(world) -> np.ndarray:
    """(S,) bool: the joint states where robot1 stands next to robot2 (one move apart),
    where robot2's reaction to robot1 shows -- a probe's look (the collision sink: no)."""
    grid = world.floor.grid
    r, c = grid.to_rc(np.arange(grid.n))
    apart = np.abs(r[:, None] - r[None, :]) + np.abs(c[:, None] - c[None, :])
    return np.append((apart == 1).reshape(-1), False)
