"""Value of information: the gate, the candidates, the probes, the filters, and the loop."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import proactive
from proactive.inference.belief import Belief, Component
from proactive.inference.fit import initial_belief
from proactive.inference.policy import softmax_policy
from proactive.inference.result import FitResult
from proactive.planner.hypotheses import goal_reach_under, look_states, plan_value
from proactive.planner.multi import hypotheses_of, plan, probe_counts, rule_of, task_of
from proactive.planner.voi import (
    PROBES,
    Exploit,
    Glance,
    Look,
    goal_reach,
    look_plan,
    probe_sizes,
    safest_best,
    value_of_information,
)
from proactive.runs.assemble import multi_world, run_scenario
from proactive.sim.rollout import SwitchingPolicy
from tests.planner.test_multi import scenario


def _corridor(**overrides):
    """corridor-bay (robot2 parked in the corridor, giving way into the bay when robot1
    comes close) with ``overrides``: its scenario, world and prior belief."""
    sc = proactive.load_scenario("corridor-bay", overrides=overrides)
    w = multi_world(sc)
    return sc, w, initial_belief(sc.inference, w.F.shape[1] * w.F.shape[2])


def _decide(sc, w, belief, *, hypotheses=8, batches_left=29, seed=0):
    """voi's decision for batch 1 of ``sc`` with ``belief``; the exploit plan."""
    kappa = sc.inference.temperature
    pi2_hat = belief.policy(w.F)
    pi0, _, _ = plan(w, pi2_hat, sc.robot1)
    rng = np.random.default_rng(seed)
    hyp = hypotheses_of(w, belief, hypotheses, kappa, rng)
    exploit = Exploit(pi0, w.joint.robot2_slots(pi2_hat),
                      lambda: look_plan(w, pi2_hat, sc.robot1.gamma))
    task = task_of(w, sc.robot1.gamma, sc.loop)
    return value_of_information(w, hyp, task, exploit, rule_of(sc.loop),
                                batches_left=batches_left, rng=rng), pi0


def _point_mass(belief: Belief) -> Belief:
    """The belief's top component with a zero covariance: robot2 known exactly."""
    c = belief.components[-1]
    fit = FitResult(mu=c.fit.mu, nu=np.zeros_like(c.fit.nu), loglik=0.0, iterations=0,
                    converged=True, estimator="prior", likelihood="exact",
                    cov=np.zeros((len(c.fit.mu),) * 2))
    return dataclasses.replace(belief, components=(Component(c.width, fit, c.nu0, 0.0, 1.0),))


def test_voi_is_zero_for_a_point_mass_belief():
    sc, w, belief = _corridor()
    choice, pi0 = _decide(sc, w, _point_mass(belief))
    assert choice.evpi == pytest.approx(0.0, abs=1e-12) and not choice.explored
    assert choice.plans == [(pi0, 5)]


def test_voi_is_zero_where_no_hypothesis_changes_the_plan():
    # a wall of shelves between the robots: whatever robot2's reaction, it never meets
    # robot1, so no hypothesis changes robot1's plan
    sc = scenario(floor={"rows": 3, "cols": 3, "shelves": [1, 4, 7], "slip": 0.0},
                  robot1={"start": 6, "goal": 0}, robot2={"start": 2, "goal": 8},
                  inference={"kernels": [0, 2, 6, 8]})
    w = multi_world(sc)
    belief = initial_belief(sc.inference, w.F.shape[1] * w.F.shape[2])
    choice, _ = _decide(sc, w, belief, hypotheses=12)
    assert choice.evpi == pytest.approx(0.0, abs=1e-9) and not choice.explored


def test_voi_without_a_mobile_kernel_never_explores():
    sc = scenario(inference={"mobile_kernel": False}, robot2={"policy": "goal", "start": 6},
                  loop={"exploration": "voi", "batches": 2})
    out = run_scenario(sc, algorithm="multi")
    assert not any(b["explored"] for b in out.batches)


def test_at_the_prior_a_corridor_robot1_has_never_looked_into_is_worth_a_look():
    sc, w, belief = _corridor()
    choice, pi0 = _decide(sc, w, belief)
    assert choice.evpi > 0 and choice.explored
    m, probe = choice.option[1], choice.plans[-1][0]
    assert 1 <= m <= probe_counts(sc.loop, 5)[-1] == 2  # exploit_share 0.6 keeps 3 of 5
    assert choice.plans[0] == (pi0, 5 - m)
    assert isinstance(probe, SwitchingPolicy) and np.array_equal(probe.after, pi0)


def test_safest_best_takes_the_best_option_whose_probes_cost_the_goal_at_most_the_drop():
    scores = {(0, 0): (1.0, 0.0), (1, 1): (3.0, 0.1), (1, 2): (4.0, 0.2), (2, 1): (2.0, 0.1)}
    G = np.array([[0.9, 0.4, 0.9],    # hypothesis 0: probe 1 loses half the goal
                  [0.8, 0.8, 0.7]])   # hypothesis 1: probe 2 loses a tenth
    assert safest_best(scores, G, 5, 1.0) == (1, 2)  # no limit binds
    assert safest_best(scores, G, 5, 0.1) == (1, 1)  # 1/5 x 0.5 = 0.1; 2/5 x 0.5 too much
    assert safest_best(scores, G, 5, 0.05) == (2, 1)  # 1/5 x 0.1 = 0.02
    assert safest_best(scores, G, 5, 0.0) == (0, 0)  # the exploit batch always qualifies


def test_goal_drop_bounds_the_probes_cost_to_the_goal_under_every_hypothesis():
    sc, w, belief = _corridor()
    kappa, D = sc.inference.temperature, sc.loop.trajectories
    task = task_of(w, sc.robot1.gamma, sc.loop)
    pi2_hat = belief.policy(w.F)
    pi0, _, _ = plan(w, pi2_hat, sc.robot1)
    exploit = Exploit(pi0, w.joint.robot2_slots(pi2_hat),
                      lambda: look_plan(w, pi2_hat, sc.robot1.gamma))

    def decide(drop):
        rng = np.random.default_rng(0)
        hyp = hypotheses_of(w, belief, 8, kappa, rng)
        rule = dataclasses.replace(rule_of(sc.loop), goal_drop=drop)
        choice = value_of_information(w, hyp, task, exploit, rule, batches_left=29, rng=rng)
        if not choice.explored:
            return choice, 0.0
        G = goal_reach(w, hyp, [pi0, choice.plans[-1][0]], task)
        return choice, float((choice.option[1] / D * (G[:, 0] - G[:, 1])).max())

    free, cost = decide(None)
    assert free.explored and cost > 0.015  # the unbounded probes cost some robot2 its goal
    for drop in (0.01, 0.0):
        bounded, c = decide(drop)
        assert c <= drop + 1e-12
        assert bounded.option != free.option


def test_probes_plan_look_and_glance():
    sc, w, _ = _corridor()
    look = look_states(w)
    rng = np.random.default_rng(0)
    cand = np.eye(5)[rng.integers(0, 5, w.joint.S)]
    exploit = np.eye(5)[rng.integers(0, 5, w.joint.S)]
    assert PROBES["plan"].policy(cand, exploit, look) is cand
    lk = Look().policy(cand, exploit, look)
    assert np.array_equal(lk.first, cand) and np.array_equal(lk.after, exploit)
    gl = Glance().policy(cand, exploit, look)
    # a glance's step from next to robot2 is already the exploit plan's
    assert np.array_equal(gl.first[look], exploit[look])
    assert np.array_equal(gl.first[~look], cand[~look]) and np.array_equal(gl.trigger, look)


def test_look_states_are_the_ordered_neighbours_and_the_look_plan_goes_there():
    sc, w, belief = _corridor()
    look = look_states(w)
    n, cols = w.floor.n, w.floor.grid.cols
    s1, s2 = np.divmod(np.flatnonzero(look), n)
    assert (np.abs(s1 // cols - s2 // cols) + np.abs(s1 % cols - s2 % cols) == 1).all()
    assert not look[-1]
    q2 = w.joint.robot2_slots(w.pi2)
    start = np.append(w.starts, 0.0)
    # robot1 starts 3 cells from robot2 parked in the corridor: against robot2's policy the
    # look plan stands next to it in 2 steps (unless it gave way already); against the
    # prior's, a robot2 that wanders at random, it waits for robot2 to come (stepping
    # towards it could collide)
    pi = look_plan(w, w.pi2, sc.robot1.gamma)
    assert goal_reach_under(w.joint.kernel, q2, pi, start, look, 2) > 0.8
    wary = look_plan(w, belief.policy(w.F), sc.robot1.gamma)
    assert goal_reach_under(w.joint.kernel, q2, wary, start, look, 2) < 0.01


def test_probe_sizes_and_the_exploit_share_cap():
    assert probe_sizes(5) == [1, 2, 4, 5] and probe_sizes(1) == [1]
    loop = proactive.Loop(algorithm="multi", trajectories=5)
    assert probe_counts(loop, 5) == [1, 2]
    assert probe_counts(dataclasses.replace(loop, exploit_share=0.0), 5) == [1, 2, 4, 5]
    assert probe_counts(dataclasses.replace(loop, exploit_share=1.0), 5) == []
    assert probe_counts(dataclasses.replace(loop, probes=1), 5) == [1]
    assert probe_counts(dataclasses.replace(loop, probes=0, exploit_share=0.0), 5) == [5]


def test_goal_reach_under_robot2s_true_moves_is_the_oracles():
    from proactive.planner.evaluation import task_oracle

    sc, w, belief = _corridor()
    oracle = task_oracle(w, sc.robot1)
    q2 = w.joint.robot2_slots(w.pi2)
    start = np.append(w.starts, 0.0)
    pi0, _, _ = plan(w, belief.policy(w.F), sc.robot1)
    switching = SwitchingPolicy(oracle.pi, pi0, look_states(w))
    for pi in (oracle.pi, pi0, switching):
        for T in (3, 6, 12):
            assert goal_reach_under(w.joint.kernel, q2, pi, start, w.goal_states, T) == \
                pytest.approx(oracle.goal_reach(pi, T), abs=1e-12)


def test_large_floors_evaluate_by_bicgstab_to_the_lus_values(monkeypatch):
    # above LU_MAX_STATES the evaluations are iterative; forced here on corridor-bay's 785
    # states, they agree with the LU
    from proactive.planner import hypotheses

    sc, w, belief = _corridor()
    pi0, _, _ = plan(w, belief.policy(w.F), sc.robot1)
    q2 = w.joint.robot2_slots(np.random.default_rng(3).dirichlet(np.ones(5),
                                                                  size=w.floor.n ** 2))
    lu = plan_value(w.joint.kernel, q2, pi0, w.R, sc.robot1.gamma)
    monkeypatch.setattr(hypotheses, "LU_MAX_STATES", 0)
    krylov = plan_value(w.joint.kernel, q2, pi0, w.R, sc.robot1.gamma)
    assert np.abs(krylov - lu).max() <= 1e-10 and not np.array_equal(krylov, lu)


def test_voi_escapes_the_corridor_trap_and_passive_does_not():
    over = {"loop.batches": 12}
    pas = run_scenario(proactive.load_scenario("corridor-bay", overrides=over | {
        "loop.active": False}), algorithm="multi")
    act = run_scenario(proactive.load_scenario("corridor-bay", overrides=over), algorithm="multi")
    assert all(b["regret"] > 1.4 for b in pas.batches)  # the top row, every batch
    assert any(b["explored"] for b in act.batches)
    assert all(b["regret"] < 0.1 * 1.5 for b in act.batches[-4:])  # through the corridor
    assert sum(b["regret"] for b in act.batches) < 0.6 * sum(b["regret"] for b in pas.batches)


def test_thompson_plans_against_a_belief_draw_and_is_deterministic():
    sc = scenario(loop={"exploration": "thompson", "batches": 3})
    a, b = run_scenario(sc, algorithm="multi"), run_scenario(sc, algorithm="multi")
    assert [x["value"] for x in a.batches] == [x["value"] for x in b.batches]
    assert all(x["explored"] for x in a.batches)


def test_voi_is_deterministic():
    sc = proactive.load_scenario("corridor-bay", overrides={"loop.batches": 3})
    a, b = run_scenario(sc, algorithm="multi"), run_scenario(sc, algorithm="multi")
    assert [(x["value"], x["evpi"], x["probes"]) for x in a.batches] == \
        [(x["value"], x["evpi"], x["probes"]) for x in b.batches]


@pytest.mark.parametrize("key", ["inference.mobile_nu0", "inference.mobile_react",
                                 "inference.mobile_mu0", "loop.voi_widen",
                                 "loop.voi_posterior", "loop.voi_looks",
                                 "loop.voi_simulations", "loop.replan", "loop.goal_floor",
                                 "loop.warmup", "inference.collision_penalty"])
def test_removed_keys_say_what_replaced_them(key, tmp_path):
    with pytest.raises(proactive.ScenarioError, match="removed") as err:
        proactive.load_scenario("corridor-bay", overrides={key: 1})
    assert key in str(err.value) and "\n" not in str(err.value)
    section, name = key.split(".")
    f = tmp_path / "old.toml"
    f.write_text(f"[floor]\nrows = 2\ncols = 2\n[{section}]\n{name} = 1\n")
    with pytest.raises(proactive.ScenarioError, match="removed"):
        proactive.load_scenario(f)
    cls = {"inference": proactive.Inference, "loop": proactive.Loop}[section]
    with pytest.raises(proactive.ScenarioError, match="removed"):
        cls(**{name: 1})


def test_the_predictive_policy_is_the_exploit_plans_model_and_the_thesis_files_keep_theirs():
    sc = proactive.load_scenario("ch4-multi")
    assert sc.inference.reaction_prior == "gaussian"
    w = multi_world(sc)
    belief = initial_belief(sc.inference, w.F.shape[1] * w.F.shape[2])
    assert len(belief.components) == 1
    user = proactive.load_scenario("corridor-bay")
    assert user.inference.reaction_prior == "mixture"
    b2 = initial_belief(user.inference, 8 * 5)
    assert [c.width for c in b2.components] == [0.0, 1.0, 3.0, 10.0, 30.0, 3.0, 10.0, 30.0]
    assert [c.rho for c in b2.components] == [0.0] * 5 + [0.99] * 3
    assert np.allclose(softmax_policy(w.F, belief.top.fit.mu, 0.5), belief.policy(w.F))
