"""
Reading a run folder back
=========================

A run folder holds everything a run measured, in plain formats: JSON, CSV, and NumPy
``.npz`` files that load without pickle.  ``proactive.open_run`` reads one back, whether
``proactive.run``, ``proactive infer`` or the CLI wrote it.  This tutorial makes a short run
of the thesis's two-robot scenario ``ch4-multi`` and takes it apart.
"""

# %%
# A run, and the folder it leaves
# -------------------------------

import csv
import json
import tempfile
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

import proactive

work = Path(tempfile.mkdtemp(prefix="proactive-read-"))  # every file of the tutorial goes here
proactive.run(proactive.load_scenario("ch4-multi", overrides={"loop.batches": 6}), out=work / "ch4")
print(sorted(p.name for p in (work / "ch4").iterdir()))

# %%
# summary.json and metrics.csv
# ----------------------------
# ``summary.json`` has the run's final figures, one record per batch, the seconds spent
# (``timings``) and the package versions; ``metrics.csv`` is the batch records as a table.
# ``open_run`` gives the summary as a dict and the metrics as a list of rows.  (ch4-multi
# keeps the thesis's bonus reward, which sends robot1 after robot2 in the early batches
# instead of to its goal: the results pages have what that costs.)

run = proactive.open_run(work / "ch4")
s = run.summary
print({k: s[k] for k in ("scenario", "seed", "final_error_fraction", "goal_reach_rate",
                         "collision_rate", "cumulative_regret")})
print("timings (s):", {k: round(v, 3) for k, v in s["timings"].items()})
print("a batch record:", sorted(s["batches"][0]))
rows = run.metrics
print(f"metrics.csv: {len(rows)} rows; batch 1 regret {float(rows[0]['regret']):.3f}")

# %%
# The same files need no proactive at all: they are JSON, CSV and npz.

with open(work / "ch4" / "summary.json") as fh:
    assert json.load(fh)["final_l1"] == s["final_l1"]
with open(work / "ch4" / "metrics.csv", newline="") as fh:
    assert len(list(csv.DictReader(fh))) == len(s["batches"])

# %%
# trajectories.npz
# ----------------
# ``states`` (D, T+1, 2) holds every trajectory's cells, robot1's in column 0 and robot2's
# in column 1; ``actions1`` (D, T) robot1's actions; ``hidden_actions2`` robot2's, which
# robot1 never sees (they are kept for analysis); ``collision_step`` the step of each
# trajectory's collision (-1: none).  A joint state is ``s1 * n + s2``.

z = run.trajectories
for key, array in z.items():
    print(f"{key:>16}: {array.dtype} {array.shape}")
n = run.scenario.floor.n
visits = np.bincount(z["states"][..., 1].ravel(), minlength=n)
fig, ax = plt.subplots(figsize=(4, 3.5))
im = ax.imshow(visits.reshape(run.scenario.floor.rows, -1), cmap="viridis")
ax.set_title("robot2's visits per cell")
fig.colorbar(im, ax=ax)

# %%
# posterior.npz
# -------------
# ``mu`` and ``nu`` are the posterior mean and standard deviation of robot2's weights,
# ``pi_hat`` (S, 5) the inferred policy over joint states, ``pi_true`` the hidden one, and
# ``omega`` the uncertainty of Eq. 4.1.  Their distance is the run's L1 (over the scored
# states: none in a hazard, on a shelf, or with both robots on one cell).

p = run.posterior
print("mu", p["mu"].shape, "nu", p["nu"].shape, "pi_hat", p["pi_hat"].shape)
l1 = np.abs(p["pi_true"] - p["pi_hat"]).sum(axis=1)
print(f"largest per-state error {l1.max():.3f}; the run's final L1 {s['final_l1']:.1f}")

# %%
# Per batch
# ---------
# Error fraction, robot1's goals and regret, batch by batch, from the summary's records:

batch = [b["batch"] for b in s["batches"]]
fig, axes = plt.subplots(1, 3, figsize=(10, 3))
for ax, key in zip(axes, ("error_fraction", "goal_reached", "regret"), strict=True):
    ax.plot(batch, [b[key] for b in s["batches"]], "-o")
    ax.set_xlabel("batch")
    ax.set_title(key)
fig.tight_layout()

# %%
# and the run's own plots, written with it (``run.plots``):

print(sorted(p.name for p in run.plots.iterdir()))
fig, ax = plt.subplots(figsize=(8, 3.5))
ax.imshow(plt.imread(run.plots / "policy_robot1_at_start.png"))
ax.set_axis_off()
