"""Log-likelihoods of observed transitions, with analytic gradient and Hessian.

``outcome`` (thesis Eq. 2.10): each step is labelled with its nominal action o and
scored log pi(o|s).  ``exact``: the hidden action is summed out,
log P(s'|s) = log sum_a T(s'|s,a) pi(a|s).  The theta-free constant of Eq. 2.9 is
left out of ``outcome``; both are <= 0.

With r the "responsibility" of each action for a step (one-hot at o for outcome,
r_a = T_a pi_a / sum_b T_b pi_b for exact), the derivatives w.r.t. Q(s, .) are

    dL/dQ   = (r - pi) / kappa
    d2L/dQ2 = (diag r - r r^T - diag pi + pi pi^T) / kappa^2,

which is negative semi-definite for outcome (concave) but not for exact.
"""

from __future__ import annotations

import numpy as np

from proactive.inference.data import Transitions
from proactive.inference.policy import log_softmax_policy

KINDS = ("exact", "outcome")


def _q(data: Transitions, theta: np.ndarray) -> np.ndarray:
    """Q at the observed steps: theta (..., W) -> (..., P, A), one matmul per action."""
    P, A, K = data.F.shape
    th = theta.reshape(theta.shape[:-1] + (K, A))
    return np.stack([th[..., :, a] @ data.F[:, a, :].T for a in range(A)], axis=-1)


def _log_terms(data: Transitions, logpi: np.ndarray, kind: str) -> np.ndarray:
    if kind == "outcome":
        return np.take_along_axis(logpi, np.broadcast_to(
            data.label[:, None], logpi.shape[:-1] + (1,)), axis=-1)[..., 0]
    with np.errstate(divide="ignore"):
        z = logpi + np.log(data.T)
    m = z.max(axis=-1, keepdims=True)
    return (m + np.log(np.exp(z - m).sum(axis=-1, keepdims=True)))[..., 0]


def loglik(data: Transitions, theta: np.ndarray, kappa: float, kind: str = "exact") -> np.ndarray:
    """Log-likelihood of the data for parameters theta (W,) or a batch (m, W) -> () or (m,)."""
    theta = np.asarray(theta, dtype=float)
    logpi = log_softmax_policy(_q(data, theta), kappa)
    return _log_terms(data, logpi, kind) @ data.count


def loglik_batch(data: Transitions, thetas: np.ndarray, kappa: float, kind: str,
                 chunk: int = 512) -> np.ndarray:
    """loglik for many parameter vectors (m, W) -> (m,), in chunks to bound memory."""
    return np.concatenate([loglik(data, thetas[i:i + chunk], kappa, kind)
                           for i in range(0, len(thetas), chunk)])


def _responsibilities(data: Transitions, logpi: np.ndarray, kind: str) -> np.ndarray:
    """r (P, A): one-hot at the label (outcome) or the posterior of the hidden action
    T_a pi_a / sum_b T_b pi_b (exact), computed in the log domain."""
    if kind == "outcome":
        r = np.zeros_like(logpi)
        r[np.arange(len(logpi)), data.label] = 1.0
        return r
    with np.errstate(divide="ignore"):
        z = logpi + np.log(data.T)
    z -= z.max(axis=1, keepdims=True)
    w = np.exp(z)
    return w / w.sum(axis=1, keepdims=True)


def derivatives(data: Transitions, theta: np.ndarray, kappa: float, kind: str = "exact",
                hessian: bool = True) -> tuple[float, np.ndarray, np.ndarray | None]:
    """(L, dL/dtheta (W,), d2L/dtheta2 (W, W) or None) at theta (W,)."""
    logpi = log_softmax_policy(_q(data, np.asarray(theta, dtype=float)), kappa)
    pi = np.exp(logpi)
    L = float(_log_terms(data, logpi, kind) @ data.count)
    r = _responsibilities(data, logpi, kind)
    c = data.count[:, None]
    gQ = c * (r - pi) / kappa  # (P, A)
    grad = np.einsum("pa,pal->la", gQ, data.F).ravel()
    if not hessian:
        return L, grad, None
    eye = np.eye(pi.shape[1])
    HQ = (np.einsum("pa,ab->pab", r - pi, eye) - np.einsum("pa,pb->pab", r, r)
          + np.einsum("pa,pb->pab", pi, pi)) * (c[:, :, None] / kappa**2)
    P, A, K = data.F.shape
    X = (HQ[:, :, :, None] * data.F[:, None, :, :]).reshape(P, A, A * K)  # [p, a, (b, m)]
    H = np.stack([data.F[:, a, :].T @ X[:, a, :] for a in range(A)], axis=1)  # [l, a, (b, m)]
    H = H.reshape(K, A, A, K).transpose(0, 1, 3, 2).reshape(K * A, K * A)
    return L, grad, H
