"""Physics benchmark: the MuJoCo backend's grid moves per second against a bare
``mujoco.mj_step`` loop on the same composed two-robot floor, physics threads 1 vs 2,
and one trial of a two-robot scenario (ch4-multi) end to end on physics, all in this
one process.

(a) the ceiling: one MjData, ``mujoco.mj_step(m, d, nstep)`` with nstep the physics steps
    of one grid move (Timeline.total), both robots driven to a neighbouring cell and back
    (position targets only: no path, no shoves, no checks); also the same steps one
    ``mj_step`` call each from Python;
(b) the backend on one simulation: ``PhysicsFloor.step`` (what sim.pettingzoo_env runs)
    and ``rollout_joint`` with one trajectory, both threads=1, as a share of (a);
(c) ``rollout_joint`` on a batch of trajectories, and the step loop, with
    ``physics.threads`` 1 and 2;
(d) one trial of --scenario with ``loop.backend = "physics"`` (calibration timed on its
    own, into a fresh cache folder), next to the same trial on the discrete backend;
    skipped, with the reason, when the physics backend is not available;
(e) the wheeled robot (``physics.robot = "wheeled"``, 2 s moves) and the differential
    drive (``"diffdrive"``, 3 s moves) on the same floor: ``rollout_joint`` on --batch
    trajectories with threads 1 and 2, side by side with the gantry's (c), and (unless
    --skip-scenario) the calibration of --scenario's floor and one trial of it on the
    wheeled robot.

Moves are counted where physics ran: a collision ends a trajectory (rollout_joint stops
simulating it) and the step loop resets after one.  Best of --repeats timings.

    python bench/physics.py [--size 5] [--moves 600] [--batch 64] [--length 10]
                            [--repeats 3] [--scenario scenarios/ch4-multi.toml]
                            [--skip-scenario] [--set section.key=value ...]
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import sys
import tempfile
import time
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "disable")

ROOT = Path(__file__).resolve().parents[1]

import mujoco  # noqa: E402
import numpy as np  # noqa: E402

from proactive.sim.grid import Grid  # noqa: E402
from proactive.sim.motion import Floor  # noqa: E402
from proactive.sim.physics import PhysicsFloor, PhysicsParams  # noqa: E402


def best(fn, repeats: int) -> tuple[float, object]:
    """(best wall seconds, last result) of fn() over repeats runs."""
    times, out = [], None
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return min(times), out


def bare(pf: PhysicsFloor, moves: int, per_call: bool) -> int:
    """The ceiling: moves x Timeline.total physics steps on one MjData, both robots
    stepping to a neighbouring cell and back (position targets)."""
    m, nstep = pf.model, pf.timeline.total
    d = mujoco.MjData(m)
    n = pf.floor.grid.cols
    cells = np.array([n + 1, pf.floor.n - n - 2])  # interior cells, room to step east
    mujoco.mj_setState(m, d, pf.initial_state(cells), mujoco.mjtState.mjSTATE_FULLPHYSICS)
    away = pf.grid.to_xy(cells + 1) - pf.home
    back = pf.grid.to_xy(cells) - pf.home
    ax, ay = pf._act["x"], pf._act["y"]
    for k in range(moves):
        ref = away if k % 2 == 0 else back
        d.ctrl[ax], d.ctrl[ay] = ref[:, 0], ref[:, 1]
        if per_call:
            for _ in range(nstep):
                mujoco.mj_step(m, d)
        else:
            mujoco.mj_step(m, d, nstep)
    return moves


def step_loop(pf: PhysicsFloor, moves: int, seed: int = 0) -> int:
    """moves PhysicsFloor.step calls with uniform random actions; a reset after a
    collision (a collided floor would not simulate)."""
    rng = np.random.default_rng(seed)
    free = np.flatnonzero(pf.floor.free)
    pf.rng = np.random.default_rng(seed)
    pf.reset(rng.choice(free, 2, replace=False))
    for _ in range(moves):
        if pf.step(rng.integers(0, 5, 2)).collided:
            pf.reset(rng.choice(free, 2, replace=False))
    return moves


def joint(pf: PhysicsFloor, batch: int, length: int, seed: int = 0, lanes: bool = False
          ) -> int:
    """rollout_joint of batch trajectories; returns the moves simulated (a trajectory
    stops at its collision).  Uniform random policies from random distinct free cells; with
    lanes, robot1 starts in the west column and robot2 in the east one and both take
    Stay / North / South only (so a lone trajectory does not end at a collision: with every
    trajectory collided, rollout_joint fails on an empty batch)."""
    n, cols = pf.floor.n, pf.floor.grid.cols
    rng = np.random.default_rng(seed)
    pi = np.full(5, 0.2) if not lanes else np.array([1, 1, 1, 0, 0]) / 3
    pi1 = np.tile(pi, (n * n + 1, 1))
    pi2 = np.tile(pi, (n * n, 1))
    free = np.flatnonzero(pf.floor.free)
    if lanes:
        rows = rng.integers(0, pf.floor.grid.rows, (batch, 2))
        starts = np.stack([rows[:, 0] * cols, rows[:, 1] * cols + cols - 1], axis=1)
    else:
        starts = np.array([rng.choice(free, 2, replace=False) for _ in range(batch)])
    out = pf.rollout_joint(pi1, pi2, starts, length, rng)
    hit = out.collision_step
    return int(np.where(hit < 0, length, hit + 1).sum())


def scenario_rows(args) -> list[str]:
    """(d): one trial on physics (and on the discrete backend) of args.scenario."""
    from proactive.config import load_scenario
    from proactive.runs.assemble import run_scenario
    from proactive.sim.motion import make_floor

    rows = []
    try:
        sc = load_scenario(args.scenario, ['loop.backend="physics"', *args.overrides])
    except Exception as err:  # noqa: BLE001 - a bench reports and moves on
        return [f"(d) skipped: {type(err).__name__}: {' '.join(str(err).split())}"]
    disc = dataclasses.replace(sc, loop=dataclasses.replace(sc.loop, backend="discrete"))
    with tempfile.TemporaryDirectory() as tmp:
        phys = dataclasses.replace(sc, physics=dataclasses.replace(sc.physics, cache=tmp))
        try:
            from proactive.sim.calibration import calibrate

            t0 = time.perf_counter()
            calibrate(make_floor(sc.floor), phys.physics)
            cal = time.perf_counter() - t0
            t0 = time.perf_counter()
            out = run_scenario(phys)
            total = time.perf_counter() - t0
        except Exception as err:  # noqa: BLE001
            return [f"(d) skipped: the physics backend is not available: "
                    f"{type(err).__name__}: {' '.join(str(err).split())}"]
    t0 = time.perf_counter()
    ref = run_scenario(disc)
    total_d = time.perf_counter() - t0
    L = sc.loop
    moves = L.batches * L.trajectories * L.length
    rows.append(f"### (d) {sc.name}: one trial, {L.batches} batches x {L.trajectories} "
                f"trajectories x {L.length} steps (<= {moves} joint moves), planner "
                f"{sc.robot1.planner if sc.robot1 else '-'}, active {L.active}, physics "
                f"threads {sc.physics.threads or os.cpu_count()}\n")
    rows.append("| backend | calibration s (fresh cache) | trial s (cached calibration) | "
                "planning s | rollout s | inference s | rollout moves/s (at most) |")
    rows.append("|---|---|---|---|---|---|---|")
    for name, o, tot, c in (("physics", out, total, f"{cal:.2f}"),
                            ("discrete", ref, total_d, "—")):
        t = o.timings
        roll = t.get("rollout", float("nan"))
        rows.append(f"| {name} | {c} | {tot:.2f} | {t.get('planning', float('nan')):.2f} | "
                    f"{roll:.2f} | {t.get('inference', float('nan')):.2f} | "
                    f"{moves / roll if roll else float('nan'):,.0f} |")
    return rows


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--size", type=int, default=5, help="floor of size x size cells")
    ap.add_argument("--slip", type=float, default=0.2)
    ap.add_argument("--moves", type=int, default=600, help="moves of (a) and the step loop")
    ap.add_argument("--batch", type=int, default=64, help="trajectories of (c)'s rollout_joint")
    ap.add_argument("--length", type=int, default=10, help="steps per trajectory")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--scenario", default=str(ROOT / "scenarios" / "ch4-multi.toml"))
    ap.add_argument("--skip-scenario", action="store_true", help="leave out (d)")
    ap.add_argument("--set", dest="overrides", action="append", default=[],
                    help="override a key of --scenario (d)")
    args = ap.parse_args(argv)

    floor = Floor(Grid(args.size, args.size, 0.5), slip=args.slip)
    pfs = {t: PhysicsFloor(floor, PhysicsParams(threads=t), seed=0) for t in (1, 2)}
    pf = pfs[1]
    tl = pf.timeline
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    print(f"### {args.size}x{args.size} floor, two robots, slip {args.slip}: "
          f"{tl.total} physics steps of {tl.timestep * 1e3:g} ms per grid move "
          f"(nq {pf.model.nq}, nu {pf.model.nu}); MuJoCo {mujoco.__version__}, "
          f"{os.cpu_count()} CPUs, load average {load:.1f}; best of {args.repeats}\n")
    R = args.repeats

    rows = []  # (what, threads, moves, seconds)
    s, k = best(lambda: bare(pf, args.moves, per_call=False), R)
    rows.append(("(a) bare `mj_step(m, d, nstep)`, one MjData", 1, k, s))
    ceiling = k / s
    s, k = best(lambda: bare(pf, args.moves // 4, per_call=True), R)
    rows.append(("(a) bare `mj_step(m, d)` per step from Python", 1, k, s))
    for t in (1, 2):
        s, k = best(lambda t=t: step_loop(pfs[t], args.moves), R)
        rows.append(("(b) `PhysicsFloor.step` loop, one simulation", t, k, s))
    traj = max(1, args.moves // args.length)  # one at a time: the same moves as the loop
    s, k = best(lambda: sum(joint(pf, 1, args.length, seed=i, lanes=True)
                            for i in range(traj)), R)
    rows.append((f"(b) `rollout_joint`, 1 trajectory x {args.length} steps, {traj} times",
                 1, k, s))
    for t in (1, 2):
        s, k = best(lambda t=t: joint(pfs[t], args.batch, args.length), R)
        rows.append((f"(c) `rollout_joint`, {args.batch} trajectories x {args.length} steps",
                     t, k, s))

    print("| run | threads | moves | s | moves/s | physics steps/s | share of (a) |")
    print("|---|---|---|---|---|---|---|")
    for what, t, k, s in rows:
        rate = k / s
        print(f"| {what} | {t} | {k} | {s:.3f} | {rate:,.0f} | {rate * tl.total:,.0f} | "
              f"{rate / ceiling:.0%} |")
    step1 = next(k / s for w, t, k, s in rows if w.startswith("(b) `PhysicsFloor") and t == 1)
    b1, b2 = (k / s for w, t, k, s in rows if w.startswith("(c)"))
    print(f"\n(b) step loop: {step1 / ceiling:.0%} of the bare ceiling "
          f"(target >= 50%): {'met' if step1 >= 0.5 * ceiling else 'NOT met'}; "
          f"(c) threads 2 / 1 on {args.batch} trajectories: {b2 / b1:.2f}x\n", flush=True)

    if not args.skip_scenario:
        for line in scenario_rows(args):
            print(line, flush=True)
    for line in wheeled_rows(args, floor, {t: k / s for w, t, k, s in rows
                                           if w.startswith("(c)")}):
        print(line, flush=True)
    return 0


def wheeled_rows(args, floor: Floor, gantry: dict[int, float]) -> list[str]:
    """(e): the wheeled robot's (and the differential drive's) joint moves per second next
    to the gantry's, and (unless --skip-scenario) --scenario's calibration and one trial on
    the wheeled robot."""
    from proactive.config import Physics
    from proactive.sim.wheeled import WheeledFloor

    rows = ["", "| (e) wheeled robot | threads | moves | s | moves/s | gantry's (c) moves/s |",
            "|---|---|---|---|---|---|"]
    from proactive.sim.diffdrive import DiffDriveFloor

    for kind, t in (("wheeled", 1), ("wheeled", 2), ("diffdrive", 1), ("diffdrive", 2)):
        make = WheeledFloor if kind == "wheeled" else DiffDriveFloor
        wf = make(floor, Physics(robot=kind, move_time=2.0 if kind == "wheeled" else 3.0,
                                 threads=t))
        s, k = best(lambda wf=wf: joint(wf, args.batch, args.length), args.repeats)
        label = "" if kind == "wheeled" else " (diffdrive, 3 s moves)"
        rows.append(f"| `rollout_joint`, {args.batch} trajectories x {args.length} steps"
                    f"{label} | {t} | {k} | {s:.3f} | {k / s:,.0f} | {gantry[t]:,.0f} |")
    if args.skip_scenario:
        return rows
    over = ['physics.robot="wheeled"', "physics.move_time=2.0", *args.overrides]
    args = argparse.Namespace(**{**vars(args), "overrides": over})
    return rows + [""] + [r.replace("(d)", "(e)") for r in scenario_rows(args)]


if __name__ == "__main__":
    sys.exit(main())
