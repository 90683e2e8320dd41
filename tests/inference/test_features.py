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


