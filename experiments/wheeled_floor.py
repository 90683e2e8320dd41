"""The wheeled robot on a floor with an oil patch (issue 13): what the floor does to a move,
whether that is physics or the solver, and what it costs inference to ignore it.

(a) Outcome rates on a 5x5 floor with oil (friction 0.05) on the centre cell, calibrated
    with --samples moves per (cell class, action): dry moves against moves off the oil,
    95% Wilson intervals, per direction.
(b) The same calibration at a 2.5 ms and a 10 ms timestep (which scenarios refuse for the
    wheeled robot: this shows why) and with MuJoCo's elliptic friction cone, with the same
    random draws: the largest change of any outcome rate.
(c) floor.slip 0 and 0.3 give the same calibrated T (the wheeled robot draws no slips).
(d) Inference of robot2's policy (a goal policy across the oil) from physics trajectories,
    fitted with the calibrated T and with the nominal Table 2.1 T (the thesis's, slip 0.2,
    and slip 0): error fraction over --seeds seeds.

    python experiments/wheeled_floor.py [--samples 800] [--seeds 5] [--trajectories 300]
"""

from __future__ import annotations

import argparse
import dataclasses
import time

import numpy as np

from proactive.config import scenario_from_dict
from proactive.planner.loops import infer_batch, run_batch
from proactive.planner.world import make_floor
from proactive.sim.calibration import calibrate, class_counts, wilson
from proactive.sim.grid import ACTIONS, EAST, NORTH, SOUTH, WEST

OIL = 12
BASE = {"floor": {"rows": 5, "cols": 5, "slip": 0.0,
                  "patches": [{"cells": [OIL], "friction": 0.05, "label": "oil"}]},
        "physics": {"robot": "wheeled", "move_time": 2.0, "cache": ""}}


def scenario(floor=None, physics=None, **rest):
    raw = {"floor": {**BASE["floor"], **(floor or {})},
           "physics": {**BASE["physics"], **(physics or {})}, **rest}
    return scenario_from_dict(raw)


def rates(sc, samples: int, seed: int = 0, **physics):
    """Per (class, action) outcome counts (C, 5, 5) and the class names; ``physics``
    replaces [physics] keys after the scenario's checks."""
    floor = make_floor(sc.floor)
    _, counts = calibrate(floor, dataclasses.replace(sc.physics, **physics), samples, rng=seed)
    return class_counts(floor, counts)


def part_a(samples: int) -> dict:
    per, names = rates(scenario(), samples)
    print(f"(a) 5x5 floor, oil (friction 0.05) on cell {OIL}; {samples} moves per class and "
          "action; arrive = the intended cell, rate [95% Wilson interval]\n")
    print("| class | action | moves | arrive | stay | sideways | other |")
    print("|---|---|---|---|---|---|---|")
    dry = [c for c, n in enumerate(names) if n == "interior, mu 1"]
    oil = [c for c, n in enumerate(names) if n.startswith("interior, mu 0.05")]
    for c in dry + oil:
        for a in (NORTH, SOUTH, EAST, WEST):
            k, n = per[c, a], per[c, a].sum()
            lo, hi = wilson(k, np.full(5, n))
            print(f"| {names[c]} | {ACTIONS[a]} | {n} | {k[0] / n:.3f} [{lo[0]:.3f},{hi[0]:.3f}] "
                  f"| {k[3] / n:.3f} | {(k[1] + k[2]) / n:.3f} | {k[4] / n:.3f} |")
    return {"per": per, "names": names}


def part_b(samples: int, base: dict) -> None:
    print("\n(b) the same calibration (the same draws) at another timestep and cone: the "
          "largest change of an outcome rate over every class and move\n")
    print("| setting | largest change | where |")
    print("|---|---|---|")
    per0, names = base["per"], base["names"]
    r0 = per0 / np.maximum(per0.sum(axis=2, keepdims=True), 1)
    for label, physics in (("timestep 2.5 ms", {"timestep": 0.0025}),
                           ("timestep 10 ms", {"timestep": 0.01}),
                           ("elliptic cone", {"cone": "elliptic"})):
        per, names2 = rates(scenario(), samples, **physics)
        assert names2 == names
        r = per / np.maximum(per.sum(axis=2, keepdims=True), 1)
        d = np.abs(r - r0)[:, 1:]  # moves only
        c, a, k = np.unravel_index(np.argmax(d), d.shape)
        print(f"| {label} | {d.max():.3f} | {names[c]}, {ACTIONS[a + 1]}, outcome {k} |")


def part_c(samples: int) -> None:
    T0 = calibrate(make_floor(scenario().floor), scenario().physics, max(4, samples // 40))
    T3 = calibrate(make_floor(scenario({"slip": 0.3}).floor), scenario().physics,
                   max(4, samples // 40))
    same = all(np.array_equal(a, b) for a, b in zip(T0, T3, strict=True))
    print(f"\n(c) floor.slip 0 and 0.3: the same calibrated T and counts bit for bit: {same}")


def part_d(seeds: int, trajectories: int) -> None:
    print(f"\n(d) robot2 heads for the north-east corner across the oil (goal policy, "
          f"temperature 0.3), {trajectories} trajectories of 10 steps from uniform starts "
          "on the wheeled robot; robot2's policy fitted (laplace, exact likelihood) with "
          "each motion model; error fraction (Eq. 3.6) over the scored cells\n")
    print("| seed | calibrated T | Table 2.1, slip 0.2 | Table 2.1, slip 0 |")
    print("|---|---|---|---|")
    rows = []
    for seed in range(seeds):
        sc = scenario(robot2={"policy": "goal", "goal": 4, "temperature": 0.3},
                      inference={"kernels": "all", "sigma": 1.1, "temperature": 0.3},
                      loop={"algorithm": "batch", "trajectories": trajectories, "length": 10,
                            "backend": "physics"}, seed=seed,
                      physics={"calibration_samples": 400,
                               "cache": "~/.cache/proactive/calibration"})
        out = run_batch(sc)
        row = [out.batches[0]["error_fraction"]]
        for slip in (0.2, 0.0):
            nominal = dataclasses.replace(
                sc, floor=dataclasses.replace(sc.floor, slip=slip),
                loop=dataclasses.replace(sc.loop, backend="discrete"))
            row.append(infer_batch(nominal, out.states).batches[0]["error_fraction"])
        rows.append(row)
        print(f"| {seed} | " + " | ".join(f"{x:.3f}" for x in row) + " |", flush=True)
    m = np.array(rows)
    print("| mean | " + " | ".join(f"{x:.3f} ± {1.96 * s / np.sqrt(len(m)):.3f}"
                                   for x, s in zip(m.mean(0), m.std(0, ddof=1), strict=True))
          + " |")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--samples", type=int, default=800)
    ap.add_argument("--seeds", type=int, default=5)
    ap.add_argument("--trajectories", type=int, default=300)
    args = ap.parse_args()
    t0 = time.perf_counter()
    base = part_a(args.samples)
    part_b(args.samples, base)
    part_c(args.samples)
    part_d(args.seeds, args.trajectories)
    print(f"\n{time.perf_counter() - t0:.0f} s in all")


if __name__ == "__main__":
    main()
