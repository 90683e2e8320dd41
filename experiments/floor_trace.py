"""One generated floor's run, batch by batch: what voi decided and what it cost, how often
robot1 stood next to robot2 and robot2 left its cell then, and the mixture's weights.

    python experiments/floor_trace.py SEED [--arm voi|passive] [--set key=value ...]
"""

from __future__ import annotations

import argparse
import dataclasses
import tomllib

import numpy as np

from proactive.config import apply_overrides, scenario_from_dict
from proactive.generate import generate_floor
from proactive.planner.loops import run_loop
from proactive.planner.multi import plan
from proactive.runs.assemble import multi_steps


def draw(sc, marks: dict[int, str]) -> str:
    R, C = sc.floor.rows, sc.floor.cols
    g = np.full(R * C, ".")
    g[list(sc.floor.shelves)] = "#"
    for c, m in marks.items():
        g[c] = m
    return "\n".join("".join(g[r * C:(r + 1) * C]) for r in range(R))


def path(world, pi1, pi2, s1, s2, steps):
    """The most likely joint path under pi1 and pi2 (argmax of each step's outcome)."""
    n = world.floor.n
    out = [(s1, s2)]
    P = world.joint.slot_model(pi2)
    from proactive.planner.em import policy_transitions
    Ppi = policy_transitions(P, pi1)
    s = s1 * n + s2
    for _ in range(steps):
        row = Ppi.getrow(s).toarray()[0]
        s = int(np.argmax(row))
        if s >= n * n:
            out.append(("X", "X"))
            break
        out.append((s // n, s % n))
    return out


def next_to(states: np.ndarray, cols: int, per_batch: int) -> tuple[list[int], list[int]]:
    """Per batch: the steps robot1 stood next to robot2 (a cell apart, 4-neighbours) and,
    of them, those robot2 left its cell in; states (B*D, T+1, 2) (robot1, robot2) cells."""
    r, c = np.divmod(states, cols)
    near = (np.abs(r[..., 0] - r[..., 1]) + np.abs(c[..., 0] - c[..., 1]) == 1)[:, :-1]
    left = near & (states[:, 1:, 1] != states[:, :-1, 1])
    split = np.arange(per_batch, len(states), per_batch)
    return ([int(x.sum()) for x in np.split(near, split)],
            [int(x.sum()) for x in np.split(left, split)])


def main(argv=None) -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("seed", type=int)
    ap.add_argument("--arm", default="voi")
    ap.add_argument("--set", action="append", default=[])
    a = ap.parse_args(argv)
    g = generate_floor(a.seed)
    raw = apply_overrides(tomllib.loads(g.toml), a.set)
    sc = scenario_from_dict(raw, "<trace>")
    sc = dataclasses.replace(sc, loop=dataclasses.replace(sc.loop, active=a.arm != "passive"))
    print(g.toml.splitlines()[0])
    print(draw(sc, {g.chokepoint: "X", g.side: "y", sc.robot1.start: "S", sc.robot1.goal: "G"}))
    print("robot2 mobile_theta", sc.robot2.mobile_theta, "T2", sc.robot2.temperature,
          "sigma2", sc.robot2.mobile_sigma, "slip", sc.floor.slip)
    steps = multi_steps(sc)
    w = steps.world
    orc = steps.oracle
    print("oracle value", round(orc.value, 4), "oracle path",
          path(w, orc.pi, w.pi2, sc.robot1.start, sc.robot2.start, sc.loop.length))
    out = run_loop(steps, sc.loop.batches)
    near, moved = next_to(out.states, sc.floor.cols, sc.loop.trajectories)
    for r, k, m in zip(out.batches, near, moved, strict=True):
        wts = r.get("reaction_weights")
        print(f"b{r['batch']:2d} regret {r['regret']:.3f} goal {r['goal_probability']:.2f} "
              f"explored {r['explored']!s:5s} probes {r.get('probes')} evpi "
              f"{(r.get('evpi') or 0):.4f} next {k:2d} left {m:2d} "
              f"w {np.round(wts, 2) if wts else ''}")
    pi1 = plan(w, steps.pi2_hat, sc.robot1)[0]
    print("final exploit path", path(w, pi1, w.pi2, sc.robot1.start, sc.robot2.start,
                                     sc.loop.length))


if __name__ == "__main__":
    main()
