"""Policy iteration on the states a step touches (planner.policy_iteration): every row it
recomputes is the whole step's, so its plans and values are a whole policy iteration's,
bit for bit, on a floor without slip and on one with."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.sparse import csr_matrix
from scipy.sparse.linalg import splu

from proactive.generate import factory_floor, generate_floor
from proactive.inference.fit import initial_belief
from proactive.planner import hypotheses, policy_iteration
from proactive.planner.hypotheses import SOLVE_TOL, improve, improvement, plan_value, solve_system
from proactive.planner.multi import plan
from proactive.planner.policy_iteration import into, upstream, upstream_of
from proactive.runs.assemble import multi_world


@pytest.fixture(scope="module", params=["factory 10x10, no slip", "generated 26, slip 0.2"])
def world(request):
    """A floor above LU_MAX_STATES, its world, the prior's predictive plan and a random
    robot2."""
    sc = (factory_floor(10) if request.param.startswith("factory") else generate_floor(26)).scenario
    w = multi_world(sc)
    assert w.joint.kernel.S > hypotheses.LU_MAX_STATES
    belief = initial_belief(sc.inference, w.F.shape[1] * w.F.shape[2])
    pi0, _, _ = plan(w, belief.policy(w.F), sc.robot1)
    q2 = w.joint.robot2_slots(np.random.default_rng(3).dirichlet(np.ones(5),
                                                                  size=w.floor.n ** 2))
    return sc.robot1.gamma, w, pi0, q2


def whole_steps(jk, q2, R, gamma, pi, V):
    """Policy iteration whose every step is whole: the full backup, the live states'
    whole system, its residual, upstream of the changes by SciPy's search."""
    live, blocks = jk.live, jk.robot2_blocks(q2)
    for _ in range(30):
        new, gain = improvement(jk, q2, R, gamma, pi, V, blocks)
        if gain <= 1e-10 * max(1.0, float(np.abs(V).max())):
            break
        changed = (new[live] != pi[live]).any(axis=1)
        r = (new * R).sum(axis=1)[live]
        M = jk.live_system(q2, new, gamma)
        x = V[live]
        res = r - M @ x
        up = upstream(M, changed)
        atol = SOLVE_TOL * max(1.0, float(np.linalg.norm(r)))
        left = atol * atol - float(res[~up] @ res[~up])
        pi = new
        if left <= 0.0:
            V = plan_value(jk, q2, new, R, gamma, V)
            continue
        idx = np.flatnonzero(up)
        x[idx] += solve_system(M[idx][:, idx], res[idx], atol=float(np.sqrt(left)),
                               lu_max=0)  # as hypotheses._solve
        V = np.zeros(jk.S)
        V[live] = x
    return pi, V


@pytest.mark.parametrize("whole", [policy_iteration.WHOLE_BACKUP, 10 ** 9])
@pytest.mark.parametrize("start", ["the predictive plan", "stay everywhere"])
def test_it_is_whole_policy_iteration_bit_for_bit(world, monkeypatch, whole, start):
    gamma, w, pi0, q2 = world
    monkeypatch.setattr(policy_iteration, "WHOLE_BACKUP", whole)  # 10**9: backups in part
    jk = w.joint.kernel
    if start == "stay everywhere":  # many steps, each on a part
        pi0 = np.eye(5)[np.zeros(jk.S, dtype=int)]
    V0 = plan_value(jk, q2, pi0, w.R, gamma)
    want_pi, want_V = whole_steps(jk, q2, w.R, gamma, pi0, V0)
    sizes = []
    solve = hypotheses.solve_system
    monkeypatch.setattr(hypotheses, "solve_system",
                        lambda M, b, **kw: sizes.append(M.shape[0]) or solve(M, b, **kw))
    pi, _, _, V = improve(jk, q2, w.R, gamma, np.full(jk.S, 1.0 / jk.S), pi0, V=V0)
    assert len(sizes) >= 2 and min(sizes) < len(jk.live)  # steps on a part of it
    assert np.array_equal(pi, want_pi) and np.array_equal(V, want_V)
    M = jk.system(q2, pi, gamma)  # and that is pi's exact value, and pi is optimal
    exact = splu(M.tocsc(), permc_spec="NATURAL").solve((pi * w.R).sum(axis=1))
    assert np.abs(V - exact).max() <= 1e-9
    assert improvement(jk, q2, w.R, gamma, pi, V)[1] <= 1e-9


def test_the_search_back_along_the_plan_is_scipys(world):
    gamma, w, pi0, q2 = world
    jk = w.joint.kernel
    live = jk.live
    M = jk.live_system(q2, pi0, gamma)
    reached = jk.weights(pi0)[live] != 0.0
    rng = np.random.default_rng(0)
    for k in (1, 3, 40):
        sources = np.sort(rng.choice(len(live), size=k, replace=False))
        want = upstream(M, np.isin(np.arange(len(live)), sources))
        got = upstream_of(jk, reached, sources)
        assert np.array_equal(got, want) and 0 < got.sum() <= len(live)


def test_a_part_of_a_step_is_computed_as_the_whole_is(world):
    gamma, w, pi0, q2 = world
    jk = w.joint.kernel
    live = jk.live
    rows = np.sort(np.random.default_rng(1).choice(len(live), size=50, replace=False))
    whole = jk.live_system(q2, pi0, gamma)
    part = jk.live_rows(q2, jk.weights_at(pi0, live[rows]), rows, gamma)
    for got, want in zip((part.data, part.indices, part.indptr),
                         (whole[rows].data, whole[rows].indices, whole[rows].indptr),
                         strict=True):
        assert np.array_equal(got, want)
    V = np.random.default_rng(2).standard_normal(jk.S)
    blocks = jk.robot2_blocks(q2)
    assert np.array_equal(jk.backup_rows(q2, V, rows, blocks), jk.expect_live(q2, V, blocks)[rows])
    soft = np.random.default_rng(4).dirichlet(np.ones(5), size=jk.S)  # a stochastic plan
    assert np.allclose(jk.weights_at(soft, live[rows]), jk.weights(soft)[live[rows]],
                       rtol=0, atol=1e-15)
    assert np.array_equal(jk.weights_at(pi0, live[rows]), jk.weights(pi0)[live[rows]])


def test_a_backup_is_redone_where_a_move_leads_into_the_change(world):
    gamma, w, pi0, q2 = world
    jk = w.joint.kernel
    live = jk.live
    rows = np.array([0, len(live) // 2])
    cols = jk._live_columns.reshape(len(live), -1)
    want = np.flatnonzero(np.isin(cols, rows).any(axis=1))
    assert np.array_equal(into(jk, rows), want)
    assert np.array_equal(into(jk, np.arange(len(live))), np.arange(len(live)))


def test_upstream_finds_the_states_that_lead_to_the_sources():
    # 0 -> 1 -> 2 <- 3, 4 -> 4: rows lead to their entries' columns
    rows, cols = [0, 1, 3, 4, 2], [1, 2, 2, 4, 2]
    M = csr_matrix((np.ones(5), (rows, cols)), shape=(5, 5))
    at = np.zeros(5, dtype=bool)
    at[2] = True
    assert upstream(M, at).tolist() == [True, True, True, True, False]
    at[:] = False
    at[1] = True
    assert upstream(M, at).tolist() == [True, True, False, False, False]
