"""What an estimator returns, and how it fails."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np


class FitError(RuntimeError):
    """A fit that diverged or could not produce finite (mu, nu).  str() is one line."""


@dataclass
class FitResult:
    """Posterior summary theta ~ N(mu, diag(nu^2)) and the path that led to it.

    mu, nu: (W,); history arrays have one row per iteration: ``mu`` (N, W), ``nu``
    (N, W), ``loglik`` (N,) (for pgpe the Monte-Carlo mean over samples, for
    laplace the log-likelihood at the iterate) and, for pgpe, ``loglik_best`` (N,).
    """

    mu: np.ndarray
    nu: np.ndarray
    loglik: float
    iterations: int
    converged: bool
    estimator: str
    likelihood: str
    seconds: float = 0.0
    history: dict[str, np.ndarray] | Callable[[], dict[str, np.ndarray]] = field(
        default_factory=dict)
    """The iteration path, or a function computing it on first access (see ``path``)."""
    info: dict = field(default_factory=dict)
    cov: np.ndarray | None = None
    """(W, W) posterior covariance where the estimator has one (laplace: H^-1)."""

    @property
    def path(self) -> dict[str, np.ndarray]:
        """The history arrays, computing them once if the estimator deferred that."""
        if callable(self.history):
            self.history = self.history()
        return self.history

    @property
    def covariance(self) -> np.ndarray:
        """The full covariance, or diag(nu^2) when the estimator keeps only nu."""
        return self.cov if self.cov is not None else np.diag(self.nu**2)

    def check_finite(self) -> FitResult:
        """Raise FitError unless mu, nu and loglik are finite."""
        if not (np.isfinite(self.mu).all() and np.isfinite(self.nu).all()
                and np.isfinite(self.loglik)):
            raise FitError(f"{self.estimator} fit returned non-finite parameters")
        return self
