"""Bonus rewards that make robot1 provoke informative moves of robot2.

``thesis``: Eq. 4.5, eps * sum_a Omega(s, a) (inference.activity).  Beyond the
thesis, two bonuses measured through the full posterior covariance Sigma (W, W):

``info``: the expected information gain about theta from observing robot2's next
move at joint state s, 1/2 log det(I + G_s Sigma G_s^T), where the rows of G_s
(O, W) are sqrt(P(o|s)) * d log P(o|s) / d theta over robot2's outcomes o, so
G_s^T G_s is the Fisher information of the exact likelihood at s.

``variance``: the expected reduction of the posterior variance of pi2 summed over
all scored states (the quantity the L1 error tracks), tr((I + A_s)^-1 G_s Sigma M
Sigma G_s^T) with A_s = G_s Sigma G_s^T and M = sum_s' J_s'^T J_s', J_s' = d pi(.|s')
/ d theta: one observation's effect on Sigma by the rank-O Woodbury update.

Both fade as the posterior tightens, so robot1 returns to its task.
"""

from __future__ import annotations

import numpy as np

from proactive.inference.features import q_values
from proactive.inference.policy import log_softmax_policy


def outcome_scores(F: np.ndarray, theta: np.ndarray, kappa: float, slots: np.ndarray
                   ) -> np.ndarray:
    """G (S, O, W): sqrt(P(o|s)) * grad_theta log P(o|s) for every outcome slot o.

    F (S, A, K); slots (S, A, O): P(outcome o | state, action) of robot2's motion.
    With r_a = T(o|a) pi_a / P(o), grad log P(o)[(l, b)] = (r_b - pi_b) F[s, b, l] / kappa.
    """
    S, A, K = F.shape
    pi = np.exp(log_softmax_policy(q_values(F, theta), kappa))  # (S, A)
    joint = slots * pi[:, :, None]  # (S, A, O)
    P = joint.sum(axis=1)  # (S, O)
    safe = np.where(P > 0, P, 1.0)
    r = joint / safe[:, None, :]  # (S, A, O)
    coef = np.sqrt(P)[:, :, None] * (np.transpose(r, (0, 2, 1)) - pi[:, None, :]) / kappa
    G = coef[:, :, None, :] * np.transpose(F, (0, 2, 1))[:, None, :, :]  # (S, O, K, A)
    return G.reshape(S, slots.shape[2], K * A)


def information_gain(G: np.ndarray, cov: np.ndarray) -> np.ndarray:
    """(S,) 1/2 log det(I + G_s cov G_s^T)."""
    A = _sandwich(G, cov)
    A += np.eye(A.shape[1])
    return 0.5 * np.linalg.slogdet(A)[1]


def _sandwich(G: np.ndarray, C: np.ndarray) -> np.ndarray:
    """(S, O, O): G_s C G_s^T for G (S, O, W), C (W, W), as two BLAS products."""
    return np.matmul(G @ C, G.transpose(0, 2, 1))


def policy_jacobian_gram(F: np.ndarray, theta: np.ndarray, kappa: float,
                         mask: np.ndarray) -> np.ndarray:
    """M (W, W) = sum over states in mask of J^T J, J = d pi(.|s) / d theta (A, W)."""
    S, A, K = F.shape
    q = q_values(F[mask], theta)
    pi = np.exp(log_softmax_policy(q, kappa))  # (S', A)
    # J[s, a, (l, b)] = pi_a (delta_ab - pi_b) F[s, b, l] / kappa
    d = (np.eye(A)[None] - pi[:, None, :]) * pi[:, :, None] / kappa  # (S', a, b)
    J = d[:, :, None, :] * np.transpose(F[mask], (0, 2, 1))[:, None, :, :]  # (S', a, l, b)
    J = J.reshape(J.shape[0] * A, K * A)
    return J.T @ J


def variance_reduction(G: np.ndarray, cov: np.ndarray, M: np.ndarray) -> np.ndarray:
    """(S,) expected drop of tr(M cov) after one observation at each state."""
    A = _sandwich(G, cov) + np.eye(G.shape[1])
    B = _sandwich(G, cov @ M @ cov)
    return np.einsum("soo->s", np.linalg.solve(A, B))
