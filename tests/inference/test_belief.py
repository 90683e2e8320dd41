"""Robot1's belief over robot2's reaction: the scale mixture, its evidence and hypotheses."""

from __future__ import annotations

import numpy as np
import pytest

import proactive
from proactive.inference.belief import log_evidence
from proactive.inference.data import joint_transitions
from proactive.inference.fit import initial_belief, update_belief
from proactive.inference.laplace import fit_laplace
from proactive.runs.assemble import multi_world
from proactive.sim.grid import NORTH

ROBOT2, NEXT, FAR = 10, 3, 0
"""robot2's cell (row 1, col 3), the cell north of it, a corner 4 moves away."""


def _scenario(reaction: float, seed: int = 0) -> proactive.Scenario:
    """A 3x7 floor, robot2 parked in the middle (ROBOT2), repelled from robot1 by
    ``reaction`` (a weight on every action)."""
    return proactive.Scenario(
        seed=seed,
        floor=proactive.Floor(rows=3, cols=7, slip=0.0),
        robot2=proactive.Robot2(policy="reactive", goal=ROBOT2, start=ROBOT2, temperature=0.3,
                                mobile_sigma=1.0, mobile_theta=(reaction,) * 5),
        robot1=proactive.Robot1(start=1, goal=0),
        inference=proactive.Inference(kernels="all", mobile_sigma=1.0, temperature=0.5),
        loop=proactive.Loop(algorithm="multi", batches=1, trajectories=20, length=6))


def _data(sc, robot1_cell: int, steps: int = 6, trajectories: int = 20, walk: bool = False):
    """robot2's transitions, robot2 starting on its goal, with robot1 starting on
    ``robot1_cell`` and staying there (or walking at random: ``walk``)."""
    world = multi_world(sc)
    n = world.floor.n
    pi1 = np.full((world.joint.S, 5), 0.2) if walk else np.eye(5)[np.zeros(world.joint.S, int)]
    starts = np.stack([np.full(trajectories, robot1_cell), np.full(trajectories, ROBOT2)],
                      axis=1)
    roll = world.backend.rollout_joint(pi1, world.pi2, starts, steps,
                                       np.random.default_rng(sc.seed))
    assert n == 21
    return world, joint_transitions(world.floor, world.F, roll.states, roll.collision_step)


def _belief(sc, data):
    return update_belief(data, sc.inference, np.random.default_rng(0), None)


def test_a_robot2_seen_reacting_strongly_moves_the_weight_to_wide_components():
    sc = _scenario(reaction=-6.0)
    _, data = _data(sc, robot1_cell=NEXT)  # robot1 north of robot2: robot2 flees
    belief = _belief(sc, data)
    widths = np.array([c.width for c in belief.components])
    assert belief.weights[widths >= 3].sum() > 0.9
    assert belief.weights[widths == 0].sum() < 1e-3


def test_a_robot2_seen_ignoring_robot1_moves_the_weight_to_the_spike():
    sc = _scenario(reaction=0.0)
    _, data = _data(sc, robot1_cell=NEXT, steps=10, trajectories=60, walk=True)
    belief = _belief(sc, data)
    assert belief.top.width == 0.0
    assert belief.weights[0] > 0.5
    # the wider a component, the less a robot2 that ignores robot1 supports it (the
    # independent components, then the shared-strength ones)
    apart = [c.rho == 0.0 for c in belief.components]
    assert np.all(np.diff(belief.weights[apart]) < 0)
    assert np.all(np.diff(belief.weights[np.logical_not(apart)]) < 0)


def test_without_a_look_the_weights_stay_at_the_prior():
    sc = _scenario(reaction=-6.0)
    _, data = _data(sc, robot1_cell=FAR, steps=1)  # the kernel 3 moves away is 0.01
    belief = _belief(sc, data)
    prior = initial_belief(sc.inference, belief.components[0].fit.mu.size)
    equal = 1.0 / len(prior.components)
    assert np.allclose(prior.weights, equal)
    assert np.abs(belief.weights - equal).max() < 0.02


def test_the_laplace_evidence_of_a_gaussian_model_is_exact():
    """For the outcome likelihood of one step with a flat softmax, the evidence is a 1-D
    integral; Laplace is close when the prior is narrow relative to the curvature, and
    for a prior width -> 0 the evidence tends to the likelihood at the prior mean."""
    sc = _scenario(reaction=-6.0)
    world, data = _data(sc, robot1_cell=NEXT)
    W = world.F.shape[1] * world.F.shape[2]
    mu0 = np.zeros(W)
    tiny = np.full(W, 1e-6)
    res = fit_laplace(data, 0.5, "exact", mu0=mu0, nu0=tiny)
    from proactive.inference.likelihood import loglik
    assert log_evidence(data, res, 0.5, "exact", mu0, tiny) == pytest.approx(
        float(loglik(data, mu0, 0.5, "exact")), abs=1e-3)


def test_hypotheses_reproduce_the_mixtures_mean_and_covariance():
    sc = _scenario(reaction=-2.0)
    _, data = _data(sc, robot1_cell=NEXT, trajectories=3)
    belief = _belief(sc, data)
    thetas, w, _ = belief.hypotheses(20_000, np.random.default_rng(3), exact=False)
    assert w.sum() == pytest.approx(1.0)
    b = belief.block
    mean = sum(c.weight * c.fit.mu[b] for c in belief.components)
    second = sum(c.weight * (c.fit.covariance[np.ix_(b, b)] + np.outer(c.fit.mu[b], c.fit.mu[b]))
                 for c in belief.components)
    cov = second - np.outer(mean, mean)
    got = w @ thetas[:, b]
    got_cov = (thetas[:, b] - got).T @ ((thetas[:, b] - got) * w[:, None])
    scale = np.sqrt(np.diag(cov)).max()
    assert np.abs(got - mean).max() < 0.05 * scale
    assert np.abs(got_cov - cov).max() < 0.1 * np.abs(cov).max()


def test_every_component_of_weight_draws_a_hypothesis_even_a_small_one():
    sc = _scenario(reaction=-6.0)
    _, data = _data(sc, robot1_cell=NEXT)
    belief = _belief(sc, data)
    counts = belief.allocation(8)
    assert counts.sum() == 8
    kept = belief.weights >= 1e-3
    assert np.all(counts[kept] >= 1) and np.all(counts[~kept] == 0)
    thetas, w, keys = belief.hypotheses(8, np.random.default_rng(0))
    assert len(keys) == 8 and keys == sorted(keys)
    assert len(thetas) == 8 and w.sum() == pytest.approx(1.0)
    # the weights of a component's draws add up to the component's weight
    first = int(np.flatnonzero(kept)[0])
    assert w[: counts[first]].sum() == pytest.approx(
        belief.weights[first] / belief.weights[kept].sum())
    # fewer hypotheses than kept components: the heaviest ones draw
    assert np.array_equal(np.flatnonzero(belief.allocation(1)), [int(np.argmax(belief.weights))])


def test_the_predictive_policy_mixes_the_components():
    sc = _scenario(reaction=-6.0)
    world, data = _data(sc, robot1_cell=NEXT, trajectories=2)
    belief = _belief(sc, data)
    pi = belief.policy(world.F)
    assert np.allclose(pi.sum(axis=1), 1.0)
    s = NEXT * 21 + ROBOT2  # robot1 north of robot2
    from proactive.inference.policy import softmax_policy
    parts = [c.weight * softmax_policy(world.F, c.fit.mu, 0.5)[s] for c in belief.components]
    assert np.allclose(pi[s], np.sum(parts, axis=0))
    assert pi[s, NORTH] < 0.1  # robot2 does not step into robot1


def test_a_warm_fit_that_finds_no_maximum_is_refitted_cold(monkeypatch):
    # the second batch's fit starts from the first one's MAPs; where such a start reaches
    # no maximum (FitError) the component is refitted as the first fit does, not the run ended
    import proactive.inference.belief as belief_module
    from proactive.inference.result import FitError

    sc = _scenario(reaction=-6.0)
    _, data = _data(sc, robot1_cell=NEXT)
    first = _belief(sc, data)  # a first fit: cold, from the outcome fit and the prior mean

    def warm_fails(*args, outcome_start=True, **kw):
        if not outcome_start:
            raise FitError("laplace: no maximum from this start")
        return fit_laplace(*args, outcome_start=outcome_start, **kw)

    monkeypatch.setattr(belief_module, "fit_laplace", warm_fails)
    again = update_belief(data, sc.inference, np.random.default_rng(0), first)
    assert np.allclose(again.weights, first.weights, atol=1e-6)
