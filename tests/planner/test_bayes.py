"""Robot1's plan before any data: the Bayes act over draws of robot2 (planner.bayes)."""

from __future__ import annotations

import dataclasses
import tomllib

import numpy as np
import pytest

from proactive.config import ScenarioError, apply_overrides, scenario_from_dict
from proactive.generate import generate_floor
from proactive.inference.fit import initial_belief
from proactive.inference.policy import softmax_policy
from proactive.planner import multi
from proactive.planner.bayes import bayes_act, bayes_plan
from proactive.planner.hypotheses import plan_start_value
from proactive.planner.multi import hypotheses_of, plan
from proactive.runs.assemble import multi_steps, run_scenario

PARKED = 6
"""A development-split corridor floor: robot2 parked on robot1's short way, which the plan
against the uniform prior policy waits next to for the whole first batch."""


def _floor(seed: int = PARKED, first_plan: str = "predictive", batches: int = 1):
    raw = apply_overrides(tomllib.loads(generate_floor(seed).toml),
                          [f'loop.first_plan="{first_plan}"', f"loop.batches={batches}"])
    return scenario_from_dict(raw, f"<generated {seed}>")


def _start_value(world, pi, q2, gamma):
    return plan_start_value(world.joint.kernel, q2, pi, world.R, gamma,
                            np.append(world.starts, 0.0))


@pytest.mark.parametrize("arm", [False, True], ids=["passive", "voi"])
def test_the_first_batch_by_the_bayes_act_goes_around_a_parked_robot2(arm):
    runs = {}
    for first in ("predictive", "bayes"):
        sc = _floor(first_plan=first)
        sc = dataclasses.replace(sc, loop=dataclasses.replace(sc.loop, active=arm))
        b = run_scenario(sc, None).batches[0]
        runs[first] = b["regret"] / b["oracle_value"]
    assert runs["predictive"] > 0.5  # the whole batch waits next to robot2
    assert runs["bayes"] < 0.1


def test_a_robot2_known_exactly_gives_the_oracles_plan():
    """With every draw the true robot2, the Bayes act is the optimal plan against it."""
    sc = _floor()
    steps = multi_steps(sc)
    w = steps.world
    pi0 = plan(w, steps.pi2_hat, sc.robot1)[0]
    q_true = w.joint.robot2_slots(w.pi2)
    best, info = bayes_act(w, q_true[None], np.ones(1), pi0, sc.robot1.gamma)
    oracle = steps.oracle.value
    assert _start_value(w, best, q_true, sc.robot1.gamma) == pytest.approx(oracle, abs=1e-6)
    assert _start_value(w, pi0, q_true, sc.robot1.gamma) < 0.5 * oracle
    assert info["chosen"] == 1


def test_the_bayes_act_weighs_its_draws():
    """Two robot2s, the true one and the uniform one: the weight decides which plan wins."""
    sc = _floor()
    steps = multi_steps(sc)
    w = steps.world
    pi0 = plan(w, steps.pi2_hat, sc.robot1)[0]
    q2 = np.stack([w.joint.robot2_slots(w.pi2), w.joint.robot2_slots(steps.pi2_hat)])
    toward_true = bayes_act(w, q2, np.array([0.99, 0.01]), pi0, sc.robot1.gamma)[0]
    toward_uniform = bayes_act(w, q2, np.array([0.0, 1.0]), pi0, sc.robot1.gamma)[0]
    assert not np.array_equal(toward_true, pi0)
    assert np.array_equal(toward_uniform, pi0)  # pi0 is optimal against the uniform one


def test_the_bayes_act_is_deterministic_and_never_worse_on_its_own_draws():
    sc = _floor()
    steps = multi_steps(sc)
    w = steps.world
    pi0 = plan(w, steps.pi2_hat, sc.robot1)[0]
    args = (w, steps.belief, pi0, sc.robot1.gamma, sc.inference.temperature)
    a, ia = bayes_plan(*args, np.random.default_rng(3))
    b, ib = bayes_plan(*args, np.random.default_rng(3))
    assert np.array_equal(a, b) and ia == ib
    assert ia["scores"][ia["chosen"]] == max(ia["scores"]) >= ia["scores"][0]


def test_the_beliefs_draws_cover_every_weight_stratified_by_component():
    sc = _floor()
    W = multi_steps(sc).belief.mu0.size
    belief = initial_belief(sc.inference, W)
    thetas, w = belief.draws(4000, np.random.default_rng(0))
    assert thetas.shape == (4000, W) and w.sum() == pytest.approx(1.0)
    counts = belief.allocation(4000)
    assert np.allclose(np.bincount(np.repeat(np.arange(len(counts)), counts),
                                   weights=w, minlength=len(counts)), belief.weights)
    own = np.setdiff1d(np.arange(W), belief.block)
    assert np.abs(thetas[:, own].std(axis=0) - sc.inference.nu0).max() < 0.06
    spike = np.repeat(np.arange(len(counts)), counts) == 0
    assert np.abs(thetas[spike][:, belief.block]).max() < 1e-6  # the spike: no reaction


@pytest.mark.parametrize("first", ["predictive", "bayes"])
def test_before_any_data_voi_weighs_the_bayes_acts_own_kind_of_draws(first, monkeypatch):
    """With the Bayes act as the first exploit plan, voi's first hypotheses draw robot2's
    own motion too (as the Bayes act's draws do); otherwise they hold it at the prior
    mean and draw only the reaction."""
    sc = _floor(first_plan=first)
    steps = multi_steps(sc)
    seen = []

    def spy(*args, **kw):
        seen.append(kw.get("every_weight", False))
        return hypotheses_of(*args, **kw)

    monkeypatch.setattr(multi, "hypotheses_of", spy)
    run_scenario(sc, None)
    assert seen == [first == "bayes"]  # one batch: before any data
    kappa, belief, w = sc.inference.temperature, steps.belief, steps.world
    own = np.setdiff1d(np.arange(belief.mu0.size), belief.block)
    held = belief.hypotheses(8, np.random.default_rng(0))[0]
    drawn = belief.draws(8, np.random.default_rng(0))[0]
    assert np.abs(held[:, own]).max() == 0.0  # the prior mean: a robot2 that wanders
    assert np.abs(drawn[:, own]).min(axis=0).max() > 0.0 and np.abs(drawn[:, own]).max() > 0.5
    hyp = hypotheses_of(w, belief, 8, kappa, np.random.default_rng(0), every_weight=True)
    assert len(hyp.keys) == 8 and hyp.weights.sum() == pytest.approx(1.0)
    q2 = np.stack([w.joint.robot2_slots(softmax_policy(w.F, th, kappa)) for th in drawn])
    assert np.array_equal(hyp.q2, q2)


def test_first_plan_is_checked():
    with pytest.raises(ScenarioError, match="first_plan"):
        _floor(first_plan="maybe")
