"""Policy iteration for one hypothesis of robot2 on a large joint floor, each step on the
live states it touches (planner.hypotheses.improve above LU_MAX_STATES).

A step changes robot1's plan at a few states, and the value only upstream of them (the
states whose plan leads into one: ``upstream``).  So after the first step, which is
computed whole, a step recomputes the backups only at the states with a move into the
last correction, the residual only where the plan or the value under it changed, and the
correction on the states upstream of the new changes (a breadth-first search back along
the plan's moves, from the kernel's table of predecessors).  Every row is computed as
the whole step computes it, so the plans and values are those, bit for bit, of a
policy iteration whose every step is whole -- at a cost that follows the change, not
the floor.
"""

from __future__ import annotations

import numpy as np
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import breadth_first_order

from proactive.inference.policy import greedy_policy
from proactive.sim.joint import JointKernel, entries_of


def upstream(M: csr_matrix, sources: np.ndarray) -> np.ndarray:
    """(L,) bool: the states from which M's entries (L, L) lead to a state of ``sources``
    (L,) bool, those among them: one breadth-first search of M's transpose from a node
    joined to every source."""
    T = M.T.tocsr()
    L = M.shape[0]
    src = np.flatnonzero(sources).astype(T.indices.dtype)
    G = csr_matrix((np.ones(T.nnz + len(src)), np.concatenate([T.indices, src]),
                    np.append(T.indptr, T.nnz + len(src))), shape=(L + 1, L + 1))
    seen = np.zeros(L + 1, dtype=bool)
    seen[breadth_first_order(G, L, directed=True, return_predecessors=False)] = True
    return seen[:L]


def upstream_of(jk: JointKernel, reached: np.ndarray, sources: np.ndarray) -> np.ndarray:
    """``upstream`` of the live states ``sources`` (k,) under a plan whose robot1 slots
    reached (L, 5) bool are those of nonzero weight: level by level back along
    jk.live_predecessors, kept where the predecessor's plan takes that slot."""
    indptr, states, slots = jk.live_predecessors
    seen = np.zeros(len(reached), dtype=bool)
    seen[sources] = True
    stamp = np.empty(len(reached), dtype=np.int64)
    frontier = sources
    while len(frontier):
        e = entries_of(indptr, frontier)
        i = states[e]
        i = i[reached[i, slots[e]] & ~seen[i]]
        at = np.arange(len(i))
        stamp[i] = at
        frontier = i[stamp[i] == at]  # each state once
        seen[frontier] = True
    return seen


WHOLE_BACKUP = 8
"""``into`` gives every live state where ``rows`` holds over 1 / WHOLE_BACKUP of them: a
whole backup costs less then than the search (32 x 32 factory floor)."""


def into(jk: JointKernel, rows: np.ndarray) -> np.ndarray:
    """The live states (sorted) with some move into a live state of ``rows`` (k,), or
    all of them (WHOLE_BACKUP)."""
    L = len(jk.live)
    if WHOLE_BACKUP * len(rows) > L:
        return np.arange(L)
    indptr, states, _ = jk.live_predecessors
    mark = np.zeros(L, dtype=bool)
    mark[states[entries_of(indptr, rows)]] = True
    return np.flatnonzero(mark)


STEPS = 30
"""The most policy-iteration steps for one hypothesis."""


def live_policy_iteration(jk: JointKernel, q2: np.ndarray, R: np.ndarray, gamma: float,
                          pi: np.ndarray, V: np.ndarray, solve, tol: float
                          ) -> tuple[np.ndarray, np.ndarray]:
    """(pi*, its value (S,)): policy iteration from pi (S, 5) with exact value V (S,)
    under q2 (n*n, 5), where the reward R (S, 5) is 0 off the live states.  Each step:
    improvement (greedy backups, ties to the earlier action) until no state gains over
    1e-10 x max(1, |V|), then the value corrected upstream of the changes (module doc)
    by ``solve(M, b, atol, x0)`` to a residual 2-norm of tol x max(1, |r|) in all."""
    live = jk.live
    L = len(live)
    blocks = jk.robot2_blocks(q2)
    Rl = R[live]
    pi, V = pi.copy(), V.copy()
    stale = bool(np.any(V[jk.dead]))  # zeroed by the first correction: every backup then
    r = (pi[live] * Rl).sum(axis=1)
    Q = np.empty((L, Rl.shape[1]))
    res = np.empty(L)
    rows = touched = everything = np.arange(L)  # whose backups, residuals changed
    reached = None  # the robot1 slots the plan takes (L, 5), from its first change
    for _ in range(STEPS):
        Qr = jk.backup_rows(q2, V, None if len(rows) == L else rows, blocks) * gamma + Rl[rows]
        Q[rows] = Qr
        best = greedy_policy(Qr)
        now = pi[live[rows]]
        gain = float(((Qr * best).sum(axis=1) - (Qr * now).sum(axis=1)).max(
            initial=0.0 if len(rows) < L else -np.inf))
        if gain <= 1e-10 * max(1.0, float(np.abs(V).max())):
            break
        turn = (best != now).any(axis=1)
        changed, best = rows[turn], best[turn]
        pi[live[changed]] = best
        r[changed] = (best * Rl[changed]).sum(axis=1)
        if reached is None:  # the first step, whole
            part = everything
            W = jk.weights(pi)[live]
            Mp, reached = jk.live_rows(q2, W, everything, gamma), W != 0.0
            up = np.zeros(L, dtype=bool)
            up[changed] = True
            up = upstream(Mp, up)
        else:
            reached[changed] = jk.weights_at(pi, live[changed]) != 0.0
            up = upstream_of(jk, reached, changed)
            mark = up.copy()
            mark[touched] = True
            part = np.flatnonzero(mark)
            Mp = jk.live_rows(q2, jk.weights_at(pi, live[part]), part, gamma)
        idx = np.flatnonzero(up)
        res[part] = r[part] - Mp @ V[live]
        atol = tol * max(1.0, float(np.linalg.norm(r)))
        left = atol * atol - float(res[~up] @ res[~up])
        V[jk.dead] = 0.0
        if left <= 0.0:
            V[live] = solve(jk.live_system(q2, pi, gamma), r, atol, V[live])
            rows = touched = everything
            continue
        at = idx if part is everything else np.searchsorted(part, idx)
        V[live[idx]] += solve(Mp[at][:, idx], res[idx], float(np.sqrt(left)), None)
        rows, touched = (everything if stale else into(jk, idx)), idx
        stale = False
    return pi, V
