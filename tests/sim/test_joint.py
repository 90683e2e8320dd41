import numpy as np
import pytest

from proactive.sim.grid import EAST, STAY, WEST, Grid
from proactive.sim.joint import JointFloor, joint_rollout
from proactive.sim.motion import Floor


def brute_force(jf: JointFloor, pi2, a1):
    """P(s'|s, a1) by loops over both robots' actions and outcomes."""
    n, C = jf.n, jf.collision
    T1, T2 = jf.floor1.dense(), jf.floor2.dense()
    P = np.zeros((jf.S, jf.S))
    P[C, C] = 1
    for s1 in range(n):
        for s2 in range(n):
            s = s1 * n + s2
            if not jf.occupiable[s]:
                P[s, C] = 1
                continue
            for a2 in range(5):
                for t1 in range(n):
                    for t2 in range(n):
                        p = T1[s1, a1, t1] * T2[s2, a2, t2] * pi2[s, a2]
                        if p == 0:
                            continue
                        if t1 == t2 or (t1 == s2 and t2 == s1):
                            P[s, C] += p
                        else:
                            P[s, t1 * n + t2] += p
    return P


def test_joint_transitions_match_brute_force_loops():
    f1 = Floor(Grid(2, 3), (5,), (), 0.2)
    f2 = Floor(Grid(2, 3), (5,), (), 0.3)
    jf = JointFloor(f1, f2)
    pi2 = np.random.default_rng(0).dirichlet(np.ones(5), size=36)
    P = jf.transitions(pi2)
    for a1 in range(5):
        assert np.allclose(P[a1].toarray(), brute_force(jf, pi2, a1))
        assert np.allclose(np.asarray(P[a1].sum(axis=1)).ravel(), 1)


def test_slot_model_backups_and_policy_weights_match_brute_force():
    f1 = Floor(Grid(2, 3), (5,), (1,), 0.2)
    f2 = Floor(Grid(2, 3), (5,), (1,), 0.3)
    jf = JointFloor(f1, f2)
    rng = np.random.default_rng(1)
    pi2 = rng.dirichlet(np.ones(5), size=36)
    m = jf.slot_model(pi2)
    dense = [brute_force(jf, pi2, a1) for a1 in range(5)]
    v = rng.normal(size=jf.S)
    assert np.allclose(m.expect(v), np.stack([P @ v for P in dense], axis=1))
    pi1 = rng.dirichlet(np.ones(5), size=jf.S)
    P_pi = sum(pi1[:, a, None] * dense[a] for a in range(5))
    w = m.weights(pi1)
    assert np.allclose(sum(w[:, c, None] * B.toarray() for c, B in enumerate(m.blocks())), P_pi)
    assert m.B.nnz <= 25 * jf.S  # 5 x 5 entries per joint state at most
    # the planners tell the two kinds of transition model apart by the protocol
    from proactive.sim.joint import FactoredModel

    assert isinstance(m, FactoredModel) and not isinstance(m.transitions(), FactoredModel)


@pytest.mark.parametrize("robot1", ["deterministic", "stochastic"])
def test_the_kernels_system_matrix_is_identity_minus_gamma_p_bit_for_bit(robot1):
    from scipy.sparse import identity

    f = Floor(Grid(3, 3), (8,), (4,), 0.2)
    jf = JointFloor(f, f)
    jk, rng = jf.kernel, np.random.default_rng(2)
    q2 = jf.robot2_slots(rng.dirichlet(np.ones(5), size=81))
    pi1 = (np.eye(5)[rng.integers(0, 5, jf.S)] if robot1 == "deterministic"
           else rng.dirichlet(np.ones(5), size=jf.S))
    want = identity(jf.S, format="csc") - 0.9 * jk.matrix(q2, pi1).tocsc()
    got = jk.system(q2, pi1, 0.9)
    assert got.format == "csc" and got.has_sorted_indices
    for part in ("data", "indices", "indptr"):  # the same LU, so the same values
        assert np.array_equal(getattr(got, part), getattr(want, part))
    assert (got.data != 0).all()


def test_swap_is_a_collision():
    f = Floor(Grid(1, 2), (), (), 0.0)
    jf = JointFloor(f, f)
    pi2 = np.zeros((4, 5))
    pi2[:, WEST] = 1.0  # robot2 moves west
    P = jf.transitions(pi2)
    s = jf.index(0, 1)  # robot1 in cell 0, robot2 in cell 1
    # robot1 East while robot2 West: they swap -> collision
    assert P[EAST][s, jf.collision] == pytest.approx(1.0)
    # robot1 Stay while robot2 West: same cell -> collision
    assert P[STAY][s, jf.collision] == pytest.approx(1.0)
    pi2[:, :] = 0
    pi2[:, STAY] = 1.0
    assert jf.transitions(pi2)[STAY][s, s] == pytest.approx(1.0)


def test_rollout_detects_swaps_and_freezes_after_collision():
    f = Floor(Grid(1, 2), (), (), 0.0)
    jf = JointFloor(f, f)
    pi1 = np.zeros((jf.S, 5))
    pi1[:, EAST] = 1
    pi2 = np.zeros((4, 5))
    pi2[:, WEST] = 1
    out = joint_rollout(jf, pi1, pi2, np.array([[0, 1]]), 3, np.random.default_rng(0))
    assert out.collision_step[0] == 0
    assert out.states[0].tolist() == [[0, 1], [1, 0], [1, 0], [1, 0]]


def test_joint_rollout_frequencies_match_the_matrices():
    f = Floor(Grid(3, 3), (4,), (), 0.2)
    jf = JointFloor(f, f)
    rng = np.random.default_rng(1)
    pi2 = rng.dirichlet(np.ones(5), size=81)
    pi1 = np.zeros((jf.S, 5))
    pi1[:, EAST] = 1
    start = np.tile([[0, 2]], (40000, 1))
    out = joint_rollout(jf, pi1, pi2, start, 1, rng)
    nxt = np.where(out.collision_step == 0, jf.collision, jf.index(*out.states[:, 1].T))
    freq = np.bincount(nxt, minlength=jf.S) / len(nxt)
    assert np.allclose(freq, jf.transitions(pi2)[EAST][jf.index(0, 2)].toarray().ravel(),
                       atol=0.01)


def test_slot_model_of_a_16x16_floor_builds_without_dense_temporaries():
    import time
    import tracemalloc

    f = Floor(Grid(16, 16), (40, 41), (100,), 0.2)
    jf = JointFloor(f, f)
    pi2 = np.full((256 * 256, 5), 0.2)
    tracemalloc.start()
    t0 = time.perf_counter()
    m = jf.slot_model(pi2)
    seconds = time.perf_counter() - t0
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    assert m.S == 65537 and m.B.nnz <= 25 * m.S
    # about 12 bytes per entry kept, a few times that while building; dense would be 34 GB
    assert peak < 40 * 25 * m.S, f"peak {peak / 2**20:.0f} MiB"
    assert seconds < 5.0
    assert np.allclose(m.expect(np.ones(m.S)), 1.0)  # rows are distributions
