"""Value iteration and policy evaluation on a joint floor's live block (sim.joint.LiveBlock):
the whole model's values, backups, plan and sweeps, bit for bit, on floors without slip
and with."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import proactive
from proactive.generate import factory_floor, generate_floor
from proactive.planner import em, vi
from proactive.runs.assemble import multi_world

FLOORS = {"factory 10x10, no slip": lambda: factory_floor(10).scenario,
          "generated 26, slip 0.2": lambda: generate_floor(26).scenario,
          "generated 0, slip 0.1": lambda: generate_floor(0).scenario,
          "ch4-multi": lambda: proactive.load_scenario("ch4-multi")}


@pytest.fixture(scope="module", params=list(FLOORS))
def model(request):
    sc = FLOORS[request.param]()
    w = multi_world(sc)
    pi2 = np.random.default_rng(0).dirichlet(np.ones(5), size=w.floor.n ** 2)
    return w, w.joint.slot_model(pi2), sc.robot1.gamma


def whole(P):
    """The same model without its live block."""
    return dataclasses.replace(P, occupiable=None)


def test_value_iteration_on_the_block_is_the_whole_models(model, monkeypatch):
    w, P, gamma = model
    used = []
    sweep = vi._block_value_iteration
    monkeypatch.setattr(vi, "_block_value_iteration", lambda *a: used.append(1) or sweep(*a))
    got = vi.sparse_value_iteration(P, w.R, gamma)
    assert used  # on the block
    want = vi.sparse_value_iteration(whole(P), w.R, gamma)
    assert len(used) == 1 and got[3] == want[3] > 10
    for g, x in zip(got[:3], want[:3], strict=True):
        assert np.array_equal(g, x)


def test_a_backup_on_the_block_is_the_whole_models(model):
    w, P, _ = model
    block = P.live_block()
    assert block is not None and len(block.states) < P.S
    v = np.zeros(P.S)
    v[block.states] = np.random.default_rng(1).standard_normal(len(block.states))
    got = block.expect_T(np.append(v[block.states], 0.0))
    assert np.array_equal(got, P.expect_T(v)[:, block.states])


def test_a_reward_off_the_block_takes_the_whole_model(monkeypatch):
    sc = factory_floor(10).scenario  # racks: states off the block
    w = multi_world(sc)
    P = w.joint.slot_model(np.full((w.floor.n ** 2, 5), 0.2))
    off = np.setdiff1d(np.arange(P.S - 1), P.live_block().states)
    R = w.R.copy()
    R[off[0], 2] = 1.0  # a state two robots cannot be in: the whole model's sweeps
    monkeypatch.setattr(vi, "_block_value_iteration", lambda *a: pytest.fail("on the block"))
    got = vi.sparse_value_iteration(P, R, sc.robot1.gamma)
    want = vi.sparse_value_iteration(whole(P), R, sc.robot1.gamma)
    assert np.array_equal(got[0], want[0]) and got[0][off[0]] > 0


def test_a_plans_value_on_the_block_is_the_whole_models(model, monkeypatch):
    w, P, gamma = model
    plan = vi.sparse_value_iteration(P, w.R, gamma)[2]
    used = []
    steps = em._evaluate_block
    monkeypatch.setattr(em, "_evaluate_block", lambda *a: used.append(1) or steps(*a))
    got = em.PolicyEvaluator(P).value(w.R, gamma, plan)
    want = em.PolicyEvaluator(whole(P)).value(w.R, gamma, plan)
    assert np.array_equal(got, want) and got.any()
    assert bool(used) == (P.S > em.DIRECT_MAX_STATES)  # the block above the direct solves
