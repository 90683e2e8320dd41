"""The ``proactive`` command line.

Every subcommand that reads a scenario takes ``--seed N`` and repeated
``--set section.key=value``.  Bad input exits with status 2 and one line naming
the file, the key and the problem; no run folder is left behind.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

from proactive.api import load_scenario
from proactive.config import Scenario, ScenarioError
from proactive.inference.result import FitError
from proactive.sim.abstraction import PhysicsBlowUp, PhysicsModelError

USAGE_ERROR = 2


class _Parser(argparse.ArgumentParser):
    def error(self, message: str):  # one line, exit 2
        self.exit(USAGE_ERROR, f"{self.prog}: error: {message}\n")


def _scenario_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("scenario", help="scenario TOML file, or a bundled scenario's name (ch4-multi)")
    p.add_argument("--seed", type=int, default=None, help="override the scenario's seed")
    p.add_argument("--set", dest="overrides", action="append", default=[],
                   metavar="SECTION.KEY=VALUE",
                   help="override a scenario key (repeatable), e.g. --set inference.estimator=pgpe")
    p.add_argument("--force", action="store_true", help="replace an existing output folder")
    p.add_argument("--quiet", action="store_true", help="no progress bar or summary table")


def build_parser() -> argparse.ArgumentParser:
    ap = _Parser(prog="proactive", description=(
        "Active policy inference on a factory floor: robot1 watches robot2's cells, infers "
        "robot2's hidden policy with uncertainty, and plans against it."))
    sub = ap.add_subparsers(dest="command", required=True, parser_class=_Parser)
    run = sub.add_parser("run", help="run a scenario's loop end to end and write a run folder")
    _scenario_args(run)
    run.add_argument("--out", default=None, help="run folder (default runs/<name>-<time>)")
    run.add_argument("--video", action="store_true", help="physics runs: also write video.mp4 "
                     "(MuJoCo offscreen rendering; replay.html is always written)")
    inf = sub.add_parser("infer", help="fit robot2's policy to given trajectories")
    _scenario_args(inf)
    inf.add_argument("--data", required=True, help="trajectory file (.npz with 'states')")
    inf.add_argument("--out", required=True, help="run folder to write")
    cal = sub.add_parser("calibrate", help="measure the motion model on the physics floor "
                         "(calibration.npz) and print it against the nominal model")
    _scenario_args(cal)
    cal.add_argument("--out", required=True, help="folder to write calibration.npz into")
    pl = sub.add_parser("plan", help="robot1's plan against robot2's true policy (plan.npz)")
    _scenario_args(pl)
    pl.add_argument("--out", required=True, help="folder to write plan.npz into")
    sw = sub.add_parser("sweep", help="trials of a scenario in several arms (default active "
                        "vs passive) on the same seeds; sweep.json and plots (reruns reuse "
                        "finished trials)")
    _scenario_args(sw)
    sw.add_argument("--trials", type=int, default=None,
                    help="number of trials (default: the scenario's loop.trials)")
    sw.add_argument("--arms", default="active,passive", metavar="ARM,ARM,...",
                    help="comma-separated arms, run on the same trial seeds: passive, active "
                    "(the scenario's own exploration), thompson, voi, bonus-thesis, "
                    "bonus-info, bonus-variance (default active,passive)")
    sw.add_argument("--out", required=True, help="sweep folder (resumed when it holds this sweep)")
    sw.add_argument("--workers", type=int, default=1, help="parallel runs (default 1: in-process)")
    sw.add_argument("--executor", choices=["local", "ray"], default="local",
                    help="where runs execute (local: a process pool on this machine; ray: "
                    "Ray tasks, on a local Ray instance or the cluster at --address)")
    sw.add_argument("--address", default=None,
                    help="Ray cluster to run on with --executor ray: auto (from a node of "
                    "the cluster), host:6379, or ray://host:10001 (Ray Client); default a "
                    "local instance of --workers CPUs")
    rp = sub.add_parser("replay", help="a physics run folder's replay in MeshCat: one "
                        "self-contained HTML file (default), or served live on 127.0.0.1")
    rp.add_argument("run_dir", metavar="RUN_DIR", help="run folder of proactive run (physics)")
    where = rp.add_mutually_exclusive_group()
    where.add_argument("--html", default=None, metavar="FILE",
                       help="HTML file to write (default RUN_DIR/replay.html)")
    where.add_argument("--serve", action="store_true",
                       help="serve the replay live on 127.0.0.1 and print its URL; Ctrl-C stops")
    rp.add_argument("--quiet", action="store_true", help="print nothing on success")
    vd = sub.add_parser("video", help="an MP4 of a physics run folder's recorded poses "
                        "(MuJoCo offscreen rendering, MUJOCO_GL=egl)")
    vd.add_argument("run_dir", metavar="RUN_DIR", help="run folder of proactive run (physics)")
    vd.add_argument("--out", default=None, metavar="FILE.mp4",
                    help="MP4 file to write (default RUN_DIR/video.mp4)")
    vd.add_argument("--width", type=int, default=640, help="pixels, a multiple of 16 (640)")
    vd.add_argument("--height", type=int, default=480, help="pixels, a multiple of 16 (480)")
    vd.add_argument("--fps", type=float, default=None,
                    help="frames per second (default the poses' frame rate: real time)")
    vd.add_argument("--camera", choices=["top", "oblique", "track"], default="top",
                    help="top: the floor from above; oblique: from the south; track: robot2")
    vd.add_argument("--batches", nargs="+", default=["last"], metavar="B",
                    help="last (default: the last batch, a preview that starts fast), all, "
                    "or batch numbers (1-based)")
    vd.add_argument("--stride", default="auto", metavar="K",
                    help="render every K-th recorded frame (still real time; K=4: 4x faster); "
                    "auto (default): few enough frames to render in well under a minute, "
                    "but at least 4 a move")
    vd.add_argument("--no-labels", action="store_true",
                    help="no caption band (batch, trajectory, step; the robots' colours)")
    vd.add_argument("--quiet", action="store_true", help="no progress bar")
    gen = sub.add_parser("generate", help="write generated factory floors as scenario files: "
                         "robot2 parked on a chokepoint of robot1's way, reacting to it or "
                         "not (proactive.generate_floor)")
    gen.add_argument("--out", required=True, help="folder to write FAMILY-SEED.toml files into")
    gen.add_argument("--seed", type=int, default=0, help="the first floor's seed (default 0)")
    gen.add_argument("--count", type=int, default=1, help="floors, one per seed (default 1)")
    gen.add_argument("--family", default=None,
                     help="corridor | doorway | aisles | chokepoint (default: the seed's)")
    gen.add_argument("--force", action="store_true", help="replace an existing folder")
    gen.add_argument("--quiet", action="store_true", help="print nothing on success")
    sc = sub.add_parser("schema", help="the JSON Schema of scenario files (every key's type, "
                        "bounds, default and doc), for editors that check TOML against one")
    sc.add_argument("--out", default=None, metavar="FILE.json",
                    help="file to write (default: standard output)")
    return ap


def _lowest(summary: dict) -> str:
    """The run's least per-batch goal_probability as a suffix for its goal reach ("" for
    a run without it)."""
    probs = [b.get("goal_probability") for b in summary["batches"]]
    if not probs or any(p is None for p in probs):
        return ""
    return f" (least exact chance in a batch {min(probs):.3f})"


def _print_table(summary: dict, folder: Path) -> None:
    rows = [("scenario", summary["scenario"]), ("seed", summary["seed"]),
            ("estimator", f"{summary['estimator']} + {summary['likelihood']}"),
            ("final L1", f"{summary['final_l1']:.4f}"),
            ("error fraction", f"{summary['final_error_fraction']:.4f}"),
            ("iterations", summary["iterations"]),
            *([("goal reach", f"{summary['goal_reach_rate']:.3f}" + _lowest(summary)),
               ("cum. regret", f"{summary['cumulative_regret']:.3f} (oracle value "
                f"{summary['batches'][0]['oracle_value']:.3f} per batch)")]
              if summary.get("cumulative_regret") is not None else []),
            ("inference time", f"{summary['timings']['inference']:.3f} s"),
            ("total time", f"{summary['timings']['total']:.3f} s")]
    for k, v in rows:
        print(f"  {k:<16} {v}")
    print(f"summary: {folder / 'summary.json'}")
    print(f"plots:   {folder / 'plots'}/")


def _run(args, sc: Scenario) -> Path:
    from proactive import api

    if args.command == "infer":
        run = api.infer(sc, args.data, args.out, force=args.force, progress=not args.quiet)
    else:
        run = api.run(sc, args.out, force=args.force, video=args.video,
                      progress=not args.quiet)
    if not args.quiet:
        _print_table(run.summary, run.path)
        for name, label in (("replay.html", "replay:"), ("video.mp4", "video:")):
            if (run.path / name).exists():
                print(f"{label:<8} {run.path / name}")
    return run.path


def _calibrate(args, sc: Scenario) -> Path:
    import numpy as np

    from proactive import api
    from proactive.runs.folder import atomic_folder
    from proactive.sim.calibration import calibrate, calibration_table
    from proactive.sim.motion import make_floor

    api.check_size(sc, "calibrate")
    floor = make_floor(sc.floor)
    t0 = time.perf_counter()
    T, counts = calibrate(floor, sc.physics, progress=not args.quiet)
    seconds = time.perf_counter() - t0
    with atomic_folder(args.out, force=args.force) as tmp:
        np.savez_compressed(tmp / "calibration.npz", T=T, counts=counts)
        table = calibration_table(floor, counts)
        (tmp / "calibration.txt").write_text(table + "\n")
    if not args.quiet:
        print(table)
        print(f"{int(counts.sum())} moves in {seconds:.1f} s (cached calibrations load at once)")
        print(f"calibration: {Path(args.out) / 'calibration.npz'}")
    return Path(args.out)


def _plan(args, sc: Scenario) -> Path:
    from proactive import api

    p = api.plan(sc, args.out, force=args.force)
    if not args.quiet:
        print(f"{p.info['planner']} plan: {p.info['iterations']} iterations, "
              f"{p.info['seconds']:.3f} s, value at start {p.value:.4f}")
        print(f"plan: {p.path / 'plan.npz'} (plot: {p.path / 'plan.png'})")
    return p.path


def _sweep(args, sc: Scenario) -> Path:
    from proactive import api
    from proactive.runs.sweep import check_arms

    trials = sc.loop.trials if args.trials is None else args.trials
    if trials < 1:
        raise ScenarioError(sc.source, "--trials", f"must be >= 1, got {trials}")
    if args.workers < 1:
        raise ScenarioError(sc.source, "--workers", f"must be >= 1, got {args.workers}")
    try:
        arms = check_arms([a.strip() for a in args.arms.split(",")])
    except ValueError as err:
        raise ScenarioError("--arms", args.arms, str(err)) from None
    out = Path(args.out)
    doc = api.sweep(sc, out, trials, arms=arms, workers=args.workers, executor=args.executor,
                    address=args.address, force=args.force, progress=not args.quiet)
    if not args.quiet:
        print(f"sweep {doc['scenario']}: {trials} trials x {len(arms)} arms, "
              f"{doc['reused']} runs reused, {doc['timings']['total']:.1f} s")
        width = max(8, *(len(a) for a in arms))
        for arm in doc["arms"]:
            fin = doc["aggregates"][arm]["final"]
            ef = fin["error_fraction"]
            line = f"  {arm:<{width}} final error fraction {ef['mean']:.4f} ± {ef['ci']:.4f}"
            if fin["goal_reach_rate"] is not None:
                g = fin["goal_reach_rate"]
                line += f"   goal reach {g['mean']:.3f} ± {g['ci']:.3f}"
                if fin.get("lowest_goal_probability") is not None:
                    line += f" (least exact chance {fin['lowest_goal_probability']:.3f})"
            if fin.get("cumulative_regret") is not None:
                r = fin["cumulative_regret"]
                line += f"   cumulative regret {r['mean']:.4g} ± {r['ci']:.3g}"
            if arm != "passive" and fin.get("excess_regret_fraction") is not None:
                line += f" ({fin['excess_regret_fraction']:+.1%} of oracle vs passive)"
            print(line)
        if "active" in arms and "passive" in arms:
            btr = doc["batches_to_reach"]
            print("batches to reach passive's final error (active arm): "
                  f"{btr if btr is not None else 'never'}")
        print(f"sweep:   {out / 'sweep.json'}")
        print(f"plots:   {out / 'plots'}/")
    return out


def _replay(args, sc: Scenario | None = None) -> Path:
    from proactive.viz.replay import serve_replay, write_replay_html

    if args.serve:
        serve_replay(args.run_dir)
        return Path(args.run_dir)
    out = write_replay_html(args.run_dir, args.html)
    if not args.quiet:
        print(f"replay: {out} ({out.stat().st_size / 1e6:.1f} MB, opens with no server)")
    return out


def _number_or_word(text: str) -> int | str:
    """A flag's value as an integer where it is one, else the word (the library refuses
    a word it does not know, in one line)."""
    return int(text) if text.lstrip("-").isdigit() else text


def _batches(values: list[str]) -> list[int | str] | str:
    """--batches: one word (last, all) as it is, else the batch numbers."""
    if len(values) == 1 and not values[0].lstrip("-").isdigit():
        return values[0]
    return [_number_or_word(v) for v in values]


def _video(args, sc: Scenario | None = None) -> Path:
    from proactive.viz.video import write_video

    out = write_video(args.run_dir, args.out, width=args.width, height=args.height,
                      fps=args.fps, camera=args.camera, batches=_batches(args.batches),
                      stride=_number_or_word(args.stride), labels=not args.no_labels,
                      quiet=args.quiet)
    if not args.quiet:
        print(f"video: {out}")
    return out


def _generate(args, sc: Scenario | None = None) -> Path:
    from proactive.generate import generate_floor
    from proactive.runs.folder import atomic_folder

    if args.count < 1:
        raise ScenarioError("generate", "--count", f"must be >= 1, got {args.count}")
    floors = [generate_floor(s, args.family) for s in range(args.seed, args.seed + args.count)]
    with atomic_folder(args.out, force=args.force) as tmp:
        for g in floors:
            (tmp / f"{g.scenario.name}.toml").write_text(g.toml)
    if not args.quiet:
        for g in floors:
            print(f"{g.scenario.name}.toml  {g.split:4s}  {g.reaction:10s} "
                  f"{g.strength:5.2f} logits  short way {g.short_way}, around {g.long_way}")
        print(f"floors: {args.out}/ ({len(floors)} files)")
    return Path(args.out)


FLAGS = {"overrides": "--set", "out": "--out", "trials": "--trials", "workers": "--workers",
         "arms": "--arms", "executor": "--executor", "address": "--address",
         "width": "--width", "height": "--height", "fps": "--fps", "camera": "--camera",
         "batches": "--batches", "stride": "--stride", "seed": "--seed",
         "family": "--family", "generate": "generate"}
"""The library's names for arguments that the CLI takes as flags."""
_FLAG_WORDS = {"force=True": "--force", "executor='ray'": "--executor ray"}


def in_flags(err: ScenarioError) -> str:
    """``err``'s one line as the CLI says it: the library names an argument (``out``,
    ``executor``, overrides), the CLI the flag that sets it (``--out``, ``--set``)."""
    problem = err.problem
    for word, flag in _FLAG_WORDS.items():
        problem = problem.replace(word, flag)
    return f"{FLAGS.get(err.file, err.file)}: {FLAGS.get(err.key, err.key)}: {problem}"


def _schema(args, sc: Scenario | None = None) -> Path | None:
    import json

    from proactive.config import scenario_schema

    text = json.dumps(scenario_schema(), indent=2) + "\n"
    if args.out is None:
        sys.stdout.write(text)
        return None
    from proactive.atomic import atomic_path

    try:
        with atomic_path(args.out) as tmp:
            tmp.write_text(text)
    except OSError as err:
        raise ScenarioError(args.out, "-", f"cannot write the schema: "
                            f"{err.strerror or err}") from None
    return Path(args.out)


RUN_FOLDER_COMMANDS = ("replay", "video", "schema", "generate")
"""Subcommands that read no scenario."""


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    if args.command == "video" or getattr(args, "video", False):
        os.environ.setdefault("MUJOCO_GL", "egl")  # read once, when mujoco is first imported
    try:
        handlers = {"run": _run, "infer": _run, "plan": _plan, "calibrate": _calibrate,
                    "sweep": _sweep, "replay": _replay, "video": _video, "schema": _schema,
                    "generate": _generate}
        if args.command in RUN_FOLDER_COMMANDS:
            handlers[args.command](args, None)
        else:
            sc = load_scenario(args.scenario, args.overrides, args.seed)
            handlers[args.command](args, sc)
    except (ScenarioError, FitError, PhysicsModelError, PhysicsBlowUp) as err:
        where = {FitError: "inference: ", PhysicsBlowUp: "physics: "}.get(type(err), "")
        if isinstance(err, ScenarioError):
            print(f"proactive: error: {in_flags(err)}", file=sys.stderr)
        else:
            print(f"proactive: error: {args.scenario}: {where}{err}", file=sys.stderr)
        return USAGE_ERROR
    return 0


if __name__ == "__main__":
    sys.exit(main())
