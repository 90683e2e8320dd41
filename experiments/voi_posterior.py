"""Is the Laplace posterior what keeps ``voi`` from probing again in its trapped trials?

For trials of corridor-bay-slip (by default the three trapped trials of the 50-trial
sweep in EXPERIMENTS.md), run the voi loop and, after the given batches, compare three
pictures of robot2's reaction to robot1 (the mobile kernel's five weights; the other
weights at their conditional posterior mean, as voi's hypotheses have them):

* ``voi``: the design's own 8 hypotheses (planner.exploration.draw_interactions);
* ``laplace``: 300 draws from the Laplace posterior N(mu, Sigma);
* ``exact``: 300 draws resampled from 4,000 importance-weighted proposals (the Laplace
  block with doubled widths, --inflate; with --wide half of them at the prior's widths
  about the posterior mean, to reach mass far along a direction the Laplace pins) with
  weights exact likelihood x prior / proposal -- the posterior itself, without the
  Gaussian approximation.

For each: EVPI (the mean gain of knowing robot2 over the plan against the point
estimate) and the share of draws whose own best plan gains more than 10% of a batch's
value.  If ``exact`` and ``laplace`` agree, the approximation is not the trap.

    python experiments/voi_posterior.py [--seeds S ...] [--at 1 2 5] [--wide]
"""

from __future__ import annotations

import argparse

import numpy as np

from proactive.config import load_scenario
from proactive.inference.fit import prior_means
from proactive.inference.likelihood import loglik_batch
from proactive.inference.policy import softmax_policy
from proactive.planner import exploration as ex
from proactive.planner.multi import MultiSteps, plan

TRAPPED = (1802160804, 227095882, 2981519830)
"""Trials 013, 024 and 044 of the 50-trial corridor-bay-slip sweep (root seed 0)."""


def _gains(steps: MultiSteps, thetas: np.ndarray, pi_map: np.ndarray) -> np.ndarray:
    """(m,) gain at robot1's start of each theta's best plan over pi_map."""
    world, kappa = steps.world, steps.sc.inference.temperature
    R, gamma = world.R, steps.sc.robot1.gamma
    start = np.append(world.starts, 0.0)
    jk = world.joint.kernel
    out = []
    for th in thetas:
        q2 = world.joint.robot2_slots(softmax_policy(world.F, th, kappa))
        out.append(ex._screen(jk, q2, R, gamma, start, pi_map,
                              ex._value(jk, q2, pi_map, R, gamma))[1])
    return np.array(out)


def _log_normal(d: np.ndarray, L: np.ndarray) -> np.ndarray:
    """log N(d; 0, L L^T) up to the constant shared by every proposal, for d (m, k)."""
    y = np.linalg.solve(L, d.T)
    return -0.5 * (y ** 2).sum(axis=0) - np.log(np.abs(np.diag(L))).sum()


def compare(steps: MultiSteps, data, res, rng: np.random.Generator, draws: int = 300,
            proposals: int = 4000, inflate: float = 2.0, wide: bool = False
            ) -> dict[str, tuple[float, float]]:
    """{picture: (EVPI, share of draws gaining > 10% of a batch)} after a fit ``res``."""
    world, sc = steps.world, steps.sc
    kappa = sc.inference.temperature
    block = ex.interaction_block(world)
    mu, cov = res.mu, res.covariance
    Cbb = 0.5 * (cov[np.ix_(block, block)] + cov[np.ix_(block, block)].T)
    gain = np.linalg.lstsq(Cbb, cov[block, :], rcond=None)[0]
    L = np.linalg.cholesky(Cbb)

    def full(m: np.ndarray) -> np.ndarray:
        return mu + (m - mu[block]) @ gain

    R, gamma = world.R, sc.robot1.gamma
    start = np.append(world.starts, 0.0)
    pi2_hat = softmax_policy(world.F, mu, kappa)
    pi_exploit, _, _ = plan(world, pi2_hat, sc.robot1)
    pi_map, _, v_map = ex._improve(world.joint.kernel, world.joint.robot2_slots(pi2_hat),
                                   R, gamma, start, pi_exploit)
    nu0 = np.asarray(res.info["nu0"], dtype=float)
    mu0 = prior_means(sc.inference, len(mu))
    # proposals: the Laplace block with widths x inflate, or (wide) half of them from
    # N(mu_b, diag(nu0_b^2)), the prior's widths about the posterior mean; the same normal
    # draws either way, so voi's and the Laplace pictures are the same as without --wide
    z = rng.standard_normal((proposals, len(block)))
    if wide:  # every other proposal from each (the mixture's density weighs them all)
        Ls = [inflate * L, np.diag(nu0[block])]
        m = mu[block] + np.einsum("pj,pij->pi", z, np.stack(Ls)[np.arange(proposals) % 2])
        logq = np.logaddexp(*[_log_normal(m - mu[block], Lq) for Lq in Ls])
    else:
        m = mu[block] + inflate * z @ L.T
        logq = -0.5 * (z ** 2).sum(axis=1)
    th = full(m)
    logw = (loglik_batch(data, th, kappa, sc.inference.likelihood)
            - 0.5 * (((th - mu0) / nu0) ** 2).sum(axis=1) - logq)
    w = np.exp(logw - logw.max())
    w /= w.sum()
    pictures = {
        "voi": ex.draw_interactions(mu, cov, block, sc.loop.hypotheses, rng),
        "laplace": full(mu[block] + rng.standard_normal((draws, len(block))) @ L.T),
        "exact": th[rng.choice(proposals, size=draws, p=w)],
    }
    out = {}
    for name, thetas in pictures.items():
        g = _gains(steps, thetas, pi_map)
        out[name] = (float(g.mean()), float((g > 0.1 * v_map).mean()))
    out["ess"] = (float(1.0 / (w ** 2).sum()), float(proposals))
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--scenario", default="scenarios/corridor-bay-slip.toml")
    ap.add_argument("--seeds", type=int, nargs="+", default=list(TRAPPED))
    ap.add_argument("--at", type=int, nargs="+", default=[1, 2, 5],
                    help="batches after whose fit to compare (1-based)")
    ap.add_argument("--inflate", type=float, default=2.0,
                    help="the importance proposals' Laplace widths, times this")
    ap.add_argument("--wide", action="store_true",
                    help="half the proposals at the prior's widths about the posterior mean")
    ap.add_argument("--set", dest="overrides", action="append", default=[],
                    help="key=value, as proactive sweep --set")
    args = ap.parse_args()
    print("| trial seed | after batch | explored so far | voi EVPI (share > 10%) | "
          "laplace EVPI (share) | exact EVPI (share) | importance ESS |")
    print("|---|---|---|---|---|---|---|")
    for seed in args.seeds:
        sc = load_scenario(args.scenario, overrides=args.overrides + [f"seed={seed}"])
        steps = MultiSteps(sc)
        rng = np.random.default_rng(seed)
        rolls, res, explored = [], None, []
        for b in range(1, max(args.at) + 1):
            chosen = steps.plan(b)
            explored.append(bool(chosen[1]["explored"]))
            rolls.append(steps.roll(b, chosen))
            data = steps.data(rolls)
            res = steps.fit(b, data, res)
            steps.record(b, chosen, rolls[-1], data, res)
            if b in args.at:
                c = compare(steps, data, res, rng, inflate=args.inflate, wide=args.wide)
                cells = " | ".join(f"{c[k][0]:.3f} ({c[k][1]:.2f})"
                                   for k in ("voi", "laplace", "exact"))
                print(f"| {seed} | {b} | {sum(explored)} of {b} | {cells} | "
                      f"{c['ess'][0]:.0f} of {c['ess'][1]:.0f} |", flush=True)


if __name__ == "__main__":
    main()
