import numpy as np

from proactive.planner.robot2 import goal_policy, goal_q, stuck_policy, theta_policy
from proactive.planner.vi import value_iteration
from proactive.sim.grid import EAST, NORTH, STAY, WEST, Grid
from proactive.sim.motion import Floor


def brute_force_vi(T, R, gamma, sweeps=2000):
    S, A, _ = T.shape
    V = np.zeros(S)
    for _ in range(sweeps):
        V = np.array([max(R[s, a] + gamma * sum(T[s, a, t] * V[t] for t in range(S))
                          for a in range(A)) for s in range(S)])
    return V


def test_vi_agrees_with_a_brute_force_loop():
    f = Floor(Grid(2, 3), (4,), (), 0.2)
    R = np.zeros((6, 5))
    R[2, STAY] = 1.0
    V, Q, it = value_iteration(f.dense(), R, 0.9)
    assert np.allclose(V, brute_force_vi(f.dense(), R, 0.9, 400), atol=1e-8)
    assert it > 1


def test_goal_policy_on_ch2_reaches_the_goal_and_avoids_hazards(ch2_floor):
    pi = goal_policy(ch2_floor, 4, 0.9, 0.0)
    assert ((pi == 0) | (pi == 1)).all()
    a = pi.argmax(axis=1)
    assert a[4] == STAY and a[3] == EAST and a[9] == NORTH
    assert a[19] == WEST and a[18] == WEST  # never north into the hazard at 13/14
    # following the nominal moves from every free cell reaches the goal
    for s in np.flatnonzero(ch2_floor.free):
        for _ in range(12):
            s = ch2_floor.neighbours[s, a[s]]
        assert s == 4


def test_goal_policy_with_temperature_is_softmax_of_q(ch2_floor):
    Q = goal_q(ch2_floor, 4, 0.9)
    pi = goal_policy(ch2_floor, 4, 0.9, 0.5)
    assert np.allclose(pi.sum(axis=1), 1)
    e = np.exp((Q - Q.max(axis=1, keepdims=True)) / 0.5)
    assert np.allclose(pi, e / e.sum(axis=1, keepdims=True))


def test_stuck_cells_stay(ch2_floor):
    pi = stuck_policy(ch2_floor, 4, 0.9, 0.0, (7, 8))
    assert pi[7, STAY] == 1 and pi[8, STAY] == 1 and pi[3, EAST] == 1


def test_theta_policy():
    f = Floor(Grid(2, 2), (), (), 0.0)
    theta = np.zeros(20)
    theta[[EAST + 5 * k for k in range(4)]] = 5.0
    pi = theta_policy(f, "all", 1.0, theta, 1.0)
    assert (pi.argmax(axis=1) == EAST).all()
