"""
A wheeled robot on an oil patch: calibration, replay and video
==============================================================

On the ``wheeled`` robot nothing draws slips: a move's outcome comes from the wheels'
contact with the floor.  The bundled scenario ``oil-spill`` puts oil (friction 0.05) on
three cells of robot1's aisle.  Here the motion model is *measured* (calibrated) from
MuJoCo, the loop runs with both robots as MuJoCo bodies, and the run is replayed in a
self-contained MeshCat page and rendered to a video.

Everything is cut down to run in well under a minute: 40 calibration moves per cell class
and action (the scenario's 400 give rates to about +-0.05), two batches of two short
trajectories.
"""

# %%
# Calibrating the motion model
# ----------------------------
# ``proactive calibrate`` drives one robot from every class of cell (the floor's edges and
# corners, the oil and its neighbours) in every direction and counts where the moves end:
# the measured ``T(s' | s, a)``, printed against the nominal Table 2.1 model (here slip 0).  The
# calibration is cached by a hash of the floor and the physics settings, so the run below
# loads it at once (the how-to on calibration caches has more).

import os
import tempfile
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")  # before mujoco is imported (offscreen video)

import matplotlib.pyplot as plt
import numpy as np

import proactive
from proactive.cli import main as proactive_cli

work = Path(tempfile.mkdtemp(prefix="proactive-oil-"))  # every file of the tutorial goes here
small = {"physics.calibration_samples": 40, "physics.cache": str(work / "cache"),
         "loop.batches": 2, "loop.trajectories": 2, "loop.length": 8}
proactive_cli(["calibrate", "oil-spill", "--out", str(work / "calibration"), "--quiet",
               "--set", "physics.calibration_samples=40",
               "--set", f'physics.cache="{work / "cache"}"'])
T = np.load(work / "calibration" / "calibration.npz")["T"]
table = (work / "calibration" / "calibration.txt").read_text().splitlines()
middle = "interior, mu 0.05, N mu 1, S mu 1"  # cell 10: oil, with oil East and West
print("\n".join(table[:2] + [row for row in table if row.split("   ")[0].strip() == middle]))

# %%
# Above, the class of the spill's middle cell (friction 0.05, dry to the North and South,
# oil to the East and West): a fifth to a half of its moves end where they started, the
# wheels spinning on the oil, against the nominal model's 0 (its rate in brackets; a star
# marks a nominal rate outside the interval).  As T, from cell 10 against the dry cell 1:

sc = proactive.load_scenario("oil-spill", overrides=small)
east = 3  # actions: Stay, North, South, East, West
for cell in (1, 10):
    row = T[cell, east]
    print(f"East from cell {cell}: arrives {row[cell + 1]:.2f}, stays {row[cell]:.2f}")

# %%
# The run on physics
# ------------------
# With ``loop.backend = "physics"`` (the scenario's) robot1 plans and infers with the
# calibrated T, and both robots are MuJoCo bodies driven by a controller from cell to
# cell; their poses are recorded for the replay.

run = proactive.run(sc, out=work / "run")
s = run.summary
print(f"{len(s['batches'])} batches; robot1 reached its goal in {s['goal_reach_rate']:.0%} "
      f"of trajectories; calibration {s['timings']['calibration']:.1f} s (cached)")
print("moves on the physics floor:", s["physics"])
fig, ax = plt.subplots(figsize=(7, 3.5))
ax.imshow(plt.imread(run.plots / "policy_robot1_at_start.png"))
ax.set_axis_off()

# %%
# The replay and the video
# ------------------------
# ``replay.html`` is one self-contained MeshCat page (open it from disk: no server, no
# network) with both robots' recorded motion and, per batch, robot2's inferred policy on
# the floor.  ``proactive video RUN`` (or ``run.video()``) renders the last batch with
# MuJoCo's offscreen renderer; where no offscreen OpenGL is available it says so in one
# line, and the tutorial goes on without it.

print("replay:", run.replay_path, f"({run.replay_path.stat().st_size / 1e6:.1f} MB)")
try:
    video = run.video(width=320, height=192, camera="oblique")
except proactive.ScenarioError as err:  # no EGL here: no video, and the reason
    print("no video:", err)
else:
    import imageio

    with imageio.get_reader(video) as reader:
        frame = reader.get_data(reader.count_frames() // 2)
    print("video:", video, f"({video.stat().st_size / 1e3:.0f} kB)")
    fig, ax = plt.subplots(figsize=(6, 3.6))
    ax.imshow(frame)
    ax.set_axis_off()
    ax.set_title("a frame of video.mp4")
