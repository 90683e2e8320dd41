"""Geodesic Gaussian kernel features (thesis Eq. 2.3).

phi_w(s, a) = I(a == j) * sum_{s'} T(s'|s, a_j) k(s', c_l),  w = l * 5 + j,
k(s, c) = exp(-SP(s, c)^2 / (2 sigma^2)).

Because of the indicator, the (S, A, W) feature array is block sparse; we keep only
F[s, a, l] = sum_{s'} T(s'|s, a) k(s', c_l), shape (S, A, K), and theta as (K, A)
flattened kernel-major (index l * 5 + a).  Then Q(s, a) = sum_l theta[l, a] F[s, a, l].

The mobile kernel of thesis §3.2.1 (centred on robot1's cell) is one more column of
F over joint states; ``kernel_values`` is the seam it plugs into.
"""

from __future__ import annotations

import numpy as np

from sim.grid import N_ACTIONS
from sim.motion import Floor


def kernel_values(distance: np.ndarray, sigma) -> np.ndarray:
    """k = exp(-d^2 / 2 sigma^2); d = inf gives 0.  distance (..., K), sigma scalar or (K,)."""
    d = np.asarray(distance, dtype=float)
    sigma = np.asarray(sigma, dtype=float)
    with np.errstate(invalid="ignore"):
        k = np.exp(-(d**2) / (2.0 * sigma**2))
    return np.where(np.isfinite(d), k, 0.0)


def kernel_centres(floor: Floor, kernels) -> np.ndarray:
    """Kernel centre cells (K,): ``"all"`` means every cell, else the given cells."""
    if isinstance(kernels, str):
        return np.arange(floor.n)
    return np.asarray(kernels, dtype=np.int64)


def fixed_features(floor: Floor, centres: np.ndarray, sigma) -> np.ndarray:
    """F (n, 5, K) for fixed kernels at ``centres`` with widths ``sigma`` (scalar or (K,))."""
    k = kernel_values(floor.geodesic[:, centres], sigma)  # (n, K): k(s', c_l)
    succ, prob = floor.successors  # (n, 5, 3)
    return np.einsum("sak,sakl->sal", prob, k[succ])


def q_values(F: np.ndarray, theta: np.ndarray) -> np.ndarray:
    """Q (..., S, A) from F (S, A, K) and theta (..., K*A)."""
    K = F.shape[-1]
    th = np.asarray(theta).reshape(theta.shape[:-1] + (K, N_ACTIONS))
    return np.einsum("sal,...la->...sa", F, th)


def mobile_features(floor: Floor, sigma: float) -> np.ndarray:
    """The mobile kernel of §3.2.1 over joint states: (n*n, 5) with row s1 * n + s2 =
    sum_{s2'} T(s2'|s2, a) k(s2', s1), the kernel centred on robot1's cell s1."""
    k = kernel_values(floor.geodesic, sigma)  # (s2', s1)
    succ, prob = floor.successors  # robot2's own motion model
    n = floor.n
    # rows ordered (s1, s2): value[s1, s2, a] = sum_k prob[s2, a, k] * k[succ[s2, a, k], s1]
    val = np.einsum("sak,sakc->csa", prob, k[succ])
    return val.reshape(n * n, N_ACTIONS)


def joint_features(floor: Floor, centres: np.ndarray, sigma, mobile_sigma: float | None
                   ) -> np.ndarray:
    """F over joint states (n*n, 5, K [+1]): robot2's fixed kernels (which depend on s2
    only), plus the mobile kernel as the last column when ``mobile_sigma`` is given."""
    n = floor.n
    fixed = fixed_features(floor, centres, sigma)  # (n, 5, K)
    F = np.broadcast_to(fixed[None], (n, n) + fixed.shape[1:]).reshape(n * n, N_ACTIONS, -1)
    if mobile_sigma is None:
        return np.ascontiguousarray(F)
    return np.concatenate([F, mobile_features(floor, mobile_sigma)[:, :, None]], axis=2)
