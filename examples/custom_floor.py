"""A factory floor built in code: two aisles between shelves, robot1 delivering from the
south-east corner to the north-west one while robot2 patrols towards the north-east.

    python examples/custom_floor.py --out runs/custom-floor [--batches 10] [--physics]

The scenario is validated when it is constructed (a cell off the floor, a goal on a shelf,
a negative count: proactive.ScenarioError with a one-line message), then run end to end;
the run folder holds summary.json, metrics.csv, the arrays and the plots.
"""

from __future__ import annotations

import argparse

import proactive


def factory_floor(batches: int, trajectories: int, physics: bool) -> proactive.Scenario:
    """A 6 x 6 floor, shelves in columns 2 and 3 of rows 1-4, one hazard (a charging pit)."""
    shelves = [r * 6 + c for r in range(1, 5) for c in (2, 3)]
    return proactive.Scenario(
        name="custom-floor",
        seed=7,
        floor=proactive.Floor(rows=6, cols=6, shelves=shelves, obstacles=[30], slip=0.1),
        robot2=proactive.Robot2(policy="repulsive", goal=5, start=0, temperature=1.0),
        robot1=proactive.Robot1(start=35, goal=0, planner="vi"),
        inference=proactive.Inference(kernels=[0, 5, 14, 21, 30, 35], sigma=2.0,
                                      mobile_kernel=True, temperature=0.5, nu_min=0.4,
                                      known_threshold=0.8),
        loop=proactive.Loop(algorithm="multi", batches=batches, trajectories=trajectories,
                            length=12, backend="physics" if physics else "discrete"),
    )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", default="runs/custom-floor")
    ap.add_argument("--batches", type=int, default=10)
    ap.add_argument("--trajectories", type=int, default=10)
    ap.add_argument("--physics", action="store_true", help="both robots as MuJoCo bodies")
    args = ap.parse_args()
    try:
        sc = factory_floor(args.batches, args.trajectories, args.physics)
        run = proactive.run(sc, out=args.out, force=True)
    except proactive.ScenarioError as err:
        raise SystemExit(f"custom_floor: {err}") from None
    s = run.summary
    print(f"{sc.name}: {len(s['batches'])} batches, final error fraction "
          f"{s['final_error_fraction']:.3f}, robot1 reached its goal in "
          f"{s['goal_reach_rate']:.0%} of trajectories, collided in {s['collision_rate']:.0%}")
    print(f"run folder: {run.path} (plots in {run.plots})")


if __name__ == "__main__":
    main()
