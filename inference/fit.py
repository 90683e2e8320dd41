"""One entry point for fitting robot2's policy: picks the estimator from the settings."""

from __future__ import annotations

import numpy as np

from proactive.inference.data import Transitions
from proactive.inference.laplace import fit_laplace
from proactive.inference.pgpe import auto_step, fit_pgpe
from proactive.inference.result import FitResult


def fit(data: Transitions, settings, rng: np.random.Generator, *,
        mu: np.ndarray | None = None, nu: np.ndarray | None = None,
        progress=None) -> FitResult:
    """Fit (mu, nu) to ``data`` with ``settings`` (a scenarios.config.Inference).

    ``mu``/``nu`` warm-start the fit (the last batch's posterior); by default the
    prior N(mu0, nu0^2).  For laplace the prior stays N(mu0, nu0^2) and ``mu`` is an
    extra starting point besides the outcome fit; for pgpe (mu, nu) is the initial
    search distribution.
    """
    W = data.F.shape[1] * data.F.shape[2]
    mu0 = np.full(W, float(settings.mu0))
    kappa = settings.temperature
    if settings.estimator == "laplace":
        starts = None if mu is None else [np.asarray(mu, dtype=float)]
        if getattr(settings, "prior_start", False):
            starts = (starts or []) + [mu0]
        return fit_laplace(data, kappa, settings.likelihood, mu0=mu0, nu0=settings.nu0,
                           starts=starts, progress=progress)
    step = (auto_step(data, settings.step_scale) if settings.step == "auto"
            else float(settings.step))
    return fit_pgpe(data, kappa, settings.likelihood,
                    mu=mu0 if mu is None else mu,
                    nu=np.full(W, float(settings.nu0)) if nu is None else nu,
                    samples=settings.samples, step=step, momentum=settings.momentum,
                    nu_min=settings.nu_min, history=settings.history,
                    tolerance=settings.tolerance, min_iterations=settings.min_iterations,
                    max_iterations=settings.max_iterations, rng=rng, progress=progress)
