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

from proactive.sim.grid import N_ACTIONS
from proactive.sim.motion import Floor


def kernel_values(distance: np.ndarray, sigma) -> np.ndarray:
    """k = exp(-d^2 / 2 sigma^2); d = inf gives 0.  distance (..., K), sigma scalar or (K,)."""
    d = np.asarray(distance, dtype=float)
    sigma = np.asarray(sigma, dtype=float)
    with np.errstate(invalid="ignore"):
        k = np.exp(-(d**2) / (2.0 * sigma**2))
    return np.where(np.isfinite(d), k, 0.0)


def reaction_unit(mobile_sigma) -> np.ndarray | float:
    """k(1) - k(2) for a kernel of width ``mobile_sigma`` (a number, or (M,) widths): how
    much the mobile kernel at a move's destination changes between staying next to
    robot1 and stepping one cell further away.  A mobile weight w then shifts robot2's
    log-odds of the two by w * reaction_unit / kappa, so strengths and prior widths given
    in logits are weights times reaction_unit / kappa, whatever the kernel's width and the
    temperature."""
    sg = np.asarray(mobile_sigma, dtype=float)
    k1, k2 = kernel_values(1.0, sg), kernel_values(2.0, sg)
    out = np.asarray(k1 - k2, dtype=float)
    return float(out) if out.ndim == 0 else out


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


def q_values(F, theta: np.ndarray) -> np.ndarray:
    """Q (..., S, A) from F (S, A, K) (an array or JointFeatures) and theta (..., K*A)."""
    K = F.shape[-1]
    theta = np.asarray(theta)
    th = theta.reshape(theta.shape[:-1] + (K, N_ACTIONS))
    if isinstance(F, JointFeatures):
        return F.linear(th)
    return np.einsum("sal,...la->...sa", F, th)


class JointFeatures:
    """F over joint states (n*n, 5, K + M) kept factored: the fixed kernels depend on
    robot2's cell only, ``fixed`` (n, 5, K); the M mobile kernels (centred on robot1, of
    M widths; none: M = 0) are ``mobile`` (n*n, 5, M).  Row s = s1 * n + s2 is
    [fixed[s2], mobile[s]].

    Memory is O(n K + n^2 M) instead of O(n^2 K): at 32x32 with a kernel on every cell
    the dense array would hold 5.4e9 numbers (43 GB).  Indexing rows (``F[rows]``, an
    int or bool index) gives a dense (m, 5, K + M) array, as does ``np.asarray(F)``
    (the whole thing: for small floors only); ``linear`` gives Q-like sums directly."""

    def __init__(self, fixed: np.ndarray, mobile: np.ndarray | None = None):
        self.fixed = np.ascontiguousarray(fixed, dtype=float)
        self.n = n = self.fixed.shape[0]
        if mobile is not None:
            mobile = np.asarray(mobile, dtype=float)
            if mobile.ndim == 2:
                mobile = mobile[..., None]
            if mobile.shape[:2] != (n * n, N_ACTIONS) or mobile.ndim != 3:
                raise ValueError(f"mobile must be ({n ** 2}, 5[, M]), got {mobile.shape}")
            mobile = np.ascontiguousarray(mobile)
        self.mobile = mobile

    @property
    def mobile_count(self) -> int:
        """M, the number of mobile kernels."""
        return 0 if self.mobile is None else self.mobile.shape[2]

    @property
    def shape(self) -> tuple[int, int, int]:
        return (self.n * self.n, N_ACTIONS, self.fixed.shape[2] + self.mobile_count)

    ndim = 3
    dtype = np.dtype(float)

    def __len__(self) -> int:
        return self.n * self.n

    def __getitem__(self, rows) -> np.ndarray:
        if isinstance(rows, tuple):  # F[rows, a, l]: the rows first, then the rest
            head = self[rows[0]]
            lead = (slice(None),) * (head.ndim - 2)
            return head[lead + rows[1:]]
        if isinstance(rows, slice):
            rows = np.arange(self.n * self.n)[rows]
        rows = np.asarray(rows)
        if rows.dtype == bool:
            rows = np.flatnonzero(rows)
        if not np.issubdtype(rows.dtype, np.integer):
            raise TypeError("JointFeatures rows: an integer or boolean index")
        out = self.fixed[rows % self.n]
        if self.mobile is None:
            return out
        return np.concatenate([out, self.mobile[rows]], axis=-1)

    def __array__(self, dtype=None, copy=None) -> np.ndarray:
        out = self[np.arange(self.n * self.n)]
        return out if dtype is None else out.astype(dtype)

    def linear(self, th: np.ndarray) -> np.ndarray:
        """(..., n*n, 5): sum_l th[..., l, a] F[s, a, l] for th (..., K + M, 5)."""
        K = self.fixed.shape[2]
        q = np.einsum("cal,...la->...ca", self.fixed, th[..., :K, :])  # (..., n, 5) by s2
        lead = q.shape[:-2]
        q = np.broadcast_to(q[..., None, :, :], lead + (self.n, self.n, N_ACTIONS))
        q = q.reshape(lead + (self.n * self.n, N_ACTIONS))
        if self.mobile is None:
            return np.ascontiguousarray(q)
        for m in range(self.mobile_count):
            q = q + self.mobile[:, :, m] * th[..., K + m, :][..., None, :]
        return q

    def squared(self) -> JointFeatures:
        """The features squared elementwise (for Omega, Eq. 4.1)."""
        return JointFeatures(self.fixed**2, None if self.mobile is None else self.mobile**2)


def mobile_features(floor: Floor, sigma) -> np.ndarray:
    """The mobile kernels of §3.2.1 over joint states: (n*n, 5, M) for M widths
    ``sigma`` (a number: M = 1), row s1 * n + s2 = sum_{s2'} T(s2'|s2, a) k(s2', s1),
    the kernel centred on robot1's cell s1."""
    succ, prob = floor.successors  # robot2's own motion model
    n = floor.n
    out = []
    for sg in np.atleast_1d(np.asarray(sigma, dtype=float)):
        k = kernel_values(floor.geodesic, sg)  # (s2', s1)
        # rows ordered (s1, s2): value[s1, s2, a] = sum_k prob[s2, a, k] k[succ[s2, a, k], s1]
        out.append(np.einsum("sak,sakc->csa", prob, k[succ]).reshape(n * n, N_ACTIONS))
    return np.stack(out, axis=-1)


def joint_features(floor: Floor, centres: np.ndarray, sigma, mobile_sigma=None
                   ) -> JointFeatures:
    """F over joint states (n*n, 5, K + M), factored (JointFeatures): robot2's fixed
    kernels (which depend on s2 only), plus the mobile kernels of the widths
    ``mobile_sigma`` (a number or several; None: none) as the last columns."""
    fixed = fixed_features(floor, centres, sigma)  # (n, 5, K)
    return JointFeatures(fixed, None if mobile_sigma is None
                         else mobile_features(floor, mobile_sigma))

