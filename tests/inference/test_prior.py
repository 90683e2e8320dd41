"""The interaction weights' correlated prior: a strength of reaction a kernel's five
actions share (inference.prior), in the fit, the evidence and the hypotheses."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from proactive.inference.belief import log_evidence
from proactive.inference.fit import initial_belief, interaction_block, update_belief
from proactive.inference.laplace import fit_laplace
from proactive.inference.likelihood import derivatives
from proactive.inference.prior import Coupling
from tests.inference.test_belief import NEXT, _data, _scenario


def _prior(sc, widths=(0.0, 1.0, 3.0, 10.0, 30.0), shared=(), rho=0.99):
    """sc with the independent components ``widths`` and the shared-strength ``shared``."""
    return dataclasses.replace(sc, inference=dataclasses.replace(
        sc.inference, reaction_widths=widths, shared_widths=shared, shared_correlation=rho))


def test_the_factor_gives_each_weight_its_width_and_rho_within_a_kernel_only():
    nu0 = np.arange(1.0, 16.0)
    c = Coupling(np.arange(5, 15), 0.7)
    L = c.factor(nu0)
    cov = L @ L.T
    assert np.allclose(np.diag(cov), nu0 ** 2)
    corr = cov / np.outer(nu0, nu0)
    assert np.allclose(corr[5:10, 5:10][~np.eye(5, dtype=bool)], 0.7)
    assert np.allclose(corr[5:10, 10:15], 0.0) and np.allclose(corr[:5, 5:], 0.0)
    assert np.allclose(c.precision(nu0) @ cov, np.eye(15))


def test_the_coupled_evidence_is_the_laplace_formula():
    """log Z = L(theta*) + log N(theta*; mu0, Sigma) + W/2 log 2 pi - 1/2 log det H, H the
    negative log posterior's Hessian: written out with Sigma's own inverse and
    determinant, not the factor the code uses."""
    sc = _scenario(reaction=-4.0)
    world, data = _data(sc, robot1_cell=NEXT, trajectories=4)
    W = world.F.shape[1] * world.F.shape[2]
    b = np.arange(W - 5, W)
    mu0, nu0 = np.zeros(W), np.full(W, 1.0)
    nu0[b] = 3.0
    c = Coupling(b, 0.8)
    res = fit_laplace(data, 0.5, "exact", mu0=mu0, nu0=nu0, coupling=c)
    L, _, Hl = derivatives(data, res.mu, 0.5, "exact")
    Sigma = np.diag(nu0 ** 2)
    Sigma[np.ix_(b, b)] = 9.0 * (0.8 + 0.2 * np.eye(5))
    P = np.linalg.inv(Sigma)
    d = res.mu - mu0
    log_prior = -0.5 * d @ P @ d - 0.5 * np.linalg.slogdet(2 * np.pi * Sigma)[1]
    H = -Hl + P
    want = L + log_prior + 0.5 * W * np.log(2 * np.pi) - 0.5 * np.linalg.slogdet(H)[1]
    assert log_evidence(data, res, 0.5, "exact", mu0, nu0, c) == pytest.approx(want, abs=1e-8)
    assert np.allclose(res.covariance, np.linalg.inv(H))


def test_a_reaction_seen_by_one_move_is_shared_with_the_others():
    """robot1 stays north of robot2, which flees: the data weigh the mobile weights of the
    moves robot2 makes, and the coupled prior carries the strength to the others -- the
    independent prior leaves them near 0."""
    sc = _scenario(reaction=-6.0)
    _, data = _data(sc, robot1_cell=NEXT, trajectories=3)
    W = data.F.shape[1] * data.F.shape[2]
    b = interaction_block(sc.inference, W)

    def top(s):
        return update_belief(data, s.inference, np.random.default_rng(0), None).top

    apart = top(_prior(sc))
    shared = top(_prior(sc, widths=(0.0,), shared=(1.0, 3.0, 10.0, 30.0), rho=0.9))
    assert apart.rho == 0.0 and shared.rho == 0.9
    apart, shared = apart.fit.mu[b], shared.fit.mu[b]
    assert np.all(shared < 0)
    assert shared.max() < apart.max() - 0.5  # the least-seen weight moves towards the rest
    assert np.ptp(shared) < np.ptp(apart)


def test_the_default_mixture_is_the_independent_one_and_the_shared_strength_components():
    """Adding the shared-strength components leaves the independent ones' fits as they
    were, bit for bit: only the posterior weights are shared out among more components."""
    sc = _scenario(reaction=-6.0)
    _, data = _data(sc, robot1_cell=NEXT, trajectories=3)
    both = update_belief(data, sc.inference, np.random.default_rng(0), None)
    apart = update_belief(data, _prior(sc).inference, np.random.default_rng(0), None)
    assert [c.width for c in both.components] == [0.0, 1.0, 3.0, 10.0, 30.0, 3.0, 10.0, 30.0]
    assert [c.rho for c in both.components] == [0.0] * 5 + [0.99] * 3
    assert all(apart.coupling(c) is None for c in apart.components)
    for x, y in zip(apart.components, both.components[:5], strict=True):
        assert np.array_equal(x.fit.mu, y.fit.mu) and x.log_evidence == y.log_evidence
    # the strength is seen on every move: the shared components explain it best
    assert both.weights[5:].sum() > 0.5
    assert np.isclose(both.weights.sum(), 1.0)


def test_a_robot2_that_reacts_move_by_move_differently_keeps_the_independent_components():
    """robot2 flees on some moves and not on others (weights -6 and +6 alternating): no
    shared strength explains it, and the evidence moves the weight off the shared
    components."""
    sc = _scenario(reaction=-6.0)
    sc = dataclasses.replace(sc, robot2=dataclasses.replace(
        sc.robot2, mobile_theta=(-6.0, 6.0, -6.0, 6.0, -6.0)))
    _, data = _data(sc, robot1_cell=NEXT, steps=10, trajectories=60, walk=True)
    belief = update_belief(data, sc.inference, np.random.default_rng(0), None)
    assert belief.weights[5:].sum() < 0.1
    assert belief.top.rho == 0.0


def test_the_prior_beliefs_hypotheses_carry_the_correlation():
    sc = _prior(_scenario(reaction=-6.0), shared=(30.0,), rho=0.6)
    W = 5 * (21 + 1)
    belief = initial_belief(sc.inference, W)
    thetas, w, keys = belief.hypotheses(40_000, np.random.default_rng(1), exact=False)
    b = belief.block
    shared = np.array([belief.components[k[0]].rho > 0 for k in keys])
    corr = np.corrcoef(thetas[shared][:, b].T)
    assert np.abs(corr[~np.eye(5, dtype=bool)] - 0.6).max() < 0.05
    apart = np.array([belief.components[k[0]].width == 30.0 for k in keys]) & ~shared
    corr = np.corrcoef(thetas[apart][:, b].T)
    assert np.abs(corr[~np.eye(5, dtype=bool)]).max() < 0.05


def test_the_exact_posteriors_resampling_with_a_coupled_prior_and_no_data_is_the_prior():
    """Importance resampling weighs the prior proposals by the coupled prior density: with
    data that say nothing of the reaction (robot1 far), the resampled interaction weights
    keep the prior's correlation."""
    sc = _prior(_scenario(reaction=-6.0), shared=(3.0,), rho=0.6)
    _, data = _data(sc, robot1_cell=0, steps=1, trajectories=2)
    belief = update_belief(data, sc.inference, np.random.default_rng(0), None)
    thetas, _, keys = belief.hypotheses(4000, np.random.default_rng(2), exact=True)
    b = belief.block
    shared = np.array([belief.components[k[0]].rho > 0 for k in keys])
    corr = np.corrcoef(thetas[shared][:, b].T)
    assert corr[~np.eye(5, dtype=bool)].mean() > 0.4

