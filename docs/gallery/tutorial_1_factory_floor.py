"""
Write a factory-floor scenario and sweep it
===========================================

A scenario is a TOML file with no code in it: the floor, robot2's hidden policy, robot1's
task, how robot1 infers robot2 and how the loop runs.  This tutorial writes one for a
loading dock, checks it, and sweeps it: robot1 watching passively against robot1 exploring
by value of information, on the same seeds.

The dock is a 4 x 8 floor.  Robot1 delivers from the west end of a one-cell corridor
(cell 16) to its east end (23).  Robot2 parks in the corridor at 20, over a niche (28), and
steps into the niche only when robot1 comes next to it.  Robot1's short way is the corridor;
its long way is the top row.
"""

# %%
# The scenario file
# -----------------
# Only ``[floor] rows`` and ``cols`` are required; every other key has a default (see the
# scenario keys reference).  Cells are numbered row-major from the north-west corner.

import tempfile
from pathlib import Path

import matplotlib.pyplot as plt

import proactive

work = Path(tempfile.mkdtemp(prefix="proactive-dock-"))  # every file of the tutorial goes here
scenario = work / "dock.toml"
scenario.write_text('''
# dock: robot2 parks in the corridor over a niche and gives way when robot1 comes close
name = "dock"
seed = 0

[floor]
rows = 4
cols = 8
shelves = [9, 10, 11, 12, 13, 14, 24, 25, 26, 27, 29, 30, 31]
slip = 0.0

[robot2]                      # hidden from robot1: the ground truth
policy = "repulsive"          # a goal policy plus a reaction to robot1 (mobile kernel)
goal = 20
start = 20
temperature = 0.1
kernels = [20]
mobile_sigma = 1.0
mobile_theta = [-2.0, -2.0, -0.3, -4.0, -4.0]   # Stay, North, South, East, West

[robot1]
start = 16
goal = 23

[inference]
kernels = [0, 4, 7, 16, 20, 23, 28]
sigma = 2.0
mobile_sigma = 1.0
temperature = 0.5

[loop]
algorithm = "multi"           # Algorithm 4: plan, roll out, infer, batch after batch
batches = 10
trajectories = 5
length = 14
''')
sc = proactive.load_scenario(scenario)
print(sc.name, f"{sc.floor.rows}x{sc.floor.cols}", "robot1", sc.robot1.start, "->",
      sc.robot1.goal, "| exploration:", sc.loop.exploration, "| planner:", sc.robot1.planner)

# %%
# Mistakes are one line
# ---------------------
# Every mistake -- a misspelt key, a cell off the floor, a goal on a shelf -- raises
# :class:`proactive.ScenarioError` with one line naming the file, the key and the problem
# (the CLI prints the same line and exits with status 2).

for override in ({"floor.colls": 8}, {"robot1.goal": 40}, {"robot1.goal": 10}):
    try:
        proactive.load_scenario(scenario, overrides=override)
    except proactive.ScenarioError as err:
        print(err)

# %%
# The oracle's plan
# -----------------
# ``proactive.plan`` is robot1's plan against robot2's *true* policy: what robot1 would do if
# it knew robot2.  Here it goes through the corridor, trusting robot2 to step aside.

plan = proactive.plan(sc, out=work / "plan")
print(f"oracle value at robot1's start: {plan.value:.3f}")
fig, ax = plt.subplots(figsize=(7, 4))
ax.imshow(plt.imread(plan.path / "plan.png"))
ax.set_axis_off()

# %%
# The sweep
# ---------
# A sweep runs every trial in each arm on the same trial seed, so the arms differ only in
# what robot1 does.  ``passive`` never explores; ``voi`` (the default active design) sends a
# few of a batch's trajectories to look at robot2 while what it could learn is worth more
# than the look costs.  The command line is the same:
# ``proactive sweep dock.toml --trials 3 --arms passive,voi --out runs/dock``.

doc = proactive.sweep(sc, work / "sweep", trials=3, arms="passive,voi")
for arm in doc["arms"]:
    fin = doc["aggregates"][arm]["final"]
    r, g = fin["cumulative_regret"], fin["goal_reach_rate"]
    print(f"{arm:>8}: cumulative regret {r['mean']:6.2f} +- {r['ci']:.2f}, "
          f"goal reach {g['mean']:.2f}")

# %%
# Regret is the oracle's value minus the value of the plan robot1 executed, both exact on
# the true model; summed over the batches it is what not knowing robot2 cost.  The passive
# arm keeps to the top row for ever (its regret grows batch after batch); the exploring arm
# learns that robot2 gives way and takes the corridor.

fig, ax = plt.subplots(figsize=(7, 4))
ax.imshow(plt.imread(work / "sweep" / "plots" / "cumulative_regret.png"))
ax.set_axis_off()

# %%
# Rerunning the same command into the same folder reuses the finished trials; a rerun with
# more trials or more arms runs only what is missing.

again = proactive.sweep(sc, work / "sweep", trials=3, arms="passive,voi")
print("runs reused:", again["reused"])
