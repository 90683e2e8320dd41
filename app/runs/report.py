"""Turn a loop's output into a run folder: scenario, summary, metrics and arrays
(the plots come from proactive.viz.run_plots)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from proactive.config import Scenario, scenario_to_toml
from proactive.inference.activity import omega
from proactive.planner.loops import RunOutput
from proactive.runs.folder import versions, write_metrics, write_summary
from proactive.runs.trajectories import save_trajectories


def summary_of(sc: Scenario, out: RunOutput) -> dict:
    """summary.json's content (docs/architecture.md §6)."""
    last = out.batches[-1]
    multi = last["goal_reached"] is not None
    n_traj = last["trajectories"]
    return {
        "scenario": sc.name,
        "scenario_file": sc.source,
        "seed": sc.seed,
        "algorithm": sc.loop.algorithm,
        "active": sc.loop.active,
        "backend": sc.loop.backend,
        "estimator": sc.inference.estimator,
        "likelihood": sc.inference.likelihood,
        "planner": sc.robot1.planner if sc.robot1 else None,
        "final_l1": last["l1"],
        "final_error_fraction": last["error_fraction"],
        "goal_reach_rate": sum(b["goal_reached"] for b in out.batches) / n_traj if multi else None,
        "collision_rate": sum(b["collisions"] for b in out.batches) / n_traj if multi else None,
        "cumulative_regret": sum(b["regret"] for b in out.batches) if multi else None,
        "final_decision_error": last["decision_error"] if multi else None,
        "iterations": out.fit.iterations,
        "converged": out.fit.converged,
        "batches": out.batches,
        "timings": out.timings,
        "physics": out.world.backend.records(),
        "versions": versions(),
    }


def write_run(folder: Path, sc: Scenario, out: RunOutput) -> dict:
    """Write the run folder of docs/architecture.md §6 into ``folder`` (all but the plots, which
    proactive.viz.run_plots adds); returns the summary."""
    w = out.world
    (folder / "scenario.toml").write_text(scenario_to_toml(sc))
    extra = {k: v for k, v in out.extra.items()
             if k in ("actions1", "collision_step", "poses", "frame_rate")}
    save_trajectories(folder / "trajectories.npz", out.states, hidden_actions2=out.hidden_actions,
                      **extra)
    hist = out.fit.path
    om = omega(w.F, out.fit.nu, sc.inference.known_threshold)
    np.savez_compressed(
        folder / "posterior.npz", mu=out.fit.mu, nu=out.fit.nu, pi_hat=out.pi_hat, pi_true=w.pi2,
        kernels=w.centres, omega=om, history_mu=hist["mu"], history_nu=hist["nu"],
        history_loglik=hist["loglik"], history_l1=out.l1_path,
        **{k: v for k, v in out.extra.items() if k in ("pi_hat_batches", "omega_batches")})
    summary = summary_of(sc, out)
    write_summary(folder, summary)
    write_metrics(folder, out.batches)
    return summary
