"""One entry point for fitting robot2's policy: picks the estimator from the settings.

The settings are anything with the attributes of :class:`FitSettings` (the scenario's
[inference] section has them all, and more).
"""

from __future__ import annotations

from typing import Protocol

import numpy as np

from proactive.inference.belief import (
    Belief,
    Component,
    ReactionPrior,
    fit_belief,
    prior_belief,
)
from proactive.inference.data import Transitions
from proactive.inference.features import reaction_unit
from proactive.inference.laplace import fit_laplace
from proactive.inference.pgpe import auto_step, fit_pgpe
from proactive.inference.result import FitResult


class FitSettings(Protocol):
    """What the fits read: the [inference] keys of the same names (docs/reference/keys.md)."""

    estimator: str
    likelihood: str
    temperature: float
    mu0: float
    nu0: float
    prior_start: bool
    prior_width: str
    mobile_kernel: bool | None
    mobile_sigma: float | tuple[float, ...]
    reaction_prior: str
    reaction_widths: tuple[float, ...]
    shared_widths: tuple[float, ...]
    shared_correlation: float
    samples: int
    step: float | str
    step_scale: float
    momentum: float
    nu_min: float
    history: int
    tolerance: float
    min_iterations: int
    max_iterations: int


def prior_widths(settings: FitSettings, W: int) -> np.ndarray:
    """The Gaussian prior's widths (W,): ``nu0`` for every weight (the scale mixture of the
    mobile kernels' weights replaces theirs where inference.reaction_prior is "mixture")."""
    return np.full(W, float(settings.nu0))


def prior_means(settings: FitSettings, W: int) -> np.ndarray:
    """The prior's means (W,): ``mu0`` for every weight."""
    return np.full(W, float(settings.mu0))


def _fixed(settings: FitSettings, W: int) -> np.ndarray:
    """Indices of the fixed kernels' weights (all but the mobile kernel's last five)."""
    return np.arange(W - 5 * mobile_count(settings))


def fit(data: Transitions, settings: FitSettings, rng: np.random.Generator, *,
        mu: np.ndarray | None = None, nu: np.ndarray | None = None,
        progress=None, nu0: np.ndarray | None = None) -> FitResult:
    """Fit (mu, nu) to ``data`` with ``settings`` (a :class:`FitSettings`).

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
    another group instead, its width kept at least ``floor``."""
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


def mobile_count(settings: FitSettings) -> int:
    """M, the number of mobile kernels (one per width of inference.mobile_sigma; 0
    without inference.mobile_kernel)."""
    if not settings.mobile_kernel:
        return 0
    return len(settings.mobile_sigma) if isinstance(settings.mobile_sigma, tuple) else 1


def interaction_block(settings: FitSettings, W: int) -> np.ndarray:
    """Indices of the mobile kernels' weights in theta (W,): the last 5 M."""
    return np.arange(W - 5 * mobile_count(settings), W)


def reaction_prior(settings: FitSettings) -> ReactionPrior | None:
    """The scale mixture of robot2's reaction (inference.reaction_widths, then the
    shared-strength inference.shared_widths, in logits: one logit is a weight of
    kappa / reaction_unit(sigma) for a mobile kernel of width sigma);
    None where the prior is one Gaussian (reaction_prior = "gaussian", no mobile kernel,
    or the pgpe estimator)."""
    if (settings.reaction_prior != "mixture" or not settings.mobile_kernel
            or settings.estimator != "laplace"):
        return None
    unit = settings.temperature / np.atleast_1d(reaction_unit(settings.mobile_sigma))
    widths = tuple(settings.reaction_widths) + tuple(settings.shared_widths)
    rho = ((0.0,) * len(settings.reaction_widths)
           + (settings.shared_correlation,) * len(settings.shared_widths))
    return ReactionPrior.uniform(widths, np.repeat(unit, 5), rho)


def initial_belief(settings: FitSettings, W: int) -> Belief:
    """robot1's belief before any data: the prior."""
    mu0, nu0 = prior_means(settings, W), prior_widths(settings, W)
    block = interaction_block(settings, W)
    prior = reaction_prior(settings)
    if prior is None:
        return Belief((Component(np.nan, FitResult(
            mu=mu0, nu=nu0, loglik=0.0, iterations=0, converged=True, estimator="prior",
            likelihood=settings.likelihood, cov=np.diag(nu0 ** 2)), nu0, 0.0, 1.0),),
            block, mu0, settings.temperature, settings.likelihood)
    return prior_belief(prior, mu0, nu0, block, settings.temperature, settings.likelihood)


def update_belief(data: Transitions, settings: FitSettings, rng: np.random.Generator,
                  last: Belief | None, progress=None) -> Belief:
    """robot1's belief given ``data``, warm-started from ``last`` (the previous batch's;
    None before the first fit): the mixture posterior (inference.belief) or, for the
    Gaussian prior, one component holding :func:`fit`'s result."""
    W = data.F.shape[1] * data.F.shape[2]
    mu0, nu0 = prior_means(settings, W), prior_widths(settings, W)
    block = interaction_block(settings, W)
    prior = reaction_prior(settings)
    fitted = last is not None and last.data is not None
    if prior is not None:
        return fit_belief(data, prior, mu0, nu0, block, settings.temperature,
                          settings.likelihood, last if fitted else None,
                          prior_start=settings.prior_start)
    prev = last.top.fit if fitted else None
    res = fit(data, settings, rng, mu=None if prev is None else prev.mu,
              nu=None if prev is None else prev.nu, progress=progress,
              nu0=None if prev is None else prev.info.get("nu0"))
    width = np.broadcast_to(res.info.get("nu0", nu0), (W,)).astype(float)
    return Belief((Component(np.nan, res, width, 0.0, 1.0),), block, mu0,
                  settings.temperature, settings.likelihood, data)
