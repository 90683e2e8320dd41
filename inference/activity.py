"""Uncertainty and activity (thesis §4.1–4.3): Omega, known/unknown split, starts, bonus."""

from __future__ import annotations

import numpy as np

from proactive.inference.features import JointFeatures
from proactive.sim.grid import N_ACTIONS


def unknown(nu: np.ndarray, threshold: float) -> np.ndarray:
    """Eq. 4.2: (W,) True for parameters in Theta_UK (nu_w > threshold)."""
    return np.asarray(nu) > threshold


def omega(F: np.ndarray, nu: np.ndarray, threshold: float) -> np.ndarray:
    """Eq. 4.1: Omega(s, a) = sum_{w in UK} nu_w^2 phi_w(s, a)^2;  F (S, A, K) -> (S, A)."""
    K = F.shape[-1]
    v = np.where(unknown(nu, threshold), np.asarray(nu) ** 2, 0.0).reshape(K, N_ACTIONS)
    if isinstance(F, JointFeatures):
        return F.squared().linear(v)
    return np.einsum("sal,la->sa", F**2, v)


def start_distribution(om: np.ndarray, allowed: np.ndarray) -> np.ndarray:
    """Eq. 4.3: I0(s) proportional to sum_a Omega(s, a) over ``allowed`` (S,) cells.

    Uniform over the allowed cells when no parameter is unknown.
    """
    w = np.where(allowed, om.sum(axis=1), 0.0)
    total = w.sum()
    if total <= 0:
        w = allowed.astype(float)
        total = w.sum()
    return w / total


def bonus(om: np.ndarray, weight: float) -> np.ndarray:
    """Eq. 4.5: deltaR(s) = eps * sum_a Omega(s, a);  (S, A) -> (S,)."""
    return weight * om.sum(axis=1)
