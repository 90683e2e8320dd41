"""The thesis's estimator (Sect. 2.3.1), to the letter, vectorised.

theta ~ N(mu, diag(nu^2)); each iteration draws m samples, estimates the gradient
of the Jensen bound by the score function (Eq. 2.7),

    grad_mu = mean_i (theta_i - mu) / nu^2 * L_i,
    grad_nu = mean_i ((theta_i - mu)^2 - nu^2) / nu^3 * L_i,

takes a momentum step (Eq. 2.11), clips nu >= nu_min (Eq. 2.12), and stops when the
moving average HIST over the last Lambda bound estimates improves by <= zeta, after
at least ``min_iterations``.  ``step = "auto"`` is Eq. 4.4.  A run that leaves the
finite numbers stops with FitError instead of returning NaN.
"""

from __future__ import annotations

import time

import numpy as np

from proactive.inference.data import Transitions
from proactive.inference.likelihood import loglik_batch
from proactive.inference.result import FitError, FitResult


def auto_step(data: Transitions, scale: float = 10.0) -> float:
    """Eq. 4.4: 1 / (-Gamma sum log T(s'|s,o)), or 1 / (Gamma (|D|+1)) when that sum is 0."""
    const = data.outcome_constant()
    if np.isfinite(const) and const < 0:
        return 1.0 / (-scale * const)
    return 1.0 / (scale * (data.n_trajectories + 1))


def fit_pgpe(data: Transitions, kappa: float, kind: str, *, mu: np.ndarray, nu: np.ndarray,
             samples: int, step: float, momentum: float, nu_min: float, history: int,
             tolerance: float, min_iterations: int, max_iterations: int,
             rng: np.random.Generator, progress=None) -> FitResult:
    """Run PGPE from (mu, nu); returns the final mean and std and the iteration path."""
    t0 = time.perf_counter()
    mu = np.array(mu, dtype=float)
    nu = np.maximum(np.array(nu, dtype=float), nu_min)
    v_mu, v_nu = np.zeros_like(mu), np.zeros_like(nu)
    mus, nus, means, bests = [], [], [], []
    hist_prev = None
    converged = False
    for n in range(1, max_iterations + 1):
        eps = rng.standard_normal((samples, mu.size))
        with np.errstate(over="ignore", invalid="ignore"):  # divergence is caught below
            L = loglik_batch(data, mu + nu * eps, kappa, kind)
            g_mu = (eps / nu).T @ L / samples  # (theta - mu) / nu^2 = eps / nu
            g_nu = ((eps**2 - 1.0) / nu).T @ L / samples  # ((theta-mu)^2 - nu^2) / nu^3
            v_mu = momentum * v_mu + step * g_mu
            v_nu = momentum * v_nu + step * g_nu
            mu = mu + v_mu
            nu = np.maximum(nu + v_nu, nu_min)
        means.append(L.mean())
        bests.append(L.max())
        mus.append(mu)
        nus.append(nu)
        if progress is not None:
            progress.update(1)
        if not (np.isfinite(mu).all() and np.isfinite(nu).all() and np.isfinite(means[-1])):
            raise FitError(f"pgpe diverged at iteration {n} (step {step:.3g} is too large for "
                           f"{data.n_steps} observed steps; try a smaller inference.step "
                           "or 'auto')")
        if n >= history:
            hist = float(np.mean(means[-history:]))
            if hist_prev is not None and n >= min_iterations and hist - hist_prev <= tolerance:
                converged = True
                break
            hist_prev = hist
    final = loglik_batch(data, mu[None], kappa, kind)[0]
    res = FitResult(mu=mu, nu=nu, loglik=float(final), iterations=n, converged=converged,
                    estimator="pgpe", likelihood=kind, seconds=time.perf_counter() - t0,
                    history={"mu": np.array(mus), "nu": np.array(nus),
                             "loglik": np.array(means), "loglik_best": np.array(bests)},
                    info={"step": step})
    return res.check_finite()
