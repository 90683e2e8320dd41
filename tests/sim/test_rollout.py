import numpy as np

from proactive.sim.grid import Grid
from proactive.sim.motion import Floor
from proactive.sim.rollout import rollout, sample_categorical, sample_starts


def test_rollout_is_deterministic_per_seed(ch2_floor):
    pi = np.full((25, 5), 0.2)
    a = rollout(ch2_floor, pi, np.arange(25), 8, np.random.default_rng(7))
    b = rollout(ch2_floor, pi, np.arange(25), 8, np.random.default_rng(7))
    c = rollout(ch2_floor, pi, np.arange(25), 8, np.random.default_rng(8))
    assert all(np.array_equal(x, y) for x, y in zip(a, b, strict=True))
    assert not np.array_equal(a[0], c[0])


def test_empirical_frequencies_match_the_model():
    f = Floor(Grid(3, 3), (), (), 0.3)
    pi = np.zeros((9, 5))
    pi[:, 3] = 1.0  # always East
    states, actions = rollout(f, pi, np.full(40000, 4), 1, np.random.default_rng(0))
    assert (actions == 3).all()
    freq = np.bincount(states[:, 1], minlength=9) / 40000
    assert np.allclose(freq, f.dense()[4, 3], atol=0.01)


def test_sample_starts_follows_the_distribution():
    w = np.array([0.0, 0.5, 0.0, 0.5])
    s = sample_starts(w, 10000, np.random.default_rng(1))
    assert set(np.unique(s)) == {1, 3}
    assert abs((s == 1).mean() - 0.5) < 0.02


def test_sample_starts_draws_as_the_per_row_inverse_cdf_does():
    # the seeded runs' start cells stay what the (count, n) form drew
    for seed in range(50):
        g = np.random.default_rng(seed)
        n = int(g.integers(1, 40))
        w = g.random(n) * (g.random(n) < 0.6)
        w[g.integers(n)] += 0.1
        rows = np.broadcast_to(w, (200, n))
        assert np.array_equal(sample_starts(w, 200, np.random.default_rng(seed)),
                              sample_categorical(rows, np.random.default_rng(seed)))
