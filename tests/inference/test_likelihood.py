import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from proactive.inference.data import single_transitions
from proactive.inference.features import fixed_features
from proactive.inference.likelihood import derivatives, loglik, loglik_batch
from proactive.sim.grid import Grid
from proactive.sim.motion import Floor
from proactive.sim.rollout import rollout


def small_data(seed=0, slip=0.2):
    rng = np.random.default_rng(seed)
    f = Floor(Grid(3, 4), (5,), (6,), slip)
    F = fixed_features(f, np.array([0, 3, 11]), 1.3)
    pi = rng.dirichlet(np.ones(5), size=f.n)
    starts = rng.choice(np.flatnonzero(~f.shelf), 300)
    states, _ = rollout(f, pi, starts, 6, rng)
    return f, F, single_transitions(f, F, states)


@pytest.mark.parametrize("kind", ["exact", "outcome"])
def test_gradient_and_hessian_match_finite_differences(kind):
    _, _, d = small_data()
    th = np.random.default_rng(3).normal(size=15)
    L, g, H = derivatives(d, th, 0.7, kind)
    assert L == pytest.approx(loglik(d, th, 0.7, kind))
    e = 1e-6
    I = np.eye(15)
    g_fd = np.array([(loglik(d, th + e * I[i], 0.7, kind) - loglik(d, th - e * I[i], 0.7, kind))
                     / (2 * e) for i in range(15)])
    H_fd = np.array([(derivatives(d, th + e * I[i], 0.7, kind)[1]
                      - derivatives(d, th - e * I[i], 0.7, kind)[1]) / (2 * e) for i in range(15)])
    assert np.allclose(g, g_fd, rtol=1e-5, atol=1e-5)
    assert np.allclose(H, H_fd, rtol=1e-5, atol=1e-5)
    assert np.allclose(H, H.T)


def test_outcome_is_concave_and_exact_is_not():
    _, _, d = small_data()
    th = np.random.default_rng(3).normal(size=15) * 2
    assert np.linalg.eigvalsh(derivatives(d, th, 0.7, "outcome")[2]).max() < 1e-8
    assert np.linalg.eigvalsh(derivatives(d, th, 0.7, "exact")[2]).max() > 0


@settings(max_examples=30, deadline=None)
@given(st.integers(0, 10_000), st.sampled_from(["exact", "outcome"]), st.floats(0.05, 5))
def test_log_likelihoods_are_non_positive(seed, kind, kappa):
    _, _, d = small_data(seed % 5)
    th = np.random.default_rng(seed).normal(size=(4, 15)) * 3
    assert (loglik_batch(d, th, kappa, kind) <= 1e-12).all()


def test_exact_equals_outcome_without_slips():
    # with slip 0 every move has exactly one explaining action except wall bumps
    f, F, _ = small_data(slip=0.0)
    states = np.array([[0, 1, 2, 3, 7, 11], [4, 8, 9, 10, 11, 7]])
    d = single_transitions(f, F, states)
    th = np.random.default_rng(1).normal(size=15)
    assert loglik(d, th, 0.5, "exact") == pytest.approx(loglik(d, th, 0.5, "outcome"))


def test_batch_matches_single_and_data_are_compressed():
    _, _, d = small_data()
    assert d.n_steps == 300 * 6 and len(d.count) < 100
    th = np.random.default_rng(2).normal(size=(7, 15))
    assert np.allclose(loglik_batch(d, th, 0.5, "exact", chunk=3),
                       [loglik(d, t, 0.5, "exact") for t in th])


def test_impossible_moves_are_reported():
    f, F, _ = small_data()
    with pytest.raises(ValueError, match="trajectory 1 step 0"):
        single_transitions(f, F, np.array([[0, 1], [0, 11]]))
