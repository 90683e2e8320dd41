import numpy as np
import pytest

from proactive.inference.features import fixed_features, kernel_values, q_values
from proactive.sim.grid import Grid
from proactive.sim.motion import Floor


@pytest.mark.parametrize("sigma", [1.3, (0.7, 1.3, 3.0)], ids=["one width", "per kernel"])
def test_features_match_equation_2_3_by_loops(sigma):
    f = Floor(Grid(3, 4), (5,), (6,), 0.2)
    centres = np.array([0, 3, 11])
    F = fixed_features(f, centres, sigma)
    T, D = f.dense(), f.geodesic
    widths = np.broadcast_to(sigma, (3,))
    for s in range(f.n):
        for a in range(5):
            for l, c in enumerate(centres):
                k = sum(T[s, a, s2] * (np.exp(-D[s2, c] ** 2 / (2 * widths[l]**2))
                                       if np.isfinite(D[s2, c]) else 0.0) for s2 in range(f.n))
                assert np.isclose(F[s, a, l], k)


def test_kernel_is_one_at_centre_and_zero_when_unreachable():
    k = kernel_values(np.array([0.0, 1.0, np.inf]), 2.0)
    assert k[0] == 1.0 and np.isclose(k[1], np.exp(-1 / 8)) and k[2] == 0.0


def test_q_is_linear_in_theta_with_kernel_major_index():
    F = np.random.default_rng(0).random((4, 5, 3))
    theta = np.zeros(15)
    theta[2 * 5 + 3] = 1.0  # kernel 2, action East
    Q = q_values(F, theta)
    assert np.allclose(Q[:, 3], F[:, 3, 2]) and np.allclose(np.delete(Q, 3, axis=1), 0)
    batch = q_values(F, np.stack([theta, 2 * theta]))
    assert np.allclose(batch[1], 2 * Q)


def test_mobile_kernel_is_centred_on_robot1():
    from proactive.inference.features import joint_features, mobile_features

    f = Floor(Grid(3, 3), (), (), 0.2)
    M = mobile_features(f, 1.0)
    T, D = f.dense(), f.geodesic
    for s1 in range(9):
        for s2 in range(9):
            for a in range(5):
                expect = sum(T[s2, a, t] * np.exp(-D[t, s1] ** 2 / 2) for t in range(9))
                assert np.isclose(M[s1 * 9 + s2, a], expect)
    J = joint_features(f, np.array([0, 8]), 2.0, 1.0)
    assert J.shape == (81, 5, 3)
    assert np.allclose(J[3 * 9 + 5, :, :2], fixed_features(f, np.array([0, 8]), 2.0)[5])


@pytest.mark.parametrize("mobile", [None, 1.5, (0.5, 2.0)],
                         ids=["fixed only", "with mobile", "two mobile widths"])
def test_factored_joint_features_agree_with_the_dense_array(mobile):
    from proactive.inference.activity import omega
    from proactive.inference.features import JointFeatures, joint_features, mobile_features
    from proactive.inference.policy import softmax_policy

    f = Floor(Grid(3, 4), (5,), (), 0.2)
    centres = np.array([0, 3, 11])
    J = joint_features(f, centres, 2.0, mobile)
    assert isinstance(J, JointFeatures)
    fixed = fixed_features(f, centres, 2.0)
    dense = np.broadcast_to(fixed[None], (12, 12, 5, 3)).reshape(144, 5, 3)
    if mobile is not None:
        dense = np.concatenate([dense, mobile_features(f, mobile)], axis=2)
    assert J.shape == dense.shape and np.array_equal(np.asarray(J), dense)
    rng = np.random.default_rng(0)
    rows = rng.integers(0, 144, size=20)
    assert np.array_equal(J[rows], dense[rows])
    mask = rng.random(144) < 0.3
    assert np.array_equal(J[mask], dense[mask]) and np.array_equal(J[7, 2], dense[7, 2])
    theta = rng.normal(size=(4, dense.shape[2] * 5))  # a batch of parameter vectors
    assert np.allclose(q_values(J, theta), q_values(dense, theta))
    assert np.allclose(softmax_policy(J, theta[0], 0.5), softmax_policy(dense, theta[0], 0.5))
    nu = rng.uniform(0, 1, size=dense.shape[2] * 5)
    assert np.allclose(omega(J, nu, 0.4), omega(dense, nu, 0.4))


def test_joint_features_of_a_large_floor_never_hold_every_state_times_every_kernel():
    import tracemalloc

    from proactive.inference.features import joint_features

    f = Floor(Grid(16, 16), (), (), 0.0)
    tracemalloc.start()
    J = joint_features(f, np.arange(256), 2.0, 1.0)  # a kernel on every cell
    q = q_values(J, np.zeros(257 * 5))
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    assert q.shape == (65536, 5)
    dense_bytes = 65536 * 5 * 257 * 8  # 674 MB
    assert peak < dense_bytes / 20, f"peak {peak / 2**20:.0f} MiB"


def test_the_collision_term_scores_the_moves_that_head_onto_robot1():
    from proactive.inference.data import joint_transitions
    from proactive.inference.features import collision_offset, joint_features
    from proactive.inference.likelihood import derivatives, loglik
    from proactive.inference.policy import softmax_policy

    f = Floor(Grid(3, 4), (5,), (), 0.2)
    T = f.dense()  # (n, 5, n): robot2's own motion model
    off = collision_offset(f, 10.0)
    for s1 in range(12):
        for s2 in set(range(12)) - {s1}:  # -10 for the one move nominally onto s1, if any
            heads = [a for a in range(1, 5) if f.neighbours[s2, a] == s1]
            assert np.array_equal(off[s1 * 12 + s2] != 0, np.isin(np.arange(5), heads))
    assert off[2 * 12 + 3, 4] == -10.0  # West from 3 onto robot1 at 2 (it slips in 20%)
    assert off[2 * 12 + 3].sum() == -10.0 and off[2 * 12 + 10].sum() == 0.0  # 10: two off
    J = joint_features(f, np.array([0, 3, 11]), 2.0, 1.5, offset=off)
    plain = joint_features(f, np.array([0, 3, 11]), 2.0, 1.5)
    rng = np.random.default_rng(1)
    theta = rng.normal(size=20)
    assert np.allclose(q_values(J, theta), q_values(plain, theta) + off)
    pi = softmax_policy(J, np.zeros(20), 0.5)[2 * 12 + 3]
    assert pi[4] < 1e-6 * pi[0]  # robot2 all but never drives West into robot1
    # observed joint steps: robot1 parked at 7, robot2 moving by a random policy
    cells = np.flatnonzero(~f.shelf & (np.arange(12) != 7))
    s2 = rng.choice(cells, 400)
    a = rng.integers(0, 5, 400)
    nxt = np.array([rng.choice(12, p=T[c, k]) for c, k in zip(s2, a, strict=True)])
    keep = nxt != 7
    states = np.stack([np.stack([np.full(keep.sum(), 7), s2[keep]], 1),
                       np.stack([np.full(keep.sum(), 7), nxt[keep]], 1)], axis=1)
    d = joint_transitions(f, J, states)
    assert np.array_equal(d.offset, off[d.state])
    P = softmax_policy(J, theta, 0.7)[d.state]
    brute = (d.count * np.log((d.T * P).sum(axis=1))).sum()
    assert loglik(d, theta, 0.7) == pytest.approx(brute)
    L, g, _ = derivatives(d, theta, 0.7, "exact")
    e, I = 1e-6, np.eye(20)
    g_fd = [(loglik(d, theta + e * I[i], 0.7) - loglik(d, theta - e * I[i], 0.7)) / (2 * e)
            for i in range(20)]
    assert np.allclose(g, g_fd, rtol=1e-5, atol=1e-5)
