"""Algorithm 4 and the two-robot batch on tiny budgets."""

from __future__ import annotations

import numpy as np
import pytest

from proactive.config import scenario_from_dict
from proactive.inference.bonus import (
    information_gain,
    outcome_scores,
    policy_jacobian_gram,
    variance_reduction,
)
from proactive.inference.data import joint_transitions
from proactive.inference.likelihood import derivatives
from proactive.planner.multi import make_bonus, plan
from proactive.planner.vi import sparse_value_iteration
from proactive.runs.assemble import multi_world, run_scenario

BASE = {
    "name": "tiny",
    "floor": {"rows": 3, "cols": 3, "slip": 0.0},
    "robot2": {"policy": "repulsive", "goal": 2, "temperature": 1.0, "start": 6},
    "robot1": {"start": 8, "goal": 0, "planner": "vi", "em_iterations": 20, "horizon": 8},
    "inference": {"kernels": [0, 2, 4, 6, 8], "sigma": 2.0, "mobile_kernel": True,
                  "temperature": 0.5, "nu_min": 0.4, "known_threshold": 0.8},
    "loop": {"algorithm": "multi", "batches": 4, "trajectories": 4, "length": 6,
             "exploration": "bonus"},
}


def scenario(**sections):
    raw = {k: dict(v) if isinstance(v, dict) else v for k, v in BASE.items()}
    for sec, upd in sections.items():
        raw[sec] = {**raw.get(sec, {}), **upd}
    return scenario_from_dict(raw)


def numbers(out):
    return [{k: v for k, v in b.items() if not k.endswith("seconds")} for b in out.batches]


@pytest.mark.parametrize("planner", ["vi", "em"])
@pytest.mark.parametrize("bonus", ["thesis", "info", "variance"])
def test_multi_records_every_batch_and_is_deterministic(planner, bonus):
    sc = scenario(robot1={"planner": planner}, loop={"bonus": bonus})
    a, b = run_scenario(sc, algorithm="multi"), run_scenario(sc, algorithm="multi")
    assert numbers(a) == numbers(b)
    assert [x["batch"] for x in a.batches] == [1, 2, 3, 4]
    assert [x["trajectories"] for x in a.batches] == [4, 8, 12, 16]
    for x in a.batches:
        assert 0 <= x["error_fraction"] <= 1 and 0 <= x["goal_reached"] <= 4
        assert 0 <= x["collisions"] <= 4
    assert np.array_equal(a.states, b.states)
    assert a.states.shape == (16, 7, 2)


def test_passive_and_active_share_the_first_batch_and_then_differ():
    # the thesis's design: its first plan, against the prior's predictive policy, for both
    thesis = {"first_plan": "predictive"}
    act = run_scenario(scenario(loop={"active": True, "bonus_weight": 5.0} | thesis),
                       algorithm="multi")
    pas = run_scenario(scenario(loop={"active": False} | thesis), algorithm="multi")
    first = [{k: v for k, v in numbers(r)[0].items() if k not in ("bonus_max", "explored")}
             for r in (act, pas)]
    assert first[0] == first[1]
    assert np.array_equal(act.states[:4], pas.states[:4])
    assert act.batches[-1]["bonus_max"] > 0 and pas.batches[-1]["bonus_max"] == 0


def test_two_robot_batch_fits_the_joint_data():
    sc = scenario(loop={"algorithm": "batch", "trajectories": 300, "length": 6},
                  robot1={"start": "uniform"}, robot2={"start": "uniform"})
    out = run_scenario(sc, algorithm="batch")
    assert out.batches[0]["error_fraction"] < 0.2
    assert out.batches[0]["outcome_error_fraction"] <= out.batches[0]["error_fraction"] + 1e-12


def test_vi_plan_reaches_the_goal_and_matches_a_brute_force_vi():
    sc = scenario()
    w = multi_world(sc)
    pi1, V, info = plan(w, w.pi2, sc.robot1)
    P = w.joint.transitions(w.pi2)
    dense = np.stack([p.toarray() for p in P], axis=1)  # (S, A, S)
    Vb = np.zeros(w.joint.S)
    for _ in range(2000):
        Vb = (w.R + 0.9 * dense @ Vb).max(axis=1)
    assert np.allclose(V, Vb, atol=1e-6)
    s = w.joint.index(0, 6)
    assert pi1[s].argmax() == 0  # Stay on the goal while robot2 is away
    assert info["iterations"] > 1


def test_em_plan_approaches_vi_on_the_joint_floor():
    sc = scenario(robot1={"planner": "em", "em_iterations": 150, "horizon": 40})
    w = multi_world(sc)
    _, V_em, _ = plan(w, w.pi2, sc.robot1)
    V_vi, _, _, _ = sparse_value_iteration(w.joint.transitions(w.pi2), w.R, 0.9)
    start = np.append(w.starts, 0)
    assert start @ V_em == pytest.approx(start @ V_vi, rel=0.02)


def test_em_tolerance_reaches_the_planner():
    full = scenario(robot1={"planner": "em", "em_iterations": 60, "em_tolerance": 0.0})
    early = scenario(robot1={"planner": "em", "em_iterations": 60, "em_tolerance": 1e-2})
    default = scenario(robot1={"planner": "em", "em_iterations": 60})
    assert default.robot1.em_tolerance == 1e-3
    w = multi_world(full)
    _, _, a = plan(w, w.pi2, full.robot1)
    _, _, b = plan(w, w.pi2, early.robot1)
    _, _, c = plan(w, w.pi2, default.robot1)
    assert a["iterations"] == 60 and 1 <= b["iterations"] <= c["iterations"] < 60


def test_planners_on_the_slot_model_equal_them_on_per_action_matrices():
    from proactive.planner.em import em_plan, policy_value

    sc = scenario(floor={"slip": 0.2, "obstacles": [4]})
    w = multi_world(sc)
    m, P = w.joint.slot_model(w.pi2), w.joint.transitions(w.pi2)
    V1, Q1, pi1, n1 = sparse_value_iteration(m, w.R, 0.9)
    V2, Q2, pi2, n2 = sparse_value_iteration(P, w.R, 0.9)
    assert n1 == n2 and np.array_equal(pi1, pi2)
    assert np.allclose(V1, V2, atol=1e-12) and np.allclose(Q1, Q2, atol=1e-12)
    start = np.append(w.starts, 0)
    e1 = em_plan(m, w.R, 0.9, horizon=8, iterations=15, start=start)
    e2 = em_plan(P, w.R, 0.9, horizon=8, iterations=15, start=start)
    assert np.allclose(e1.pi, e2.pi, atol=1e-10) and np.allclose(e1.V, e2.V, atol=1e-10)
    assert np.allclose(policy_value(m, w.R, 0.9, e1.pi), e2.V, atol=1e-10)


def test_bonuses_are_non_negative_and_fade_with_data():
    sc = scenario(loop={"batches": 1, "trajectories": 5})
    w = multi_world(sc)
    out_small = run_scenario(sc, algorithm="multi")
    out_big = run_scenario(scenario(loop={"batches": 1, "trajectories": 200}), algorithm="multi")
    for kind in ("thesis", "info", "variance"):
        sck = scenario(loop={"bonus": kind})
        small = make_bonus(w, out_small.fit, sck.loop, sck.inference)
        big = make_bonus(w, out_big.fit, sck.loop, sck.inference)
        assert (small >= -1e-12).all() and (big >= -1e-12).all()
        assert big.sum() <= small.sum()


def test_information_gain_matches_the_fisher_information_of_the_exact_likelihood():
    """G^T G at a state is the expected outer product of the exact likelihood's score."""
    sc = scenario(floor={"slip": 0.2})
    w = multi_world(sc)
    theta = np.random.default_rng(0).normal(size=w.F.shape[1] * w.F.shape[2]) * 0.5
    G = outcome_scores(w.F, theta, 0.5, w.slots2)
    s1, s2 = 8, 4
    s = s1 * 9 + s2
    nb = w.floor.neighbours[s2]
    fisher = np.zeros((G.shape[2],) * 2)
    for o in range(5):
        if nb[o] in nb[:o]:
            continue
        states = np.array([[[s1, s2], [s1, nb[o]]]])
        d = joint_transitions(w.floor, w.F, states)
        L, g, _ = derivatives(d, theta, 0.5, "exact", hessian=False)
        fisher += np.exp(L) * np.outer(g, g)
    assert np.allclose(G[s].T @ G[s], fisher, atol=1e-10)
    cov = np.eye(G.shape[2]) * 0.3
    ig = information_gain(G[[s]], cov)[0]
    assert ig == pytest.approx(0.5 * np.linalg.slogdet(np.eye(G.shape[2]) + cov @ fisher)[1])
    M = policy_jacobian_gram(w.F, theta, 0.5, w.scored)
    assert variance_reduction(G[[s]], cov, M)[0] >= 0
