"""Turn a loop's output into a run folder: summary, metrics, arrays and plots."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from inference.activity import omega, start_distribution
from planner.loops import RunOutput
from scenarios import plots
from scenarios.config import Scenario, scenario_to_toml
from scenarios.data import save_trajectories
from scenarios.runfolder import versions, write_metrics, write_summary


def summary_of(sc: Scenario, out: RunOutput) -> dict:
    """summary.json's content (DESIGN.md §6)."""
    last = out.batches[-1]
    multi = last["goal_reached"] is not None
    n_traj = sum(b["trajectories"] for b in out.batches)
    return {
        "scenario": sc.name,
        "scenario_file": sc.source,
        "seed": sc.seed,
        "algorithm": sc.loop.algorithm,
        "backend": sc.loop.backend,
        "estimator": sc.inference.estimator,
        "likelihood": sc.inference.likelihood,
        "final_l1": last["l1"],
        "final_error_fraction": last["error_fraction"],
        "goal_reach_rate": sum(b["goal_reached"] for b in out.batches) / n_traj if multi else None,
        "collision_rate": (sum(b["collisions"] for b in out.batches) / n_traj) if multi else None,
        "iterations": out.fit.iterations,
        "converged": out.fit.converged,
        "batches": out.batches,
        "timings": out.timings,
        "versions": versions(),
    }


def write_run(folder: Path, sc: Scenario, out: RunOutput) -> dict:
    """Fill ``folder`` with the run folder of DESIGN.md §6; returns the summary."""
    w, fl = out.world, out.world.floor
    (folder / "scenario.toml").write_text(scenario_to_toml(sc))
    save_trajectories(folder / "trajectories.npz", out.states, hidden_actions2=out.hidden_actions)
    hist = out.fit.history
    np.savez_compressed(
        folder / "posterior.npz", mu=out.fit.mu, nu=out.fit.nu, pi_hat=out.pi_hat, pi_true=w.pi2,
        kernels=w.centres, history_mu=hist["mu"], history_nu=hist["nu"],
        history_loglik=hist["loglik"], history_l1=out.l1_path)
    R, C = fl.grid.rows, fl.grid.cols
    geo = {"obstacles": fl.obstacles, "shelves": fl.shelves}
    p = folder / "plots"
    goal = sc.robot2.goal if sc.robot2.policy in ("goal", "stuck") else None
    plots.plot_policy_pair(p / "policy.png", R, C, w.pi2, out.pi_hat, goal=goal,
                           kernels=tuple(int(c) for c in w.centres), **geo,
                           titles=("hidden policy of robot2",
                                   f"inferred ({sc.inference.estimator}+{sc.inference.likelihood}, "
                                   f"L1 {out.batches[-1]['l1']:.3f})"))
    visits = np.bincount(out.states.ravel(), minlength=fl.n)
    plots.plot_visits(p / "visits.png", R, C, visits, **geo)
    plots.plot_fit_history(p / "fit.png", hist["loglik"], out.l1_path,
                           loglik_best=hist.get("loglik_best"),
                           title=f"{sc.inference.estimator} + {sc.inference.likelihood}")
    plots.plot_nu_history(p / "nu.png", hist["nu"], title="parameter std nu per iteration")
    om = omega(w.F, out.fit.nu, sc.inference.known_threshold)
    plots.plot_heatmap(p / "start_distribution.png", R, C, start_distribution(om, w.start_cells),
                       title="next active start distribution (Eq. 4.3)", **geo, label="I0(s)")
    summary = summary_of(sc, out)
    write_summary(folder, summary)
    write_metrics(folder, out.batches)
    return summary
