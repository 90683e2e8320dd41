"""A Gaussian prior over robot2's weights theta (W,) whose interaction weights may be
correlated: how strongly robot2 avoids (or seeks) robot1 shared by a mobile kernel's five
actions, with per-action offsets.

The prior is N(mu0, L L^T), L = diag(nu0) C, C the identity but on the interaction block
(b,), where it is the Cholesky factor of R = I_M (x) (rho 1 1^T + (1 - rho) I_5): each
of the M mobile kernels' five action weights has its width nu0 and correlation rho with
its kernel's others.  rho = 0 is the independent prior N(mu0, diag(nu0^2)).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Coupling:
    """The interaction block's correlation: ``block`` (b,) the indices of the mobile
    kernels' weights in theta (5 a kernel, kernel-major), ``rho`` in [0, 1)."""

    block: np.ndarray
    rho: float

    @property
    def correlation(self) -> np.ndarray:
        """R (b, b): rho within a kernel's five action weights, 0 across kernels."""
        one = self.rho * np.ones((5, 5)) + (1.0 - self.rho) * np.eye(5)
        return np.kron(np.eye(len(self.block) // 5), one)

    def factor(self, nu0: np.ndarray) -> np.ndarray:
        """L (W, W), lower triangular: the prior covariance is L L^T."""
        L = np.diag(np.asarray(nu0, dtype=float))
        b = self.block
        L[np.ix_(b, b)] = np.asarray(nu0, dtype=float)[b][:, None] * np.linalg.cholesky(
            self.correlation)
        return L

    def precision(self, nu0: np.ndarray) -> np.ndarray:
        """P (W, W), the prior covariance's inverse."""
        Linv = np.linalg.inv(self.factor(nu0))
        return Linv.T @ Linv


def coupled(coupling: Coupling | None) -> bool:
    """Whether a coupling correlates anything (None or rho = 0: the independent prior)."""
    return coupling is not None and coupling.rho > 0.0 and len(coupling.block) > 0


def coupling_of(block: np.ndarray, rho: float) -> Coupling | None:
    """The block's coupling at rho; None where it correlates nothing (the independent
    prior)."""
    c = Coupling(np.asarray(block), float(rho))
    return c if coupled(c) else None
