"""Robot1's plans evaluated under one hypothesis of robot2 (its outcome-slot policy q2,
(n*n, 5)): exact values by sparse solves, policy iteration to the hypothesis's own optimal
plan, goal reach within a trajectory's length, and simulated batches -- the arithmetic of
value of information (planner.voi).
"""

from __future__ import annotations

import numpy as np
from scipy.sparse import csr_matrix, diags
from scipy.sparse.csgraph import breadth_first_order
from scipy.sparse.linalg import gmres, splu

from proactive.inference.policy import greedy_policy
from proactive.planner.em import switched_value
from proactive.planner.evaluation import reach_within
from proactive.planner.krylov import bicgstab
from proactive.planner.policy_iteration import STEPS, live_policy_iteration
from proactive.sim.joint import JointKernel
from proactive.sim.rollout import SwitchingPolicy, sample_categorical, sample_starts

LU_MAX_STATES = 1025
"""Joint floors up to this many states (32 cells) solve voi's policy evaluations by sparse
LU in the natural order (the joint index keeps the system banded); larger ones by
BiCGSTAB (planner.krylov), on the live states only, one sparse mat-vec a half-step.  The
LU's fill grows with the band (robot1's row stride times the floor's cells) and with slip
(each robot1 action reaching three cells): ``python bench/solves.py`` has LU 2.3-4.4x
faster on the scenarios of 730-1,025 states (even on ch4-multi's 626), and BiCGSTAB 16x
faster on chaser's slippery 1,297, 2.4x on fire-doors' 6,562 and 73x on warehouse's
slippery 10,001."""


SOLVE_TOL = 1e-12
"""An iterative solve's residual 2-norm, relative to max(1, |b|) (solve_system)."""


def solve_system(M, b: np.ndarray, tol: float = SOLVE_TOL, x0: np.ndarray | None = None,
                 atol: float | None = None, lu_max: int | None = None) -> np.ndarray:
    """x (S,) with M x = b, M = I - gamma P_pi (S, S) sparse: LU up to ``lu_max`` states
    (LU_MAX_STATES where None), else BiCGSTAB from x0 (planner.krylov; GMRES where it
    fails, the LU where both do) to a residual 2-norm of ``atol``, by default tol *
    max(1, |b|): |x - x*| <= that / (1 - gamma), M's inverse being at most 1 / (1 - gamma)
    in the max norm."""
    if M.shape[0] <= (LU_MAX_STATES if lu_max is None else lu_max):
        return splu(M.tocsc(), permc_spec="NATURAL").solve(b)
    if atol is None:
        atol = tol * max(1.0, float(np.linalg.norm(b)))
    x, done = bicgstab(M, b, atol, x0)
    if not done:
        x, info = gmres(M, b, x0=x, rtol=0.0, atol=atol, restart=50, maxiter=200)
        if info != 0:
            return splu(M.tocsc()).solve(b)
    return x


def plan_value(jk: JointKernel, q2: np.ndarray, pi1: np.ndarray, R: np.ndarray,
               gamma: float, x0: np.ndarray | None = None) -> np.ndarray:
    """Exact value (S,) of robot1's pi1 (S, 5) when robot2 moves by q2 (n*n, 5); x0 (S,):
    where an iterative solve starts (a nearby plan's value).  Above LU_MAX_STATES only
    the live states are solved (JointKernel.live_system; the rest have value 0)."""
    r = (pi1 * R).sum(axis=1)
    if jk.S <= LU_MAX_STATES or _off_live(jk, r):
        return solve_system(jk.system(q2, pi1, gamma), r, x0=x0)
    live = jk.live
    V = np.zeros(jk.S)
    V[live] = solve_system(jk.live_system(q2, pi1, gamma), r[live], x0=_on(x0, live))
    return V


def _off_live(jk: JointKernel, r: np.ndarray) -> bool:
    """Whether the reward r (S,) has mass off the live states (then the whole system)."""
    return bool(np.any(r[jk.dead]))


def _on(x: np.ndarray | None, idx: np.ndarray) -> np.ndarray | None:
    """x's entries at idx (None stays None)."""
    return None if x is None else x[idx]


def improve(jk: JointKernel, q2: np.ndarray, R: np.ndarray, gamma: float,
            start: np.ndarray, pi: np.ndarray, V: np.ndarray | None = None,
            x0: np.ndarray | None = None) -> tuple[np.ndarray, float, float, np.ndarray]:
    """Policy iteration from pi when robot2 moves by q2: (pi*, value of pi at start,
    value of pi* at start, pi*'s value (S,)); V (S,): pi's exact value under q2 when
    known, x0 (S,) where its solve starts if not.  Above LU_MAX_STATES each step works on
    the states it touches (planner.policy_iteration)."""
    V = plan_value(jk, q2, pi, R, gamma, x0) if V is None else V
    v0 = float(start @ V)
    if jk.S > LU_MAX_STATES and not _off_live(jk, (pi * R).sum(axis=1)):
        pi, V = live_policy_iteration(jk, q2, R, gamma, pi, V, _solve, SOLVE_TOL)
        return pi, v0, float(start @ V), V
    blocks = robot2_blocks(jk, q2)
    for _ in range(STEPS):
        new, gain = improvement(jk, q2, R, gamma, pi, V, blocks)
        if gain <= 1e-10 * max(1.0, float(np.abs(V).max())):
            break
        pi, V = new, plan_value(jk, q2, new, R, gamma, V)
    return pi, v0, float(start @ V), V


def _solve(M, b: np.ndarray, atol: float, x0: np.ndarray | None) -> np.ndarray:
    """A live policy-iteration step's solve, by BiCGSTAB whatever its size: the states
    upstream of a change, taken out of the joint order, lose the band that makes the LU
    fast (on generated floor 100,008 a 980-state correction took 37 ms by LU, a
    2,450-state solve 3 ms by BiCGSTAB)."""
    return solve_system(M, b, x0=x0, atol=atol, lu_max=0)


def robot2_blocks(jk: JointKernel, q2: np.ndarray):
    """JointKernel.robot2_blocks above LU_MAX_STATES (for many backups), else None."""
    return jk.robot2_blocks(q2) if jk.S > LU_MAX_STATES else None


def improvement(jk: JointKernel, q2: np.ndarray, R: np.ndarray, gamma: float,
                pi: np.ndarray, V: np.ndarray, blocks=None) -> tuple[np.ndarray, float]:
    """(pi', gain): pi (S, 5) made greedy on the backup R + gamma E[V] (ties to the
    earlier action) at the live states, where two robots can be (elsewhere every action
    leads to the collision sink), and the largest gain of a state's backup over pi's;
    blocks: robot2_blocks."""
    live = jk.live
    Q = jk.expect_live(q2, V, blocks)
    Q *= gamma
    Q += R[live]
    best = greedy_policy(Q)
    new = pi.copy()
    new[live] = best
    return new, float(((Q * best).sum(axis=1) - (Q * pi[live]).sum(axis=1)).max())


def switching_value(jk: JointKernel, q2: np.ndarray, plan: SwitchingPolicy,
                    V_after: np.ndarray, R: np.ndarray, gamma: float) -> np.ndarray:
    """Exact value (S,) of a switching plan ((S, 5) members) when robot2 moves by q2, with
    V_after the value of its ``after`` plan under q2."""
    return switched_value(jk.matrix(q2, plan.first), (plan.first * R).sum(axis=1), V_after,
                          plan.trigger, gamma)


def switching_start_value(jk: JointKernel, q2: np.ndarray, plan: SwitchingPolicy,
                          V_after: np.ndarray, R: np.ndarray, gamma: float,
                          start: np.ndarray, x0: np.ndarray | None = None) -> float:
    """start . the switching plan's value (switching_value): (I - gamma D_n P) V =
    r + gamma D_t P V_after, P the ``first`` plan's transitions, D_t the trigger states'
    diagonal and D_n = I - D_t; above LU_MAX_STATES on the live states, by start_value
    from x0 (S,) (a nearby plan's value)."""
    r = (plan.first * R).sum(axis=1)
    if jk.S <= LU_MAX_STATES or _off_live(jk, r):
        return float(start @ switching_value(jk, q2, plan, V_after, R, gamma))
    live = jk.live
    t = plan.trigger[live].astype(float)
    rhs = r[live] + gamma * t * (plan.first * jk.expect(q2, V_after)).sum(axis=1)[live]
    M = jk.live_system(q2, plan.first, gamma)
    M.data *= np.repeat(1.0 - t, np.diff(M.indptr))  # D_n (I - gamma P) + D_t
    M = (M + diags(t)).tocsr()
    M.eliminate_zeros()
    return start_value(M, rhs, start[live], _on(x0, live))



def reachable(M: csr_matrix, sources: np.ndarray) -> np.ndarray:
    """(S,) bool: the states reachable from ``sources`` (indices) along M's entries."""
    seen = np.zeros(M.shape[0], dtype=bool)
    for s in sources:
        if not seen[s]:  # a source reached from another reaches nothing new
            seen[breadth_first_order(M, int(s), directed=True,
                                     return_predecessors=False)] = True
    return seen


def start_value(M: csr_matrix, b: np.ndarray, start: np.ndarray,
                x0: np.ndarray | None = None) -> float:
    """start . x with M x = b, M = I - gamma P_pi sparse without explicit zeros, solved
    on the states reachable from the start's support only (a closed set: the rest cannot
    change start . x), from x0, where M is larger than LU_MAX_STATES."""
    if M.shape[0] <= LU_MAX_STATES:
        return float(start @ solve_system(M, b))
    idx = np.flatnonzero(reachable(M, np.flatnonzero(start)))
    return float(start[idx] @ solve_system(M[idx][:, idx], b[idx], x0=_on(x0, idx)))


def plan_start_value(jk: JointKernel, q2: np.ndarray, pi1: np.ndarray, R: np.ndarray,
                     gamma: float, start: np.ndarray, x0: np.ndarray | None = None) -> float:
    """start . plan_value: above LU_MAX_STATES on the live states, by start_value from
    x0 (S,)."""
    r = (pi1 * R).sum(axis=1)
    if jk.S <= LU_MAX_STATES or _off_live(jk, r):
        return float(start @ solve_system(jk.system(q2, pi1, gamma), r))
    live = jk.live
    return start_value(jk.live_system(q2, pi1, gamma), r[live], start[live], _on(x0, live))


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
    s = sample_starts(world.starts, N, rng)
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
                 start: np.ndarray, pi: np.ndarray, V: np.ndarray
                 ) -> tuple[np.ndarray, float, np.ndarray]:
    """(pi_k*, gain at start, pi_k*'s value (S,)) of hypothesis q2 over the plan pi with
    value V under q2: when one policy-improvement step changes nothing, pi is optimal for
    the hypothesis (gain 0) at the cost of one backup; otherwise policy iteration to the
    hypothesis's optimum (a detour that becomes a shortcut needs several steps: each
    improves the states before the last one's)."""
    best, v0, v_best, V_best = improve(jk, q2, R, gamma, start, pi, V=V)
    return best, max(0.0, v_best - v0), V_best


def look_states(world) -> np.ndarray:
    """(S,) bool: the joint states where robot1 stands next to robot2 (one move apart),
    where robot2's reaction to robot1 shows -- a probe's look (the collision sink: no)."""
    grid = world.floor.grid
    r, c = grid.to_rc(np.arange(grid.n))
    apart = np.abs(r[:, None] - r[None, :]) + np.abs(c[:, None] - c[None, :])
    return np.append((apart == 1).reshape(-1), False)
