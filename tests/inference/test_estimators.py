import numpy as np
import pytest

from proactive.inference.data import single_transitions
from proactive.inference.features import fixed_features, kernel_centres
from proactive.inference.laplace import fit_laplace
from proactive.inference.likelihood import derivatives, loglik_batch
from proactive.inference.metrics import error_fraction, l1
from proactive.inference.pgpe import auto_step, fit_pgpe
from proactive.inference.policy import softmax_policy
from proactive.inference.result import FitError
from proactive.planner.robot2 import goal_policy
from proactive.sim.grid import Grid
from proactive.sim.motion import Floor
from proactive.sim.rollout import rollout

PGPE_CH2 = dict(samples=5000, step=1e-5, momentum=0.0, nu_min=0.2, history=60, tolerance=1e-3,
                min_iterations=120, max_iterations=2000)


def ch2_data(floor, F, seed, trajectories=5000):
    rng = np.random.default_rng(seed)
    pi = goal_policy(floor, 4, 0.9, 0.0)
    states, _ = rollout(floor, pi, rng.integers(0, 25, trajectories), 10, rng)
    return pi, single_transitions(floor, F, states)


def test_exact_laplace_recovers_a_known_theta():
    f = Floor(Grid(4, 4), (), (), 0.2)
    F = fixed_features(f, np.array([0, 3, 12, 15, 5, 10]), 1.5)
    rng = np.random.default_rng(0)
    theta = rng.normal(size=30)
    pi = softmax_policy(F, theta, 1.0)
    states, _ = rollout(f, pi, rng.integers(0, 16, 20000), 10, rng)
    fits = [fit_laplace(single_transitions(f, F, states[:n]), 1.0, "exact", mu0=np.zeros(30),
                        nu0=3.0) for n in (500, 20000)]
    small, big = fits
    assert big.converged
    assert error_fraction(pi, softmax_policy(F, big.mu, 1.0), f.free) < 0.03
    # the posterior is honest: the truth lies within a few posterior widths
    assert np.max(np.abs(big.mu - theta) / big.nu) < 5
    # and it tightens with data, as does the error
    assert big.nu.mean() < 0.5 * small.nu.mean()
    assert (error_fraction(pi, softmax_policy(F, big.mu, 1.0), f.free)
            < error_fraction(pi, softmax_policy(F, small.mu, 1.0), f.free))


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_laplace_exact_on_ch2(ch2_floor, seed):
    F = fixed_features(ch2_floor, kernel_centres(ch2_floor, "all"), 1.1)
    pi, d = ch2_data(ch2_floor, F, seed)
    res = fit_laplace(d, 0.1, "exact", mu0=np.zeros(125), nu0=1.0)
    assert res.converged and np.isfinite(res.nu).all() and (res.nu > 0).all()
    assert l1(pi, softmax_policy(F, res.mu, 0.1), ch2_floor.free) < 0.4
    # the MAP is a stationary point of the log posterior
    _, g, _ = derivatives(d, res.mu, 0.1, "exact")
    assert np.abs(g - res.mu).max() < 1e-4


def test_pgpe_at_the_thesis_settings_stops_by_its_rule(ch2_floor):
    F = fixed_features(ch2_floor, kernel_centres(ch2_floor, "all"), 1.1)
    pi, d = ch2_data(ch2_floor, F, 0)
    res = fit_pgpe(d, 0.1, "outcome", mu=np.zeros(125), nu=np.ones(125),
                   rng=np.random.default_rng(0), **PGPE_CH2)
    assert res.converged and 120 <= res.iterations < 2000
    assert np.isfinite(res.mu).all() and (res.nu >= 0.2).all()
    h = res.path["loglik"]
    assert len(h) == res.iterations and np.isfinite(h).all()
    assert h[-60:].mean() > h[:60].mean()  # it climbed


def test_pgpe_step_is_equation_2_7_with_covariance_nu_squared():
    """One step with eta=0 moves mu by step * grad_mu and nu by step * grad_nu, where
    the samples are theta = mu + nu * eps (covariance diag(nu^2)) and the gradients
    are Eq. 2.7's score-function averages; and that score, baselined to cut its
    variance, agrees with the average analytic gradient at the same samples."""
    f = Floor(Grid(2, 3), (), (), 0.2)
    F = fixed_features(f, np.array([0, 5]), 1.0)
    rng = np.random.default_rng(0)
    states, _ = rollout(f, np.full((6, 5), 0.2), rng.integers(0, 6, 200), 5, rng)
    d = single_transitions(f, F, states)
    mu, nu, m, step = np.full(10, 0.3), np.full(10, 0.5), 200_000, 1e-6
    res = fit_pgpe(d, 1.0, "exact", mu=mu, nu=nu, samples=m, step=step, momentum=0.0,
                   nu_min=0.0, history=5, tolerance=0.0, min_iterations=1, max_iterations=1,
                   rng=np.random.default_rng(5))
    eps = np.random.default_rng(5).standard_normal((m, 10))
    theta = mu + nu * eps
    L = loglik_batch(d, theta, 1.0, "exact")
    g_mu = ((theta - mu) / nu**2 * L[:, None]).mean(axis=0)
    g_nu = (((theta - mu) ** 2 - nu**2) / nu**3 * L[:, None]).mean(axis=0)
    assert np.allclose(res.mu, mu + step * g_mu, rtol=1e-9, atol=1e-12)
    assert np.allclose(res.nu, nu + step * g_nu, rtol=1e-9, atol=1e-12)
    g_base = ((theta - mu) / nu**2 * (L - L.mean())[:, None]).mean(axis=0)
    g_path = np.mean([derivatives(d, t, 1.0, "exact", hessian=False)[1] for t in theta[:4000]],
                     axis=0)
    assert np.corrcoef(g_base, g_path)[0, 1] > 0.98


def test_pgpe_divergence_is_an_error_not_nan(ch2_floor):
    F = fixed_features(ch2_floor, kernel_centres(ch2_floor, "all"), 1.1)
    _, d = ch2_data(ch2_floor, F, 0, trajectories=500)
    with pytest.raises(FitError, match="diverged"):
        fit_pgpe(d, 0.1, "outcome", mu=np.zeros(125), nu=np.ones(125),
                 rng=np.random.default_rng(0), **{**PGPE_CH2, "step": 1e3, "samples": 50})


def test_auto_step_equation_4_4(ch2_floor):
    F = fixed_features(ch2_floor, np.array([0, 24]), 2.0)
    _, d = ch2_data(ch2_floor, F, 0, trajectories=50)
    assert auto_step(d, 10.0) == pytest.approx(1 / (-10 * d.outcome_constant()))
    det = Floor(Grid(5, 5), (), (), 0.0)
    Fd = fixed_features(det, np.array([0, 24]), 2.0)
    _, dd = ch2_data(det, Fd, 0, trajectories=50)
    assert dd.outcome_constant() == 0.0
    assert auto_step(dd, 10.0) == pytest.approx(1 / (10 * 51))


def test_evidence_width_is_macKays_fixed_point_and_raises_the_evidence():
    from dataclasses import replace

    from proactive.config import Inference
    from proactive.inference.fit import fit

    f = Floor(Grid(4, 4), (), (), 0.2)
    F = fixed_features(f, np.array([0, 3, 12, 15, 5, 10]), 1.5)
    rng = np.random.default_rng(4)
    theta = 4.0 * rng.normal(size=30)  # weights far wider than the default prior
    states, _ = rollout(f, softmax_policy(F, theta, 1.0), rng.integers(0, 16, 3000), 10, rng)
    data = single_transitions(f, F, states)
    settings = Inference(kernels=(0, 3, 12, 15, 5, 10), temperature=1.0, nu0=1.0)
    fixed = fit(data, settings, rng)
    eb = fit(data, replace(settings, prior_width="evidence"), rng)
    nu = float(eb.info["nu0"][0])
    g = 30 - np.trace(eb.covariance) / nu**2
    assert nu**2 == pytest.approx(np.sum(eb.mu**2) / g, rel=5e-3)  # the fixed point
    assert nu > 2.0 and np.all(eb.info["nu0"] == nu)

    def log_evidence(res, width):  # Laplace: log p(D | theta*) + log prior - 1/2 log det H
        L = derivatives(data, res.mu, 1.0, "exact", hessian=False)[0]
        prior = -0.5 * np.sum(res.mu**2) / width**2 - 30 * np.log(width)
        return L + prior + 0.5 * np.linalg.slogdet(res.covariance)[1]

    assert log_evidence(eb, nu) > log_evidence(fixed, 1.0)


def test_evidence_width_of_another_group_keeps_the_rest_and_its_floor():
    from proactive.config import Inference
    from proactive.inference.fit import evidence_width, fit

    f = Floor(Grid(4, 4), (), (), 0.2)
    F = fixed_features(f, np.array([0, 3, 12, 15, 5, 10]), 1.5)
    rng = np.random.default_rng(4)
    theta = 4.0 * rng.normal(size=30)
    states, _ = rollout(f, softmax_policy(F, theta, 1.0), rng.integers(0, 16, 3000), 10, rng)
    data = single_transitions(f, F, states)
    settings = Inference(kernels=(0, 3, 12, 15, 5, 10), temperature=1.0, nu0=1.0)
    res = fit(data, settings, rng)
    group, width, mu0 = np.arange(25, 30), np.ones(30), np.zeros(30)
    eb = evidence_width(data, settings, res, mu0, width, group=group)
    nu = eb.info["nu0"]
    assert np.all(nu[:25] == 1.0) and np.all(nu[group] == nu[-1]) and nu[-1] > 1.5
    g = 5 - np.trace(eb.covariance[np.ix_(group, group)]) / nu[-1] ** 2
    assert nu[-1] ** 2 == pytest.approx(np.sum(eb.mu[group] ** 2) / g, rel=5e-3)
    floored = evidence_width(data, settings, res, mu0, width, group=group, floor=50.0)
    assert np.all(floored.info["nu0"][group] == 50.0)


def test_newton_leaves_a_saddle_for_the_minimum_beside_it():
    # f = x^2 - y^2 + y^4: the gradient vanishes at the origin, a saddle; the minima are at
    # y = +-1/sqrt(2).  Newton started there must not report the saddle as converged.
    from proactive.inference.laplace import _newton

    def fgh(p):
        x, y = p
        return (x * x - y * y + y ** 4, np.array([2 * x, -2 * y + 4 * y ** 3]),
                np.array([[2.0, 0.0], [0.0, -2.0 + 12 * y * y]]))

    p, f, _, ok, _ = _newton(fgh, np.zeros(2), 100, 1e-10)
    assert ok and abs(abs(p[1]) - 2 ** -0.5) < 1e-8 and f == pytest.approx(-0.25)
