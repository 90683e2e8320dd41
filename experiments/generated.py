"""Passive against active on generated floors (proactive.generate), one trial a floor.

    python experiments/generated.py --seeds 0:60 --out runs/gen-dev.json [--set key=value ...]
        [--tag NAME]

Each floor's runs are cached in the output file by (seed, arm, settings), so a rerun adds
only what is missing; the summary is printed at the end (experiments/floor_stats.py).
``--tag NAME`` files the runs as if NAME were one more setting, for a variant of the code
itself (experiments/patch_trials.sh): the other scripts then select it as ``--set NAME``.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

from proactive.config import apply_overrides, scenario_from_dict
from proactive.generate import generate_floor
from proactive.runs.assemble import run_scenario


def run_floor(seed: int, arm: str, overrides: tuple[str, ...]) -> dict:
    import dataclasses
    import tomllib

    g = generate_floor(seed)
    raw = apply_overrides(tomllib.loads(g.toml), list(overrides))
    sc = scenario_from_dict(raw, f"<generated {seed}>")
    sc = dataclasses.replace(sc, loop=dataclasses.replace(sc.loop, active=arm != "passive"))
    t0 = time.perf_counter()
    out = run_scenario(sc, None)
    b = out.batches
    return {"seed": seed, "arm": arm, "family": g.family, "reaction": g.reaction,
            "strength": g.strength, "n": sc.floor.n, "seconds": time.perf_counter() - t0,
            "regret": [x["regret"] for x in b], "oracle": b[0]["oracle_value"],
            "goal": [x["goal_probability"] for x in b],
            "explored": [bool(x.get("explored")) for x in b]}


def key(seed: int, arm: str, overrides) -> str:
    return f"{seed}|{arm}|{' '.join(overrides)}"


def named(tag: str, overrides: tuple[str, ...]) -> tuple[str, ...]:
    return (tag, *overrides) if tag else overrides


def main(argv=None) -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--seeds", default="0:60")
    ap.add_argument("--arms", default="passive,voi")
    ap.add_argument("--set", action="append", default=[])
    ap.add_argument("--passive-set", action="append", default=None,
                    help="overrides of the passive arm (default: --set)")
    ap.add_argument("--tag", default="", help="a name filed first among the settings")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--out", default="runs/generated.json")
    a = ap.parse_args(argv)
    if ":" in a.seeds:
        lo, hi = (int(x) for x in a.seeds.split(":"))
        seeds = list(range(lo, hi))
    elif a.seeds.endswith(".json"):  # {"name": [seeds], ...}
        seeds = sorted({s for v in json.loads(Path(a.seeds).read_text()).values() for s in v})
    else:
        seeds = [int(x) for x in a.seeds.split(",")]
    out = Path(a.out)
    done = json.loads(out.read_text()) if out.exists() else {}
    tasks = []
    for arm in a.arms.split(","):
        sets = tuple(a.set if arm != "passive" or a.passive_set is None else a.passive_set)
        tasks += [(s, arm, sets) for s in seeds if key(s, arm, named(a.tag, sets)) not in done]
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    t0 = time.time()
    with ProcessPoolExecutor(a.workers) as ex:
        futs = {ex.submit(run_floor, *t): t for t in tasks}
        for i, f in enumerate(futs, 1):
            try:
                s, arm, sets = futs[f]
                done[key(s, arm, named(a.tag, sets))] = f.result()
            except Exception as err:  # noqa: BLE001 -- one floor's failure is a result too
                print(f"floor {futs[f]}: {type(err).__name__}: {err}", file=sys.stderr)
            if i % 10 == 0 or i == len(tasks):
                out.parent.mkdir(parents=True, exist_ok=True)
                out.write_text(json.dumps(done))
                print(f"{i}/{len(tasks)} {time.time() - t0:.0f}s", file=sys.stderr)
    out.write_text(json.dumps(done))


if __name__ == "__main__":
    main()
