"""Robot1's task measured exactly: policy values against rollouts, regret against the
oracle, occupancy and the decision-relevant error."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from proactive.planner.evaluation import decision_error, task_oracle
from proactive.planner.multi import plan
from proactive.runs.assemble import multi_world, run_scenario
from proactive.sim.joint import joint_rollout
from tests.planner.test_multi import scenario

SLIPPY = {"slip": 0.2}


@pytest.fixture(scope="module")
def world_and_oracle():
    sc = scenario(floor=SLIPPY)
    w = multi_world(sc)
    return sc, w, task_oracle(w, sc.robot1)


def _random_policy(rng, S):
    p = rng.random((S, 5)) ** 3
    return p / p.sum(axis=1, keepdims=True)


def _rollout_returns(sc, w, pi1, rng, D: int = 40_000, T: int = 160):
    """(mean, standard error) of robot1's discounted return over D rollouts of T steps
    (gamma^T ~ 5e-8), the rollout and its joint states (D, T)."""
    g = sc.robot1.gamma
    starts = np.stack(w.joint.split(rng.choice(len(w.starts), D, p=w.starts)), axis=1)
    roll = joint_rollout(w.joint, pi1, w.pi2, starts, T, rng)
    s = w.joint.index(roll.states[:, :-1, 0], roll.states[:, :-1, 1])
    alive = (roll.collision_step[:, None] < 0) | (
        np.arange(T)[None] <= roll.collision_step[:, None])
    returns = ((w.R[s, roll.actions1] * alive) * g ** np.arange(T)).sum(axis=1)
    return returns.mean(), returns.std() / np.sqrt(D), roll, s


def test_value_matches_the_mean_discounted_return_of_rollouts(world_and_oracle):
    sc, w, oracle = world_and_oracle
    rng = np.random.default_rng(3)
    pi1 = _random_policy(rng, w.joint.S)
    exact = oracle.value_of(pi1)
    mean, se, _, _ = _rollout_returns(sc, w, pi1, rng)
    assert exact == pytest.approx(mean, abs=4 * se)
    assert se < 0.05 * max(exact, 0.1)  # the check has power


def test_planning_with_the_true_policy_has_zero_regret(world_and_oracle):
    sc, w, oracle = world_and_oracle
    pi1, V, _ = plan(w, w.pi2, sc.robot1)  # VI, as the oracle
    value, regret = oracle.regret(pi1)
    assert regret == pytest.approx(0.0, abs=1e-8)
    assert value == pytest.approx(oracle.value) and oracle.value > 0.5


@settings(max_examples=25, deadline=None)
@given(st.integers(0, 10_000))
def test_regret_is_never_negative(seed):
    sc, w, oracle = _CACHE.setdefault("o", _build())
    pi1 = _random_policy(np.random.default_rng(seed), w.joint.S)
    assert oracle.regret(pi1)[1] >= -1e-9


@settings(max_examples=10, deadline=None)
@given(st.integers(0, 10_000))
def test_state_losses_sum_to_the_regret_and_vanish_for_the_oracle(seed):
    sc, w, oracle = _CACHE.setdefault("o", _build())
    pi1 = _random_policy(np.random.default_rng(seed), w.joint.S)
    loss, d = oracle.losses(pi1)
    assert loss.min() >= -1e-12 and d.sum() == pytest.approx(1.0)
    assert loss.sum() == pytest.approx(oracle.regret(pi1)[1], rel=1e-8, abs=1e-10)
    # a plan that differs from the oracle's in one visited state loses there only
    s = int(np.argmax(oracle.occupancy[:-1]))
    worse = oracle.pi.copy()
    worse[s] = np.roll(worse[s], 1)
    loss, _ = oracle.losses(worse)
    assert loss[s] > 0 and np.delete(loss, s).max() == pytest.approx(0.0, abs=1e-12)
    assert oracle.losses(oracle.pi)[0].max() == pytest.approx(0.0, abs=1e-9)


_CACHE: dict = {}


def _build():
    sc = scenario(floor=SLIPPY)
    w = multi_world(sc)
    return sc, w, task_oracle(w, sc.robot1)


def test_occupancy_is_a_distribution_of_the_oracles_visits(world_and_oracle):
    sc, w, oracle = world_and_oracle
    d = oracle.occupancy
    assert d.min() >= -1e-15 and d.sum() == pytest.approx(1.0)
    # robot1 spends most of its discounted time at its goal, never in unoccupiable states
    s1, _ = w.joint.split(np.arange(w.joint.n ** 2))
    assert d[: w.joint.n ** 2][s1 == sc.robot1.goal].sum() > 0.3
    assert d[: w.joint.n ** 2][~w.joint.occupiable].sum() == pytest.approx(0.0, abs=1e-12)


def test_decision_error_is_zero_for_the_truth_and_a_weighted_total_variation(world_and_oracle):
    sc, w, oracle = world_and_oracle
    assert decision_error(oracle, w.pi2, w.pi2, w.scored) == 0.0
    uniform = np.full_like(w.pi2, 0.2)
    e = decision_error(oracle, w.pi2, uniform, w.scored)
    tv = 0.5 * np.abs(w.pi2 - uniform).sum(axis=1)
    assert 0.0 < e <= 1.0 and tv[w.scored].min() <= e <= tv[w.scored].max()
    # only where the oracle goes: on a floor without slips, changing pi2_hat where the
    # oracle never goes (d* = 0) does not move it
    sc0 = scenario(robot2={"start": "uniform"})
    w0 = multi_world(sc0)
    o0 = task_oracle(w0, sc0.robot1)
    unvisited = np.flatnonzero((o0.occupancy[: len(w0.pi2)] == 0) & w0.scored)
    assert len(unvisited) > 0
    other = w0.pi2.copy()
    other[unvisited] = 0.2
    assert decision_error(o0, w0.pi2, other, w0.scored) == 0.0


def test_every_batch_records_its_task_value_and_regret():
    out = run_scenario(scenario(loop={"active": False}), algorithm="multi")
    for b in out.batches:
        assert b["regret"] == pytest.approx(b["oracle_value"] - b["value"])
        assert b["regret"] >= -1e-9 and 0 <= b["decision_error"] <= 1
    assert len({b["oracle_value"] for b in out.batches}) == 1


def test_a_switching_plan_is_valued_exactly_and_rolls_out_as_it_is_valued(world_and_oracle):
    from proactive.planner.hypotheses import look_states
    from proactive.sim.rollout import SwitchingPolicy

    sc, w, oracle = world_and_oracle
    rng = np.random.default_rng(5)
    first = np.eye(5)[rng.integers(0, 5, w.joint.S)]  # a random deterministic plan
    after = oracle.pi  # the oracle's
    trigger = look_states(w)
    never = SwitchingPolicy(first, after, np.zeros_like(trigger))
    always = SwitchingPolicy(first, after, np.ones_like(trigger))
    assert oracle.value_of(never) == pytest.approx(oracle.value_of(first), abs=1e-10)
    V_after = oracle.evaluator.value(oracle.R, oracle.gamma, after)
    P = oracle.evaluator.transitions(first)
    one_step = (first * oracle.R).sum(axis=1) + oracle.gamma * (P @ V_after)
    assert oracle.value_of(always) == pytest.approx(float(oracle.start @ one_step), abs=1e-10)
    plan = SwitchingPolicy(first, after, trigger)
    exact = oracle.value_of(plan)
    assert exact > oracle.value_of(first) + 0.2  # the switch matters here
    mean, se, roll, s = _rollout_returns(sc, w, plan, rng)
    assert exact == pytest.approx(mean, abs=4 * se)
    # every trajectory acts by first up to and including its first step from a trigger
    # state, by after from the next step on
    looked = trigger[s]
    switched = (np.cumsum(looked, axis=1) - looked) > 0
    want = np.where(switched, after[s].argmax(axis=-1), first[s].argmax(axis=-1))
    T = s.shape[1]
    moving = np.arange(T)[None] < np.where(roll.collision_step < 0, T, roll.collision_step)[:, None]
    assert (roll.actions1[moving] == want[moving]).all()
    assert switched[:, -1].mean() > 0.2 and (~switched[:, -1]).mean() > 0.01


def _rollout_goal_share(sc, w, pi1, rng, T: int, D: int = 40_000):
    """(mean, standard error) of the share of D rollouts of T steps that reach robot1's
    goal before any collision (planner.multi's count)."""
    from proactive.planner.multi import _goal_reached

    starts = np.stack(w.joint.split(rng.choice(len(w.starts), D, p=w.starts)), axis=1)
    roll = joint_rollout(w.joint, pi1, w.pi2, starts, T, rng)
    r = _goal_reached(roll.states, roll.collision_step, sc.robot1.goal).astype(float)
    return r.mean(), r.std() / np.sqrt(D)


def test_goal_reach_is_the_exact_share_of_rollouts_that_reach_the_goal(world_and_oracle):
    from proactive.planner.hypotheses import look_states
    from proactive.sim.rollout import SwitchingPolicy

    sc, w, oracle = world_and_oracle
    rng = np.random.default_rng(7)
    T = 2 * sc.loop.length
    pi_random = _random_policy(rng, w.joint.S)
    first = np.eye(5)[rng.integers(0, 5, w.joint.S)]
    plan = SwitchingPolicy(first, oracle.pi, look_states(w))
    reach = {name: oracle.goal_reach(pi, T) for name, pi in
             (("oracle", oracle.pi), ("random", pi_random), ("switching", plan))}
    for name, pi in (("oracle", oracle.pi), ("random", pi_random), ("switching", plan)):
        mean, se = _rollout_goal_share(sc, w, pi, rng, T)
        assert reach[name] == pytest.approx(mean, abs=4 * se + 1e-12), name
    # the cases differ by far more than the check's resolution, and the switch matters
    assert reach["oracle"] > reach["switching"] + 0.3 > reach["random"] + 0.6
    assert reach["switching"] > oracle.goal_reach(first, T) + 0.3
    # monotone in the length; a start on the goal reaches it at step 0
    at_start = oracle.goal_reach(oracle.pi, 0)
    assert at_start == pytest.approx(oracle.start[oracle.goal].sum())
    assert at_start < oracle.goal_reach(oracle.pi, T)
    assert oracle.goal_reach(oracle.pi, T) <= oracle.goal_reach(oracle.pi, T + 5) <= 1.0


def test_every_batch_records_its_exact_goal_probability():
    sc = scenario(floor=SLIPPY, loop={"active": False, "first_plan": "predictive"})
    out = run_scenario(sc, algorithm="multi")
    w = multi_world(sc)
    oracle = task_oracle(w, sc.robot1)
    for b in out.batches:
        assert 0.0 <= b["goal_probability"] <= 1.0
    # passive robot1 follows its plan against pi2_hat (the thesis's first plan, against the
    # prior's predictive policy): recompute the first batch's
    pi1, _, _ = plan(w, np.full_like(w.pi2, 0.2), sc.robot1)
    assert out.batches[0]["goal_probability"] == pytest.approx(
        oracle.goal_reach(pi1, sc.loop.length))
