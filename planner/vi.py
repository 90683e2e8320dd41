"""Value iteration."""

from __future__ import annotations

import numpy as np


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
