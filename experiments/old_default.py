"""The generated floors run by another checkout of the project, version 0.2.0 (git tag
v0.2.0: a Gaussian prior of robot2's reaction), for the regret-against-strength plot of
experiments/strength.py.

    python experiments/old_default.py --seeds 100000:100240 --folder runs/floors-old
        (writes the floors as that checkout can read them: robot2's reaction as policy
        "repulsive" or "attracted", robot1.planner = "vi", inference.mobile_kernel = true)
    OLD/.venv/bin/python experiments/old_default.py --run runs/floors-old --out runs/old.json
        (run from the old checkout OLD: passive and voi on each floor, one trial a floor)
"""

from __future__ import annotations

import argparse
import json
import sys
import time
import tomllib
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path


def write_floors(seeds: range, folder: Path) -> None:
    from proactive.generate import _toml, generate_floor

    folder.mkdir(parents=True, exist_ok=True)
    for s in seeds:
        g = generate_floor(s)
        doc = tomllib.loads(g.toml)
        r2 = doc["robot2"]
        r2["policy"] = "attracted" if any(t > 0 for t in r2["mobile_theta"]) else "repulsive"
        doc["robot1"]["planner"] = "vi"
        doc["inference"]["mobile_kernel"] = True
        meta = {"family": g.family, "reaction": g.reaction, "strength": g.strength}
        (folder / f"{s}.toml").write_text(f"# {json.dumps(meta)}\n" + _toml(doc))


def run_one(path: str, arm: str) -> dict:
    import dataclasses

    from proactive.config import load_scenario
    from proactive.runs.assemble import run_scenario

    sc = load_scenario(path)
    sc = dataclasses.replace(sc, loop=dataclasses.replace(sc.loop, active=arm != "passive"))
    meta = json.loads(Path(path).read_text().splitlines()[0][2:])
    t0 = time.perf_counter()
    b = run_scenario(sc, None).batches
    return {"seed": int(Path(path).stem), "arm": arm, **meta, "n": sc.floor.n,
            "seconds": time.perf_counter() - t0, "regret": [x["regret"] for x in b],
            "oracle": b[0]["oracle_value"], "goal": [x["goal_probability"] for x in b],
            "explored": [bool(x.get("explored")) for x in b]}


def main(argv=None) -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--seeds")
    ap.add_argument("--folder")
    ap.add_argument("--run")
    ap.add_argument("--out")
    ap.add_argument("--workers", type=int, default=2)
    a = ap.parse_args(argv)
    if a.seeds:
        lo, hi = (int(x) for x in a.seeds.split(":"))
        write_floors(range(lo, hi), Path(a.folder))
        return
    out = Path(a.out)
    done = json.loads(out.read_text()) if out.exists() else {}
    tasks = [(str(p), arm) for p in sorted(Path(a.run).glob("*.toml"))
             for arm in ("passive", "voi") if f"{Path(p).stem}|{arm}|" not in done]
    with ProcessPoolExecutor(a.workers) as ex:
        futs = {ex.submit(run_one, *t): t for t in tasks}
        for i, f in enumerate(futs, 1):
            path, arm = futs[f]
            try:
                done[f"{Path(path).stem}|{arm}|"] = f.result()
            except Exception as err:  # noqa: BLE001 -- a floor the old checkout refuses
                print(f"{path} {arm}: {type(err).__name__}: {err}", file=sys.stderr)
            if i % 20 == 0 or i == len(tasks):
                out.write_text(json.dumps(done))
                print(f"{i}/{len(tasks)}", file=sys.stderr)


if __name__ == "__main__":
    main()
