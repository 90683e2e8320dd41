"""Softmax (Boltzmann) policy of a linear Q-function (thesis Eq. 2.4)."""

from __future__ import annotations

import numpy as np

from proactive.inference.features import q_values


def log_softmax_policy(Q: np.ndarray, kappa: float) -> np.ndarray:
    """log pi(a|s) = (Q - V) / kappa, V = kappa log sum exp(Q / kappa); Q (..., A)."""
    z = Q / kappa
    z = z - z.max(axis=-1, keepdims=True)
    return z - np.log(np.exp(z).sum(axis=-1, keepdims=True))


def softmax_policy(F: np.ndarray, theta: np.ndarray, kappa: float) -> np.ndarray:
    """pi (S, A) of parameters theta (W,) on features F (S, A, K) at temperature kappa."""
    return np.exp(log_softmax_policy(q_values(F, theta), kappa))


def greedy_policy(Q: np.ndarray, tie: float = 1e-9) -> np.ndarray:
    """Deterministic argmax policy (S, A); ties within ``tie`` go to the earliest action."""
    best = Q >= Q.max(axis=-1, keepdims=True) - tie
    pi = np.zeros_like(Q, dtype=float)
    pi[np.arange(len(Q)), best.argmax(axis=-1)] = 1.0
    return pi
