"""The Python API of factory-floor scenario scripts; the ``proactive`` CLI is a thin layer
over it.

    import proactive
    sc = proactive.load_scenario("ch4-multi", overrides={"loop.batches": 3})
    run = proactive.run(sc, out="runs/ch4")
    run.summary["final_l1"], run.path, run.trajectories["states"], run.posterior["mu"]

Scenarios come from a TOML file, a bundled scenario's name (:func:`builtin_scenarios`), or
code (``proactive.Scenario(floor=proactive.Floor(rows=5, cols=5), ...)``); all three are
validated the same way, and every user mistake raises :class:`~proactive.config.ScenarioError`
with a one-line message ``"<file>: <key>: <problem>"``.  Output folders are written
atomically: a failed call leaves nothing behind.
"""

from __future__ import annotations

import csv
import json
import os
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from functools import cached_property
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from proactive.config import Scenario, ScenarioError, apply_overrides, scenario_from_dict
from proactive.config import load_scenario as _load_file

__all__ = ["Plan", "Run", "builtin_scenarios", "infer", "load_scenario", "open_run", "plan",
           "run", "sweep"]


# ----------------------------------------------------------------------------- scenarios


def builtin_scenarios() -> list[str]:
    """Names of the scenario files shipped with the package (``load_scenario(name)``)."""
    folder = resources.files("proactive.scenarios")
    return sorted(p.name[:-5] for p in folder.iterdir() if p.name.endswith(".toml"))


def _scenario_path(source: str | os.PathLike) -> Path:
    """``source`` itself when it names a file; else the bundled scenario of that name."""
    path = Path(source)
    if path.exists() or path.suffix == ".toml" or len(path.parts) > 1:
        return path
    bundled = resources.files("proactive.scenarios") / f"{path.name}.toml"
    if bundled.is_file():
        return Path(str(bundled))
    known = ", ".join(builtin_scenarios())
    raise ScenarioError(str(source), "-", f"no such scenario file, and no bundled scenario of "
                        f"that name (bundled: {known})")


def load_scenario(source: str | os.PathLike | Mapping[str, Any],
                  overrides: Mapping[str, Any] | Sequence[str] | None = None,
                  seed: int | None = None) -> Scenario:
    """A validated :class:`Scenario` from a TOML file, a bundled scenario's name or a dict.

    ``overrides``: ``{"loop.batches": 3, "floor.obstacles": [12]}`` (Python values), or
    ``["loop.batches=3"]`` (TOML text, as ``--set`` takes it), applied before validation;
    ``seed`` replaces the root seed.  Raises ScenarioError on any mistake.
    """
    overrides = overrides or ()
    if isinstance(source, Mapping):
        raw = apply_overrides(source, overrides)
        if seed is not None:
            raw["seed"] = seed
        return scenario_from_dict(raw)
    return _load_file(_scenario_path(source), overrides, seed)


def _as_scenario(scenario: Scenario | str | os.PathLike, task: str = "run") -> Scenario:
    sc = scenario if isinstance(scenario, Scenario) else load_scenario(scenario)
    check_size(sc, task)
    return sc


_BLAME = {
    "geodesic distances": ("floor", "fewer cells"),
    "features": ("floor", "fewer kernels (inference.kernels)"),
    "fit": ("floor", "fewer kernels (inference.kernels)"),
    "robot2's policy fit": ("floor", "fewer kernels for robot2 (robot2.kernels)"),
    "joint model and planner": ("floor", "fewer cells (two robots: the joint model grows "
                                "with the fourth power of the floor's side)"),
    "mobile kernel": ("floor", "fewer cells"),
    "trajectories": ("loop.trajectories", "fewer batches, trajectories or steps "
                     "(loop.batches, loop.trajectories, loop.length)"),
    "poses": ("loop.trajectories", "fewer batches, trajectories or steps, or a lower "
              "physics.frame_rate"),
    "batch records": ("loop.batches", "fewer batches (loop.batches)"),
    "calibration moves": ("physics.calibration_samples", "fewer calibration samples "
                          "(physics.calibration_samples)"),
    "calibrated model": ("floor", "fewer cells"),
    "sweep records": ("trials", "fewer trials, arms or batches"),
}
"""Each part of the estimate (runs.footprint): the key a refusal names, what to change."""


def _sizes(sc: Scenario, part: str, trials: int, arms: int) -> str:
    """What a refusal says is too big: the floor, or the sizes behind ``part``."""
    loop = sc.loop
    batches = loop.batches if loop.algorithm != "batch" else 1
    if part in ("trajectories", "poses"):
        return (f"{batches} batches x {loop.trajectories} trajectories x {loop.length} steps"
                if loop.algorithm != "batch" else
                f"{loop.trajectories} trajectories x {loop.length} steps")
    if part == "batch records":
        return f"{batches} batches"
    if part == "calibration moves":
        return f"{sc.physics.calibration_samples} calibration samples"
    if part == "sweep records":
        return f"{trials} trials x {arms} arms x {batches} batches"
    n = sc.floor.rows * sc.floor.cols
    return f"a {sc.floor.rows}x{sc.floor.cols} floor ({n} cells)"


def check_size(sc: Scenario, task: str = "run", *, trials: int = 0, arms: int = 1,
               workers: int = 1) -> None:
    """Refuse a scenario whose estimated memory (runs.footprint) for ``task`` (run,
    plan, infer, calibrate; ``trials`` > 0: a sweep) exceeds the limit, in one line with
    the estimate, the limit and what to change, before anything is built."""
    from proactive.runs.footprint import footprint, memory_limit

    parts = footprint(sc, task, trials=trials, arms=arms, workers=workers)
    need, limit = sum(parts.values()), memory_limit()
    if need <= limit:
        return
    big = max(parts, key=parts.get)
    key, hint = _BLAME[big]
    verb = "needs" if _sizes(sc, big, trials, arms).startswith("a ") else "need"
    raise ScenarioError(sc.source or sc.name, key, f"{_sizes(sc, big, trials, arms)} {verb} "
                        f"about {_gib(need)} GiB ({big} {_gib(parts[big])} GiB), more than "
                        f"the limit of {limit / 2**30:.1f} GiB (PROACTIVE_MEMORY_LIMIT); "
                        f"use {hint}")


def _gib(nbytes: float) -> str:
    """Bytes as GiB for a message: one decimal, or in e-notation when huge."""
    g = nbytes / 2**30
    return f"{g:.1f}" if g < 1e6 else f"{g:.2g}"


# ----------------------------------------------------------------------------- run folders


def _npz(path: Path) -> dict[str, np.ndarray]:
    try:
        with np.load(path, allow_pickle=False) as z:
            return {k: z[k] for k in z.files}
    except (OSError, ValueError, EOFError) as err:
        raise ScenarioError(str(path), "-", f"not a readable .npz file ({err})") from None


@dataclass
class Run:
    """A run folder (docs/architecture.md §6), as :func:`run` returns it or :func:`open_run`
    reads it.

    path: the folder.  summary: summary.json (final L1 and error fraction, goal-reach,
    collision and regret figures, ``batches`` with one dict per batch, ``timings``,
    ``versions``).  The arrays load on first use: ``trajectories`` (``states`` (D, T+1) or
    (D, T+1, 2), ``actions1``, ``poses`` for physics runs, ...), ``posterior`` (``mu``,
    ``nu``, ``pi_hat`` (S, 5), ``pi_true``, ``omega``, the last fit's history).
    ``scenario`` is the fully resolved scenario the run was made with.
    """

    path: Path
    summary: dict = field(repr=False)

    @cached_property
    def scenario(self) -> Scenario:
        return _load_file(self.path / "scenario.toml")

    @cached_property
    def trajectories(self) -> dict[str, np.ndarray]:
        return _npz(self.path / "trajectories.npz")

    @cached_property
    def posterior(self) -> dict[str, np.ndarray]:
        return _npz(self.path / "posterior.npz")

    @property
    def metrics(self) -> list[dict[str, str]]:
        """metrics.csv, one dict of strings per batch (summary["batches"] holds the values)."""
        with open(self.path / "metrics.csv", newline="") as fh:
            return list(csv.DictReader(fh))

    @property
    def plots(self) -> Path:
        """The folder of the run's plots (``*.png``)."""
        return self.path / "plots"

    @property
    def replay_path(self) -> Path | None:
        """replay.html when the run has one (physics runs), else None."""
        p = self.path / "replay.html"
        return p if p.is_file() else None

    def replay(self, html: str | os.PathLike | None = None) -> Path:
        """Write the self-contained MeshCat page (default ``path/replay.html``); physics runs."""
        from proactive.viz.replay import write_replay_html

        return write_replay_html(self.path, html)

    def serve_replay(self, ready=None) -> None:
        """Show the replay live in MeshCat on 127.0.0.1 until interrupted; physics runs."""
        from proactive.viz.replay import serve_replay

        serve_replay(self.path, ready=ready)

    def video(self, out: str | os.PathLike | None = None, **options) -> Path:
        """Render the recorded poses to an MP4 (default ``path/video.mp4``); physics runs.

        options: width, height (multiples of 16), fps, camera ("top", "oblique",
        "track"), batches ("last", the default; "all"; or 1-based numbers), stride ("auto",
        the default: a preview that renders in under a minute; or a number), labels (the
        caption band: batch, trajectory, step, the robots' colours), quiet (see
        proactive.viz.video.write_video).
        """
        from proactive.viz.video import write_video

        options.setdefault("quiet", True)
        return write_video(self.path, out, **options)


def open_run(path: str | os.PathLike) -> Run:
    """The run folder at ``path`` (written by :func:`run`, :func:`infer` or the CLI)."""
    folder = Path(path)
    try:
        summary = json.loads((folder / "summary.json").read_text())
    except (OSError, ValueError) as err:
        raise ScenarioError(str(folder), "summary.json", f"not a run folder ({err})") from None
    return Run(folder, summary)


def _progress(sc: Scenario, show: bool):
    import sys

    from tqdm import tqdm

    batches = sc.loop.algorithm in ("multi", "single", "update")
    total = sc.inference.max_iterations if sc.inference.estimator == "pgpe" else None
    desc = (f"{sc.loop.algorithm} batches" if batches
            else f"fit {sc.inference.estimator}+{sc.inference.likelihood}")
    return tqdm(total=total, desc=desc, unit="batch" if batches else "it", disable=not show,
                file=sys.stderr, leave=False, delay=1.0)


def _default_out(sc: Scenario) -> Path:
    return Path("runs") / f"{sc.name}-{time.strftime('%Y%m%d-%H%M%S')}"


def _write(sc: Scenario, out_dir: Path, compute, *, force: bool, video: bool,
           progress: bool) -> Run:
    from proactive.runs.folder import atomic_folder
    from proactive.runs.report import write_run
    from proactive.viz.run_plots import write_run_plots

    t0 = time.perf_counter()
    with atomic_folder(out_dir, force=force) as tmp:
        with _progress(sc, progress) as bar:
            out = compute(bar)
        calibration = out.world.backend.calibration_seconds
        if calibration is not None:  # physics: measuring the motion model, before the loop
            out.timings["calibration"] = calibration
        out.timings["total"] = time.perf_counter() - t0
        summary = write_run(tmp, sc, out)
        write_run_plots(tmp, sc, out)
        if "poses" in out.extra:  # a physics run: its replay (and video) join the folder
            from proactive.viz.replay import write_replay_html

            write_replay_html(tmp, tmp / "replay.html")
            if video:
                from proactive.viz.video import write_video

                write_video(tmp, tmp / "video.mp4", quiet=not progress)
    return Run(out_dir, summary)


def run(scenario: Scenario | str | os.PathLike, out: str | os.PathLike | None = None, *,
        force: bool = False, video: bool = False, progress: bool = False) -> Run:
    """Run a scenario's loop end to end and write its run folder; returns the :class:`Run`.

    out: the folder (default ``runs/<name>-<time>``); an existing one is an error unless
    ``force``.  video: physics runs also write video.mp4 (needs offscreen rendering,
    checked before the run starts).  progress: a tqdm bar on stderr.
    """
    from proactive.runs.assemble import run_scenario

    sc = _as_scenario(scenario)
    if video:
        from proactive.viz.video import check_rendering

        if sc.loop.backend != "physics":
            raise ScenarioError(sc.source or sc.name, "loop.backend", "a video needs recorded "
                                "poses: set loop.backend = \"physics\"")
        check_rendering(sc.source or sc.name)
    out_dir = Path(out) if out is not None else _default_out(sc)
    return _write(sc, out_dir, lambda bar: run_scenario(sc, bar), force=force, video=video,
                  progress=progress)


def infer(scenario: Scenario | str | os.PathLike, data: str | os.PathLike | np.ndarray,
          out: str | os.PathLike, *, force: bool = False, progress: bool = False) -> Run:
    """Fit robot2's policy to given single-robot trajectories and write a run folder.

    data: a trajectory file (``.npz`` with ``states`` (D, T+1)) or the states array itself.
    """
    from proactive.runs.assemble import infer_scenario
    from proactive.runs.trajectories import check_states, load_trajectories
    from proactive.sim.motion import make_floor

    sc = _as_scenario(scenario, "infer")
    if sc.robot1 is not None:
        raise ScenarioError(sc.source or sc.name, "robot1", "infer fits single-robot data; "
                            "remove the [robot1] section")
    floor = make_floor(sc.floor)
    if isinstance(data, np.ndarray):
        where = "<array>"
        states = check_states(data, floor, where)
    else:
        where = os.fsdecode(data)
        states = load_trajectories(data, floor)

    def compute(bar):
        try:
            return infer_scenario(sc, states, bar)
        except ValueError as err:  # data that no action can produce
            raise ScenarioError(where, "states", str(err)) from None

    return _write(sc, Path(out), compute, force=force, video=False, progress=progress)


@dataclass(frozen=True)
class Plan:
    """Robot1's plan against robot2's true policy (the oracle's plan).

    V: (S,) values; pi1: (S, 5) robot1's policy over joint states; value: the value at
    robot1's start distribution; info: planner, iterations, seconds; path: plan.npz's
    folder when written.
    """

    V: np.ndarray
    pi1: np.ndarray
    value: float
    info: dict
    path: Path | None = None


def plan(scenario: Scenario | str | os.PathLike, out: str | os.PathLike | None = None, *,
         force: bool = False) -> Plan:
    """Robot1's plan against robot2's true policy; with ``out``, also plan.npz, summary.json
    and plan.png (the plan with robot2 at its start, friction patches hatched)."""
    from proactive.planner.multi import plan as plan_against
    from proactive.runs.assemble import multi_world
    from proactive.runs.folder import atomic_folder, write_summary

    sc = _as_scenario(scenario, "plan")
    if sc.robot1 is None:
        raise ScenarioError(sc.source or sc.name, "robot1", "plan needs a [robot1] section")
    world = multi_world(sc)
    pi1, V, info = plan_against(world, world.pi2, sc.robot1)
    value = float(np.append(world.starts, 0) @ V)
    if out is None:
        return Plan(V, pi1, value, info)
    with atomic_folder(out, force=force) as tmp:
        from proactive.viz.run_plots import plot_plan

        np.savez_compressed(tmp / "plan.npz", V=V, pi1=pi1)
        plot_plan(tmp / "plan.png", sc, pi1)
        write_summary(tmp, {"scenario": sc.name, "seed": sc.seed, "planner": info["planner"],
                            "iterations": info["iterations"], "seconds": info["seconds"],
                            "value_at_start": value})
    return Plan(V, pi1, value, info, Path(out))


def sweep(scenario: Scenario | str | os.PathLike, out: str | os.PathLike,
          trials: int | None = None, *, arms: Sequence[str] | str | None = None,
          workers: int = 1, executor: str = "local", address: str | None = None,
          force: bool = False, progress: bool = False) -> dict:
    """Trials of a scenario in its arms on the same seeds; writes and returns sweep.json.

    trials: default the scenario's ``loop.trials``.  arms: the arms, in order (default
    ``("active", "passive")``; also ``"passive,active,thompson"``): passive, active,
    thompson, voi, bonus-thesis, bonus-info, bonus-variance (see
    proactive.runs.sweep.arm_overrides).  workers: parallel runs (1: in this process).
    executor: "local" (a process pool) or "ray" (a local Ray instance, or the cluster at
    ``address``).  Rerunning into the same folder reuses finished trials, also with more
    arms.
    """
    from proactive.runs.sweep import ARMS, check_arms, make_executor, run_sweep
    from proactive.viz.sweep_plots import write_sweep_plots

    sc = scenario if isinstance(scenario, Scenario) else load_scenario(scenario)
    trials = sc.loop.trials if trials is None else trials
    if not isinstance(trials, int) or trials < 1:
        raise ScenarioError(sc.source or sc.name, "trials", f"must be >= 1, got {trials}")
    if not isinstance(workers, int) or workers < 1:
        raise ScenarioError(sc.source or sc.name, "workers", f"must be >= 1, got {workers}")
    if isinstance(arms, str):
        arms = [a.strip() for a in arms.split(",")]
    try:
        arms = check_arms(ARMS if arms is None else arms)
    except (TypeError, ValueError) as err:
        raise ScenarioError(sc.source or sc.name, "arms", str(err)) from None
    check_size(sc, trials=trials, arms=len(arms), workers=workers)
    doc = run_sweep(sc, trials, Path(out), arms=arms,
                    executor=make_executor(executor, workers, address), progress=progress,
                    force=force)
    write_sweep_plots(out, sc, doc)
    return doc
