import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from proactive.inference.policy import greedy_policy, log_softmax_policy, softmax_policy


@settings(max_examples=50, deadline=None)
@given(arrays(float, (6, 5), elements=st.floats(-50, 50)), st.floats(0.01, 10))
def test_policy_rows_sum_to_one(Q, kappa):
    pi = np.exp(log_softmax_policy(Q, kappa))
    assert np.allclose(pi.sum(axis=1), 1.0)
    assert (pi >= 0).all()


def test_temperature_limits():
    Q = np.array([[1.0, 2.0, 0.0, 0.0, 0.0]])
    assert np.allclose(np.exp(log_softmax_policy(Q, 1e4)), 0.2, atol=1e-3)
    assert np.exp(log_softmax_policy(Q, 1e-3))[0, 1] > 0.999


def test_greedy_breaks_ties_in_action_order():
    Q = np.array([[0.0, 1.0, 1.0 - 1e-12, 0.0, 1.0], [3.0, 0.0, 0.0, 3.0, 0.0]])
    assert greedy_policy(Q).argmax(axis=1).tolist() == [1, 0]


def test_softmax_policy_on_features():
    F = np.ones((2, 5, 1))
    theta = np.array([0.0, 1.0, 0.0, 0.0, 0.0])
    pi = softmax_policy(F, theta, 1.0)
    assert np.allclose(pi[0], np.exp(theta) / np.exp(theta).sum())
