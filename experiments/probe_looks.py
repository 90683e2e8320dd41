"""Do voi's probes stand next to robot2?  Per generated floor, the explored batches, the
probe trajectories among them, the share of those in which robot1 stood next to robot2
(a look: where robot2's reaction shows), the same share for the exploit trajectories, the
share of probes by the plan that only goes and looks, and the steps next to robot2 in the
data after batch 5 and at the end.

    python experiments/probe_looks.py --seeds experiments/dev-subset.json [--group trapped]
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import tomllib
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

from proactive.config import apply_overrides, scenario_from_dict
from proactive.generate import generate_floor


def _looked(world, states: np.ndarray) -> np.ndarray:
    """(D,) bool: whether robot1 stood next to robot2 (one move apart) in each trajectory,
    states (D, L+1, 2) the robots' cells."""
    r, c = world.floor.grid.to_rc(states)
    apart = np.abs(r[..., 0] - r[..., 1]) + np.abs(c[..., 0] - c[..., 1])
    return (apart == 1).any(axis=1)


def trace(seed: int, overrides: tuple[str, ...] = ()) -> dict:
    """One voi run of generated floor ``seed``, counting its probes' looks."""
    import proactive.planner.multi as multi
    from proactive.planner.loops import run_loop
    from proactive.runs.assemble import multi_steps

    g = generate_floor(seed)
    sc = scenario_from_dict(apply_overrides(tomllib.loads(g.toml), list(overrides)),
                            f"<generated {seed}>")
    sc = dataclasses.replace(sc, loop=dataclasses.replace(sc.loop, active=True))
    options: list[tuple[int, int]] = []
    voi = multi.value_of_information

    def spy(*a, **k):
        d = voi(*a, **k)
        options.append(d.option)
        return d

    steps = multi_steps(sc)
    roll = steps.roll
    out = {"seed": seed, "family": g.family, "reaction": g.reaction, "probes": 0,
           "probes_looked": 0, "look_plan": 0, "exploit": 0, "exploit_looked": 0}

    def counted(b, plan):
        r = roll(b, plan)
        looked = _looked(steps.world, r.states)
        m = options[-1][1] if plan[1]["explored"] else 0
        D = len(looked)
        out["probes"] += m
        out["probes_looked"] += int(looked[D - m:].sum())
        out["look_plan"] += m if options[-1][0] == 1 else 0
        out["exploit"] += D - m
        out["exploit_looked"] += int(looked[:D - m].sum())
        return r

    steps.roll = counted
    multi.value_of_information = spy
    try:
        res = run_loop(steps, sc.loop.batches)
    finally:
        multi.value_of_information = voi
    b = res.batches
    out["explored"] = sum(bool(x.get("explored")) for x in b)
    out["regret%"] = 100 * sum(x["regret"] for x in b) / (len(b) * b[0]["oracle_value"])
    return out


def main(argv=None) -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--seeds", default="experiments/dev-subset.json")
    ap.add_argument("--group", default=None, help="one group of the seeds file")
    ap.add_argument("--set", action="append", default=[])
    ap.add_argument("--workers", type=int, default=2)
    a = ap.parse_args(argv)
    if a.seeds.endswith(".json"):
        groups = json.loads(Path(a.seeds).read_text())
        seeds = sorted({s for k, v in groups.items() if a.group in (None, k) for s in v})
    else:
        lo, hi = (int(x) for x in a.seeds.split(":"))
        seeds = list(range(lo, hi))
    with ProcessPoolExecutor(a.workers) as ex:
        rows = list(ex.map(trace, seeds, [tuple(a.set)] * len(seeds)))
    for r in rows:
        print(f"{r['seed']:6d} {r['family']:10s} {r['reaction']:10s} explored {r['explored']:2d} "
              f"probes {r['probes']:3d} looked {r['probes_looked']:3d} (look plan "
              f"{r['look_plan']:3d}) exploit looked {r['exploit_looked']:3d}/{r['exploit']:3d} "
              f"regret {r['regret%']:.2f}%")
    p, pl = sum(r["probes"] for r in rows), sum(r["probes_looked"] for r in rows)
    e, el = sum(r["exploit"] for r in rows), sum(r["exploit_looked"] for r in rows)
    print(f"probes that stood next to robot2: {pl}/{p} ({100 * pl / max(p, 1):.0f}%); "
          f"by the look plan {sum(r['look_plan'] for r in rows)}; exploit trajectories "
          f"{el}/{e} ({100 * el / max(e, 1):.0f}%)")


if __name__ == "__main__":
    main()
