"""The wheeled robot on a floor with an oil patch (docs/results/physics.md): what the floor
does to a move, whether that is physics or the solver, and what it costs inference to ignore it.

(a) Outcome rates on a 5x5 floor with oil (friction 0.05) on the centre cell, calibrated
    with --samples moves per (cell class, action): dry moves against moves off the oil,
    95% Wilson intervals, per direction; for the swerve robot (physics.robot = "wheeled")
    and the differential drive ("diffdrive"), which turns on the spot to go North or South.
(b) Moves off the oil under each MuJoCo integrator (physics.integrator), timestep and
    friction cone, the same draws: whether the rates are physics or solver artefacts.
(c) floor.slip 0 and 0.3 give the same calibrated T (the wheeled robot draws no slips).
(d) Inference of robot2's policy (a goal policy across the oil) from physics trajectories,
    fitted with the calibrated T and with the nominal Table 2.1 T (the thesis's, slip 0.2,
    and slip 0): error fraction over --seeds seeds.
(e) A floor that rises towards North (floor.slope): moves off the oil uphill, downhill and
    across, --samples per direction.

    python experiments/wheeled_floor.py [--samples 800] [--oil-moves 2000] [--seeds 5]
                                        [--trajectories 300] [--parts abcde]
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import time

import numpy as np

from proactive.config import scenario_from_dict
from proactive.runs.assemble import infer_scenario, run_scenario
from proactive.sim.calibration import calibrate, class_counts, wilson
from proactive.sim.grid import ACTIONS, EAST, NORTH, SOUTH, WEST
from proactive.sim.motion import make_floor
from proactive.sim.wheeled import WheeledFloor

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


MOVE_TIME = {"wheeled": 2.0, "diffdrive": 3.0}
"""Seconds per move of each robot (about the least its scenario checks allow)."""


def part_a(samples: int, robot: str = "wheeled") -> dict:
    sc = scenario(physics={"robot": robot, "move_time": MOVE_TIME[robot]})
    per, names = rates(sc, samples)
    print(f"(a, {robot}) 5x5 floor, oil (friction 0.05) on cell {OIL}; {samples} moves per "
          f"class and action; {MOVE_TIME[robot]:g} s moves; arrive = the intended cell, rate "
          "[95% Wilson interval]\n")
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
    if oil:  # North and South against East and West off the oil, pooled
        k = per[oil[0]]
        ns, ew = k[NORTH, 0] + k[SOUTH, 0], k[EAST, 0] + k[WEST, 0]
        n2 = k[NORTH].sum() + k[SOUTH].sum()
        (lo1, hi1), (lo2, hi2) = wilson(ns, n2), wilson(ew, k[EAST].sum() + k[WEST].sum())
        print(f"\nOff the oil, North and South arrive {ns / n2:.3f} [{lo1:.3f},{hi1:.3f}], "
              f"East and West {ew / n2:.3f} [{lo2:.3f},{hi2:.3f}]")
    return {"per": per, "names": names}


SETTINGS = [("implicitfast", 0.00125, "pyramidal"), ("implicitfast", 0.0025, "pyramidal"),
            ("implicitfast", 0.005, "pyramidal"), ("implicitfast", 0.01, "pyramidal"),
            ("implicitfast", 0.00125, "elliptic"), ("implicitfast", 0.005, "elliptic"),
            ("euler", 0.00125, "pyramidal"), ("euler", 0.0025, "pyramidal"),
            ("euler", 0.005, "pyramidal"), ("euler", 0.01, "pyramidal"),
            ("rk4", 0.0025, "pyramidal"), ("rk4", 0.005, "pyramidal"), ("rk4", 0.01, "pyramidal")]
REFERENCE = ("implicitfast", 0.00125, "pyramidal")
"""The finest step: the other settings are measured against it."""


def oil_rates(moves: int, **physics) -> tuple[np.ndarray, float]:
    """Arrive rates (4,) of ``moves`` moves North, South, East, West off the oil cell
    (the same draws for every setting) and the seconds they took."""
    sc = scenario()
    floor = make_floor(sc.floor)
    pf = WheeledFloor(floor, dataclasses.replace(sc.physics, **physics), n_robots=1)
    t0 = time.perf_counter()
    out = []
    for a in (NORTH, SOUTH, EAST, WEST):
        cells = np.full((moves, 1), OIL)
        end = pf.moves(pf.initial_state(cells), cells, np.full((moves, 1), a),
                       np.random.default_rng(a))["cells"][:, 0]
        out.append(np.mean(end == floor.neighbours[OIL, a]))
    return np.array(out), time.perf_counter() - t0


def part_b(moves: int) -> None:
    print(f"\n(b) {moves} moves per direction off the oil cell (the one class whose moves do "
          "not all arrive in (a)), the same draws, per MuJoCo integrator, timestep and "
          "friction cone: arrive rate (every other move stays), and the largest change "
          "against the finest step (implicitfast, 1.25 ms, pyramidal)\n")
    print("| integrator | timestep | cone | North | South | East | West | against 1.25 ms "
          "| seconds |")
    print("|---|---|---|---|---|---|---|---|---|")
    got, rows = {}, []
    for setting in [REFERENCE] + [x for x in SETTINGS if x != REFERENCE]:
        integ, dt, cone = setting
        got[setting], sec = oil_rates(moves, integrator=integ, timestep=dt, cone=cone)
        rows.append((setting, sec))
    for setting, sec in sorted(rows, key=lambda r: SETTINGS.index(r[0])):
        integ, dt, cone = setting
        r, d = got[setting], np.abs(got[setting] - got[REFERENCE]).max()
        print(f"| {integ} | {dt * 1000:g} ms | {cone} | " + " | ".join(f"{x:.3f}" for x in r)
              + f" | {d:.3f} | {sec:.0f} |", flush=True)
    se = math.sqrt(2 * 0.25 / moves)
    print(f"\nLargest change of an arrive rate (standard error of one difference at most "
          f"{se:.3f}):\n")
    print("| integrator | 5 ms against 10 ms | 2.5 ms against 5 ms | pyramidal against elliptic |")
    print("|---|---|---|---|")
    def change(integ, a, b):
        return f"{np.abs(got[(integ, *a)] - got[(integ, *b)]).max():.3f}"

    five, ten, fine = (0.005, "pyramidal"), (0.01, "pyramidal"), (0.0025, "pyramidal")
    for integ in ("implicitfast", "euler", "rk4"):
        cones = "" if integ != "implicitfast" else (
            f"{change(integ, five, (0.005, 'elliptic'))} at 5 ms, "
            f"{change(integ, (0.00125, 'pyramidal'), (0.00125, 'elliptic'))} at 1.25 ms")
        print(f"| {integ} | {change(integ, five, ten)} | {change(integ, fine, five)} "
              f"| {cones} |")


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
        out = run_scenario(sc, algorithm="batch")
        row = [out.batches[0]["error_fraction"]]
        for slip in (0.2, 0.0):
            nominal = dataclasses.replace(
                sc, floor=dataclasses.replace(sc.floor, slip=slip),
                loop=dataclasses.replace(sc.loop, backend="discrete"))
            row.append(infer_scenario(nominal, out.states).batches[0]["error_fraction"])
        rows.append(row)
        print(f"| {seed} | " + " | ".join(f"{x:.3f}" for x in row) + " |", flush=True)
    m = np.array(rows)
    print("| mean | " + " | ".join(f"{x:.3f} ± {1.96 * s / np.sqrt(len(m)):.3f}"
                                   for x, s in zip(m.mean(0), m.std(0, ddof=1), strict=True))
          + " |")


def part_e(moves: int) -> None:
    print(f"\n(e) the floor rising towards North ([floor] slope = [0, g]): {moves} moves per "
          "direction off the oil, the same draws; arrive rate, and the dry interior's "
          "North move's\n")
    print("| grade North | North | South | East | West | dry, North |")
    print("|---|---|---|---|---|---|")
    for grade in (0.0, 0.02, 0.05):
        sc = scenario({"slope": [0.0, grade]})
        floor = make_floor(sc.floor)
        pf = WheeledFloor(floor, sc.physics, n_robots=1)
        rates = []
        for cell in (OIL, 6):
            for a in ((NORTH, SOUTH, EAST, WEST) if cell == OIL else (NORTH,)):
                cells = np.full((moves, 1), cell)
                end = pf.moves(pf.initial_state(cells), cells, np.full((moves, 1), a),
                               np.random.default_rng(a))["cells"][:, 0]
                rates.append(np.mean(end == floor.neighbours[cell, a]))
        print(f"| {grade:g} | " + " | ".join(f"{x:.3f}" for x in rates) + " |", flush=True)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--samples", type=int, default=800)
    ap.add_argument("--oil-moves", type=int, default=2000)
    ap.add_argument("--seeds", type=int, default=5)
    ap.add_argument("--trajectories", type=int, default=300)
    ap.add_argument("--parts", default="abcde", help="which parts to run (default abcde)")
    args = ap.parse_args()
    t0 = time.perf_counter()
    if "a" in args.parts:
        part_a(args.samples)
        print()
        part_a(args.samples, "diffdrive")
    if "b" in args.parts:
        part_b(args.oil_moves)
    if "c" in args.parts:
        part_c(args.samples)
    if "d" in args.parts:
        part_d(args.seeds, args.trajectories)
    if "e" in args.parts:
        part_e(args.samples)
    print(f"\n{time.perf_counter() - t0:.0f} s in all")


if __name__ == "__main__":
    main()
