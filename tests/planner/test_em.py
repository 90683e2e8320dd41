import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.sparse import csr_matrix

import proactive.planner.em as em
from proactive.planner.em import (
    EMResult,
    backward_messages,
    em_plan,
    forward_messages,
    policy_matrix,
    policy_value,
    reward_probability,
)
from proactive.planner.vi import value_iteration

GAMMA = 0.9
STAY = 0
MOVES = [(0, 0), (-1, 0), (1, 0), (0, 1), (0, -1)]  # Stay, N, S, E, W


def random_mdp(rng, S, A, k):
    """Dense T (S, A, S) with k successors per (s, a), reward in [0, 1)."""
    T = np.zeros((S, A, S))
    for s in range(S):
        for a in range(A):
            T[s, a, rng.choice(S, k, replace=False)] = rng.dirichlet(np.ones(k))
    return T, rng.random((S, A))


def grid_mdp(rows, cols):
    """Deterministic grid, actions Stay/N/S/E/W, walls -> stay; reward 1 for Stay at 0."""
    S = rows * cols
    T = np.zeros((S, 5, S))
    for s in range(S):
        r, c = divmod(s, cols)
        for a, (dr, dc) in enumerate(MOVES):
            r2, c2 = r + dr, c + dc
            T[s, a, r2 * cols + c2 if 0 <= r2 < rows and 0 <= c2 < cols else s] = 1.0
    R = np.zeros((S, 5))
    R[0, STAY] = 1.0
    return T, R


def to_csr(T):
    return [csr_matrix(T[:, a, :]) for a in range(T.shape[1])]


def worlds():
    rng = np.random.default_rng(7)
    return {"random12": random_mdp(rng, 12, 3, 3), "random20": random_mdp(rng, 20, 4, 5),
            "grid4x4": grid_mdp(4, 4)}


@pytest.mark.parametrize("name", ["random12", "random20", "grid4x4"])
def test_em_approaches_value_iteration_as_z_and_h_grow(name):
    T, R = worlds()[name]
    P = to_csr(T)
    V_star, Q, _ = value_iteration(T, R, GAMMA)
    gaps = []
    for Z, H in [(5, 5), (30, 15), (200, 60)]:
        res = em_plan(P, R, GAMMA, horizon=H, iterations=Z)
        V = policy_value(P, R, GAMMA, res.pi)
        assert (V <= V_star + 1e-8).all()  # never better than optimal
        gaps.append(np.mean(V_star - V) / np.mean(np.abs(V_star)))
    assert gaps[0] > gaps[1] > gaps[2], gaps
    assert gaps[2] < 1e-2, gaps
    top = np.sort(Q, axis=1)
    unique = top[:, -1] - top[:, -2] > 1e-2 * np.abs(Q).max()
    assert unique.sum() >= len(Q) // 3
    assert (res.pi.argmax(axis=1)[unique] == Q.argmax(axis=1)[unique]).all()


def test_result_fields_and_value_is_exact_evaluation():
    T, R = worlds()["random12"]
    P = to_csr(T)
    res = em_plan(P, R, GAMMA, horizon=10, iterations=7)
    assert isinstance(res, EMResult)
    assert res.pi.shape == R.shape and res.V.shape == (12,)
    assert res.likelihood.shape == (7,) and res.iterations == 7 and res.seconds >= 0
    np.testing.assert_allclose(res.V, policy_value(P, R, GAMMA, res.pi), atol=1e-10)


# -- forward message orientation -------------------------------------------------------


def chain():
    """0 -> 1 -> 2 -> 2 (P_pi rows are 'from', columns 'to')."""
    return csr_matrix(np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [0.0, 0.0, 1.0]]))


def test_forward_message_moves_mass_along_rows():
    # alpha_1 = P.T @ delta_0 = delta_1; with P @ alpha mass would vanish (nothing enters 0)
    alpha_hat = forward_messages(chain(), np.array([1.0, 0.0, 0.0]), 0.5, horizon=3)
    np.testing.assert_allclose(alpha_hat, [1.0, 0.5, 0.25])
    beta_hat = backward_messages(chain(), np.array([0.0, 0.0, 1.0]), 0.5, horizon=3)
    np.testing.assert_allclose(beta_hat, [0.25, 0.75, 1.75])  # beta_1 = [0, 1, 1]


def test_likelihood_is_the_forward_sum_over_the_time_prior():
    # P(r=1; pi) = sum_{T<H} P(T) alpha_T . beta_0; holds only with alpha_{t+1} = P_pi.T alpha_t
    rng = np.random.default_rng(3)
    T, R = random_mdp(rng, 9, 3, 2)
    P = to_csr(T)
    start = np.eye(9)[0]
    pi0 = rng.dirichlet(np.ones(3), size=9)
    H = 6
    res = em_plan(P, R, GAMMA, horizon=H, iterations=1, start=start, pi0=pi0)
    P_pi = policy_matrix(P, pi0)
    beta0 = (pi0 * reward_probability(R)).sum(axis=1)
    alpha_hat = forward_messages(P_pi, start, GAMMA, H)
    assert res.likelihood[0] == pytest.approx((1 - GAMMA) * alpha_hat @ beta0, rel=1e-12)
    wrong = sum(GAMMA**t * np.linalg.matrix_power(P_pi.toarray(), t) @ start for t in range(H))
    assert abs((1 - GAMMA) * wrong @ beta0 - res.likelihood[0]) > 1e-3


def test_only_states_reached_from_start_are_updated():
    # actions: 0 = go (0->1->2->2, 3->2), 1 = stay; reward for staying in 2.
    go = np.array([[0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 1, 0], [0, 0, 1, 0]], dtype=float)
    P = [csr_matrix(go), csr_matrix(np.eye(4))]
    R = np.zeros((4, 2))
    R[2, 1] = 1.0
    start = np.array([1.0, 0.0, 0.0, 0.0])
    res = em_plan(P, R, GAMMA, horizon=5, iterations=20, start=start)
    assert res.pi[0, 0] > 0.9 and res.pi[1, 0] > 0.9 and res.pi[2, 1] > 0.9  # reached
    np.testing.assert_array_equal(res.pi[3], [0.5, 0.5])  # 3 is never reached from 0
    uniform = em_plan(P, R, GAMMA, horizon=5, iterations=20)
    assert uniform.pi[3, 0] > 0.9


# -- Remark 3.1.1 ------------------------------------------------------------------------


def test_states_beyond_the_horizon_keep_the_initial_policy():
    T, R = grid_mdp(4, 4)
    P = to_csr(T)
    H = 3
    res = em_plan(P, R, GAMMA, horizon=H, iterations=50)
    dist = np.add(*np.divmod(np.arange(16), 4))  # Manhattan distance to cell 0
    far = dist > H
    assert far.sum() == 6
    np.testing.assert_array_equal(res.pi[far], np.full((6, 5), 0.2))
    assert (res.pi[far].argmax(axis=1) == STAY).all()  # the thesis's "Empty action"
    _, Q, _ = value_iteration(T, R, GAMMA)
    near = ~far & (dist > 0)
    moves = res.pi[near].argmax(axis=1)
    assert np.allclose(Q[near, moves], Q[near].max(axis=1), atol=1e-9)  # a shortest-path move
    assert res.pi[0].argmax() == STAY
    # a long enough horizon reaches every state: all mass goes to optimal actions
    full = em_plan(P, R, GAMMA, horizon=8, iterations=50)
    optimal = np.isclose(Q, Q.max(axis=1, keepdims=True), atol=1e-9)
    assert ((full.pi * optimal).sum(axis=1) > 0.999).all()


# -- likelihood, normalisation, degenerate reward -------------------------------------------


@pytest.mark.parametrize("name", ["random12", "random20", "grid4x4"])
def test_likelihood_never_decreases_with_a_long_horizon(name):
    T, R = worlds()[name]
    P = to_csr(T)
    S = len(T)
    for start in (None, np.eye(S)[0]):
        res = em_plan(P, R, GAMMA, horizon=250, iterations=40, start=start)
        assert (np.diff(res.likelihood) >= -1e-12).all()
        assert res.likelihood[-1] > res.likelihood[0]
        assert (res.likelihood > 0).all() and (res.likelihood <= 1).all()


#: random MDP sizes for the property tests: generator seed, states, actions, horizon, Z
MDP_CASES = dict(seed=st.integers(0, 10_000), S=st.integers(2, 12), A=st.integers(1, 4),
                 H=st.integers(1, 12), Z=st.integers(0, 15))


@settings(max_examples=25, deadline=None)
@given(**MDP_CASES)
def test_policy_rows_are_distributions(seed, S, A, H, Z):
    rng = np.random.default_rng(seed)
    T, R = random_mdp(rng, S, A, min(S, 2))
    start = rng.dirichlet(np.ones(S)) * (rng.random(S) < 0.5)
    start = None if start.sum() == 0 else start
    res = em_plan(to_csr(T), R - 3.0, GAMMA, horizon=H, iterations=Z, start=start)
    assert np.isfinite(res.pi).all() and (res.pi >= 0).all()
    np.testing.assert_allclose(res.pi.sum(axis=1), 1.0, atol=1e-12)
    assert np.isfinite(res.likelihood).all() and np.isfinite(res.V).all()


def dense_em(T, R, gamma, H, Z, start):
    """Reference EM, written out on dense arrays: alpha_t and beta_tau one by one."""
    S, A, _ = T.shape
    rp = reward_probability(R)
    pi = np.full((S, A), 1.0 / A)
    for _ in range(Z):
        P_pi = np.einsum("sa,sat->st", pi, T)
        alphas, betas = [start / start.sum()], [(pi * rp).sum(axis=1)]
        for _ in range(H - 1):
            alphas.append(alphas[-1] @ P_pi)
            betas.append(P_pi @ betas[-1])
        alpha_hat = sum(gamma**t * a for t, a in enumerate(alphas))
        beta_hat = sum(gamma**t * b for t, b in enumerate(betas))
        w = pi * (rp + gamma * T @ beta_hat)
        norm = w.sum(axis=1)
        update = (alpha_hat > 0) & (norm > 0)
        pi[update] = w[update] / norm[update, None]
    return pi


@settings(max_examples=30, deadline=None)
@given(**MDP_CASES)
def test_em_matches_a_dense_reference(seed, S, A, H, Z):
    # sparse starts and rewards, so that where alpha_hat > 0 and the policy's support
    # both change along the way
    rng = np.random.default_rng(seed)
    T, _ = random_mdp(rng, S, A, min(S, 2))
    R = np.where(rng.random((S, A)) < 0.2, 1.0, 0.0)
    start = np.where(rng.random(S) < 0.3, rng.random(S), 0.0)
    start[rng.integers(S)] = 1.0
    res = em_plan(to_csr(T), R, GAMMA, horizon=H, iterations=Z, start=start)
    np.testing.assert_allclose(res.pi, dense_em(T, R, GAMMA, H, Z, start), atol=1e-12)


def test_constant_reward_gives_no_nan_and_keeps_the_policy():
    T, _ = worlds()["random12"]
    R = np.full((12, 3), 2.5)
    pi0 = np.random.default_rng(0).dirichlet(np.ones(3), size=12)
    res = em_plan(to_csr(T), R, GAMMA, horizon=10, iterations=5, pi0=pi0)
    assert np.isfinite(res.pi).all() and np.isfinite(res.likelihood).all()
    np.testing.assert_allclose(res.pi, pi0)
    np.testing.assert_array_equal(res.likelihood, 0.0)
    np.testing.assert_allclose(res.V, 2.5 / (1 - GAMMA))
    np.testing.assert_array_equal(reward_probability(R), 0.0)


def test_reward_probability_rescales_to_unit_interval():
    R = np.array([[-2.0, 0.0], [2.0, 1.0]])
    np.testing.assert_allclose(reward_probability(R), [[0.0, 0.5], [1.0, 0.75]])


# -- policy evaluation and the union pattern ------------------------------------------------


def brute_force_value(T, R, gamma, pi, sweeps=3000):
    S, A, _ = T.shape
    V = np.zeros(S)
    for _ in range(sweeps):
        V = np.array([sum(pi[s, a] * (R[s, a] + gamma * sum(T[s, a, t] * V[t] for t in range(S)))
                          for a in range(A)) for s in range(S)])
    return V


def test_policy_value_agrees_with_a_brute_force_loop(monkeypatch):
    rng = np.random.default_rng(11)
    T, R = random_mdp(rng, 6, 3, 3)
    pi = rng.dirichlet(np.ones(3), size=6)
    expected = brute_force_value(T, R, 0.8, pi, sweeps=300)
    np.testing.assert_allclose(policy_value(to_csr(T), R, 0.8, pi), expected, atol=1e-10)
    monkeypatch.setattr(em, "DIRECT_MAX_STATES", 0)  # the iterative branch used for large S
    np.testing.assert_allclose(policy_value(to_csr(T), R, 0.8, pi), expected, atol=1e-9)


@pytest.mark.parametrize("shared", [True, False])
def test_message_operator_builds_the_same_policy_matrix(shared):
    rng = np.random.default_rng(5)
    S, A, k = 30, 4, 3
    cols = rng.integers(0, S, (S, k))
    P = []
    for _ in range(A):
        c = cols if shared else rng.integers(0, S, (S, k))
        w = rng.dirichlet(np.ones(k), size=S)
        P.append(csr_matrix((w.ravel(), c.ravel(), np.arange(0, S * k + 1, k)), shape=(S, S)))
    ops = em._Messages(P)
    pi = rng.dirichlet(np.ones(A), size=S)
    P_pi = policy_matrix(P, pi)
    np.testing.assert_allclose(ops.set_policy(np.ascontiguousarray(pi.T)).toarray(),
                               P_pi.toarray(), atol=1e-15)
    v = rng.random(S)
    np.testing.assert_allclose(ops.expect_T(v), np.stack([p @ v for p in P]))
    np.testing.assert_allclose(ops.backward(v, 0.7, 6), backward_messages(P_pi, v, 0.7, 6),
                               rtol=1e-14)
    np.testing.assert_allclose(ops.forward(v, 0.7, 6), forward_messages(P_pi, v, 0.7, 6),
                               rtol=1e-14)
    np.testing.assert_array_equal(ops.backward(v, 0.7, 1), v)


def test_in_place_kernels_match_scipy_products(monkeypatch):
    assert em._csr_matvec is not None and em._csc_matvec is not None  # the fast path is live
    T, R = grid_mdp(4, 4)
    fast = em_plan(to_csr(T), R, GAMMA, horizon=8, iterations=20)
    monkeypatch.setattr(em, "_csr_matvec", None)
    monkeypatch.setattr(em, "_csc_matvec", None)
    slow = em_plan(to_csr(T), R, GAMMA, horizon=8, iterations=20)
    np.testing.assert_allclose(fast.pi, slow.pi, atol=1e-14)
    np.testing.assert_allclose(fast.likelihood, slow.likelihood, rtol=1e-13)


def test_tolerance_stops_early_at_nearly_the_same_value():
    T, R = grid_mdp(5, 5)
    P = to_csr(T)
    full = em_plan(P, R, GAMMA, horizon=15, iterations=200)
    early = em_plan(P, R, GAMMA, horizon=15, iterations=200, tolerance=1e-3)
    assert full.iterations == 200 and len(full.likelihood) == 200
    assert 1 < early.iterations < 200 and len(early.likelihood) == early.iterations
    # the first `iterations` steps are the same steps: the early stop only truncates
    np.testing.assert_array_equal(early.likelihood, full.likelihood[:early.iterations])
    assert np.all(np.diff(full.likelihood) >= -1e-15)  # EM never lowers the likelihood
    assert early.V.mean() == pytest.approx(full.V.mean(), rel=0.05)
    with pytest.raises(ValueError, match="tolerance"):
        em_plan(P, R, GAMMA, horizon=15, iterations=5, tolerance=-1.0)
