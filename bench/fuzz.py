"""Fuzz benchmark: random actions on every robot, and the run loop with random robots,
reporting every move the physics could not read as a cell, in this one process.

(a) sim.fuzz's random episodes (uniform, wall-seeking and robot-seeking policies) on each
    of its floors (slips 0, 0.2, 0.4, shelves and a hazard, one-cell corridors, friction
    patches, a slope, 1 m cells), --moves joint moves per robot kind spread evenly over
    them (the robots on wheels draw no slips: one open floor serves them); per kind the
    aborts (moves raised or reset after a numerical failure) and their rate, moves read
    off their slots (the contract: 0), robot moves that ended off a centre or outside
    their slots, collisions, the outcome shares of moves, and joint moves per second;
(b) Algorithm 4 on a 6x6 floor at slip 0.2 (and an oil cell, where the wheels slip) on
    physics, robot2 nearly random (goal policy, temperature 5) and robot1 taking
    uniformly random actions, --batches batches of --trajectories x --length per robot
    kind: the batches completed and the run's physics records (summary.json's
    ``physics``); the calibration uses --calibration-samples moves per class and action.

    python bench/fuzz.py [--moves 20000] [--fuzz-batch 24] [--robots gantry,wheeled,diffdrive]
                         [--batches 30] [--trajectories 10] [--length 10]
                         [--calibration-samples 200] [--threads 2] [--seed 0]
                         [--skip-fuzz] [--skip-loop]
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time

os.environ.setdefault("MUJOCO_GL", "disable")

import mujoco  # noqa: E402
import numpy as np  # noqa: E402

from proactive.config import scenario_from_dict  # noqa: E402
from proactive.planner.loops import run_loop  # noqa: E402
from proactive.planner.multi import MultiSteps  # noqa: E402
from proactive.runs.assemble import multi_world  # noqa: E402
from proactive.runs.report import summary_of  # noqa: E402
from proactive.sim.fuzz import FuzzReport, fuzz, fuzz_floors  # noqa: E402
from proactive.sim.grid import N_ACTIONS  # noqa: E402
from proactive.sim.physics import PhysicsParams  # noqa: E402
from proactive.sim.wheeled import physics_floor  # noqa: E402

ROBOTS = ("gantry", "wheeled", "diffdrive")
MOVE_TIME = {"gantry": 1.0, "wheeled": 2.0, "diffdrive": 3.0}
"""The least move time of each robot on 0.5 m cells."""
ON_WHEELS_SKIP = ("open, slip 0", "open, slip 0.4")
"""Floors that differ from "open, slip 0.2" only in the slip the robots on wheels ignore."""


class RandomRobot1(MultiSteps):
    """Algorithm 4's batches with robot1 taking uniformly random actions instead of a
    plan (everything else, inference and records included, as the loop does)."""

    def plan(self, b: int):
        pi1 = np.full((self.world.R.shape[0], N_ACTIONS), 1.0 / N_ACTIONS)
        info = {"planner": "random", "iterations": 0, "seconds": 0.0}
        return [(pi1, self.loop.trajectories)], {"planning": info, "explored": True}


def fuzz_row(robot: str, moves: int, threads: int, seed: int, batch: int) -> str:
    """(a) for one robot kind: a table row."""
    params = PhysicsParams(threads=threads, robot=robot, move_time=MOVE_TIME[robot])
    floors = {k: v for k, v in fuzz_floors().items()
              if robot == "gantry" or k not in ON_WHEELS_SKIP}
    rng = np.random.default_rng(seed)
    total, t0 = FuzzReport(), time.perf_counter()
    for floor in floors.values():
        total = total + fuzz(physics_floor(floor, params, n_robots=2),
                             -(-moves // len(floors)), rng, trajectories=batch)
    seconds = time.perf_counter() - t0
    r, n = total, total.joint_moves
    share = r.outcomes / max(1, r.outcomes.sum())
    return (f"| {robot} | {len(floors)} | {n} | {r.aborts} | {r.aborts / max(1, n):.2e} | "
            f"{r.raised} | {r.faults} | {r.off_slot} | {r.off_centre} | {r.folded} | "
            f"{r.collisions} | " + " / ".join(f"{p:.3f}" for p in share)
            + f" | {n / seconds:,.0f} |")


def loop_row(robot: str, args, cache: str) -> str:
    """(b) for one robot kind: a table row."""
    sc = scenario_from_dict({
        "name": f"fuzz-loop-{robot}", "seed": args.seed,
        "floor": {"rows": 6, "cols": 6, "slip": 0.2, "cell_size": 0.5,
                  "patches": [{"cells": [14], "friction": 0.05, "label": "oil"}]},
        "robot2": {"policy": "goal", "goal": 5, "temperature": 5.0, "start": "uniform"},
        "robot1": {"start": "uniform", "goal": 30, "planner": "vi"},
        "inference": {"kernels": [0, 5, 14, 21, 30, 35], "sigma": 2.0, "mobile_kernel": True,
                      "temperature": 0.5},
        "loop": {"algorithm": "multi", "batches": args.batches,
                 "trajectories": args.trajectories, "length": args.length,
                 "backend": "physics"},
        "physics": {"robot": robot, "move_time": MOVE_TIME[robot], "threads": args.threads,
                    "calibration_samples": args.calibration_samples, "cache": cache}})
    t0 = time.perf_counter()
    steps = RandomRobot1(multi_world(sc), sc.robot1, sc.inference, sc.loop, seed=sc.seed)
    calibrated = time.perf_counter() - t0
    out = run_loop(steps, sc.loop.batches, None, {}, t0)
    s = summary_of(sc, out)
    rec = s["physics"]
    return (f"| {robot} | {len(s['batches'])} / {args.batches} | {calibrated:.1f} | "
            f"{time.perf_counter() - t0 - calibrated:.1f} | {rec['moves']} | {rec['faults']} | "
            f"{rec['off_centre']} | {rec['folded']} | {s['collision_rate']:.2f} | "
            f"{s['final_l1']:.2f} |")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--moves", type=int, default=20_000, help="(a) joint moves per robot kind")
    ap.add_argument("--fuzz-batch", type=int, default=24,
                    help="(a) trajectories of 12 steps rolled out at once")
    ap.add_argument("--robots", default=",".join(ROBOTS))
    ap.add_argument("--batches", type=int, default=30)
    ap.add_argument("--trajectories", type=int, default=10)
    ap.add_argument("--length", type=int, default=10)
    ap.add_argument("--calibration-samples", type=int, default=200)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--skip-fuzz", action="store_true", help="leave out (a)")
    ap.add_argument("--skip-loop", action="store_true", help="leave out (b)")
    args = ap.parse_args(argv)
    robots = [r.strip() for r in args.robots.split(",") if r.strip()]
    bad = [r for r in robots if r not in ROBOTS]
    if bad:
        ap.error(f"unknown robot(s) {bad}: choose from {', '.join(ROBOTS)}")
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    print(f"MuJoCo {mujoco.__version__}, {os.cpu_count()} CPUs, load average {load:.1f}, "
          f"physics threads {args.threads}, seed {args.seed}\n")
    if not args.skip_fuzz:
        print(f"### (a) random joint moves, at least {args.moves} per robot kind\n")
        print("| robot | floors | joint moves | aborts | abort rate | raised | reset (faults) | "
              "off slot | robot moves off centre | folded onto a slot | collisions | "
              "outcomes intended / left / right / stay | joint moves/s |")
        print("|---|---|---|---|---|---|---|---|---|---|---|---|---|")
        for robot in robots:
            print(fuzz_row(robot, args.moves, args.threads, args.seed, args.fuzz_batch),
                  flush=True)
        print()
    if args.skip_loop:
        return 0
    print(f"### (b) Algorithm 4 on physics, 6x6 floor, slip 0.2, an oil cell; robot2 goal "
          f"policy at temperature 5, robot1 uniformly random; {args.batches} batches x "
          f"{args.trajectories} trajectories x {args.length} steps, calibration "
          f"{args.calibration_samples} moves per class and action\n")
    print("| robot | batches completed | calibration s | loop s | robot moves | reset (faults) "
          "| off centre | folded | collision rate | final L1 |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    with tempfile.TemporaryDirectory() as cache:
        for robot in robots:
            print(loop_row(robot, args, cache), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
