"""Distances between the hidden and the inferred policy."""

from __future__ import annotations

import numpy as np


def l1(pi: np.ndarray, pi_hat: np.ndarray, mask: np.ndarray) -> float:
    """sum_s sum_a |pi(a|s) - pi_hat(a|s)| over states where mask (S,) is True."""
    return float(np.abs(pi[mask] - pi_hat[mask]).sum())


def error_fraction(pi: np.ndarray, pi_hat: np.ndarray, mask: np.ndarray) -> float:
    """Eq. 3.6 with |S| the scored states: L1 / (2 |S|), in [0, 1]."""
    return l1(pi, pi_hat, mask) / (2.0 * int(mask.sum()))


def outcome_l1(pi: np.ndarray, pi_hat: np.ndarray, slots: np.ndarray, mask: np.ndarray) -> float:
    """L1 between the predicted distributions of robot2's next cell,
    sum_s sum_o |P(o|s) - P_hat(o|s)|, with P(o|s) = sum_a slots[s, a, o] pi(a|s).

    Unlike ``l1`` it ignores differences no observation can reveal (e.g. Stay versus
    a move into a wall); slots (S, A, O) is the motion model's outcome table.
    """
    d = np.einsum("sao,sa->so", slots[mask], pi[mask] - pi_hat[mask])
    return float(np.abs(d).sum())
