"""Algorithm 1 (run_single) and Algorithm 3 (run_update) on tiny budgets."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

import proactive.planner.single as single
from proactive.config import load_scenario
from proactive.inference.metrics import l1
from proactive.inference.result import FitResult
from proactive.planner.single import active_starts, entropy
from proactive.runs.assemble import run_scenario, single_world
from tests.helpers import SCENARIOS

KEYS = {"batch", "l1", "error_fraction", "goal_reached", "collisions", "trajectories",
        "steps", "iterations", "converged", "loglik", "inference_seconds", "start_entropy",
        "outcome_error_fraction"}
ESTIMATORS = ["laplace", "pgpe"]


def _small(sc, estimator: str = "laplace", **loop):
    inf = sc.inference
    if estimator == "pgpe":
        inf = replace(inf, estimator="pgpe", samples=40, history=5, min_iterations=8,
                      max_iterations=25)
    return replace(sc, inference=inf, loop=replace(sc.loop, **loop))


def ch4_single(estimator: str = "laplace", **loop):
    return _small(load_scenario(SCENARIOS / "ch4-single.toml"), estimator,
                  **{"batches": 3, **loop})


def ch4_update(estimator: str = "laplace", **loop):
    return _small(load_scenario(SCENARIOS / "ch4-update.toml"), estimator, **loop)


def _timeless(batches):
    return [{k: v for k, v in b.items() if k != "inference_seconds"} for b in batches]


def test_scenario_files_load_with_the_thesis_tables():
    s, lng, u = (load_scenario(SCENARIOS / f"ch4-{n}.toml") for n in ("single", "long", "update"))
    assert (s.loop.algorithm, s.loop.batches, s.loop.trajectories, s.loop.length) == \
        ("single", 20, 2, 4)
    assert (lng.loop.algorithm, lng.loop.batches, lng.loop.trajectories, lng.loop.length) == \
        ("single", 20, 10, 6)
    assert (u.loop.algorithm, u.loop.batches, u.loop.trajectories, u.loop.length) == \
        ("update", 2, 5, 2)
    assert (u.floor.rows, u.floor.cols) == (8, 8)
    for sc in (s, lng, u):
        inf = sc.inference
        assert (inf.sigma, inf.temperature, inf.step, inf.momentum, inf.samples, inf.nu_min,
                inf.known_threshold) == (2.0, 0.5, "auto", 0.2, 1000, 0.4, 0.4)
        assert sc.loop.active


@pytest.mark.parametrize("estimator", ESTIMATORS)
def test_l1_per_batch_and_data_grows(estimator):
    sc = ch4_single(estimator)
    T, L = sc.loop.trajectories, sc.loop.length
    out = run_scenario(sc, algorithm="single")
    assert len(out.batches) == 3
    for b, rec in enumerate(out.batches, 1):
        assert set(rec) == KEYS
        assert rec["batch"] == b
        assert rec["trajectories"] == b * T and rec["steps"] == b * T * L
        assert np.isfinite(rec["l1"]) and rec["l1"] >= 0
        assert rec["goal_reached"] is None and rec["collisions"] is None
    assert out.states.shape == (3 * T, L + 1) and out.hidden_actions.shape == (3 * T, L)
    w = out.world
    assert out.batches[-1]["l1"] == pytest.approx(l1(w.pi2, out.pi_hat, w.scored))
    assert len(out.l1_path) == len(out.fit.path["mu"])
    assert set(out.timings) >= {"rollout", "inference"}
    assert out.batches[0]["start_entropy"] == pytest.approx(np.log(w.start_cells.sum()))


@pytest.mark.parametrize("estimator", ESTIMATORS)
def test_active_and_passive_share_batch_one(estimator):
    act = run_scenario(ch4_single(estimator, active=True), algorithm="single")
    pas = run_scenario(ch4_single(estimator, active=False), algorithm="single")
    T = act.batches[0]["trajectories"]
    assert np.array_equal(act.states[:T], pas.states[:T])
    assert np.array_equal(act.hidden_actions[:T], pas.hidden_actions[:T])
    assert _timeless(act.batches[:1]) == _timeless(pas.batches[:1])
    # from batch 2 on the active arm draws from Eq. 4.3, not the uniform distribution
    assert act.batches[1]["start_entropy"] < pas.batches[1]["start_entropy"]
    assert pas.batches[1]["start_entropy"] == pas.batches[0]["start_entropy"]


def test_batch_one_is_run_batch_and_runs_are_prefix_stable():
    sc = ch4_single()
    one = run_scenario(replace(sc, loop=replace(sc.loop, batches=1)), algorithm="single")
    ref = run_scenario(sc, algorithm="batch")
    assert np.array_equal(one.states, ref.states) and np.array_equal(one.fit.mu, ref.fit.mu)
    two = run_scenario(replace(sc, loop=replace(sc.loop, batches=2)), algorithm="single")
    three = run_scenario(sc, algorithm="single")
    assert _timeless(three.batches[:2]) == _timeless(two.batches)
    assert np.array_equal(three.states[: len(two.states)], two.states)


@pytest.mark.parametrize("estimator", ESTIMATORS)
def test_same_seed_same_run(estimator):
    a = run_scenario(ch4_single(estimator), algorithm="single")
    b = run_scenario(ch4_single(estimator), algorithm="single")
    assert _timeless(a.batches) == _timeless(b.batches)
    assert np.array_equal(a.states, b.states) and np.array_equal(a.fit.mu, b.fit.mu)
    assert np.array_equal(a.l1_path, b.l1_path)
    c = run_scenario(replace(ch4_single(estimator), seed=1), algorithm="single")
    assert not np.array_equal(a.states, c.states)


def test_active_starts_follow_eq_4_3(monkeypatch):
    """With nu huge on one kernel's parameters only, starts concentrate at that kernel."""
    sc = ch4_single(batches=2, trajectories=4000, length=1)
    sc = replace(sc, inference=replace(sc.inference, sigma=0.7))
    world = single_world(sc)
    K = len(world.centres)
    hot = 3  # kernel centred on cell 12
    nu = np.full(K * 5, 0.01)
    nu[hot * 5:(hot + 1) * 5] = 100.0

    def fake_fit(data, settings, rng, **kw):
        z = np.zeros(K * 5)
        return FitResult(mu=z, nu=nu.copy(), loglik=0.0, iterations=1, converged=True,
                         estimator="fake", likelihood="exact", history={"mu": z[None]})

    monkeypatch.setattr(single, "fit", fake_fit)
    out = run_scenario(sc, algorithm="single")
    expect = active_starts(world, nu, sc.inference.known_threshold)
    starts = out.states[4000:, 0]
    freq = np.bincount(starts, minlength=world.floor.n) / len(starts)
    assert np.abs(freq - expect).max() < 0.03
    assert out.batches[1]["start_entropy"] == pytest.approx(entropy(expect))
    near = world.floor.geodesic[world.centres[hot]][starts] <= 1
    assert near.mean() > 0.8  # uniform starts would put about 5/25 there
    assert np.bincount(starts).argmax() == world.centres[hot]


def test_start_entropy_is_eq_4_3_of_the_previous_fit():
    sc = ch4_single(batches=1)
    first = run_scenario(sc, algorithm="single")
    two = run_scenario(replace(sc, loop=replace(sc.loop, batches=2)), algorithm="single")
    dist = active_starts(first.world, first.fit.nu, sc.inference.known_threshold)
    assert two.batches[1]["start_entropy"] == pytest.approx(entropy(dist))


@pytest.mark.parametrize("estimator", ESTIMATORS)
def test_warm_start_from_previous_batch(monkeypatch, estimator):
    calls, real = [], single.fit

    def spy(data, settings, rng, *, mu=None, nu=None, progress=None):
        res = real(data, settings, rng, mu=mu, nu=nu, progress=progress)
        calls.append((mu, nu, res))
        return res

    monkeypatch.setattr(single, "fit", spy)
    run_scenario(ch4_single(estimator, batches=3), algorithm="single")
    assert calls[0][0] is None and calls[0][1] is None  # batch 1 from the prior
    assert len(calls) == 3
    for i in (1, 2):
        mu, nu, prev = calls[i][0], calls[i][1], calls[i - 1][2]
        assert np.array_equal(mu, prev.mu) and np.array_equal(nu, prev.nu)


def test_pgpe_second_fit_starts_at_batch_one_mu():
    sc = ch4_single("pgpe", batches=1)
    mu1 = run_scenario(sc, algorithm="single").fit.mu
    two = run_scenario(replace(sc, loop=replace(sc.loop, batches=2)), algorithm="single")
    first_row = two.fit.path["mu"][0]  # after one PGPE step from mu1
    # much nearer batch 1's mu than the prior mean mu0 = 0 a cold start would begin at
    assert np.linalg.norm(first_row - mu1) < 0.5 * np.linalg.norm(first_row)


def test_fixed_start_cell_disables_active_starts():
    sc = ch4_single()
    sc = replace(sc, robot2=replace(sc.robot2, start=10))
    act = run_scenario(sc, algorithm="single")
    pas = run_scenario(replace(sc, loop=replace(sc.loop, active=False)), algorithm="single")
    assert (act.states[:, 0] == 10).all()
    assert _timeless(act.batches) == _timeless(pas.batches)
    assert all(b["start_entropy"] == 0 for b in act.batches)


def test_progress_counts_batches():
    class Bar:
        total, n = None, 0

        def update(self, k):
            self.n += k

        def refresh(self):
            pass

    bar = Bar()
    run_scenario(ch4_single(batches=2), bar, algorithm="single")
    assert (bar.total, bar.n) == (2, 2)


@pytest.mark.parametrize("estimator", ESTIMATORS)
def test_update_arms_share_batch_one_and_differ_in_batch_two(estimator):
    act = run_scenario(ch4_update(estimator, active=True), algorithm="update")
    pas = run_scenario(ch4_update(estimator, active=False), algorithm="update")
    T = act.batches[0]["trajectories"]
    assert [len(act.batches), len(pas.batches)] == [2, 2]
    assert act.batches[1]["trajectories"] == pas.batches[1]["trajectories"] == 2 * T
    assert np.array_equal(act.states[:T], pas.states[:T])
    assert np.array_equal(act.hidden_actions[:T], pas.hidden_actions[:T])
    assert _timeless(act.batches[:1]) == _timeless(pas.batches[:1])
    assert not np.array_equal(act.states[T:], pas.states[T:])
    assert act.batches[1]["l1"] != pas.batches[1]["l1"]
    assert act.batches[1]["start_entropy"] < pas.batches[1]["start_entropy"]


def test_update_always_two_batches_and_passive_is_alg1_passive():
    sc = ch4_update(active=False, batches=7)
    upd = run_scenario(sc, algorithm="update")
    alg1 = run_scenario(replace(sc, loop=replace(sc.loop, batches=2)), algorithm="single")
    assert len(upd.batches) == 2
    assert _timeless(upd.batches) == _timeless(alg1.batches)
    assert np.array_equal(upd.states, alg1.states)
