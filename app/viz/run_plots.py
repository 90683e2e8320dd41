"""The plots of one run folder (docs/architecture.md §6 ``plots/``): policies, visits, errors, fit
history, uncertainty, and per-batch curves (L1; two robots: goals, value and regret)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from proactive.config import Scenario
from proactive.inference.activity import omega, start_distribution
from proactive.planner.loops import RunOutput
from proactive.planner.world import MultiWorld
from proactive.sim.joint import robot2_given_robot1, shown_cell
from proactive.viz import plots


def slippery_cells(sc: Scenario) -> tuple[int, ...]:
    """The cells of every friction patch of the scenario's floor."""
    return tuple(c for patch in sc.floor.patches for c in patch.cells)


def plot_plan(path, sc: Scenario, pi1: np.ndarray) -> Path:
    """Robot1's plan (S, 5) over joint states as its policy over its own cells with robot2
    held at robot2's start cell (or its goal when it starts anywhere), friction patches
    hatched."""
    fl = sc.floor
    n = fl.n
    c2 = sc.robot2.start if isinstance(sc.robot2.start, int) else sc.robot2.goal
    pi = np.array(pi1[:n * n].reshape(n, n, 5)[:, c2])
    pi[c2] = 0.2  # robot1 is never on robot2's cell
    return plots.plot_policy(path, fl.rows, fl.cols, pi, obstacles=fl.obstacles,
                             shelves=fl.shelves, goal=sc.robot1.goal, highlight=c2,
                             slippery=slippery_cells(sc),
                             title=f"robot1's plan, robot2 at {c2} (highlighted)")

def _policy_plots(p: Path, sc: Scenario, out: RunOutput, geo: dict) -> None:
    w, fl = out.world, out.world.floor
    R, C, n = fl.grid.rows, fl.grid.cols, fl.n
    kern = tuple(int(c) for c in w.centres)
    goal = sc.robot2.goal if sc.robot2.policy != "theta" else None
    title = (f"inferred ({sc.inference.estimator}+{sc.inference.likelihood}, "
             f"L1 {out.batches[-1]['l1']:.3f})")
    if not isinstance(w, MultiWorld):
        plots.plot_policy_pair(p / "policy.png", R, C, w.pi2, out.pi_hat, goal=goal, kernels=kern,
                               titles=("hidden policy of robot2", title), **geo,
                               slippery=slippery_cells(sc))
        return
    # Fig. 3.3: robot2's policy given robot1's cell, at robot1's start and goal
    cells = {"start": shown_cell(sc.robot1.start, n), "goal": sc.robot1.goal}
    geo = {**geo, "slippery": slippery_cells(sc)}
    for name, c1 in cells.items():
        pt, ph = robot2_given_robot1(w.pi2, n, c1), robot2_given_robot1(out.pi_hat, n, c1)
        plots.plot_policy_pair(p / f"policy_robot1_at_{name}.png", R, C, pt, ph, goal=goal,
                               kernels=kern, highlight=c1, **geo,
                               titles=(f"hidden pi2, robot1 at {c1}", title))


def write_run_plots(folder: Path, sc: Scenario, out: RunOutput) -> None:
    """Write ``folder/plots/*.png`` for a loop's output."""
    w, fl = out.world, out.world.floor
    multi = isinstance(w, MultiWorld)
    om = omega(w.F, out.fit.nu, sc.inference.known_threshold)
    hist = out.fit.path
    R, C = fl.grid.rows, fl.grid.cols
    geo = {"obstacles": fl.obstacles, "shelves": fl.shelves}
    p = folder / "plots"
    _policy_plots(p, sc, out, geo)
    cells2 = out.states[..., 1] if multi else out.states
    plots.plot_visits(p / "visits.png", R, C, np.bincount(cells2.ravel(), minlength=fl.n),
                      title="robot2's state visitation count (circles: kernel sigma)",
                      kernels=tuple(int(c) for c in w.centres), sigma=sc.inference.sigma, **geo)
    err = np.where(w.scored, np.abs(w.pi2 - out.pi_hat).sum(axis=1), 0.0)  # Eq. 3.6 terms
    if multi:
        per = err.reshape(fl.n, fl.n).sum(axis=0) / np.maximum(
            w.scored.reshape(fl.n, fl.n).sum(axis=0), 1)
        plots.plot_heatmap(p / "error.png", R, C, per,
                           label="mean over robot1's cell", cmap="magma",
                           title="true error sum_a |pi2 - pi2_hat| by robot2's cell", **geo)
    else:
        plots.plot_heatmap(p / "error.png", R, C, err, label="sum_a |pi2 - pi2_hat|",
                           cmap="magma", title="true error ||pi2(s) - pi2_hat(s)||_1", **geo)
    plots.plot_fit_history(p / "fit.png", hist["loglik"], out.l1_path,
                           loglik_best=hist.get("loglik_best"),
                           title=f"last fit: {sc.inference.estimator} + {sc.inference.likelihood}")
    plots.plot_nu_history(p / "nu.png", hist["nu"], title="parameter std nu per iteration")
    if multi:
        per_cell = om.sum(axis=1).reshape(fl.n, fl.n).mean(axis=0)
        plots.plot_heatmap(p / "omega.png", R, C, per_cell, label="mean over robot1's cell",
                           title="uncertainty sum_a Omega(s, a) by robot2's cell", **geo)
    else:
        plots.plot_heatmap(p / "start_distribution.png", R, C,
                           start_distribution(om, w.start_cells),
                           title="next active start distribution (Eq. 4.3)", **geo, label="I0(s)")
    if len(out.batches) > 1:
        x = np.array([b["batch"] for b in out.batches])
        plots.plot_curves(p / "l1.png", x, {"L1": np.array([b["l1"] for b in out.batches])},
                          ylabel="||pi2 - pi2_hat||_1", title="inference error per batch")
        if multi:
            per = sc.loop.trajectories
            curves = {
                "goal reached": np.array([b["goal_reached"] / per for b in out.batches]),
                "collision": np.array([b["collisions"] / per for b in out.batches])}
            if all(b.get("goal_probability") is not None for b in out.batches):
                curves["goal probability (exact)"] = np.array(
                    [b["goal_probability"] for b in out.batches])
            plots.plot_curves(p / "goals.png", x, curves, ylabel="fraction of trajectories",
                              ylim=(0, 1.05), title="robot1's task")
            if all(b.get("regret") is not None and b.get("value") is not None
                   and b.get("oracle_value") is not None for b in out.batches):
                regret = np.array([b["regret"] for b in out.batches], dtype=float)
                plots.plot_curve_panels(p / "regret.png", x, [
                    {"value (robot1's plan)": np.array([b["value"] for b in out.batches]),
                     "oracle value": np.array([b["oracle_value"] for b in out.batches])},
                    {"regret": regret, "cumulative regret": np.cumsum(regret)}],
                    ylabels=["value at robot1's start", "oracle value - value"],
                    titles=["value of robot1's plan on the true model",
                            "regret per batch and cumulative"])
