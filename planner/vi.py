"""Value iteration."""

from __future__ import annotations

import numpy as np
from scipy.sparse import csr_matrix, issparse, vstack

from proactive.sim.joint import FactoredModel


def value_iteration(T: np.ndarray, R: np.ndarray, gamma: float, tol: float = 1e-10,
                    max_iterations: int = 100_000) -> tuple[np.ndarray, np.ndarray, int]:
    """Dense VI on T (S, A, S) and reward R (S, A); stops when the sup-norm change < tol.

    Returns V (S,), Q (S, A) and the number of sweeps.
    """
    V = np.zeros(T.shape[0])
    for it in range(1, max_iterations + 1):
        Q = R + gamma * (T @ V)
        V_new = Q.max(axis=1)
        if np.max(np.abs(V_new - V)) < tol:
            return V_new, Q, it
        V = V_new
    return V, Q, max_iterations


def stack_actions(P) -> csr_matrix:
    """One (A*S, S) CSR of the actions' (S, S) matrices, action-major."""
    return vstack(P, format="csr")


def sparse_value_iteration(P, R: np.ndarray, gamma: float, tol: float = 1e-8,
                           max_iterations: int = 100_000
                           ) -> tuple[np.ndarray, np.ndarray, np.ndarray, int]:
    """VI on one CSR matrix (S, S) per action, P[a] (or their stack_actions), or on a
    model with ``expect_T(V) -> (A, S)`` (sim.joint.SlotModel); R (S, A).

    A sweep is one sparse mat-vec with the stacked (A*S, S) matrix and one max.  Stops
    when the sup-norm change of V is below ``tol``.  Returns V (S,), Q (S, A), the
    greedy policy (S, A) (ties to the earlier action) and the number of sweeps.
    """
    from proactive.inference.policy import greedy_policy

    S, A = R.shape
    if isinstance(P, FactoredModel):  # a joint floor's SlotModel
        return _model_value_iteration(P, R, gamma, tol, max_iterations)
    M = P if issparse(P) and P.shape == (A * S, S) else stack_actions(P)
    r = np.ascontiguousarray(R.T).ravel()  # (A*S,) action-major like M's rows
    V = np.zeros(S)
    Q = r.reshape(A, S)
    sweeps, change = 0, np.inf
    while change >= tol and sweeps < max_iterations:
        q = M @ V
        q *= gamma
        q += r
        Q = q.reshape(A, S)
        V_new = Q.max(axis=0)
        change = np.max(np.abs(V_new - V))
        V, sweeps = V_new, sweeps + 1
    return V, np.ascontiguousarray(Q.T), greedy_policy(Q.T), sweeps


def _model_value_iteration(model, R: np.ndarray, gamma: float, tol: float,
                           max_iterations: int):
    """sparse_value_iteration's sweeps through ``model.expect``; on its live block
    (SlotModel.live_block) where the reward is 0 off it."""
    from proactive.inference.policy import greedy_policy

    block = model.live_block() if hasattr(model, "live_block") else None
    if block is not None:
        off = np.ones(len(R), dtype=bool)
        off[block.states] = False
        if not np.any(R[off]):
            return _block_value_iteration(block, R, gamma, tol, max_iterations)
    r = np.ascontiguousarray(R.T)  # (A, S): the action-major layout of model.expect_T
    V = np.zeros(R.shape[0])
    Q, sweeps = _sweeps(model.expect_T, r, V, gamma, tol, max_iterations)
    return V, np.ascontiguousarray(Q.T), greedy_policy(Q.T), sweeps


def _block_value_iteration(block, R: np.ndarray, gamma: float, tol: float,
                           max_iterations: int):
    """_model_value_iteration's sweeps on the live block (sim.joint.LiveBlock) alone:
    every other state's value and backups stay 0, the block's are the whole model's,
    bit for bit (each entry computed alike), and so are the sweeps."""
    from proactive.inference.policy import greedy_policy

    k = len(block.states)
    r = np.ascontiguousarray(R[block.states].T)  # (A, k)
    V = np.zeros(k + 1)  # V[k]: every state off the block
    Q, sweeps = _sweeps(block.expect_T, r, V, gamma, tol, max_iterations)
    V_all = np.zeros(len(R))
    V_all[block.states] = V[:k]
    Q_all = np.zeros(R.shape)
    Q_all[block.states] = Q.T
    return V_all, Q_all, greedy_policy(Q_all), sweeps


def _sweeps(expect_T, r: np.ndarray, V: np.ndarray, gamma: float, tol: float,
            max_iterations: int) -> tuple[np.ndarray, int]:
    """(Q (A, k), sweeps): Bellman sweeps Q = r + gamma expect_T(V), V = max_a Q on V's
    first k = r.shape[1] entries, in place, from V, until the sup-norm change of V is
    below ``tol``; entries of V past k stay as they are."""
    k = r.shape[1]
    Q = r
    sweeps, change = 0, np.inf
    while change >= tol and sweeps < max_iterations:
        Q = expect_T(V)
        Q *= gamma
        Q += r
        V_new = Q.max(axis=0)
        change = np.max(np.abs(V_new - V[:k]))
        V[:k], sweeps = V_new, sweeps + 1
    return Q, sweeps
