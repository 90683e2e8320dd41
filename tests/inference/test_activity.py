import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from proactive.inference.activity import bonus, omega, start_distribution, unknown
from proactive.inference.metrics import error_fraction, l1


def test_omega_matches_equation_4_1_by_loops():
    rng = np.random.default_rng(0)
    F = rng.random((6, 5, 3))
    nu = rng.uniform(0, 1.5, 15)
    om = omega(F, nu, 0.8)
    for s in range(6):
        for a in range(5):
            # phi_w(s, a) = I(a == j) F[s, j, l], w = l*5 + j
            expect = sum(nu[w] ** 2 * (F[s, a, w // 5] if w % 5 == a else 0.0) ** 2
                         for w in range(15) if nu[w] > 0.8)
            assert om[s, a] == pytest.approx(expect)
    assert (unknown(nu, 0.8) == (nu > 0.8)).all()


@settings(max_examples=40, deadline=None)
@given(arrays(float, (4, 5, 2), elements=st.floats(0, 1)),
       arrays(float, 10, elements=st.floats(0, 3)), st.floats(0, 2))
def test_omega_is_non_negative_and_starts_are_a_distribution(F, nu, thr):
    om = omega(F, nu, thr)
    assert (om >= 0).all()
    allowed = np.array([True, False, True, True])
    p = start_distribution(om, allowed)
    assert p.sum() == pytest.approx(1.0) and (p >= 0).all() and p[1] == 0


def test_start_distribution_equation_4_3_and_uniform_when_all_known():
    om = np.array([[1.0, 1, 0, 0, 0], [0, 0, 0, 0, 0], [3, 0, 0, 0, 0]])
    assert np.allclose(start_distribution(om, np.ones(3, bool)), [0.4, 0, 0.6])
    assert np.allclose(start_distribution(np.zeros((3, 5)), np.ones(3, bool)), 1 / 3)


def test_bonus_fades_when_every_parameter_is_known():
    F = np.ones((3, 5, 2))
    assert np.allclose(bonus(omega(F, np.full(10, 0.5), 0.8), 2.0), 0)
    assert np.allclose(bonus(omega(F, np.full(10, 1.0), 0.8), 2.0), 2.0 * 5 * 2)


def test_l1_uses_absolute_values_and_error_fraction_divides_by_2S():
    pi = np.array([[1.0, 0, 0, 0, 0], [0, 1, 0, 0, 0], [0.2] * 5])
    pi_hat = np.array([[0.0, 1, 0, 0, 0], [0, 1, 0, 0, 0], [1, 0, 0, 0, 0]])
    mask = np.array([True, True, False])
    assert l1(pi, pi_hat, mask) == pytest.approx(2.0)  # signed sum would be 0
    assert error_fraction(pi, pi_hat, mask) == pytest.approx(2.0 / (2 * 2))
    assert error_fraction(pi, pi[[1, 0, 2]], mask) == 1.0  # every action differs: the maximum
