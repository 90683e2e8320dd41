"""The active loop at factory scale: 30 batches of robot1's default design (value of
information) and of passive observation on generated warehouse floors of 16 x 16 to
32 x 32 cells (proactive.generate.factory_floor), each size in a fresh process for its
peak memory.

    python bench/factory.py [--sizes 16 24 32] [--batches 30] [--plot bench/factory.png]

Seconds per batch are split as the loop times them: planning (the exploit plan, and for
voi its hypotheses, their optimal plans, the candidates' values and the lookahead),
inference (robot1's belief), evaluation (the batch's exact task record); voi's own share
of planning is the value-of-information step.  The ratio column is voi's batch over the
passive one on the same floor.  Value of information solves its hypotheses in
proactive.threads.pool_threads() threads (``PROACTIVE_THREADS``, default: every CPU).
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import argparse
import json
import resource
import subprocess
import sys
import time


def one(side: int, batches: int) -> dict:
    """Both arms on the side x side floor, in this process."""
    import dataclasses

    from proactive.generate import factory_floor
    from proactive.planner.loops import run_loop
    from proactive.runs.assemble import multi_steps

    g = factory_floor(side)
    out = {"side": side, "states": side ** 4 + 1}
    for arm in ("passive", "voi"):
        sc = dataclasses.replace(g.scenario, loop=dataclasses.replace(
            g.scenario.loop, batches=batches, active=arm == "voi"))
        t0 = time.perf_counter()
        steps = multi_steps(sc)
        setup = time.perf_counter() - t0
        res = run_loop(steps, batches)
        voi = sum(b.get("voi_seconds") or 0.0 for b in res.batches)
        out[arm] = {"setup": setup, **{k: v / batches for k, v in res.timings.items()
                                       if k in ("planning", "inference", "evaluation",
                                                "rollout")},
                    "voi": voi / batches, "batch": res.timings["total"] / batches,
                    "regret": sum(b["regret"] for b in res.batches),
                    "explored": sum(bool(b["explored"]) for b in res.batches)}
    out["peak_gib"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 2 ** 20
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", type=int, nargs="+", default=[16, 24, 32])
    ap.add_argument("--batches", type=int, default=30)
    ap.add_argument("--plot", default=None, help="seconds per batch against joint states, "
                    "both arms, to this PNG")
    ap.add_argument("--one", type=int, default=None, help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.one is not None:
        print(json.dumps(one(args.one, args.batches)))
        return 0
    from proactive.threads import POOL_VAR, pool_threads

    print(f"voi's hypotheses in {pool_threads()} threads ({POOL_VAR}), {os.cpu_count()} CPUs\n")
    print("| floor | joint states | arm | s per batch | planning | of it voi | inference | "
          "evaluation | x passive | explored | cumulative regret | peak GiB |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|")
    done = []
    for side in args.sizes:
        p = subprocess.run([sys.executable, __file__, "--one", str(side), "--batches",
                            str(args.batches)], capture_output=True, text=True)
        if p.returncode != 0:
            print(f"| {side}x{side} | failed: {p.stderr.strip().splitlines()[-1]} |")
            continue
        r = json.loads(p.stdout)
        done.append(r)
        for arm in ("passive", "voi"):
            a = r[arm]
            print(f"| {side}x{side} | {r['states']:,} | {arm} | {a['batch']:.2f} | "
                  f"{a['planning']:.2f} | {a['voi']:.2f} | {a['inference']:.2f} | "
                  f"{a['evaluation']:.2f} | {a['batch'] / r['passive']['batch']:.2f}x | "
                  f"{a['explored']} | {a['regret']:.3f} | {r['peak_gib']:.2f} |", flush=True)
    if args.plot and done:
        plot(done, args.plot, args.batches)
    return 0


def plot(rows: list[dict], path: str, batches: int) -> None:
    """Seconds per batch of both arms against joint states, log-log, with the targets."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    S = [r["states"] for r in rows]
    fig, ax = plt.subplots(figsize=(6.4, 3.6))
    for arm, colour in (("passive", "tab:grey"), ("voi", "tab:blue")):
        ax.plot(S, [r[arm]["batch"] for r in rows], "-o", color=colour, label=arm)
    ax.scatter([24 ** 4 + 1, 32 ** 4 + 1], [10, 30], marker="_", s=400, color="tab:red",
               label="targets (24x24, 32x32)")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("joint states")
    ax.set_ylabel("seconds per batch")
    ax.set_title(f"generated warehouse floors, {batches} batches, 2 CPUs")
    ax.legend(frameon=False)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    print(f"\nplot: {path}")


if __name__ == "__main__":
    sys.exit(main())
