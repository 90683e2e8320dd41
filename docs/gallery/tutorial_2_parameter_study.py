"""
A parameter study from the Python API
=====================================

How much data does robot1 need to learn robot2's policy, and does the likelihood matter?
This study loads the thesis's single-robot scenario ``ch2`` (a 5 x 5 floor with three
hazards and slip 0.2, robot2 heading for cell 4), changes two keys through ``overrides``,
and runs each setting on the same seeds.

The two likelihoods are the thesis's ``outcome`` (each observed move is labelled with the
action that explains it best, so every slip is mislabelled) and ``exact`` (robot2's hidden
action summed out), the default.
"""

# %%
# One scenario, many settings
# ---------------------------
# ``load_scenario`` takes a file, a bundled name or a dict, plus overrides in the dotted
# form of the CLI's ``--set``; every setting is validated as a file is.

import tempfile
from pathlib import Path
from statistics import mean, stdev

import matplotlib.pyplot as plt

import proactive

work = Path(tempfile.mkdtemp(prefix="proactive-study-"))  # every file of the tutorial goes here
sizes = [100, 300, 1000, 3000]
seeds = [0, 1]
results = {}
for likelihood in ("exact", "outcome"):
    for trajectories in sizes:
        errors = []
        for seed in seeds:
            sc = proactive.load_scenario("ch2", seed=seed, overrides={
                "inference.likelihood": likelihood, "loop.trajectories": trajectories})
            run = proactive.run(sc, out=work / f"{likelihood}-{trajectories}-{seed}")
            errors.append(run.summary["final_error_fraction"])
        results[likelihood, trajectories] = errors
        print(f"{likelihood:>7} {trajectories:>5} trajectories: error fraction "
              f"{mean(errors):.3f} (seeds: {', '.join(f'{e:.3f}' for e in errors)})")

# %%
# The error fraction is the L1 distance between robot2's hidden and inferred policies over
# the scored cells, divided by its largest value (Eq. 3.6 with absolute values): 0 is the
# policy itself, 1 as far from it as a policy can be.  The exact likelihood keeps improving
# with data; the outcome likelihood stops at its bias, since a fifth of the moves slip.

fig, ax = plt.subplots(figsize=(6, 3.5))
for likelihood, colour in (("exact", "C0"), ("outcome", "C1")):
    m = [mean(results[likelihood, n]) for n in sizes]
    s = [stdev(results[likelihood, n]) for n in sizes]
    ax.errorbar(sizes, m, yerr=s, marker="o", color=colour, capsize=3, label=likelihood)
ax.set_xscale("log")
ax.set_xlabel("trajectories of 10 steps")
ax.set_ylabel("final error fraction")
ax.set_title("ch2: robot2's policy from its cells")
ax.legend()
ax.grid(alpha=0.3)

# %%
# What a run folder shows
# -----------------------
# Each run wrote its own folder; its plots show the hidden and inferred policies side by
# side (arrows: move probabilities; dots: Stay; blue rings: kernel centres).

best = proactive.open_run(work / "exact-3000-0")
fig, ax = plt.subplots(figsize=(8, 4))
ax.imshow(plt.imread(best.plots / "policy.png"))
ax.set_axis_off()
