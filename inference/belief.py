"""Robot1's belief over robot2: a scale mixture on how strongly robot2 reacts to robot1.

The interaction (mobile-kernel) weights m -- the part of robot2's policy that depends on
robot1's cell -- are what passive observation cannot see.  Their prior is a scale
mixture: component c gives m ~ N(0, (w_c u)^2 I), with w_c in logits (``widths``; 0 is a
spike: robot2 ignores robot1) and u = kappa / reaction_unit(mobile_sigma) the weight of
one logit, so the widths mean the same whatever the temperature and the kernel's width.
In the shared-strength components (``rho`` > 0) a mobile kernel's five action weights are
correlated rho (inference.prior): one strength of avoiding or seeking robot1 that every
move of robot2 shares, with small per-action offsets -- the robot2 that steps out of
robot1's way move after move, which independent weights almost never draw.
The other weights keep their Gaussian prior N(mu0, nu0^2).

Each component is fitted by Laplace (MAP and curvature) and weighed by its marginal
likelihood (the Laplace evidence):

    log Z_c = L(theta_c) - 1/2 |(theta_c - mu0) / nu0_c|^2 - 1/2 log det(D_c^1/2 H_c D_c^1/2),

H_c the Hessian of the negative log posterior at the MAP theta_c and D_c = diag(nu0_c^2),
which stays finite for the spike's vanishing widths.  Posterior weights are
pi_c Z_c / sum (pi the prior weights).  Until robot1 has been close to robot2 every
component explains the data equally well and the weights stay at the prior's; a robot2 seen
reacting strongly moves them to the wide components, one seen ignoring robot1 to the
spike.  One Belief serves the fit (its top component), robot1's exploit plan (the
predictive policy) and value of information (weighted hypotheses, stratified by
component).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from proactive.inference.data import Transitions
from proactive.inference.laplace import fit_laplace
from proactive.inference.likelihood import derivatives, loglik_batch
from proactive.inference.policy import softmax_policy
from proactive.inference.prior import Coupling, coupling_of
from proactive.inference.result import FitError, FitResult

REACTION_WIDTHS = (0.0, 1.0, 3.0, 10.0, 30.0)
"""Logits: the prior components' widths of robot2's reaction to robot1 (0: the spike)."""
SPIKE = 1e-8
"""A spike's width, in logits: the weights are 0 to well below any other scale."""
LEAST_WEIGHT = 1e-3
"""Components below this posterior weight draw no hypotheses."""
PROPOSALS = 256
"""Importance proposals per component when hypotheses come from the exact posterior."""


@dataclass(frozen=True)
class ReactionPrior:
    """The scale mixture's settings: widths (C,) in logits, prior weights (C,) summing to
    1, ``unit`` (B,), the weight of one logit for each interaction weight
    (kappa / reaction_unit(mobile_sigma) of its kernel), and ``rho`` (C,) (or () for
    all 0), each component's correlation of a kernel's five action weights
    (inference.prior: a shared strength of reaction; 0: independent)."""

    widths: tuple[float, ...]
    weights: tuple[float, ...]
    unit: np.ndarray
    rho: tuple[float, ...] = ()

    @classmethod
    def uniform(cls, widths, unit, rho=0.0) -> ReactionPrior:
        """Equal prior weights; ``rho`` one correlation for all or one per component."""
        widths = tuple(float(w) for w in widths)
        return cls(widths, tuple(1.0 / len(widths) for _ in widths),
                   np.asarray(unit, dtype=float),
                   tuple(float(r) for r in np.broadcast_to(rho, (len(widths),))))

    def rho_of(self, i: int) -> float:
        """Component i's correlation of a kernel's five action weights."""
        return self.rho[i] if self.rho else 0.0


@dataclass(frozen=True)
class Component:
    """One mixture component: its width (logits), the Laplace fit under its prior, the
    prior's widths (W,), its log evidence, its posterior weight and the correlation rho of
    a kernel's five action weights in its prior (0: independent)."""

    width: float
    fit: FitResult
    nu0: np.ndarray
    log_evidence: float
    weight: float
    rho: float = 0.0


@dataclass(frozen=True)
class Belief:
    """The posterior over robot2's weights theta (W,): a mixture of Laplace components.

    block: (5,) indices of the interaction weights in theta; mu0 (W,): the prior mean;
    data: the transitions it was fitted to (None: the prior); kind and kappa: the
    likelihood and temperature."""

    components: tuple[Component, ...]
    block: np.ndarray
    mu0: np.ndarray
    kappa: float
    kind: str
    data: Transitions | None = None

    def coupling(self, c: Component) -> Coupling | None:
        """Component c's interaction block's prior correlation (None: independent)."""
        return coupling_of(self.block, c.rho)

    @property
    def weights(self) -> np.ndarray:
        """(C,) posterior component weights."""
        return np.array([c.weight for c in self.components])

    @property
    def seconds(self) -> float:
        """Seconds the components' fits took."""
        return float(sum(c.fit.seconds for c in self.components))

    @property
    def top(self) -> Component:
        """The component of the largest posterior weight (the first of equals)."""
        return self.components[int(np.argmax(self.weights))]

    def policy(self, F) -> np.ndarray:
        """The predictive policy (S, 5) at the components' MAPs: sum_c w_c pi(theta_c)."""
        out = None
        for c in self.components:
            if c.weight <= 0.0:
                continue
            p = c.weight * softmax_policy(F, c.fit.mu, self.kappa)
            out = p if out is None else out + p
        return out

    def allocation(self, count: int) -> np.ndarray:
        """Hypotheses per component (C,), summing to ``count``: one for the spike and
        one for every other component of weight >= LEAST_WEIGHT (the heaviest ones where
        ``count`` is smaller), the rest to the Gaussian components by their weight beyond
        that one, rounded by largest remainder."""
        w = self.weights
        spike = np.array([c.width == 0.0 for c in self.components])
        kept = np.zeros(len(w), dtype=bool)
        kept[np.argsort(-w, kind="stable")[:count]] = True
        kept &= w >= LEAST_WEIGHT
        n = kept.astype(int)
        wide = kept & ~spike
        left = count - n.sum()
        if left > 0 and wide.any():
            ideal = np.where(wide, w, 0.0) / w[wide].sum() * (left + wide.sum())
            beyond = np.clip(ideal - 1.0, 0.0, None)
            share = (beyond if beyond.sum() > 0 else np.where(wide, w, 0.0))
            share = share / share.sum() * left
            extra = np.floor(share).astype(int)
            order = np.argsort(-(share - extra), kind="stable")
            extra[order[:left - extra.sum()]] += 1
            n = n + extra
        return n

    def hypotheses(self, count: int, rng: np.random.Generator, exact: bool = True,
                   normals: np.ndarray | None = None
                   ) -> tuple[np.ndarray, np.ndarray, list[tuple[int, int]]]:
        """``count`` weighted hypotheses (thetas (K, W), weights (K,) summing to 1, and
        each one's (component, draw) key), stratified by component: component c's n_c
        draws share its weight w_c.  A Gaussian component's draws come from its Laplace
        posterior, by the standard normals ``normals[c, j]`` (C, count, B) where given --
        the same draws batch after batch, so a hypothesis moves with the posterior --
        else from its exact posterior by importance resampling (``exact``, when there is
        data) or its Laplace posterior, by ``rng``; the spike's is its MAP."""
        thetas, weights, keys = [], [], []
        b = self.block
        for i, (c, k) in enumerate(zip(self.components, self.allocation(count), strict=True)):
            if k == 0:
                continue
            if c.width == 0.0:
                draws = np.repeat(c.fit.mu[None, :], k, axis=0)
            elif normals is None and exact and self.data is not None:
                draws = self._resampled(c, k, rng)
            else:
                L = np.linalg.cholesky(_psd(_block(c.fit.covariance, b)))
                z = rng.standard_normal((k, len(b))) if normals is None else normals[i, :k]
                draws = _conditional(c.fit.mu, c.fit.covariance, b, c.fit.mu[b] + z @ L.T)
            thetas.append(draws)
            weights.append(np.full(k, c.weight / k))
            keys += [(i, j) for j in range(k)]
        w = np.concatenate(weights)
        return np.vstack(thetas), w / w.sum(), keys

    def draws(self, count: int, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
        """``count`` draws theta (count, W) of all of robot2's weights -- its own motion's as
        well as its reaction's -- from the components' Laplace posteriors (the prior's
        widths before any data), stratified by component as ``hypotheses`` is, and their
        weights (count,) summing to 1."""
        thetas, weights = [], []
        for c, k in zip(self.components, self.allocation(count), strict=True):
            if k:
                thetas.append(_gaussian(c.fit.mu, c.fit.covariance, int(k), rng))
                weights.append(np.full(int(k), c.weight / k))
        w = np.concatenate(weights)
        return np.vstack(thetas), w / w.sum()

    def sample(self, rng: np.random.Generator) -> np.ndarray:
        """One draw theta (W,) from the mixture (its Laplace components)."""
        one = len(self.components) == 1
        c = self.components[0 if one else int(rng.choice(len(self.components),
                                                         p=self.weights))]
        return _gaussian(c.fit.mu, c.fit.covariance, 1, rng)[0]

    def _resampled(self, c: Component, count: int, rng: np.random.Generator) -> np.ndarray:
        """``count`` draws of component c's exact posterior: PROPOSALS interaction
        weights, half from its Laplace posterior and half from its prior (a defensive
        mixture: the prior bounds the tails where a softmax's Laplace tails are too thin),
        the other weights at their conditional mean given them, each weighed by
        likelihood x prior over the proposal density, then systematic resampling."""
        b, mu, cov = self.block, c.fit.mu, c.fit.covariance
        Cbb = _psd(_block(cov, b))
        L = np.linalg.cholesky(Cbb)
        coupling = self.coupling(c)
        P = (np.diag(c.nu0[b]) if coupling is None
             else coupling.factor(c.nu0)[np.ix_(b, b)])
        half = PROPOSALS // 2
        z = rng.standard_normal((PROPOSALS, len(b)))
        m = np.vstack([mu[b] + z[:half] @ L.T, self.mu0[b] + z[half:] @ P.T])
        logq = np.logaddexp(_log_normal(m, mu[b], L), _log_normal(m, self.mu0[b], P))
        thetas = _conditional(mu, cov, b, m)
        logp = (loglik_batch(self.data, thetas, self.kappa, self.kind)
                - 0.5 * _quadratic(thetas - self.mu0, c.nu0, coupling))
        logw = logp - logq
        w = np.exp(logw - logw.max())
        cum = np.cumsum(w / w.sum())
        idx = np.searchsorted(cum, (rng.random() + np.arange(count)) / count)
        return thetas[np.minimum(idx, PROPOSALS - 1)]


def component_widths(prior: ReactionPrior, nu0: np.ndarray, block: np.ndarray
                     ) -> list[np.ndarray]:
    """Each component's prior widths (W,): nu0 for the other weights, its width times
    prior.unit for the interaction weights (SPIKE for the spike)."""
    out = []
    for w in prior.widths:
        nu = np.array(nu0, dtype=float)
        nu[block] = max(w, SPIKE) * prior.unit
        out.append(nu)
    return out


def _quadratic(d: np.ndarray, nu0: np.ndarray, coupling: Coupling | None) -> np.ndarray:
    """|L^-1 d|^2 for rows d (m, W) (or one, (W,)): the prior's Mahalanobis norm, L its
    covariance factor (inference.prior)."""
    if coupling is None:
        return np.sum((d / nu0) ** 2, axis=-1)
    z = np.linalg.solve(coupling.factor(nu0), np.atleast_2d(d).T).T
    return np.sum(z * z, axis=-1).reshape(np.shape(d)[:-1])


def log_evidence(data: Transitions, res: FitResult, kappa: float, kind: str,
                 mu0: np.ndarray, nu0: np.ndarray, coupling: Coupling | None = None
                 ) -> float:
    """The Laplace evidence log Z of a fit under the prior N(mu0, diag(nu0^2)) (module
    doc; its interaction weights correlated by ``coupling``, D^1/2 then its covariance
    factor L); -inf where the posterior's Hessian is not positive definite."""
    L, _, Hl = derivatives(data, res.mu, kappa, kind)
    if coupling is not None:
        F = coupling.factor(nu0)
        M = np.eye(len(nu0)) - F.T @ Hl @ F
        return _evidence(L, float(_quadratic(res.mu - mu0, nu0, coupling)), M)
    d = (res.mu - mu0) / nu0
    M = np.eye(len(nu0)) - nu0[:, None] * Hl * nu0[None, :]
    return _evidence(L, float(d @ d), M)


def _evidence(L: float, quadratic: float, M: np.ndarray) -> float:
    """L - quadratic / 2 - log det(M) / 2; -inf where M is not positive definite."""
    try:
        chol = np.linalg.cholesky(0.5 * (M + M.T))
    except np.linalg.LinAlgError:
        return -np.inf
    return float(L - 0.5 * quadratic - np.sum(np.log(np.diag(chol))))


def prior_belief(prior: ReactionPrior, mu0: np.ndarray, nu0: np.ndarray, block: np.ndarray,
                 kappa: float, kind: str) -> Belief:
    """The belief before any data: every component at its prior."""
    def cov(i: int, w: float, nu: np.ndarray) -> np.ndarray:
        coupling = coupling_of(block, prior.rho_of(i))
        if coupling is None or w == 0.0:
            return np.diag(nu ** 2)
        F = coupling.factor(nu)
        return F @ F.T

    comps = tuple(Component(w, FitResult(mu=mu0.copy(), nu=nu, loglik=0.0, iterations=0,
                                         converged=True, estimator="prior", likelihood=kind,
                                         cov=cov(i, w, nu)), nu, 0.0, pw, prior.rho_of(i))
                  for i, (w, pw, nu) in enumerate(zip(
                      prior.widths, prior.weights, component_widths(prior, nu0, block),
                      strict=True)))
    return Belief(comps, np.asarray(block), np.asarray(mu0, dtype=float), kappa, kind)


def fit_belief(data: Transitions, prior: ReactionPrior, mu0: np.ndarray, nu0: np.ndarray,
               block: np.ndarray, kappa: float, kind: str, last: Belief | None = None,
               prior_start: bool = True) -> Belief:
    """The mixture posterior given ``data``: each component's Laplace fit, weighed by
    prior weight x evidence; nu0 (W,): the other weights' prior widths.  The first fit
    (``last`` None) starts from the concave outcome fit and, with ``prior_start``, the
    prior mean; later ones from the component's own last MAP and the heaviest
    component's."""
    comps, logs = [], []
    for i, (w, nu) in enumerate(zip(prior.widths, component_widths(prior, nu0, block),
                                    strict=True)):
        coupling = coupling_of(block, prior.rho_of(i))
        if last is None:  # the first fit: from the concave outcome fit and the prior mean
            starts, cold = ([mu0] if prior_start else []), True
        else:  # from where this component and the heaviest one were
            starts, cold = [last.components[i].fit.mu], False
            if last.top is not last.components[i] and w > 0.0:
                starts.append(last.top.fit.mu)
        try:
            res, z = _fit_component(data, kappa, kind, mu0, nu, block, w, starts, cold,
                                    coupling)
        except FitError:
            if cold:
                raise
            # a warm start that reaches no maximum: refit as the first fit does
            res, z = _fit_component(data, kappa, kind, mu0, nu, block, w, [mu0, *starts],
                                    True, coupling)
        res.info["nu0"] = nu
        logs.append(np.log(prior.weights[i]) + z)
        comps.append((w, res, nu, z, prior.rho_of(i)))
    logs = np.array(logs)
    post = np.exp(logs - logs.max())
    post /= post.sum()
    return Belief(tuple(Component(w, r, nu, float(z), float(p), rho)
                        for (w, r, nu, z, rho), p in zip(comps, post, strict=True)),
                  np.asarray(block), np.asarray(mu0, dtype=float), kappa, kind, data)


def _fit_component(data: Transitions, kappa: float, kind: str, mu0: np.ndarray,
                   nu: np.ndarray, block: np.ndarray, width: float, starts: list[np.ndarray],
                   cold: bool, coupling: Coupling | None = None) -> tuple[FitResult, float]:
    """One component's Laplace fit and log evidence (the spike's when ``width`` is 0)."""
    if width == 0.0:
        return _fit_spike(data, kappa, kind, mu0, nu, block, starts, cold)
    res = fit_laplace(data, kappa, kind, mu0=mu0, nu0=nu, starts=starts, outcome_start=cold,
                      coupling=coupling)
    return res, log_evidence(data, res, kappa, kind, mu0, nu, coupling)


def _fit_spike(data: Transitions, kappa: float, kind: str, mu0: np.ndarray, nu0: np.ndarray,
               block: np.ndarray, starts: list[np.ndarray], cold: bool
               ) -> tuple[FitResult, float]:
    """The spike's fit and log evidence: the interaction weights (the mobile kernels', the
    features' last columns) held at 0, the others fitted; mu (W,) with 0 there, and a
    covariance with zero rows and columns for them."""
    keep = np.setdiff1d(np.arange(len(mu0)), block)
    F = data.F[:, :, :-(len(block) // 5)]
    sub = Transitions(data.state, F, data.T, data.label, data.count, data.n_trajectories)
    res = fit_laplace(sub, kappa, kind, mu0=mu0[keep], nu0=nu0[keep],
                      starts=[s[keep] for s in starts], outcome_start=cold)
    z = log_evidence(sub, res, kappa, kind, mu0[keep], nu0[keep])
    mu = np.zeros(len(mu0))
    mu[keep] = res.mu
    cov = np.zeros((len(mu0), len(mu0)))
    cov[np.ix_(keep, keep)] = res.covariance
    nu = np.zeros(len(mu0))
    nu[keep] = res.nu
    def history() -> dict[str, np.ndarray]:
        h = res.path
        out = {"loglik": h["loglik"]}
        for k in ("mu", "nu"):
            out[k] = np.zeros((len(h[k]), len(mu0)))
            out[k][:, keep] = h[k]
        return out

    full = FitResult(mu=mu, nu=nu, loglik=res.loglik, iterations=res.iterations,
                     converged=res.converged, estimator=res.estimator,
                     likelihood=res.likelihood, seconds=res.seconds, history=history,
                     info=res.info, cov=cov)
    return full, z


def _block(cov: np.ndarray, b: np.ndarray) -> np.ndarray:
    c = np.asarray(cov, dtype=float)[np.ix_(b, b)]
    return 0.5 * (c + c.T)


def _psd(C: np.ndarray, floor: float = 1e-12) -> np.ndarray:
    lam, vec = np.linalg.eigh(C)
    return (vec * np.clip(lam, floor, None)) @ vec.T


def _gaussian(mu: np.ndarray, cov: np.ndarray, count: int, rng: np.random.Generator
              ) -> np.ndarray:
    """``count`` draws (count, d) from N(mu, cov), a semi-definite cov by its eigenvalues."""
    cov = 0.5 * (np.asarray(cov, dtype=float) + np.asarray(cov, dtype=float).T)
    try:
        L = np.linalg.cholesky(cov)
    except np.linalg.LinAlgError:
        lam, vec = np.linalg.eigh(cov)
        L = vec * np.sqrt(np.clip(lam, 0.0, None))
    return mu + rng.standard_normal((count, len(mu))) @ L.T


def _log_normal(x: np.ndarray, mean: np.ndarray, L: np.ndarray) -> np.ndarray:
    """log N(x; mean, L L^T) for rows x (m, d); L lower triangular, positive diagonal."""
    z = np.linalg.solve(L, (x - mean).T).T
    return (-0.5 * np.sum(z * z, axis=1) - np.sum(np.log(np.diag(L)))
            - 0.5 * x.shape[1] * np.log(2 * np.pi))


def _conditional(mu: np.ndarray, cov: np.ndarray, block: np.ndarray, m: np.ndarray
                 ) -> np.ndarray:
    """theta (..., W) with the weights ``block`` at m (..., |b|) and the others at their
    conditional mean given them, mu + cov[:, b] cov_bb^-1 (m - mu_b)."""
    gain = np.linalg.lstsq(_block(cov, block), np.asarray(cov)[block, :], rcond=None)[0]
    return mu + (m - mu[block]) @ gain
