"""Large-floor benchmark: the two-robot joint model on N x N floors (N^4 + 1 joint
states), and App. A.2's 32x32 single-robot fit.

Each floor size runs in a fresh process, so its peak RSS is its own: world build
(robot2's hidden policy and the factored features), the sparse joint model
(sim.joint.SlotModel), value iteration, and EM (Z iterations, horizon H) on it.
The per-action CSR matrices the small-floor planners used are built too, up to
``--per-action-max`` cells a side, as the baseline the slot model is measured against.
Writes a scaling plot (time and peak memory against joint states) next to this file.

    python bench/large.py [--sizes 5 8 10 16 32] [--em-iterations 100] [--em-max 16]
                          [--em-iterations-large 10] [--plot bench/scaling.png]

EM runs Z = --em-iterations up to --em-max cells a side and Z = --em-iterations-large
beyond (its cost is Z (H + 1) mat-vecs, so seconds per iteration are printed too).
With the thesis's horizon H = 15, EM cannot see robot1's goal from its start once the
two are more than 15 moves apart (Remark 3.1.1): the value ratio column shows it.
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # before numpy loads (see sim/__init__.py)

import argparse
import json
import resource
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

import numpy as np  # noqa: E402


def lattice(N: int, step: int) -> list[int]:
    """Cells on a lattice every ``step`` rows and columns, starting half a step in."""
    off = step // 2
    return [r * N + c for r in range(off, N, step) for c in range(off, N, step)]


def large_scenario(N: int, slip: float = 0.0, planner: str = "vi", em_iterations: int = 100):
    """ch4-multi's two-robot set-up (repulsive robot2 that heads for the north-east
    corner, robot1 from the south-east corner to the north-west corner) on an N x N
    floor (deterministic as in the thesis, or with Table 2.1's ``slip``), with robot2's
    and robot1's kernels on a lattice (about 16 of them; a kernel per cell would make
    theta*_FIXED a 5N^2-parameter fit)."""
    from proactive.config import scenario_from_dict

    step = max(1, N // 4)
    kern = lattice(N, step)
    sigma = max(2.0, step / 1.5)
    return scenario_from_dict({
        "name": f"large-{N}", "seed": 0,
        "floor": {"rows": N, "cols": N, "slip": slip},
        "robot2": {"policy": "repulsive", "goal": N - 1, "temperature": 1.0,
                   "start": (N - 1) * N, "kernels": kern, "sigma": sigma, "mobile_sigma": 1.0,
                   "mobile_theta": [0.0, -0.9, -0.9, -0.9, -0.9]},
        "robot1": {"start": N * N - 1, "goal": 0, "planner": planner, "gamma": 0.9,
                   "em_iterations": em_iterations, "horizon": 15},
        "inference": {"kernels": kern, "sigma": sigma, "mobile_kernel": True,
                      "mobile_sigma": 2.0, "temperature": 0.5},
        "loop": {"algorithm": "multi", "batches": 1, "trajectories": 10, "length": 10},
    })


def peak_rss_mib() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def one_size(N: int, slip: float, em_iterations: int, per_action: bool) -> dict:
    """Everything for one floor size, in this process."""
    from proactive.planner.em import em_plan
    from proactive.planner.vi import sparse_value_iteration
    from proactive.runs.assemble import multi_world

    sc = large_scenario(N, slip)
    out = {"N": N, "slip": slip, "S": N**4 + 1}
    t0 = time.perf_counter()
    w = multi_world(sc)
    out["world_s"] = time.perf_counter() - t0
    out["rss_world_mib"] = peak_rss_mib()
    t0 = time.perf_counter()
    model = w.joint.slot_model(w.pi2)
    out["build_s"] = time.perf_counter() - t0
    out["nnz"] = int(model.B.nnz)
    out["model_mib"] = (model.B.data.nbytes + model.B.indices.nbytes
                        + model.B.indptr.nbytes) / 2**20
    t0 = time.perf_counter()
    V, _, pi1, sweeps = sparse_value_iteration(model, w.R, sc.robot1.gamma)
    out["vi_s"] = time.perf_counter() - t0
    out["vi_sweeps"] = sweeps
    out["rss_vi_mib"] = peak_rss_mib()
    if per_action:
        t0 = time.perf_counter()
        P = w.joint.transitions(w.pi2)
        out["per_action_build_s"] = time.perf_counter() - t0
        out["per_action_nnz"] = int(sum(p.nnz for p in P))
        t0 = time.perf_counter()
        V2, _, pi2, sweeps2 = sparse_value_iteration(P, w.R, sc.robot1.gamma)
        out["per_action_vi_s"] = time.perf_counter() - t0
        out["same_policy"] = bool(np.array_equal(pi1, pi2))
        out["max_value_gap"] = float(np.max(np.abs(V - V2)))
        del P
    if em_iterations > 0:
        start = np.append(w.starts, 0.0)
        t0 = time.perf_counter()
        res = em_plan(model, w.R, sc.robot1.gamma, horizon=sc.robot1.horizon,
                      iterations=em_iterations, start=start)
        out["em_s"] = time.perf_counter() - t0
        out["em_iterations"] = em_iterations
        out["em_per_iteration_s"] = out["em_s"] / em_iterations
        out["em_value_ratio"] = float(start @ res.V) / float(start @ V)
    out["rss_peak_mib"] = peak_rss_mib()
    return out


def a2_fit(pairs=("laplace+exact", "pgpe+outcome")) -> dict:
    """App. A.2's 32x32 single-robot run (scenarios/a2-large.toml): the fit's own time per
    estimator+likelihood pair (default: ours and the thesis's)."""
    import dataclasses

    from proactive.config import load_scenario
    from proactive.runs.assemble import run_scenario

    sc = load_scenario(ROOT / "scenarios" / "a2-large.toml")
    out = {}
    for pair in pairs:
        est, lik = pair.split("+")
        s = dataclasses.replace(sc, inference=dataclasses.replace(
            sc.inference, estimator=est, likelihood=lik))
        run = run_scenario(s)
        out[f"{est}+{lik}"] = {"seconds": run.timings["inference"],
                               "iterations": run.fit.iterations,
                               "error_fraction": run.batches[-1]["error_fraction"]}
    return out


def plot(rows: list[dict], path: Path) -> None:
    """Time (left) and peak memory (right) against joint states, one line style per slip."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (a, b) = plt.subplots(1, 2, figsize=(11, 4.2))
    series = (("build_s", "joint model build", "C0"), ("vi_s", "VI (slot model)", "C1"),
              ("per_action_vi_s", "VI (per-action CSR)", "C2"),
              ("em_per_iteration_s", "one EM iteration (H 15)", "C3"))
    for k, slip in enumerate(sorted({r["slip"] for r in rows})):
        sub = [r for r in rows if r["slip"] == slip]
        style = ("-", "--", ":")[k % 3]
        for key, label, colour in series:
            pts = [(r["S"], r[key]) for r in sub if key in r]
            if pts:
                x, y = zip(*pts, strict=True)
                a.loglog(x, y, "o" + style, color=colour, label=f"{label}, slip {slip:g}")
        S = [r["S"] for r in sub]
        b.loglog(S, [r["rss_vi_mib"] for r in sub], "o" + style, color="C2",
                 label=f"peak RSS up to the VI plan, slip {slip:g}")
        b.loglog(S, [r["rss_peak_mib"] for r in sub], "o" + style, color="C0",
                 label=f"peak RSS with EM, slip {slip:g}")
        b.loglog(S, [r["model_mib"] for r in sub], "s" + style, color="C1",
                 label=f"slot model (CSR), slip {slip:g}")
    for ax, ylabel in ((a, "seconds"), (b, "MiB")):
        ax.set_xlabel("joint states (N^4 + 1 on an N x N floor)")
        ax.set_ylabel(ylabel)
        ax.legend(fontsize=7)
        ax.grid(True, which="both", alpha=0.3)
    fig.suptitle("two robots on N x N floors (5, 8, 10, 16, 32): time and memory")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", type=int, nargs="+", default=[5, 8, 10, 16, 32])
    ap.add_argument("--slips", type=float, nargs="+", default=[0.0, 0.2],
                    help="floor slip per table (0: the thesis's deterministic floor)")
    ap.add_argument("--em-iterations", type=int, default=100, help="Z (horizon H is 15)")
    ap.add_argument("--em-max", type=int, default=16,
                    help="largest N that runs --em-iterations")
    ap.add_argument("--em-iterations-large", type=int, default=10,
                    help="Z beyond --em-max (0: no EM there)")
    ap.add_argument("--per-action-max", type=int, default=16,
                    help="largest N that also builds the per-action matrices")
    ap.add_argument("--plot", default=str(ROOT / "bench" / "scaling.png"))
    ap.add_argument("--a2", nargs="*", default=["laplace+exact", "pgpe+outcome"],
                    help="estimator+likelihood pairs for the A.2 fit (none: skip it)")
    ap.add_argument("--one", type=int, help=argparse.SUPPRESS)
    ap.add_argument("--slip", type=float, default=0.0, help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.one is not None:
        print(json.dumps(one_size(args.one, args.slip, args.em_iterations,
                                  args.one <= args.per_action_max)))
        return 0
    rows = []
    for slip in args.slips:
        print(f"### slip {slip:g}\n")
        print("| floor | joint states | world s | model build s | model nnz | model MiB | "
              "VI s (sweeps) | per-action nnz | per-action build + VI s | "
              "per-action VI / slot VI | EM s (Z; s per iteration) | EM value / VI value | "
              "peak RSS MiB |")
        print("|---|---|---|---|---|---|---|---|---|---|---|---|---|")
        for N in args.sizes:
            Z = args.em_iterations if N <= args.em_max else args.em_iterations_large
            cmd = [sys.executable, __file__, "--one", str(N), "--slip", str(slip),
                   "--em-iterations", str(Z), "--per-action-max", str(args.per_action_max)]
            r = json.loads(subprocess.run(cmd, check=True, capture_output=True,
                                          text=True).stdout.strip().splitlines()[-1])
            rows.append(r)
            pa = (f"{r['per_action_build_s']:.2f} + {r['per_action_vi_s']:.2f} "
                  f"(same policy: {r['same_policy']}) | "
                  f"{r['per_action_vi_s'] / r['vi_s']:.2f}x" if "per_action_vi_s" in r
                  else "— | —")
            pnnz = f"{r['per_action_nnz']:,}" if "per_action_nnz" in r else "—"
            em = (f"{r['em_s']:.2f} ({r['em_iterations']}; {r['em_per_iteration_s']:.3f})"
                  if "em_s" in r else "—")
            ratio = f"{r['em_value_ratio']:.4f}" if "em_s" in r else "—"
            print(f"| {N}x{N} | {r['S']:,} | {r['world_s']:.2f} | {r['build_s']:.2f} | "
                  f"{r['nnz']:,} | {r['model_mib']:.0f} | {r['vi_s']:.2f} ({r['vi_sweeps']}) | "
                  f"{pnnz} | {pa} | {em} | {ratio} | {r['rss_peak_mib']:.0f} |", flush=True)
        print()
    for r in rows:
        if r["N"] in (16, 32):
            plan = r["world_s"] + r["build_s"] + r["vi_s"]
            limit = 2.0 if r["N"] == 16 else 60.0
            print(f"- {r['N']}x{r['N']} (slip {r['slip']:g}) two-robot plan (world + model build + "
                  f"VI): {plan:.2f} s (target <= {limit:g} s), peak RSS up to the plan "
                  f"{r['rss_vi_mib'] / 1024:.2f} GiB, with EM {r['rss_peak_mib'] / 1024:.2f} "
                  f"GiB (limit 24 GiB)")
    fits = a2_fit(args.a2)
    for k, v in fits.items():
        print(f"- A.2 32x32 single-robot fit, {k}: {v['seconds']:.3f} s "
              f"({v['iterations']} iterations, error fraction {v['error_fraction']:.3f}; "
              f"target <= 1 s)")
    plot(rows, Path(args.plot))
    print(f"\nscaling plot: {os.path.relpath(args.plot, ROOT)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
