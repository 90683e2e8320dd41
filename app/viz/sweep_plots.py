"""The plots of a sweep folder: per-batch curves with 95% bands over trials (one band per
arm; regret, cumulative regret and decision error for two robots), mean maps of
uncertainty and error, and trial 0's inferred policy."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from proactive.config import Scenario
from proactive.runs.assemble import multi_world, single_world
from proactive.runs.sweep import ARMS, sweep_records
from proactive.sim.joint import robot2_given_robot1, shown_cell
from proactive.sim.motion import make_floor
from proactive.viz import plots


def write_sweep_plots(folder: str | os.PathLike, sc: Scenario, doc: dict) -> None:
    """Write ``folder/plots/*.png`` for sweep.json ``doc`` (its runs' arrays read from
    ``folder/trials``), replacing the plots there."""
    folder = Path(folder)
    records = sweep_records(folder, doc)
    aggregates = doc["aggregates"]
    p = folder / "plots"
    p.mkdir(parents=True, exist_ok=True)
    for old in p.glob("*.png"):
        old.unlink()
    fl = make_floor(sc.floor)
    R, C, n = sc.floor.rows, sc.floor.cols, fl.n
    geo = {"obstacles": fl.obstacles, "shelves": fl.shelves}
    multi = sc.robot1 is not None
    arms = [a for a in doc.get("arms", ARMS) if a in aggregates]
    N = {a: aggregates[a]["runs"] for a in arms}
    x = np.asarray(aggregates[arms[0]]["batch"])

    def band(arm, key):
        d = aggregates[arm][key]
        return np.asarray(d["mean"]), np.asarray(d["lo"]), np.asarray(d["hi"])

    for key, ylabel in (("l1", "||pi2 - pi2_hat||_1"), ("error_fraction", "error fraction")):
        plots.plot_curves(p / f"{key}.png", x, {f"{a} (N={N[a]})": band(a, key) for a in arms},
                          ylabel=ylabel, title=f"{sc.name}: {key.replace('_', ' ')}, mean "
                          "and 95% CI over trials")
    if multi:
        series = {f"{a} goal reached": band(a, "goal_fraction") for a in arms}
        series |= {f"{a} collision": band(a, "collision_fraction") for a in arms}
        series |= {f"{a} goal probability (exact)": band(a, "goal_probability") for a in arms
                   if aggregates[a].get("goal_probability") is not None}
        plots.plot_curves(p / "goals.png", x, series, ylabel="fraction of the batch's "
                          "trajectories", ylim=(0, 1.05), title=f"{sc.name}: robot1's task")
        regret = [a for a in arms if aggregates[a].get("regret") is not None]
        for key, ylabel, what in (
                ("regret", "oracle value - value", "regret per batch"),
                ("cumulative_regret", "sum of regret over batches", "cumulative regret"),
                ("decision_error", "decision error", "decision error")):
            if regret:
                plots.plot_curves(p / f"{key}.png", x,
                                  {f"{a} (N={N[a]})": band(a, key) for a in regret},
                                  ylabel=ylabel, title=f"{sc.name}: {what}, mean and 95% CI "
                                  "over trials")

    def mean_map(arm, key):
        maps = [r["arrays"][key] for r in records if r["arm"] == arm and key in r["arrays"]]
        return np.nan_to_num(np.mean(maps, axis=0)) if maps else None

    label = "mean over robot1's cell and trials" if multi else "mean over trials"
    om_arm = "active" if "active" in arms else arms[0]
    plots.plot_heatmap(p / "omega.png", R, C, mean_map(om_arm, "omega_map"), label=label,
                       title=f"final uncertainty sum_a Omega, {om_arm} arm", **geo)
    if not multi:
        plots.plot_heatmap(p / "start_distribution.png", R, C,
                           mean_map(om_arm, "start_distribution"), label="I0(s)",
                           title=f"next start distribution (Eq. 4.3), {om_arm} arm", **geo)
    for arm in arms:
        plots.plot_heatmap(p / f"error_map_{arm}.png", R, C, mean_map(arm, "error_map"),
                           label=f"sum_a |pi2 - pi2_hat|, {label}",
                           title=f"per-cell error of pi2_hat, {arm} arm", **geo)
    first = next((r for r in records if r["trial"] == 0 and r["arm"] == om_arm
                  and "pi_hat" in r["arrays"]), None)
    if first is None:
        return
    pi_hat = np.asarray(first["arrays"]["pi_hat"])
    goal = sc.robot2.goal if sc.robot2.policy != "theta" else None
    title = f"inferred (trial 0, {om_arm} arm)"
    if multi:
        w = multi_world(sc)
        c1 = shown_cell(sc.robot1.start, n)
        pt, ph = robot2_given_robot1(w.pi2, n, c1), robot2_given_robot1(pi_hat, n, c1)
        plots.plot_policy_pair(p / "policy.png", R, C, pt, ph, goal=goal, highlight=c1,
                               kernels=tuple(int(c) for c in w.centres), **geo,
                               titles=(f"hidden pi2, robot1 at {c1}", title))
    else:
        w = single_world(sc)
        plots.plot_policy_pair(p / "policy.png", R, C, w.pi2, pi_hat, goal=goal,
                               kernels=tuple(int(c) for c in w.centres), **geo,
                               titles=("hidden policy of robot2", title))
