"""Inference benchmark: every estimator/likelihood pair on the same ch2 data, in one process.

For each seed the data set is rolled out once (same seed, same data for every pair)
and fitted by each pair; the table gives mean and spread (std) over seeds of L1,
iterations and fit time, and the speed ratio against the thesis's method
(pgpe + outcome).  Also the cost of one PGPE iteration at the scenario's m.

    python bench/inference.py [--scenario scenarios/ch2.toml] [--seeds 5] [--pairs ...]
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]

from proactive.config import load_scenario  # noqa: E402
from proactive.inference.data import single_transitions  # noqa: E402
from proactive.inference.fit import fit  # noqa: E402
from proactive.inference.likelihood import loglik_batch  # noqa: E402
from proactive.inference.metrics import l1  # noqa: E402
from proactive.inference.policy import softmax_policy  # noqa: E402
from proactive.planner.loops import streams  # noqa: E402
from proactive.planner.world import start_weights  # noqa: E402
from proactive.runs.assemble import single_world  # noqa: E402
from proactive.sim.rollout import rollout, sample_starts  # noqa: E402

PAIRS = ["pgpe+outcome", "pgpe+exact", "laplace+outcome", "laplace+exact"]
THESIS_L1 = {"ch2": "≈ 0.7 (0.01–5)", "ch2-k7": "≈ 6.5"}


def one_seed(sc, seed: int, pairs: list[str]) -> dict[str, dict]:
    sc = dataclasses.replace(sc, seed=seed)
    world = single_world(sc)
    r_roll, r_fit = streams(seed, 2)
    starts = sample_starts(start_weights(world, sc.robot2.start), sc.loop.trajectories, r_roll)
    states, _ = rollout(world.floor, world.pi2, starts, sc.loop.length, r_roll)
    data = single_transitions(world.floor, world.F, states)
    out = {}
    for pair in pairs:
        est, lik = pair.split("+")
        inf = dataclasses.replace(sc.inference, estimator=est, likelihood=lik)
        rng = np.random.default_rng(r_fit.bit_generator.seed_seq.spawn(1)[0])
        t0 = time.perf_counter()
        res = fit(data, inf, rng)
        dt = time.perf_counter() - t0
        pi_hat = softmax_policy(world.F, res.mu, inf.temperature)
        out[pair] = {"l1": l1(world.pi2, pi_hat, world.scored), "iterations": res.iterations,
                     "seconds": dt, "converged": res.converged}
    return out, data


def pgpe_iteration_seconds(sc, data, repeats: int = 5) -> float:
    W = data.F.shape[1] * data.F.shape[2]
    rng = np.random.default_rng(0)
    t0 = time.perf_counter()
    for _ in range(repeats):
        eps = rng.standard_normal((sc.inference.samples, W))
        L = loglik_batch(data, eps, sc.inference.temperature, "exact")
        (eps.T @ L, (eps**2 - 1).T @ L)
    return (time.perf_counter() - t0) / repeats


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", default=str(ROOT / "scenarios" / "ch2.toml"))
    ap.add_argument("--seeds", type=int, default=5)
    ap.add_argument("--pairs", nargs="+", default=PAIRS, choices=PAIRS)
    ap.add_argument("--set", dest="overrides", action="append", default=[])
    args = ap.parse_args(argv)
    sc = load_scenario(args.scenario, args.overrides)
    rows: dict[str, list[dict]] = {p: [] for p in args.pairs}
    for seed in range(args.seeds):
        res, data = one_seed(sc, seed, args.pairs)
        for p, r in res.items():
            rows[p].append(r)
        print(f"seed {seed}: " + ", ".join(f"{p} L1 {r['l1']:.3f} ({r['seconds']:.2f} s)"
                                           for p, r in res.items()), file=sys.stderr, flush=True)
    base = np.mean([r["seconds"] for r in rows.get("pgpe+outcome", [])] or [np.nan])
    print(f"\n### {sc.name}: {args.seeds} seeds, {sc.loop.trajectories} trajectories x "
          f"{sc.loop.length} steps, {len(data.count)} distinct observed steps; "
          f"thesis L1 {THESIS_L1.get(sc.name, '—')}\n")
    print("| estimator + likelihood | L1 mean ± std (min–max) | iterations mean | fit time s "
          "(mean ± std) | speed vs pgpe+outcome | converged |")
    print("|---|---|---|---|---|---|")
    for p, rs in rows.items():
        lv = np.array([r["l1"] for r in rs])
        it = np.array([r["iterations"] for r in rs])
        sec = np.array([r["seconds"] for r in rs])
        ratio = base / sec.mean() if np.isfinite(base) else float("nan")
        print(f"| {p} | {lv.mean():.3f} ± {lv.std():.3f} ({lv.min():.3f}–{lv.max():.3f}) | "
              f"{it.mean():.0f} | {sec.mean():.3f} ± {sec.std():.3f} | "
              f"{ratio:{'.0f' if ratio >= 10 else '.2g'}}× | "
              f"{sum(r['converged'] for r in rs)}/{len(rs)} |")
    print(f"\none PGPE iteration at m = {sc.inference.samples} on this data: "
          f"{pgpe_iteration_seconds(sc, data):.3f} s (the thesis's code: 1.3 s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
