"""How far the physics-calibrated motion model sits from Table 2.1 under the installed
MuJoCo: ch2's floor without hazards, slip 0.2, 800 moves per cell class and action.

Run it under two MuJoCo versions (e.g. a venv with mujoco 3.17 and one with 4.1) and
compare: ``python experiments/calibration_drift.py --save T_<version>.npy``, then
``--against T_other.npy``.
"""

from __future__ import annotations

import argparse
import time

import mujoco
import numpy as np

import proactive
from proactive.sim.calibration import calibrate
from proactive.sim.motion import make_floor


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--samples", type=int, default=800)
    ap.add_argument("--save", default=None, help="write the calibrated T (.npy)")
    ap.add_argument("--against", default=None, help="a T (.npy) from another version")
    args = ap.parse_args()
    sc = proactive.load_scenario("ch2", overrides={
        "physics.calibration_samples": args.samples, "physics.cache": "",
        "floor.obstacles": []})
    floor = make_floor(sc.floor)
    t0 = time.perf_counter()
    T, counts = calibrate(floor, sc.physics)
    seconds = time.perf_counter() - t0
    nominal = floor.dense()
    dev = np.abs(T - nominal)
    print(f"mujoco {mujoco.__version__}: {int(counts.sum())} moves in {seconds:.1f} s; "
          f"|T - Table 2.1| max {dev.max():.4f}, mean over nominal outcomes "
          f"{dev[nominal > 0].mean():.4f}, mass off the nominal outcomes "
          f"{T[nominal == 0].sum():.4f}")
    if args.save:
        np.save(args.save, T)
    if args.against:
        other = np.load(args.against)
        print(f"|T - {args.against}| max {np.abs(T - other).max():.4f}")


if __name__ == "__main__":
    main()
