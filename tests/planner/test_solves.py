"""voi's policy evaluations on large floors: BiCGSTAB with a random shadow residual, the
live states' system, the start values on the reachable states, solves that start from a
value given, and the threads over hypotheses."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.sparse.linalg import bicgstab as scipy_bicgstab
from scipy.sparse.linalg import splu

import proactive
from proactive.generate import factory_floor
from proactive.inference.fit import initial_belief
from proactive.planner import hypotheses
from proactive.planner.hypotheses import (
    plan_start_value,
    plan_value,
    switching_start_value,
    switching_value,
)
from proactive.planner.krylov import bicgstab, shadow
from proactive.planner.multi import hypotheses_of, plan, rule_of, task_of
from proactive.planner.voi import Exploit, look_plan, look_states, value_of_information
from proactive.runs.assemble import multi_world
from proactive.sim.rollout import SwitchingPolicy
from proactive.threads import POOL_VAR, map_threads


@pytest.fixture(scope="module")
def factory():
    """A 10 x 10 factory floor (racks: half its joint states are ones two robots cannot
    be in), its world, the prior's predictive plan and a random robot2."""
    sc = factory_floor(10).scenario
    w = multi_world(sc)
    belief = initial_belief(sc.inference, w.F.shape[1] * w.F.shape[2])
    pi0, _, _ = plan(w, belief.policy(w.F), sc.robot1)
    q2 = w.joint.robot2_slots(np.random.default_rng(3).dirichlet(np.ones(5),
                                                                  size=w.floor.n ** 2))
    return sc, w, pi0, q2


def _lu_value(w, q2, pi, gamma):
    M = w.joint.kernel.system(q2, pi, gamma)
    return splu(M, permc_spec="NATURAL").solve((pi * w.R).sum(axis=1))


def test_bicgstab_solves_a_goal_reward_system_where_scipys_breaks_down(factory):
    sc, w, pi0, q2 = factory
    M = w.joint.kernel.system(q2, pi0, sc.robot1.gamma).tocsr()
    b = (pi0 * w.R).sum(axis=1)  # a reward on the goal's joint states only
    atol = 1e-12 * np.linalg.norm(b)
    _, info = scipy_bicgstab(M, b, rtol=0.0, atol=atol, maxiter=2000)
    assert info < 0  # SciPy's shadow residual is b: a breakdown
    x, done = bicgstab(M, b, atol)
    assert done and np.abs(x - _lu_value(w, q2, pi0, sc.robot1.gamma)).max() <= 1e-10
    assert np.array_equal(x, bicgstab(M, b, atol)[0])  # the same shadow, the same x
    assert np.array_equal(shadow(len(b)), shadow(len(b)))


def test_the_live_states_system_is_the_whole_systems_solution(factory):
    sc, w, pi0, q2 = factory
    jk, gamma = w.joint.kernel, sc.robot1.gamma
    assert len(jk.live) < 0.55 * jk.S
    live = np.zeros(jk.S, dtype=bool)
    live[jk.live] = True
    V = np.zeros(jk.S)
    V[live] = splu(jk.live_system(q2, pi0, gamma).tocsc()).solve((pi0 * w.R).sum(axis=1)[live])
    whole = _lu_value(w, q2, pi0, gamma)
    assert np.abs(V - whole).max() <= 1e-10 and np.all(whole[~live] == 0.0)
    v = np.random.default_rng(0).random(jk.S)
    v[-1] = 0.0
    E = jk.expect(q2, v)
    assert np.array_equal(E[live], jk.expect_live(q2, v)) and np.all(E[~live] == 0.0)
    full = (jk.matrix(q2, pi0) @ v)[live]  # robot1's plan: its rows of P_pi v
    assert np.abs((pi0 * E).sum(axis=1)[live] - full).max() <= 1e-12


def test_start_values_on_the_reachable_states_are_the_whole_solves(factory, monkeypatch):
    sc, w, pi0, q2 = factory
    jk, gamma, start = w.joint.kernel, sc.robot1.gamma, np.append(w.starts, 0.0)
    whole = _lu_value(w, q2, pi0, gamma)
    switching = SwitchingPolicy(look_plan(w, w.pi2, gamma), pi0, look_states(w))
    lu_switch = float(start @ switching_value(jk, q2, switching, whole, w.R, gamma))
    monkeypatch.setattr(hypotheses, "LU_MAX_STATES", 0)  # the large floors' path
    assert plan_start_value(jk, q2, pi0, w.R, gamma, start) == \
        pytest.approx(float(start @ whole), abs=1e-10)
    assert switching_start_value(jk, q2, switching, whole, w.R, gamma, start) == \
        pytest.approx(lu_switch, abs=1e-10)
    assert np.abs(plan_value(jk, q2, pi0, w.R, gamma) - whole).max() <= 1e-10


def test_a_start_value_solve_starts_from_the_value_it_is_given(factory, monkeypatch):
    # from the exact value a solve has nothing left to do but check its residual; from a
    # near one, little
    sc, w, pi0, q2 = factory
    jk, gamma, start = w.joint.kernel, sc.robot1.gamma, np.append(w.starts, 0.0)
    whole = _lu_value(w, q2, pi0, gamma)
    switching = SwitchingPolicy(look_plan(w, w.pi2, gamma), pi0, look_states(w))
    V_switch = switching_value(jk, q2, switching, whole, w.R, gamma)
    products = []

    def counted(M, b, atol, x0=None):
        class Counted:
            shape = M.shape

            def __matmul__(self, x):
                products.append(1)
                return M @ x
        return bicgstab(Counted(), b, atol, x0)

    monkeypatch.setattr(hypotheses, "LU_MAX_STATES", 0)
    monkeypatch.setattr(hypotheses, "bicgstab", counted)
    counts, values = [], []
    for x0 in (None, whole):
        products.clear()
        values.append(plan_start_value(jk, q2, pi0, w.R, gamma, start, x0))
        counts.append(len(products))
    assert values == pytest.approx([float(start @ whole)] * 2, abs=1e-10)
    assert counts[0] > 10 and counts[1] <= 2  # the residual, before and after
    for x0 in (None, V_switch):  # V_switch: to 1e-10, not to the solve's 1e-12
        products.clear()
        assert switching_start_value(jk, q2, switching, whole, w.R, gamma, start, x0) == \
            pytest.approx(float(start @ V_switch), abs=1e-9)
        counts.append(len(products))
    assert counts[3] < counts[2] / 2


def test_map_threads_keeps_the_order(monkeypatch):
    monkeypatch.setenv(POOL_VAR, "3")
    assert map_threads(lambda x: x * x, range(10)) == [x * x for x in range(10)]
    monkeypatch.setenv(POOL_VAR, "1")
    assert map_threads(lambda x: -x, [1, 2]) == [-1, -2]


@pytest.mark.parametrize("name", ["corridor-bay", None])
def test_voi_decides_the_same_in_one_thread_or_several(name, monkeypatch):
    # each hypothesis is solved on its own: its thread changes no bit of the decision
    sc = proactive.load_scenario(name) if name else factory_floor(10).scenario
    w = multi_world(sc)
    belief = initial_belief(sc.inference, w.F.shape[1] * w.F.shape[2])
    kappa, pi2_hat = sc.inference.temperature, belief.policy(w.F)
    pi0, _, _ = plan(w, pi2_hat, sc.robot1)

    def decide(threads: str):
        monkeypatch.setenv(POOL_VAR, threads)
        hyp = hypotheses_of(w, belief, 8, kappa, np.random.default_rng(1))
        exploit = Exploit(pi0, w.joint.robot2_slots(pi2_hat),
                          lambda: look_plan(w, pi2_hat, sc.robot1.gamma))
        d = value_of_information(w, hyp, task_of(w, sc.robot1.gamma, sc.loop), exploit,
                                 rule_of(sc.loop), batches_left=29,
                                 rng=np.random.default_rng(2))
        return d.evpi, d.option, d.scores

    assert decide("1") == decide("2")
