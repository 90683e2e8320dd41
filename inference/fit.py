"""One entry point for fitting robot2's policy: picks the estimator from the settings."""

from __future__ import annotations

import numpy as np

from proactive.config import Inference
from proactive.inference.data import Transitions
from proactive.inference.laplace import fit_laplace
from proactive.inference.pgpe import auto_step, fit_pgpe
from proactive.inference.result import FitResult


def prior_widths(settings: Inference, W: int) -> np.ndarray:
    """The prior's widths (W,): ``nu0`` for every weight, except the mobile kernel's
    five (the last ones, when inference.mobile_kernel), which get ``mobile_nu0`` (0: the
    same nu0)."""
    nu = np.full(W, float(settings.nu0))
    if settings.mobile_kernel and settings.mobile_nu0 > 0:
        nu[-5:] = float(settings.mobile_nu0)
    return nu


def prior_means(settings: Inference, W: int) -> np.ndarray:
    """The prior's means (W,): ``mu0`` for every weight, except the mobile kernel's five
    (the last ones, when inference.mobile_kernel), which get ``mobile_mu0`` when it is
    set."""
    mu0 = np.full(W, float(settings.mu0))
    if settings.mobile_kernel and settings.mobile_mu0 is not None:
        mu0[-5:] = float(settings.mobile_mu0)
    return mu0


def _fixed(settings: Inference, W: int) -> np.ndarray:
    """Indices of the fixed kernels' weights (all but the mobile kernel's last five)."""
    return np.arange(W - 5 if settings.mobile_kernel else W)


def fit(data: Transitions, settings: Inference, rng: np.random.Generator, *,
        mu: np.ndarray | None = None, nu: np.ndarray | None = None,
        progress=None, nu0: np.ndarray | None = None) -> FitResult:
    """Fit (mu, nu) to ``data`` with ``settings`` (a proactive.config.Inference).

    ``mu``/``nu`` warm-start the fit (the last batch's posterior); by default the
    prior N(mu0, nu0^2), its means :func:`prior_means` (W,).  For laplace the prior stays
    N(mu0, nu0^2) and ``mu`` is an extra starting point besides the outcome fit; for
    pgpe (mu, nu) is the initial search distribution.  The prior's widths are
    :func:`prior_widths` (W,), or ``nu0`` when given (the last fit's, for empirical
    Bayes).  With ``settings.prior_width =
    "evidence"`` (laplace) each group's width is estimated from the data (see
    :func:`evidence_width`); the result's ``info["nu0"]`` holds the widths used (W,).
    """
    W = data.F.shape[1] * data.F.shape[2]
    mu0 = prior_means(settings, W)
    kappa = settings.temperature
    width = prior_widths(settings, W) if nu0 is None else np.asarray(nu0, dtype=float)
    if settings.estimator == "laplace":
        starts = None if mu is None else [np.asarray(mu, dtype=float)]
        if settings.prior_start:
            starts = (starts or []) + [mu0]
        res = fit_laplace(data, kappa, settings.likelihood, mu0=mu0, nu0=width,
                          starts=starts, progress=progress)
        if settings.prior_width == "evidence":
            res = evidence_width(data, settings, res, mu0, width)
        res.info.setdefault("nu0", width)
        return res
    step = (auto_step(data, settings.step_scale) if settings.step == "auto"
            else float(settings.step))
    return fit_pgpe(data, kappa, settings.likelihood,
                    mu=mu0 if mu is None else mu,
                    nu=width.copy() if nu is None else nu,
                    samples=settings.samples, step=step, momentum=settings.momentum,
                    nu_min=settings.nu_min, history=settings.history,
                    tolerance=settings.tolerance, min_iterations=settings.min_iterations,
                    max_iterations=settings.max_iterations, rng=rng, progress=progress)


def evidence_width(data: Transitions, settings, res: FitResult, mu0: np.ndarray,
                   width: np.ndarray, iterations: int = 30, rtol: float = 1e-3,
                   group: np.ndarray | None = None, floor: float = 0.0) -> FitResult:
    """Empirical Bayes for the prior width of the fixed kernels' weights: maximise the
    Laplace evidence by MacKay's fixed point, nu^2 = |mu_f - mu0_f|^2 / g with
    g = |f| - tr(Sigma_ff) / nu^2 the number of those weights the data determines,
    refitting (warm-started) until the width changes by less than ``rtol`` (while g < 1
    the EM step nu^2 = (|mu_f - mu0_f|^2 + tr Sigma_ff) / |f| instead).

    The mobile kernel's weights keep their width: until robot1 has been close to robot2
    the data says next to nothing about them, and the evidence then prefers ever smaller
    widths (Occam's razor on a group the data cannot see), which would make a reaction of
    robot2 implausible before robot1 ever looked.  ``group`` (indices into theta) picks
    another group instead, its width kept at least ``floor``
    (experiments/exploit_gap.py does so for the mobile kernel's weights)."""
    width = np.array(width, dtype=float)
    idx = _fixed(settings, len(mu0)) if group is None else np.asarray(group)
    for _ in range(iterations):
        old = float(width[idx][0])
        dev = float(np.sum((res.mu[idx] - mu0[idx]) ** 2))
        tr = float(np.diag(res.covariance)[idx].sum())
        g = len(idx) - tr / old**2
        new = max(floor, np.sqrt(dev / g) if g >= 1.0 else np.sqrt((dev + tr) / len(idx)))
        width[idx] = new
        res = fit_laplace(data, settings.temperature, settings.likelihood, mu0=mu0,
                          nu0=width, starts=[res.mu])
        if abs(new / old - 1.0) < rtol:
            break
    res.info["nu0"] = width
    return res
