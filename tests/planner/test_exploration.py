"""Exploration designs: posterior draws, Thompson sampling, and value of information."""

from __future__ import annotations

import numpy as np
import pytest

import proactive
from proactive.inference.data import Transitions
from proactive.inference.policy import softmax_policy
from proactive.planner.exploration import (
    draw_interactions,
    draw_thetas,
    interaction_block,
    looks_seen,
    voi_plan,
)
from proactive.planner.multi import MultiSteps, plan, prior_result, run_multi
from proactive.planner.world import multi_world
from tests.helpers import SCENARIOS
from tests.planner.test_multi import scenario


def test_posterior_draws_have_the_posteriors_mean_and_covariance():
    rng = np.random.default_rng(0)
    A = rng.standard_normal((4, 4))
    cov = A @ A.T + 0.1 * np.eye(4)
    mu = np.array([1.0, -2.0, 0.5, 3.0])
    x = draw_thetas(mu, cov, 40_000, np.random.default_rng(1))
    assert np.abs(x.mean(axis=0) - mu).max() < 4 * np.sqrt(np.diag(cov).max() / 40_000)
    assert np.abs(np.cov(x.T) - cov).max() < 0.05 * np.abs(cov).max()
    # a semi-definite covariance (a weight the data pins exactly) still draws
    cov[0] = cov[:, 0] = 0.0
    assert np.allclose(draw_thetas(mu, cov, 5, rng)[:, 0], mu[0], atol=1e-5)


def _posterior(rng: np.random.Generator, W: int = 12):
    """A random posterior (mu (W,), cov (W, W)) and its last five weights as the block."""
    A = rng.standard_normal((W, W))
    return rng.standard_normal(W), A @ A.T / W + 0.05 * np.eye(W), np.arange(W - 5, W)


def test_interaction_hypotheses_move_the_mobile_weights_and_the_rest_by_regression():
    rng = np.random.default_rng(2)
    mu, cov, block = _posterior(rng)
    th = draw_interactions(mu, cov, block, 10, rng)
    L = np.linalg.cholesky(cov[np.ix_(block, block)])
    z = np.linalg.solve(L, (th[:, block] - mu[block]).T).T  # whitened interaction weights
    assert np.allclose(z[0], -1) and np.allclose(z[1], 1)  # avoids / approaches robot1
    assert np.allclose(z[2], [-1, 1, -1, -1, -1])  # gives way by North
    # the structured hypotheses lie where posterior draws typically do: radius sqrt(5)
    assert np.allclose(np.linalg.norm(z[:6], axis=1), np.sqrt(5))
    # the other weights sit at their conditional mean given the mobile ones
    gain = np.linalg.solve(cov[np.ix_(block, block)], cov[block])
    assert np.allclose(th - mu, (th[:, block] - mu[block]) @ gain)
    # random draws come in antithetic pairs about the mean
    assert np.allclose(th[6] + th[7], 2 * mu)


def _world(**sections):
    sc = scenario(**sections)
    return sc, multi_world(sc)


def _voi(sc, w, res, **kw):
    pi0, _, _ = plan(w, softmax_policy(w.F, res.mu, sc.inference.temperature), sc.robot1)
    opts = {"hypotheses": 6, "batches_left": 10, "trajectories": 4, "length": 6,
            "tolerance": 0.01, "probes": 1} | kw
    return voi_plan(w, res, pi0, softmax_policy(w.F, res.mu, sc.inference.temperature),
                    sc.robot1, sc.inference.temperature, np.random.default_rng(0), **opts), pi0


def test_voi_is_zero_for_a_point_mass_posterior():
    sc, w = _world()
    res = prior_result(w, sc.inference)
    res.cov = np.zeros_like(res.cov)  # the posterior knows theta exactly
    choice, pi0 = _voi(sc, w, res)
    assert choice.evpi == pytest.approx(0.0, abs=1e-12) and not choice.explored
    assert len(choice.plans) == 1 and choice.plans[0][0] is pi0


def test_voi_is_zero_where_no_observation_can_change_the_plan():
    # a wall of shelves between the robots: whatever robot2's reaction, it cannot reach
    # robot1, so no hypothesis changes robot1's plan
    sc, w = _world(floor={"rows": 3, "cols": 3, "shelves": [1, 4, 7], "slip": 0.0},
                   robot1={"start": 6, "goal": 0}, robot2={"start": 2, "goal": 8},
                   inference={"kernels": [0, 2, 6, 8]})
    res = prior_result(w, sc.inference)
    res.cov = res.cov * 25.0  # a wide posterior on every weight
    choice, _ = _voi(sc, w, res)
    assert choice.evpi == pytest.approx(0.0, abs=1e-9) and not choice.explored


def test_a_widened_posterior_is_the_posterior_with_its_covariance_scaled():
    sc, w = _world()
    res = prior_result(w, sc.inference)
    wide = prior_result(w, sc.inference)
    wide.cov = res.covariance * 1.5 ** 2
    widened, _ = _voi(sc, w, res, widen=1.5)
    assert widened.evpi == _voi(sc, w, wide)[0].evpi
    assert widened.evpi != _voi(sc, w, res)[0].evpi
    res.cov = np.zeros_like(res.cov)  # a posterior that knows theta stays certain
    assert _voi(sc, w, res, widen=3.0)[0].evpi == pytest.approx(0.0, abs=1e-12)


def test_voi_without_a_mobile_kernel_never_explores():
    sc, w = _world(inference={"mobile_kernel": False},
                   robot2={"policy": "goal", "start": 6})
    assert len(interaction_block(w)) == 0
    choice, _ = _voi(sc, w, prior_result(w, sc.inference))
    assert choice.evpi == 0.0 and not choice.explored


def test_voi_escapes_the_corridor_trap_and_passive_does_not():
    over = {"loop.batches": 8}
    pas = run_multi(proactive.load_scenario(SCENARIOS / "corridor-bay.toml",
                                            overrides=over | {"loop.active": False}))
    act = run_multi(proactive.load_scenario(SCENARIOS / "corridor-bay.toml", overrides=over))
    assert all(b["regret"] > 1.4 for b in pas.batches)  # the top row, every batch
    assert any(b["explored"] for b in act.batches)
    assert act.batches[-1]["regret"] < 0.2 * pas.batches[-1]["regret"]
    probes = [b for b in act.batches if b["explored"]]
    assert all(b["goal_reached"] >= 0.6 * 5 for b in probes)  # one probe of five
    assert sum(b["regret"] for b in act.batches) < 0.5 * sum(b["regret"] for b in pas.batches)


def test_thompson_plans_against_a_posterior_draw_and_is_deterministic():
    sc = scenario(loop={"exploration": "thompson", "batches": 3})
    a, b = run_multi(sc), run_multi(sc)
    assert [x["value"] for x in a.batches] == [x["value"] for x in b.batches]
    assert all(x["explored"] for x in a.batches)
    pas = run_multi(scenario(loop={"active": False, "batches": 3}))
    assert [x["value"] for x in a.batches] != [x["value"] for x in pas.batches]


@pytest.mark.parametrize("key, value", [
    ("loop.exploration", "curious"), ("loop.hypotheses", 0), ("loop.probes", -1),
    ("loop.voi_tolerance", -0.1), ("loop.probe", "peek"), ("inference.prior_width", "wide"),
    ("inference.mobile_nu0", -1.0), ("loop.exploit_share", 1.5), ("loop.exploit_share", -0.1),
    ("loop.probe", "wait"), ("loop.voi_simulations", 0), ("loop.replan", "trajectory"),
    ("inference.mobile_mu0", "away"), ("inference.collision_penalty", -1.0),
    ("loop.voi_posterior", "gaussian"),
    ("loop.voi_widen", 0.5), ("loop.voi_looks", -1), ("loop.voi_looks", 1.5),
])
def test_the_new_keys_are_validated(key, value):
    with pytest.raises(proactive.ScenarioError) as err:
        proactive.load_scenario("corridor-bay", overrides={key: value})
    assert err.value.key == key


def test_a_negative_mobile_prior_mean_is_a_robot2_that_keeps_away_before_any_look():
    from proactive.inference.fit import fit

    sc = proactive.load_scenario("corridor-bay", overrides={"inference.mobile_mu0": -2.0})
    steps = MultiSteps(sc)
    n = steps.world.floor.n
    pi = steps.pi2_hat[16 * n + 17]  # robot1 next to robot2 parked at 17: (Stay, N, S, E, W)
    assert pi[4] < pi[0] < min(pi[2], pi[3])  # into robot1's cell least, away most
    assert np.array_equal(prior_result(steps.world, sc.inference).mu[-5:], np.full(5, -2.0))
    # passive data, seen from far away, says nothing about the reaction: the mean stays
    plain = MultiSteps(proactive.load_scenario("corridor-bay",
                                               overrides={"loop.active": False}))
    roll = plain.roll(1, plain.plan(1))
    data = plain.data([roll])
    res = fit(data, sc.inference, np.random.default_rng(0))
    unset = fit(data, plain.sc.inference, np.random.default_rng(0))
    assert np.allclose(res.mu[-5:] - unset.mu[-5:], -2.0, atol=0.05)
    assert np.allclose(res.mu[:-5], unset.mu[:-5], atol=0.05)


@pytest.mark.parametrize("penalty", [10.0, 100.0])
def test_with_the_collision_penalty_a_move_onto_robot1_reads_as_a_slip(penalty):
    import dataclasses

    from proactive.inference.data import joint_transitions
    from proactive.inference.features import collision_offset
    from proactive.inference.fit import fit

    sc = proactive.load_scenario("corridor-bay-slip",
                                 overrides={"inference.collision_penalty": penalty})
    w = multi_world(sc)
    plain = multi_world(proactive.load_scenario(
        "corridor-bay-slip", overrides={"inference.collision_penalty": 0.0}))
    assert plain.F.offset is None
    assert np.array_equal(w.F.offset, collision_offset(w.floor, penalty))
    n = w.floor.n
    # robot1 at 16 next to robot2 parked at 17; robot2 ends on 16 (a collision)
    states = np.array([[[16, 17], [16, 16]]])
    est, west = {}, {}
    for name, world, settings in (
            ("penalty", w, sc.inference),
            ("none", plain, dataclasses.replace(sc.inference, collision_penalty=0.0))):
        data = joint_transitions(world.floor, world.F, states, np.zeros(1, dtype=int))
        res = fit(data, settings, np.random.default_rng(0))
        est[name] = softmax_policy(world.F, res.mu, settings.temperature)[16 * n + 17]
        west[name] = res.mu[-1]  # the mobile kernel's weight for West
    assert est["none"][4] > 0.9  # West onto robot1: without it robot2 drove into robot1
    if penalty < 50:  # a soft penalty: the fit raises the West weight to outweigh it
        assert est["penalty"][4] < est["none"][4] - 0.1
        assert west["penalty"] > west["none"] + 3.0
    else:  # one the prior's widths cannot outweigh: a slip of a move North or South
        assert est["penalty"][4] < 1e-6 and est["penalty"][[1, 2]].sum() > 0.8
        assert abs(west["penalty"]) < abs(west["none"])


def test_the_new_prior_keys_reach_the_inference_settings():
    sc = proactive.load_scenario("corridor-bay", overrides={
        "inference.mobile_mu0": -1.5, "inference.collision_penalty": 7.0})
    assert (sc.inference.mobile_mu0, sc.inference.collision_penalty) == (-1.5, 7.0)
    plain = proactive.load_scenario("corridor-bay")
    assert (plain.inference.mobile_mu0, plain.inference.collision_penalty) == (None, 0.0)


BATCH = {"hypotheses": 8, "batches_left": 29, "trajectories": 5, "length": 12,
         "tolerance": 0.1}
"""voi_plan's batch options as the corridor-bay loop sets them."""


def _corridor_at_prior(**overrides):
    """corridor-bay with ``overrides``: its scenario, world and prior posterior."""
    sc = proactive.load_scenario("corridor-bay", overrides=overrides)
    w = multi_world(sc)
    return sc, w, prior_result(w, sc.inference)


def test_a_look_probe_switches_to_the_exploit_plan_after_its_look():
    from proactive.planner.exploration import look_states
    from proactive.sim.rollout import SwitchingPolicy

    sc = proactive.load_scenario("corridor-bay", overrides={"loop.probe": "look"})
    w = multi_world(sc)
    res = prior_result(w, sc.inference)
    look = look_states(w)
    n = w.floor.n
    s1, s2 = np.divmod(np.flatnonzero(look), n)
    r1, c1 = np.divmod(s1, w.floor.grid.cols)
    r2, c2 = np.divmod(s2, w.floor.grid.cols)
    assert (np.abs(r1 - r2) + np.abs(c1 - c2) == 1).all() and not look[-1]
    rows, cols = w.floor.grid.rows, w.floor.grid.cols
    assert look.sum() == 2 * (rows * (cols - 1) + (rows - 1) * cols)  # ordered neighbours
    plain, pi0 = _voi(sc, w, res, hypotheses=8, batches_left=29, trajectories=5, length=12,
                      tolerance=0.1)
    looked, _ = _voi(sc, w, res, hypotheses=8, batches_left=29, trajectories=5, length=12,
                     tolerance=0.1, give_up=True)
    assert plain.explored and looked.explored and looked.evpi == plain.evpi
    probe = looked.plans[-1][0]
    assert isinstance(probe, SwitchingPolicy) and np.array_equal(probe.after, pi0)
    assert np.array_equal(probe.trigger, look)
    assert looked.plans[0][0] is plain.plans[0][0] or np.array_equal(looked.plans[0][0], pi0)


def test_a_glance_probe_takes_the_exploit_step_at_its_look():
    # a glance is a look whose step next to robot2 is already the exploit plan's: robot2's
    # reaction there shows all the same, and robot1 never steps into it
    from proactive.planner.exploration import look_states

    sc, w, res = _corridor_at_prior(**{"loop.probe": "glance"})
    assert sc.loop.probe == "glance"
    looked, pi0 = _voi(sc, w, res, give_up=True, **BATCH)
    glanced, _ = _voi(sc, w, res, give_up="glance", **BATCH)
    assert glanced.explored and glanced.evpi == looked.evpi
    look = look_states(w)
    probe = glanced.plans[-1][0]
    assert np.array_equal(probe.first[look], pi0[look]) and np.array_equal(probe.after, pi0)
    assert not np.array_equal(probe.first[~look], pi0[~look])  # it still goes to look


def test_auto_probes_let_the_value_of_information_choose_how_many_trajectories_probe():
    from proactive.planner.exploration import probe_sizes

    assert probe_sizes(1) == [1] and probe_sizes(5) == [1, 2, 4, 5]
    assert probe_sizes(10) == [1, 2, 4, 8, 10] and probe_sizes(8) == [1, 2, 4, 8]
    sc, w, res = _corridor_at_prior(**{"loop.probes": "auto"})
    assert sc.loop.probes == "auto"
    auto, pi0 = _voi(sc, w, res, probes="auto", **BATCH)
    assert auto.explored
    m = auto.details["probes"]
    assert m in probe_sizes(5) and sum(c for _, c in auto.plans) == 5
    assert auto.plans[-1][1] == m and (m == 5 or np.array_equal(auto.plans[0][0], pi0))
    # one score per option: exploit, then every candidate at every size
    options = auto.details["options"]
    assert options[0] == (0, 0) and len(auto.scores) == len(options)
    assert [m for _, m in options[1:5]] == [1, 2, 4, 5] and (len(options) - 1) % 4 == 0
    assert auto.details["options"][int(np.argmax(auto.scores))] == (auto.chosen, m)
    # with nothing left to gain the gate stays shut, whatever the sizes
    closed, _ = _voi(sc, w, res, probes="auto", **(BATCH | {"batches_left": 0}))
    assert not closed.explored and len(closed.plans) == 1
    with pytest.raises(proactive.ScenarioError,
                       match='loop.probes: must be an integer >= 0 or "auto"'):
        proactive.load_scenario("corridor-bay", overrides={"loop.probes": "many"})


def test_the_no_reaction_weight_is_the_exact_posterior_of_the_nested_model():
    from scipy.stats import multivariate_normal as mvn

    from proactive.planner.exploration import no_reaction_weight

    # linear-Gaussian: y = m + noise, prior m ~ N(0, nu0^2 I) with probability react, m = 0
    # otherwise; the evidences are Gaussian in y, so the posterior of m = 0 is exact
    rng = np.random.default_rng(3)
    nb, nu0, s = 5, 2.0, 0.7
    for react in (0.2, 0.5, 0.9):
        for y in (rng.normal(0, 0.3, nb), rng.normal(0, 3.0, nb)):
            slab = mvn(np.zeros(nb), (nu0**2 + s**2) * np.eye(nb)).pdf(y)
            spike = mvn(np.zeros(nb), s**2 * np.eye(nb)).pdf(y)
            exact = (1 - react) * spike / ((1 - react) * spike + react * slab)
            shrink = nu0**2 / (nu0**2 + s**2)
            got = no_reaction_weight(shrink * y, shrink * s**2 * np.eye(nb), 0.0, nu0, react)
            assert got == pytest.approx(exact, rel=1e-9)
    # no data: the prior's odds; a posterior far from 0: no weight; react = 1: none
    assert no_reaction_weight(np.zeros(nb), nu0**2 * np.eye(nb), 0.0, nu0, 0.3) \
        == pytest.approx(0.7)
    assert no_reaction_weight(np.full(nb, 5.0), 0.01 * np.eye(nb), 0.0, nu0, 0.3) < 1e-12
    assert no_reaction_weight(np.zeros(nb), 0.01 * np.eye(nb), 0.0, nu0, 1.0) == 0.0


def test_the_no_reaction_hypothesis_zeroes_the_interaction_weights_only():
    from proactive.planner.exploration import no_reaction

    mu, cov, block = _posterior(np.random.default_rng(4))
    th = no_reaction(mu, cov, block)
    assert np.allclose(th[block], 0.0)
    rest = np.arange(block[0])
    cond = mu[rest] - cov[np.ix_(rest, block)] @ np.linalg.solve(cov[np.ix_(block, block)],
                                                                 mu[block])
    assert np.allclose(th[rest], cond)


def test_a_prior_that_doubts_robot2_reacts_makes_voi_probe_less():
    sc, w, res = _corridor_at_prior()
    kw = BATCH | {"prior": (0.0, sc.inference.mobile_nu0)}
    sure, _ = _voi(sc, w, res, **kw)
    half, _ = _voi(sc, w, res, react=0.5, **kw)
    doubt, pi0 = _voi(sc, w, res, react=1e-3, **kw)
    assert sure.explored
    # the no-reaction hypothesis gains nothing over the exploit plan, so it scales EVPI
    assert half.evpi == pytest.approx(0.5 * sure.evpi, rel=1e-9)
    assert doubt.evpi == pytest.approx(1e-3 * sure.evpi, rel=1e-9)
    assert not doubt.explored and doubt.plans[0][0] is pi0
    assert half.details["U"].shape[0] == 9  # the eight drawn hypotheses and no reaction
    for bad in (0.0, 1.5):
        with pytest.raises(proactive.ScenarioError, match="inference.mobile_react"):
            proactive.load_scenario("corridor-bay", overrides={"inference.mobile_react": bad})


@pytest.mark.parametrize("exploration", ["voi", "bonus", "thompson"])
def test_an_arm_that_warms_up_watches_first_then_explores(exploration):
    over = {"loop.batches": 4, "loop.exploration": exploration}
    pas = run_multi(proactive.load_scenario("corridor-bay", overrides=over | {
        "loop.active": False}))
    warm = run_multi(proactive.load_scenario("corridor-bay", overrides=over | {
        "loop.warmup": 2}))
    keys = ("value", "regret", "goal_reached", "l1")
    assert [[b[k] for k in keys] for b in warm.batches[:2]] == \
        [[b[k] for k in keys] for b in pas.batches[:2]]
    assert not any(b["explored"] or b["evpi"] is not None for b in warm.batches[:2])
    if exploration == "voi":  # it weighs exploring from batch 3 on
        assert all(b["evpi"] is not None for b in warm.batches[2:])
    else:
        assert all(b["explored"] for b in warm.batches[2:])
    with pytest.raises(proactive.ScenarioError, match="loop.warmup"):
        proactive.load_scenario("corridor-bay", overrides={"loop.warmup": -1})


def test_the_no_reaction_weight_takes_one_prior_width_per_weight():
    from proactive.planner.exploration import no_reaction_weight

    mu_b, C = np.array([0.3, -0.2, 0.1]), np.diag([0.5, 0.4, 0.3])
    one = no_reaction_weight(mu_b, C, 0.0, 2.0, 0.4)
    assert no_reaction_weight(mu_b, C, 0.0, np.full(3, 2.0), 0.4) == pytest.approx(one)
    # a wider prior on one weight makes the Gaussian's evidence smaller: more weight on 0
    assert no_reaction_weight(mu_b, C, 0.0, np.array([2.0, 2.0, 8.0]), 0.4) > one



def test_exploit_share_caps_the_probes_and_keeps_the_rest_of_the_batch_on_the_task():
    sc, w, res = _corridor_at_prior(**{"loop.exploit_share": 0.6})
    assert sc.loop.exploit_share == 0.6
    kw = BATCH | {"give_up": "glance", "simulations": 8}
    free, _ = _voi(sc, w, res, probes="auto", **kw)
    assert free.details["probes"] > 2  # at the prior, auto (8 simulations) sends four
    capped, pi0 = _voi(sc, w, res, probes="auto", most=2, **kw)
    assert capped.explored and capped.details["probes"] <= 2
    assert all(j == 0 or m <= 2 for j, m in capped.details["options"])
    assert capped.plans[0][0] is pi0 and capped.plans[0][1] >= 3
    fixed, _ = _voi(sc, w, res, probes=0, most=2, **kw)  # "the whole batch", capped
    assert fixed.plans[-1][1] == 2 and fixed.plans[0][1] == 3
    none, _ = _voi(sc, w, res, probes="auto", most=0, **kw)
    assert not none.explored and len(none.plans) == 1 and np.array_equal(none.plans[0][0], pi0)
    # the loop turns the share into the cap
    out = run_multi(proactive.load_scenario("corridor-bay", overrides={
        "loop.batches": 2, "loop.probes": "auto", "loop.probe": "glance",
        "loop.exploit_share": 1.0}))
    assert not any(b["explored"] for b in out.batches)


def test_the_em_plans_own_value_stands_in_for_the_gates_first_evaluation():
    # the EM planner's exact value of its (stochastic) plan saves voi its dearest solve;
    # the choice is the same, bit for bit
    sc = proactive.load_scenario("ch4-multi")
    w = multi_world(sc)
    res = prior_result(w, sc.inference)
    pi2_hat = softmax_policy(w.F, res.mu, sc.inference.temperature)
    pi0, V0, _ = plan(w, pi2_hat, sc.robot1)
    assert sc.robot1.planner == "em" and (pi0 > 0).sum() > len(pi0)  # a stochastic plan
    opts = dict(BATCH, trajectories=10, length=10, probes="auto")
    a, b = (voi_plan(w, res, pi0, pi2_hat, sc.robot1, sc.inference.temperature,
                     np.random.default_rng(0), exploit_value=v, **opts) for v in (None, V0))
    assert a.evpi == b.evpi and a.explored == b.explored and a.scores == b.scores


def test_large_floors_evaluate_by_bicgstab_to_the_lus_values(monkeypatch):
    # above LU_MAX_STATES the evaluations are iterative; forced here on ch4-multi's 626
    # states, they agree with the LU and voi decides the same
    from proactive.planner import exploration

    sc = proactive.load_scenario("ch4-multi")
    w = multi_world(sc)
    res = prior_result(w, sc.inference)
    pi2_hat = softmax_policy(w.F, res.mu, sc.inference.temperature)
    pi0, _, _ = plan(w, pi2_hat, sc.robot1)
    jk, rng = w.joint.kernel, np.random.default_rng(3)
    q2 = w.joint.robot2_slots(rng.dirichlet(np.ones(5), size=w.floor.n ** 2))
    lu = exploration._value(jk, q2, pi0, w.R, sc.robot1.gamma)
    opts = dict(BATCH, trajectories=10, length=10, probes="auto")
    want = voi_plan(w, res, pi0, pi2_hat, sc.robot1, sc.inference.temperature,
                    np.random.default_rng(0), **opts)
    monkeypatch.setattr(exploration, "LU_MAX_STATES", 0)
    krylov = exploration._value(jk, q2, pi0, w.R, sc.robot1.gamma)
    assert np.abs(krylov - lu).max() <= 1e-10 and not np.array_equal(krylov, lu)
    got = voi_plan(w, res, pi0, pi2_hat, sc.robot1, sc.inference.temperature,
                   np.random.default_rng(0), **opts)
    assert got.evpi == pytest.approx(want.evpi, rel=1e-8, abs=1e-12)
    assert (got.explored, got.chosen) == (want.explored, want.chosen)


LAPLACE_VOI = {"loop.voi_posterior": "laplace", "loop.goal_floor": 0.0, "loop.voi_looks": 0}
"""voi as the tenth to fifteenth sessions ran it: Laplace hypotheses, no goal floor, no
forced looks."""


def _first_batch(name: str, seed: int, replan: str) -> tuple[dict, object]:
    """Batch 1 of scenario ``name`` (root seed ``seed``) with loop.replan = ``replan``: its
    record and rollout (voi with LAPLACE_VOI and without the pair's collision penalty: the
    tenth session's cases)."""
    from proactive.planner.multi import MultiSteps

    steps = MultiSteps(proactive.load_scenario(name, overrides=LAPLACE_VOI | {
        "loop.replan": replan, "seed": seed, "inference.collision_penalty": 0.0}))
    chosen = steps.plan(1)
    roll = steps.roll(1, chosen)
    data = steps.data([roll])
    rec = steps.record(1, chosen, roll, data, steps.fit(1, data, None))
    # the batch's exact goal probability is its executed plans' own, weighed by trajectories
    plans = chosen[1].get("executed", chosen[0])
    reach = [steps.oracle.goal_reach(p, steps.sc.loop.length) for p, _ in plans]
    counts = [c for _, c in plans]
    assert sum(counts) == roll.states.shape[0]
    assert rec["goal_probability"] == pytest.approx(np.dot(counts, reach) / sum(counts))
    return rec, roll


def test_replanning_after_each_probe_stops_probing_where_robot2_ignores_robot1():
    batch, _ = _first_batch("corridor-parked-slip", 1, "batch")
    probe, roll = _first_batch("corridor-parked-slip", 1, "probe")
    assert batch["probes"] == 5 and batch["goal_reached"] == 0  # every trajectory looks
    # the looks show robot2 sitting still, and the value of information stops before the
    # batch is spent: the rest of it takes the task (here 3 looks, then 2 on the task)
    assert probe["explored"] and 1 <= probe["probes"] < 5 and probe["goal_reached"] >= 2
    assert probe["regret"] < 0.6 * batch["regret"]
    assert roll.states.shape[0] == probe["trajectories"] == 5
    again, _ = _first_batch("corridor-parked-slip", 1, "probe")
    timed = {"inference_seconds"}
    assert {k: v for k, v in again.items() if k not in timed} == \
        {k: v for k, v in probe.items() if k not in timed}  # deterministic


def test_replanning_after_each_probe_takes_the_corridor_once_robot2_gives_way():
    batch, _ = _first_batch("corridor-bay-slip", 1, "batch")
    probe, roll = _first_batch("corridor-bay-slip", 1, "probe")
    assert batch["probes"] == 5 and probe["probes"] < 5
    assert probe["regret"] < 0.5 * batch["regret"]  # the same batch goes through
    # the trajectories after the probes (they run first) pass robot2's cell on the task
    assert (roll.states[probe["probes"]:, :, 0] == 17).any(axis=1).all()


def test_replanning_keeps_the_cap_later_batches_and_leaves_other_designs_alone():
    over = LAPLACE_VOI | {"loop.batches": 3, "loop.replan": "probe", "loop.exploit_share": 0.6,
                          "seed": 3}
    out = run_multi(proactive.load_scenario("corridor-bay", overrides=over))
    assert any(b["probes"] for b in out.batches[1:])  # batch 2 probes on batch 1's data
    assert all(b["probes"] <= 2 for b in out.batches)  # 3 of 5 stay on the task
    fixed = run_multi(proactive.load_scenario("corridor-bay", overrides=over | {
        "loop.exploit_share": 0.0, "loop.probes": 1}))
    assert all(b["probes"] <= 1 for b in fixed.batches)  # a number bounds the batch
    for design in ("thompson", "bonus"):
        plain = {"loop.batches": 2, "loop.exploration": design}
        a = run_multi(proactive.load_scenario("corridor-bay", overrides=plain))
        b = run_multi(proactive.load_scenario("corridor-bay", overrides=plain | {
            "loop.replan": "probe"}))
        assert [x["value"] for x in a.batches] == [x["value"] for x in b.batches]


def test_join_rollouts_stacks_trajectories_and_poses():
    from proactive.planner.multi import join_rollouts
    from proactive.sim.joint import JointRollout

    rng = np.random.default_rng(0)

    def part(d: int, poses: bool) -> JointRollout:
        return JointRollout(rng.integers(0, 9, (d, 4, 2)), rng.integers(0, 5, (d, 3)),
                            rng.integers(0, 5, (d, 3)), rng.integers(-1, 3, d),
                            rng.standard_normal((d, 7, 2, 3)) if poses else None)

    a, b = part(1, True), part(3, True)
    ab = join_rollouts([a, b])
    assert np.array_equal(ab.states, np.concatenate([a.states, b.states]))
    assert np.array_equal(ab.collision_step, np.concatenate([a.collision_step,
                                                             b.collision_step]))
    assert ab.poses.shape == (4, 7, 2, 3) and np.array_equal(ab.poses[1:], b.poses)
    assert join_rollouts([part(1, False), part(2, False)]).poses is None


def test_a_glance_values_what_it_learns_by_the_whole_plans_robot1_may_follow_after():
    # the information a look gathers pays in later batches, where robot1 follows a whole
    # plan, not another look: the picks after the simulated data are over the hypotheses'
    # plans, so the no-probe option's EVSI (the same simulated exploit batches) is the same
    # whichever way a probe would look
    sc, w, res = _corridor_at_prior()
    plain, _ = _voi(sc, w, res, probes="auto", give_up=False, **BATCH)
    glanced, pi0 = _voi(sc, w, res, probes="auto", give_up="glance", **BATCH)
    T, U = glanced.details["T"], glanced.details["U"]
    assert np.array_equal(plain.details["T"], plain.details["U"])
    assert np.array_equal(T, plain.details["U"])  # the same candidates, as whole plans
    assert np.array_equal(T[:, 0], U[:, 0]) and not np.allclose(T[:, 1:], U[:, 1:])
    assert glanced.details["evsi"][0] == plain.details["evsi"][0]
    # a glance returns to the exploit plan: under some robot2 it earns less than the plan
    # it looks by
    assert (T[:, 1:] > U[:, 1:] + 1e-6).any()


def test_goal_reach_under_robot2s_true_moves_is_the_oracles():
    from proactive.planner.evaluation import task_oracle
    from proactive.planner.exploration import goal_reach_under, look_states
    from proactive.sim.rollout import SwitchingPolicy

    sc, w, res = _corridor_at_prior()
    oracle = task_oracle(w, sc.robot1)
    q2 = w.joint.robot2_slots(w.pi2)
    start = np.append(w.starts, 0.0)
    pi0, _, _ = plan(w, softmax_policy(w.F, res.mu, sc.inference.temperature), sc.robot1)
    switching = SwitchingPolicy(oracle.pi, pi0, look_states(w))
    for pi in (oracle.pi, pi0, switching):
        for T in (3, 6, 12):
            assert goal_reach_under(w.joint.kernel, q2, pi, start, w.goal_states, T) == \
                pytest.approx(oracle.goal_reach(pi, T), abs=1e-12)
    # the corridor makes the goal in 6 steps, the detour in 10, a look in between
    assert oracle.goal_reach(oracle.pi, 6) > 0.8 and oracle.goal_reach(pi0, 6) == 0.0
    assert 0.9 < oracle.goal_reach(switching, 12) < oracle.goal_reach(pi0, 12)


def test_the_goal_floor_keeps_the_batchs_expected_goal_share():
    sc, w, res = _corridor_at_prior()
    kw = BATCH | {"give_up": "glance", "simulations": 8, "probes": "auto"}
    free, _ = _voi(sc, w, res, **kw)
    assert free.details["probes"] > 2 and "goal" not in free.details
    for floor in (0.7, 0.8):
        kept, pi0 = _voi(sc, w, res, goal_floor=floor, **kw)
        G = kept.details["goal"]
        assert G[0] > 0.9 > G[1:].max()  # at the prior a glance seldom makes the goal
        share = {(j, m): (m * G[j] + (5 - m) * G[0]) / 5 for j, m in kept.details["options"]}
        assert all(s >= floor for (j, m), s in share.items() if j)  # every probe option
        assert len(share) < len(free.details["options"])  # some were left out
        assert kept.explored and 1 <= kept.details["probes"] < free.details["probes"]
        assert kept.plans[0][0] is pi0
    # no probe can keep every trajectory on the goal: the whole batch exploits
    none, pi0 = _voi(sc, w, res, goal_floor=1.0, **kw)
    assert not none.explored and none.plans == [(pi0, 5)]
    # where the exploit plan itself keeps less than the floor, the floor is its share: a
    # probe that keeps more of the goals than it is never refused
    G = none.details["goal"]
    kept = {(j, m) for j, m in none.details["options"]}
    assert kept == {(0, 0)} | {(j, m) for j, m in free.details["options"]
                               if j and G[j] >= G[0] - 1e-12}
    # a fixed number of probes is kept or refused whole
    fixed = {m: _voi(sc, w, res, goal_floor=f, **kw | {"probes": 2})[0]
             for m, f in (("kept", 0.7), ("refused", 0.8))}
    G = fixed["kept"].details["goal"]
    share = (2 * G[1:] + 3 * G[0]) / 5
    assert (share >= 0.7).all() and (share < 0.8).all()
    assert fixed["kept"].explored and fixed["kept"].plans[-1][1] == 2
    assert not fixed["refused"].explored and np.isinf(fixed["refused"].scores[1:]).all()
    # an exploit plan that keeps none of the goals (robot1 stays put) leaves its floor at
    # 0: every probe keeps more, so none is refused
    stay = np.eye(5)[np.zeros(w.joint.S, dtype=int)]
    pi2_hat = softmax_policy(w.F, res.mu, sc.inference.temperature)
    idle = voi_plan(w, res, stay, pi2_hat, sc.robot1, sc.inference.temperature,
                    np.random.default_rng(0), goal_floor=0.6, **kw | {"hypotheses": 6})
    G = idle.details["goal"]
    assert G[0] == 0.0 and (G[1:] > 0.0).all()  # a glance makes it now and then
    assert {m for j, m in idle.details["options"] if j == 1} == {1, 2, 4, 5}
    assert idle.explored
    # the trajectories already run count at their plans' chance by the same belief: after
    # a glance that seldom makes the goal, one more is left out where it was kept
    alone, _ = _voi(sc, w, res, goal_floor=0.8, **kw | {"trajectories": 4, "most": 1})
    after, _ = _voi(sc, w, res, goal_floor=0.8, ran=[(free.plans[-1][0], 1)],
                    **kw | {"trajectories": 4, "most": 1, "batch": 5})
    assert after.details["goal_ran"] == pytest.approx(after.details["goal"][free.chosen])
    assert alone.explored and not after.explored


def test_a_goal_floor_stops_a_first_batch_from_spending_its_goals_on_looks():
    # corridor-parked-slip's files (probes one at a time), root seed 1: without a floor,
    # batch 1 looks three times at a robot2 that never gives way; with loop.goal_floor =
    # 0.6 the first look leaves too little of the batch's goals for a second one
    from proactive.planner.multi import MultiSteps

    recs = {}
    for floor in (0.0, 0.6):
        steps = MultiSteps(proactive.load_scenario("corridor-parked-slip", overrides={
            "seed": 1, "loop.goal_floor": floor}))
        chosen = steps.plan(1)
        roll = steps.roll(1, chosen)
        data = steps.data([roll])
        recs[floor] = steps.record(1, chosen, roll, data, steps.fit(1, data, None))
    assert recs[0.0]["probes"] == 3 and recs[0.0]["goal_probability"] < 0.4
    assert recs[0.6]["probes"] == 1 and recs[0.6]["goal_probability"] > 0.6
    assert recs[0.6]["regret"] < 0.5 * recs[0.0]["regret"]
    with pytest.raises(proactive.ScenarioError, match="loop.goal_floor"):
        proactive.load_scenario("corridor-bay", overrides={"loop.goal_floor": 1.5})


def _one_step(count: int, feature: float) -> Transitions:
    """Data of ``count`` identical steps at one state: two kernels (W = 10), the first
    with no features, the second (the block) ``feature`` for every move and 0 for Stay;
    only Stay explains the outcome seen (T = [1, 0, 0, 0, 0])."""
    F = np.zeros((1, 5, 2))
    F[0, 1:, 1] = feature
    T = np.zeros((1, 5))
    T[0, 0] = 1.0
    return Transitions(state=np.zeros(1, dtype=np.int64), F=F, T=T,
                       label=np.zeros(1, dtype=np.int64), count=np.array([float(count)]),
                       n_trajectories=count)


def test_exact_hypotheses_without_data_are_the_prior_whatever_the_laplace_posterior_says():
    from proactive.planner.exploration import ExactPosterior, resampled_interactions

    W, block = 10, np.arange(5, 10)
    mu0, nu0 = np.zeros(W), np.full(W, 2.0)
    post = ExactPosterior(_one_step(0, 1.0), "exact", 0.5, mu0, nu0)
    mu = np.full(W, 1.0)  # a Laplace posterior off the prior's mean and 4x too narrow
    th = resampled_interactions(mu, np.diag(np.full(W, 0.25)), block, 4000,
                                np.random.default_rng(3), post, proposals=40_000)
    assert np.allclose(th[:, :5], 1.0)  # the other weights at their conditional mean
    assert np.abs(th[:, block].mean(axis=0)).max() < 0.15
    assert np.allclose(th[:, block].std(axis=0), 2.0, rtol=0.08)


def test_exact_hypotheses_have_the_exact_posteriors_mean():
    from proactive.inference.likelihood import loglik
    from proactive.planner.exploration import ExactPosterior, resampled_interactions

    W, block, kappa = 10, np.arange(5, 10), 0.5
    data = _one_step(6, 1.0)  # robot2 stayed 6 times where every move pays theta_a
    mu0, nu0 = np.zeros(W), np.full(W, 3.0)
    post = ExactPosterior(data, "exact", kappa, mu0, nu0)
    # the exact posterior's mean by weighing 400,000 prior draws by the likelihood
    rng = np.random.default_rng(4)
    prior = np.zeros((400_000, W))
    prior[:, block] = nu0[block] * rng.standard_normal((400_000, 5))
    lw = np.concatenate([loglik(data, prior[i:i + 50_000], kappa)
                         for i in range(0, 400_000, 50_000)])
    w = np.exp(lw - lw.max())
    exact = (w @ prior[:, block]) / w.sum()
    assert exact[1:].max() < -1.0  # the moves' weights are pushed down, Stay's is not
    # a Laplace-like posterior at the mean but too narrow: the resampled ones still agree
    mu = np.zeros(W)
    mu[block] = exact
    th = resampled_interactions(mu, np.diag(np.full(W, 0.5)), block, 4000,
                                np.random.default_rng(5), post, proposals=40_000)
    assert np.abs(th[:, block].mean(axis=0) - exact).max() < 0.2
    # and their spread is the exact posterior's, not the narrow Gaussian's
    sd = np.sqrt((w @ (prior[:, block] - exact) ** 2) / w.sum())
    assert np.allclose(th[:, block].std(axis=0), sd, rtol=0.1)
    assert sd.min() > 1.2


def test_the_exact_posterior_reaches_voi_from_the_loop():
    over = {"loop.batches": 3, "seed": 3}
    a = run_multi(proactive.load_scenario("corridor-bay", overrides=over | {
        "loop.voi_posterior": "exact"}))
    b = run_multi(proactive.load_scenario("corridor-bay", overrides=over | {
        "loop.voi_posterior": "laplace"}))
    evpi_a, evpi_b = [x["evpi"] for x in a.batches], [x["evpi"] for x in b.batches]
    assert evpi_a[0] == evpi_b[0]  # before any data the posterior is the Gaussian prior
    assert all(e is not None for e in evpi_a) and evpi_a[1:] != evpi_b[1:]
    again = run_multi(proactive.load_scenario("corridor-bay", overrides=over | {
        "loop.voi_posterior": "exact"}))
    assert [x["evpi"] for x in again.batches] == evpi_a  # deterministic


def test_looks_seen_counts_the_steps_robot1_begins_next_to_robot2_before_a_collision():
    sc, w, _ = _corridor_at_prior()
    cols = w.floor.grid.cols
    r2 = 17  # corridor-bay's robot2 cell; 16 and 18 are next to it, 15 is not
    states = np.array([[[14, r2], [15, r2], [16, r2], [16, r2], [15, r2]],
                       [[15, r2], [16, r2], [17, r2], [17, r2], [17, r2]],
                       [[18, r2], [18, r2], [18, r2 + cols], [18, r2], [16, r2]]])
    hits = np.array([-1, 2, -1])
    # trajectory 0: steps 2 and 3 begin at 16 (the last state begins no step);
    # trajectory 1: step 1 begins at 16, step 2 is the collision's; trajectory 2: steps 0,
    # 1 and 3 begin at 18 next to 17 (step 2 begins with robot2 in the bay, two apart)
    assert looks_seen(w, states, hits) == 2 + 1 + 3
    assert looks_seen(w, states[:, :1], hits) == 0


def test_voi_looks_probe_again_by_the_last_probes_plan_while_short():
    from proactive.sim.rollout import SwitchingPolicy

    sc, w, res = _corridor_at_prior()
    kw = BATCH | {"give_up": "glance", "probes": "auto"}
    first, _ = _voi(sc, w, res, **kw)
    assert first.explored and first.details["plan"] is not None
    look = first.details["plan"]  # the whole plan of the hypothesis the glance looked by
    known = prior_result(w, sc.inference)
    known.cov = np.zeros_like(known.cov)  # nothing left to learn: the gate is shut
    shut, pi0 = _voi(sc, w, known, **kw)
    assert not shut.explored and shut.details == {}
    again, pi0 = _voi(sc, w, known, short=True, look=look, **kw)
    assert again.explored and again.details["forced"] and again.details["plan"] is look
    assert [c for _, c in again.plans] == [4, 1] and again.plans[0][0] is pi0
    probe = again.plans[-1][0]
    assert isinstance(probe, SwitchingPolicy) and probe.after is pi0
    # a glance: the look states' own step is the exploit plan's, elsewhere the look's plan
    assert np.array_equal(probe.first[probe.trigger], pi0[probe.trigger])
    assert np.array_equal(probe.first[~probe.trigger], look[~probe.trigger])
    # enough looks, no plan to look by, or a goal floor the look would break: no probe
    assert not _voi(sc, w, known, short=False, look=look, **kw)[0].explored
    assert not _voi(sc, w, known, short=True, look=None, **kw)[0].explored
    assert not _voi(sc, w, known, short=True, look=look, goal_floor=1.0, **kw)[0].explored
    # where the lookahead probes anyway, it chooses as before
    same, _ = _voi(sc, w, res, short=True, look=look, **kw)
    assert same.details["probes"] == first.details["probes"] and "forced" not in same.details


def _batch_records(steps: MultiSteps, batches: int) -> list[dict]:
    """The records of the loop's first ``batches`` batches, run as run_multi runs them."""
    rolls, res, recs = [], None, []
    for b in range(1, batches + 1):
        chosen = steps.plan(b)
        rolls.append(steps.roll(b, chosen))
        data = steps.data(rolls)
        res = steps.fit(b, data, res)
        recs.append(steps.record(b, chosen, rolls[-1], data, res))
    return recs


def test_voi_looks_make_a_second_batch_look_again_where_one_look_shut_the_gate():
    # corridor-parked-slip with the goal floor, root seed 3: batch 1 looks once and robot2
    # does not give way; without loop.voi_looks batch 2 does not look again
    probes, looks = {}, {}
    for k in (0, 3):
        steps = MultiSteps(proactive.load_scenario("corridor-parked-slip", overrides={
            "seed": 3, "loop.goal_floor": 0.6, "loop.voi_looks": k}))
        recs = _batch_records(steps, 2)
        probes[k] = [r["probes"] for r in recs]
        looks[k] = looks_seen(steps.world, steps.states, steps.hits)
        assert all(r["goal_probability"] > 0.6 for r in recs)
    assert probes[0] == [1, 0] and probes[3] == [1, 1]
    assert looks[0] == 1 < looks[3]


def test_voi_looks_do_not_repeat_a_probe_that_never_came_next_to_robot2():
    # corridor-parked, the sweep's trial 11 (root seed 0): batch 1's two probes wait two
    # cells from robot2 (a hypothesis where robot2 leaves when robot1 is near) and never
    # stand next to it; that plan is no look to repeat (before this check it probed in all
    # 29 batches)
    steps = MultiSteps(proactive.load_scenario("corridor-parked", overrides={
        "seed": 4118645239, "loop.goal_floor": 0.6, "loop.voi_looks": 3,
        "loop.voi_posterior": "exact"}))
    probes = [r["probes"] for r in _batch_records(steps, 2)]
    assert probes == [2, 0] and looks_seen(steps.world, steps.states, steps.hits) == 0
